"""Before and after: the slope mission through the FMUs in a base revision and in the working tree.

    python benchmarks/before_after.py [--base HEAD] [--out FILE.json] [--repeat 3] [--cpu N]

The base revision is exported with ``git archive`` into a temporary folder
(the repository is only read).  Each tree runs in its own interpreter (a
subprocess with that tree first on ``sys.path``, so the two never share
modules), pinned to the same CPU, alternately ``--repeat`` times: it builds
both FMUs from its own sources and times ``run_cosim`` (slope, Gauss-Seidel)
at h = 0.01 s and 0.0025 s, the whole call, and ``run_sampled`` (its stepping
loop).  It prints the best times side by side and the speed-up.
"""
import json
import pathlib
import subprocess
import sys
import tempfile

from _common import ROOT, base_parser, machine, pin_one_core, table, write_json

CHILD = r"""
import json, os, sys, tempfile, time
os.sched_setaffinity(0, {{{cpu}}})
sys.path.insert(0, {tree!r})
from harness.fmubuild import build_all
from harness.engines.cosim import run_cosim
from harness.engines.sampled import run_sampled
from harness.scenario import load_scenario
d = tempfile.mkdtemp(prefix="auvbf_ba_")
build_all(d)
sc = load_scenario("slope")
out = {{}}
for h in (0.01, 0.0025):
    t0 = time.perf_counter()
    r = run_cosim(sc, h, "gauss-seidel", fmu_dir=d)
    out["fmu_%g" % h] = time.perf_counter() - t0
    assert r.status == "ok", r.reason
    s = run_sampled(sc, h, "gauss-seidel")
    out["plain_%g" % h] = s.wall_s
print("RESULT " + json.dumps(out), flush=True)
"""


def run_tree(tree, cpu):
    p = subprocess.run([sys.executable, "-c", CHILD.format(cpu=cpu, tree=str(tree))], capture_output=True,
                       text=True, timeout=900)
    for line in p.stdout.splitlines():
        if line.startswith("RESULT "):
            return json.loads(line[7:])
    raise RuntimeError(f"{tree}: no result (exit {p.returncode}): {p.stderr[-2000:]}")


def main(argv=None):
    ap = base_parser(__doc__.splitlines()[0])
    ap.add_argument("--base", default="HEAD", help="git revision to compare with (default HEAD)")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    cpu = pin_one_core(args.cpu)
    base = pathlib.Path(tempfile.mkdtemp(prefix="auvbf_base_"))
    arch = subprocess.run(["git", "-C", str(ROOT), "archive", args.base], capture_output=True, check=True).stdout
    subprocess.run(["tar", "-x", "-C", str(base)], input=arch, check=True)
    rev = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", args.base], capture_output=True,
                         text=True, check=True).stdout.strip()
    print(f"pinned to CPU {cpu}; base {args.base} ({rev}) exported to {base}; working tree {ROOT}")
    runs = {"base": [], "tree": []}
    for _ in range(args.repeat):
        runs["base"].append(run_tree(base, cpu))
        runs["tree"].append(run_tree(ROOT, cpu))
    best = {k: {m: min(r[m] for r in v) for m in v[0]} for k, v in runs.items()}
    rows = []
    for h in (0.01, 0.0025):
        n = int(round(200.0 / h))
        for kind, label in (("fmu", "FMUs + fmpy master (whole run_cosim call)"), ("plain", "plain loop (run_sampled)")):
            b, t = best["base"][f"{kind}_{h:g}"], best["tree"][f"{kind}_{h:g}"]
            rows.append([f"{h:g}", label, f"{b:.2f}", f"{t:.2f}", f"{b / n * 1e6:.0f}", f"{t / n * 1e6:.0f}",
                         f"{b / t:.2f}"])
    table(f"Slope mission (200 s), one core, best of {args.repeat}: base {rev} vs working tree",
          ["h (s)", "engine", "base wall (s)", "tree wall (s)", "base us/step", "tree us/step", "speed-up"], rows)
    write_json(args.out, {"machine": machine(cpu), "base": args.base, "base_rev": rev, "runs": runs, "best": best})
    return 0


if __name__ == "__main__":
    sys.exit(main())
