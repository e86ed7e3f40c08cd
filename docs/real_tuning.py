#!/usr/bin/env python3
"""How the real scenarios' k3, k5 and command-filter limits were chosen: the runs behind EQUATIONS 14.3 and 14.8.

    python docs/real_tuning.py [--out docs] [--workers 2]

Plain-Python loop (harness.engines.sampled.run_sampled, which the FMUs equal bit for
bit), h = 0.05 s, Gauss-Seidel, judged by harness.campaigns.sweep.convergence:

1. **Hard starts**: nine starts on each real path (nominal; z0 -10, -5, +5,
   +10 m; theta0 -0.6, +0.6 rad; z0 -10 m with theta0 +0.6; z0 +10 m with
   theta0 -0.6) and the synthetic rough bottom of docs/real_results.py, for
   the gain sets compared in EQUATIONS 14.8 (each with the filter limits it
   was tried with).
2. **Campaign failures**: the draws of ``auvbf sweep slope-real --runs 200
   --seed 1`` that did not converge with the filter limits 0.15 rad/s,
   0.08 rad/s2 (found again here by running all 200 draws with them), rerun
   with other limits; and 20 draws that converged, to see none is lost.

Writes ``real_tuning.md`` and ``real_tuning.json`` into ``--out``.
"""
import argparse
import concurrent.futures as cf
import json
import pathlib
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "docs"))

STARTS = [{}, {"z0": -10.0}, {"z0": -5.0}, {"z0": 5.0}, {"z0": 10.0}, {"theta0": -0.6}, {"theta0": 0.6},
          {"z0": -10.0, "theta0": 0.6}, {"z0": 10.0, "theta0": -0.6}]
OLD_FILTER = {"q_max": 0.15, "q_dot_max": 0.08}
GAIN_SETS = [
    ("k3 = 1, k5 = 150", {"k3": 1.0, "k5": 150.0, **OLD_FILTER}),
    ("k3 = 0.5, k5 = 150", {"k3": 0.5, "k5": 150.0, **OLD_FILTER}),
    ("k3 = 0.7, k5 = 250", {"k3": 0.7, "k5": 250.0, **OLD_FILTER}),
    ("k3 = 0.7, k5 = 250, filter 0.3 / 0.3 (shipped)", {"k3": 0.7, "k5": 250.0, "q_max": 0.3, "q_dot_max": 0.3}),
]
FILTERS = [("0.15 / 0.08", OLD_FILTER), ("0.3 / 0.3 (shipped)", {"q_max": 0.3, "q_dot_max": 0.3}),
           ("0.5 / 0.5", {"q_max": 0.5, "q_dot_max": 0.5})]


def _start(args):
    name, ctrl, start, bottom = args
    from harness.outputs.metrics import summarize
    from harness.engines.sampled import run_sampled
    from harness.scenario import load_scenario
    from harness.campaigns.sweep import convergence
    sc = load_scenario(name)
    if start == "rough":
        sc = sc.replace(plant={"z0": 50.0, "theta0": 0.0}, controller={**ctrl, "path": bottom, "altitude_d": 5.0},
                        t_end=560.0)
    else:
        pp = sc.plant
        sc = sc.replace(plant={k: getattr(pp, k) + v for k, v in start.items()} or None, controller=ctrl)
    r = run_sampled(sc, 0.05)
    c = convergence(r.columns, sc.controller.u_d)
    s = summarize(r.columns, sc.controller.u_d)
    return {"converged": bool(c["converged"] and r.status == "ok"), "settle_time_s": c["settle_time_s"],
            "last_quarter_max_abs_z_F": s["last_quarter_max_abs_z_F"], "max_abs_M": s["max_abs_M"]}


def _draw(args):
    i, ctrl = args
    import numpy as np
    from harness.engines.sampled import run_sampled
    from harness.scenario import load_scenario
    from harness.campaigns.sweep import convergence, draw_run, drawn_scenario
    sc = drawn_scenario(load_scenario("slope-real"), draw_run(1, i)).replace(controller=ctrl)
    r = run_sampled(sc, 0.05)
    return bool(convergence(r.columns, 1.0)["converged"] and r.status == "ok"), float(np.max(np.abs(r.columns["M"])))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=str(ROOT / "docs"))
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args(argv)
    import real_results
    t0 = time.perf_counter()
    out = pathlib.Path(a.out)
    L = ["# Tuning the real scenarios (issue 12): the runs behind docs/EQUATIONS.md 14.3 and 14.8", "",
         "Made by `python docs/real_tuning.py` (plain-Python loop, bit-identical to the FMUs; h = 0.05 s).", ""]
    doc = {}
    with tempfile.TemporaryDirectory() as tmp, cf.ProcessPoolExecutor(a.workers) as ex:
        bottom = str(pathlib.Path(tmp) / "rough_bottom.csv")
        real_results.rough_bottom(bottom)
        L += ["## 1. Hard starts (9 per path) and the rough bottom", "",
              "| gains (filter q_max / q_dot_max 0.15 / 0.08 unless said) | converged of 18 | rough bottom: converged, "
              "last-quarter max \\|z_F\\| (m) | nominal settle slope, sine (s) | nominal slope: max commanded \\|M\\| "
              "(N.m) |", "|---|---|---|---|---|"]
        doc["gain_sets"] = []
        for label, ctrl in GAIN_SETS:
            jobs = [(n, ctrl, s, bottom) for n in ("slope-real", "sine-real") for s in STARTS]
            res = list(ex.map(_start, jobs + [("slope-real", ctrl, "rough", bottom)]))
            rough, res = res[-1], res[:-1]
            n_ok = sum(r["converged"] for r in res)
            L.append(f"| {label} | {n_ok} | {'yes' if rough['converged'] else 'no'}, "
                     f"{rough['last_quarter_max_abs_z_F']:.3f} | {res[0]['settle_time_s']:.2f}, "
                     f"{res[len(STARTS)]['settle_time_s']:.2f} | {res[0]['max_abs_M']:.1f} |")
            doc["gain_sets"].append({"label": label, "controller": ctrl, "starts": res, "rough": rough})
        old = [("0.15 / 0.08", OLD_FILTER)]
        base = list(ex.map(_draw, [(i, OLD_FILTER) for i in range(200)]))
        fails = [i for i, (ok, _) in enumerate(base) if not ok]
        oks = [i for i, (ok, _) in enumerate(base) if ok][:20]
        L += ["", f"## 2. The campaign's draws with the filter limits 0.15 / 0.08: {200 - len(fails)} of 200 converge",
              "", f"The {len(fails)} failing draws and the first 20 converging ones, rerun with other limits "
              "(k3 = 0.7, k5 = 250):", "",
              "| filter q_max / q_dot_max (rad/s, rad/s2) | failing draws now converged | converging draws kept "
              "| max commanded \\|M\\| over these runs (N.m) |", "|---|---|---|---|"]
        doc["campaign"] = {"failing_draws": fails, "kept_draws": oks, "filters": []}
        for label, f in old + [x for x in FILTERS if x[0] != "0.15 / 0.08"]:
            rf = base if label == "0.15 / 0.08" else None
            got_f = [rf[i] for i in fails] if rf else list(ex.map(_draw, [(i, f) for i in fails]))
            got_o = [rf[i] for i in oks] if rf else list(ex.map(_draw, [(i, f) for i in oks]))
            m = max(x[1] for x in got_f + got_o)
            L.append(f"| {label} | {sum(x[0] for x in got_f)} of {len(fails)} | {sum(x[0] for x in got_o)} of "
                     f"{len(oks)} | {m:.0f} |")
            doc["campaign"]["filters"].append({"label": label, "filter": f, "failing_now_converged":
                                               sum(x[0] for x in got_f), "kept": sum(x[0] for x in got_o),
                                               "max_abs_M_cmd": m})
    doc["wall_s"] = time.perf_counter() - t0
    (out / "real_tuning.json").write_text(json.dumps(doc, indent=1) + "\n")
    (out / "real_tuning.md").write_text("\n".join(L) + "\n")
    print("\n".join(L))
    print(f"wall {doc['wall_s']:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
