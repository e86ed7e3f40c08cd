#!/usr/bin/env python3
"""Choosing bottom-measured-6dof's [controller] values for the REMUS 100 fins campaign (issue 27, EQUATIONS 26.7).

    python docs/fins_tuning.py [--seed 2] [--runs 30] [--out docs/fins_tuning.json] [--candidates NAME,...]

The method: every candidate (a set of [controller] keys over the table at commit 4b42186, BASE) flies the same ``--runs``
realistic draws (harness.campaigns.draws, ``--draws realistic``) of a seed that is NOT the reported campaign's
(the report, docs/fins_truth.py, uses seed 1; tuning uses seed 2 by default), on the plain loop of the
co-simulation (harness.engines.sampled.run_sampled, Gauss-Seidel, 20 Hz).  The score is the issue's criterion:
the number of runs that keep the true altitude >= 0.5 altitude_d over the whole run and whose rms altitude error
from the first entry into the 1 m band is <= 0.5 m; ties are broken by the median rms.  The candidate with the
best score is the one shipped; where candidates tie, they fly the draws of a further seed (3) and the
totals decide: k5 = 100 with k0 = 1 ("k5_100+k0_1": 28 + 25 of 60, against 28 + 22 for "k5_100+k1_40").  Results go to ``--out`` (json) as each candidate finishes, and a stopped run
takes up where it stopped.
"""
import argparse
import json
import math
import pathlib
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

NAME = "bottom-measured-6dof"

#: The [controller] table of bottom-measured-6dof at commit 4b42186, where the search started: the keys it changed
#: put back over the committed scenario (the same as docs/fins_truth.py's BEFORE).
BASE = {"k0": 2.0, "k1": 20.0, "k5": 60.0}
#: name -> [controller] keys over BASE (the first round: one key at a time).
CANDIDATES = {
    "4b42186": {},
    "k5_30": {"k5": 30.0}, "k5_100": {"k5": 100.0}, "k5_150": {"k5": 150.0},
    "k1_10": {"k1": 10.0},
    "u_d_1.8": {"u_d": 1.8},
}
# the second round: the best of the first (k5 = 100) with each of the others that address the approach overshoot
# and the estimates' wind-up (EQUATIONS 26.7)
K5 = {"k5": 100.0}
CANDIDATES.update({
    "k5_100+k1_40": {**K5, "k1": 40.0}, "k5_100+q_0.15": {**K5, "q_max": 0.15, "q_dot_max": 0.15},
    "k5_100+k0_1": {**K5, "k0": 1.0}, "k5_100+HB_2": {**K5, "H_B_minus_W": 2.0},
})
# the third round: the two best of the second together, and with a stiffer pitch-rate loop
CANDIDATES.update({
    "k5_100+k1_40+k0_1": {**K5, "k1": 40.0, "k0": 1.0}, "k5_150+k1_40": {"k5": 150.0, "k1": 40.0},
})


def score_run(sc):
    """The issue's figures of one run: least true altitude, rms altitude error from the first 1 m band entry."""
    import numpy as np
    from harness.engines.sampled import run_sampled
    r = run_sampled(sc, sc.step_s, "gauss-seidel")
    a = np.asarray(r.columns["altitude_true"])
    ad = sc.controller.altitude_d
    band = np.abs(a - ad) < 1.0
    i0 = int(np.argmax(band)) if band.any() else len(a)
    rms = float(np.sqrt(np.mean((a[i0:] - ad) ** 2))) if i0 < len(a) else math.inf
    amin = float(a.min())
    return {"min_altitude": amin, "rms_altitude_error": rms, "ok": bool(amin >= 0.5 * ad and rms <= 0.5),
            "status": r.status}


def evaluate(keys, seed, runs):
    from harness.campaigns.draws import campaign_ranges, draw_run, drawn_scenario, scenario_drawn
    from harness.scenario import load_scenario
    sc0 = load_scenario(NAME)
    if keys:
        sc0 = sc0.replace(controller=keys)   # (BASE merged in by the caller)
    rows = []
    for i in range(runs):
        d = draw_run(seed, i, scenario_drawn(sc0, "realistic"), campaign_ranges(sc0, "realistic"))
        rows.append({"run": i, **score_run(drawn_scenario(sc0, d))})
    return rows


def main(argv=None):
    import numpy as np
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=2)
    ap.add_argument("--runs", type=int, default=30)
    ap.add_argument("--out", default=str(ROOT / "docs" / "fins_tuning.json"))
    ap.add_argument("--candidates", default=",".join(CANDIDATES))
    args = ap.parse_args(argv)
    if args.seed == 1:
        raise ValueError("seed = 1: that is the reported campaign's (docs/fins_truth.py); tune on another seed")
    out = pathlib.Path(args.out)
    res = json.loads(out.read_text()) if out.exists() else {}
    for name in args.candidates.split(","):
        key = f"{name}/seed{args.seed}/{args.runs}"
        if key in res:
            continue
        t0 = time.perf_counter()
        rows = evaluate({**BASE, **CANDIDATES[name]}, args.seed, args.runs)
        rms = [r["rms_altitude_error"] for r in rows]
        res[key] = {"keys": {**BASE, **CANDIDATES[name]}, "ok": sum(r["ok"] for r in rows), "runs": len(rows),
                    "median_rms": float(np.median(rms)), "least_altitude": min(r["min_altitude"] for r in rows),
                    "failed_runs": [r["run"] for r in rows if not r["ok"]], "rows": rows}
        out.write_text(json.dumps(res, indent=1, sort_keys=True))
        print(f"{name}: {res[key]['ok']}/{len(rows)} median rms {res[key]['median_rms']:.3f} failed "
              f"{res[key]['failed_runs']} ({time.perf_counter() - t0:.0f} s)", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
