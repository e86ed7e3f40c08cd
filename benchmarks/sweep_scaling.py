"""Campaign scaling: the same Monte Carlo campaign on 1 and on 2 local Dask worker processes.

    python benchmarks/sweep_scaling.py [--out FILE.json] [--runs 40] [--seed 1] [--scenario slope]
                                       [--workers 1,2] [--t-end T]

Runs ``harness.campaigns.sweep.run_sweep`` with the same scenario, runs and seed on a
local cluster of each worker count (one thread per worker process), one after
the other, and reports the campaign wall time (cluster start to figures
written), the compute time (first submission to last result) and the speed-up
over one worker.  The FMUs are built once, before both.  Not pinned: the point
is to use every core (this machine has ``os.cpu_count()`` of them).  It also
checks that the two campaigns wrote the same sweep.csv apart from the timing
columns.
"""
import os
import pathlib
import sys
import tempfile

from _common import base_parser, build_fmus, machine, table, write_json


def main(argv=None):
    ap = base_parser(__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=40)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--scenario", default="slope")
    ap.add_argument("--workers", default="1,2")
    ap.add_argument("--t-end", type=float, default=None)
    ap.add_argument("--keep", default=None, help="folder for the campaigns' outputs (default: a temp folder)")
    args = ap.parse_args(argv)
    from harness.campaigns.sweep import TIMING_COLUMNS, read_sweep, run_sweep
    fmu_dir = build_fmus()
    base = pathlib.Path(args.keep or tempfile.mkdtemp(prefix="auvbf_scaling_"))
    res = {"machine": machine(None), "runs": args.runs, "seed": args.seed, "scenario": args.scenario,
           "cpus": os.cpu_count(), "campaigns": []}
    rows, csvs = [], []
    for w in (int(x) for x in args.workers.split(",")):
        out = base / f"workers{w}"
        r = run_sweep(args.scenario, args.runs, args.seed, workers=w, out_dir=out, fmu_dir=fmu_dir,
                      t_end=args.t_end, progress=sys.stderr.isatty())
        per_run = [row["wall_s"] for row in r.rows if row["wall_s"] is not None]
        res["campaigns"].append({"workers": w, "wall_s": r.wall_s, "compute_s": r.compute_s, "ok": r.n_ok,
                                 "converged": r.n_converged, "mean_run_wall_s": sum(per_run) / len(per_run),
                                 "out_dir": str(out)})
        csvs.append([{k: v for k, v in row.items() if k not in TIMING_COLUMNS} for row in read_sweep(out / "sweep.csv")])
    one = res["campaigns"][0]
    for c in res["campaigns"]:
        c["speedup_compute"] = one["compute_s"] / c["compute_s"]
        c["speedup_wall"] = one["wall_s"] / c["wall_s"]
        rows.append([c["workers"], args.runs, f"{c['wall_s']:.1f}", f"{c['compute_s']:.1f}",
                     f"{c['mean_run_wall_s']:.2f}", f"{c['speedup_compute']:.2f}", f"{c['speedup_wall']:.2f}",
                     f"{c['ok']}/{args.runs}"])
    same = all(x == csvs[0] for x in csvs[1:])
    res["same_results"] = same
    table(f"Campaign scaling: {args.scenario}, {args.runs} runs, seed {args.seed}, local Dask cluster, "
          f"{os.cpu_count()} cores",
          ["workers", "runs", "campaign wall (s)", "compute (s)", "mean run in worker (s)", "speed-up (compute)",
           "speed-up (wall)", "completed"], rows,
          f"sweep.csv identical across worker counts (timing columns aside): {'yes' if same else 'NO'}")
    write_json(args.out, res)
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
