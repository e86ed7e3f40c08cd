"""The phases of a mission (docs/EQUATIONS.md 23): the phase machine, the descent path and its run-in, the ascent.

The phase machine is fed measurement tuples directly; the path is flown by a perfect follower (the vehicle
at the virtual target, moving along the path at u_d) over a flat bottom, the altimeter reading it exactly, so the
figures are the path's own (the closed loop is tests/crosscheck/test_mission_phases.py).
"""
import dataclasses
import math

import pytest

from fmu_controller.discrete import DiscreteController
from fmu_controller.mission import ACQUIRE, ASCEND, DESCEND, FOLLOW, SURFACE, Mission, mission_slope
from fmu_controller.params import ControllerParams
from fmu_controller.terrain_path import TerrainPath
from auvcore.spec import ParameterError, check

CP = ControllerParams(path="measured", altitude_d=8.0, design="sampled", mission=True, u_d=1.5)
H = 0.05


def meas(x=0.0, z=1.0, alt=39.0, valid=1.0, abort=0.0):
    return (x, z, 0.0, 1.5, 0.0, 0.0, 0.0, 0.0, alt, valid, 0.0, 0.0, 0.0, 0.0, abort)


def test_phases_go_forward_only_and_abort_is_latched():
    m = Mission(dataclasses.replace(CP, acquire_band=1.0))
    m.start(meas())
    assert m.update(meas(valid=0.0), 0.0, H) == DESCEND           # no lock: descend
    assert m.update(meas(alt=30.0), 1.0, H) == ACQUIRE            # a valid reading: acquire
    assert m.update(meas(alt=9.5), 2.0, H) == ACQUIRE             # 1.5 m off the 8 m altitude: not yet
    assert m.update(meas(alt=8.9), 3.0, H) == FOLLOW              # within the 1 m band
    assert m.update(meas(alt=30.0, valid=0.0), 4.0, H) == FOLLOW  # a dropout does not go back
    assert m.update(meas(z=30.0, abort=1.0), 5.0, H) == ASCEND    # abort
    assert m.update(meas(z=20.0, abort=0.0), 6.0, H) == ASCEND    # latched
    assert m.aborted
    assert m.update(meas(z=1.0), 7.0, H) == SURFACE               # at surface_depth = 1 m
    assert m.update(meas(z=5.0), 8.0, H) == SURFACE
    saved = m.state()
    n = Mission(CP)
    n.restore(saved)
    assert n.state() == saved


@pytest.mark.parametrize("key, value, x_p, t_steps", [("mission_length", 100.0, 100.0, 1),
                                                      ("mission_time", 1.0, 0.0, 20)])
def test_the_mission_ends_at_its_length_or_its_time(key, value, x_p, t_steps):
    m = Mission(dataclasses.replace(CP, **{key: value}))
    m.start(meas(x=5.0))
    for _ in range(t_steps - 1):
        assert m.update(meas(x=5.0, z=30.0), 5.0 + x_p - 1.0, H) == ACQUIRE
    assert m.update(meas(x=5.0, z=30.0), 5.0 + x_p, H) == ASCEND         # x_p - x_start = mission_length, or t = mission_time


def test_mission_needs_the_measured_path_and_its_bounds_are_checked():
    with pytest.raises(ParameterError, match="mission"):
        check(ControllerParams(mission=True, path="slope"))
    with pytest.raises(ParameterError, match="dive_angle"):
        check(dataclasses.replace(CP, dive_angle=0.0))
    assert ControllerParams().mission is False                     # off by default: every shipped result as before


def test_the_slope_is_the_dive_angle_or_the_depth_rate():
    assert mission_slope(CP) == pytest.approx(math.tan(0.2618), rel=1e-12)            # 15 deg binds at 1.5 m/s
    slow = dataclasses.replace(CP, depth_rate_max=0.2)                                 # 0.2 m/s at 1.5 m/s: 7.66 deg
    assert mission_slope(slow) == pytest.approx(math.tan(math.asin(0.2 / 1.5)), rel=1e-12)


def follow_path(cp, z0, bottom=40.0, t_end=200.0, abort_at=None, valid_from=0.0):
    """A perfect follower: the vehicle is at the virtual target, which moves along the path at u_d."""
    tp = TerrainPath(cp)
    m = Mission(cp)
    tp.start(meas(0.0, z0, bottom - z0, 1.0 if valid_from <= 0.0 else 0.0))
    s, t, rows = 0.0, 0.0, []
    while t < t_end:
        x, z = tp.point(s)
        valid = 1.0 if t >= valid_from else 0.0
        y = meas(x, z, bottom - z, valid, 1.0 if abort_at is not None and t >= abort_at else 0.0)
        phase = m.update(y, x, H)
        tp.phase = phase
        tp.update(y, s, H)
        rows.append((t, x, z, phase, tp.frame(s)))
        s += cp.u_d * H
        t += H
    return rows


@pytest.mark.parametrize("z0", [1.0, 20.0])
def test_the_descent_is_flyable_and_reaches_the_altitude_after_the_run_in(z0):
    """The path from the start: level at the vehicle, then at most the dive slope, curvature within the bound,
    into the altitude without undershoot; it is at the altitude within 0.5 m at the run-in of EQUATIONS 23.3."""
    rows = follow_path(CP, z0, t_end=(40.0 - CP.altitude_d - z0) / mission_slope(CP) / CP.u_d + 20.0)
    S = mission_slope(CP)
    slopes = [math.tan(f[2]) for *_, f in rows]                    # theta_F = the path angle, positive rising
    assert max(-sl for sl in slopes) <= S * (1.0 + 1e-9)           # never steeper than the dive limit
    assert max(abs(f[3]) for *_, f in rows) <= CP.path_curvature_max * (1.0 + 1e-6)
    assert rows[0][2] == z0                                        # starts at the vehicle
    z_alt = 40.0 - CP.altitude_d
    assert max(z for _, _, z, _, _ in rows) <= z_alt + 0.05        # no undershoot below the altitude
    x_in = next(x for _, x, z, _, _ in rows if z >= z_alt - 0.5)
    predicted = (z_alt - z0) / S + 12.0                            # EQUATIONS 23.3: L0 = 12.0 m at these settings
    assert x_in == pytest.approx(predicted, abs=0.5)
    assert rows[-1][3] == FOLLOW


def test_no_lock_descends_to_descent_depth_max_and_the_ascent_climbs_to_the_surface():
    cp = dataclasses.replace(CP, descent_depth_max=15.0)
    rows = follow_path(cp, 1.0, t_end=70.0, valid_from=1.0e9)      # the altimeter never finds the bottom
    assert {p for *_, p, _ in rows} == {DESCEND}
    assert rows[-1][2] == pytest.approx(15.0, abs=0.05)            # levelled off at descent_depth_max
    rows = follow_path(CP, 20.0, t_end=110.0, abort_at=20.0)
    asc = [r for r in rows if r[3] >= ASCEND]
    assert asc and asc[0][0] == pytest.approx(20.0, abs=1.5 * H)
    assert max(math.tan(f[2]) for *_, f in asc) <= mission_slope(CP) * (1.0 + 1e-9)
    assert asc[-1][3] == SURFACE and asc[-1][2] <= CP.surface_depth


def test_at_the_surface_the_commands_are_zero_and_the_law_frozen():
    c = DiscreteController(dataclasses.replace(CP, actuators="fins"))
    y = meas(0.0, 20.0, 20.0)
    c.evaluate(y)
    c.advance(H)
    c.evaluate(y)
    th = list(c.theta_hat)
    c.mission.phase = SURFACE
    c.evaluate(meas(0.0, 0.5, 39.5))
    s = c.s
    c.advance(H)
    out = dict(zip(("X", "M"), c.outputs()[:2]))
    c.evaluate(meas(0.0, 0.5, 39.5))
    o = c.last
    assert (o.X, o.M, o.delta_s, o.n_prop, o.T1, o.T2) == (0.0,) * 6
    assert c.s == s and c.theta_hat == th and out == {"X": 0.0, "M": 0.0}
    assert c.outputs()[-5] == float(SURFACE)          # the phase, before the 4 outputs of EQUATIONS 26


@pytest.mark.parametrize("bounds", [False, True])
def test_mission_follow_bounds_keep_the_transient_bounds_while_following(bounds):
    """EQUATIONS 23.8: with mission_follow_bounds the bounds of 23.5 (xi_e held at 0, the angle error of M's cross
    term within mission_angle_error_max, z_F of q_d's within e_m k1 k3 / u_d) hold in phase 2 too; off (the
    default), phase 2 is the law of sections 14-16, whose compensator xi_e winds up while the command filter is
    saturated (here the vehicle 5 m below its path, pitched 30 deg nose down: q_d beyond q_max)."""
    cp = dataclasses.replace(CP, actuators="fins", q_max=0.1, q_dot_max=0.1, k1=20.0, k3=0.7,
                             mission_follow_bounds=bounds)
    c = DiscreteController(cp)
    level = meas(0.0, 32.0, 8.0)                     # 8 m above a flat seabed at 40 m: acquired at once
    c.evaluate(level)
    c.advance(H)
    assert c.mission.phase == FOLLOW
    e_m = cp.mission_angle_error_max
    assert c.design.e_limit == (e_m if bounds else None)
    assert c.design.z_clip == (pytest.approx(e_m * cp.k1 * cp.k3 / cp.u_d) if bounds else None)
    xi, x = [], 0.0
    for k in range(60):                              # 3 s: the vehicle 5 m below the path, diving at 30 deg
        x += 1.5 * H
        y = (x, 37.0, 0.5236, 1.5, 0.0, 0.0, 0.0, 0.0, 3.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        c.evaluate(y)
        c.advance(H)
        xi.append(c.design.f[2])
    assert c.mission.phase == FOLLOW
    if bounds:
        assert xi == [0.0] * 60                      # no compensator windup while following
    else:
        assert max(abs(v) for v in xi) > 0.05        # the law of 14.4: xi_e winds up (1.92 rad after the 3 s)


def _slow(u, x=0.0):
    """REMUS 100 near rest 3 m above a flat seabed at 40 m (acquisition): the campaign's low, slow starts (23.9)."""
    return (x, 37.0, 0.0, u, 0.0, 0.0, 0.0, 0.0, 3.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0)


@pytest.mark.parametrize("u, floored", [(0.2, True), (1.0, True), (1.4, False)])
def test_the_start_up_floor_asks_cruise_rpm_below_spinup_u_outside_following(u, floored):
    """EQUATIONS 23.9: in the descent and the acquisition, below spinup_u, the propeller is asked at least spinup_n;
    what that gives (X_a) is the follower's own propeller model of 19.3; above spinup_u and while following the law's
    rate stands; off (spinup_n = 0, the default) the output is the law's, the same object."""
    from auvcore import propulsion
    from auvcore.allocation import allocate_fins
    cp = dataclasses.replace(CP, actuators="fins", spinup_n=25.0, spinup_u=1.35)
    off = DiscreteController(dataclasses.replace(cp, spinup_n=0.0, spinup_u=0.0))
    on = DiscreteController(cp)
    y = _slow(u)
    a, b = off.evaluate(y), on.evaluate(y)
    assert on.mission.phase == DESCEND and a.n_prop < 25.0          # the surge loop alone asks less from a slow start
    if floored:
        assert b.n_prop == 25.0
        keep, ua = 1.0 - cp.thrust_deduction, (1.0 - cp.wake_fraction) * u
        assert b.X_a == pytest.approx(keep * propulsion.propeller_thrust(25.0, ua, cp.rho, cp.prop_D, cp.prop_KT0,
                                                                       cp.prop_KT1), rel=1e-12)
        assert b.X_a > a.X_a
    else:
        assert b.n_prop == a.n_prop and b.X_a == a.X_a
    assert (b.X, b.M, b.delta_s) == (a.X, a.M, a.delta_s)            # the law itself is not changed
    on.advance(H)
    off.advance(H)
    assert on.mission.phase == ACQUIRE                               # the reading of the first step
    on.mission.phase = FOLLOW
    on._apply_phase()
    f = on.evaluate(y)
    assert f.n_prop == allocate_fins(f.X, f.M, u, cp)[1] < 25.0      # following: the law's own rate


def test_the_start_up_floor_is_refused_where_it_would_do_nothing_or_exceed_n_max():
    with pytest.raises(ParameterError, match="spinup_n.*mission = true and actuators = 'fins'"):
        check(dataclasses.replace(CP, spinup_n=25.0, spinup_u=1.35))               # actuators 'force'
    with pytest.raises(ParameterError, match="spinup_n"):
        check(ControllerParams(spinup_n=25.0, actuators="fins"))                      # no mission
    with pytest.raises(ParameterError, match=r"spinup_n.*<= n_max"):
        check(dataclasses.replace(CP, actuators="fins", spinup_n=40.0, spinup_u=1.35, n_max=25.0))
    assert ControllerParams().spinup_n == 0.0                                        # off by default


def test_the_start_up_floor_off_leaves_a_reverse_command_of_a_vehicle_going_astern_alone():
    """spinup_n = 0 (the default) is off whatever spinup_u says: a law asking the propeller astern (n_prop < 0) of a
    vehicle moving astern (u < 0 < spinup_u) keeps its command (EQUATIONS 23.9)."""
    from fmu_controller.law import LawOutput
    m = Mission(dataclasses.replace(CP, actuators="fins", spinup_n=0.0, spinup_u=1.35))
    out = LawOutput(*([0.0] * len(LawOutput._fields)))._replace(n_prop=-5.0, theta_hat_dot=(0.0,) * 13)
    assert m.shape(out, False, -0.2).n_prop == -5.0
    on = Mission(dataclasses.replace(CP, actuators="fins", spinup_n=25.0, spinup_u=1.35))
    assert on.shape(out, False, -0.2).n_prop == 25.0
