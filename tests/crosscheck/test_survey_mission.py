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
