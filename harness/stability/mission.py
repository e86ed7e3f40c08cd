"""The mission step limit: the largest communication step at which the whole scenario still converges.

The linear limit of :mod:`harness.stability.sampled_data`
(``max_stable_step_s`` of ``stability.json``) is the first step at which the
sampled-data loop, linearised around the horizontal straight line with the
true parameters and the adaptation frozen, loses stability.  It says nothing
about the mission: its large initial errors (the slope start is 122 deg from
the approach angle), the curved path, the running adaptation and the
convergence numbers that the shipped scenarios are judged by.  The mission
limit is found by co-simulating the whole scenario (its own initial state,
path and ``t_end``) at a sequence of steps chosen by bisection, each run judged
by :func:`harness.campaigns.sweep.convergence` (docs/EQUATIONS.md section 10.1).

What the result promises, and what it does not:

* every step **tried** up to ``limit_s`` converged, and ``first_failing_s``,
  the smallest step tried that failed, did not; the bisection leaves them
  within ``rel_tol`` of each other;
* the steps **between** the tried ones were not run: bisection assumes that the
  convergence of the whole scenario switches once, from converging to not,
  between ``h_lo`` and ``h_hi`` (monotonicity in h).  Pure bisection cannot
  see a violation of that assumption, since every step it tries below the
  final ``limit_s`` converged by construction; the optional check runs at
  ``check_factors`` x the limit are independent samples below it that test
  the assumption, and are recorded (``failed_below_limit``,
  ``monotonic_in_tried_steps``).  If one fails, ``limit_s`` is lowered to the
  largest tried step below which every tried step converged, so the promise
  "every tried step <= limit_s converged" stays true.
"""
import functools
import math
import time

import numpy as np

__all__ = ["mission_step_limit", "MISSION_H_HI_S", "MISSION_REL_TOL", "MISSION_MAX_RUNS",
           "MISSION_CHECK_FACTORS", "CRITERION"]

#: Default upper end of the search (s): three times the slope scenario's linear limit 2/k2.
MISSION_H_HI_S = 0.2
#: Default relative width of the final bracket, first_failing_s / limit_s - 1.
MISSION_REL_TOL = 0.05
#: Default cap on the runs of the search (h_lo, h_hi and the bisection; the check runs come on top).
MISSION_MAX_RUNS = 10
#: Default factors of the limit found at which one more run each tests the single-threshold assumption.
MISSION_CHECK_FACTORS = (0.9, 0.7)
#: The convergence criterion of every run (harness.campaigns.sweep.convergence with its defaults).
CRITERION = ("the whole scenario (its initial state, path and t_end) with status ok, staying in the 0.1 m tube "
             "of |x_F|, |z_F| after first entering it, last-quarter |x_F|, |z_F| < 0.05 m and "
             "|u - u_d| < 0.01 m/s at the end (harness.campaigns.sweep.convergence)")

_ROUND_DIGITS = 4     # steps tried are rounded to 4 significant digits (readable, still strictly inside)


def _finite(v):
    return None if v is None or not math.isfinite(float(v)) else float(v)


def _round_inside(h, lo, hi):
    """``h`` to 4 significant digits, unless rounding puts it on or outside (lo, hi)."""
    r = float(f"{h:.{_ROUND_DIGITS - 1}e}")
    return r if lo < r < hi else h


def _runner_name(runner):
    f = runner.func if isinstance(runner, functools.partial) else runner
    return f"{getattr(f, '__module__', '?')}.{getattr(f, '__name__', repr(f))}"


def _judge(runner, scenario, h, master, purpose):
    """Run the whole scenario at step ``h``; return the run's record (see :func:`mission_step_limit`)."""
    from harness.campaigns.sweep import convergence
    t0 = time.perf_counter()
    try:
        res = runner(scenario, h, master=master, t_end=scenario.t_end)
        if getattr(res, "interrupted", False):      # Ctrl-C is the user's, not a verdict on the step
            raise KeyboardInterrupt
        cols, status, reason = res.columns, getattr(res, "status", "ok"), getattr(res, "reason", "")
    except (ArithmeticError, ValueError) as exc:     # a diverging run that a runner lets raise
        cols, status, reason = None, "failed", f"{type(exc).__name__}: {exc}"
    wall = time.perf_counter() - t0
    rec = {"step_s": float(h), "purpose": purpose, "converged": False, "status": status,
           "reason": " ".join(str(reason).split()), "settle_time_s": None, "last_quarter_max_abs_x_F": None,
           "last_quarter_max_abs_z_F": None, "final_u_err": None, "t_reached_s": 0.0, "wall_s": wall}
    if cols is None or len(cols["time"]) == 0:
        return rec
    u_d = scenario.controller.u_d
    t = np.asarray(cols["time"], dtype=float)
    ok_rows = np.isfinite(np.asarray(cols["z_F"], dtype=float))
    rec["t_reached_s"] = float(t[ok_rows][-1]) if ok_rows.any() else 0.0
    q = t >= t[0] + 0.75 * (t[-1] - t[0])
    with np.errstate(invalid="ignore"):
        rec["last_quarter_max_abs_x_F"] = _finite(np.max(np.abs(np.asarray(cols["x_F"])[q])))
        rec["last_quarter_max_abs_z_F"] = _finite(np.max(np.abs(np.asarray(cols["z_F"])[q])))
    rec["final_u_err"] = _finite(float(cols["u"][-1]) - u_d)
    c = convergence(cols, u_d)
    rec["settle_time_s"] = _finite(c["settle_time_s"])
    rec["converged"] = bool(status == "ok" and c["converged"])
    if status == "ok" and not rec["converged"]:
        why = []
        if not ok_rows.all():
            why.append(f"z_F not finite after t = {rec['t_reached_s']:.4g} s (no divergence guard in this runner)")
        if not c["stays"]:
            why.append("never enters the 0.1 m tube" if c["first_entry_s"] is None
                       else f"leaves the 0.1 m tube after first entering it at {c['first_entry_s']:.4g} s")
        if not c["last_quarter_ok"]:
            vals = (rec["last_quarter_max_abs_x_F"], rec["last_quarter_max_abs_z_F"])
            why.append("last-quarter |x_F|, |z_F| not finite" if None in vals
                       else f"last-quarter max(|x_F|, |z_F|) = {max(vals):.3g} m >= 0.05 m")
        if not c["u_ok"]:
            ue = rec["final_u_err"]
            why.append("final u not finite" if ue is None else f"final |u - u_d| = {abs(ue):.3g} m/s >= 0.01 m/s")
        rec["reason"] = "not converged: " + "; ".join(why)
    return rec


def _promise(name, master, t_end, limit, first_failing, n_tried_below, n_checks, monotonic, status):
    where = f"the whole {name} scenario (t_end = {t_end:g} s, {master})"
    if status == "fails at the scenario step":
        return f"none: {where} does not converge at its own step"
    if status == "at least h_hi":
        return (f"{where} converges at every step tried up to {limit:.4g} s, the top of the search: the limit "
                f"is >= {limit:.4g} s; steps between the tried ones assumed to converge too (single threshold)")
    text = (f"{where} converges at every step tried up to {limit:.4g} s ({n_tried_below} steps) and not at "
            f"{first_failing:.4g} s; steps between the tried ones are assumed to converge too: bisection assumes "
            f"a single threshold between h_lo and h_hi")
    if not monotonic:
        return text + "; that assumption FAILED here (a tried step below the bisection's limit did not converge)"
    if n_checks:
        return text + f" ({n_checks} check runs below the limit found no counterexample)"
    return text


def mission_step_limit(scenario, runner, h_lo=None, h_hi=MISSION_H_HI_S, rel_tol=MISSION_REL_TOL,
                       max_runs=MISSION_MAX_RUNS, master="gauss-seidel", check_factors=MISSION_CHECK_FACTORS):
    """The largest communication step at which the whole scenario still converges, by bisection.

    Each run co-simulates the whole ``scenario`` (its own initial state, path
    and ``t_end``) at one step h and is judged by
    :func:`harness.campaigns.sweep.convergence` (:data:`CRITERION`): status ok, stays in
    the 0.1 m tube after first entering it, last-quarter |x_F|, |z_F| < 0.05 m,
    |u - u_d| < 0.01 m/s at the end.  The search runs ``h_lo`` (which must
    converge), then ``h_hi``, then bisects the bracket on a log scale (each new
    step the geometric mean of the bracket, rounded to 4 significant digits)
    until ``first_failing_s / limit_s - 1 <= rel_tol`` or ``max_runs`` runs.

    Bisection **assumes monotonicity**: that the scenario converges below one
    threshold step and not above it.  Steps between the tried ones are not
    run.  Pure bisection cannot detect a violation (every step it tries below
    its final limit converged, by construction), so after the search one run
    at each of ``check_factors`` x the limit samples the range below it; a
    failure there is recorded (``failed_below_limit``,
    ``monotonic_in_tried_steps`` False) and ``limit_s`` is lowered to the
    largest tried step with every tried step up to it converged.

    Parameters
    ----------
    scenario : harness.scenario.Scenario
        Run as it is, for its whole ``t_end``.
    runner : callable
        ``runner(scenario, step_s, master=..., t_end=...)`` returning an object
        with ``.columns`` (harness.engines.run.RESULT_COLUMNS) and ``.status``,
        ``.reason``: :func:`harness.engines.cosim.run_cosim` (through the FMUs, e.g.
        ``functools.partial(run_cosim, fmu_dir=...)``) or
        :func:`harness.engines.sampled.run_sampled` (the plain-Python twin, the same
        numbers).  An ArithmeticError or ValueError it raises counts as a
        failed run.
    h_lo : float, optional
        Lower end of the search (s); default ``scenario.step_s``.  If the
        scenario does not converge there, the result says so (``limit_s``
        None, ``reason``) and nothing else is run.
    h_hi : float
        Upper end of the search (s), > ``h_lo``.  If it converges too the
        result is ``limit_s = h_hi`` with ``status`` "at least h_hi".
    rel_tol : float
        Bracket width at which the bisection stops, > 0.
    max_runs : int
        Cap on the search's runs (h_lo and h_hi included), >= 2.
    master : {"gauss-seidel", "jacobi"}
    check_factors : sequence of float
        Factors in (0, 1) of the limit found at which one more run each tests
        the single-threshold assumption (skipped when at or below ``h_lo`` or
        already tried); ``()`` for none.

    Returns
    -------
    dict
        ``scenario``, ``master``, ``runner``, ``t_end_s``, ``h_lo_s``,
        ``h_hi_s``, ``rel_tol``, ``max_runs``, ``criterion`` (one line);
        ``limit_s`` (largest tried step with every tried step up to it
        converged; None when ``h_lo`` fails), ``first_failing_s`` (smallest
        tried step that failed; None if none failed), ``bracket_rel_width``
        (``first_failing_s / limit_s - 1``), ``tolerance_met``, ``status``
        ("found", "found, not a single threshold" (a check run
        failed), "at least h_hi", "fails at the scenario step", or "bracket
        wider than rel_tol after max_runs runs"), ``reason`` (why there is no
        limit; empty otherwise), ``bisection_limit_s`` and
        ``bisection_first_failing_s`` (the search's bracket before the
        checks), ``checks`` (the steps of the check runs),
        ``failed_below_limit`` (tried steps below ``bisection_limit_s`` that
        failed), ``monotonic_in_tried_steps``, ``monotonicity_note``,
        ``promise`` (one line: what ``limit_s`` promises), ``runs`` (in the
        order run, each ``step_s``, ``purpose`` ("h_lo", "h_hi", "bisection",
        "check"), ``converged``, ``status``, ``reason`` (the runner's, or which
        part of the criterion failed), ``settle_time_s``,
        ``last_quarter_max_abs_x_F``, ``last_quarter_max_abs_z_F``,
        ``final_u_err``, ``t_reached_s``, ``wall_s``) and ``wall_s`` (the
        whole search).
    """
    from harness.engines.cosim import MASTERS
    if master not in MASTERS:
        raise ValueError(f"master = {master!r} is not one of {MASTERS}")
    h_lo = float(scenario.step_s if h_lo is None else h_lo)
    h_hi = float(h_hi)
    if not (math.isfinite(h_lo) and math.isfinite(h_hi) and 0.0 < h_lo < h_hi):
        raise ValueError(f"need 0 < h_lo < h_hi, finite; got h_lo = {h_lo!r}, h_hi = {h_hi!r}")
    if not (rel_tol > 0.0):
        raise ValueError(f"rel_tol = {rel_tol!r} must be > 0")
    if int(max_runs) < 2:
        raise ValueError(f"max_runs = {max_runs!r} must be >= 2 (h_lo and h_hi)")
    if any(not 0.0 < f < 1.0 for f in check_factors):
        raise ValueError(f"check_factors = {tuple(check_factors)!r} must lie in (0, 1)")
    t0 = time.perf_counter()
    runs = []

    def run(h, purpose):
        rec = _judge(runner, scenario, h, master, purpose)
        runs.append(rec)
        return rec["converged"]

    out = {"scenario": scenario.name, "master": master, "runner": _runner_name(runner),
           "t_end_s": float(scenario.t_end), "h_lo_s": h_lo, "h_hi_s": h_hi, "rel_tol": float(rel_tol),
           "max_runs": int(max_runs), "criterion": CRITERION}
    lo = hi = None
    if not run(h_lo, "h_lo"):
        r = runs[0]
        status, reason = "fails at the scenario step", (f"the scenario does not converge at h_lo = {h_lo:g} s: "
                                                        f"{r['reason'] or r['status']}")
    elif run(h_hi, "h_hi"):
        lo, status, reason = h_hi, "at least h_hi", ""
    else:
        lo, hi = h_lo, h_hi
        while hi / lo - 1.0 > rel_tol and len(runs) < max_runs:
            mid = _round_inside(math.sqrt(lo * hi), lo, hi)
            if run(mid, "bisection"):
                lo = mid
            else:
                hi = mid
        status = "found" if hi / lo - 1.0 <= rel_tol else "bracket wider than rel_tol after max_runs runs"
        reason = ""
    out["bisection_limit_s"], out["bisection_first_failing_s"] = lo, hi

    # Independent samples below the limit: the single-threshold assumption, tested.
    checks = []
    if lo is not None:
        tried = [r["step_s"] for r in runs]
        for f in check_factors:
            h = _round_inside(f * lo, h_lo, lo)
            if h <= h_lo or any(abs(h - t) <= 1e-9 * t for t in tried):
                continue
            run(h, "check")
            tried.append(h)
            checks.append(h)
    failed_below = sorted(r["step_s"] for r in runs if lo is not None and r["step_s"] < lo and not r["converged"])
    monotonic = not failed_below

    # limit_s: the largest tried step below the smallest failing tried step (= lo when monotonic).
    if lo is None:
        limit, first_failing = None, h_lo
    else:
        fails = [r["step_s"] for r in runs if not r["converged"]]
        first_failing = min(fails) if fails else None
        limit = max(r["step_s"] for r in runs             # h_lo is among them: every other step is > h_lo
                    if r["converged"] and (first_failing is None or r["step_s"] < first_failing))
        if not monotonic:
            status = "found, not a single threshold"
    width = (first_failing / limit - 1.0) if (limit is not None and first_failing is not None) else None
    n_below = sum(1 for r in runs if limit is not None and r["converged"] and r["step_s"] <= limit)
    out.update({
        "limit_s": limit, "first_failing_s": first_failing, "bracket_rel_width": width,
        "tolerance_met": bool(status == "at least h_hi" or (width is not None and width <= rel_tol)),
        "status": status, "reason": reason, "checks": checks, "failed_below_limit": failed_below,
        "monotonic_in_tried_steps": monotonic,
        "monotonicity_note": ("bisection assumes a single threshold between h_lo and h_hi; its own runs below its "
                              "limit converged by construction, so only the check runs can contradict it: "
                              + (f"{len(checks)} check runs at {', '.join(f'{h:.4g}' for h in checks)} s, "
                                 + ("all converged" if monotonic else
                                    f"failed at {', '.join(f'{h:.4g}' for h in failed_below)} s")
                                 if checks else "no check runs")),
        "promise": _promise(scenario.name, master, scenario.t_end, limit, first_failing, n_below, len(checks),
                            monotonic, status),
        "runs": runs, "wall_s": time.perf_counter() - t0,
    })
    return out
