"""Size of a run's results table by format and output interval (issue 29 item 6; docs/RELIABILITY.md).

Runs the demo (``auvbf simulate slope``: 200 s through the FMUs at h = 0.0025 s, 80 001 rows) once and writes
its columns as ``[output]`` would: every step and at ``interval_s`` = 0.05 s, as CSV and as CSV compressed
with gzip at level 1 (``format = "csv.gz"``) and, for the comparison, at gzip's default level 6; beside them,
for the comparison only, NumPy's compressed columnar
``.npz`` of the same float64 columns.  Prints a markdown table and writes ``benchmarks/output_size.json``.

    .venv/bin/python benchmarks/output_size.py [--fmu-dir dist]
"""
import argparse
import json
import pathlib
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fmu-dir", default=str(ROOT / "dist"))
    args = ap.parse_args(argv)
    import numpy as np

    from harness.engines.cosim import run_cosim
    from harness.outputs.results import read_csv, thin_rows, write_csv
    from harness.scenario import load_scenario
    sc = load_scenario("slope")
    t0 = time.perf_counter()
    r = run_cosim(sc, sc.step_s, fmu_dir=args.fmu_dir)
    run_s = time.perf_counter() - t0
    cols = r.columns
    rows = []
    with tempfile.TemporaryDirectory() as d:
        for interval in (0.0, 0.05):
            keep = thin_rows(cols["time"], interval) if interval else None
            for fmt in ("csv", "csv.gz", "csv.gz level 6", "npz"):
                path = pathlib.Path(d) / f"results.{fmt.split()[0]}"
                t = time.perf_counter()
                if fmt == "csv.gz level 6":             # gzip's default level, for the comparison
                    import gzip
                    plain = pathlib.Path(d) / "plain.csv"
                    write_csv(plain, cols, rows=keep)
                    t = time.perf_counter()
                    path.write_bytes(gzip.compress(plain.read_bytes(), compresslevel=6, mtime=0))
                elif fmt == "npz":
                    np.savez_compressed(path, **{k: (np.asarray(v) if keep is None else np.asarray(v)[keep])
                                                 for k, v in cols.items()})
                else:
                    write_csv(path, cols, rows=keep)
                write_s = time.perf_counter() - t
                t = time.perf_counter()
                back = dict(np.load(path)) if fmt == "npz" else read_csv(path)
                read_s = time.perf_counter() - t
                n = len(back["time"])
                same = all(np.array_equal(back[k], np.asarray(v) if keep is None else np.asarray(v)[keep])
                           for k, v in cols.items())
                rows.append({"interval_s": interval, "format": fmt, "rows": n, "columns": len(cols),
                             "bytes": path.stat().st_size, "write_s": write_s, "read_s": read_s,
                             "round_trip_exact": same})
    out = {"scenario": "slope", "steps": r.steps, "run_wall_s": run_s, "rows": rows}
    (ROOT / "benchmarks" / "output_size.json").write_text(json.dumps(out, indent=2) + "\n")
    print(f"slope through the FMUs: {r.steps} steps, {len(cols)} columns, run {run_s:.1f} s wall\n")
    print("| interval_s | format | rows | size (MB) | write (s) | read (s) | read back exactly |")
    print("|---|---|---|---|---|---|---|")
    for x in rows:
        print(f"| {x['interval_s']:g} | {x['format']} | {x['rows']} | {x['bytes'] / 1e6:.1f} | {x['write_s']:.1f} | "
              f"{x['read_s']:.1f} | {'yes' if x['round_trip_exact'] else 'no'} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
