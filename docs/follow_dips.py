"""Where and why a start of survey-mission's campaign dips below half its altitude (issue 25; docs/EQUATIONS.md 23.8).

    python docs/follow_dips.py [--scenario survey-mission] [--runs -1,0,1,4,5,7] [--set KEY=VALUE ...] [--md-only]
                               [--fmu-dir dist] [--tag NAME] [--out docs/follow_dips]

Each run is run ``i`` of ``auvbf starts SCENARIO --seed 25`` (harness.campaigns.starts: the same draws, the same
FMU co-simulation; ``-1``: the scenario as shipped), over the whole mission.  At the least true altitude after
acquisition (to the ascent, as the campaign measures it) it reports the time and place, z_F there (the vehicle's
depth below its path), the path's height above the true seabed there (altitude + z_F), the largest nose-down pitch
and |q| over the 20 s before, whether the envelope was active, and the rms altitude error after acquisition.
``--set controller.eps=9 --set controller.mission_follow_bounds=false`` gives the settings before 23.8.
Appends one row per run to ``OUT.json`` (keyed by tag and run) and rewrites ``OUT.md`` from it.
"""
import argparse
import json
import math
import pathlib
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from harness.campaigns.starts import _after_acquisition, draw_start, start_scenario  # noqa: E402
from harness.cli import apply_sets, target_altitude  # noqa: E402
from harness.engines.cosim import run_cosim  # noqa: E402
from harness.scenario import load_scenario  # noqa: E402


def one(scenario, run, sets, fmu_dir):
    sc = load_scenario(scenario)
    if run >= 0:
        sc = start_scenario(sc, draw_start(25, run))
    sc = apply_sets(sc, sets)                        # auvbf's --set, checked
    t0 = time.perf_counter()
    r = run_cosim(sc, fmu_dir=fmu_dir)
    c = {k: np.asarray(v, dtype=float) for k, v in r.columns.items() if np.asarray(v).dtype.kind in "fiub"}
    target = target_altitude(sc)
    acq, low, held, rms = _after_acquisition(r.columns, target)
    row = {"run": run, "status": r.status, "acquired_t_s": acq, "min_altitude_after_m": low, "held": held,
           "rms_altitude_error_m": rms, "wall_s": time.perf_counter() - t0}
    if acq is not None:
        a, t = c["altitude_true"], c["time"]
        k0 = int(np.searchsorted(t, acq))
        up = np.nonzero(c["phase"][k0:] >= 3.0)[0]
        end = k0 + int(up[0]) if len(up) else len(a)
        k = k0 + int(np.argmin(a[k0:end]))
        w = slice(max(k - 400, 0), k + 1)                 # the 20 s before (20 Hz)
        row.update(t_s=float(t[k]), x_m=float(c["x_true"][k]), y_m=float(c["y"][k]), z_F_m=float(c["z_F"][k]),
                   path_above_seabed_m=float(a[k] + c["z_F"][k]),
                   max_nose_down_pitch_deg=math.degrees(float(c["theta"][w].max())),
                   max_abs_q=float(np.abs(c["q"][w]).max()), envelope_active=bool(c["envelope_active"][w].max()))
        v = slice(max(k - 300, 0), k + 1)                 # the 15 s before: what the law asked
        row.update(min_q_d=float(c["q_d"][v].min()), M_range_Nm=[float(c["M"][v].min()), float(c["M"][v].max())],
                   max_abs_delta_s_deg=math.degrees(float(np.abs(c["delta_s"][v]).max())),
                   theta_err_range=[float(c["theta_err"][v].min()), float(c["theta_err"][v].max())])
    fol = c["phase"] == 2.0
    row["following_at_q_max_fraction"] = float(np.mean(np.abs(c["q"][fol]) > 0.09)) if fol.any() else None
    return row


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="survey-mission")
    ap.add_argument("--runs", default="-1,0,1,4,5,7")
    ap.add_argument("--set", action="append", default=[], metavar="ROLE.KEY=VALUE")
    ap.add_argument("--fmu-dir", default="dist")
    ap.add_argument("--tag", default="shipped")
    ap.add_argument("--out", default=str(ROOT / "docs" / "follow_dips"))
    ap.add_argument("--md-only", action="store_true", help="write OUT.md from OUT.json, run nothing")
    args = ap.parse_args(argv)
    out = pathlib.Path(args.out)
    res = json.loads(out.with_suffix(".json").read_text()) if out.with_suffix(".json").exists() else {"rows": {}}
    for run in () if args.md_only else (int(x) for x in args.runs.split(",")):
        row = one(args.scenario, run, args.set, args.fmu_dir)
        row.update(scenario=args.scenario, tag=args.tag, sets=args.set)
        res["rows"][f"{args.scenario}/{args.tag}/{run}"] = row
        print(json.dumps(row), flush=True)
        out.with_suffix(".json").write_text(json.dumps(res, indent=1) + "\n")
    f = (lambda v, n=2: "n/a" if v is None else f"{v:.{n}f}")
    seabed = {}

    def relief(r):
        """The seabed along the line (x, the lines run north-south) within 40 m of the dip: its relief (m) and its
        steepest slope (deg) over 2 m, from the scenario's grid."""
        if r.get("x_m") is None:
            return "n/a"
        if r["scenario"] not in seabed:
            from auvcore.sensors import Bottom
            pp = load_scenario(r["scenario"]).plant
            seabed[r["scenario"]] = Bottom(pp.bottom, pp.bottom_columns, pp.bottom_positive, pp.bottom_offset)
        b = seabed[r["scenario"]]
        xs = np.arange(r["x_m"] - 40.0, r["x_m"] + 40.0 + 1e-9, 2.0)
        z = np.array([b.z(x, r["y_m"]) for x in xs])
        return f"{z.max() - z.min():.1f}; {math.degrees(math.atan(np.abs(np.diff(z)).max() / 2.0)):.0f}"
    lines = ["# Where the campaign's starts dip (docs/EQUATIONS.md 23.8)", "",
             "Written by `python docs/follow_dips.py` (each row's settings: its tag and `--set`; run -1 is the "
             "scenario as shipped, run i the campaign's start i, seed 25, the whole mission through the FMUs).", "",
             "| scenario | tag | run | status | least altitude after acquisition (m) | at t (s), x, y (m) | z_F there (m) "
             "| path above the seabed (m) | largest nose-down pitch, 20 s before (deg) | max abs(q) (rad/s) | envelope "
             "| rms after acquisition (m) | following at abs(q) > 0.09 rad/s | 15 s before: least q_d (rad/s), M (N.m), "
             "largest abs(delta_s) (deg), theta_err (rad) | seabed within 40 m along the line: relief (m); steepest slope (deg) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for key, r in res["rows"].items():
        where = (f"{r['t_s']:.1f}, {r['x_m']:.1f}, {r['y_m']:.1f}" if r.get("t_s") is not None else "n/a")
        lines.append(f"| {r['scenario']} | {r['tag']} | {r['run']} | {r['status']} | {f(r['min_altitude_after_m'])} | "
                     f"{where} | {f(r.get('z_F_m'))} | {f(r.get('path_above_seabed_m'))} | "
                     f"{f(r.get('max_nose_down_pitch_deg'), 1)} | {f(r.get('max_abs_q'), 3)} | "
                     f"{'tripped' if r.get('envelope_active') else 'no'} | {f(r['rms_altitude_error_m'], 3)} | "
                     f"{f(r.get('following_at_q_max_fraction'), 3)} | " + (
                         f"{r['min_q_d']:.3f}; {r['M_range_Nm'][0]:.2f} to {r['M_range_Nm'][1]:.2f}; "
                         f"{r['max_abs_delta_s_deg']:.1f}; {r['theta_err_range'][0]:.2f} to {r['theta_err_range'][1]:.2f}"
                         if r.get("min_q_d") is not None else "n/a") + f" | {relief(r)} |")
    out.with_suffix(".md").write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
