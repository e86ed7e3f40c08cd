"""The first seconds of the starts that touch the seabed (issue 25; docs/EQUATIONS.md 24.12).

    python docs/low_slow_starts.py [--runs 15,19] [--set ROLE.KEY=VALUE ...] [--t-end 20] [--fmu-dir dist] [--md-only]
                                   [--tag NAME] [--out docs/low_slow_starts]

Run i of ``auvbf starts survey-mission --seed 25`` (the same draws and FMUs), its first T seconds.  Per run: the
status and the contact time, the least true altitude, how far the vehicle sank and how far the seabed rose under it from the start to the
contact, the largest nose-down pitch, and at the time of the largest pitch acceleration nose-down the pitch moments
of REMUS 100's lumped model (Prestero 2001; EQUATIONS 17): the Munk moment M_uw u w (M_uw = 24 kg), the stern planes'
M_uuds u^2 delta_s (6.15 kg/rad) and the weight's W z_G sin(theta) (5.86 N.m), each in N.m with its sense.  Appends
to OUT.json (keyed by tag and run), rewrites OUT.md.
"""
import argparse
import json
import math
import pathlib
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from harness.campaigns.starts import draw_start, start_scenario  # noqa: E402
from harness.cli import apply_sets  # noqa: E402
from harness.engines.cosim import run_cosim  # noqa: E402
from harness.engines.status import first_contact  # noqa: E402
from harness.scenario import load_scenario  # noqa: E402

M_UW, M_UUDS, W_ZG = 24.0, 6.15, 5.86057        # Prestero's REMUS 100 (the plant's remus100 preset, EQUATIONS 17.3)


def one(run, sets, fmu_dir, t_end):
    d = draw_start(25, run)
    sc = start_scenario(load_scenario("survey-mission"), d)
    sc = apply_sets(sc, sets)                        # auvbf's --set: any role's key, the envelope's too, checked
    r = run_cosim(sc, fmu_dir=fmu_dir, t_end=t_end)
    c = {k: np.asarray(v, dtype=float) for k, v in r.columns.items() if np.asarray(v).dtype.kind in "fiub"}
    hit = first_contact(r.columns)
    k = len(c["time"]) - 1
    seabed = c["z_true"] + c["altitude_true"]
    # nose-down pitch acceleration (theta positive nose down): where the moments were most against the planes
    qd = np.gradient(c["q"], c["time"])
    j = int(np.argmax(qd[: k + 1]))
    u, w, th, ds = c["u"][j], c["w"][j], c["theta"][j], c["delta_s_applied"][j]
    return {"run": run, **d, "status": r.status, "contact_t_s": hit["time_s"] if hit else None,
            "sank_m": float(c["z_true"][k] - c["z_true"][0]), "seabed_rose_m": float(seabed[0] - seabed[k]),
            "max_nose_down_pitch_deg": math.degrees(float(c["theta"].max())), "least_altitude_m": float(c["altitude_true"].min()),
            "at_t_s": float(c["time"][j]), "u": float(u), "w": float(w),
            "munk_Nm": abs(M_UW * u * w), "planes_Nm": abs(M_UUDS * u * u * ds), "planes_deg": math.degrees(float(ds)),
            "weight_Nm": abs(W_ZG * math.sin(th)), "u_at_end": float(c["u"][k]),
            # the propeller rate the plant is told (the envelope's output: the follower's unless tripped), and the speed
            "n_cmd_0": float(c["envelope.n_prop"][0]), "n_cmd_2s": float(c["envelope.n_prop"][40]),
            "u_2s": float(c["u"][40])}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", default="15,19")
    ap.add_argument("--set", action="append", default=[], metavar="ROLE.KEY=VALUE")
    ap.add_argument("--t-end", type=float, default=20.0)
    ap.add_argument("--fmu-dir", default="dist")
    ap.add_argument("--tag", default="shipped")
    ap.add_argument("--out", default=str(ROOT / "docs" / "low_slow_starts"))
    ap.add_argument("--md-only", action="store_true", help="write OUT.md from OUT.json, run nothing")
    args = ap.parse_args(argv)
    out = pathlib.Path(args.out)
    res = json.loads(out.with_suffix(".json").read_text()) if out.with_suffix(".json").exists() else {"rows": {}}
    for run in () if args.md_only else (int(x) for x in args.runs.split(",")):
        row = one(run, args.set, args.fmu_dir, args.t_end)
        row.update(tag=args.tag, sets=args.set, t_end=args.t_end)
        res["rows"][f"{args.tag}/{run}"] = row
        print(json.dumps(row), flush=True)
    if not args.md_only:
        out.with_suffix(".json").write_text(json.dumps(res, indent=1) + "\n")
    lines = ["# The first seconds of the starts that touch the seabed (docs/EQUATIONS.md 24.12)", "",
             "Written by `python docs/low_slow_starts.py` (survey-mission's campaign starts, seed 25, through the FMUs; "
             "each row's settings: its tag and `--set`).", "",
             "| tag | run | altitude0 (m) | u0 (m/s) | dpsi0 (deg) | status | contact (s) | least true altitude (m) | sank (m) | seabed rose (m) | "
             "largest nose-down pitch (deg) | at the largest nose-down pitch acceleration: t (s), u (m/s), w (m/s) | "
             "Munk moment (N.m) | planes (N.m, deg) | weight (N.m) | propeller command at 0 s, 2 s (rev/s) | u at 2 s (m/s) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in res["rows"].values():
        ct = "none" if r["contact_t_s"] is None else f"{r['contact_t_s']:.2f}"
        lines.append(f"| {r['tag']} | {r['run']} | {r['altitude0']:.2f} | {r['u0']:.2f} | {math.degrees(r['dpsi0']):.0f} | "
                     f"{r['status']} | {ct} | {r['least_altitude_m']:.2f} | {r['sank_m']:.2f} | {r['seabed_rose_m']:.2f} | "
                     f"{r['max_nose_down_pitch_deg']:.1f} | {r['at_t_s']:.2f}, {r['u']:.2f}, {r['w']:.3f} | "
                     f"{r['munk_Nm']:.2f} | {r['planes_Nm']:.2f}, {r['planes_deg']:.1f} | {r['weight_Nm']:.2f} | "
                     f"{r['n_cmd_0']:.1f}, {r['n_cmd_2s']:.1f} | {r['u_2s']:.2f} |")
    out.with_suffix(".md").write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
