#!/usr/bin/env python3
"""Checksums of results.csv for the shipped scenarios through the FMUs.

    python docs/results_checksums.py [--out docs/results_checksums.json] [--check FILE] [--workers 2]

Builds the FMUs into a temporary folder from this tree, runs each shipped
scenario (and the baseline controller on slope and sine) through the fmpy
master, Gauss-Seidel, at h = 0.0025 s, and records the SHA-256 of the whole
results.csv and of every column.  ``--check FILE`` compares against an
earlier record and exits 1 naming every recorded column that differs or is
missing: that is how a refactoring shows it left every result as it was, to
the last digit.  Columns added since the record (new output ports, e.g. the
thrusts of issue 12) are listed, not compared.
"""
import argparse
import concurrent.futures as cf
import csv
import hashlib
import io
import json
import pathlib
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

STEP_S = 0.0025
RUNS = [("slope", "adaptive"), ("sine", "adaptive"), ("slope-paper", "adaptive"), ("sine-paper", "adaptive"),
        ("slope-limited", "adaptive"), ("sine-limited", "adaptive"),
        ("slope", "baseline"), ("sine", "baseline")]


def _digest(text):
    return hashlib.sha256(text.encode()).hexdigest()


def _run(args):
    name, controller, fmu_dir, out_root = args
    from harness.cli import simulate
    from harness.scenario import load_scenario
    out = pathlib.Path(out_root) / f"{name}-{controller}"
    s = simulate(load_scenario(name), "fmu", "gauss-seidel", STEP_S, out, plots=False,
                 fmu_dir=fmu_dir, controller=controller)
    text = (out / "results.csv").read_text()
    rows = list(csv.reader(io.StringIO(text)))
    header = rows[0]
    cols = {h: _digest("\n".join(r[i] for r in rows[1:])) for i, h in enumerate(header)}
    return f"{name}/{controller}", {"status": s["status"], "rows": len(rows) - 1,
                                     "results_csv_sha256": _digest(text), "columns": cols}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=None, help="write the record here (JSON)")
    ap.add_argument("--check", default=None, help="compare with this earlier record; exit 1 on any difference")
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args(argv)
    from harness.fmubuild import build_all
    with tempfile.TemporaryDirectory() as tmp:
        fmu_dir = pathlib.Path(tmp) / "fmus"
        build_all(fmu_dir)
        jobs = [(n, c, str(fmu_dir), tmp) for n, c in RUNS]
        with cf.ProcessPoolExecutor(a.workers) as ex:
            record = dict(ex.map(_run, jobs))
    for k, v in record.items():
        print(f"{k:26s} {v['status']:6s} rows {v['rows']:6d}  sha256 {v['results_csv_sha256'][:16]}")
    if a.out:
        pathlib.Path(a.out).write_text(json.dumps({"step_s": STEP_S, "runs": record}, indent=1) + "\n")
    if a.check:
        ref = json.loads(pathlib.Path(a.check).read_text())["runs"]
        bad, added = [], set()
        for k, v in ref.items():
            got = record.get(k)
            if got is None:
                bad.append(f"{k}: not run")
                continue
            for col, d in v["columns"].items():
                if got["columns"].get(col) != d:
                    bad.append(f"{k}: column {col} differs")
            new = sorted(set(got["columns"]) - set(v["columns"]))
            if new:
                added.add(", ".join(new))
        if added:
            print("columns added since the record (not compared): " + "; ".join(sorted(added)))
        print("identical to the record" if not bad else "DIFFERENCES:\n  " + "\n  ".join(bad))
        return 1 if bad else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
