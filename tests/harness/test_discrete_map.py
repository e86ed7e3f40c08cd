"""The linear step limit from the loop's own one-step map (harness/stability/discrete_map.py).

Layers:

* the map is the loop: a fixed point, invariant to translating x and s
  together (the full map's extra eigenvalue 1, with eigenvector e_x + e_s,
  which the reduced coordinates x - s remove);
* the Jacobian against the nonlinear loop: the response to a small offset
  matches the linear prediction to second order, and decays at the rate of
  the dominant eigenvalues; the python-control system iterates like A;
* the eigenvalues are continuous in h (except for the stated jumps where the
  plant's substep count changes); rho < 1 at the real scenarios' 0.05 s;
* ``linear_step_limit``: rho just below 1 at the limit, above just past it,
  one crossing on the scan, wall time;
* the paper design on ``slope``: the one-step map against the existing ZOH
  analysis of harness.stability (same matrix, same limit);
* ``run_stability`` with ``design = "sampled"``: the labelled keys.

Tolerances are stated where they are used, with the measured values.
"""
import functools
import time

import control as ct
import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from harness import stability as st
from harness.scenario import load_scenario
from harness.stability import discrete_map as dm

#: The real scenarios' own communication step (s).
H_REAL = 0.05


@functools.lru_cache(maxsize=None)
def _scn(name):
    return dm.straight_scenario(load_scenario(name))


@functools.lru_cache(maxsize=None)
def _lin(name, h):
    return dm.linearize_map(_scn(name), h)


@functools.lru_cache(maxsize=None)
def _limit(name):
    return dm.linear_step_limit(load_scenario(name))


def _offset_run(name, h, dz, t_end):
    """The nonlinear loop (the plant and controller objects stepped on, never reloaded) from x* + dz on z.

    Returns (deviation from x*, linear prediction A^n d0), both (n + 1) x n_states.
    """
    lin = _lin(name, h)
    fm = dm.OneStepMap(_scn(name), h)
    d0 = np.zeros(lin.x.size)
    d0[fm.names.index("z")] = dz
    fm.load(fm.expand(lin.x + d0))
    n = int(round(t_end / h))
    dev, pred = [d0], [d0]
    for _ in range(n):
        fm.step()
        dev.append(fm.reduce(fm.read()) - lin.x)
        pred.append(lin.A @ pred[-1])
    return np.array(dev), np.array(pred)


def _match(e1, e2):
    """Largest distance between two eigenvalue sets paired by the assignment that minimises it."""
    cost = np.abs(np.asarray(e1)[:, None] - np.asarray(e2)[None, :])
    r, c = linear_sum_assignment(cost)
    return float(np.max(cost[r, c]))


# ---------------------------------------------------------------------------------------------
# the map is the loop
# ---------------------------------------------------------------------------------------------

def test_state_of_the_sampled_design_on_thrusters():
    fm = dm.OneStepMap(_scn("slope-real"), H_REAL)
    assert fm.full_names == ("x", "z", "theta", "u", "w", "q", "T1", "T2", "s", "q_c", "r_c", "xi_e", "xi_1",
                             "xi_2", "X_held", "M_held", "s_rate")
    assert fm.names[0] == "x_minus_s" and "s" not in fm.names and len(fm.names) == 16
    assert dm.OneStepMap(_scn("slope"), H_REAL).names == ("x_minus_s", "z", "theta", "u", "w", "q")
    sc = _scn("slope-real")
    assert sc.controller.path == "straight" and sc.controller.adapt is False
    assert sc.controller.theta_hat0() == st.true_estimates(sc.plant)


@pytest.mark.parametrize("name", ["slope-real", "slope"])
def test_trim_is_a_fixed_point_and_the_translation_is_invariant(name):
    """F(x*) = x* to 1e-11; F at s = 0 and s = 37.5 m (x shifted with it) agree to rounding.

    Measured: residual 1.6e-14 (slope-real, the 120 s run alone: no Newton step needed), 4.1e-16 (slope,
    one Newton step); the shift changes the reduced image by 1.5e-14 at most (the rounding of x = 37.5 + ...).
    """
    lin = _lin(name, H_REAL)
    fm = dm.OneStepMap(_scn(name), H_REAL)
    assert lin.residual < dm.NEWTON_TOL
    assert np.max(np.abs(fm(lin.x) - lin.x)) < dm.NEWTON_TOL
    a = fm.reduce(fm.step_full(fm.expand(lin.x, 0.0)))
    b = fm.reduce(fm.step_full(fm.expand(lin.x, 37.5)))
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)


def test_full_map_has_the_translation_eigenvalue_one_and_otherwise_the_reduced_spectrum():
    """Central differences of the full 17-state map: eigenvalue 1 with eigenvector e_x + e_s, plus the 16 of A.

    Measured: |lambda - 1| = 1e-12, the eigenvector e_x + e_s to 8e-14, the other 16 within 4e-15 of the
    reduced map's eigenvalues; asserted 1e-9.
    """
    lin = _lin("slope-real", H_REAL)
    fm = dm.OneStepMap(_scn("slope-real"), H_REAL)
    full = fm.expand(lin.x)
    n = full.size
    J = np.zeros((n, n))
    for j in range(n):
        d = dm.DIFF_STEP * max(1.0, abs(full[j]))
        p, m = full.copy(), full.copy()
        p[j] += d
        m[j] -= d
        J[:, j] = (fm.step_full(p) - fm.step_full(m)) / (2 * d)
    ev, V = np.linalg.eig(J)
    k = int(np.argmin(np.abs(ev - 1.0)))
    assert abs(ev[k] - 1.0) < 1e-9
    v = np.real(V[:, k] / V[0, k])
    e = np.zeros(n)
    e[0] = e[fm.full_names.index("s")] = 1.0
    np.testing.assert_allclose(v, e, atol=1e-9)
    assert _match(np.delete(ev, k), lin.eigenvalues) < 1e-9


# ---------------------------------------------------------------------------------------------
# the Jacobian against the nonlinear loop
# ---------------------------------------------------------------------------------------------

def test_offset_response_matches_the_linear_prediction_to_second_order():
    """z of the nonlinear loop from a z offset of dz vs the iterated Jacobian, 60 s at 0.05 s.

    Measured: max |z_nl - z_lin| = 0.00686 dz^2 for dz = 0.02, 0.01, 0.005 (2.7e-6, 6.9e-7, 1.7e-7 m);
    halving dz divides it by 3.99 and 4.00: the difference is the nonlinearity, the first order is exact.
    A wrong Jacobian would leave a part proportional to dz.
    """
    iz = _lin("slope-real", H_REAL).names.index("z")
    errs = []
    for dz in (0.01, 0.005):
        dev, pred = _offset_run("slope-real", H_REAL, dz, 60.0)
        errs.append(float(np.max(np.abs(dev[:, iz] - pred[:, iz]))))
    assert errs[0] < 0.02 * 0.01 ** 2                       # 1/500 of the offset's square, per metre
    assert 3.5 < errs[0] / errs[1] < 4.5


def test_offset_decays_at_the_rate_of_the_dominant_eigenvalues():
    """The nonlinear deviation from a 0.01 m z offset, over t = 10 ... 60 s at 0.05 s.

    * Without the Jacobian: a least-squares fit of log ||deviation|| against n gives a decay rate per step
      within 5 % (of ln rho) of rho = 0.98658 (measured 0.98634, 1.8 %: two pairs decay at nearly the same
      rate, -0.2702 +- 0.051j and -0.2713 +- 1.132j 1/s, and their beating biases the fit).
    * Mode by mode: the deviation projected on the left eigenvector of each of the four dominant
      eigenvalues decays at |lambda| per step within 1e-3 of ln|lambda| (measured 6 digits alike).
    """
    lin = _lin("slope-real", H_REAL)
    dev, _ = _offset_run("slope-real", H_REAL, 0.01, 60.0)
    n = np.arange(len(dev))
    t = n * H_REAL
    win = (t >= 10.0) & (t <= 60.0)
    rate = np.polyfit(n[win], np.log(np.linalg.norm(dev[win], axis=1)), 1)[0]
    assert abs(rate / np.log(lin.rho) - 1.0) < 0.05
    assert lin.rho == pytest.approx(0.986578537, abs=1e-6)
    ev, W = np.linalg.eig(lin.A.T)
    for k in np.argsort(-np.abs(ev))[:4]:
        p = np.abs(dev @ W[:, k])
        r = np.polyfit(n[win], np.log(p[win]), 1)[0]
        assert abs(r / np.log(abs(ev[k])) - 1.0) < 1e-3


def test_python_control_system_is_the_jacobian():
    """control.ss(A, B, C, D, dt=h): poles = eig(A); its initial response is z of A^n d0; one input dM."""
    lin = _lin("slope-real", H_REAL)
    sys = lin.sys
    assert isinstance(sys, ct.StateSpace) and sys.dt == H_REAL and sys.isdtime(strict=True)
    assert (sys.ninputs, sys.noutputs, sys.nstates) == (1, 1, 16)
    assert _match(ct.poles(sys), np.linalg.eigvals(lin.A)) < 1e-12
    d0 = np.zeros(16)
    d0[lin.names.index("z")] = 0.01
    T = np.arange(200) * H_REAL
    resp = ct.initial_response(sys, T, d0)
    z, v = [], d0
    for _ in T:
        z.append(v[lin.names.index("z")])
        v = lin.A @ v
    np.testing.assert_allclose(np.squeeze(resp.outputs), z, rtol=0, atol=1e-12)
    # a moment disturbance dM turns the vehicle: it reaches q (and the thrusts) in one step
    assert abs(lin.B[lin.names.index("q"), 0]) > 0 and abs(lin.B[lin.names.index("T1"), 0]) > 0


# ---------------------------------------------------------------------------------------------
# continuity in h, rho at the scenarios' step
# ---------------------------------------------------------------------------------------------

def test_eigenvalues_are_continuous_in_h():
    """Between substep thresholds the eigenvalues move linearly with h: |d lambda| / (dh/h) ~ 0.243 at h = 0.04 s
    for dh/h = 1e-2, 1e-3, 1e-4 (measured 0.2429, 0.2433, 0.2434).  At a threshold of the plant's substep
    count (h = 0.05 s = 2 x max_substep: 2 substeps, 3 just above) they jump by 1.7e-5 (the thrust profile
    inside a substep is that of the substep's mean), far below what moves rho across 1.
    """
    scn = _scn("slope-real")
    x = _lin("slope-real", H_REAL).x
    h0 = 0.04
    e0 = dm.linearize_map(scn, h0, guess=x).eigenvalues
    ch = {d: _match(e0, dm.linearize_map(scn, h0 * (1 + d), guess=x).eigenvalues) / d for d in (1e-3, 1e-4)}
    assert 0.2 < ch[1e-3] < 0.3 and 0.2 < ch[1e-4] < 0.3
    assert ch[1e-3] == pytest.approx(ch[1e-4], rel=0.01)
    below = dm.linearize_map(scn, 0.05 * (1 - 1e-9), guess=x).eigenvalues
    above = dm.linearize_map(scn, 0.05 * (1 + 1e-9), guess=x).eigenvalues
    assert 1e-6 < _match(below, above) < 1e-4


@pytest.mark.parametrize("name", ["slope-real", "sine-real"])
def test_rho_below_one_at_the_scenario_step(name):
    """Measured rho(0.05 s) = 0.98658 for both (the same plant and gains; the path does not enter the map)."""
    sc = load_scenario(name)
    assert sc.controller.design == "sampled" and sc.step_s == H_REAL
    lin = _lin(name, H_REAL)
    assert lin.rho < 1.0
    assert lin.rho == pytest.approx(0.986578537, abs=1e-6)
    margins = dm.unsaturated_margins(_scn(name), lin)
    assert margins["unsaturated"] and margins["allocation_exact"]
    assert margins["T1_command"] > 0.9 and margins["q_c"] > 0.99          # 5 % of the thrust range, q_c = 0


# ---------------------------------------------------------------------------------------------
# linear_step_limit
# ---------------------------------------------------------------------------------------------

def test_linear_step_limit_of_slope_real():
    """Measured: 1.18151 s (bracket 1.18151-1.18159 s, rho 0.99995 / 1.00010), one crossing of rho = 1 on
    the 25-step scan (rho falls from 0.9987 at 5 ms to 0.78 at 0.95 s, 1.07 at 1.21 s), ~1 s wall."""
    t0 = time.perf_counter()
    r = _limit("slope-real")
    wall = time.perf_counter() - t0
    assert wall < 30.0 and r["wall_s"] < 30.0
    assert r["status"] == "found" and r["single_crossing"] and len(r["crossings"]) == 1
    lo, hi = r["limit_s"], r["first_unstable_s"]
    assert lo < hi and hi - lo <= r["rtol"] * hi
    assert 0.999 < r["rho_at_limit"] < 1.0 < r["rho_past_limit"] < 1.001
    assert lo == pytest.approx(1.18151, rel=1e-4)
    # independently of the bisection: 0.1 % either side
    x = _lin("slope-real", H_REAL).x
    assert dm.linearize_map(_scn("slope-real"), lo * 0.999, guess=x).rho < 1.0
    assert dm.linearize_map(_scn("slope-real"), hi * 1.001, guess=x).rho > 1.0
    rho = [p["rho"] for p in r["scan"]]
    assert all(v < 1 for v in rho[:22]) and all(v > 1 for v in rho[22:])
    assert r["rho_at_scenario_step"] == pytest.approx(0.986578537, abs=1e-6)
    assert r["trim"]["max_trim_shift_over_scan"] < 1e-9          # the straight-line trim does not move with h
    assert r["saturation_margins_at_limit"]["unsaturated"]
    assert r["promise"] == dm.SAMPLED_DESIGN_PROMISE
    print("slope-real linear limit", lo, hi, r["rho_at_limit"], r["rho_past_limit"], "wall", wall)


def test_sine_real_has_the_same_limit():
    """sine-real differs from slope-real in the path and start only, which the straight-line map removes."""
    a, b = _limit("sine-real"), _limit("slope-real")
    assert a["wall_s"] < 30.0
    assert a["limit_s"] == pytest.approx(b["limit_s"], rel=1e-12)
    print("sine-real linear limit", a["limit_s"], "wall", a["wall_s"])


# ---------------------------------------------------------------------------------------------
# the paper design: one-step map vs the ZOH analysis
# ---------------------------------------------------------------------------------------------

@functools.lru_cache(maxsize=None)
def _zoh_slope():
    sc = load_scenario("slope")
    cp = st.frozen_controller(sc.controller, st.true_estimates(sc.plant))
    return st.linearize_point(st.trim(sc.plant, cp, st.FrozenArcPath(0.0, 0.0), adaptation="true"))


@pytest.mark.parametrize("h", [0.0025, 0.05])
def test_paper_design_map_is_the_zoh_map(h):
    """On the horizontal line x - s = x_F, z = z_F, theta = theta_rel: the two 6 x 6 maps are the same matrix.

    They model the same loop differently: here the plant's RK4 substeps (<= 5 ms) and central differences
    of the whole step; there the matrix exponential of the continuous linearisation (the explicit Euler step
    of s is a ZOH of s_dot).  Row-normalised difference measured 1.0e-8 (h = 2.5 ms) and 2.5e-7 (50 ms);
    tolerance 2e-6.
    """
    lin = _zoh_slope()
    Z = st.discrete_loop(lin, h, "gauss-seidel")
    ml = dm.linearize_map(_scn("slope"), h, guess=lin.point.xi)
    np.testing.assert_allclose(ml.x, lin.point.xi, atol=1e-9)
    rowrel = np.max(np.abs(ml.A - Z), axis=1) / np.max(np.abs(Z), axis=1)
    assert np.max(rowrel) < 2e-6
    assert ml.rho == pytest.approx(st.spectral_radius(lin, h, "gauss-seidel"), abs=1e-7)


def test_paper_design_limit_agrees_with_the_zoh_limit():
    """slope: one-step map 0.0666667 s (bracket to 1e-7) vs max_stable_step_s 0.0666667 s (2/k2, the Euler
    step of the target); measured relative difference 6e-8, asserted 1e-5 (both brackets are 1e-7, the
    matrices agree to 4e-7).  The 10 % the two models could differ by does not appear: the explicit Euler
    step of s is in both."""
    sc = load_scenario("slope")
    h_zoh = st.max_stable_step(_zoh_slope(), "gauss-seidel")
    r = dm.linear_step_limit(sc, rtol=1e-7, h_trim=0.02)
    assert r["status"] == "found" and r["single_crossing"]
    assert r["limit_s"] == pytest.approx(h_zoh, rel=1e-5)
    assert r["limit_s"] == pytest.approx(2.0 / sc.controller.k2, rel=1e-5)
    assert r["promise"] == dm.PAPER_MAP_PROMISE
    ev = r["eigenvalues_past_limit"][0]
    assert ev[0] == pytest.approx(-1.0, abs=1e-3) and ev[1] == 0.0          # the target's Euler eigenvalue
    print("slope: map", r["limit_s"], "zoh", h_zoh, "rel", r["limit_s"] / h_zoh - 1, "wall", r["wall_s"])


# ---------------------------------------------------------------------------------------------
# run_stability with design = "sampled"
# ---------------------------------------------------------------------------------------------

def test_run_stability_reports_the_sampled_design_limit(tmp_path):
    """slope-real on its straight line (fewer paper-law points: the keys, not the path, are tested here),
    plain-Python runner, no mission, no plots."""
    import json

    from harness.engines.sampled import run_sampled
    sc = load_scenario("slope-real").replace(controller={"path": "straight"})
    rep = st.run_stability(sc, tmp_path, runner=run_sampled, plots=False, mission=False)
    sdl = rep["sampled_design_linear"]
    assert sdl["limit_s"] == pytest.approx(1.18151, rel=1e-4)
    sl = rep["step_limits"]
    assert sl["linear_s"] == sdl["limit_s"] == sl["by_master"]["gauss-seidel"]["linear_s"]
    assert sl["linear_promise"] == dm.SAMPLED_DESIGN_PROMISE
    assert sl["paper_law_linear_s"] == rep["max_stable_step_s"]["gauss-seidel"] != sl["linear_s"]
    assert sl["by_master"]["jacobi"]["linear_s"] is None
    assert sl["by_master"]["gauss-seidel"] == {k: v for k, v in sl.items() if k not in ("master", "by_master")}
    assert "PAPER law" in rep["paper_law_note"] and "sampled_design_linear" in rep["method"]
    for key in ("eigenvalues", "margins", "max_stable_step_s", "cosim_checks", "operating_points"):
        assert key in rep                                                  # the old keys stay, labelled
    on_disk = json.loads((tmp_path / "stability.json").read_text())
    assert on_disk["sampled_design_linear"]["limit_s"] == sdl["limit_s"]
    print("paper law with slope-real's gains", rep["max_stable_step_s"], "sampled design", sdl["limit_s"])


def test_cli_summary_labels_the_linear_limits(tmp_path, capsys):
    """``auvbf stability slope-real``: the one-step-map limit with its label; the paper law's lines marked."""
    from harness import cli
    args = cli.build_parser().parse_args(["stability", "slope-real", "--engine", "sampled", "--no-mission",
                                          "--no-plots", "--out", str(tmp_path / "s")])
    args.func(args)              # exit code: the paper law's co-simulation checks (not this design's), not tested
    out = capsys.readouterr().out
    assert "linear step limit (gauss-seidel): 1.182 s [sampled design's own one-step map" in out
    assert "largest stable step (gauss-seidel) of the paper law: 0.7233 s" in out
    assert "[paper law with these gains, not this scenario's design]" in out
