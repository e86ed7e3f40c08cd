"""Heading control that survives the vertical plane (issue 25 item 6; docs/EQUATIONS.md 18.8).

The heading term fades with pitch and roll (never a turn driven near 50-90 deg of pitch, only yaw-rate
damping), the rate command is the heading rate's (cos theta), any heading error is recovered (180 deg off),
and the ILOS integral's bound comes from the greatest cross current the autopilot is told to expect.
"""
import dataclasses
import math

import numpy as np
import pytest

from fmu_heading import law
from fmu_heading.discrete import DiscreteHeading, track_segments
from fmu_heading.params import HeadingParams
from auvcore.spec import ParameterError, check
from tests.core.test_heading import HP, _last_quarter, closed_loop

SEG = track_segments(HP)[0]


def test_level_inputs_give_the_law_of_before_bit_for_bit():
    for meas in ((3.0, 4.0, 0.1, 0.01, 1.0), (-20.0, 7.5, -2.9, -0.03, 0.7)):
        a = law.evaluate(meas, SEG, (1.5, 0.2), HP)
        b = law.evaluate(meas + (0.0, 0.0), SEG, (1.5, 0.2), HP)
        c = law.evaluate(meas + (0.0, math.radians(30.0)), SEG, (1.5, 0.2), HP)     # roll within its fade start
        assert a[:7] == b[:7] == c[:7] and a.weight == b.weight == c.weight == 1.0


@pytest.mark.parametrize("theta_deg", [50.0, 70.0, 89.9, -60.0])
def test_beyond_the_pitch_fade_the_rudder_only_damps_the_yaw_rate(theta_deg):
    """|theta| >= 50 deg: N_d = -Kd r exactly, whatever the heading error and the integral; the integrators hold."""
    for e_psi, r in ((math.pi - 0.01, 0.0), (1.0, 0.05), (-2.0, -0.3)):
        meas = (0.0, 0.0, -e_psi, r, 1.0, math.radians(theta_deg), 0.0)
        out = law.evaluate(meas, SEG, (2.0, 0.3), HP)
        assert out.weight == 0.0 and out.N_d == -HP.Kd_psi * r
        assert out.N_d * r <= 0.0                                   # it takes rotation out, never puts it in
    d = DiscreteHeading(HP)
    d.integrals = [2.0, 0.3]
    d.evaluate((0.0, 1.0, 1.0, 0.05, 1.0, math.radians(theta_deg), 0.0))
    d.advance(0.05)
    assert d.integrals == [2.0, 0.3]


def test_the_fade_is_continuous_and_the_rate_command_scales_with_cos_theta():
    ws = [law.attitude_weight(math.radians(t), 0.0, HP) for t in np.linspace(0.0, 60.0, 601)]
    assert ws[0] == 1.0 and ws[-1] == 0.0 and all(a >= b for a, b in zip(ws, ws[1:]))
    assert max(abs(a - b) for a, b in zip(ws, ws[1:])) < 0.01
    assert law.attitude_weight(0.0, math.radians(80.0), HP) == 0.0 and law.attitude_weight(0.0, math.radians(60.0),
                                                                                            HP) == pytest.approx(0.5)
    th = math.radians(25.0)                                        # inside the fade start: w = 1
    a = law.evaluate((0.0, 0.0, 0.02, 0.0, 1.0), SEG, (0.0, 0.0), HP)
    b = law.evaluate((0.0, 0.0, 0.02, 0.0, 1.0, th, 0.0), SEG, (0.0, 0.0), HP)
    assert b.r_d == pytest.approx(a.r_d * math.cos(th), rel=1e-12)


def test_recovers_from_180_deg_off():
    """Heading south on a north-going track (the sway-yaw model of tests/core/test_heading.py, 0.2 m/s cross
    current): it turns at the rate limit, never faster, and holds the track (both sides of +-pi)."""
    for psi0 in (math.pi, -math.pi + 1e-9):
        run = closed_loop(HP, 400.0, psi0=psi0)
        assert np.max(np.abs(_last_quarter(run["y"]))) < 1e-3
        assert np.max(np.abs(run["r"])) < 1.05 * 1.0 / HP.turn_radius_min
        assert math.cos(run["psi"][-1] + math.asin(0.2)) == pytest.approx(1.0, abs=1e-9)


def test_the_integral_bound_from_the_expected_cross_current_leaves_no_offset():
    """0.5 m/s of cross current at 1 m/s: the crab asin(0.5) = 30 deg needs kappa y_int = Delta tan 30 deg,
    y_int = 9.24 s; the derived bound (cross_current_max = 0.5 m/s) is 1.25 x that and the track is held to 2e-5 m.
    The bound of before issue 25 (7.5 s: 25 deg of crab) leaves the steady 0.869 m offset the issue measured."""
    assert law.y_int_bound(1.0, HP) == pytest.approx(1.25 * 8.0 / 0.5 * math.tan(math.asin(0.5)), rel=1e-12)
    run = closed_loop(HP, 400.0, v_c=0.5)
    assert np.max(np.abs(_last_quarter(run["y"]))) < 1e-4
    assert HP.kappa * run["y_int"][-1] == pytest.approx(HP.lookahead * math.tan(math.asin(0.5)), rel=1e-4)
    old = closed_loop(dataclasses.replace(HP, y_int_max=7.5), 400.0, v_c=0.5)
    assert np.mean(_last_quarter(old["y"])) == pytest.approx(0.869, abs=0.005)
    # at a lower speed the same current is a larger crab: the bound follows the measured speed, capped at 60 deg
    assert law.y_int_bound(0.7, HP) > law.y_int_bound(1.0, HP)
    assert law.y_int_bound(0.1, HP) == pytest.approx(1.25 * 16.0 * math.tan(law.CRAB_MAX))


def test_fade_parameters_refused_out_of_order():
    with pytest.raises(ParameterError, match="pitch_fade_end"):
        check(HeadingParams(pitch_fade_start=0.9, pitch_fade_end=0.8))
    with pytest.raises(ParameterError, match="roll_fade_end"):
        check(HeadingParams(roll_fade_end=0.1))
