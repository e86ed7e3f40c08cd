"""The stability analysis of the 6-DOF truth loop (issue 28; docs/EQUATIONS.md 25).

Properties with tolerances, not pinned constants (the plant's coefficients are being changed):
the python-control interconnection by signal name is the slaves' own Gauss-Seidel step; the trim
is a fixed point; the eigenvalues' predicted decay rates and frequencies are those the nonlinear
loop shows (within 5 % on the dominant oscillatory modes); the monolithic reference and the
co-simulation converge at order ~2; FMU-route and equation-route Jacobians agree.
"""
import ast
import math
import pathlib

import numpy as np
import pytest

from harness.scenario import load_scenario
from harness.stability.kinds import adapter
from harness.stability.truth import TruthLoop, _newton, linearize_check, loop_linearize, loop_system, loop_trim
from harness.stability.truth_modes import channel_margins, check_modes, decay_check, loop_step_limit, name_modes

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _imports(path, package):
    """Every project module a file imports, at any depth of the file (functions, TYPE_CHECKING blocks)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith(package):
            out.add(node.module)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.startswith(package))
    return out


def test_no_import_circle_in_stability():
    pkg = "harness.stability"
    mods = {f"{pkg}.{p.stem}": p for p in (ROOT / "harness" / "stability").glob("*.py") if p.stem != "__init__"}
    graph = {m: {i for i in _imports(p, pkg) if i in mods and i != m} for m, p in mods.items()}
    state, cycles = {}, []

    def visit(m, stack):
        state[m] = 1
        for n in graph[m]:
            if state.get(n) == 1:
                cycles.append(stack[stack.index(n):] + [n])
            elif n not in state:
                visit(n, stack + [n])
        state[m] = 2

    for m in graph:
        if m not in state:
            visit(m, [m])
    assert not cycles, f"import circles: {cycles}"
    assert "harness.stability.numerics" in graph["harness.stability.linearize"]


#: slope-6dof's bottom follower as before issue 27 (W z_G told, the extended law's terms off): with them on
#: (EQUATIONS 26) every value of the three estimates is an equilibrium at the level trim (their rates vanish with
#: the errors), so the trim is not isolated; the figures of EQUATIONS 25 are of this law.
BEFORE_27 = {"adapt_restoring": False, "adapt_buoyancy": False, "adapt_trim": False, "W_zG_known": 53.4663}


@pytest.fixture(scope="module")
def slope():
    return load_scenario("slope-6dof").replace(controller=BEFORE_27)


@pytest.fixture(scope="module")
def level(slope):
    lp = loop_system(slope)
    tr = loop_trim(lp)
    return lp, tr, loop_linearize(lp, tr["x"])


def test_interconnect_is_the_slaves_gauss_seidel_step(slope):
    """One step of control.interconnect (by the file's signal names) = the adapters composed by hand."""
    lp = loop_system(slope)
    full = lp.start_state()
    for _ in range(20):
        full, _ = lp.step_full(full)
    nxt, _ = lp.step_full(full)
    ad = lp.adapters
    k = {r: len(ad[r].names) for r in lp.roles}
    xs, i = {}, 0
    for r in lp.roles:
        xs[r] = full[i:i + k[r]]
        i += k[r]
    y = {"plant": ad["plant"].output(xs["plant"])}
    src = lp.sources

    def inputs(role):
        return [y[src[(role, p)][0]][list(ad[src[(role, p)][0]].outputs).index(src[(role, p)][1])]
                if (role, p) in src else 0.0 for p in ad[role].inputs]

    for r in ("heading", "controller"):
        y[r] = ad[r].output(xs[r], inputs(r))
    by_hand = np.concatenate([ad[r].update(xs[r], inputs(r), lp.h) for r in lp.roles])
    assert np.max(np.abs(nxt - by_hand)) == 0.0


def test_trim_modes_margins(level):
    lp, tr, lin = level
    assert tr["residual"] < 1e-10
    assert lin.rho < 1.0                             # the level track is linearly stable at 20 Hz
    names = {m["name"] for m in name_modes(lin)}
    assert {"heave-pitch", "sway-yaw", "roll", "surge"} <= names
    # the continuous equivalents are those of z: |z| = exp(Re(lambda) h)
    for m in name_modes(lin):
        if m["lambda"] is not None:
            assert abs(np.exp(m["lambda"][0] * lp.h) - m["abs_z"]) < 1e-12
    jc = linearize_check(lin)                        # control.linearize of the interconnection, reduced coordinates
    assert jc["max_rel_diff"] < 1e-5
    assert {k["state"] for k in lin.kinks} >= {"plant.w"}          # the law's u|w| at w = 0
    mg = channel_margins(lin)
    assert set(mg) == {"M", "X", "delta_r"} and all(v["unit"] for v in mg.values())
    # two routes to the gain margin: the frequency response's crossing and the eigenvalues of the scaled loop
    for m in mg.values():
        lo, hi = m["gain_interval"]
        k = m["gain_margin"]
        assert k is not None
        ref = hi if k > 1 else lo
        assert ref is not None and abs(k / ref - 1.0) < 1e-3, m
        assert m["phase_margin_deg"] > 0 and m["stability_margin"] > 0


def test_predicted_decay_is_simulated(level):
    """Dominant oscillatory heave-pitch and sway-yaw modes: the nonlinear loop decays at the predicted rate and
    frequency within 5 %."""
    _, _, lin = level
    picks = [m for m in check_modes(lin) if m["name"] in ("heave-pitch", "sway-yaw")
             and m["damping"] is not None and m["damping"] < 0.9]
    assert len(picks) >= 2
    for m in picks[:2]:
        r = decay_check(lin, m, max_time_s=30.0)
        assert r["sigma_rel_err"] < 0.05, r
        assert r["omega_rel_err"] < 0.05, r


def test_monolithic_against_cosimulation_order(slope):
    from harness.engines.monolithic import simulate_system
    from harness.engines.sampled import run_sampled
    errs = []
    for h in (0.05, 0.025):
        m = simulate_system(slope, h, 2.0)
        c = run_sampled(slope, h, t_end=2.0)
        assert m.status == "ok" and c.status == "ok"
        k = int(round(0.05 / h))
        errs.append(np.max(np.abs(m.columns["plant.z"][::k] - c.columns["z"][::k])))
    assert errs[0] < 1e-3
    assert np.log2(errs[0] / errs[1]) > 1.5             # second order (measured 1.98 over 10 s, docs/truth_stability.md)


def test_fmu_route_against_equation_route(slope, fmu_dir):
    from harness.stability.fmu_route import fmu_jacobians
    r = fmu_jacobians(slope, fmu_dir)
    assert r["plant"]["dy_dx0_rel_diff"] < 1e-6
    assert r["plant"]["dy_du_step_rel_diff"] < 1e-3
    for role in ("heading", "controller"):
        assert r[role]["dy_du_step_rel_diff"] < 1e-9
        assert r[role]["dy_du_feedthrough_rel_diff"] < 1e-9


def test_unknown_kind_is_refused():
    with pytest.raises(ValueError, match="no python-control system of FMU kind 'autopilot'"):
        adapter("autopilot", None)


def test_cli_refuses_a_waypoint_track(tmp_path, capsys):
    """survey-measured flies a waypoint track: the along-track invariance does not hold; exit 2, saying why."""
    from harness.cli import main
    assert main(["stability", "survey-measured", "--out", str(tmp_path / "s"), "--no-plots"]) == 2
    err = capsys.readouterr().err
    assert "the analysis needs the straight north-going track" in err and "waypoints" in err


# --- the extended law in the truth loop (EQUATIONS 25.9) ---------------------------------------------------------------

#: slope-6dof's bottom follower with the extended law's three estimates adapted, nothing told (EQUATIONS 26), as
#: shipped at the time of EQUATIONS 25.9.
EXTENDED = {"adapt_restoring": True, "adapt_buoyancy": True, "adapt_trim": True, "W_zG_known": 0.0}


@pytest.fixture(scope="module")
def extended():
    sc = load_scenario("slope-6dof").replace(controller=EXTENDED)
    lp = loop_system(sc)
    tr = loop_trim(lp)
    return sc, lp, tr, loop_linearize(lp, tr["x"])


def test_extended_law_has_a_line_of_trims(extended):
    """The pitch trim's two estimates are one line of trims (EQUATIONS 25.9): one neutral mode, on W_zG_hat and
    M_trim_hat in the ratio tan(theta), and Newton from the trim moved along it finds a trim that far away."""
    sc, lp, tr, lin = extended
    assert tr["residual"] < 1e-10
    assert len(lin.neutral) == 1
    (state, dz), = lin.neutral_states()
    assert state == "controller.W_zG_hat" and abs(dz) < 1e-8
    assert lin.stable and lin.rho_decaying < 1.0 - 1e-5          # every other mode decays
    rows = [m for m in name_modes(lin) if m["neutral"]]
    assert [m["name"] for m in rows] == ["adaptation"]
    iw, it, ith = (lp.names.index(n) for n in ("controller.W_zG_hat", "controller.M_trim_hat", "plant.theta"))
    v = np.real(lin.V[:, lin.neutral[0]])
    v = v / v[iw]
    assert abs(v[it] - math.tan(tr["x"][ith])) < 1e-3 * abs(math.tan(tr["x"][ith])) + 1e-6
    others = [j for j in range(v.size) if j not in (iw, it)]
    assert np.max(np.abs(v[others])) < 1e-4
    for d in (1.0, 5.0):                     # independent of the eigenvectors: the map's own fixed points
        x2, res, _ = _newton(lp, tr["x"] + d * v)
        assert res < 1e-10
        assert abs((x2[iw] - tr["x"][iw]) - d) < 1e-3 * d


def test_extended_law_trims_at_other_steps_and_scan_statuses(extended):
    """Least-squares Newton continues the trim to other steps (a solve did not: A - I is singular along the line),
    and the step-limit scan holds the scenario's own step and tells "no trim" from "unstable"."""
    sc, lp, tr, lin = extended
    for f in (0.7, 1.3):
        l2 = TruthLoop(sc, f * lp.h, 0.0)
        x2, res, _ = _newton(l2, tr["x"])
        assert res < 1e-10, (f, res)
    sl = loop_step_limit(sc, 0.0, tr["x"], lp.h, h_lo=0.03, h_hi=0.2, n_scan=3, rtol=0.05)
    by_h = {round(p["h_s"], 9): p["rho"] for p in sl["scan"]}
    assert by_h[round(lp.h, 9)] == pytest.approx(lin.rho_decaying, abs=1e-12)
    assert sl["limit_s"] is not None and sl["limit_s"] >= lp.h
    assert sl["status"] in ("found", "stable over the scan")
    assert sl["first_failing_reason"] in (None, "no trim", "unstable")


def test_gain_interval_leaves_neutral_modes_out():
    """A neutral eigenvalue on the unit circle, decoupled from the channel, does not make every gain unstable."""
    from harness.stability.truth_modes import _gain_interval
    Aol = np.diag([1.0 + 5e-11, 0.5])
    BC = np.array([[0.0, 0.0], [0.0, -0.3]])                  # x2+ = (0.5 - 0.3 k) x2: stable for -1.67 < k < 5
    assert _gain_interval(Aol, BC) == (None, None)            # counted, the neutral mode fails k = 1 itself
    lo, hi = _gain_interval(Aol, BC, n_neutral=1)
    assert lo is None and hi == pytest.approx(5.0, rel=1e-3)


def test_shipped_slope6dof_is_stable_under_a_jacobi_master_at_twice_its_step():
    """Round 4's margin constraint (docs/law_tuning.md section 3, EQUATIONS 26.8): the shipped slope-6dof's loop,
    at its level trim under the Jacobi master (every FMU on the values of t_n, 25.7), is linearly stable at 2 x the
    shipped step, i.e. its Jacobi step limit is >= 0.1 s (0.1173 s measured, 0.04904 s with round 3's tuning, whose
    loop failed here).  The scan continues the trim from 0.05 s to 0.1 s."""
    from harness.stability.truth import jacobi_guess
    sc = load_scenario("slope-6dof")
    lg = loop_system(sc)
    lj = loop_system(sc, master="jacobi")
    trj = loop_trim(lj, guess=jacobi_guess(lj, lg, loop_trim(lg)["x"]))
    sl = loop_step_limit(sc, 0.0, trj["x"], sc.step_s, h_lo=sc.step_s, h_hi=2.0 * sc.step_s, n_scan=2,
                         master="jacobi")
    rho = {round(p["h_s"], 9): p["rho"] for p in sl["scan"]}
    assert set(rho) == {0.05, 0.1}, sl["scan"]
    assert rho[0.1] is not None and rho[0.1] < 1.0, sl          # a trim at 0.1 s, every decaying mode inside
    assert sl["status"] == "stable over the scan" and sl["limit_s"] == pytest.approx(0.1, rel=1e-12)
