#!/usr/bin/env python3
"""The controller on real actuators at an autopilot's rate (issue 12): every number of docs/real_results.md.

    python docs/real_results.py [--out docs] [--workers 2] [--fmu-dir DIR]

Builds the FMUs from this tree (or uses ``--fmu-dir``) and runs, through the
FMUs under the fmpy master (Gauss-Seidel):

1. slope-real and sine-real (two stern thrusters, design = "sampled") at
   h = 0.0025, 0.05 and 0.1 s: the convergence numbers (harness.campaigns.sweep.convergence),
   the settle time against h = 0.0025 s, the applied and the commanded
   force and moment against the thrusters' limits, the integral of |T1| + |T2|;
2. the paper's slope and sine scenarios (free X, M) with design = "sampled"
   at h = 0.05 s, (a) with the paper's gains and wide filter limits
   (q_max = q_dot_max = 2) and (b) with the real scenarios' gains, against the
   paper design's continuous loop (the monolithic engine);
3. off-nominal starts on both real scenarios (depth offsets +-5, +-10 m,
   pitch offsets +-0.6 rad, u0 = 0 and 1 m/s) and other bottoms at 20 Hz: a
   straight path from 10 m off, and a synthetic rough bottom (slopes up to
   about 17 deg, at 5 m altitude; written by this script, seeded);
4. adaptive against baseline at 20 Hz on both real scenarios;
5. the mission step limit (harness.stability.mission, on the plain-Python
   loop) of the paper's and the real scenarios under both designs.

Writes ``real_results.json`` and ``real_results.md`` into ``--out``.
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

REAL = ("slope-real", "sine-real")
STEPS = (0.0025, 0.05, 0.1)
STARTS = [("dz0", -10.0), ("dz0", -5.0), ("dz0", 5.0), ("dz0", 10.0), ("dtheta0", -0.6), ("dtheta0", 0.6),
          ("u0", 0.0), ("u0", 1.0)]


def rough_bottom(path):
    """A seeded synthetic bottom: 600 m of ridges and a trench, samples every 5 m (depth positive down)."""
    import numpy as np
    rng = np.random.default_rng(12)
    x = np.arange(0.0, 605.0, 5.0)
    depth = (60.0 + 6.0 * np.sin(2 * np.pi * x / 180.0) + 3.0 * np.sin(2 * np.pi * x / 70.0 + 1.0)
             + np.cumsum(rng.normal(0.0, 0.15, len(x))))
    pathlib.Path(path).write_text("# synthetic rough bottom (docs/real_results.py), seed 12\nx,depth\n"
                                  + "".join(f"{a:.1f},{b:.3f}\n" for a, b in zip(x, depth)))
    slopes = np.degrees(np.arctan(np.abs(np.diff(depth) / np.diff(x))))
    return float(slopes.max())


def _job(job):
    """One co-simulation through the FMUs; returns its numbers (never raises)."""
    import numpy as np
    from harness.engines.cosim import BASELINE_SYSTEM, run_cosim
    from harness.outputs.metrics import summarize
    from harness.scenario import load_scenario
    from harness.campaigns.sweep import convergence
    t0 = time.perf_counter()
    sc = load_scenario(job["scenario"])
    if job.get("plant") or job.get("controller"):
        sc = sc.replace(plant=job.get("plant"), controller=job.get("controller"))
    kw = {}
    if job.get("baseline"):
        kw = {"system": BASELINE_SYSTEM, "controller_params": sc.baseline_params()}
    r = run_cosim(sc, job["h"], "gauss-seidel", fmu_dir=job["fmu_dir"], t_end=job.get("t_end"), **kw)
    c = r.columns
    u_d = sc.controller.u_d
    out = {"job": {k: v for k, v in job.items() if k != "fmu_dir"}, "status": r.status, "reason": r.reason,
           "wall_s": time.perf_counter() - t0}
    if len(c["time"]):
        out["summary"] = summarize(c, u_d)
        out["convergence"] = convergence(c, u_d)
        pp = sc.plant
        out["M_limit"] = pp.thruster_d * (pp.T_fwd_max + pp.T_rev_max) if pp.actuators == "thrusters" else None
        out["max_abs_M_cmd"] = float(np.nanmax(np.abs(c["M"])))
        out["max_abs_X_cmd"] = float(np.nanmax(np.abs(c["X"])))
        out["thrust_range"] = [float(np.nanmin([c["T1_applied"], c["T2_applied"]])),
                               float(np.nanmax([c["T1_applied"], c["T2_applied"]]))]
    return out


LIMITS = [("slope", "paper", None, 0.2), ("sine", "paper", None, 0.2),
          ("slope", "sampled", {"design": "sampled", "q_max": 2.0, "q_dot_max": 2.0}, 0.2),
          ("sine", "sampled", {"design": "sampled", "q_max": 2.0, "q_dot_max": 2.0}, 0.2),
          ("slope-real", "sampled", None, 1.2), ("sine-real", "sampled", None, 1.2),
          ("slope-real", "paper", {"design": "paper"}, 0.5), ("sine-real", "paper", {"design": "paper"}, 0.5)]


def _limit(job):
    """The mission step limit (harness.stability.mission) of one scenario and design, on the plain loop."""
    from harness.engines.sampled import run_sampled
    from harness.scenario import load_scenario
    from harness.stability.mission import mission_step_limit
    name, design, controller, h_hi = job
    sc = load_scenario(name)
    if controller:
        sc = sc.replace(controller=controller)
    t0 = time.perf_counter()
    r = mission_step_limit(sc, run_sampled, h_lo=min(sc.step_s, 0.0025 if design == "paper" else sc.step_s),
                           h_hi=h_hi)
    return {"scenario": name, "design": design, "controller": controller, "limit_s": r["limit_s"],
            "first_failing_s": r["first_failing_s"], "status": r.get("status"), "reason": r.get("reason"),
            "runs": len(r["runs"]), "wall_s": time.perf_counter() - t0}


def _mono(name, controller=None):
    from harness.outputs.metrics import summarize
    from harness.engines.monolithic import simulate_monolithic
    from harness.scenario import load_scenario
    from harness.campaigns.sweep import convergence
    sc = load_scenario(name)
    r = simulate_monolithic(sc.plant, sc.controller, sc.t_end)
    return {"summary": summarize(r.columns, sc.controller.u_d), "convergence": convergence(r.columns, sc.controller.u_d)}


def _gains(name):
    """The real scenarios' controller gains and H (to put the paper scenarios on the sampled design's gains)."""
    from harness.scenario import load_scenario
    cp = load_scenario(name).controller
    keys = ("k0", "eps", "k1", "k2", "k3", "k4", "k5", "q_max", "q_dot_max", "filter_omega", "filter_zeta")
    d = {k: getattr(cp, k) for k in keys}
    d.update({f"H_{n}": v for n, v in zip(("m_u", "m_q", "m_wq", "M_uw", "M_uabsw", "M_ww", "M_wabsw", "M_uq",
                                            "M_wabsq", "M_qabsq", "X_uu", "X_ww", "X_qq"), cp.gains_H())})
    return d


def jobs(fmu_dir, bottom_file):
    from harness.scenario import load_scenario
    J = []
    for name in REAL:
        for h in STEPS:
            J.append({"group": "steps", "scenario": name, "h": h})
        J.append({"group": "vs_baseline", "scenario": name, "h": 0.05, "baseline": True})
        pp = load_scenario(name).plant
        for key, val in STARTS:
            plant = {"z0": pp.z0 + val} if key == "dz0" else {"theta0": pp.theta0 + val} if key == "dtheta0" \
                else {"u0": val}
            J.append({"group": "starts", "scenario": name, "h": 0.05, "plant": plant, "start": [key, val]})
    J.append({"group": "bottoms", "scenario": "slope-real", "h": 0.05, "start": ["straight", 10.0],
              "plant": {"z0": 10.0, "x0": 0.0}, "controller": {"path": "straight"}, "t_end": 150.0})
    J.append({"group": "bottoms", "scenario": "slope-real", "h": 0.05, "start": ["rough bottom", 0.0],
              "plant": {"z0": 50.0, "theta0": 0.0, "x0": 0.0},
              "controller": {"path": bottom_file, "altitude_d": 5.0}, "t_end": 560.0})
    for name in ("slope", "sine"):
        J.append({"group": "paper_sampled", "scenario": name, "h": 0.05, "variant": "paper gains",
                  "controller": {"design": "sampled", "q_max": 2.0, "q_dot_max": 2.0}})
        J.append({"group": "paper_sampled", "scenario": name, "h": 0.05, "variant": "real gains",
                  "controller": {"design": "sampled", **_gains(f"{name}-real")}})
    for j in J:
        j["fmu_dir"] = str(fmu_dir)
    return J


def _fmt(v, f="{:.3g}"):
    return "-" if v is None else f.format(v)


def write_md(res, path, max_slope_deg, limits=()):
    L = ["# Real actuators at an autopilot's rate: measured (issue 12)", "",
         "Made by `python docs/real_results.py` (through the FMUs, Gauss-Seidel); the numbers are in "
         "`docs/real_results.json`. Converged: stays in the 0.1 m tube after first entering it, last-quarter "
         "|x_F|, |z_F| < 0.05 m, |u - u_d| < 0.01 m/s at the end (docs/EQUATIONS.md 10). The thrusters give "
         "|M| <= 22.5 N.m, X in [-80, 100] N.", ""]
    L += ["## 1. slope-real and sine-real against the step", "",
          "| scenario | h (s) | converged | settle (s) | settle / settle(0.0025) | last-quarter max |x_F|, |z_F| (m) "
          "| final |u - u_d| (m/s) | max |M| applied (N.m) | max |M| commanded / limit | thrust range (N) "
          "| int |T1|+|T2| (kN.s) | wall (s) |", "|" + "---|" * 12]
    for name in REAL:
        rows = [r for r in res if r["job"]["group"] == "steps" and r["job"]["scenario"] == name]
        ref = next(r for r in rows if r["job"]["h"] == 0.0025)["convergence"]["settle_time_s"]
        for r in rows:
            s, c = r["summary"], r["convergence"]
            ratio = c["settle_time_s"] / ref if c["settle_time_s"] and ref else None
            L.append(f"| {name} | {r['job']['h']:g} | {'yes' if c['converged'] else 'no'} | "
                     f"{_fmt(c['settle_time_s'], '{:.2f}')} | {_fmt(ratio, '{:.3f}')} | "
                     f"{s['last_quarter_max_abs_x_F']:.4f}, {s['last_quarter_max_abs_z_F']:.4f} | "
                     f"{abs(s['final']['u_err']):.1e} | {s.get('max_abs_M_applied', 0):.2f} | "
                     f"{r['max_abs_M_cmd'] / r['M_limit']:.2f} | "
                     f"[{r['thrust_range'][0]:.1f}, {r['thrust_range'][1]:.1f}] | "
                     f"{s.get('int_abs_T', 0) / 1e3:.2f} | {r['wall_s']:.1f} |")
    L += ["", "## 2. The paper's scenarios (free X, M) with design = 'sampled' at h = 0.05 s", "",
          "| scenario | gains | converged | settle (s) | paper design, continuous loop: settle (s) "
          "| last-quarter max |z_F| (m) | final |u - u_d| (m/s) | max |M| (N.m) |", "|" + "---|" * 8]
    for r in (r for r in res if r["job"]["group"] == "paper_sampled"):
        s, c = r["summary"], r["convergence"]
        mono = res_mono[r["job"]["scenario"]]["convergence"]["settle_time_s"]
        L.append(f"| {r['job']['scenario']} | {r['job']['variant']} | {'yes' if c['converged'] else 'no'} | "
                 f"{_fmt(c['settle_time_s'], '{:.2f}')} | {_fmt(mono, '{:.2f}')} | "
                 f"{s['last_quarter_max_abs_z_F']:.4f} | {abs(s['final']['u_err']):.1e} | {s['max_abs_M']:.1f} |")
    L += ["", "## 3. Off-nominal starts and other bottoms (h = 0.05 s, thrusters)", "",
          f"The rough bottom is synthetic (seeded, in this script), bottom slopes up to {max_slope_deg:.1f} deg, "
          "followed at 5 m altitude from a level start at z0 = 50 m (about 7 m above the path's start); the "
          "straight path (z = 0) starts 10 m below it at 60 deg nose-down.", "",
          "| scenario | start / bottom | converged | settle (s) | last-quarter max |z_F| (m) | status |",
          "|" + "---|" * 6]
    for r in (r for r in res if r["job"]["group"] in ("starts", "bottoms")):
        c, s = r.get("convergence", {}), r.get("summary", {})
        key, val = r["job"]["start"]
        what = {"dz0": f"z0 {val:+g} m", "dtheta0": f"theta0 {val:+g} rad", "u0": f"u0 = {val:g} m/s"}.get(
            key, f"{key}")
        L.append(f"| {r['job']['scenario'] if r['job']['group'] == 'starts' else '-'} | {what} | "
                 f"{'yes' if c.get('converged') else 'no'} | {_fmt(c.get('settle_time_s'), '{:.2f}')} | "
                 f"{_fmt(s.get('last_quarter_max_abs_z_F'), '{:.4f}')} | {r['status']} |")
    L += ["", "## 4. Adaptive (sampled design) against the baseline retuned for the thrusters, h = 0.05 s", "",
          "| scenario | controller | converged | settle (s) | RMS |z_F| settled (m) | max |z_F| settled (m) "
          "| int |T1|+|T2| (kN.s) |", "|" + "---|" * 7]
    for name in REAL:
        for r in res:
            j = r["job"]
            if j["scenario"] != name or not (j["group"] == "vs_baseline" or (j["group"] == "steps"
                                                                               and j["h"] == 0.05)):
                continue
            s, c = r["summary"], r["convergence"]
            L.append(f"| {name} | {'baseline' if j.get('baseline') else 'adaptive'} | "
                     f"{'yes' if c['converged'] else 'no (' + ', '.join(k for k in ('stays', 'last_quarter_ok', 'u_ok') if not c[k]) + ')'} | "
                     f"{_fmt(c['settle_time_s'], '{:.2f}')} | {_fmt(s['rms_z_F_settled'], '{:.4f}')} | "
                     f"{_fmt(s['max_abs_z_F_settled'], '{:.4f}')} | {s.get('int_abs_T', 0) / 1e3:.2f} |")
    if limits:
        L += ["", "## 5. Mission step limits (the whole scenario still converges), Gauss-Seidel", "",
              "Found by `harness.stability.mission.mission_step_limit` (log bisection to 5 %, two check runs "
              "below) on the plain-Python loop, which the FMUs equal bit for bit. The linear limits are in "
              "each scenario's `auvbf stability` report (stability.json, `step_limits`).", "",
              "| scenario | design | mission limit (s) | first failing (s) | runs | wall (s) |", "|" + "---|" * 6]
        for r in limits:
            lim = "-" if r["limit_s"] is None else (f">= {r['limit_s']:g}" if r["status"] == "at least h_hi"
                                                    else f"{r['limit_s']:.4g}")
            L.append(f"| {r['scenario']} | {r['design']}{' (paper gains, q limits 2)' if r['controller'] and r['controller'].get('q_max') else ''} | "
                     f"{lim} | {_fmt(r['first_failing_s'], '{:.4g}')} | {r['runs']} | {r['wall_s']:.0f} |"
                     + (f" {r['reason']}" if r["limit_s"] is None and r.get("reason") else ""))
    pathlib.Path(path).write_text("\n".join(L) + "\n")


res_mono = {}


def main(argv=None):
    global res_mono
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=str(ROOT / "docs"))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--fmu-dir", default=None)
    ap.add_argument("--no-limits", action="store_true", help="skip the mission step limits (section 5)")
    a = ap.parse_args(argv)
    from harness.fmubuild import build_all
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        fmu_dir = a.fmu_dir or str(pathlib.Path(tmp) / "fmus")
        if a.fmu_dir is None:
            build_all(fmu_dir)
        bottom = pathlib.Path(tmp) / "rough_bottom.csv"
        max_slope = rough_bottom(bottom)
        J = jobs(fmu_dir, str(bottom))
        with cf.ProcessPoolExecutor(a.workers) as ex:
            monos = {n: ex.submit(_mono, n) for n in ("slope", "sine")}
            res = list(ex.map(_job, J))
            res_mono = {n: f.result() for n, f in monos.items()}
            limits = list(ex.map(_limit, LIMITS)) if not a.no_limits else []
    for r in res:
        if r["job"].get("controller", {}).get("path", "").endswith("rough_bottom.csv"):
            r["job"]["controller"]["path"] = "rough_bottom.csv (synthetic, seed 12)"
    doc = {"runs": res, "paper_design_monolithic": res_mono, "rough_bottom_max_slope_deg": max_slope,
           "mission_step_limits": limits, "wall_s": time.perf_counter() - t0}
    (out / "real_results.json").write_text(json.dumps(doc, indent=1, default=float) + "\n")
    write_md(res, out / "real_results.md", max_slope, limits)
    print((out / "real_results.md").read_text())
    print(f"wall {doc['wall_s']:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
