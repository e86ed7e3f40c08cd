"""Linearised and sampled-data stability analysis (harness.stability).

Layers, as in the rest of the suite:

* the python-control systems against the pure functions they wrap (same
  numbers, same ports, interconnection by name);
* the error coordinates against the inertial closed loop (the frame
  kinematics, the extra zero eigenvalue of the translation along the path);
* operating points (residual < 1e-8), Jacobian cross-check (< 1e-5,
  row-normalised), eigenvalues, margins against an eigenvalue gain scan;
* the sampled-data maps against the Jacobian of the nonlinear macro step of
  the co-simulation (both master orders), and the spectral radius around
  the largest stable step;
* the whole report with the real FMU co-simulation (``fmu_dir`` fixture):
  z_F from a 0.2 m offset within 1 mm of the linear model, and runs at
  0.8x / 1.25x the predicted largest stable step bounded / growing.

Tolerances are stated where they are used, with the measured values they
cover (``pytest -rP`` prints the report numbers).
"""
import dataclasses
import functools
import json
import math

import control as ct
import numpy as np

from auvcore.frame import errors_in_frame
import pytest
import scipy.linalg

from fmu_controller import law
from fmu_controller.ports import MEASURED as CONTROLLER_MEASURED
from fmu_controller.ports import COMMANDS as CONTROLLER_OUTPUTS
from fmu_controller.ports import ESTIMATES as ESTIMATE_OUTPUTS
from auvcore.paths import make_path
from fmu_plant import dynamics
from fmu_plant.ports import INPUTS as PLANT_INPUTS
from fmu_plant.ports import STATES as PLANT_OUTPUTS
from harness import stability as st
from harness.stability.sampled_data import _zoh
from harness.stability.systems import _to_inertial
from harness.scenario import load_scenario

SCENARIOS = ["slope", "sine"]
#: Operating-point residual of the issue (max |d xi/dt|, SI units).
RESIDUAL_TOL = 1e-8
#: Jacobian cross-check of the issue (row-normalised); measured <= 2.1e-6 on every point.
JAC_TOL = 1e-5
#: Linear vs FMU co-simulation z_F from a 0.2 m offset: measured 0.16 mm (slope), 0.11 mm (sine);
#: the difference is the second-order (nonlinear) part of the response, 1 mm = 0.5 % of the offset.
LIN_VS_COSIM_TOL_M = 1e-3


def _freeze(sc, adaptation):
    theta = st.true_estimates(sc.plant) if adaptation == "true" else sc.controller.theta_hat0()
    return st.frozen_controller(sc.controller, theta)


@functools.lru_cache(maxsize=None)
def _linear(name, adaptation="true", theta_F=0.0, c_c=0.0, no_current=False):
    sc = load_scenario(name)
    if no_current:
        sc = sc.replace(plant={"V_c": 0.0}, controller={"V_c": 0.0})
    cp = _freeze(sc, adaptation)
    pt = st.trim(sc.plant, cp, st.FrozenArcPath(theta_F, c_c), adaptation=adaptation,
                 kind="straight" if c_c == 0.0 else "curved")
    return st.linearize_point(pt)


def _points(name):
    return [(p["theta_F"], p["c_c"], p["kind"]) for p in st.analysis_points(load_scenario(name).controller)]


# ---------------------------------------------------------------------------------------------
# python-control systems = the pure functions, with the FMUs' ports
# ---------------------------------------------------------------------------------------------

def test_plant_system_is_dynamics_derivatives():
    pp = load_scenario("slope").plant
    sysd = st.plant_system(pp)
    # the force inputs, named as the FMU's (its thrust inputs T1, T2 belong to the lagged thrusters)
    assert tuple(sysd.input_labels) == ("X", "M") == tuple(n for n in PLANT_INPUTS if n not in ("T1", "T2"))
    assert tuple(sysd.output_labels) == PLANT_OUTPUTS
    rng = np.random.default_rng(1)
    for _ in range(5):
        y = rng.normal(size=6)
        u = rng.normal(size=2) * 10
        np.testing.assert_array_equal(sysd.dynamics(0.0, y, u), dynamics.derivatives(tuple(y), u[0], u[1], pp))
        np.testing.assert_array_equal(sysd.output(0.0, y, u), y)


@pytest.mark.parametrize("adapt", [False, True])
def test_controller_system_is_law_evaluate(adapt):
    sc = load_scenario("sine")
    cp = dataclasses.replace(sc.controller, adapt=adapt)
    path = make_path(cp.path, cp.altitude_d, cp.path_smoothing, cp.sine_end)
    sysd = st.controller_system(cp, path)
    assert tuple(sysd.input_labels) == CONTROLLER_MEASURED
    assert tuple(sysd.output_labels) == CONTROLLER_OUTPUTS
    assert tuple(sysd.state_labels) == ("s",) + (ESTIMATE_OUTPUTS if adapt else ())
    y = (10.0, -3.0, 0.3, 0.8, 0.05, -0.02)
    theta = cp.theta_hat0()
    x = np.array([12.0] + (list(theta) if adapt else []))
    out = law.evaluate(y, 12.0, theta, cp, path)
    np.testing.assert_array_equal(sysd.output(0.0, x, y), [out.X, out.M])
    np.testing.assert_array_equal(sysd.dynamics(0.0, x, y), [out.s_dot] + (list(out.theta_hat_dot) if adapt else []))


def test_closed_loop_connects_by_name_and_keeps_true_and_told_current_apart():
    """interconnect's default would hand one merged params dict (one V_c) to both subsystems."""
    sc = load_scenario("slope").replace(plant={"V_c": 0.3, "theta_c": 0.2})   # told: 0.1 at pi/4
    pp, cp = sc.plant, _freeze(sc, "true")
    path = st.FrozenArcPath(0.1, 0.01)
    cl = st.closed_loop(pp, cp, path)
    assert cl.ninputs == 0 and cl.nstates == 7
    assert tuple(cl.output_labels) == PLANT_OUTPUTS + CONTROLLER_OUTPUTS
    x = np.array([1.0, 0.5, 0.1, 0.9, 0.02, -0.01, 0.7])
    out = law.evaluate(tuple(x[:6]), x[6], cp.theta_hat0(), cp, path)
    expect = list(dynamics.derivatives(tuple(x[:6]), out.X, out.M, pp)) + [out.s_dot]
    np.testing.assert_allclose(cl.dynamics(0.0, x, []), expect, rtol=0, atol=1e-15)
    np.testing.assert_allclose(cl.output(0.0, x, [])[6:], [out.X, out.M], rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", SCENARIOS)
def test_inertial_closed_loop_has_the_error_eigenvalues_plus_the_translation_zero(name):
    """On a straight line, linearising the 7-state inertial loop gives eig(A_err) and one 0 (x, s together)."""
    lin = _linear(name)
    pt = lin.point
    cl = st.closed_loop(pt.pp, pt.cp, pt.path)
    x0 = np.concatenate([pt.inertial_state(0.0), [0.0]])
    A = np.asarray(ct.linearize(cl, x0, [], eps=st.LINEARIZE_EPS).A)
    ev = np.linalg.eigvals(A)
    k = int(np.argmin(np.abs(ev)))
    assert abs(ev[k]) < 1e-6
    rest = np.sort_complex(np.delete(ev, k))
    np.testing.assert_allclose(rest, np.sort_complex(lin.eigenvalues), rtol=1e-5, atol=1e-6)


def test_frame_rates_are_the_time_derivative_of_the_error_coordinates():
    """Eqs (6)-(7) in the error system = d/dt E(y(t), s(t)) along the inertial flow (curved arc, off trim)."""
    sc = load_scenario("slope")
    pp, cp = sc.plant, _freeze(sc, "true")
    path = st.FrozenArcPath(0.3, 0.05)
    loop = st.error_closed_loop(pp, cp, path)
    cl = st.closed_loop(pp, cp, path)
    xi = np.array([0.3, -0.4, 0.1, 0.9, 0.05, 0.02])
    y0 = np.array(_to_inertial(tuple(xi), path, 0.0))
    x0 = np.concatenate([y0, [0.0]])
    f = cl.dynamics(0.0, x0, [])

    def E(x):
        xp, zp, th, _, _ = path.frame(x[6])
        x_F, z_F = errors_in_frame(x[0], x[1], xp, zp, th)
        return np.array([x_F, z_F, x[2] + th, x[3], x[4], x[5]])

    tau = 1e-5
    numeric = (E(x0 + tau * f) - E(x0 - tau * f)) / (2 * tau)
    np.testing.assert_allclose(loop.dynamics(0.0, xi, []), numeric, rtol=1e-8, atol=1e-9)


@pytest.mark.parametrize("name", SCENARIOS)
def test_frozen_arc_matches_the_scenario_path_at_its_points(name):
    """FrozenArcPath has the point's theta_F and c_c, and follows the path to third order nearby."""
    cp = load_scenario(name).controller
    path = make_path(cp.path, cp.altitude_d, cp.path_smoothing, cp.sine_end)
    for p in st.analysis_points(cp)[1:]:
        arc = st.FrozenArcPath(p["theta_F"], p["c_c_path"])
        assert arc.frame(0.0)[2:4] == (p["theta_F"], p["c_c_path"])
        x0, z0, _, _, g = path.frame(p["s"])
        for ds in (-0.5, 0.5):
            xa, za = arc.point(ds)
            xs, zs = path.point(p["s"] + ds)
            # the arc has g_c = 0: the offset is ~ g_c ds^3 / 6 (slope fillets: |g_c| ~ 0.01 1/m2)
            assert math.hypot(xs - x0 - xa, zs - z0 - za) < abs(g) * abs(ds) ** 3 / 6 + 1e-4
        # derivative of the arc's own frame: tangent and curvature
        d = 1e-6
        x1, z1 = arc.point(d)
        x2, z2 = arc.point(-d)
        th = p["theta_F"]
        np.testing.assert_allclose([(x1 - x2) / (2 * d), (z1 - z2) / (2 * d)], [math.cos(th), -math.sin(th)],
                                   atol=1e-8)


def test_analysis_points_of_the_shipped_paths():
    slope = st.analysis_points(load_scenario("slope").controller)
    assert slope[0]["label"] == "straight" and len(slope[0]["also_at_x"]) == 3       # the three level runs
    xs = {p["kind"]: sorted(round(q["x"]) for q in slope[1:] if q["kind"] == p["kind"]) for p in slope[1:]}
    assert xs["straight"] == [40, 125]
    assert xs["curved"] == [20, 60, 100, 150]
    sine = st.analysis_points(load_scenario("sine").controller)
    xs = {k: sorted(q["x"] for q in sine[1:] if q["kind"] == k) for k in ("straight", "curved")}
    # inflections of z = 10 sin(0.02 x) at 0 and 50 pi; curvature extrema at 25 pi and 75 pi
    np.testing.assert_allclose(xs["straight"], [0.0, 50 * math.pi], atol=0.7)
    np.testing.assert_allclose(xs["curved"], [25 * math.pi, 75 * math.pi], atol=0.3)
    assert all(p["c_c"] == 0.0 for p in sine if p["kind"] == "straight")


# ---------------------------------------------------------------------------------------------
# operating points
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("name", SCENARIOS)
@pytest.mark.parametrize("adaptation", ["true", "initial"])
def test_operating_point_residual_at_every_point(name, adaptation):
    for th, c, kind in _points(name):
        pt = _linear(name, adaptation, th, c).point
        assert pt.residual < RESIDUAL_TOL, (th, c)
        f = st.error_closed_loop(pt.pp, pt.cp, pt.path).dynamics(0.0, pt.xi, [])
        assert np.max(np.abs(f)) < RESIDUAL_TOL


@pytest.mark.parametrize("name", SCENARIOS)
def test_straight_trim_with_true_parameters_is_the_bottom_following_equilibrium(name):
    """x_F = z_F = 0, course chi = delta = 0, u = u_d, w = q = 0; theta_rel is the crab angle (E7)."""
    lin = _linear(name)
    pt = lin.point
    x_F, z_F, th_rel, u, w, q = pt.xi
    assert abs(x_F) < 1e-10 and abs(z_F) < 1e-10 and abs(w) < 1e-10 and abs(q) < 1e-10
    assert abs(u - pt.cp.u_d) < 1e-10
    out = law.evaluate(tuple(pt.inertial_state()), 0.0, pt.cp.theta_hat0(), pt.cp, pt.path)
    assert abs(out.chi) < 1e-10 and abs(out.delta) < 1e-10
    assert math.degrees(th_rel) == pytest.approx(-4.05, abs=0.01)        # ERRATA E7
    X, M, s_dot = pt.inputs
    assert X == pytest.approx(-pt.pp.X_uu * pt.cp.u_d ** 2, rel=1e-9)       # drag at u_d (E18)
    assert abs(M) < 1e-9
    assert s_dot == pytest.approx(out.U, rel=1e-12)


@pytest.mark.parametrize("c_c", [0.004, -0.0575])
def test_arc_without_current_is_an_exact_relative_equilibrium(c_c):
    """With no current the arc is symmetric: x_F = z_F = 0, chi = 0 and q = -c_c s_dot exactly.

    With the current, the frozen current direction leaves a small offset (a few mm on the slope's
    17 m fillets): that is the frozen-coefficient approximation, not an error of the trim.
    """
    pt = _linear("slope", "true", 0.2, c_c, no_current=True).point
    assert abs(pt.xi[0]) < 1e-9 and abs(pt.xi[1]) < 1e-9
    assert pt.xi[5] == pytest.approx(-c_c * pt.inputs[2], rel=1e-9)


# ---------------------------------------------------------------------------------------------
# linearisation
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("name", SCENARIOS)
@pytest.mark.parametrize("adaptation", ["true", "initial"])
def test_jacobian_cross_check(name, adaptation):
    for th, c, kind in _points(name):
        lin = _linear(name, adaptation, th, c)
        for key, v in lin.jacobian_rel_diff.items():
            assert v < JAC_TOL, (th, c, key, v)
        if adaptation == "true":
            assert lin.kinks == []              # M_uabsw = M_wabsq = 0 on the true (symmetric) hull


def test_kink_of_the_initial_estimates_is_found_and_both_branches_are_stable():
    """M_uabsw_hat u|w| (Table 2: -3.47) has no derivative in w at w = 0: two one-sided branches."""
    lin = _linear("slope", "initial")
    assert {(k["system"], k["variable"]) for k in lin.kinks} == {("frame_controller", "w"), ("error_loop", "w")}
    assert set(lin.branch_eigenvalues) == {"w+", "w-"}
    for ev in lin.branch_eigenvalues.values():
        assert np.all(ev.real < 0)
    assert lin.stable
    # control.linearize's forward quotient is the + branch there
    assert max(lin.kink_rel_diff.values()) < JAC_TOL


def test_zoh_is_the_matrix_exponential_of_the_augmented_matrix():
    """python-control's ZOH (sample_system, method="zoh") = scipy.linalg.expm([[A_f, B_f], [0, 0]] h).

    Measured: bit for bit at these steps (sample_system calls scipy.signal.cont2discrete, which takes
    that exponential); the tolerance leaves room for another scipy.  The Gauss-Seidel map is Ad + Bd K.
    """
    lin = _linear("slope")
    for h in (0.0025, 0.05, 1.0):
        aug = np.zeros((9, 9))
        aug[:6, :6], aug[:6, 6:] = lin.A_f, lin.B_f
        E = scipy.linalg.expm(aug * h)
        Ad, Bd = _zoh(lin.A_f, lin.B_f, h)
        np.testing.assert_allclose(Ad, E[:6, :6], rtol=1e-11, atol=1e-13)
        np.testing.assert_allclose(Bd, E[:6, 6:], rtol=1e-11, atol=1e-13)
        np.testing.assert_allclose(st.discrete_loop(lin, h, "gauss-seidel"), E[:6, :6] + E[:6, 6:] @ lin.K,
                                   rtol=1e-11, atol=1e-12)


# ---------------------------------------------------------------------------------------------
# eigenvalues and margins
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("name", SCENARIOS)
def test_straight_segment_points_are_stable(name):
    """Every straight-segment point (horizontal and inclined), both freezes: Re(lambda) < 0."""
    for th, c, kind in _points(name):
        if kind != "straight":
            continue
        for adaptation in ("true", "initial"):
            lin = _linear(name, adaptation, th, c)
            assert np.all(lin.eigenvalues.real < 0), (th, adaptation, lin.eigenvalues)
            assert lin.stable


@pytest.mark.parametrize("name", SCENARIOS)
def test_eigenvalues_and_modal_table(name):
    lin = _linear(name)
    ev = lin.eigenvalues
    k2 = lin.point.cp.k2
    # the fastest mode is the target's: x_F_dot = -k2 x_F (eq 9 corrected, E5)
    assert ev[0].real == pytest.approx(-k2, rel=1e-4) and ev[0].imag == 0
    for row, lam in zip(st.modal_table(ev), ev):
        assert row["time_constant_s"] == pytest.approx(-1 / lam.real)
        assert 0 < row["damping"] <= 1


@pytest.mark.parametrize("name", SCENARIOS)
def test_broken_loops_close_to_the_closed_loop(name):
    lin = _linear(name)
    for ch in ("X", "M"):
        L = st.loop_transfer(lin, ch)
        cl = ct.feedback(L, 1)
        np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(np.asarray(cl.A))),
                                   np.sort_complex(lin.eigenvalues), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("name", SCENARIOS)
def test_margins(name):
    """Finite and positive where a crossover exists; the gain margins equal the eigenvalue gain scan.

    Loop at M: the open loop (pitch without feedback) has one RHP pole (Munk moment) and one at the
    origin, so the gain margin is a *lower* one (the torque gain may drop to ~15 % before
    instability), with no upper limit; phase margin ~73 deg.  Loop at X: slope has no crossover at
    all (|L| < 0.06: the surge loop is nearly cancelled by the drag compensation) and stays stable
    for every gain; sine's larger k1 makes L_X(0) negative and gives an upper margin of ~2.7.
    """
    lin = _linear(name)
    mx = st.loop_margins(st.loop_transfer(lin, "X"), lin, "X")
    mm = st.loop_margins(st.loop_transfer(lin, "M"), lin, "M")
    # M loop
    assert mm["open_loop_rhp_poles"] == 1 and mm["open_loop_origin_poles"] == 1
    assert 60 < mm["phase_margin_deg"] < 85 and math.isfinite(mm["w_gc_rad_s"])
    assert 0 < mm["gain_margin_lower"] < 0.3 and mm["gain_margin_upper"] is None
    assert mm["stable_gain_interval"][0] == pytest.approx(mm["gain_margin_lower"], rel=1e-6)
    assert mm["stable_gain_interval"][1] is None
    assert 0.5 < mm["disk_alpha"] < 2 and mm["disk_phase_margin_deg"] > 30
    # X loop
    assert mx["open_loop_rhp_poles"] == 0 and mx["stable_gain_interval"][0] == 0.0
    assert 0.5 < mx["disk_alpha"] <= 2 and mx["stability_margin"] > 0.5
    if name == "slope":
        assert mx["gain_margin_upper"] is None and mx["phase_margin_deg"] is None
        assert mx["stable_gain_interval"][1] is None
    else:
        assert 2 < mx["gain_margin_upper"] < 4
        assert mx["stable_gain_interval"][1] == pytest.approx(mx["gain_margin_upper"], rel=1e-6)
    # the phase margin is read at |L| = 1
    L = st.loop_transfer(lin, "M")
    r = np.squeeze(ct.frequency_response(L, [mm["w_gc_rad_s"]]).complex)
    assert abs(r) == pytest.approx(1.0, rel=1e-6)
    assert 180 + math.degrees(np.angle(r)) == pytest.approx(mm["phase_margin_deg"], abs=1e-4)


# ---------------------------------------------------------------------------------------------
# sampled data
# ---------------------------------------------------------------------------------------------

def _macro_step_maps(lin, h):
    """Nonlinear macro step of the co-simulation in error coordinates, from the pure functions.

    The same calls as harness.engines.sampled: dynamics.integrate with X, M held, the target moved by the
    explicit Euler step h s_dot, the law evaluated at the plant output of the step's start
    (Gauss-Seidel) or of the previous one (Jacobi).
    """
    pt = lin.point
    pp, cp, path, th = pt.pp, pt.cp, pt.path, pt.cp.theta_hat0()

    def E(y, s):
        xp, zp, thf, _, _ = path.frame(s)
        x_F, z_F = errors_in_frame(y[0], y[1], xp, zp, thf)
        return np.array([x_F, z_F, y[2] + thf, y[3], y[4], y[5]])

    def gs(xi):
        y = _to_inertial(tuple(xi), path, 0.0)
        out = law.evaluate(y, 0.0, th, cp, path)
        return E(dynamics.integrate(y, out.X, out.M, pp, h), h * out.s_dot)

    def jacobi(v):
        y = _to_inertial(tuple(v[:6]), path, 0.0)
        y_old = _to_inertial(tuple(v[6:]), path, 0.0)
        out = law.evaluate(y_old, 0.0, th, cp, path)
        s1 = h * out.s_dot
        return np.concatenate([E(dynamics.integrate(y, out.X, out.M, pp, h), s1), E(y, s1)])

    return gs, jacobi


@pytest.mark.parametrize("case", [("slope", 0.0, False), ("sine", 0.0, False), ("slope", 0.0575, True)])
def test_sampled_maps_are_the_jacobian_of_the_nonlinear_macro_step(case):
    """discrete_loop = Jacobian of the nonlinear macro step at its fixed point, both orders.

    Straight line with the current, and an arc without current (where the loop is exactly invariant
    along the arc).  The Jacobi fixed point is the continuous trim seen by the controller and the
    plant h s_dot ahead; the maps are built at the continuous trim, which the translation-invariant
    plant does not distinguish on a straight line (measured agreement 8e-8 of max|J|), and differ by
    O(h c_c k2) on the arc (measured 5e-4 at h = 20 ms on the 17 m fillet).
    """
    name, c_c, no_current = case
    lin = _linear(name, "true", 0.0, c_c, no_current)
    h = 0.02
    gs, jacobi = _macro_step_maps(lin, h)
    xi = lin.point.xi
    np.testing.assert_allclose(gs(xi), xi, atol=1e-12)                       # GS fixed point = trim
    J = st.central_jacobian(gs, xi, step=1e-6)
    tol = 1e-6 if c_c == 0.0 else 1e-4
    np.testing.assert_allclose(st.discrete_loop(lin, h, "gauss-seidel"), J, atol=tol * np.max(np.abs(J)))
    v = np.concatenate([xi, xi])
    v[0] += h * lin.point.inputs[2]                                            # plant h s_dot ahead
    for _ in range(6):                                                         # Newton on the fixed point
        v = v - np.linalg.solve(st.central_jacobian(jacobi, v, step=1e-6) - np.eye(12), jacobi(v) - v)
    np.testing.assert_allclose(jacobi(v), v, atol=1e-12)
    np.testing.assert_allclose(v[6:], xi, atol=1e-3 * h if c_c else 1e-9)    # the controller sees the trim
    J = st.central_jacobian(jacobi, v, step=1e-6)
    tol = 1e-6 if c_c == 0.0 else 2e-3                                         # O(h c_c k2) on the arc
    np.testing.assert_allclose(st.discrete_loop(lin, h, "jacobi"), J, atol=tol * np.max(np.abs(J)))


@pytest.mark.parametrize("name", SCENARIOS)
@pytest.mark.parametrize("master", st.MASTERS)
def test_spectral_radius_below_and_above_the_largest_stable_step(name, master):
    lin = _linear(name)
    h_max = st.max_stable_step(lin, master)
    # the limit is the explicit Euler step of the target, s_{n+1} = s_n + h (... + k2 x_F): 1 - k2 h = -1
    assert h_max == pytest.approx(2.0 / lin.point.cp.k2, rel=1e-4)
    for h in np.linspace(1e-3, 0.999 * h_max, 25):
        assert st.spectral_radius(lin, h, master) < 1.0
    assert st.spectral_radius(lin, 1.001 * h_max, master) > 1.0
    assert st.spectral_radius(lin, 1.25 * h_max, master) == pytest.approx(1.5, abs=0.01)


def test_predicted_offset_response_is_the_iterated_map():
    lin = _linear("slope")
    d = np.zeros(6)
    d[1] = 0.2
    pred = st.predict_offset_response(lin, 0.01, 300, d)
    cont = st.continuous_offset_response(lin, [3.0], d)
    assert pred[0, 1] == pytest.approx(0.2)
    assert abs(pred[300, 1] - cont[0, 1]) < 1e-3                            # h = 10 ms: close to continuous


# ---------------------------------------------------------------------------------------------
# the report, with the FMU co-simulation
# ---------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def reports(fmu_dir, tmp_path_factory):
    from harness.engines.cosim import run_cosim
    runner = functools.partial(run_cosim, fmu_dir=fmu_dir)
    out = {}
    for name in SCENARIOS:
        d = tmp_path_factory.mktemp(f"stability-{name}")
        out[name] = (st.run_stability(load_scenario(name), d, runner=runner), d)
    return out


@pytest.mark.parametrize("name", SCENARIOS)
def test_report_file_and_keys(reports, name):
    rep, d = reports[name]
    on_disk = json.loads((d / "stability.json").read_text())
    assert on_disk == json.loads(json.dumps(rep))
    assert rep["runner"] == "harness.engines.cosim.run_cosim"
    assert rep["stable"] is True
    assert all(len(p) == 2 for p in rep["eigenvalues"]) and len(rep["eigenvalues"]) == 6
    assert all(re < 0 for re, _ in rep["eigenvalues"])
    assert set(rep["margins"]) == {"X", "M"}
    assert set(rep["max_stable_step_s"]) == set(st.MASTERS)
    assert all(h > 0 for h in rep["max_stable_step_s"].values())
    assert rep["jacobian_max_rel_diff"] < JAC_TOL
    assert rep["operating_point"]["residual"] < RESIDUAL_TOL
    assert rep["failed_points"] == []
    assert all(p["residual"] < RESIDUAL_TOL for p in rep["operating_points"])
    for fig in st.FIGURES:
        data = (d / fig).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000, fig
    print(name, "eigenvalues", rep["eigenvalues"])
    print(name, "margins", {k: {kk: v[kk] for kk in ("gain_margin_lower_db", "gain_margin_upper_db",
                                                      "phase_margin_deg", "disk_alpha")}
                            for k, v in rep["margins"].items()})
    print(name, "h_max", rep["max_stable_step_s"], "jac", rep["jacobian_max_rel_diff"],
          "lin vs cosim", rep["linear_vs_cosim_max_abs_diff_m"])


@pytest.mark.parametrize("name", SCENARIOS)
def test_linear_model_predicts_the_fmu_cosimulation_from_an_offset(reports, name):
    rep, _ = reports[name]
    c = rep["cosim_checks"]["offset_response"]
    assert c["status"] == "ok"
    assert c["offset_z_F_m"] == 0.2
    assert rep["linear_vs_cosim_max_abs_diff_m"] == c["max_abs_diff_m"]
    assert c["max_abs_diff_m"] < LIN_VS_COSIM_TOL_M
    assert c["continuous_linear_max_abs_diff_m"] < LIN_VS_COSIM_TOL_M
    assert abs(c["z_F_cosim"][-1]) < 0.01                                  # and the response has decayed


def test_linear_vs_cosim_difference_is_second_order(fmu_dir):
    """Halving a small offset quarters the difference: it is the nonlinearity, not a linearisation error.

    max |diff| / dz^2 measured 6.7e-3, 3.8e-3, 5.1e-3, 5.8e-3, 6.1e-3, 6.3e-3 1/m for dz = 0.4 ... 0.0125 m
    (cubic terms of the other sign dent it near 0.2 m); between 0.05 and 0.025 m the ratio is 3.78.
    """
    from harness.engines.cosim import run_cosim
    sc = load_scenario("slope")
    lin = _linear("slope")
    diffs = []
    for dz in (0.05, 0.025):
        off = np.zeros(6)
        off[1] = dz
        t_end = 20.0
        res = run_cosim(st.offset_scenario(sc, lin.point, off, t_end), sc.step_s, fmu_dir=fmu_dir, t_end=t_end)
        n = int(round(t_end / sc.step_s))
        diffs.append(np.max(np.abs(res.columns["z_F"] - st.predict_offset_response(lin, sc.step_s, n, off)[:, 1])))
    assert 3.5 < diffs[0] / diffs[1] < 4.5


@pytest.mark.parametrize("name", SCENARIOS)
@pytest.mark.parametrize("master", st.MASTERS)
def test_fmu_cosimulation_confirms_the_largest_stable_step(reports, name, master):
    """0.8 x h_max: bounded and decaying; 1.25 x h_max: grows past 10 x the offset (or fails)."""
    rep, _ = reports[name]
    c = rep["cosim_checks"]["step_limit"][master]
    assert c["h_max_s"] == rep["max_stable_step_s"][master]
    below, above = c["below"], c["above"]
    assert below["factor"] == 0.8 and above["factor"] == 1.25
    assert below["rho"] < 1 < above["rho"]
    assert below["status"] == "ok" and below["bounded"]
    assert below["max_deviation_m"] <= 0.2 + 1e-9 and below["final_deviation_m"] < 0.01
    assert above["grew"]
    assert c["confirmed"]


@pytest.mark.parametrize("name", SCENARIOS)
def test_report_puts_the_mission_limit_beside_the_linear_limit(reports, name):
    """The whole scenario through the FMUs, by bisection (harness/stability/mission.py).

    Measured: slope converges up to 0.02018 s, fails at 0.02088 s; sine 0.01018 / 0.01053 s; the linear
    limits are 0.0667 and 0.04 s (2/k2).  tests/harness/test_mission_limit.py tests the search itself.
    """
    from harness.stability.report import LINEAR_PROMISE
    rep, d = reports[name]
    assert set(rep["mission_step_limit"]) == {"gauss-seidel"}
    r = rep["mission_step_limit"]["gauss-seidel"]
    assert r["runner"] == "harness.engines.cosim.run_cosim" and r["status"] == "found" and r["tolerance_met"]
    assert r["first_failing_s"] / r["limit_s"] - 1 <= r["rel_tol"] == 0.05
    sl = rep["step_limits"]
    assert sl["master"] == "gauss-seidel" and sl["linear_s"] == rep["max_stable_step_s"]["gauss-seidel"]
    assert sl["linear_promise"] == LINEAR_PROMISE and sl["mission_promise"] == r["promise"]
    assert sl["mission_s"] == r["limit_s"] and sl["mission_first_failing_s"] == r["first_failing_s"]
    assert load_scenario(name).step_s < sl["mission_s"] < sl["mission_first_failing_s"] < sl["linear_s"]
    assert sl["by_master"]["gauss-seidel"] == {k: v for k, v in sl.items() if k not in ("master", "by_master")}
    assert sl["by_master"]["jacobi"]["mission_s"] is None
    assert sl["by_master"]["jacobi"]["mission_status"] == "not computed"
    print(name, "mission limit", r["limit_s"], "first failing", r["first_failing_s"], "linear", sl["linear_s"],
          "wall", r["wall_s"])


def test_cli(fmu_dir, tmp_path, capsys):
    from harness import cli
    ap = cli.build_parser()
    args = ap.parse_args(["stability", "sine", "--out", str(tmp_path / "s"), "--fmu-dir", str(fmu_dir),
                          "--no-plots", "--no-mission"])
    assert args.func is cli._cmd_stability
    assert args.func(args) == 0
    rep = json.loads((tmp_path / "s" / "stability.json").read_text())
    assert rep["scenario"] == "sine" and rep["figures"] == []
    assert "mission_step_limit" not in rep and rep["step_limits"]["mission_s"] is None  # --no-mission
    assert "mission step limit" not in capsys.readouterr().out
    args = ap.parse_args(["stability", "slope"])
    assert args.out is None            # _cmd_stability then writes out/stability-slope
    assert args.no_mission is False    # the mission limit is searched by default


def test_every_public_argument_is_documented():
    """numpydoc: each argument of a public function appears in its Parameters section (STYLE.md)."""
    import inspect
    import re
    missing = []
    for name in st.__all__:
        obj = getattr(st, name)
        if not inspect.isfunction(obj):
            continue
        doc = inspect.getdoc(obj) or ""
        m = re.search(r"Parameters\n-+\n(.*?)(\n\n[A-Z][a-z]+\n-+\n|\Z)", doc, re.S)
        section = m.group(1) if m else ""
        documented = set(re.findall(r"^(\w[\w, ]*?) ?:", section, re.M))
        names = {n.strip() for entry in documented for n in entry.split(",")}
        for p in inspect.signature(obj).parameters:
            if p not in names:
                missing.append(f"{name}({p})")
    assert missing == []
