"""Digests of every result column of shipped scenarios through the plain loop: a bit-for-bit check of a speed change.

    python benchmarks/column_digests.py [--scenarios NAME ...] [--tree DIR] [--out FILE.json]
    python benchmarks/column_digests.py --compare A.json B.json

Each scenario runs over its whole mission at its own step (``harness.engines.sampled.run_sampled``,
Gauss-Seidel: the loop the FMUs equal bit for bit), and every column's float64 bytes are hashed (SHA-256, the
first 16 hex digits).  ``--tree DIR`` runs the sources of another checkout (e.g. ``git worktree`` of the
revision before), in a child process with its own imports.  ``--compare`` names the scenarios and columns
whose digests differ (exit status 1 when any does).  Default: every scenario in harness/scenarios.
tests/crosscheck/test_shipped_results.py checks the six paper scenarios against docs/results_checksums.json;
this covers the others (the 6-DOF ones among them) against the tree before a change.
"""
import hashlib
import json
import pathlib
import subprocess
import sys

from _common import ROOT, base_parser, write_json


def _digests(names):
    import numpy as np
    from harness.engines.sampled import run_sampled
    from harness.scenario import load_scenario
    out = {}
    for name in names:
        sc = load_scenario(name)
        r = run_sampled(sc, sc.step_s, "gauss-seidel")
        d = {k: hashlib.sha256(np.ascontiguousarray(np.asarray(v, dtype=float)).tobytes()).hexdigest()[:16]
             for k, v in r.columns.items()}
        d["_status"] = [r.status, r.steps]
        out[name] = d
        print(f"{name}: {r.status}, {r.steps} steps, {len(d) - 1} columns", flush=True)
    return out


def main(argv=None):
    ap = base_parser(__doc__.splitlines()[0])
    ap.add_argument("--scenarios", nargs="*", default=None)
    ap.add_argument("--tree", default=None, help="the sources of another checkout (run in a child process)")
    ap.add_argument("--compare", nargs=2, default=None, metavar=("A.json", "B.json"))
    ap.add_argument("--child", action="store_true", help=__import__("argparse").SUPPRESS)
    a = ap.parse_args(argv)
    if a.compare:
        x, y = (json.loads(pathlib.Path(f).read_text())["digests"] for f in a.compare)
        bad = [f"{s}: {c}" for s in sorted(set(x) | set(y)) for c in sorted(set(x.get(s, {})) | set(y.get(s, {})))
               if x.get(s, {}).get(c) != y.get(s, {}).get(c)]
        print("\n".join(bad) if bad else f"the same digests: {len(x)} scenarios, "
              f"{sum(len(v) - 1 for v in x.values())} columns")
        return 1 if bad else 0
    names = a.scenarios or sorted(p.stem for p in (ROOT / "harness" / "scenarios").glob("*.toml"))
    if a.tree and not a.child:                    # the other tree's sources in a child process (its own imports)
        cmd = [sys.executable, str(pathlib.Path(__file__).resolve()), "--child", "--tree",
               str(pathlib.Path(a.tree).resolve()), "--scenarios", *names] + (["--out", a.out] if a.out else [])
        return subprocess.run(cmd, cwd=a.tree, check=True).returncode
    if a.tree:
        sys.path.insert(0, str(pathlib.Path(a.tree).resolve()))
        import auvcore
        if pathlib.Path(auvcore.__file__).resolve().parent.parent != pathlib.Path(a.tree).resolve():
            raise RuntimeError(f"--tree {a.tree}: auvcore imported from {auvcore.__file__}")
    write_json(a.out, {"tree": a.tree or str(ROOT), "digests": _digests(names)})
    return 0


if __name__ == "__main__":
    sys.exit(main())
