"""The phases of a mission in the closed loop (docs/EQUATIONS.md 23): REMUS 100 on its fins from rest, 20 m above
the seabed and 90 deg off the track; the 160 kg vehicle on its thrusters through every phase to the surface; the
abort input of the slave; the FMU pair bit for bit like the plain loop.  Short runs (at most 120 s simulated);
the campaign of starts is docs/mission_phases.py (docs/mission_phases.md)."""
import math

import numpy as np
import pytest

from fmu_controller.mission import ACQUIRE, ASCEND, DESCEND, FOLLOW, SURFACE, mission_slope
from fmu_controller.slave import BottomFollowingController
from harness.engines.cosim import run_cosim
from harness.engines.sampled import run_sampled
from harness.outputs.metrics import summarize
from harness.scenario import load_scenario


def _forward_only(phase):
    p = np.asarray(phase)
    return bool(np.all(np.diff(p) >= 0.0)) and set(np.unique(p)) <= {0.0, 1.0, 2.0, 3.0, 4.0}


def test_remus_from_rest_off_heading_dives_acquires_and_follows():
    """bottom-measured-6dof-surface from 20 m above the seabed (z0 = 20 m), at rest, heading 90 deg off the track,
    with Hall and Anstee's lateral drag (issue 25's emulation): the start the law was not tuned on."""
    sc = load_scenario("bottom-measured-6dof-surface").replace(
        plant={"z0": 20.0, "u0": 0.0, "psi0": math.pi / 2, "Y_vv_scale": 10.0, "N_rr_scale": 10.0})
    r = run_sampled(sc, sc.step_s, t_end=70.0)
    c = r.columns
    assert r.status == "ok"
    ph, a = c["phase"], c["altitude_true"]
    assert _forward_only(ph) and ph[0] == DESCEND and ph[-1] == FOLLOW
    fol = ph == FOLLOW
    t_acq = c["time"][np.argmax(fol)]
    assert 30.0 < t_acq < 60.0                                     # measured 45.9 s
    assert a.min() > 6.0                                           # measured 7.76 m (target 8 m)
    assert np.sqrt(np.mean((a[fol] - 8.0) ** 2)) < 0.6             # measured 0.29 m over 24 s of following
    at_speed = np.maximum.accumulate(c["u"]) >= 1.0
    # the spin-up from rest pitches it (no fin authority below about 0.8 m/s: measured 43.4 deg); once at
    # speed the descent stays within the 15 deg path and its recovery (measured 18.3 deg from t = 15 s)
    assert np.degrees(np.abs(c["theta"][c["time"] > 15.0]).max()) < 25.0
    assert at_speed[-1]


def test_thrusters_fly_every_phase_to_the_surface():
    """bottom-measured-surface at 33 m altitude (so that the descent and the ascent are short): descend, acquire,
    follow, the end at mission_time, the ascent within the dive limit, the surface with every command zero."""
    sc = load_scenario("bottom-measured-surface").replace(controller={"altitude_d": 33.0, "mission_time": 45.0,
                                                                      "mission_length": 0.0})
    r = run_sampled(sc, sc.step_s, t_end=110.0)
    c = r.columns
    assert r.status == "ok"
    ph, t = c["phase"], c["time"]
    assert _forward_only(ph) and set(np.unique(ph)) == {DESCEND, ACQUIRE, FOLLOW, ASCEND, SURFACE}
    assert t[np.argmax(ph == ASCEND)] == pytest.approx(45.0, abs=1.5 * sc.step_s)   # the step after t = 45 s
    asc = ph == ASCEND
    S = mission_slope(sc.controller)
    assert np.max(np.tan(c["theta_F"][asc])) <= S * (1.0 + 1e-9)                        # the path climbs at most S
    flown = ph < SURFACE                                  # at the surface nothing is commanded: the vehicle drifts
    assert np.degrees(np.abs(c["theta"][flown]).max()) < 30.0                              # measured 23.9 deg
    assert c["altitude_true"][ph == FOLLOW].min() > 31.0                                  # measured 33.2 m
    surf = ph == SURFACE
    assert surf.any() and c["z"][np.argmax(surf)] <= sc.controller.surface_depth
    for col in ("X", "M", "T1", "T2"):
        assert not np.any(c[col][surf]), col
    assert np.ptp(c["s"][surf]) == 0.0 and np.ptp(c["m_u_hat"][surf]) == 0.0            # the law frozen
    m = summarize(c, sc.controller.u_d, sc.controller.altitude_d)["mission"]           # summary.json's record
    assert m["last_phase"] == "surface" and m["t_descend_s"] == 0.0
    assert m["t_ascend_s"] == t[np.argmax(ph == ASCEND)] and m["t_surface_s"] == t[np.argmax(surf)]
    assert m["min_altitude_following_m"] == c["altitude_true"][ph == FOLLOW].min()
    assert m["max_abs_pitch_before_surface_deg"] == np.degrees(np.abs(c["theta"][flown]).max())


def test_thrusters_from_rest_near_the_seabed_climb_to_the_altitude():
    """bottom-measured-surface from rest 2 m above the seabed (below min_altitude's 1.5 m margin of the 8 m path)."""
    sc = load_scenario("bottom-measured-surface").replace(plant={"z0": 38.0, "u0": 0.0})
    r = run_sampled(sc, sc.step_s, t_end=45.0)
    c = r.columns
    assert r.status == "ok" and _forward_only(c["phase"]) and c["phase"][-1] == FOLLOW     # measured at 39.5 s
    assert c["altitude_true"].min() > 1.5                          # measured 1.93 m (the start's 1.98 m)
    assert c["altitude_true"][c["phase"] == FOLLOW].min() > 6.5    # measured 6.90 m
    assert np.degrees(np.abs(c["theta"]).max()) < 35.0             # measured 29.9 deg (the climb from rest)


def test_the_slave_latches_abort_and_saves_the_phase_with_its_state():
    sl = BottomFollowingController(instance_name="controller")
    for k, v in dict(path="measured", altitude_d=8.0, design="sampled", mission=True).items():
        setattr(sl, k, v)
    sl.setup_experiment(0.0, 10.0, None)
    sl.enter_initialization_mode()
    for k, v in dict(x=0.0, z=20.0, u=1.0, altitude=20.0, altitude_valid=1.0).items():
        setattr(sl, k, v)
    sl.exit_initialization_mode()
    assert sl.phase == DESCEND
    t = 0.0
    for _ in range(5):
        assert sl.do_step(t, 0.05)
        t += 0.05
    assert sl.phase == ACQUIRE
    sl.abort = 1.0                                                   # read by the step's evaluation; the phase
    assert sl.do_step(t, 0.05) and sl.phase == ACQUIRE               # moves in the next step's update (23.1)
    sl.abort = 0.0
    t += 0.05
    assert sl.do_step(t, 0.05) and sl.phase == ASCEND
    t += 0.05
    state = sl._get_fmu_state()
    assert state["_mission"]["aborted"] is True
    assert sl.do_step(t, 0.05) and sl.phase == ASCEND                # latched
    other = BottomFollowingController(instance_name="controller")
    other._set_fmu_state(state)
    assert other._ctrl.mission.state() == sl._ctrl.mission.state() | {"t": state["_mission"]["t"]}
    assert other.phase == ASCEND


def test_fmu_pair_flies_the_mission_bit_for_bit_like_the_plain_loop(fmu_dir):
    sc = load_scenario("bottom-measured-surface")
    a = run_cosim(sc, sc.step_s, "gauss-seidel", fmu_dir=fmu_dir, t_end=20.0)
    b = run_sampled(sc, sc.step_s, t_end=20.0)
    assert a.status == b.status == "ok"
    for col in ("z", "theta", "s", "z_p", "phase", "T1", "M"):
        np.testing.assert_array_equal(a.columns[col], b.columns[col], err_msg=col)
    assert set(np.unique(a.columns["phase"])) == {DESCEND, ACQUIRE}
