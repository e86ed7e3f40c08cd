#!/usr/bin/env python3
"""The controller on a vehicle it was not designed on (issue 19): every number of docs/truth_results.md.

    python docs/truth_results.py [--out docs] [--workers 2] [--fmu-dir DIR]

The bottom follower's design model is the paper's 3-DOF model (docs/EQUATIONS.md 5-6, 14); the
truth is the 6-DOF plant AUV6DOF (section 17) with a heading autopilot (section 18), in the
system harness/systems/closed_loop_6dof.toml.  This script runs:

1. the shipped scenarios slope-6dof and sine-6dof through the FMUs (fmpy master, Gauss-Seidel) at
   h = 0.05 s and 0.1 s, with the adaptive law and with the baseline in the controller role
   (closed_loop_6dof_baseline.toml): the convergence numbers (harness.campaigns.sweep.convergence), the
   cross-track error, the applied and the commanded moment against the thrusters' limit, wall
   time and real-time factor;
2. what the controller loses on the truth plant and what each remedy buys, one change at a time,
   on the plain-Python loop (harness.engines.sampled.run_sampled, bit for bit the FMUs' result:
   tests/harness/test_system_n.py): the 3-DOF plant with and without the weight, the 6-DOF plant
   without the weight, with the real scenarios' controller unchanged, with the restoring moment
   fed forward (W_zG_known), with the gentler approach angle (k0 = 4), with twice the pitch-moment
   budget (thrusters at +-0.5 m), on a gentler path (the slope's heights halved), without the
   cross current.

3. the 200-run campaign on the 6-DOF plant, read from its shipped sweep.csv
   (docs/performance/sweep200-slope-6dof.csv, made by ``auvbf sweep slope-6dof --runs 200 --seed 1
   --workers 2``): the converged fraction by the drawn net buoyancy, and the runs that lost the track;
4. the regions of attraction of both controllers, read from the shipped roa.csv of each scenario
   (docs/roa/slope-6dof/, docs/roa/sine-6dof/, made by ``auvbf roa SCENARIO --controller both``).

Writes ``truth_results.json`` and ``truth_results.md`` into ``--out``.
"""
import argparse
import concurrent.futures as cf
import json
import pathlib
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

SHIPPED = ("slope-6dof", "sine-6dof")
STEPS = (0.05, 0.1)
BASELINE_6DOF = str(ROOT / "harness" / "systems" / "closed_loop_6dof_baseline.toml")
#: The extended law's terms (EQUATIONS 26, issue 27), off: the law as before issue 27.
OFF = {"adapt_restoring": False, "adapt_buoyancy": False, "adapt_trim": False}
#: The real scenarios' bottom follower as shipped for the 3-DOF plant (what the 6-DOF scenarios change).
#: The keys of round 3's tuning (EQUATIONS 26.8) at their defaults: with them the rows below are the laws they name.
R3_OFF = {"angle_error_max": 0.0, "hidden_z1_sat": 0.0}
REAL_CONTROLLER = {**OFF, **R3_OFF, "W_zG_known": 0.0, "k0": 6.0}
FF = {"W_zG_known": 53.4663}
#: The extended law as shipped before round 3's tuning (docs/adaptive_truth.py ROUND2).
ROUND2 = {**R3_OFF, "H_B_minus_W": 100.0, "H_M_trim": 300.0, "H_W_zG": 400.0, "k0": 4.0}


def gentler_slope(path):
    """The slope path's corner points (auvcore.paths.SLOPE_POINTS) with their heights above the start halved,
    written as a profile the controller follows at altitude_d = 8 m: climb 14.0 deg instead of 26.6 deg, descent
    8.5 deg instead of 16.7 deg."""
    from auvcore.paths import SLOPE_POINTS
    z0 = SLOPE_POINTS[0][1]
    rows = [(x, z0 + 0.5 * (z - z0) + 8.0) for x, z in SLOPE_POINTS]
    pathlib.Path(path).write_text("x_m,depth_m\n" + "".join(f"{x:.1f},{d:.3f}\n" for x, d in rows))
    return path


def variants(gentle_file):
    """``(group, scenario, label, {table: overrides})`` of section 2, slope and sine."""
    V = []
    for name, real in (("slope", "slope-real"), ("sine", "sine-real")):
        six = f"{name}-6dof"
        V += [(name, real, "3-DOF plant, as shipped (no weight)", {}),
              (name, real, "3-DOF plant with the weight (z_G = 3.41 cm)", {"plant": {"z_G": 0.034064}}),
              (name, real, "3-DOF plant with the weight, restoring fed forward",
               {"plant": {"z_G": 0.034064}, "controller": FF}),
              (name, six, "6-DOF, weight removed (z_G_scale = 0), real controller",
               {"plant": {"z_G_scale": 0.0}, "controller": REAL_CONTROLLER}),
              (name, six, "6-DOF, real controller unchanged", {"controller": REAL_CONTROLLER}),
              (name, six, "6-DOF, + restoring fed forward (k0 = 6)", {"controller": {**REAL_CONTROLLER, **FF}}),
              (name, six, "6-DOF, + k0 = 4 only (no feed-forward)",
               {"controller": {**OFF, **R3_OFF, "W_zG_known": 0.0, "k0": 4.0}}),
              (name, six, "6-DOF, + feed-forward + k0 = 4 (shipped before issue 27)",
               {"controller": {**OFF, **R3_OFF, **FF, "k0": 4.0}}),
              (name, six, "6-DOF, extended law, nothing told, k0 = 4 (shipped before round 3, EQUATIONS 26)",
               {"controller": ROUND2}),
              (name, six, "6-DOF, extended law, nothing told, tuned (shipped, EQUATIONS 26.8)", {}),
              (name, six, "6-DOF, real controller, twice the moment budget (d = 0.5 m)",
               {"plant": {"thruster_d": 0.5}, "controller": {**REAL_CONTROLLER, "thruster_d": 0.5}}),
              (name, six, "6-DOF, shipped, twice the moment budget (d = 0.5 m)",
               {"plant": {"thruster_d": 0.5}, "controller": {"thruster_d": 0.5}}),
              (name, six, "6-DOF, shipped, no cross current", {"plant": {"V_c_east": 0.0}}),
              (name, six, "6-DOF, shipped, no current at all",
               {"plant": {"V_c_east": 0.0, "V_c": 0.0}, "controller": {"V_c": 0.0}})]
    V += [("slope", "slope-6dof", "6-DOF, real controller, gentler path (heights halved)",
           {"plant": {"bottom": gentle_file}, "controller": {**REAL_CONTROLLER, "path": gentle_file, "altitude_d": 8.0}}),
          ("slope", "slope-6dof", "6-DOF, shipped, gentler path (heights halved)",
           {"plant": {"bottom": gentle_file}, "controller": {"path": gentle_file, "altitude_d": 8.0}})]
    return V


def _numbers(columns, sc, wall_s, status, reason):
    import numpy as np
    from harness.outputs.metrics import summarize
    from harness.campaigns.sweep import convergence
    u_d = sc.controller.u_d
    out = {"status": status, "reason": reason, "wall_s": wall_s}
    if len(columns["time"]):
        out["summary"] = summarize(columns, u_d)
        out["convergence"] = convergence(columns, u_d)
        pp = sc.params("plant")
        out["M_limit"] = pp.thruster_d * (pp.T_fwd_max + pp.T_rev_max)
        out["max_abs_M_cmd"] = float(np.nanmax(np.abs(columns["M"])))
        out["rtf"] = float(columns["time"][-1]) / wall_s if wall_s > 0 else None
    return out


def _fmu_job(job):
    """One co-simulation through the FMUs (never raises)."""
    from harness.engines.cosim import run_cosim
    from harness.scenario import load_scenario
    sc = load_scenario(job["scenario"])
    kw = {"system": BASELINE_6DOF, "controller_params": sc.baseline_params()} if job["baseline"] else {}
    t0 = time.perf_counter()
    r = run_cosim(sc, job["h"], "gauss-seidel", fmu_dir=job["fmu_dir"], **kw)
    return {"job": {k: v for k, v in job.items() if k != "fmu_dir"},
            **_numbers(r.columns, sc, time.perf_counter() - t0, r.status, r.reason)}


def _plain_job(v):
    """One variant on the plain-Python loop (never raises)."""
    from harness.engines.sampled import run_sampled
    from harness.scenario import load_scenario
    group, name, label, tables = v
    sc = load_scenario(name)
    sc = sc.replace(tables=tables)
    t0 = time.perf_counter()
    r = run_sampled(sc, sc.step_s, "gauss-seidel")
    return {"group": group, "scenario": name, "label": label, "tables": tables,
            **_numbers(r.columns, sc, time.perf_counter() - t0, r.status, r.reason)}


def _fmt(v, f="{:.3g}"):
    return "-" if v is None else f.format(v)


def _row(r):
    s, c = r.get("summary"), r.get("convergence")
    if not s:
        return f"| {'-'} | - | - | - | - | - | {r['status']}: {r['reason']} |"
    return (f"| {'yes' if c['converged'] else 'no'} | {_fmt(c['settle_time_s'], '{:.2f}')} | "
            f"{s['last_quarter_max_abs_z_F']:.4f} | "
            f"{_fmt(s.get('last_quarter_max_abs_cross_track_m'), '{:.3f}')} | "
            f"{_fmt(s.get('max_abs_M_applied'), '{:.2f}')} | {r['max_abs_M_cmd'] / r['M_limit']:.2f} | "
            f"{_fmt(s.get('min_altitude_m'), '{:.2f}')} |")


SWEEP_CSV = ROOT / "docs" / "performance" / "sweep200-slope-6dof.csv"
ROA_DIR = ROOT / "docs" / "roa"
#: Bands of the drawn net buoyancy |B - W| (N) of the campaign's analysis.
BW_BANDS = ((0.0, 3.0), (3.0, 9.0), (9.0, 18.0))
#: A run whose cross-track error ever exceeds this has lost its track (m).
LOST_TRACK_M = 5.0


def campaign(path=SWEEP_CSV):
    """The 6-DOF campaign's converged fraction by |B - W| band and its runs that lost the track."""
    import numpy as np
    import pandas as pd
    d = pd.read_csv(path)
    out = {"runs": len(d), "ok": int((d.status == "ok").sum()), "converged": int(d.converged.sum()), "bands": [],
           "lost_track": int((d.max_abs_cross_track_m > LOST_TRACK_M).sum())}
    lq = (d.last_quarter_max_abs_z_F < 0.05) & (d.last_quarter_max_abs_x_F < 0.05)
    out["last_quarter_ok"] = int(lq.sum())
    out["u_ok"] = int((d.final_u_err.abs() < 0.01).sum())
    for lo, hi in BW_BANDS:
        sel = d[(d.B_minus_W.abs() >= lo) & (d.B_minus_W.abs() < hi)]
        out["bands"].append({"lo": lo, "hi": hi, "runs": len(sel), "converged": int(sel.converged.sum()),
                             "median_last_quarter_z_F": float(np.median(sel.last_quarter_max_abs_z_F))})
    lost = d[d.max_abs_cross_track_m > LOST_TRACK_M]
    out["lost_track_min_current"] = float(lost.current_speed.min()) if len(lost) else None
    out["lost_track_median_current"] = float(lost.current_speed.median()) if len(lost) else None
    out["all_median_current"] = float(d.current_speed.median())
    return out


def roa(name):
    """Converged starts of each controller in the shipped roa.csv of ``name`` (None if not shipped)."""
    import pandas as pd
    f = ROA_DIR / name / "roa.csv"
    if not f.exists():
        return None
    d = pd.read_csv(f)
    return {c: {"starts": int((d.controller == c).sum()), "converged": int(d[d.controller == c].converged.sum())}
            for c in sorted(set(d.controller))}


def write_md(fmu_res, plain_res, path, camp=None, roas=None):
    L = ["# The controller on a vehicle it was not designed on: measured (issue 19)", "",
         "Made by `python docs/truth_results.py`; the numbers are in `docs/truth_results.json`. The truth plant "
         "is AUV6DOF (docs/EQUATIONS.md 17, preset auv160: Prestero's REMUS 100 scaled to 160 kg, its weight "
         "3.41 cm below the buoyancy, W z_G = 53.47 N.m/rad), with the heading autopilot (section 18) against a "
         "0.2 m/s cross current; the bottom follower's design model is the paper's 3-DOF model. Converged: "
         "stays in the 0.1 m tube after first entering it, last-quarter |x_F|, |z_F| < 0.05 m, |u - u_d| < "
         "0.01 m/s at the end (harness.campaigns.sweep.convergence). The thrusters give |M| <= 22.5 N.m (d = 0.25 m).", ""]
    L += ["## 1. slope-6dof and sine-6dof through the FMUs, adaptive and baseline", "",
          "| scenario | controller | h (s) | converged | settle (s) | last-quarter max \\|z_F\\| (m) "
          "| last-quarter max \\|cross-track\\| (m) | max \\|M\\| applied (N.m) | max \\|M\\| commanded / limit "
          "| least altitude (m) | wall (s) | real-time factor |", "|" + "---|" * 12]
    for r in fmu_res:
        j = r["job"]
        body = _row(r)[1:]
        L.append(f"| {j['scenario']} | {'baseline' if j['baseline'] else 'adaptive'} | {j['h']:g} |{body} "
                 f"{r['wall_s']:.1f} | {_fmt(r.get('rtf'), '{:.0f}')} |")
    L += ["", "Wall time and real-time factor: one run per process, two processes side by side on this "
          "machine's two cores (benchmarks/truth_speed.py measures the step alone, on one core).", ""]
    for group in ("slope", "sine"):
        L += [f"## 2{'a' if group == 'slope' else 'b'}. What the controller loses on the {group} path, and the "
              "remedies (plain loop, h = 0.05 s)", "",
              "| plant and controller | converged | settle (s) | last-quarter max \\|z_F\\| (m) "
              "| last-quarter max \\|cross-track\\| (m) | max \\|M\\| applied (N.m) "
              "| max \\|M\\| commanded / limit | least altitude (m) |", "|" + "---|" * 8]
        for r in (r for r in plain_res if r["group"] == group):
            L.append(f"| {r['label']} {_row(r)}")
        L.append("")
    if camp:
        L += ["## 3. The 200-run campaign on the 6-DOF plant", "",
              "Read from the shipped docs/performance/sweep200-slope-6dof.csv, made before issue 27: the law then told "
              "W z_G (W_zG_known), the draws those now named `--draws stress`. The extended law's campaigns, both "
              "draws: docs/adaptive_truth.md.", "",
              f"`auvbf sweep slope-6dof --runs 200 --seed 1 --workers 2` (harness/campaigns/sweep.py: +-30 % on the 34 "
              "coefficients, z_G among them, a net buoyancy B - W of U(-17.6, 17.6) N that nobody is told, a 3-D "
              "current to 0.3 m/s whose north-down part the controller is told, the initial offsets): "
              f"{camp['converged']} of {camp['runs']} runs converge ({100 * camp['converged'] / camp['runs']:.1f} %), "
              f"{camp['ok']} complete; {camp['last_quarter_ok']} meet the last-quarter bound, {camp['u_ok']} the speed "
              f"bound. {camp['lost_track']} runs lose the track (cross-track error beyond {LOST_TRACK_M:g} m at some "
              f"time; their currents {camp['lost_track_min_current']:.2f} m/s and more, median "
              f"{camp['lost_track_median_current']:.2f} m/s against {camp['all_median_current']:.2f} m/s for all runs).",
              "", "| drawn \\|B - W\\| (N) | runs | converged | median last-quarter max \\|z_F\\| (m) |",
              "|---|---|---|---|"]
        for b in camp["bands"]:
            L.append(f"| {b['lo']:g}-{b['hi']:g} | {b['runs']} | {b['converged']} "
                     f"({100 * b['converged'] / max(b['runs'], 1):.0f} %) | {b['median_last_quarter_z_F']:.3f} |")
        L.append("")
    if roas:
        L += ["## 4. Regions of attraction (`auvbf roa SCENARIO --controller both`, 63 starts: depth offset "
              "-10..10 m, pitch offset -0.6..0.6 rad)", "", "Read from the shipped docs/roa/*/roa.csv, made before issue "
              "27 (the adaptive law told W z_G); the extended law's: docs/adaptive_truth.md.", "",
              "| scenario | adaptive: converged | baseline: converged |",
              "|---|---|---|"]
        for name, r in roas.items():
            if r:
                L.append(f"| {name} | {r['adaptive']['converged']} of {r['adaptive']['starts']} | "
                         f"{r['baseline']['converged']} of {r['baseline']['starts']} |")
        L.append("")
    pathlib.Path(path).write_text("\n".join(L) + "\n")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs"))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--fmu-dir", default=None)
    args = ap.parse_args(argv)
    from harness.fmubuild import build_all
    with tempfile.TemporaryDirectory(prefix="truth_") as tmp:
        fmu_dir = args.fmu_dir or str(pathlib.Path(tmp) / "fmus")
        if args.fmu_dir is None:
            build_all(fmu_dir)
        gentle = gentler_slope(pathlib.Path(tmp) / "slope-gentle.csv")
        fmu_jobs = [{"scenario": n, "h": h, "baseline": b, "fmu_dir": fmu_dir}
                    for n in SHIPPED for b in (False, True) for h in STEPS]
        with cf.ProcessPoolExecutor(args.workers) as ex:
            fmu_res = list(ex.map(_fmu_job, fmu_jobs))
            plain_res = list(ex.map(_plain_job, variants(str(gentle))))
    out = pathlib.Path(args.out)
    for r in plain_res:   # the temporary profile's path is not a result
        for role, key in (("controller", "path"), ("plant", "bottom")):
            if key in r["tables"].get(role, {}):
                r["tables"][role][key] = "slope heights halved (docs/truth_results.py gentler_slope)"
    camp = campaign() if SWEEP_CSV.exists() else None
    roas = {name: roa(name) for name in SHIPPED}
    (out / "truth_results.json").write_text(json.dumps({"fmu": fmu_res, "plain": plain_res, "campaign": camp,
                                                        "roa": roas}, indent=1))
    write_md(fmu_res, plain_res, out / "truth_results.md", camp, roas)
    print(f"wrote {out / 'truth_results.md'} and truth_results.json")


if __name__ == "__main__":
    main()
