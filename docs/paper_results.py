#!/usr/bin/env python3
"""Reproduce the paper's two scenarios and write the README's results table and figures.

    python docs/paper_results.py [--fmu-dir dist] [--out docs]

Runs slope, sine, slope-paper and sine-paper through the monolithic engine and
through the FMUs (Gauss-Seidel, default communication step), writes
``docs/paper_results.json`` and ``docs/paper_results.md`` (the table in the
README) and the figures ``docs/figures/<scenario>_*.png``.
"""
import argparse
import json
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from auvcore.paths import make_path  # noqa: E402
from harness.engines.cosim import fmu_paths, run_cosim  # noqa: E402
from harness.fmubuild import build_all  # noqa: E402
from harness.outputs.metrics import summarize  # noqa: E402
from harness.engines.monolithic import simulate_monolithic, true_theta  # noqa: E402
from harness.outputs.plots import plot_run  # noqa: E402
from harness.scenario import DEFAULT_STEP_S, load_scenario  # noqa: E402

SCENARIOS = ("slope", "sine", "slope-paper", "sine-paper")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fmu-dir", default=str(ROOT / "dist"))
    ap.add_argument("--out", default=str(ROOT / "docs"))
    args = ap.parse_args(argv)
    out = pathlib.Path(args.out)
    figs = out / "figures"
    figs.mkdir(parents=True, exist_ok=True)
    if not all(p.exists() for p in fmu_paths(args.fmu_dir)):
        build_all(args.fmu_dir)
    results = {}
    for name in SCENARIOS:
        sc = load_scenario(name)
        mono = simulate_monolithic(sc.plant, sc.controller, sc.t_end)
        cos = run_cosim(sc, DEFAULT_STEP_S, "gauss-seidel", fmu_dir=args.fmu_dir)
        dV = np.diff(mono.columns["V3"])
        th = np.array([mono.columns[n + "_hat"] for n in
                       ("m_u", "m_q", "m_wq", "M_uw", "M_uabsw", "M_ww", "M_wabsw", "M_uq", "M_wabsq",
                        "M_qabsq", "X_uu", "X_ww", "X_qq")])
        results[name] = {
            "monolithic": summarize(mono.columns, sc.controller.u_d),
            "fmu": summarize(cos.columns, sc.controller.u_d),
            "fmu_status": cos.status,
            "V3_max_increase": float(dV.max()),
            "V3_start": float(mono.columns["V3"][0]), "V3_end": float(mono.columns["V3"][-1]),
            "max_abs_estimate": float(np.abs(th).max()),
            "min_u": float(mono.columns["u"].min()),
            "step_s": DEFAULT_STEP_S,
        }
        path = make_path(sc.controller.path, sc.controller.altitude_d, sc.controller.path_smoothing,
                         sc.controller.sine_end)
        d = figs / name
        plot_run(cos.columns, path, d, title=f"{name}: FMUs, Gauss-Seidel, h = {DEFAULT_STEP_S} s",
                 reference=mono.columns, true_theta=true_theta(sc.plant), u_d=sc.controller.u_d)
        print(f"{name}: done", flush=True)
    (out / "paper_results.json").write_text(json.dumps(results, indent=2, sort_keys=True) + "\n")
    rows = ["| scenario | engine | settle time (s) | last-quarter max \\|z_F\\| (m) | final \\|u-u_d\\| (m/s) "
            "| peak \\|M\\| (N.m) | mean \\|M\\| last 20 s (N.m) | V3 max increase |",
            "|---|---|---|---|---|---|---|---|"]
    for name, r in results.items():
        for eng in ("monolithic", "fmu"):
            s = r[eng]
            st = "never" if s["settle_time_s"] is None else f"{s['settle_time_s']:.2f}"
            rows.append(f"| {name} | {'monolithic' if eng == 'monolithic' else f'FMUs, h = {DEFAULT_STEP_S} s'} "
                        f"| {st} | {s['last_quarter_max_abs_z_F']:.4f} | {abs(s['final']['u_err']):.4f} "
                        f"| {s['max_abs_M']:.0f} | {s['mean_abs_M_last_20s']:.3f} "
                        f"| {r['V3_max_increase']:.1e} |" if eng == "monolithic" else
                        f"| {name} | FMUs, h = {DEFAULT_STEP_S} s | {st} | {s['last_quarter_max_abs_z_F']:.4f} "
                        f"| {abs(s['final']['u_err']):.4f} | {s['max_abs_M']:.0f} | {s['mean_abs_M_last_20s']:.3f} | |")
    (out / "paper_results.md").write_text("\n".join(rows) + "\n")
    print("\n".join(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
