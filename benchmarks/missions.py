"""Wall time and real-time factor of the paper's missions: FMUs at two steps, the monolithic engine.

    python benchmarks/missions.py [--out FILE.json] [--repeat 3] [--cpu N]

Pinned to one CPU (``os.sched_setaffinity``).  For the slope (200 s) and sine
(280 s) missions it times

* the co-simulation through both FMUs under the fmpy master (Gauss-Seidel) at
  h = 0.01 s and at the default communication step ``DEFAULT_STEP_S`` — the
  whole ``run_cosim`` call as a user sees it: unzipping and instantiating the
  FMUs, initialization, every macro step and the recording;
* the same loop without FMI (``run_sampled``, bit-identical results), for scale;
* the monolithic engine (``simulate_monolithic``) at its default tolerance
  (rtol 1e-8, atol 1e-9, DOP853, max_step 0.05 s), including the evaluation of
  its diagnostics on the 0.05 s output grid.

Real-time factor = simulated time / wall time.  Each is the best of
``--repeat`` runs (the least disturbed; all runs are in the JSON).  The issue's
target is checked on the first row: slope through the FMUs at h = 0.01 s in
under 1 s (real-time factor above 200).  The real scenarios (slope-real 220 s,
sine-real 300 s, design = "sampled") are timed at their own step (0.05 s) and
at 0.1 s, FMUs and plain loop (the monolithic engine cannot run them); issue
12's aim: slope-real through the FMUs at 0.05 s with a real-time factor of 400.
"""
import sys
import time

from _common import base_parser, build_fmus, machine, median, pin_one_core, table, write_json

TARGET_WALL_S = 1.0
#: Issue 12's aim: the slope-real mission (220 s) through the FMUs at its 20 Hz step, RTF >= 400.
TARGET_RTF_REAL = 400.0


def main(argv=None):
    ap = base_parser(__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--scenarios", default="slope,sine,slope-real,sine-real")
    args = ap.parse_args(argv)
    cpu = pin_one_core(args.cpu)
    print(f"pinned to CPU {cpu} (os.sched_setaffinity); best of {args.repeat}")
    from harness.engines.cosim import run_cosim
    from harness.engines.monolithic import simulate_monolithic
    from harness.engines.sampled import run_sampled
    from harness.scenario import DEFAULT_STEP_S, load_scenario
    fmu_dir = build_fmus()
    res = {"machine": machine(cpu), "repeat": args.repeat, "default_step_s": DEFAULT_STEP_S, "runs": []}
    rows = []
    for name in args.scenarios.split(","):
        sc = load_scenario(name)
        if sc.controller.design == "sampled":        # the real scenarios: their own step and 10 Hz; no continuous loop
            steps = (sc.step_s, 0.1)
            cases = [(f"FMUs + fmpy master, h = {h:g} s", "fmu", h) for h in steps]
            cases += [(f"plain loop (no FMI), h = {h:g} s", "sampled", h) for h in steps]
        else:
            cases = [(f"FMUs + fmpy master, h = {h:g} s", "fmu", h) for h in (0.01, DEFAULT_STEP_S)]
            cases += [(f"plain loop (no FMI), h = {h:g} s", "sampled", h) for h in (0.01, DEFAULT_STEP_S)]
            cases += [("monolithic DOP853, rtol 1e-8 (default)", "monolithic", None)]
        for label, engine, h in cases:
            walls = []
            for _ in range(args.repeat):
                t0 = time.perf_counter()
                if engine == "fmu":
                    r = run_cosim(sc, h, "gauss-seidel", fmu_dir=fmu_dir)
                    ok, steps = r.status == "ok", r.steps
                elif engine == "sampled":
                    r = run_sampled(sc, h, "gauss-seidel")
                    ok, steps = True, r.steps
                else:
                    r = simulate_monolithic(sc.plant, sc.controller, sc.t_end)
                    ok, steps = r.status == "ok", r.nfev
                walls.append(time.perf_counter() - t0)
                if not ok:
                    raise SystemExit(f"{name} {label}: run failed")
            best = min(walls)
            rec = {"scenario": name, "engine": engine, "step_s": h, "t_end_s": sc.t_end, "walls_s": walls,
                   "best_wall_s": best, "median_wall_s": median(walls), "rtf": sc.t_end / best,
                   ("steps" if engine != "monolithic" else "nfev"): steps}
            res["runs"].append(rec)
            rows.append([name, label, f"{sc.t_end:g}",
                         f"{steps}" + (" rhs evals" if engine == "monolithic" else ""),
                         f"{best:.2f}", f"{sc.t_end / best:.0f}",
                         f"{best / steps * 1e6:.1f}" if engine != "monolithic" else ""])
    table("Missions, one core (wall = best of the repeats; RTF = simulated time / wall)",
          ["scenario", "engine", "simulated (s)", "macro steps", "wall (s)", "RTF", "us per step"], rows)
    first = [r for r in res["runs"] if r["scenario"] == "slope" and r["engine"] == "fmu" and r["step_s"] == 0.01]
    if first:
        first = first[0]
        met = first["best_wall_s"] < TARGET_WALL_S
        res["target"] = {"slope_fmu_h0.01_wall_s": first["best_wall_s"], "rtf": first["rtf"],
                         "target_wall_s": TARGET_WALL_S, "met": met}
        print(f"\ntarget (slope through both FMUs at h = 0.01 s in < {TARGET_WALL_S:g} s, RTF > 200): "
              f"{first['best_wall_s']:.2f} s, RTF {first['rtf']:.0f}: {'MET' if met else 'NOT MET'}")
    real = [r for r in res["runs"] if r["scenario"] == "slope-real" and r["engine"] == "fmu"]
    if real:
        real = min(real, key=lambda r: r["step_s"])          # the scenario's own step (0.05 s)
        met = real["rtf"] >= TARGET_RTF_REAL
        res["target_real"] = {"slope_real_fmu_step_s": real["step_s"], "wall_s": real["best_wall_s"],
                              "rtf": real["rtf"], "target_rtf": TARGET_RTF_REAL, "met": met}
        print(f"target (slope-real through both FMUs at h = {real['step_s']:g} s, RTF >= {TARGET_RTF_REAL:g}): "
              f"{real['best_wall_s']:.2f} s, RTF {real['rtf']:.0f}: {'MET' if met else 'NOT MET'}")
    write_json(args.out, res)
    return 0


if __name__ == "__main__":
    sys.exit(main())
