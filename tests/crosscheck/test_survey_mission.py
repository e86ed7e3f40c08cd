"""survey-mission (issue 25; docs/EQUATIONS.md 23, 24): REMUS 100 from the surface over jacksboro.asc with the mission
phases and the safety envelope in the loop, its abort wired to the follower.  The first 200 s through the FMUs
(the full mission and the campaign of starts: docs/starts/README.md): it dives at the dive limit, acquires the
bottom and follows at 8 m before the first line, the envelope never trips and nothing touches the seabed."""
import numpy as np

from harness.engines.cosim import run_cosim
from harness.engines.status import events
from harness.scenario import load_scenario

from fmu_controller.mission import ACQUIRE, DESCEND, FOLLOW


def test_survey_mission_dives_from_the_surface_acquires_and_follows_before_the_first_line(fmu_dir):
    sc = load_scenario("survey-mission")
    assert sc.system.endswith("closed_loop_survey_envelope.toml") and sc.plant.z0 == 1.0
    r = run_cosim(sc, fmu_dir=fmu_dir, t_end=200.0)
    c = r.columns
    assert r.status == "ok"
    ph, t, a = c["phase"], c["time"], c["altitude_true"]
    assert ph[0] == DESCEND and bool(np.all(np.diff(ph) >= 0.0)) and ph[-1] == FOLLOW
    t_follow = t[np.argmax(ph == FOLLOW)]
    assert 80.0 < t_follow < 120.0                                  # measured 98.45 s (full run, summary.json)
    assert ACQUIRE in set(np.unique(ph))
    # the lines start 148 m along the track: the follower is at its altitude before them (EQUATIONS 23.3)
    assert c["x_along"][np.argmax(ph == FOLLOW)] < 148.0
    assert a.min() > 6.0                                            # true altitude: never near the seabed
    fol = ph == FOLLOW
    assert np.sqrt(np.mean((a[fol] - 8.0) ** 2)) < 1.0
    # the descent stays within what the fins hold (15 deg path; the envelope's pitch bound is 60 deg)
    assert np.degrees(np.abs(c["theta"]).max()) < 30.0
    assert not np.any(c["abort"]) and not np.any(c["envelope_trips"])
    assert not [e for e in events(r.columns) if e["event"].startswith(("collision", "envelope", "abort"))]


def test_a_start_from_rest_low_over_the_seabed_spins_up_and_climbs_instead_of_pitching_into_it(fmu_dir):
    """EQUATIONS 23.9, issue 25's campaign run 31 (seed 25): REMUS 100 from rest (0.02 m/s), 3.12 m above a level
    stretch of jacksboro.asc, on the line; the first 20 s through the FMUs.  Without the start-up floor the surge loop
    asks 16-19 rev/s, the buoyant rise's Munk moment beats the planes at 0.6 m/s and the vehicle touches the seabed
    at 8.00 s (docs/low_slow_starts.md); with it (the scenario as shipped) the propeller is asked 25 rev/s from the
    first step and the vehicle keeps 2.86 m of altitude (measured over 40 s)."""
    from harness.campaigns.starts import draw_start, start_scenario
    sc = start_scenario(load_scenario("survey-mission"), draw_start(25, 31))
    assert sc.controller.spinup_n == 25.0 and sc.plant.u0 < 0.05
    off = sc.replace(controller={"spinup_n": 0.0, "spinup_u": 0.0})
    r_off = run_cosim(off, fmu_dir=fmu_dir, t_end=20.0)
    assert r_off.status == "collision"
    assert 7.5 < r_off.t_end < 8.5                                    # measured 8.00 s
    r = run_cosim(sc, fmu_dir=fmu_dir, t_end=20.0)
    c = r.columns
    assert r.status == "ok"
    assert c["altitude_true"].min() > 2.5                           # measured 2.86 m (the start: 3.12 m)
    assert c["n_prop"][0] == 25.0 and r_off.columns["n_prop"][0] < 20.0   # the follower's command (16.3 without)
    k2 = int(np.searchsorted(c["time"], 2.0))
    assert c["u"][k2] > 1.0                                          # 1.05 m/s at 2 s (0.61 m/s without the floor)
