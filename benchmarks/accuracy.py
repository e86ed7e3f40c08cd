"""Accuracy against cost: z_F error against a tight monolithic run for h = 0.04 ... 0.0025 s, both masters.

    python benchmarks/accuracy.py [--out FILE.json] [--engine fmu|sampled] [--cpu N]

For the slope and sine missions, each communication step h in ``STEPS`` and
each master order, the co-simulation runs through the two real FMUs
(``--engine fmu``, the default) and is compared with a monolithic run at
rtol 1e-10, atol 1e-11 (DOP853, max_step 0.05 s) sampled every 0.04 s (a
multiple of every h): the largest |z_F difference| over the mission, the
observed order of convergence ``log2(d(2h) / d(h))`` between successive steps
and a least-squares order over all of them, and the wall time (cost).

The same table decides the default communication step (docs/EQUATIONS.md
section 10): the largest h at which both scenarios, through the FMUs,
converge — after first entering the 0.1 m tube they stay inside,
last-quarter |x_F|, |z_F| < 0.05 m, |u - u_d| < 0.01 m/s at the end — with a
settle time within 10 % of the monolithic engine's.  It prints which h the
rule selects (Gauss-Seidel, the master's default order; Jacobi's choice is
printed too) and compares it with ``harness.scenario.DEFAULT_STEP_S``.

``--engine sampled`` uses ``run_sampled`` (bit-identical to the FMUs, much
cheaper) for the table; in both modes the FMUs and ``run_sampled`` are run at
the selected step and at DEFAULT_STEP_S and their results asserted equal bit
for bit.  Pinned to one CPU (the wall times are single-core).
"""
import sys
import math
import time

import numpy as np

from _common import base_parser, build_fmus, machine, pin_one_core, table, write_json

STEPS = (0.04, 0.02, 0.01, 0.005, 0.0025)
DT_REF = 0.04          # s, reference sample interval (a multiple of every h)
SETTLE_TOL = 0.10      # settle time within 10 % of the monolithic engine's


def max_dz(cols, ref):
    """Largest |z_F - z_F,ref| on the reference grid (every DT_REF s) over the common time span."""
    t = np.asarray(cols["time"])
    if len(t) < 2:
        return float("nan")
    h = t[1] - t[0]
    k = int(round(DT_REF / h))
    z = np.asarray(cols["z_F"])[::k]
    n = min(len(z), len(ref["z_F"]))
    if not np.allclose(t[::k][:n], ref["time"][:n], rtol=0, atol=1e-9):
        raise AssertionError("time grids do not line up")
    return float(np.max(np.abs(z[:n] - ref["z_F"][:n])))


def run(engine, sc, h, master, fmu_dir):
    from harness.engines.cosim import run_cosim
    from harness.engines.sampled import run_sampled
    t0 = time.perf_counter()
    if engine == "fmu":
        r = run_cosim(sc, h, master, fmu_dir=fmu_dir)
        status, reason = r.status, r.reason
    else:
        # run_sampled has no divergence check: apply the master's (|z_F| beyond the limit, or NaN)
        from harness.engines.cosim import DIVERGENCE_LIMIT_M
        r = run_sampled(sc, h, master)
        status, reason = "ok", ""
        bad = np.nonzero(~(np.abs(r.columns["z_F"]) <= DIVERGENCE_LIMIT_M))[0]
        if len(bad):
            n = int(bad[0])
            status = "failed"
            reason = (f"|z_F| exceeds the divergence limit {DIVERGENCE_LIMIT_M:g} m at "
                      f"t = {r.columns['time'][n]:.6g} s")
            r.columns = {k: v[:n + 1] for k, v in r.columns.items()}
    return r.columns, status, reason, time.perf_counter() - t0


def main(argv=None):
    ap = base_parser(__doc__.splitlines()[0])
    ap.add_argument("--engine", choices=("fmu", "sampled"), default="fmu")
    args = ap.parse_args(argv)
    cpu = pin_one_core(args.cpu)
    print(f"pinned to CPU {cpu} (os.sched_setaffinity); engine for the table: {args.engine}")
    from harness.engines.cosim import run_cosim
    from harness.engines.monolithic import simulate_monolithic
    from harness.engines.sampled import RESULT_COLUMNS, run_sampled
    from harness.scenario import DEFAULT_STEP_S, load_scenario
    from harness.campaigns.sweep import convergence
    fmu_dir = build_fmus()
    res = {"machine": machine(cpu), "engine": args.engine, "steps": list(STEPS), "scenarios": {}}
    rows, orow = [], []
    passes = {}
    for name in ("slope", "sine"):
        sc = load_scenario(name)
        u_d = sc.controller.u_d
        t0 = time.perf_counter()
        mono = simulate_monolithic(sc.plant, sc.controller, sc.t_end, dt_out=DT_REF, rtol=1e-10, atol=1e-11)
        mono_wall = time.perf_counter() - t0
        if mono.status != "ok":
            raise SystemExit(f"{name}: monolithic reference failed: {mono.reason}")
        mc = convergence(mono.columns, u_d)
        ts_ref = mc["settle_time_s"]
        res["scenarios"][name] = {"monolithic": {"settle_time_s": ts_ref, "wall_s": mono_wall,
                                                 "converged": mc["converged"]}, "runs": []}
        rows.append([name, "monolithic rtol 1e-10", "", "", "", f"{ts_ref:.2f}", "", "yes" if mc["converged"] else "no",
                     f"{mono_wall:.1f}"])
        for master in ("gauss-seidel", "jacobi"):
            ds = []
            for h in STEPS:
                cols, status, reason, wall = run(args.engine, sc, h, master, fmu_dir)
                d = max_dz(cols, mono.columns) if status == "ok" else float("nan")
                c = convergence(cols, u_d) if status == "ok" else None
                ts = c["settle_time_s"] if c else None
                within = ts is not None and abs(ts - ts_ref) <= SETTLE_TOL * ts_ref
                ok = bool(c and c["converged"] and within)
                passes[(name, master, h)] = ok
                ds.append(d)
                order = math.log2(ds[-2] / d) if len(ds) > 1 and d > 0 and ds[-2] > 0 else float("nan")
                rec = {"master": master, "step_s": h, "status": status, "reason": reason, "max_abs_dz_F_m": d,
                       "order_vs_previous": order, "settle_time_s": ts, "settle_ratio": (ts / ts_ref if ts else None),
                       "convergence": c, "passes_rule": ok, "wall_s": wall}
                res["scenarios"][name]["runs"].append(rec)
                crit = ("failed: " + reason[:70]) if status != "ok" else (
                    ("stays" if c["stays"] else "leaves tube") + ", " + ("lq ok" if c["last_quarter_ok"] else "lq > 0.05")
                    + ", " + ("u ok" if c["u_ok"] else "u off"))
                rows.append([name, master, f"{h:g}", f"{d:.3e}", "" if math.isnan(order) else f"{order:.2f}",
                             "" if ts is None else f"{ts:.2f}", "" if ts is None else f"{ts / ts_ref:.3f}",
                             ("yes" if ok else "no") + f" ({crit})", f"{wall:.1f}"])
            good = [(h, d) for h, d in zip(STEPS, ds) if np.isfinite(d) and d > 0]
            slope = float(np.polyfit(np.log([h for h, _ in good]), np.log([d for _, d in good]), 1)[0]) \
                if len(good) >= 2 else float("nan")
            fine = [(h, d) for h, d in good if h <= 0.01]
            slope_fine = float(np.polyfit(np.log([h for h, _ in fine]), np.log([d for _, d in fine]), 1)[0]) \
                if len(fine) >= 2 else float("nan")
            res["scenarios"][name][f"order_fit_{master}"] = slope
            res["scenarios"][name][f"order_fit_fine_{master}"] = slope_fine
            orow.append([name, master, f"{slope:.2f}", f"{slope_fine:.2f}"])
    table("Accuracy against cost: largest |z_F - z_F,ref| over the mission, reference = monolithic at rtol 1e-10 "
          f"(engine: {args.engine}; wall = one run, one core)",
          ["scenario", "master", "h (s)", "max |dz_F| (m)", "order vs 2h", "settle (s)", "settle / ref",
           "passes rule", "wall (s)"], rows,
          "Rule (docs/EQUATIONS.md section 10): after first entering the 0.1 m tube it stays inside (stays), "
          "last-quarter |x_F|, |z_F| < 0.05 m (lq), |u - u_d| < 0.01 m/s at the end (u), and the settle time "
          "within 10 % of the monolithic engine's.")
    table("Observed order of convergence (least-squares slope of log max|dz_F| against log h)",
          ["scenario", "master", "all h", "h <= 0.01 s"], orow)

    selected = {}
    for master in ("gauss-seidel", "jacobi"):
        ok_h = [h for h in STEPS if passes[("slope", master, h)] and passes[("sine", master, h)]]
        selected[master] = max(ok_h) if ok_h else None
    res["selected_step_s"] = selected
    gs = selected["gauss-seidel"]
    print(f"\nrule selects the default step h = {gs} s (Gauss-Seidel); Jacobi: {selected['jacobi']} s; "
          f"harness.scenario.DEFAULT_STEP_S = {DEFAULT_STEP_S} s"
          + (" (agrees)" if gs == DEFAULT_STEP_S else " (DIFFERS: update DEFAULT_STEP_S)"))

    # The FMUs and the plain loop agree bit for bit at the selected step and the default step.
    equal = {}
    for h in sorted({x for x in (gs, DEFAULT_STEP_S) if x}):
        for name in ("slope", "sine"):
            sc = load_scenario(name)
            r = run_cosim(sc, h, "gauss-seidel", fmu_dir=fmu_dir)
            s = run_sampled(sc, h, "gauss-seidel")
            same = r.status == "ok" and all(np.array_equal(r.columns[k], s.columns[k]) for k in RESULT_COLUMNS)
            equal[f"{name}@{h}"] = same
            print(f"FMUs vs run_sampled, {name}, h = {h:g} s, Gauss-Seidel, whole mission: "
                  f"{'bit-identical' if same else 'DIFFERENT'}")
            assert same, f"{name} at h = {h}: the FMU co-simulation and run_sampled differ"
    res["fmu_equals_sampled"] = equal
    write_json(args.out, res)
    return 0


if __name__ == "__main__":
    sys.exit(main())
