"""The adaptive law (fmu_controller.law): approach angle, exact q_d_dot, angle error, Lyapunov derivative.

The decisive checks are numerical derivatives along the closed-loop vector
field ``f = harness.engines.monolithic.closed_loop_rhs`` (plant + target + estimates):

* q_d_dot returned by the law must equal d q_d / dt along f (ERRATA E9), and
* d V3 / dt along f must equal ``lyapunov_V3_dot_formula`` (<= 0): the
  derivation of section 6 of docs/EQUATIONS.md is right only if this holds at
  arbitrary states, not just along a converging run.

Both use the fourth-order central difference
    (8 [g(y + h f) - g(y - h f)] - [g(y + 2h f) - g(y - 2h f)]) / (12 h),  h = 1e-5 s,
whose truncation error is O(h^4) (~1e-20 |g^(5)|) and whose rounding error is about
1.5 * 4e-16 |g| / h = 6e-11 |g|.  Tolerances:

* q_d_dot: rtol 1e-6, atol 1e-9.  With a correct derivative the worst relative disagreement
  measured over all states used here is 3e-8, so the margin is 30.
* dV3/dt: rtol 1e-6 plus atol 1e-9 |V3|.  V3 holds the parameter-error terms (~400 here)
  while dV3/dt near convergence is ~0.02, so the rounding term 6e-11 |V3| dominates there;
  1e-9 |V3| is 15 times that.  With a correct law (the b tangent of w_dot being
  d w_dot/du = (Z_uw w - m_uq q)/m_w) the worst disagreement measured is 6e-7 relative /
  2.6e-8 absolute at |V3| = 435.
"""
import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auvcore.frame import errors_in_frame, wrap_angle
from fmu_controller import law
from auvcore.dual import Dual
from harness.engines.monolithic import (closed_loop_rhs, controller_path, lyapunov_V3, lyapunov_V3_dot_formula,
                                simulate_monolithic, true_theta)
from harness.scenario import load_scenario

SCENARIOS = {name: load_scenario(name) for name in ("slope", "sine")}
H_T = 1e-5          # s, time step of the central differences along the vector field
DERIV_TOL = dict(rtol=1e-6, atol=1e-9)   # see the module docstring
HYP = settings(max_examples=300, deadline=None, database=None)   # no example database on disk


def fd4(g, y, fy, h=H_T):
    """Fourth-order central difference of g along the direction fy."""
    return (8.0 * (g(y + h * fy) - g(y - h * fy)) - (g(y + 2 * h * fy) - g(y - 2 * h * fy))) / (12.0 * h)


class Loop:
    """The closed loop of one scenario: vector field, law evaluation and V3 on a state vector y."""

    def __init__(self, name, controller=None, plant=None):
        sc = SCENARIOS[name]
        self.pp = plant if plant is not None else sc.plant
        self.cp = controller if controller is not None else sc.controller
        self.path = controller_path(self.cp)
        self.rhs = closed_loop_rhs(self.pp, self.cp, self.path)

    def f(self, y):
        return np.array(self.rhs(0.0, y), dtype=float)

    def out(self, y):
        return law.evaluate(tuple(y[:6]), y[6], tuple(y[7:]), self.cp, self.path)

    def V3(self, y):
        return lyapunov_V3(self.out(y), y[7:], self.pp, self.cp)


LOOPS = {name: Loop(name) for name in SCENARIOS}


def random_states(loop, seed, n):
    """States near the path with every error nonzero: |x_F|, |z_F| <= 5 m, theta in [-1, 1] rad,
    u in [0.3, 1.5] m/s (so z1 = u - u_d != 0), |w| in [0.02, 0.3] m/s (away from the w|w| kink),
    |q| <= 0.5 rad/s, estimates 0.5..1.5 x Table 2 (m_u_hat >= 95 kg, m_q_hat >= 50 kg.m2: far above
    m_min = 1, the projection is inactive).  States with sigma near its floor or |e| near pi
    (where the representative of e jumps) are redrawn."""
    rng = np.random.default_rng(seed)
    th0 = np.array(loop.cp.theta_hat0())
    out = []
    while len(out) < n:
        s = rng.uniform(0.0, loop.path.length)
        xp, zp, _, _, _ = loop.path.frame(s)
        w = rng.uniform(0.02, 0.3) * rng.choice([-1.0, 1.0])
        y = np.array([xp + rng.uniform(-5, 5), zp + rng.uniform(-5, 5), rng.uniform(-1, 1),
                      rng.uniform(0.3, 1.5), w, rng.uniform(-0.5, 0.5), s, *(th0 * rng.uniform(0.5, 1.5, 13))])
        o = loop.out(y)
        if o.sigma > 2 * loop.cp.sigma_min and abs(o.theta_err) < 2.5:
            out.append(y)
    return out


@pytest.fixture(scope="module")
def slope_transient():
    """The first 40 s of the slope run (entry transient and tube entry at ~21 s): ~2 s of compute."""
    sc = SCENARIOS["slope"]
    return simulate_monolithic(sc.plant, sc.controller, 40.0)


SAMPLE_TIMES = [0.0, 0.5, 1.0, 2.0, 5.0, 10.0, 15.0, 20.0, 30.0, 40.0]


def sampled_state(run, t):
    j = int(round(t / 0.05))
    assert abs(run.t[j] - t) < 1e-9
    return run.y[:, j].copy()


# --------------------------------------------------------------------------- approach angle (E4)
GAINS = [pytest.param(50.0, 100.0, id="slope k0=50"), pytest.param(35.0, 100.0, id="sine k0=35")]


def _check_delta(z, k0, eps):
    d, _ = law.approach_angle(z, k0, eps)
    bound = math.atan(k0 / (2.0 * math.sqrt(eps)))
    assert math.isfinite(d)
    assert abs(d) <= bound + 4e-16            # attained at |z_F| = sqrt(eps); 4e-16 = 2 ulp of rounding
    if z == 0.0:
        assert d == 0.0
    else:
        # z_F sin(delta) < 0, tested on the signs: the product itself underflows to 0 for |z_F| < 1e-154
        sd = math.sin(d)
        assert sd != 0.0 and math.copysign(1.0, sd) == -math.copysign(1.0, z)
        if abs(z) > 1e-100:
            assert z * sd < 0.0


@pytest.mark.parametrize("k0, eps", GAINS)
@pytest.mark.parametrize("z", [-1e6, -47.9, -10.0, -2.09, -1.0, -1e-3, 0.0, 1e-3, 1.0, 2.09, 3.14, 10.0, 31.9,
                               47.9, 1e6])
def test_approach_angle_defined_and_bounded(z, k0, eps):
    # the listed |z_F| include the ranges where the paper's arcsin has no value (2.09..47.9 m, 3.14..31.9 m)
    _check_delta(z, k0, eps)


@pytest.mark.parametrize("k0, eps", GAINS)
@HYP
@given(z=st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_subnormal=False))
def test_approach_angle_property(k0, eps, z):
    _check_delta(z, k0, eps)


@pytest.mark.parametrize("k0, eps, bound_deg", [(50.0, 100.0, 68.1986), (35.0, 100.0, 60.2551)])
def test_approach_angle_bound_is_attained(k0, eps, bound_deg):
    # |delta| = atan(k0 / (2 sqrt eps)) at z_F = +-sqrt(eps) = 10 m: atan(2.5) = 68.1986 deg,
    # atan(1.75) = 60.2551 deg (ERRATA E4).  1e-4 deg: the 6-digit rounding of those numbers.
    np.testing.assert_allclose(math.degrees(law.approach_angle(10.0, k0, eps)[0]), -bound_deg, atol=1e-4, rtol=0)
    np.testing.assert_allclose(math.degrees(law.approach_angle(-10.0, k0, eps)[0]), bound_deg, atol=1e-4, rtol=0)


@pytest.mark.parametrize("k0, eps", GAINS)
def test_approach_angle_slope_at_the_path(k0, eps):
    # d delta/dz_F at 0 = -k0/eps, the same as the paper's arcsin(-k0 z/(z^2+eps)) (E4)
    d, slope = law.approach_angle(Dual(0.0, 1.0, 0.0), k0, eps)
    np.testing.assert_allclose(d.a, -k0 / eps, rtol=1e-15)
    np.testing.assert_allclose(slope.v, -k0 / eps, rtol=1e-15)     # the returned d delta/dz_F, the same
    # and both derivatives match a central difference away from 0 (FD error ~1e-11 here)
    for z in (-7.0, 3.0, 25.0):
        fd = (law.approach_angle(z + 1e-5, k0, eps)[0] - law.approach_angle(z - 1e-5, k0, eps)[0]) / 2e-5
        dz, slope = law.approach_angle(Dual(z, 1.0, 0.0), k0, eps)
        np.testing.assert_allclose(dz.a, fd, rtol=1e-8, atol=1e-11)
        np.testing.assert_allclose(law.approach_angle(z, k0, eps)[1], fd, rtol=1e-8, atol=1e-11)


# --------------------------------------------------------------------------- initial values (E4, E16, E17)
def test_slope_initial_values():
    loop = LOOPS["slope"]
    pp, cp = loop.pp, loop.cp
    o = law.evaluate((pp.x0, pp.z0, pp.theta0, pp.u0, pp.w0, pp.q0), cp.s0, cp.theta_hat0(), cp, loop.path)
    # By hand: the path at s = 0 is (0, 35), nearly flat, so z_F = 40 - 35 = 5 m and
    # k0 z_F/(z_F^2 + eps) = 250/125 = 2: the paper's arcsin(-2) is undefined (E4); delta = atan(-2) = -63.435 deg.
    # Nominal ground velocity (u_d = 1, w = 0, current 0.1 at 45 deg) at pitch 60 deg nose-down:
    # (cos 60 + 0.0707, sin 60 + 0.0707) = (0.57071, 0.93673) -> chi = 58.648 deg; e = 122.083 deg = 2.13075.
    # The 0.7 m fillet at x = 20 tilts the frame by 2.3e-5 rad: hence 1e-4 rad/m on the hand values.
    np.testing.assert_allclose(o.z_F, 5.0, atol=1e-4, rtol=0)
    np.testing.assert_allclose(o.delta, math.atan(-2.0), atol=1e-4, rtol=0)
    np.testing.assert_allclose(o.theta_err, 2.13075, atol=1e-4, rtol=0)
    # ERRATA E17/E16: e(0) ~ 122 deg = 2.1308 rad (4 decimals) and q_d(0) ~ -4.25 rad/s (3 figures)
    np.testing.assert_allclose(o.theta_err, 2.1308, atol=1e-4, rtol=0)
    np.testing.assert_allclose(o.q_d, -4.25, atol=5e-3, rtol=0)


def test_sine_initial_approach_argument():
    # E4: the sine start has arcsin argument +1.63.  By hand: the path tangent at x = 0 has slope
    # 10*0.02 = 0.2, theta_F = -atan(0.2); the vehicle 15 m above (0, 0) has z_F = -15 cos(atan 0.2)
    # = -14.7087 m, so k0 |z_F| / (z_F^2 + eps) = 35*14.7087/316.35 = 1.6273.
    loop = LOOPS["sine"]
    pp, cp = loop.pp, loop.cp
    o = law.evaluate((pp.x0, pp.z0, pp.theta0, pp.u0, pp.w0, pp.q0), cp.s0, cp.theta_hat0(), cp, loop.path)
    np.testing.assert_allclose(o.z_F, -15.0 / math.sqrt(1.04), rtol=1e-9)   # closed form, rounding only
    np.testing.assert_allclose(-cp.k0 * o.z_F / (o.z_F ** 2 + cp.eps), 1.6273, atol=1e-4)
    np.testing.assert_allclose(o.delta, math.atan(1.6273), atol=1e-4)


# --------------------------------------------------------------------------- q_d_dot (E9)
def _assert_qd_dot(loop, y, label):
    fy = loop.f(y)
    fd = fd4(lambda yy: loop.out(yy).q_d, y, fy)
    np.testing.assert_allclose(loop.out(y).q_d_dot, fd, err_msg=label, **DERIV_TOL)


@pytest.mark.parametrize("t", SAMPLE_TIMES)
def test_qd_dot_along_slope_run(slope_transient, t):
    _assert_qd_dot(LOOPS["slope"], sampled_state(slope_transient, t), f"slope run t={t}")


@pytest.mark.parametrize("name", sorted(SCENARIOS))
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_qd_dot_at_random_states(name, seed):
    loop = LOOPS[name]
    for k, y in enumerate(random_states(loop, seed, 4)):
        _assert_qd_dot(loop, y, f"{name} seed={seed} #{k}")


# --------------------------------------------------------------------------- angle error e
@HYP
@given(theta=st.floats(-50.0, 50.0), s=st.floats(-10.0, 210.0), dx=st.floats(-30.0, 30.0),
       dz=st.floats(-30.0, 30.0), u=st.floats(-0.5, 2.0), w=st.floats(-1.0, 1.0), q=st.floats(-2.0, 2.0))
def test_theta_error_in_half_open_interval(theta, s, dx, dz, u, w, q):
    loop = LOOPS["slope"]
    xp, zp, _, _, _ = loop.path.frame(s)
    o = law.evaluate((xp + dx, zp + dz, theta, u, w, q), s, loop.cp.theta_hat0(), loop.cp, loop.path)
    assert -math.pi < o.theta_err <= math.pi
    # and it is chi - delta up to a multiple of 2 pi (rounding of |theta| <= 50: 1e-14)
    assert abs(wrap_angle(o.theta_err - (o.chi - o.delta))) < 1e-12
    assert all(math.isfinite(v) for v in (o.X, o.M, o.q_d, o.q_d_dot, o.s_dot))


@pytest.mark.parametrize("a, expected", [(math.pi, math.pi), (-math.pi, math.pi), (3 * math.pi, math.pi),
                                         (0.5 + 2 * math.pi, 0.5), (-0.5 - 4 * math.pi, -0.5), (0.0, 0.0)])
def test_wrap_angle(a, expected):
    np.testing.assert_allclose(wrap_angle(a), expected, rtol=0, atol=1e-14)   # fmod rounding of 4 pi
    assert -math.pi < wrap_angle(a) <= math.pi


# --------------------------------------------------------------------------- e == 0 (E6)
def _state_with_zero_error(loop):
    """Bisect the pitch so that chi == delta exactly in floating point (e == 0.0)."""
    s = 5.0                                            # on the first, flat segment of the slope path
    xp, zp, _, _, _ = loop.path.frame(s)
    th_hat = loop.cp.theta_hat0()

    def y_of(theta):
        return np.array([xp, zp + 2.0, theta, 0.9, 0.05, 0.01, s, *th_hat])   # z_F ~ 2 m below the path

    lo, hi = -1.0, 1.0
    assert loop.out(y_of(lo)).theta_err < 0.0 < loop.out(y_of(hi)).theta_err
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        e = loop.out(y_of(mid)).theta_err
        if e == 0.0 or mid in (lo, hi):
            break
        lo, hi = (lo, mid) if e > 0.0 else (mid, hi)
    return y_of(mid), y_of


def test_divided_difference_finite_at_zero_error():
    loop = LOOPS["slope"]
    y, y_of = _state_with_zero_error(loop)
    o = loop.out(y)
    assert o.theta_err == 0.0 and o.chi == o.delta            # precondition: exactly the 0/0 case of eq (9)/(12)
    assert o.z_F > 1.9                                # the divided difference is multiplied by z_F != 0
    assert all(math.isfinite(v) for v in (o.X, o.M, o.q_d, o.q_d_dot, o.sigma, *o.theta_hat_dot))
    # continuous through e = 0: q_d at pitches +-1e-7 rad either side (e ~ -+1e-7) brackets q_d(0)
    # to first order: |mean - q_d(0)| = O(dtheta^2) ~ 1e-14 (times |q_d''| ~ 10): 1e-10
    plus, minus = loop.out(y_of(y[2] + 1e-7)), loop.out(y_of(y[2] - 1e-7))
    assert plus.theta_err > 0.0 > minus.theta_err
    np.testing.assert_allclose(0.5 * (plus.q_d + minus.q_d), o.q_d, rtol=0, atol=1e-10)
    # and q_d_dot there is still the exact derivative (the stencil straddles e = 0 on the Taylor branch)
    _assert_qd_dot(loop, y, "e == 0")


# --------------------------------------------------------------------------- Lyapunov derivative
def _assert_V3_dot(loop, y, label):
    o = loop.out(y)
    assert o.sigma >= loop.cp.sigma_min and min(y[7], y[8]) > 10 * loop.cp.m_min, "formula's preconditions"
    fd = fd4(loop.V3, y, loop.f(y))
    formula = lyapunov_V3_dot_formula(o, loop.cp)
    atol = 1e-9 * abs(loop.V3(y))                      # rounding of V3 in the stencil, see the docstring
    assert formula <= 0.0
    np.testing.assert_allclose(fd, formula, rtol=DERIV_TOL["rtol"], atol=atol,
                               err_msg=f"{label}: dV3/dt (FD) vs formula; z1={o.z1:.3g} w={y[4]:.3g} e={o.theta_err:.3g}")
    assert fd <= atol


@pytest.mark.parametrize("t", SAMPLE_TIMES)   # m_q_hat >= 29 kg.m2 at all of these: projection inactive
def test_V3_dot_along_slope_run(slope_transient, t):
    y = sampled_state(slope_transient, t)
    _assert_V3_dot(LOOPS["slope"], y, f"slope run t={t}")


@pytest.mark.parametrize("name", sorted(SCENARIOS))
@pytest.mark.parametrize("seed", [11, 12, 13])
def test_V3_dot_at_random_states(name, seed):
    loop = LOOPS[name]
    for k, y in enumerate(random_states(loop, seed, 4)):
        _assert_V3_dot(loop, y, f"{name} seed={seed} #{k}")


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_V3_dot_at_nominal_surge(name):
    """Same check with u = u_d (z1 = 0): isolates the z1 cross terms from the rest of the derivation."""
    loop = LOOPS[name]
    for k, y in enumerate(random_states(loop, 21, 6)):
        y[3] = loop.cp.u_d
        _assert_V3_dot(loop, y, f"{name} u=u_d #{k}")


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_V3_dot_without_adaptation_and_true_parameters(name):
    """With the estimates equal to the true values and adaptation off, V3 = V2 and the same identity holds."""
    base = LOOPS[name]
    loop = Loop(name, dataclasses.replace(base.cp, adapt=False))
    for k, y in enumerate(random_states(loop, 31, 4)):
        y[7:] = true_theta(loop.pp)
        _assert_V3_dot(loop, y, f"{name} known parameters #{k}")


# --------------------------------------------------------------------------- known physics (EQUATIONS 19.4)
def _weighted_loop(name):
    """The plant with the weight and the net buoyancy of a REMUS-class vehicle at 160 kg (z_G: W z_G =
    53.5 N.m/rad; B - W = 0.75 lbf scaled by lambda^3 = 17.5 N), the law told both exactly."""
    from auvcore.model import GRAVITY, LAMBDA
    from fmu_plant.params import MASS
    sc = SCENARIOS[name]
    pp = dataclasses.replace(sc.plant, z_G=0.0341, B_minus_W=0.75 * 4.44822162 * LAMBDA ** 3)
    cp = dataclasses.replace(sc.controller, W_zG_known=MASS * GRAVITY * pp.z_G, B_minus_W_known=pp.B_minus_W)
    return Loop(name, cp, pp)


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_known_weight_and_buoyancy_keep_qd_dot_exact_and_the_V3_identity(name):
    """With the restoring terms in the plant and known exactly to the law (feed-forward in X and M, the
    buoyancy in the known heave model), q_d_dot is still the exact derivative along the closed loop and
    dV3/dt is still the formula of section 6: the terms cancel (EQUATIONS 19.4)."""
    loop = _weighted_loop(name)
    for k, y in enumerate(random_states(loop, 41, 4)):
        _assert_qd_dot(loop, y, f"{name} weighted #{k}")
        _assert_V3_dot(loop, y, f"{name} weighted #{k}")


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_unknown_weight_and_buoyancy_break_the_V3_identity(name):
    """The same plant with the law told nothing: dV3/dt leaves the formula by the unmodelled terms, so the
    identity above is not vacuous."""
    weighted = _weighted_loop(name)
    loop = Loop(name, SCENARIOS[name].controller, weighted.pp)
    y = random_states(loop, 41, 1)[0]
    o = loop.out(y)
    fd = fd4(loop.V3, y, loop.f(y))
    assert abs(fd - lyapunov_V3_dot_formula(o, loop.cp)) > 1e-3 * (1.0 + abs(fd))


# --------------------------------------------------------------------------- every branch of evaluate
def _identity_cases():
    """(label, loop, y) covering every branch of the law: both scenarios, w > 0, w < 0, w == 0,
    e on the sin/x and on the Taylor branch of sinc (e == 0), e wrapped by +-2 pi, sigma on its floor,
    the projection active, adaptation off, and a state past the end of the path."""
    cases = []
    for name in sorted(SCENARIOS):
        for k, y in enumerate(random_states(LOOPS[name], 41, 5)):
            cases.append((f"{name} random #{k}", LOOPS[name], y))
    slope = LOOPS["slope"]
    y0, _ = _state_with_zero_error(slope)
    cases.append(("e == 0", slope, y0))
    for label, i, v in [("w == 0", 4, 0.0), ("w < 0", 4, -0.2), ("theta + 2pi: e wraps", 2, y0[2] + 2 * math.pi + 0.5),
                        ("theta - 2pi: e wraps", 2, y0[2] - 2 * math.pi - 0.5), ("past the end", 6, 230.0)]:
        y = y0.copy()
        y[i] = v
        cases.append((label, slope, y))
    y = y0.copy()
    y[7:9] = slope.cp.m_min                      # both mass estimates on the projection floor
    y[5] = 0.15                                  # makes -q_d_dot z2 < 0: m_q_hat's rate is cut (checked below)
    cases.append(("projection", slope, y))
    floor = Loop("slope", dataclasses.replace(slope.cp, m_uq=400.0))   # b(u_d) = -0.97: sigma ~ 0.03 at w = 0
    y = y0.copy()
    y[4] = 0.0
    cases.append(("sigma floor", floor, y))
    cases.append(("no adaptation", Loop("sine", dataclasses.replace(LOOPS["sine"].cp, adapt=False)),
                  random_states(LOOPS["sine"], 42, 1)[0]))
    return cases


IDENTITY_CASES = _identity_cases()


@pytest.mark.parametrize("label, loop, y", IDENTITY_CASES, ids=[c[0] for c in IDENTITY_CASES])
def test_evaluate_runs_the_tested_functions_on_every_branch(label, loop, y):
    """evaluate calls errors_in_frame and approach_angle, so what their tests check is what runs: its
    x_F, z_F and delta equal theirs exactly (==, no tolerance) on every branch case, and every output
    is finite there."""
    args = (tuple(y[:6]), y[6], tuple(y[7:]), loop.cp, loop.path)
    out = law.evaluate(*args)
    xp, zp, th_f, _, _ = loop.path.frame(y[6])
    assert (out.x_F, out.z_F) == errors_in_frame(y[0], y[1], xp, zp, th_f)
    # the law evaluates it on dual numbers, whose division multiplies by the reciprocal: the same value
    # as approach_angle on a Dual, to the last bit (the float division may differ by an ulp)
    assert out.delta == law.approach_angle(Dual(out.z_F), loop.cp.k0, loop.cp.eps)[0].v
    assert out.theta_rel == y[2] + th_f
    for field, v in zip(law.LawOutput._fields, out):
        assert all(math.isfinite(r) for r in v) if isinstance(v, tuple) else math.isfinite(v), field


def test_identity_cases_reach_their_branches():
    """The branch cases above really are what their labels say (else the identity test proves less)."""
    by = {label: loop.out(y) for label, loop, y in IDENTITY_CASES}
    assert by["e == 0"].theta_err == 0.0
    assert by["sigma floor"].sigma < LOOPS["slope"].cp.sigma_min
    assert by["past the end"].path_complete == 1.0
    o = by["projection"]
    assert -o.q_d_dot * o.z2 < 0.0 and o.theta_hat_dot[1] == 0.0    # m_q_hat's negative rate is cut
    assert all(r == 0.0 for r in by["no adaptation"].theta_hat_dot)
    assert any(abs(o.theta_err) >= 2e-3 for o in by.values())      # the sin(x)/x branch of sinc(e/2)
