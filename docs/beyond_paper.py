#!/usr/bin/env python3
"""Beyond the paper: actuator limits, an estimated and drifting current, noisy sensing.

    python docs/beyond_paper.py [--fmu-dir dist] [--out docs]

Every run goes through the two FMUs (Gauss-Seidel, default step).  Writes
``docs/beyond_paper.json`` and the figures ``docs/figures/limits.png``,
``docs/figures/noise.png``; prints the tables of the issue note.
"""
import argparse
import json
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from auvcore.frame import errors_in_frame  # noqa: E402
from auvcore.paths import make_path  # noqa: E402
from harness.engines.cosim import run_cosim  # noqa: E402
from harness.fmubuild import ensure_built  # noqa: E402
from harness.outputs.metrics import settle_time, summarize  # noqa: E402
from harness.scenario import DEFAULT_STEP_S, load_scenario  # noqa: E402

NOISE_LEVELS_M = (0.0, 0.005, 0.01, 0.02, 0.05)


def true_errors(cols, cp):
    """x_F, z_F of the true position (x_true, z_true) in the target's frame."""
    path = make_path(cp.path, cp.altitude_d, cp.path_smoothing, cp.sine_end)
    xf, zf = np.empty(len(cols["time"])), np.empty(len(cols["time"]))
    for i, (x, z, s) in enumerate(zip(cols["x_true"], cols["z_true"], cols["s"])):
        xp, zp, th, _, _ = path.frame(s)
        xf[i], zf[i] = errors_in_frame(x, z, xp, zp, th)
    return xf, zf


def row(name, r, cp):
    s = summarize(r.columns, cp.u_d)
    return {"run": name, "status": r.status, "settle_time_s": s["settle_time_s"],
            "last_quarter_max_abs_z_F": s["last_quarter_max_abs_z_F"], "u_err_end": s["final"]["u_err"],
            "max_abs_M_commanded": s["max_abs_M"],
            "max_abs_M_applied": float(np.nanmax(np.abs(r.columns["M_applied"])))}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fmu-dir", default=str(ROOT / "dist"))
    ap.add_argument("--out", default=str(ROOT / "docs"))
    args = ap.parse_args(argv)
    out = pathlib.Path(args.out)
    (out / "figures").mkdir(parents=True, exist_ok=True)
    ensure_built(args.fmu_dir)
    h = DEFAULT_STEP_S
    res = {"step_s": h, "limits": [], "current": [], "noise": []}
    runs = {}
    for name in ("slope", "slope-limited", "sine", "sine-limited"):
        sc = load_scenario(name)
        r = run_cosim(sc, h, fmu_dir=args.fmu_dir)
        runs[name] = r.columns
        res["limits"].append(row(name, r, sc.controller))
    for base in ("slope", "sine"):
        for est in (False, True):
            for sigma in (0.0, 0.03):
                sc = load_scenario(base).replace(plant={"current_sigma": sigma},
                                                 controller={"estimate_current": est})
                r = run_cosim(sc, h, fmu_dir=args.fmu_dir)
                d = row(f"{base}, current {'estimated' if est else 'told (mean)'}, drift sigma {sigma} m/s",
                        r, sc.controller)
                d.update(scenario=base, estimated=est, current_sigma=sigma)
                res["current"].append(d)
    for sig in NOISE_LEVELS_M:
        sc = load_scenario("sine").replace(plant={"sigma_x": sig, "sigma_z": sig, "sigma_theta": sig / 10.0,
                                                  "sigma_u": sig / 5.0, "sigma_w": sig / 5.0,
                                                  "sigma_q": sig / 5.0, "sigma_altitude": sig})
        r = run_cosim(sc, h, fmu_dir=args.fmu_dir)
        c = r.columns
        xf, zf = true_errors(c, sc.controller)
        ts = settle_time(c["time"], xf, zf)
        settled = c["time"] >= (ts if ts is not None else c["time"][-1] * 0.75)
        res["noise"].append({"sigma_position_m": sig, "status": r.status, "settle_time_true_s": ts,
                             "rms_true_z_F_settled_m": float(np.sqrt(np.mean(zf[settled] ** 2))),
                             "rms_M_last_100s": float(np.sqrt(np.mean(c["M"][c["time"] > c["time"][-1] - 100] ** 2)))})
    (out / "beyond_paper.json").write_text(json.dumps(res, indent=2) + "\n")

    fig, ax = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for name, ls in (("slope", "-"), ("slope-limited", "--")):
        c = runs[name]
        ax[0].plot(c["time"], c["z_F"], ls, label=name)
        ax[1].plot(c["time"], c["M_applied"], ls, label=f"{name}: applied M")
    ax[1].plot(runs["slope-limited"]["time"], runs["slope-limited"]["M"], ":", label="slope-limited: commanded M")
    ax[0].set_ylabel("z_F (m)")
    ax[0].set_yscale("symlog", linthresh=0.1)
    ax[1].set_ylabel("M (N.m), symlog")
    ax[1].set_yscale("symlog", linthresh=10.0)
    ax[1].set_xlabel("time t (s)")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    ax[0].set_title(f"actuator limits |M| <= 500 N.m, |X| <= 100 N (FMUs, h = {h} s)")
    fig.tight_layout()
    fig.savefig(out / "figures" / "limits.png", dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(6, 4))
    sig = [d["sigma_position_m"] for d in res["noise"]]
    ax.plot(sig, [d["rms_true_z_F_settled_m"] for d in res["noise"]], "o-")
    ax.set_xlabel("position noise sigma (m); theta sigma/10 rad, u, w, q sigma/5")
    ax.set_ylabel("settled RMS of the true z_F (m)")
    ax.set_title("sine scenario: sensitivity to measurement noise (FMUs)")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "figures" / "noise.png", dpi=110)
    plt.close(fig)
    print(json.dumps(res, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
