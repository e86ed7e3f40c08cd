"""Resident memory of a campaign worker over many runs, with and without recycling (issue 14).

    python benchmarks/worker_rss.py [--runs 2000] [--recycle-every 200] [--out docs/performance/worker-rss]

Two campaigns of ``--runs`` short runs of the slope scenario (t_end 0.1 s at
h = 0.0025 s: instantiation, initialization and 40 steps of both FMUs, the part
of a run that leaks) on ONE local Dask worker each, run side by side: one whose
worker is never restarted, one restarted every ``--recycle-every`` runs
(:func:`harness.campaigns.sweep.map_on_dask`, as ``auvbf sweep`` does by default).  After
every run the task reports its worker's RSS (psutil).  Writes OUT.json (every
RSS, the growth per run by least squares over the second half) and OUT.png.
"""
import argparse
import json
import pathlib
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def measured_run(task):
    """harness.campaigns.sweep.run_one, then the worker's resident memory (MiB) and its pid."""
    import os

    import psutil

    from harness.campaigns.sweep import run_one
    row = run_one(task)
    return {"run": task["run"], "status": row["status"], "rss_mib": psutil.Process().memory_info().rss / 2**20,
            "pid": os.getpid()}


def campaign(runs, recycle_every, fmu_dir, out):
    from harness.scenario import load_scenario
    from harness.campaigns.sweep import draw_run, map_on_dask
    sc = load_scenario("slope")
    tasks = [{"run": i, "draws": draw_run(0, i), "scenario": sc, "fmu_dir": fmu_dir, "step_s": 0.0025,
              "master": "gauss-seidel", "t_end": 0.1, "overrides": None} for i in range(runs)]
    stamp = time.time_ns()
    t0 = time.perf_counter()
    rows, _, _ = map_on_dask(measured_run, tasks, lambda t: f"rss-{recycle_every}-{t['run']}-{stamp}",
                             lambda t, e: {"run": t["run"], "status": "failed", "rss_mib": None, "pid": None},
                             1, None, errors=(Exception,), recycle_every=recycle_every)
    out[recycle_every] = {"rows": rows, "wall_s": time.perf_counter() - t0}


def main(argv=None):
    import subprocess

    import numpy as np
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=2000)
    ap.add_argument("--recycle-every", type=int, default=200)
    ap.add_argument("--out", default=str(ROOT / "docs" / "performance" / "worker-rss"))
    ap.add_argument("--variant", default=None, help=argparse.SUPPRESS)       # one campaign, in a child process
    ap.add_argument("--fmu-dir", default=None, help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.variant is not None:                     # the child: one campaign, its rows as JSON on stdout
        part = {}
        campaign(a.runs, None if a.variant == "none" else int(a.variant), a.fmu_dir, part)
        (key, val), = part.items()
        print("RESULT " + json.dumps(val))
        return 0
    import tempfile

    from harness.fmubuild import build_all
    fmu_dir = pathlib.Path(tempfile.mkdtemp(prefix="auvbf-rss-")) / "fmus"
    build_all(fmu_dir)
    # the two campaigns side by side, each in its own process (one Dask client per process)
    kids = {key: subprocess.Popen([sys.executable, __file__, "--runs", str(a.runs), "--variant", str(key or "none"),
                                   "--fmu-dir", str(fmu_dir.resolve())], stdout=subprocess.PIPE,
                                  stderr=subprocess.DEVNULL, text=True)
            for key in (None, a.recycle_every)}
    res = {}
    for key, kid in kids.items():
        out, _ = kid.communicate()
        line = next(ln for ln in out.splitlines() if ln.startswith("RESULT "))
        res[key] = json.loads(line[len("RESULT "):])
    report = {"runs": a.runs, "recycle_every": a.recycle_every, "t_end_s": 0.1, "step_s": 0.0025}
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(8, 4.5), layout="constrained")
    for key, label in ((None, "never restarted"), (a.recycle_every, f"restarted every {a.recycle_every} runs")):
        rows = res[key]["rows"]
        rss = np.array([r["rss_mib"] if r["rss_mib"] is not None else np.nan for r in rows])
        half = np.arange(len(rss)) >= len(rss) // 2
        ok = half & np.isfinite(rss)
        slope = float(np.polyfit(np.arange(len(rss))[ok], rss[ok], 1)[0]) if ok.sum() > 2 else None
        report[str(key)] = {"label": label, "wall_s": res[key]["wall_s"], "rss_mib": rss.tolist(),
                            "first_mib": float(rss[0]), "last_mib": float(rss[-1]), "max_mib": float(np.nanmax(rss)),
                            "growth_kib_per_run_second_half": None if slope is None else slope * 1024.0,
                            "failed": sum(1 for r in rows if r["status"] != "ok"),
                            "worker_pids": len({r["pid"] for r in rows if r["pid"] is not None})}
        ax.plot(np.arange(len(rss)), rss, lw=1.0, label=f"{label}: {rss[0]:.0f} -> {rss[-1]:.0f} MiB")
    ax.set_xlabel("run")
    ax.set_ylabel("worker RSS after the run (MiB)")
    ax.set_title(f"one Dask worker, {a.runs} runs of slope (t_end 0.1 s, both FMUs instantiated per run)")
    ax.grid(True, alpha=0.4)
    ax.legend()
    fig.savefig(a.out + ".png", dpi=110)
    pathlib.Path(a.out + ".json").write_text(json.dumps(report, indent=1) + "\n")
    for key in ("None", str(a.recycle_every)):
        r = report[key]
        print(f"{r['label']}: RSS {r['first_mib']:.1f} -> {r['last_mib']:.1f} MiB (max {r['max_mib']:.1f}), "
              f"{r['growth_kib_per_run_second_half']:.1f} KiB/run over the second half, {r['failed']} failed, "
              f"{r['worker_pids']} worker processes, {r['wall_s']:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
