#!/usr/bin/env python3
"""REMUS 100 on fins (issue 27, EQUATIONS 26.7): every number of docs/fins_truth.md.

    python docs/fins_truth.py [--out docs] [--workers 1] [--runs 100] [--parts after,baseline,before] [--redo]

bottom-measured-6dof (Prestero's REMUS 100 on the 6-DOF truth plant, stern planes from the bottom follower, the
path built from the altimeter and the forward echo sounder), ``--runs`` runs of the realistic draws of
harness/campaigns/draws.py (``auvbf sweep bottom-measured-6dof --runs N --seed 1 --draws realistic``: every
coefficient and z_G a factor U(0.7, 1.3), B - W U(-3.3, 3.3) N on top of its own +3.34 N, a horizontal current of
U(0, 0.3) m/s, a vertical one of at most 1e-3 m/s, the start offset by dx0, dz0 U(-5, 5) m and dtheta0 U(-0.3,
0.3) rad), seed 1.  Parts (each kept in ``fins_truth.json`` as it is done; a stopped run takes up where it
stopped, run by run):

* ``after``: the scenario as committed (the extended law of EQUATIONS 26, nothing told; the propeller turning at
  the nominal vehicle's trim rate at the start, plant n0 = 24.97 rev/s);
* ``baseline``: the same draws flown by the depth/pitch cascade of the scenario's [baseline] table
  (fmu_baseline structure = "cascade", EQUATIONS 12.1; ``--controller baseline``), as docs/baseline_truth.py does;
* ``before``: the scenario as it was at commit 4b42186 (:data:`BEFORE`, the [controller] keys this issue
  changed, and the propeller at rest at the start, plant n0 = 0, put back);
* ``after_rest``: the committed [controller] table with the propeller at rest at the start (n0 = 0: the first
  step of the change, the gains alone);
* ``cruise_start`` (the diagnosis that led to the shipped n0): the committed [controller] table with the
  propeller started at each drawn vehicle's own trim rate at u0 (plant n0 = fmu_6dof.trim's n) instead of at
  rest, which removes the start's fall of speed to about 1 m/s.

The issue's figure: a run meets it when the TRUE altitude stays >= 0.5 altitude_d (4 m) over the whole run and
the rms altitude error, counted from the first entry into the 1 m band (as docs/adaptive_truth.py section 4), is
<= 0.5 m.  A collision is a run whose true altitude reaches 0 (the plain loop flies on below the seabed; the FMU
engine ends such a run with status "collision"), so its later rows are not physical.  Every run is the plain
loop of the co-simulation (harness.engines.sampled.run_sampled, Gauss-Seidel, 20 Hz), bit for bit the FMUs'.

Each run's row also keeps what tells its failure apart (EQUATIONS 26.7): the least speed over the first 10 s
(the propeller's spin-up from rest), the largest |theta|, the seconds with the stern planes at their limit, the
time and the along-track position of the least altitude, the drawn net buoyancy and the fin and Munk factors.
"""
import argparse
import functools
import json
import math
import pathlib
import sys
import time
from multiprocessing import Pool

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

NAME = "bottom-measured-6dof"
BASELINE_6DOF = str(ROOT / "harness" / "systems" / "closed_loop_6dof_baseline.toml")
#: The [controller] keys of bottom-measured-6dof that issue 27's fins work changed, with their values at commit
#: 4b42186 (``before``).  Filled in by the change itself (EQUATIONS 26.7).
BEFORE = {"k0": 2.0, "k5": 60.0}
PARTS = ("after", "baseline", "before", "after_rest", "cruise_start")
#: The propeller at rest at the start (the scenario's n0 before issue 27's fins work).
AT_REST = {"n0": 0.0}
#: The scenario itself, undrawn (``--parts nominal``): the committed table and the table at 4b42186.
NOMINAL = "nominal"


def figures(sc, r, ad):
    """The issue's figures and the diagnosis columns of one run (``ad`` the altitude_d)."""
    import numpy as np
    c = r.columns
    out = {"status": r.status, "reason": r.reason}
    if not len(c["time"]):
        return out
    t = np.asarray(c["time"])
    a = np.asarray(c["altitude_true"])
    band = np.abs(a - ad) < 1.0
    i0 = int(np.argmax(band)) if band.any() else len(a)
    im = int(np.argmin(a))
    hit = np.nonzero(a <= 0.0)[0]
    u = np.asarray(c["u"])
    out.update(min_altitude=float(a.min()), altitude_d=ad, t_min_altitude=float(t[im]),
               x_min_altitude=float(np.asarray(c["x"])[im]),
               rms_altitude_error=float(np.sqrt(np.mean((a[i0:] - ad) ** 2))) if i0 < len(a) else None,
               t_band=float(t[i0]) if i0 < len(a) else None,
               collision=bool(len(hit)), t_collision=float(t[hit[0]]) if len(hit) else None,
               u_min_10s=float(u[t <= 10.0].min()), max_abs_theta=float(np.abs(np.asarray(c["theta"])).max()))
    if "delta_s_applied" in c:
        ds = np.abs(np.asarray(c["delta_s_applied"]))
        out["fin_limit_s"] = float(sc.step_s * np.sum(ds >= 0.98 * sc.plant.fin_delta_max))
    if "M_ratio" in c:
        out["max_M_ratio"] = float(np.max(c["M_ratio"]))
    return out


def job(args):
    part, i = args
    from harness.campaigns.draws import campaign_ranges, draw_run, drawn_scenario, scenario_drawn
    from harness.engines.sampled import run_sampled
    from harness.scenario import load_scenario
    from fmu_6dof.params import coefficient
    sc0 = load_scenario(NAME)
    d = draw_run(1, i, scenario_drawn(sc0, "realistic"), campaign_ranges(sc0, "realistic"))
    sc = drawn_scenario(sc0, d)
    row = {"run": i, "B_minus_W": coefficient(sc.plant, "B_minus_W"), "current_speed": d["current_speed"],
           "dz0": d["dz0"], "dtheta0": d["dtheta0"], "f_C_L_alpha": d["f_C_L_alpha"], "f_M_uw": d["f_M_uw"],
           "f_z_G": d["f_z_G"]}
    t0 = time.perf_counter()
    try:
        if part == "baseline":
            r = run_sampled(sc, sc.step_s, system=BASELINE_6DOF, controller_params=sc.baseline_params())
            ad = sc.baseline_params().altitude_d
        else:
            if part == "before":
                sc = sc.replace(controller=BEFORE, plant=AT_REST)
            elif part == "after_rest":
                sc = sc.replace(plant=AT_REST)
            elif part == "cruise_start":
                from fmu_6dof.trim import trim
                t = trim(sc.params("plant"), u=sc.plant.u0)
                row["n0"] = t["n"]
                sc = sc.replace(plant={"n0": t["n"]})
            r = run_sampled(sc, sc.step_s, "gauss-seidel")
            ad = sc.controller.altitude_d
        row.update(figures(sc, r, ad))
    except (ArithmeticError, ValueError, RuntimeError) as exc:
        row.update(status="failed", reason=f"{type(exc).__name__}: {exc}")
    row["wall_s"] = time.perf_counter() - t0
    return row


@functools.lru_cache(maxsize=None)
def trim_fins(i, u):
    """The stern-plane angle (deg) of REMUS 100's level trim at speed ``u`` for run ``i``'s drawn plant
    (fmu_6dof.trim, EQUATIONS 17.9; None where no trim exists): the angle the heave and pitch balance of the drawn
    B - W needs, against the 15 deg the planes have (EQUATIONS 26.2, 26.7)."""
    from harness.campaigns.draws import campaign_ranges, draw_run, drawn_scenario, scenario_drawn
    from harness.scenario import load_scenario
    from fmu_6dof.trim import trim
    sc0 = load_scenario(NAME)
    d = draw_run(1, i, scenario_drawn(sc0, "realistic"), campaign_ranges(sc0, "realistic"))
    try:
        t = trim(drawn_scenario(sc0, d).params("plant"), u=u)
    except (ArithmeticError, ValueError, RuntimeError):
        return None
    return math.degrees(abs(t["delta_s"])) if t["residual"] < 1e-6 else None


def failure_kind(r):
    """How a run that misses the figure failed, from its row (EQUATIONS 26.7): ``start`` (pitched past 1 rad, the
    least altitude within the first 15 s: the propeller's spin-up from rest), ``approach`` (never past 1 rad: the
    overshoot of the approach from the start's offset, or a slow rms), ``later`` (pitched past 1 rad after 15 s)."""
    if r.get("max_abs_theta") is None:
        return "failed"
    if r["max_abs_theta"] < 1.0:
        return "approach"
    return "start" if r["t_min_altitude"] <= 15.0 else "later"


def beyond_fins(i):
    """True when run i's drawn vehicle has no level trim at 1 m/s within the stern planes' 15 deg (the speed the
    start falls to): its B - W cannot be carried there (EQUATIONS 26.2)."""
    d = trim_fins(i, 1.0)
    return d is None or d > 15.0


def meets(r):
    return (r.get("min_altitude") is not None and r["min_altitude"] >= 0.5 * r["altitude_d"]
            and r.get("rms_altitude_error") is not None and r["rms_altitude_error"] <= 0.5)


def summary(rows):
    import numpy as np
    rms = [r["rms_altitude_error"] for r in rows if r.get("rms_altitude_error") is not None]
    mins = [r["min_altitude"] for r in rows if r.get("min_altitude") is not None]
    return {"runs": len(rows), "meets": sum(1 for r in rows if meets(r)),
            "meets_pct": 100.0 * sum(1 for r in rows if meets(r)) / len(rows) if rows else None,
            "below_half": sum(1 for r in rows if r.get("min_altitude") is not None
                              and r["min_altitude"] < 0.5 * r["altitude_d"]),
            "rms_over": sum(1 for r in rows if r.get("rms_altitude_error") is None or r["rms_altitude_error"] > 0.5),
            "collisions": sum(1 for r in rows if r.get("collision")),
            "failed": sum(1 for r in rows if r.get("status") != "ok"),
            "median_rms": float(np.median(rms)) if rms else None, "max_rms": max(rms) if rms else None,
            "least_altitude": min(mins) if mins else None}


def _f(v, f="{:.3g}"):
    return "-" if v is None else f.format(v)


def write_md(res, path):
    L = ["# REMUS 100 on fins: bottom-measured-6dof, the realistic campaign (issue 27)", "",
         "Made by `python docs/fins_truth.py` (numbers in `docs/fins_truth.json`; the method of the change: "
         "`python docs/fins_tuning.py`, docs/fins_tuning.json, EQUATIONS 26.7). Draws: `auvbf sweep "
         "bottom-measured-6dof --runs N --seed 1 --draws realistic` (coefficients and z_G +-30 %, B - W +-3.3 N on "
         "top of REMUS 100's +3.34 N, horizontal current 0-0.3 m/s, start offsets dz0 +-5 m, dtheta0 +-0.3 rad). "
         "Every run is the plain loop (`harness.engines.sampled.run_sampled`, bit for bit the FMUs'). A run meets "
         "the issue's figure when the true altitude stays >= 0.5 altitude_d (4 m) over the whole run and the rms "
         "altitude error from the first entry into the 1 m band is <= 0.5 m. A collision: the true altitude reaches "
         "0 (the plain loop flies on, so a collided run's least altitude is not physical).", "",
         "| controller | runs | meet both | below 4 m | rms > 0.5 m | collisions | failed | median rms (m) | "
         "largest rms (m) | least altitude (m) |", "|---|---|---|---|---|---|---|---|---|---|"]
    label = {"after": "extended law, as committed (after; propeller at the trim rate at the start)",
             "before": "extended law, the scenario at 4b42186 (before: its table, propeller at rest)",
             "after_rest": "extended law, the committed table, propeller at rest at the start",
             "baseline": "baseline cascade ([baseline], fmu_baseline), the committed start",
             "cruise_start": "extended law, the committed table, the propeller at each draw's own trim rate (diagnosis)"}
    for part in PARTS:
        if part not in res:
            continue
        s = summary(res[part])
        L.append(f"| {label[part]} | {s['runs']} | **{s['meets']} ({_f(s['meets_pct'], '{:.1f}')} %)** | "
                 f"{s['below_half']} | {s['rms_over']} | {s['collisions']} | {s['failed']} | "
                 f"{_f(s['median_rms'], '{:.3f}')} | {_f(s['max_rms'], '{:.3f}')} | {_f(s['least_altitude'], '{:.2f}')} |")
    L.append("")
    if NOMINAL in res:
        n = res[NOMINAL]
        L += [f"The scenario itself (undrawn, `--parts nominal`): the committed table least true altitude "
              f"{n['after']['min_altitude']:.2f} m, rms altitude error {n['after']['rms_altitude_error']:.3f} m; the table "
              f"at 4b42186 {n['before']['min_altitude']:.2f} m, {n['before']['rms_altitude_error']:.3f} m.", ""]
    if "cruise_start" in res:
        cs = res["cruise_start"]
        L += [f"The diagnosis row flies {len(cs)} runs (first runs {', '.join(str(r['run']) for r in cs[:20])}, the "
              "runs the committed table misses, with `--only`; then the others in order), the committed table with "
              "the propeller started at the drawn "
              "vehicle's trim rate at u0 (plant n0, fmu_6dof.trim) instead of at rest; it led to the shipped start, "
              "the nominal vehicle's trim rate n0 = 24.97 rev/s for every draw (`after`).", ""]
    L += ["How the runs that miss it failed (`failure_kind`: start = pitched past 1 rad with the least altitude in "
          "the first 15 s; approach = never past 1 rad; later = past 1 rad after 15 s), and how many of them are "
          "draws whose level trim at 1 m/s (the speed the start falls to while the propeller spins up from rest) needs "
          "more than the 15 deg of stern plane or has none (`beyond_fins`, fmu_6dof.trim):", "",
          "| controller | misses | start | approach | later | failed | of them beyond the fins at 1 m/s | "
          "beyond the fins at 1 m/s, all runs |", "|---|---|---|---|---|---|---|---|"]
    for part in PARTS:
        if part not in res:
            continue
        rows = res[part]
        bad = [r for r in rows if not meets(r)]
        k = [failure_kind(r) for r in bad]
        L.append(f"| {label[part]} | {len(bad)} | {k.count('start')} | {k.count('approach')} | {k.count('later')} | "
                 f"{k.count('failed')} | {sum(1 for r in bad if beyond_fins(r['run']))} | "
                 f"{sum(1 for r in rows if beyond_fins(r['run']))} of {len(rows)} |")
    L.append("")
    for part in PARTS:
        if part not in res:
            continue
        bad = [r for r in res[part] if not meets(r)]
        L += [f"### The runs that miss it: {label[part]} ({len(bad)})", "",
              "| run | B - W (N) | dz0 (m) | dtheta0 (rad) | f C_L_alpha | f M_uw | trim delta_s at 1.5 / 1.0 m/s (deg) "
              "| least u, first 10 s (m/s) | least altitude (m) | at t (s) | at x (m) | rms (m) | max \\|theta\\| (rad) "
              "| fins at limit (s) | collision | kind |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in bad:
            L.append(f"| {r['run']} | {r['B_minus_W']:.2f} | {r['dz0']:.2f} | {r['dtheta0']:.2f} | "
                     f"{r['f_C_L_alpha']:.2f} | {r['f_M_uw']:.2f} | {_f(trim_fins(r['run'], 1.5), '{:.1f}')} / "
                     f"{_f(trim_fins(r['run'], 1.0), '{:.1f}')} | {_f(r.get('u_min_10s'), '{:.2f}')} | "
                     f"{_f(r.get('min_altitude'), '{:.2f}')} | {_f(r.get('t_min_altitude'), '{:.1f}')} | "
                     f"{_f(r.get('x_min_altitude'), '{:.0f}')} | "
                     f"{_f(r.get('rms_altitude_error'), '{:.3f}')} | {_f(r.get('max_abs_theta'), '{:.2f}')} | "
                     f"{_f(r.get('fin_limit_s'), '{:.1f}')} | {'yes' if r.get('collision') else 'no'} | {failure_kind(r)} |")
        L.append("")
    path.write_text("\n".join(L) + "\n")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=str(ROOT / "docs"))
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--parts", default=",".join(PARTS))
    ap.add_argument("--redo", action="store_true")
    ap.add_argument("--only", default=None, help="RUN,RUN,...: only these runs of the campaign (the diagnosis part "
                    "cruise_start on the runs that miss the figure)")
    args = ap.parse_args(argv)
    out = pathlib.Path(args.out)
    jf = out / "fins_truth.json"
    res = json.loads(jf.read_text()) if jf.exists() else {}
    for part in args.parts.split(","):
        if part == NOMINAL:
            from harness.engines.sampled import run_sampled
            from harness.scenario import load_scenario
            res[NOMINAL] = {}
            for key, keys in (("after", {}), ("before", BEFORE)):
                sc = load_scenario(NAME)
                sc = sc.replace(controller=keys, plant=AT_REST) if keys else sc
                res[NOMINAL][key] = figures(sc, run_sampled(sc, sc.step_s, "gauss-seidel"), sc.controller.altitude_d)
            print("nominal:", {k: (v["min_altitude"], v["rms_altitude_error"]) for k, v in res[NOMINAL].items()})
            continue
        if part not in PARTS:
            raise ValueError(f"--parts: {part!r} is not one of {', '.join(PARTS)}")
        if args.redo:
            res.pop(part, None)
        rows = res.setdefault(part, [])
        done = {r["run"] for r in rows}
        want = [int(i) for i in args.only.split(",")] if args.only else range(args.runs)
        todo = [(part, i) for i in want if i not in done]
        t0 = time.perf_counter()
        with Pool(args.workers) as pool:
            for row in pool.imap(job, todo, chunksize=1):
                rows.append(row)
                jf.write_text(json.dumps(res, indent=1, sort_keys=True))
                write_md(res, out / "fins_truth.md")
        s = summary(rows)
        print(f"{part}: {s['meets']}/{s['runs']} meet it, {s['collisions']} collisions "
              f"({time.perf_counter() - t0:.0f} s)", flush=True)
    jf.write_text(json.dumps(res, indent=1, sort_keys=True))
    write_md(res, out / "fins_truth.md")
    print(f"wrote {out / 'fins_truth.md'} and fins_truth.json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
