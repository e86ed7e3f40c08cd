"""Shared helpers of the benchmarks: core pinning, FMU builds, tables, JSON.

The benchmarks measure speed only by ratios and times taken side by side in one
run (the machine is shared; tests never assert speed).  Single-core figures
are taken with the process pinned to one CPU (``os.sched_setaffinity``).
"""
import argparse
import json
import os
import pathlib
import platform
import statistics
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:                     # `python benchmarks/X.py` from the repository root
    sys.path.insert(0, str(ROOT))

__all__ = ["ROOT", "pin_one_core", "machine", "build_fmus", "table", "write_json", "base_parser",
           "median", "timed_cosim"]


def base_parser(description):
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("--out", default=None, help="write the results as JSON to this file")
    ap.add_argument("--cpu", type=int, default=None,
                    help="CPU to pin to (default: the last one this process may use)")
    return ap


def pin_one_core(cpu=None):
    """Pin this process to one CPU (default: the highest-numbered allowed one); return its number."""
    allowed = sorted(os.sched_getaffinity(0))
    cpu = allowed[-1] if cpu is None else cpu
    os.sched_setaffinity(0, {cpu})
    return cpu


def machine(cpu=None):
    """What the numbers were measured on."""
    model = ""
    try:
        for line in pathlib.Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import fmpy
    import numpy
    import pythonfmu
    return {"python": platform.python_version(), "cpu_model": model, "cpus": os.cpu_count(),
            "pinned_cpu": cpu, "load_average_at_start": list(os.getloadavg()),
            "numpy": numpy.__version__, "fmpy": fmpy.__version__, "pythonfmu": pythonfmu.__version__,
            "command": " ".join([pathlib.Path(sys.executable).name] + sys.argv)}


def build_fmus(folder=None):
    """Build both FMUs from the current sources into ``folder`` (a new temp folder by default)."""
    from harness.fmubuild import build_all
    folder = pathlib.Path(folder or tempfile.mkdtemp(prefix="auvbf_bench_fmus_"))
    build_all(folder)
    return folder


def median(xs):
    return statistics.median(xs) if xs else float("nan")


def table(title, headers, rows, note=None):
    """Print a Markdown table (what docs/PERFORMANCE.md quotes)."""
    cells = [[str(c) for c in r] for r in rows]
    widths = [max(len(h), *(len(r[i]) for r in cells)) if cells else len(h) for i, h in enumerate(headers)]
    print(f"\n{title}\n")
    print("| " + " | ".join(h.ljust(w) for h, w in zip(headers, widths)) + " |")
    print("|" + "|".join("-" * (w + 2) for w in widths) + "|")
    for r in cells:
        print("| " + " | ".join(c.ljust(w) for c, w in zip(r, widths)) + " |")
    if note:
        print(f"\n{note}")
    sys.stdout.flush()


def write_json(path, obj):
    if path:
        p = pathlib.Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(json.dumps(obj, indent=2, sort_keys=True, default=float) + "\n", encoding="utf-8")
        print(f"\nwrote {p}")


def timed_cosim(scenario, h, master, fmu_dir, t_end):
    """run_cosim, with the stepping loop alone timed through ``step_finished``.

    Returns ``(result, seconds per macro step)``: the clock starts after the
    first macro step (instantiation, initialization and the first step are
    excluded) and stops after the last one.
    """
    from harness.engines.cosim import run_cosim
    stamps = [0.0, 0.0]
    clock = time.perf_counter

    def step_finished(n, t):
        if n == 1:
            stamps[0] = clock()
        stamps[1] = clock()

    r = run_cosim(scenario, h, master, fmu_dir=fmu_dir, t_end=t_end, step_finished=step_finished)
    steps = r.steps - 1
    return r, ((stamps[1] - stamps[0]) / steps if steps > 0 else float("nan"))
