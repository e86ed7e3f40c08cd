"""auvcore/propulsion.py: propeller and fin laws and their inverses (docs/EQUATIONS.md section 19)."""
import math

import pytest

from auvcore import propulsion as p

RHO, D, KT0, KT1 = p.REMUS100_RHO, p.REMUS100_PROP_D, p.REMUS100_KT0, p.REMUS100_KT1


def test_thrust_hand_computed():
    # n = 20 rev/s, u_a = 1 m/s: rho D^4 (KT0 n^2 + KT1 (u_a/D) n), by hand with D^4 = 3.8416e-4
    c = 1030.0 * 3.8416e-4
    expected = c * (0.4566 * 400.0 + KT1 * (1.0 / 0.14) * 20.0)
    assert p.propeller_thrust(20.0, 1.0, RHO, D, KT0, KT1) == pytest.approx(expected, rel=1e-12)
    # bollard (J = 0): K_T0 n^2 rho D^4
    assert p.propeller_thrust(25.0, 0.0, RHO, D, KT0, KT1) == pytest.approx(0.4566 * 625.0 * c, rel=1e-12)


def test_thrust_falls_with_advance_ratio_and_is_odd():
    n = 20.0
    values = [p.propeller_thrust(n, ua, RHO, D, KT0, KT1) for ua in (0.0, 0.5, 1.0, 1.5, 2.0)]
    assert all(b < a for a, b in zip(values, values[1:]))
    # zero thrust at J_0 = -KT0/KT1
    ua0 = -KT0 / KT1 * n * D
    assert abs(p.propeller_thrust(n, ua0, RHO, D, KT0, KT1)) < 1e-12
    for n, ua in ((20.0, 1.2), (3.0, -0.4), (-7.0, 0.9)):
        assert p.propeller_thrust(-n, -ua, RHO, D, KT0, KT1) == -p.propeller_thrust(n, ua, RHO, D, KT0, KT1)
    assert p.propeller_thrust(-20.0, 0.0, RHO, D, KT0, KT1) < 0.0


def test_torque_hand_computed():
    c5 = 1030.0 * 0.14 ** 5
    ua, n = 1.2, 22.0
    expected = c5 * (p.REMUS100_KQ0 * n * n + p.REMUS100_KQ1 * (ua / 0.14) * n)
    assert p.propeller_torque(n, ua, RHO, D, p.REMUS100_KQ0, p.REMUS100_KQ1) == pytest.approx(expected, rel=1e-12)


def test_remus100_calibration_reproduces_prestero_cruise():
    """1500 rpm at 1.5 m/s: 3.86 N on the hull and 0.543 N.m of torque (Prestero 2001)."""
    ua = (1.0 - p.REMUS100_WAKE_FRACTION) * 1.5
    T = p.propeller_thrust(25.0, ua, RHO, D, KT0, KT1)
    assert (1.0 - p.REMUS100_THRUST_DEDUCTION) * T == pytest.approx(3.86, rel=1e-12)
    Q = p.propeller_torque(25.0, ua, RHO, D, p.REMUS100_KQ0, p.REMUS100_KQ1)
    assert Q == pytest.approx(0.543, rel=1e-12)
    assert KT1 == pytest.approx(-1.0857, abs=1e-4) and p.REMUS100_KQ1 == pytest.approx(-0.13426, abs=1e-5)


@pytest.mark.parametrize("ua", [-1.5, -0.3, 0.0, 0.2, 1.0, 1.416, 2.5])
@pytest.mark.parametrize("T", [-60.0, -3.0, -1e-6, 0.0, 1e-9, 0.5, 3.86, 40.0, 300.0])
def test_rate_inverts_thrust(T, ua):
    n = p.propeller_rate(T, ua, RHO, D, KT0, KT1)
    assert p.propeller_thrust(n, ua, RHO, D, KT0, KT1) == pytest.approx(T, rel=1e-12, abs=1e-12)
    # the physical root: the rotation has the demand's sign (0 for T = 0 at rest or backwards)
    assert n * T >= 0.0
    # and thrust rises with the rate there
    h = 1e-6 * max(1.0, abs(n))
    assert p.propeller_thrust(n + h, ua, RHO, D, KT0, KT1) > p.propeller_thrust(n - h, ua, RHO, D, KT0, KT1)


def test_rate_hand_computed_and_zero_thrust_rate():
    # bollard: n = sqrt(T / (rho D^4 KT0))
    c = 1030.0 * 0.14 ** 4
    assert p.propeller_rate(50.0, 0.0, RHO, D, KT0, KT1) == pytest.approx(math.sqrt(50.0 / (c * 0.4566)), rel=1e-14)
    # zero demand at forward speed: the zero-thrust rate u_a / (D J_0)
    ua = 1.0
    assert p.propeller_rate(0.0, ua, RHO, D, KT0, KT1) == pytest.approx(ua / (0.14 * (-KT0 / KT1)), rel=1e-14)
    # cruise: 3.86 N on the hull at 1.5 m/s needs 1500 rpm
    n = p.propeller_rate(3.86 / 0.9, 0.944 * 1.5, RHO, D, KT0, KT1)
    assert 60.0 * n == pytest.approx(1500.0, rel=1e-12)


def test_fin_effective_angle_signs():
    assert p.fin_effective_angle(0.1, 1.5, 0.0) == 0.1
    # the fin moving along its lift direction reduces the angle of attack
    assert p.fin_effective_angle(0.1, 1.5, 0.15) == pytest.approx(0.1 - math.atan(0.1), rel=1e-15)
    # stern plane: a tail moving down (w - x_fin q > 0) raises it (Prestero's Z_wf < 0 damping)
    w, q, x_fin, u = 0.05, 0.1, p.REMUS100_X_FIN, 1.5
    a = p.fin_effective_angle(0.0, u, -(w - x_fin * q))
    assert a == pytest.approx(math.atan2(w - x_fin * q, u), rel=1e-15) and a > 0.0


def test_fin_lift_linear_then_stall():
    cla, st = p.REMUS100_CL_ALPHA, p.REMUS100_ALPHA_STALL
    # linear range, hand computed: 1/2 1030 3.12 0.1 0.00665 1.5^2
    L = p.fin_lift(0.1, 1.5, RHO, cla, p.REMUS100_S_FIN, st)
    assert L == pytest.approx(0.5 * 1030.0 * 3.12 * 0.1 * 0.00665 * 2.25, rel=1e-14)
    assert p.fin_lift(-0.1, 1.5, RHO, cla, p.REMUS100_S_FIN, st) == -L
    assert p.fin_lift(0.1, -1.5, RHO, cla, p.REMUS100_S_FIN, st) == L
    # continuous at the stall angle, falling beyond it, zero at 90 deg
    peak = p.fin_lift_coefficient(st, cla, st)
    assert peak == pytest.approx(cla * st, rel=1e-15)
    assert p.fin_lift_coefficient(st + 1e-9, cla, st) == pytest.approx(peak, rel=1e-7)
    beyond = [p.fin_lift_coefficient(st + k * 0.1, cla, st) for k in range(1, 12)]
    assert all(b < a for a, b in zip([peak] + beyond, beyond))
    assert abs(p.fin_lift_coefficient(0.5 * math.pi, cla, st)) < 1e-15
    # halfway between stall and 90 deg: half the peak, by hand
    mid = 0.5 * (st + 0.5 * math.pi)
    assert p.fin_lift_coefficient(mid, cla, st) == pytest.approx(0.5 * peak, rel=1e-12)
    # reversed flow: pi-periodic
    assert p.fin_lift_coefficient(math.pi + 0.1, cla, st) == pytest.approx(cla * 0.1, rel=1e-12)
    assert p.fin_lift_coefficient(-math.pi + 0.1, cla, st) == pytest.approx(cla * 0.1, rel=1e-12)


def test_fin_angle_inverts_clips_and_floors():
    k = -p.REMUS100_M_UUDS                      # nose-down moment per u|u| and radian (+6.15)
    dmax, umin = p.REMUS100_DELTA_MAX, p.FIN_U_MIN
    # inside the limit: the exact inverse, hand computed
    assert p.fin_angle(3.0, k, 1.5, dmax, umin) == pytest.approx(3.0 / (6.15 * 2.25), rel=1e-15)
    d = p.fin_angle(-2.0, k, 1.2, dmax, umin)
    assert k * 1.2 * 1.2 * d == pytest.approx(-2.0, rel=1e-14)
    # clipped
    assert p.fin_angle(100.0, k, 1.5, dmax, umin) == dmax
    assert p.fin_angle(-100.0, k, 1.5, dmax, umin) == -dmax
    # low speed: the authority at u_min, bounded at u = 0
    assert p.fin_angle(0.2, k, 0.0, dmax, umin) == pytest.approx(0.2 / (6.15 * 0.25), rel=1e-15)
    assert p.fin_angle(0.2, k, 0.1, dmax, umin) == p.fin_angle(0.2, k, 0.0, dmax, umin)
    # backwards the authority reverses (u|u|)
    assert p.fin_angle(1.0, k, -1.5, dmax, umin) == -p.fin_angle(1.0, k, 1.5, dmax, umin)
    # the project's nose-down convention: a positive delta_s (tail up, Z_uuds < 0) turns the nose down
    assert p.fin_angle(1.0, k, 1.5, dmax, umin) > 0.0
