"""The ``auvbf stability`` analysis of one scenario: every point, the co-simulation checks, the report.

This module holds :func:`offset_scenario` (the scenario of the co-simulation
checks: horizontal straight path, frozen adaptation, offset start), the
co-simulation runner and the step-limit check (``_default_runner``, ``_run``,
``_step_limit_check``), the per-point report and the method notes of
``stability.json`` (``_point_report``, ``_method_notes``), the two step
limits side by side with what each promises (``_step_limits``) and
:func:`run_stability`, which runs the whole analysis (with the mission step
limit of :mod:`harness.stability.mission`) and writes ``stability.json`` and
the figures, with the offset, step factors and Jacobian tolerance of the
checks.
"""
import functools
import math
import pathlib

import numpy as np

from auvcore.paths import FrozenArcPath, make_path
from fmu_controller.params import THETA_NAMES
from fmu_plant.ports import STATES as PLANT_STATES
from harness.engines.cosim import MASTERS
from harness.stability.figures import FIGURES, _plot_all
from harness.stability.linearize import CD_STEP, LINEARIZE_EPS, linearize_point, modal_table
from harness.stability.margins import _finite, loop_margins, loop_transfer
from harness.stability.mission import MISSION_H_HI_S, mission_step_limit
from harness.stability.operating_points import analysis_points, trim
from harness.stability.sampled_data import (STEP_SEARCH_MAX_S, continuous_offset_response, max_stable_step,
                                            predict_offset_response, spectral_radius)
from harness.stability.systems import (ERROR_STATES, FRAME_INPUTS, StabilityError, _to_inertial,
                                       frozen_controller, true_estimates)

__all__ = ["offset_scenario", "run_stability", "JACOBIAN_RTOL", "Z_OFFSET_M", "STEP_FACTORS", "MISSION_MASTERS",
           "LINEAR_PROMISE"]

#: Largest accepted row-normalised disagreement between the two Jacobians.
JACOBIAN_RTOL = 1e-5
#: Offset in z_F (m) of the linear-versus-co-simulation check (item 5a of the issue).
Z_OFFSET_M = 0.2
#: Factors of the predicted largest stable step for the co-simulation runs (below, above).
STEP_FACTORS = (0.8, 1.25)
#: Master orders whose mission step limit run_stability searches by default.  Gauss-Seidel only: each search
#: co-simulates the whole scenario 10-12 times, its first run at the scenario's own step (about 10 s through the
#: FMUs for the slope's 200 s), which roughly doubles the cost of ``auvbf stability``; a Jacobi search would
#: double it again.  ``run_stability(..., mission_masters=MASTERS)`` adds it.
MISSION_MASTERS = ("gauss-seidel",)
#: What max_stable_step_s (the linear limit) promises.
LINEAR_PROMISE = ("the sampled-data loop linearised around the horizontal straight line with the true parameters "
                  "(adaptation frozen) is stable at every step below it: small offsets from that line only, not "
                  "the mission's start, curved path or adaptation")


# ---------------------------------------------------------------------------------------------
# Scenario of the co-simulation checks.
# ---------------------------------------------------------------------------------------------

def offset_scenario(scenario, point, offset, t_end):
    """Scenario for the co-simulation checks: horizontal straight path, frozen adaptation, offset start.

    The plant starts at the trim of ``point`` (a horizontal straight-line
    point) plus ``offset`` in error coordinates, the target at s = 0.

    Parameters
    ----------
    scenario : harness.scenario.Scenario
    point : TrimPoint
        On the horizontal straight line (theta_F = c_c = 0).
    offset : sequence of 6 floats
        Initial deviation (ERROR_STATES).
    t_end : float
        End time (s).

    Returns
    -------
    harness.scenario.Scenario
        Controller on ``path = "straight"``, ``adapt = false`` with the point's
        frozen estimates, ``s0 = 0``.
    """
    if point.theta_F != 0.0 or point.c_c != 0.0:
        raise StabilityError("offset_scenario needs the horizontal straight-line point")
    y0 = _to_inertial(tuple(point.xi + np.asarray(offset, dtype=float)), make_path("straight"), 0.0)
    plant = dict(zip(("x0", "z0", "theta0", "u0", "w0", "q0"), (float(v) for v in y0)))
    ctrl = {"path": "straight", "s0": 0.0, "adapt": False}
    ctrl.update({n + "_hat0": float(getattr(point.cp, n + "_hat0")) for n in THETA_NAMES})
    return scenario.replace(plant=plant, controller=ctrl, t_end=float(t_end))


# ---------------------------------------------------------------------------------------------
# 7. Co-simulation runner.
# ---------------------------------------------------------------------------------------------

def _default_runner():
    try:
        from harness.engines.cosim import run_cosim
    except ImportError:
        from harness.engines.sampled import run_sampled
        return run_sampled
    return run_cosim


def _runner_name(runner):
    f = runner.func if isinstance(runner, functools.partial) else runner
    return f"{getattr(f, '__module__', '?')}.{getattr(f, '__name__', repr(f))}"


def _run(runner, scenario, h, master, t_end):
    """Run the co-simulation; arithmetic failures of a diverging run become status 'failed'."""
    try:
        res = runner(scenario, h, master=master, t_end=t_end)
    except (ArithmeticError, ValueError) as exc:
        return None, "failed", f"{type(exc).__name__}: {exc}"
    if getattr(res, "interrupted", False):          # Ctrl-C is the user's, not a verdict on the step
        raise KeyboardInterrupt
    return res.columns, getattr(res, "status", "ok"), getattr(res, "reason", "")


def _deviation(columns, point):
    """max(|x_F - x_F*|, |z_F - z_F*|) per recorded step (inf where not finite)."""
    d = np.maximum(np.abs(columns["x_F"] - point.xi[0]), np.abs(columns["z_F"] - point.xi[1]))
    d[~np.isfinite(d)] = np.inf
    return d


def _step_limit_check(runner, scenario, lin, master, h_max, offset, t_end, rho_of=None):
    """Co-simulate at STEP_FACTORS x h_max; classify bounded (below) and growing (above).

    ``rho_of(h)``: the spectral radius the limit comes from (default: the paper law's
    ZOH linearisation ``lin``; the sampled design passes its one-step map's)."""
    out = {"h_max_s": h_max}
    d0 = float(np.max(np.abs(offset[:2])))
    for tag, factor in zip(("below", "above"), STEP_FACTORS):
        h = factor * h_max
        scn = offset_scenario(scenario, lin.point, offset, t_end)
        cols, status, reason = _run(runner, scn, h, master, t_end)
        dev = _deviation(cols, lin.point) if cols is not None and len(cols["time"]) else np.array([np.inf])
        n = len(dev)
        tail = dev[-max(1, n // 5):]
        max_dev = float(np.max(dev))
        final_dev = float(np.max(tail))
        grew = status != "ok" or not math.isfinite(max_dev) or max_dev > 10.0 * d0
        bounded = status == "ok" and math.isfinite(max_dev) and max_dev <= 5.0 * d0 and final_dev < d0
        out[tag] = {"factor": factor, "step_s": h, "status": status, "reason": reason,
                    "rho": spectral_radius(lin, h, master) if rho_of is None else rho_of(h),
                    "initial_deviation_m": d0,
                    "max_deviation_m": _finite(max_dev), "final_deviation_m": _finite(final_dev),
                    "bounded": bool(bounded), "grew": bool(grew),
                    "time": cols["time"].tolist() if cols is not None else [],
                    "deviation_m": [v if math.isfinite(v) else None for v in dev.tolist()]
                    if cols is not None else []}
    above = out["above"]
    if rho_of is None:
        out["confirmed"] = bool(out["below"]["bounded"] and above["grew"])
    else:
        # thrusters saturate: past the limit the offset ends in a bounded oscillation larger than it
        # started, not in unbounded growth; "not decaying" is the signature then
        not_decaying = above["grew"] or (above["final_deviation_m"] or 0.0) > d0
        above["not_decaying"] = bool(not_decaying)
        out["confirmed"] = bool(out["below"]["bounded"] and not_decaying)
        out["criterion"] = ("below: bounded by 5x the offset and ending below it; above: growing past 10x the "
                            "offset or ending above it (the thrusters' limits bound the growth)")
    return out


# ---------------------------------------------------------------------------------------------
# Report.
# ---------------------------------------------------------------------------------------------

def _map_rho(straight, h_limit):
    """``rho(h)`` of the sampled design's one-step map; near and past the limit a trim run cannot settle,
    so the fixed point is found by Newton from the one at 0.8 x the limit (Newton does not need it stable)."""
    from harness.stability.discrete_map import linearize_map
    base = linearize_map(straight, STEP_FACTORS[0] * h_limit)

    def rho(h):
        try:
            return linearize_map(straight, h, guess=base.x).rho
        except StabilityError:
            return None
    return rho


def _point_report(lin, step_s):
    pt = lin.point
    ev = lin.eigenvalues
    margins = {ch: loop_margins(loop_transfer(lin, ch), lin, ch) for ch in ("X", "M")}
    h_max = {m: max_stable_step(lin, m) for m in MASTERS}
    return {
        "label": pt.label, "kind": pt.kind, "adaptation": pt.adaptation,
        "s_path_m": pt.s_path, "x_path_m": pt.x_path, "theta_F_rad": pt.theta_F, "c_c_1_per_m": pt.c_c,
        "state": dict(zip(ERROR_STATES, (float(v) for v in pt.xi))),
        "inputs": dict(zip(FRAME_INPUTS, (float(v) for v in pt.inputs))),
        "inertial_state_at_target": dict(zip(PLANT_STATES, (float(v) for v in pt.inertial_state()))),
        "residual": pt.residual,
        "eigenvalues": [[float(v.real), float(v.imag)] for v in ev],
        "modes": modal_table(ev),
        "stable": lin.stable,
        "kinks": lin.kinks,
        "branch_eigenvalues": {k: [[float(v.real), float(v.imag)] for v in e]
                               for k, e in lin.branch_eigenvalues.items()},
        "margins": margins,
        "max_stable_step_s": {m: (None if v is None else (v if math.isfinite(v) else None))
                              for m, v in h_max.items()},
        "step_limit_status": {m: ("unstable at every step" if v is None else
                                  f"stable up to {STEP_SEARCH_MAX_S:g} s" if not math.isfinite(v) else "found")
                              for m, v in h_max.items()},
        "spectral_radius_at_scenario_step": {m: spectral_radius(lin, step_s, m) for m in MASTERS},
        "jacobian_rel_diff": lin.jacobian_rel_diff,
        "jacobian_max_rel_diff": float(max(lin.jacobian_rel_diff.values())),
        "kink_rel_diff": lin.kink_rel_diff,
    }


def _method_notes(scenario):
    return {
        "error_coordinates": "State (x_F, z_F, theta_rel, u, w, q): the along-path offset x_F of the vehicle "
                             "from the virtual target replaces x and s, which both grow at s_dot (no "
                             "equilibrium). The target's motion is the input s_dot of the plant seen from the "
                             "frame (eqs 6-7); with the adaptation frozen the controller seen from the frame "
                             "is static. In inertial coordinates the dropped direction is one zero eigenvalue "
                             "(x and s translating together).",
        "frozen_curvature": "Each point is analysed on the circular arc (FrozenArcPath) with the point's "
                            "tangent angle and curvature, g_c = 0; the current's direction relative to the "
                            "path is frozen at the point (exact on straight segments).",
        "adaptation": "Estimates frozen (adapt = false) at the true plant values ('true') or at Table 2's "
                      "initial estimates ('initial').",
        "linearize": f"control.linearize one-sided differences with eps = {LINEARIZE_EPS:g}, cross-checked "
                     f"against central differences with step {CD_STEP:g} x max(1, |value|); "
                     "disagreement row-normalised.",
        "sampled_data": "ZOH of the frame plant (expm of the augmented matrix; the explicit Euler step of s "
                        "is a ZOH of s_dot) closed by the sampled static controller; Gauss-Seidel "
                        "u_n = g(y_n, s_n); Jacobi u_n = g(y_{n-1}, s_n), state (xi_n, zeta_n).",
        "step_limit": "max_stable_step_s is the first h where the spectral radius reaches 1 (bisection to "
                      "1e-7 relative). euler_step_limit_2_over_k2_s is the limit of the explicit Euler step of the "
                      "target alone (s_dot = ... + k2 x_F, eigenvalue 1 - k2 h = -1); the master order does not "
                      "move it, since Jacobi delays the plant outputs, not s.",
        "jacobian_default_eps": "jacobian_max_rel_diff_default_eps: the same cross-check of the reference point "
                                "with python-control's default eps = 1e-6.",
        "margins": "Loop broken at X (M and s_dot closed) and at M (X and s_dot closed); L = -G in the "
                   "negative-feedback convention; None = infinite (no crossover).",
        "checks": f"Co-simulation on the horizontal straight path from z_F offset {Z_OFFSET_M} m, adaptation "
                  f"frozen at the true values; step-limit runs at {STEP_FACTORS[0]} and {STEP_FACTORS[1]} x "
                  "the predicted largest stable step; bounded: max deviation <= 5 x initial and last fifth "
                  "< initial; grew: failed, non-finite or max deviation > 10 x initial.",
        "scenario_step_s": scenario.step_s,
    }


def _step_limits(linear, missions, masters):
    """``stability.json``'s ``step_limits``: the linear and the mission limit side by side, with their promises.

    The flat keys are those of the first of ``masters`` (gauss-seidel when
    none); ``by_master`` holds the same keys for every master order.
    """
    def one(m):
        r = missions.get(m)
        lin = linear.get(m)
        mis = r["limit_s"] if r else None
        return {"linear_s": lin, "linear_promise": LINEAR_PROMISE,
                "mission_s": mis, "mission_first_failing_s": r["first_failing_s"] if r else None,
                "mission_status": r["status"] if r else "not computed",
                "mission_promise": r["promise"] if r else "not computed (mission=False, or the master order is "
                                                          "not in mission_masters)",
                "mission_over_linear": (mis / lin) if (mis is not None and lin) else None}
    master = masters[0] if masters else "gauss-seidel"
    return {"master": master, **one(master), "by_master": {m: one(m) for m in MASTERS}}


def run_stability(scenario, out_dir, runner=None, plots=True, mission=True, mission_masters=MISSION_MASTERS):
    """Run the whole analysis for one scenario; write ``stability.json`` and the figures.

    Parameters
    ----------
    scenario : harness.scenario.Scenario
    out_dir : path
        Output folder (created).
    runner : callable, optional
        ``runner(scenario, step_s, master=..., t_end=...)`` returning an
        object with ``.columns`` (harness.engines.sampled.RESULT_COLUMNS) and
        ``.status``.  Default: :func:`harness.engines.cosim.run_cosim` (FMUs from
        ``dist``) when importable at call time, else
        :func:`harness.engines.sampled.run_sampled`.
    plots : bool
        Write the figures (:data:`FIGURES`).
    mission : bool
        Also search the mission step limit (:func:`harness.stability.mission.mission_step_limit`
        with its defaults, through ``runner``): the largest step at which the
        whole scenario still meets the convergence numbers.
    mission_masters : sequence of str
        The master orders of that search (default :data:`MISSION_MASTERS`,
        Gauss-Seidel only; each order costs one search).

    Returns
    -------
    dict
        The contents of ``stability.json``.  Top-level ``eigenvalues``,
        ``stable``, ``margins``, ``max_stable_step_s`` are those of the
        horizontal straight-line point with the true parameters;
        ``operating_points`` holds every point; ``jacobian_max_rel_diff`` is
        the largest over all points; ``linear_vs_cosim_max_abs_diff_m`` is the
        largest |z_F| difference of check 5a.  With ``mission``,
        ``mission_step_limit`` is ``{master: result}`` for each of
        ``mission_masters``; ``step_limits`` (always) puts the linear limit and
        the mission limit side by side with what each promises
        (:data:`LINEAR_PROMISE`, the search's ``promise``).  With
        ``design = "sampled"`` the linearisation above is the paper law's
        with the scenario's gains (``paper_law_note``);
        ``sampled_design_linear`` holds
        :func:`harness.stability.discrete_map.linear_step_limit` (the design's
        own one-step map) and ``step_limits``' Gauss-Seidel ``linear_s`` and
        ``linear_promise`` come from it (the paper law's value kept as
        ``paper_law_linear_s``; Jacobi: not computed).
    """
    runner = _default_runner() if runner is None else runner
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    pp, cp0 = scenario.plant, scenario.controller
    freezes = (("true", true_estimates(pp)), ("initial", cp0.theta_hat0()))
    lins, reports, failures = [], [], []
    for ap in analysis_points(cp0):
        label = ap["label"]
        path = FrozenArcPath(ap["theta_F"], ap["c_c"], name=label)
        guess = None
        for adaptation, theta_hat in freezes:
            cp = frozen_controller(cp0, theta_hat)
            try:
                pt = trim(pp, cp, path, label, ap["kind"], adaptation, ap["s"], ap["x"], guess=guess)
            except StabilityError as exc:
                failures.append({"label": label, "adaptation": adaptation, "reason": str(exc)})
                continue
            guess = pt.xi if adaptation == "true" else guess
            lin = linearize_point(pt)
            lins.append(lin)
            rep = _point_report(lin, scenario.step_s)
            rep["c_c_path_1_per_m"] = ap["c_c_path"]
            rep["also_at_x_m"] = ap["also_at_x"]
            reports.append(rep)
    primary = next((lin for lin in lins if lin.point.label == "straight" and lin.point.adaptation == "true"), None)
    if primary is None:
        raise StabilityError(f"{scenario.name}: no operating point on the straight line with the true parameters")
    prim = reports[lins.index(primary)]

    # Check 5a: linear versus co-simulated z_F from an offset.
    offset = np.zeros(6)
    offset[1] = Z_OFFSET_M
    taus = [m["time_constant_s"] for m in prim["modes"] if m["time_constant_s"]]
    t_a = float(min(60.0, max(20.0, 5.0 * max(taus)))) if taus else 30.0
    h = scenario.step_s
    n_a = int(round(t_a / h))
    scn = offset_scenario(scenario, primary.point, offset, t_a)
    cols, status, reason = _run(runner, scn, h, "gauss-seidel", t_a)
    lin_pred = predict_offset_response(primary, h, n_a, offset)
    t_lin = np.arange(n_a + 1) * h
    cont_pred = continuous_offset_response(primary, t_lin[:: max(1, n_a // 400)], offset)
    if cols is not None and status == "ok" and len(cols["time"]) == n_a + 1:
        diff = np.abs(cols["z_F"] - lin_pred[:, 1])
        lin_vs_cosim = float(np.max(diff))
        cont_t = t_lin[:: max(1, n_a // 400)]
        cont_vs_cosim = float(np.max(np.abs(np.interp(cont_t, cols["time"], cols["z_F"]) - cont_pred[:, 1])))
    else:
        lin_vs_cosim = cont_vs_cosim = None
    k = max(1, int(math.ceil((n_a + 1) / 1500)))           # JSON and figure keep <= 1500 samples
    check_a = {"master": "gauss-seidel", "step_s": h, "t_end_s": t_a, "offset_z_F_m": Z_OFFSET_M,
               "status": status, "reason": reason, "max_abs_diff_m": lin_vs_cosim,
               "continuous_linear_max_abs_diff_m": cont_vs_cosim, "samples_every": k,
               "time": t_lin[::k].tolist(), "z_F_linear": lin_pred[::k, 1].tolist(),
               "z_F_cosim": cols["z_F"][::k].tolist() if cols is not None else [],
               "time_continuous": t_lin[:: max(1, n_a // 400)].tolist(),
               "z_F_continuous_linear": cont_pred[:, 1].tolist()}

    # Check 5b: co-simulations just below and above the predicted step limit.  With design = "sampled"
    # the limit tested is the design's own (its one-step map, discrete_map.py; Gauss-Seidel only).
    sdl = None
    if cp0.design == "sampled":
        from harness.stability.discrete_map import linear_step_limit, straight_scenario
        sdl = linear_step_limit(scenario)
        straight = straight_scenario(scenario)
    check_b = {}
    for m in MASTERS:
        hm = prim["max_stable_step_s"][m] if sdl is None else (sdl["limit_s"] if m == sdl["master"] else None)
        if hm is None:
            why = ("no finite stability limit" if sdl is None else
                   f"not computed: the sampled design's one-step map is built for the {sdl['master']} order only")
            check_b[m] = {"h_max_s": None, "confirmed": None if sdl is not None else False, "reason": why}
            continue
        rho_of = None if sdl is None else _map_rho(straight, hm)
        t_b = float(max(20.0, 400 * STEP_FACTORS[1] * hm)) if sdl is None else float(max(60.0, 60 * hm))
        check_b[m] = _step_limit_check(runner, scenario, primary, m, hm, offset, t_b, rho_of=rho_of)

    # The mission step limit: the whole scenario, by bisection on the step.
    # (the sampled design is searched up to its linear limit: the default 0.2 s is below what it reaches)
    mkw = {} if sdl is None or not sdl["limit_s"] else {"h_hi": max(MISSION_H_HI_S, float(sdl["limit_s"]))}
    missions = {m: mission_step_limit(scenario, runner, master=m, **mkw) for m in mission_masters} if mission else {}

    report = {
        "scenario": scenario.name, "description": scenario.description, "runner": _runner_name(runner),
        "method": _method_notes(scenario),
        "primary_point": {"label": "straight", "adaptation": "true"},
        "eigenvalues": prim["eigenvalues"], "modes": prim["modes"], "stable": prim["stable"],
        "operating_point": {"state": prim["state"], "inputs": prim["inputs"], "residual": prim["residual"]},
        "margins": prim["margins"], "max_stable_step_s": prim["max_stable_step_s"],
        "euler_step_limit_2_over_k2_s": 2.0 / cp0.k2,
        "spectral_radius_at_scenario_step": prim["spectral_radius_at_scenario_step"],
        "jacobian_max_rel_diff_default_eps": float(max(linearize_point(primary.point, eps=1e-6)
                                                       .jacobian_rel_diff.values())),
        "jacobian_max_rel_diff": float(max(r["jacobian_max_rel_diff"] for r in reports)),
        "jacobian_tolerance": JACOBIAN_RTOL,
        "linear_vs_cosim_max_abs_diff_m": lin_vs_cosim,
        "operating_points": reports, "failed_points": failures,
        "cosim_checks": {"offset_response": check_a, "step_limit": check_b},
        "figures": list(FIGURES) if plots else [],
    }
    if mission:
        report["mission_step_limit"] = missions
    report["step_limits"] = _step_limits(prim["max_stable_step_s"], missions, tuple(mission_masters) if mission else ())
    # --- design = "sampled": the linear limit from the design's own one-step map (discrete_map.py) -------------
    # The analysis above linearises the PAPER law (law.evaluate on force actuators) with this scenario's gains; it
    # stays in the report under its old keys, labelled, and step_limits' linear limit comes from the one-step map.
    if cp0.design == "sampled":
        from harness.stability.discrete_map import SAMPLED_DESIGN_PROMISE
        report["sampled_design_linear"] = sdl
        report["stable"] = bool(sdl["rho_at_scenario_step"] is not None and sdl["rho_at_scenario_step"] < 1.0)
        report["paper_law_stable"] = prim["stable"]
        report["paper_law_note"] = (
            "design = 'sampled': eigenvalues, modes, margins, max_stable_step_s, spectral_radius_at_scenario_step, "
            "operating_points and the cosim_checks' predictions are those of the PAPER law (fmu_controller/law.py "
            "on free X, M, no thrusters) with this scenario's gains, not of the design this scenario flies; the "
            "design's own linear limit is sampled_design_linear (its one-step map), step_limits.linear_s is that, "
            "cosim_checks.step_limit co-simulates the design at 0.8 and 1.25 x it, and stable is its one-step map's "
            "rho < 1 at the scenario's step (paper_law_stable: the paper law's).")
        report["method"]["sampled_design_linear"] = sdl["method"]
        sl = report["step_limits"]
        for m, entry in [(sl["master"], sl)] + list(sl["by_master"].items()):
            entry["paper_law_linear_s"] = entry["linear_s"]
            if m == sdl["master"]:
                entry["linear_s"], entry["linear_promise"] = sdl["limit_s"], SAMPLED_DESIGN_PROMISE
                entry["linear_source"] = f"sampled_design_linear (one-step map, status: {sdl['status']})"
            else:
                entry["linear_s"], entry["linear_source"] = None, "not computed"
                entry["linear_promise"] = (f"not computed: the sampled design's one-step map is built for the "
                                           f"{sdl['master']} order only")
            mis, lin_s = entry["mission_s"], entry["linear_s"]
            entry["mission_over_linear"] = (mis / lin_s) if (mis is not None and lin_s) else None
    # --- end design = "sampled" ---------------------------------------------------------------------------------
    if plots:
        _plot_all(report, lins, primary, out_dir)
    from harness.outputs.results import write_json
    write_json(out_dir / "stability.json", report)
    return report
