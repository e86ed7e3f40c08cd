"""The path built from the sensors (path = "measured", docs/EQUATIONS.md 16): continuity, bounds, dropouts.

The measurements come from the plant's own ray geometry (fmu_plant.sensors.ray_range) over a known
bottom, for a vehicle moving level at 1 m/s; the path builder only sees what the ports carry.
"""
import dataclasses
import math

import pytest

from fmu_controller import law
from fmu_controller.params import ControllerParams
from fmu_controller.terrain_path import LOCK_MARGIN, TerrainPath
from fmu_plant.sensors import ray_range

CP = ControllerParams(path="measured", altitude_d=8.0, design="sampled")
H = 0.05                      # s, the step of the updates (20 Hz)


def step_bottom(x):
    """Level at 40 m, then a 6 m rise over 2 m at x = 60 m (slope 3: far steeper than the climb slope)."""
    return 40.0 if x < 60.0 else (34.0 if x > 62.0 else 40.0 - 3.0 * (x - 60.0))


def ramp_bottom(x):
    return 40.0 - 0.2 * max(0.0, x - 30.0)


def meas_at(bottom, x, z, theta=0.0, alt_ok=True, fwd_ok=True, cp=CP):
    alt = bottom(x) - z
    a = theta + cp.sounder_angle
    r = ray_range(bottom, x, z, math.cos(a), math.sin(a), 50.0)
    return (x, z, theta, 1.0, 0.0, 0.0, 0.0, 0.0, alt if alt_ok else 0.0, 1.0 if alt_ok else 0.0,
            (r or 0.0) if fwd_ok else 0.0, 1.0 if (fwd_ok and r is not None) else 0.0)


def fly(bottom, t_end, cp=CP, z=32.0, check=None, sensors=None):
    """Move a vehicle level at 1 m/s, the target at its x; update the path every H; return the path."""
    tp = TerrainPath(cp)
    tp.start(meas_at(bottom, 0.0, z, cp=cp))
    s = 0.0
    n = int(round(t_end / H))
    for k in range(n):
        x = k * H
        ok = sensors(k * H) if sensors else (True, True)
        m = meas_at(bottom, x, z, alt_ok=ok[0], fwd_ok=ok[1], cp=cp)
        before = tp.frame(s)
        tp.update(m, s, H)
        if check is not None:
            check(tp, s, before)
        s += H
    return tp, s


def test_an_update_never_moves_the_frame_at_the_target_or_the_commands():
    jumps = []

    def check(tp, s, before):
        after = tp.frame(s)
        if after != before:
            jumps.append((s, before, after))
    fly(step_bottom, 80.0, check=check)
    assert jumps == []                           # bit for bit: s, x_p, z_p, theta_F, c_c, g_c at the target
    # the commands: the law at the same state and s before and after an update
    tp = TerrainPath(CP)
    tp.start(meas_at(step_bottom, 0.0, 32.0))
    y = (20.0, 32.3, 0.02, 1.0, 0.01, 0.0)
    s = 20.0
    for k in range(int(20.0 / H)):
        tp.update(meas_at(step_bottom, k * H, 32.0), min(k * H, s), H)
    before = law.evaluate(y, s, CP.theta_hat0(), CP, tp)
    for k in range(int(20.0 / H), int(45.0 / H)):                 # data arrive ahead of the lock
        tp.update(meas_at(step_bottom, k * H, 32.0), s, H)
    assert law.evaluate(y, s, CP.theta_hat0(), CP, tp) == before


def test_the_path_is_c3_across_knots_and_its_frame_matches_finite_differences():
    tp, s_end = fly(ramp_bottom, 60.0)
    dx = tp.dx
    for j in range(tp.k_start, tp.k_start + 70):
        xk = tp.x0 + j * dx
        left, right = tp.zfun(xk - 1e-9), tp.zfun(xk + 1e-9)
        for d, (a, b) in enumerate(zip(left, right)):
            assert a == pytest.approx(b, abs=1e-6 * 10 ** d + 1e-7), (j, d)
    # c_c = d theta_F / ds and g_c = d c_c / ds (eq 4), by central differences along s
    e = 1e-4
    for s in [5.0 + 0.37 * i for i in range(150)]:
        _, _, th, c, g = tp.frame(s)
        th_p, th_m = tp.frame(s + e)[2], tp.frame(s - e)[2]
        c_p, c_m = tp.frame(s + e)[3], tp.frame(s - e)[3]
        assert (th_p - th_m) / (2 * e) == pytest.approx(c, abs=2e-6)
        assert (c_p - c_m) / (2 * e) == pytest.approx(g, abs=2e-4)


def test_a_level_or_ramp_bottom_gives_the_path_at_the_altitude_exactly():
    tp, _ = fly(ramp_bottom, 60.0)
    for x in (10.0, 20.0):                      # level: exact but for the sounder's 1e-6 m ray tolerance
        assert tp.zfun(x)[0] == pytest.approx(ramp_bottom(x) - 8.0, abs=1e-6)
    for x in (45.0, 50.0, 55.0):                # a 0.2 climb, 15-25 m past its knee: the tracker has settled
        assert tp.zfun(x)[0] == pytest.approx(ramp_bottom(x) - 8.0, abs=0.2)


def test_curvature_and_slope_bounds_and_the_clearance_over_a_step_too_steep_to_climb():
    tp, _ = fly(step_bottom, 80.0)
    xs = [tp.x0 + 2 * tp.dx + 0.05 * i for i in range(int((100.0 - tp.x0) / 0.05))]
    worst_c = max(abs(tp.zfun(x)[2]) / (1 + tp.zfun(x)[1] ** 2) ** 1.5 for x in xs)
    worst_slope = max(abs(tp.zfun(x)[1]) for x in xs)
    assert worst_c <= CP.path_curvature_max * (1 + 1e-9)                 # 16.2, no cap needed the override here
    assert worst_slope <= CP.climb_slope_max * (1 + 1e-9)
    # the convex-hull bound (16.3): the path keeps min_altitude above the estimated bottom everywhere
    clear = min(tp.bottom_estimate(x) - tp.zfun(x)[0] for x in xs if x < 75.0)
    assert clear >= CP.min_altitude - 1e-9
    # it climbs before the step (seen about 14 m ahead), as far as the curvature bound lets it
    assert tp.zfun(60.0)[0] < 32.0 - 0.5
    # a minimum altitude the curvature bound cannot keep: the cap wins (16.3) and the mode says so
    cp3 = dataclasses.replace(CP, min_altitude=3.0)
    tp3, _ = fly(step_bottom, 80.0, cp=cp3)
    clear3 = min(tp3.bottom_estimate(x) - tp3.zfun(x)[0] for x in xs if x < 75.0)
    assert clear3 >= 3.0 - 1e-9
    assert max(tp3.flags[tp3.k_start + 40:tp3.k_start + 62]) == 1          # path_mode 1 before the step
    assert max(abs(tp3.zfun(x)[2]) for x in xs if 50.0 < x < 65.0) > CP.path_curvature_max   # the bound gave


def test_a_dropout_holds_then_climbs_to_the_safe_altitude_after_the_timeout():
    def sensors(t):
        return (t < 20.0, t < 20.0)              # both sensors lose the bottom at t = 20 s
    tp, s = fly(ramp_bottom, 40.0, sensors=sensors)
    assert tp.mode(s) == 3
    z_safe = min(c[0] for c in tp.cells.values()) - CP.safe_altitude
    far = tp.x0 + (len(tp.P) - 3) * tp.dx
    assert tp.zfun(far - 1.0)[0] == pytest.approx(z_safe, abs=0.5)       # on its way there, climb-limited
    assert tp.zfun(far - 1.0)[0] < ramp_bottom(20.0) - 8.0 - 5.0           # far above the path it held
    tp2, s2 = fly(ramp_bottom, 23.0, sensors=sensors)                      # within the timeout: holding
    assert tp2.mode(s2) == 2


def test_saved_state_restores_the_path_bit_for_bit():
    tp, s = fly(step_bottom, 50.0)
    d = tp.state()
    other = TerrainPath(CP)
    other.restore(d)
    for q in (s - 5.0, s, s + 3.0, s + 12.0):
        assert other.frame(q) == tp.frame(q)
    m = meas_at(step_bottom, 50.0, 32.0)
    tp.update(m, s, H)
    other.update(m, s, H)
    assert other.P == tp.P and other.frame(s + 8.0) == tp.frame(s + 8.0)


def test_parameters_of_the_measured_path_are_checked_with_clear_errors():
    from auvcore.spec import ParameterError, check
    with pytest.raises(ParameterError, match="altitude_d"):
        check(dataclasses.replace(CP, altitude_d=1.0))                       # not above min_altitude
    with pytest.raises(ParameterError, match="path_curvature_max"):
        check(dataclasses.replace(CP, path_curvature_max=0.5))               # more than q_max / u_d
    with pytest.raises(ParameterError, match="path_filter_length"):
        check(dataclasses.replace(CP, path_filter_length=1.0))
    with pytest.raises(ParameterError, match="altimeter_axis"):
        check(dataclasses.replace(CP, altimeter_axis="sideways"))
    assert LOCK_MARGIN >= 1
