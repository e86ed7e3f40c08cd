"""Pure-function tests of the plant model: eqs (1)-(3) as corrected in ERRATA E1, E3, E8, E12.

Expected numbers are worked out by hand in the comments (never by calling the
code under test).  Convention: x forward, z down, pitch theta, q and M
positive nose-down (ERRATA E1, docs/EQUATIONS.md section 1).
"""
import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from auvcore.dual import Dual
from auvcore.dual import value as dual_value
from fmu_controller.params import ControllerParams
from auvcore import model
from fmu_plant import dynamics
from fmu_plant.params import PlantParams
from auvcore.spec import ParameterError, check, replace_checked

# Round-number plant so every expected value below can be checked by hand.
P = replace_checked(
    PlantParams(),
    m_u=100.0, m_w=400.0, m_q=100.0, m_wq=10.0, m_uq=100.0,
    X_uu=-2.0, X_ww=-3.0, X_qq=-5.0,
    Z_uw=-80.0, Z_wabsw=-400.0,
    M_qabsq=-100.0, M_uq=-20.0, M_ww=3.0, M_uw=-120.0, M_uabsw=4.0, M_wabsq=-6.0, M_wabsw=-16.0,
    V_c=0.1, theta_c=math.pi / 4)

C45 = 0.1 * math.cos(math.pi / 4)   # = 0.1 / sqrt(2) = 0.070710678118654752, current component

# Hand arithmetic is exact to a few ulp; 1e-12 absolute allows for rounding only.
EXACT = dict(rtol=0.0, atol=1e-12)


# --------------------------------------------------------------------------- eq (1), E1
@pytest.mark.parametrize("theta, u, w, q, V_c, theta_c, expected", [
    # theta = 0: body axes = inertial axes.
    #   x_dot = u + V_c cos(pi/4) = 2 + 0.0707107 ; z_dot = w + V_c sin(pi/4) = 0.5 + 0.0707107
    (0.0, 2.0, 0.5, 0.2, 0.1, math.pi / 4, (2.0 + C45, 0.5 + C45, 0.2)),
    # theta = pi/2: nose straight down, surge points down (+z), body z axis points back (-x).
    #   x_dot = u*0 - w*1 + 0.0707107 = -0.4292893 ; z_dot = u*1 + w*0 + 0.0707107 = 2.0707107
    (math.pi / 2, 2.0, 0.5, 0.2, 0.1, math.pi / 4, (-0.5 + C45, 2.0 + C45, 0.2)),
    # theta = -pi/2 (nose straight up), no current: z_dot = -u = -2, x_dot = +w = 0.5
    (-math.pi / 2, 2.0, 0.5, -0.3, 0.0, 0.0, (0.5, -2.0, -0.3)),
    # theta = pi/6 nose-down, w = 0: the vehicle descends, z_dot = u sin(30 deg) = 1, x_dot = 2 cos 30 = sqrt(3);
    # current straight down (theta_c = pi/2) adds 0.1 to z_dot only.
    (math.pi / 6, 2.0, 0.0, 0.0, 0.1, math.pi / 2, (math.sqrt(3.0), 1.1, 0.0)),
])
def test_kinematics_hand_values(theta, u, w, q, V_c, theta_c, expected):
    # cos(pi/2) = 6.1e-17 in floating point, so EXACT (1e-12) is the right scale.
    np.testing.assert_allclose(model.kinematics(theta, u, w, q, V_c, theta_c), expected, **EXACT)


def test_nose_down_pitch_descends():
    """E1: with pitch positive nose-down, a small positive theta at forward speed increases depth z:
    z_dot = u sin(theta) = +-sin(0.1) = +-0.0998334 m/s at u = 1 m/s, w = 0, no current."""
    _, z_dot, _ = model.kinematics(0.1, 1.0, 0.0, 0.0, 0.0, 0.0)
    assert z_dot > 0.0
    np.testing.assert_allclose(z_dot, 0.09983341664682815, **EXACT)
    _, z_dot, _ = model.kinematics(-0.1, 1.0, 0.0, 0.0, 0.0, 0.0)
    assert z_dot < 0.0
    np.testing.assert_allclose(z_dot, -0.09983341664682815, **EXACT)


# --------------------------------------------------------------------------- heave, E8, E12
@pytest.mark.parametrize("u, w, expected_a, expected_b", [
    # a = (Z_uw u w + Z_wabsw w|w|)/m_w, b = -m_uq u/m_w with Z_uw=-80, Z_wabsw=-400, m_w=400, m_uq=100
    # u=2, w=0.5 : a = (-80*2*0.5 - 400*0.25)/400 = (-80 - 100)/400 = -0.45 ; b = -200/400 = -0.5
    (2.0, 0.5, -0.45, -0.5),
    # u=2, w=-0.5: w|w| = -0.25 so a = (80 + 100)/400 = +0.45 (odd in w: drag opposes w) ; b = -0.5
    (2.0, -0.5, 0.45, -0.5),
    # u=-1, w=0.5: a = (40 - 100)/400 = -0.15 ; b = +100/400 = 0.25
    (-1.0, 0.5, -0.15, 0.25),
    # w = 0: no heave force from the water; only the u q coupling remains: b = -100*3/400 = -0.75
    (3.0, 0.0, 0.0, -0.75),
])
def test_heave_terms_split(u, w, expected_a, expected_b):
    a, b = model.heave_terms(u, w, P.m_w, P.m_uq, P.Z_uw, P.Z_wabsw)
    np.testing.assert_allclose((a, b), (expected_a, expected_b), **EXACT)


@pytest.mark.parametrize("q", [-0.4, 0.0, 0.2, 1.5])
def test_heave_accel_is_affine_in_q(q):
    # w_dot = a + b q with a = -0.45, b = -0.5 at u=2, w=0.5 (table above): e.g. q=0.2 -> -0.55
    np.testing.assert_allclose(dynamics.heave_accel(2.0, 0.5, q, P), -0.45 - 0.5 * q, **EXACT)


# --------------------------------------------------------------------------- surge, E3
@pytest.mark.parametrize("u, w, q, X, expected", [
    # d_u = X_uu u|u| + X_ww w^2 + X_qq q^2 + m_wq w q
    #     = -2*2*2 - 3*0.25 - 5*0.04 + 10*0.5*0.2 = -8 - 0.75 - 0.2 + 1 = -7.95 ; (10 - 7.95)/100 = 0.0205
    (2.0, 0.5, 0.2, 10.0, 0.0205),
    # forward speed, nothing else: drag -2*2*|2| = -8 N -> u_dot = -0.08
    (2.0, 0.0, 0.0, 0.0, -0.08),
    # reversed speed: u|u| = -4 so drag is +8 N, a FORWARD force that opposes the reversal -> +0.08.
    # (With the paper's X_uu u^2 it would be -8 N, pushing the vehicle further backwards: E3.)
    (-2.0, 0.0, 0.0, 0.0, 0.08),
    # pure thrust: X/m_u = 50/100
    (0.0, 0.0, 0.0, 50.0, 0.5),
])
def test_surge_accel_hand_values(u, w, q, X, expected):
    np.testing.assert_allclose(dynamics.surge_accel(u, w, q, X, P), expected, **EXACT)


def test_surge_drag_opposes_motion_for_default_plant():
    """The true plant's drag decelerates in both directions (X_uu u|u| with X_uu < 0): at u = 1 m/s
    and nothing else, u_dot = X_uu / m_u = -4.8931 / 164.8819 = -0.0296763 m/s2 (Table 2)."""
    p = PlantParams()
    assert dynamics.surge_accel(1.0, 0.0, 0.0, 0.0, p) < 0.0
    np.testing.assert_allclose(dynamics.surge_accel(1.0, 0.0, 0.0, 0.0, p), -4.8931 / 164.8819, rtol=1e-15, atol=0.0)
    assert dynamics.surge_accel(-1.0, 0.0, 0.0, 0.0, p) > 0.0
    np.testing.assert_allclose(dynamics.surge_accel(-1.0, 0.0, 0.0, 0.0, p),
                               -dynamics.surge_accel(1.0, 0.0, 0.0, 0.0, p), rtol=1e-15, atol=0.0)


# --------------------------------------------------------------------------- pitch, E3
@pytest.mark.parametrize("u, w, q, M, expected_dq, expected_qdot", [
    # u=2, w=0.5, q=0.2:
    #   M_qabsq q|q| = -100*0.04 = -4 ; M_uq u q = -20*0.4 = -8 ; M_ww w^2 = 3*0.25 = 0.75
    #   M_uw u w = -120*1 = -120 ; M_uabsw u|w| = 4*1 = 4 ; M_wabsq w|q| = -6*0.1 = -0.6
    #   M_wabsw w|w| = -16*0.25 = -4  ->  d_q = -131.85 ; q_dot = (50 - 131.85)/100 = -0.8185
    (2.0, 0.5, 0.2, 50.0, -131.85, -0.8185),
    # flip w and q: the odd terms (-4, -8, -120, -0.6, -4; sum -136.6) change sign, the even ones
    # (M_ww w^2 = 0.75, M_uabsw u|w| = 4) do not: d_q = 136.6 + 4.75 = 141.35 ; q_dot = 191.35/100
    (2.0, -0.5, -0.2, 50.0, 141.35, 1.9135),
    # pure rotation: only M_qabsq q|q| = -100*0.25 = -25 damps it ; q_dot = (0 - 25)/100
    (0.0, 0.0, 0.5, 0.0, -25.0, -0.25),
    # pure moment: q_dot = M/m_q = 30/100
    (0.0, 0.0, 0.0, 30.0, 0.0, 0.3),
])
def test_pitch_terms_hand_values(u, w, q, M, expected_dq, expected_qdot):
    np.testing.assert_allclose(model.pitch_damping(u, w, q, P.M_qabsq, P.M_uq, P.M_ww, P.M_uw, P.M_uabsw, P.M_wabsq, P.M_wabsw), expected_dq, **EXACT)
    np.testing.assert_allclose(dynamics.pitch_accel(u, w, q, M, P), expected_qdot, **EXACT)


# --------------------------------------------------------------------------- derivatives
def test_derivatives_assembles_the_six_equations():
    # state (x, z, theta, u, w, q) = (1, 2, 0, 2, 0.5, 0.2), X = 10, M = 50; values from the tables above:
    # (x_dot, z_dot, theta_dot) = (2.0707107, 0.5707107, 0.2), u_dot = 0.0205, w_dot = -0.55, q_dot = -0.8185
    d = dynamics.derivatives((1.0, 2.0, 0.0, 2.0, 0.5, 0.2), 10.0, 50.0, P)
    np.testing.assert_allclose(d, (2.0 + C45, 0.5 + C45, 0.2, 0.0205, -0.55, -0.8185), **EXACT)


def test_derivatives_current_override():
    # V_c = 0 overrides p.V_c = 0.1: x_dot = 2, z_dot = 0.5 (theta = 0)
    d = dynamics.derivatives((1.0, 2.0, 0.0, 2.0, 0.5, 0.2), 10.0, 50.0, P, V_c=0.0)
    np.testing.assert_allclose(d[:2], (2.0, 0.5), **EXACT)
    # theta_c = pi/2 (current straight down): x_dot = 2 + 0.1*cos(pi/2) = 2, z_dot = 0.5 + 0.1
    d = dynamics.derivatives((1.0, 2.0, 0.0, 2.0, 0.5, 0.2), 10.0, 50.0, P, theta_c=math.pi / 2)
    np.testing.assert_allclose(d[:2], (2.0, 0.6), **EXACT)


# --------------------------------------------------------------------------- RK4, integrate
Y0 = (0.0, 10.0, 0.2, 1.0, 0.1, 0.05)   # u, w, q > 0 and stay > 0 over 1 s: no |.| kink crossed
X0, M0, T = 10.0, 5.0, 1.0


def _rhs(t, y):
    return dynamics.derivatives(y, X0, M0, PlantParams())


@pytest.fixture(scope="module")
def reference_solution():
    sol = solve_ivp(_rhs, (0.0, T), Y0, method="DOP853", rtol=1e-13, atol=1e-14, dense_output=True)
    ts = np.linspace(0.0, T, 201)
    ys = sol.sol(ts)
    assert np.all(ys[3:6] > 0.0), "precondition: the test case must stay on one side of every |.| kink"
    return sol.y[:, -1]


def test_rk4_global_error_is_fourth_order(reference_solution):
    p = PlantParams()
    errors = []
    for n in (10, 20, 40):
        y = Y0
        for _ in range(n):
            y = dynamics.rk4_step(y, X0, M0, p, T / n)
        errors.append(np.max(np.abs(np.asarray(y) - reference_solution)))
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    # Halving h divides a 4th-order global error by 2^4 = 16 (measured 16.5 and 16.2: the O(h^5)
    # remainder still shows at n = 10).  5 % separates 4th order cleanly from 3rd (8) and 5th (32).
    np.testing.assert_allclose(ratios, [16.0, 16.0], rtol=0.05)
    # (The DOP853 reference at rtol 1e-13 is accurate to ~1e-12, 70x below the smallest error
    # measured, 7e-11; a poorer reference would pull the second ratio away from 16.)


def test_rk4_step_zero_length_is_identity():
    y = dynamics.rk4_step(Y0, X0, M0, PlantParams(), 0.0)
    assert y == Y0

def _fd_state(fun, y, i, h=1e-6):
    yp, ym = list(y), list(y)
    yp[i] += h
    ym[i] -= h
    return (np.array(fun(yp)) - np.array(fun(ym))) / (2 * h)


def test_derivatives_on_dual_speeds():
    """The module promises that its functions accept the Duals of auvcore.dual (the law
    uses heave_terms that way).  derivatives() with u, w, q seeded: value = the float result,
    tangents = central differences (h = 1e-6: FD error ~1e-12 on these O(1) states)."""
    p = PlantParams()
    y = list(Y0)
    yd = y[:3] + [Dual(y[3], 1.0, 0.0), Dual(y[4], 0.0, 1.0), Dual(y[5], 1.0, 1.0)]
    r = dynamics.derivatives(yd, X0, M0, p)
    f = lambda yy: dynamics.derivatives(yy, X0, M0, p)
    # Dual / float multiplies by the reciprocal, so values agree to an ulp, not bit for bit
    np.testing.assert_allclose([dual_value(v) for v in r], f(y), rtol=1e-15, atol=0)
    tangent_a = _fd_state(f, y, 3) + _fd_state(f, y, 5)
    tangent_b = _fd_state(f, y, 4) + _fd_state(f, y, 5)
    np.testing.assert_allclose([v.a if isinstance(v, Dual) else 0.0 for v in r], tangent_a, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose([v.b if isinstance(v, Dual) else 0.0 for v in r], tangent_b, rtol=1e-7, atol=1e-9)


def test_rk4_step_on_dual_numbers():
    """rk4_step's docstring: 'any other number type (e.g. a Dual) takes the generic path'.  One
    step with the surge speed seeded gives the float step's value and the FD sensitivity."""
    p = PlantParams()
    y = list(Y0)
    yd = list(y)
    yd[3] = Dual(y[3], 1.0, 0.0)
    r = dynamics.rk4_step(yd, X0, M0, p, 0.05)
    f = lambda yy: dynamics.rk4_step(yy, X0, M0, p, 0.05)
    np.testing.assert_allclose([dual_value(v) for v in r], f(y), rtol=1e-15, atol=0)   # ulp, as above
    np.testing.assert_allclose([v.a if isinstance(v, Dual) else 0.0 for v in r], _fd_state(f, y, 3),
                               rtol=1e-7, atol=1e-9)


def test_kinematics_accepts_a_dual_pitch():
    """Same promise for the pitch angle (module docstring: 'they also accept the dual numbers').
    d/dtheta of (x_dot, z_dot) at theta = 0.1, u = 1, w = 0.2: (-u sin - w cos, u cos - w sin)."""
    xd, zd, _ = model.kinematics(Dual(0.1, 1.0, 0.0), 1.0, 0.2, 0.0, 0.1, 0.5)
    np.testing.assert_allclose((xd.a, zd.a), (-math.sin(0.1) - 0.2 * math.cos(0.1),
                                              math.cos(0.1) - 0.2 * math.sin(0.1)), rtol=1e-15)


@pytest.mark.parametrize("h, max_substep, n_expected", [
    (0.005, 0.005, 1),          # h = max_substep: one step
    (0.001, 0.005, 1),          # shorter than max_substep: one step
    (0.01, 0.005, 2),           # 0.01/0.005 = 2 exactly
    (0.012, 0.005, 3),          # ceil(2.4) = 3
    (0.015, 0.005, 3),          # 0.015/0.005 = 2.9999999999999996 in floats: still 3
    (0.0150001, 0.005, 4),      # ceil(3.00002) = 4
    (0.005 * (1 + 1e-12), 0.005, 1),   # within the 1e-9 fuzz: no extra substep for a rounding excess
    (0.1, 0.005, 20),
    (0.3, 0.1, 3),              # 0.3/0.1 = 2.9999999999999996: 3
    (0.7, 0.1, 7),              # 0.7/0.1 = 6.999999999999999: 7
])
def test_integrate_substep_count(monkeypatch, h, max_substep, n_expected):
    p = replace_checked(PlantParams(), max_substep=max_substep)
    calls = []
    real = dynamics.rk4_step

    def counting(state, X, M, pp, dt, V_c=None, theta_c=None):
        calls.append(dt)
        return real(state, X, M, pp, dt, V_c, theta_c)

    monkeypatch.setattr(dynamics, "rk4_step", counting)
    y = dynamics.integrate(Y0, X0, M0, p, h)
    monkeypatch.undo()
    assert len(calls) == n_expected
    # equal substeps h/n that add up to h (to rounding)
    np.testing.assert_allclose(calls, [h / n_expected] * n_expected, rtol=1e-15, atol=0.0)
    # and the result is exactly n successive RK4 steps of h/n (same arithmetic, bit for bit)
    y_ref = Y0
    for _ in range(n_expected):
        y_ref = dynamics.rk4_step(y_ref, X0, M0, p, h / n_expected)
    assert y == y_ref


# --------------------------------------------------------------------------- spec.check
@pytest.mark.parametrize("name, value, bound", [
    ("m_u", -1, "> 0.0"),                       # the example of the issue: a negative mass
    ("m_u", 0.0, "> 0.0"),                      # exclusive bound: 0 itself is refused
    ("m_q", -5.0, "> 0.0"),
    ("X_uu", 100.0, "<= 0.0"),                  # Table 2's sign: drag that pushes forward (E13)
    ("Z_wabsw", 1.0, "<= 0.0"),
    ("V_c", 6.0, ">= 0.0 and <= 5.0"),
    ("V_c", -0.1, ">= 0.0 and <= 5.0"),
    ("theta0", 4.0, f">= {-math.pi!r} and <= {math.pi!r}"),
    ("max_substep", 0.0, ">= 1e-06 and <= 1.0"),
    ("m_q", math.nan, "finite"),
    ("m_w", math.inf, "finite"),
    ("m_u", "heavy", "a number"),
])
def test_check_names_parameter_value_and_bound(name, value, bound):
    bad = dataclasses.replace(PlantParams(), **{name: value})
    with pytest.raises(ParameterError) as info:
        check(bad)
    err = info.value
    assert (err.name, err.bound, err.owner) == (name, bound, "PlantParams")
    assert err.value is value
    assert str(err) == f"parameter PlantParams.{name} = {value!r} violates bound {bound}"
    assert isinstance(err, ValueError)


def test_replace_checked_refuses_the_issue_example():
    with pytest.raises(ParameterError, match=r"m_u = -1 violates bound > 0\.0"):
        replace_checked(PlantParams(), m_u=-1)


@pytest.mark.parametrize("name, value", [
    ("X_uu", 0.0),           # inclusive max
    ("max_substep", 1e-6),   # inclusive min
    ("V_c", 5.0),
    ("theta0", -math.pi),
])
def test_check_accepts_values_on_inclusive_bounds(name, value):
    p = replace_checked(PlantParams(), **{name: value})
    assert getattr(p, name) == value
    assert check(p) is p


def test_replace_checked_unknown_name():
    with pytest.raises(KeyError, match="PlantParams has no parameter"):
        replace_checked(PlantParams(), m_uu=1.0)


def test_defaults_pass_their_own_checks():
    """check returns the object it was given when every bound holds (it raises otherwise)."""
    for p in (PlantParams(), ControllerParams()):
        assert check(p) is p


@pytest.mark.parametrize("changes, name, bound_fragment", [
    (dict(u_d=0.05), "u_d", "> u_min = 0.1"),
    (dict(u_d=0.5, V_c=0.6), "u_d", "> V_c = 0.6"),
    (dict(m_q_hat0=0.5), "m_q_hat0", ">= m_min = 1.0"),
    (dict(m_u_hat0=-190.64), "m_u_hat0", ">= m_min = 1.0"),
    (dict(path=3), "path", "a string"),
    (dict(adapt=2), "adapt", "a boolean"),
    (dict(k5=0.0), "k5", "> 0.0"),
])
def test_controller_relations_raise_parameter_error(changes, name, bound_fragment):
    bad = dataclasses.replace(ControllerParams(), **changes)
    with pytest.raises(ParameterError) as info:
        check(bad)
    assert info.value.name == name
    assert bound_fragment in info.value.bound
    assert name in str(info.value) and "ControllerParams" in str(info.value)
