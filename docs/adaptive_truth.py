#!/usr/bin/env python3
"""The extended law on the truth plant (issue 27, docs/EQUATIONS.md 26): every number of docs/adaptive_truth.md.

    python docs/adaptive_truth.py [--out docs] [--workers 2] [--runs 200] [--fins-runs 100] [--parts P,...]
                                  [--campaigns NAME/DRAWS[:RUNS],...] [--redo]

Parts (each kept in ``adaptive_truth.json`` as it is done, so a stopped run takes up where it stopped;
``--parts`` runs only those named, ``--redo`` runs them again):

1. ``shipped``: slope-6dof, sine-6dof and bottom-measured-6dof as shipped (the extended law, nothing told) and
   as before issue 27 (the law told W z_G, ``W_zG_known``; the extended terms off), as round 2 and round 3
   shipped it (``ROUND2``, ``ROUND3``): convergence
   (harness.campaigns.sweep.convergence), settle time, the largest commanded over available pitch moment
   (output ``M_ratio``), the estimates at the end against the plant's values;
2. ``campaigns``: slope-6dof and sine-6dof, ``--runs`` runs each (seed 1), the realistic draws and the stress
   draws of harness/campaigns/draws.py: converged, by drawn |B - W| (0-3, 3-9, 9-18 N), settle times;
3. ``roa``: the 63 starts of harness/campaigns/roa.py's default grid (dz0 -10..10 m x dtheta0 -0.6..0.6 rad)
   on both paths;
4. ``fins``: bottom-measured-6dof (REMUS 100, fins), ``--fins-runs`` runs of the realistic draws (coefficients
   +-30 %, B - W +-3.3 N on top of its own +3.34 N): the least true altitude over the run and the rms altitude
   error from the first entry into the 1 m band.

Section 0 of the md sets round 3 as shipped (``docs/adaptive_truth_round3.json``, this script's json then) beside
the figures now, with the margins of docs/law_tuning.json (part ``margin``).

Every run is the plain-Python loop of the co-simulation (harness.engines.sampled.run_sampled, Gauss-Seidel, the
scenario's step), which is bit for bit the FMUs' result (tests/crosscheck); the draws are those ``auvbf sweep
SCENARIO --runs N --seed 1 --draws realistic|stress`` makes (harness.campaigns.draws).  Heavy: about 900 runs.
"""
import argparse
import json
import math
import pathlib
import sys
import time
from multiprocessing import Pool

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

BEFORE = {"adapt_restoring": False, "adapt_buoyancy": False, "adapt_trim": False}
#: The extended law as shipped before round 3's tuning (docs/EQUATIONS.md 26.8; docs/law_tuning.py): the keys the
#: shipped slope-6dof and sine-6dof [controller] tables changed, at their values before.
ROUND2 = {"H_B_minus_W": 100.0, "H_M_trim": 300.0, "H_W_zG": 400.0, "k0": 4.0, "hidden_z1_sat": 0.0,
          "angle_error_max": 0.0}
#: The extended law as shipped in round 3 (docs/law_tuning.py ROUND3 over ROUND2: H_B_minus_W 800, H_M_trim 1200,
#: k0 8, hidden_z1_sat 0.01, angle_error_max 0.6), before round 4 retuned it with the stability margin (26.8).
ROUND3 = {**ROUND2, "H_B_minus_W": 800.0, "H_M_trim": 1200.0, "angle_error_max": 0.6, "hidden_z1_sat": 0.01,
          "k0": 8.0}
#: This script's json as it stood with round 3's tuning shipped (the 'before' of section 0).
ROUND3_JSON = ROOT / "docs" / "adaptive_truth_round3.json"
TOLD_WZG = {"slope-6dof": 53.4663, "sine-6dof": 53.4663, "bottom-measured-6dof": 5.86057}
BINS = ((0.0, 3.0), (3.0, 9.0), (9.0, 18.0))
PATHS = ("slope-6dof", "sine-6dof")


def _truth(sc):
    from fmu_6dof.params import coefficient
    pp = sc.params("plant")
    W = coefficient(pp, "m") * 9.81
    return {"W_zG": W * coefficient(pp, "z_G"), "B_minus_W": coefficient(pp, "B_minus_W"), "M_trim": 0.0}


def _run(sc):
    from harness.engines.sampled import run_sampled
    return run_sampled(sc, sc.step_s, "gauss-seidel")


def _figures(sc, r):
    import numpy as np
    from harness.campaigns.sweep import convergence
    c = r.columns
    out = {"status": r.status, "reason": r.reason}
    if not len(c["time"]):
        return out
    t = np.asarray(c["time"])
    cv = convergence(c, sc.controller.u_d)
    ratio = np.asarray(c["M_ratio"])
    out.update(converged=cv["converged"], settle_s=cv["settle_time_s"], stays=cv["stays"],
               last_quarter_ok=cv["last_quarter_ok"], max_M_ratio=float(ratio.max()),
               max_M_ratio_after_10s=float(ratio[t > 10.0].max()) if (t > 10.0).any() else None,
               s_M_ratio_over_1_5=float(0.05 * np.sum(ratio > 1.5)),
               estimates={k: float(c[k][-1]) for k in ("W_zG_hat", "B_minus_W_hat", "M_trim_hat")})
    if "altitude_true" in c and sc.controller.path == "measured":
        a = np.asarray(c["altitude_true"])
        ad = sc.controller.altitude_d
        band = np.abs(a - ad) < 1.0
        i0 = int(np.argmax(band)) if band.any() else len(a)
        out.update(min_altitude=float(a.min()), altitude_d=ad,
                   rms_altitude_error=float(np.sqrt(np.mean((a[i0:] - ad) ** 2))) if i0 < len(a) else None)
    return out


def shipped_job(job):
    from harness.scenario import load_scenario
    name, variant = job
    sc = load_scenario(name)
    if variant == "before":                                 # the law of before issue 27, its gains too
        sc = sc.replace(controller={**BEFORE, **ROUND2, "W_zG_known": TOLD_WZG[name]})
    elif variant == "round2":
        sc = sc.replace(controller=ROUND2)
    elif variant == "round3":
        sc = sc.replace(controller=ROUND3)
    t0 = time.perf_counter()
    r = _run(sc)
    return {"scenario": name, "variant": variant, "truth": _truth(sc), "wall_s": time.perf_counter() - t0,
            **_figures(sc, r)}


def campaign_job(job):
    from harness.campaigns.draws import campaign_ranges, draw_run, drawn_scenario, scenario_drawn
    from harness.scenario import load_scenario
    name, campaign, i = job[:3]
    sc0 = load_scenario(name)
    d = draw_run(1, i, scenario_drawn(sc0, campaign), campaign_ranges(sc0, campaign))
    sc = drawn_scenario(sc0, d)
    if len(job) > 3 and job[3] == "before":                 # the law before issue 27: W z_G told, terms off
        sc = sc.replace(controller={**BEFORE, "W_zG_known": TOLD_WZG[name]})
    row = {"run": i, "B_minus_W": d["B_minus_W"], "current_speed": d["current_speed"]}
    try:
        row.update(_figures(sc, _run(sc)))
    except (ArithmeticError, ValueError, RuntimeError) as exc:
        row.update(status="failed", reason=f"{type(exc).__name__}: {exc}")
    row.pop("estimates", None)
    return row


def roa_job(job):
    from harness.campaigns.roa import _point_scenario
    from harness.scenario import load_scenario
    name, dz0, dth0 = job
    sc0 = load_scenario(name)
    sc = _point_scenario(sc0, dz0, dth0, sc0.plant.u0)
    row = {"dz0": dz0, "dtheta0": dth0}
    row.update(_figures(sc, _run(sc)))
    row.pop("estimates", None)
    return row


def _summary(rows):
    import numpy as np
    n = len(rows)
    conv = [r for r in rows if r.get("converged")]
    out = {"runs": n, "converged": len(conv), "converged_pct": 100.0 * len(conv) / n if n else None,
           "failed": sum(1 for r in rows if r.get("status") != "ok")}
    out["bins"] = []
    for lo, hi in BINS:
        b = [r for r in rows if lo <= abs(r["B_minus_W"]) < hi]
        out["bins"].append({"lo": lo, "hi": hi, "runs": len(b), "converged": sum(1 for r in b if r.get("converged")),
                            "pct": 100.0 * sum(1 for r in b if r.get("converged")) / len(b) if b else None})
    st = [r["settle_s"] for r in conv if r.get("settle_s") is not None]
    out["settle_median_s"] = float(np.median(st)) if st else None
    mr = [r["max_M_ratio"] for r in rows if r.get("max_M_ratio") is not None]
    out["max_M_ratio_median"] = float(np.median(mr)) if mr else None
    return out


def _feasible():
    """{(scenario, draws): the runs whose steady flight the thrusters can give on both of the path's steepest
    stretches} from docs/law_tuning.json (``python docs/law_tuning.py --parts feasibility``, EQUATIONS 26.8)."""
    f = ROOT / "docs" / "law_tuning.json"
    if not f.exists():
        return {}
    out = {}
    for name, e in json.loads(f.read_text()).get("feasibility", {}).items():
        for camp, rows in e["campaigns"].items():
            out[(name, camp)] = {r["run"] for r in rows if r["climb"]["feasible"] and r["descent"]["feasible"]}
    return out


def _baseline():
    """The baseline cascade's campaign and ROA figures (docs/baseline_truth.json, section 'comparison')."""
    f = ROOT / "docs" / "baseline_truth.json"
    if not f.exists():
        return {}
    c = json.loads(f.read_text()).get("comparison", {})
    rows = [r for r in c.get("campaigns", []) if r.get("controller", "").startswith("baseline")]
    return {"campaigns": rows, "roa": c.get("roa", {})}


def _fmt(v, f="{:.3g}"):
    return "-" if v is None else f.format(v)


def _round4(res):
    """Section 0: round 3 as shipped (docs/adaptive_truth_round3.json) -> as shipped now, and the margins of both
    (docs/law_tuning.json, part margin)."""
    if not ROUND3_JSON.exists():
        return []
    old = json.loads(ROUND3_JSON.read_text())
    L = ["## 0. Round 4: the law retuned with the stability margin (before: round 3 as shipped -> after: as shipped)",
         "", "The before column is this script's output with round 3's tuning shipped (docs/adaptive_truth_round3.json, "
         "the same commands, seed 1); the margins are docs/law_tuning.md section 3's (`python docs/law_tuning.py "
         "--parts margin`; the truth loop at its level trim, equal on both paths).", "",
         "| figure | slope-6dof before | slope-6dof after | sine-6dof before | sine-6dof after |", "|---|---|---|---|---|"]
    tun = ROOT / "docs" / "law_tuning.json"
    mg = json.loads(tun.read_text()).get("margin") if tun.exists() else None
    if mg and "best" in mg:
        by = {json.dumps(r["settings"], sort_keys=True): r for r in mg["rows"]}
        r3 = by.get(json.dumps({k: ROUND3[k] for k in ("H_B_minus_W", "H_M_trim", "angle_error_max", "hidden_z1_sat",
                                                       "k0")}, sort_keys=True))
        now = mg["rows"][mg["best"]]
        for lab, k, f in (("phase margin at M (deg)", "phase_margin_deg", "{:.1f}"),
                          ("min \\|1 + L\\| at M", "stability_margin", "{:.3f}"),
                          ("step limit, Gauss-Seidel (s)", "step_limit_gs_s", "{:.4g}"),
                          ("step limit, Jacobi (s)", "step_limit_jacobi_s", "{:.4g}")):
            cells = [_fmt(r["stability"][n][k], f) if r else "-" for n in PATHS for r in (r3, now)]
            L.append(f"| {lab} | " + " | ".join(cells) + " |")
        for lab, f in (("stable command gains at M", None),):
            cells = []
            for n in PATHS:
                for r in (r3, now):
                    lo, hi = r["stability"][n]["gain_interval"] if r else (None, None)
                    cells.append(f"{_fmt(lo, '{:.2f}')}-{_fmt(hi, '{:.2f}')}")
            L.append(f"| {lab} | " + " | ".join(cells) + " |")

    def shipped(d, n):
        return next((r for r in d.get("shipped", []) if r["scenario"] == n and r["variant"] == "shipped"), {})

    for lab, k, f in (("shipped run: settle (s)", "settle_s", "{:.2f}"), ("shipped run: largest M_ratio", "max_M_ratio",
                                                                           "{:.2f}"),
                      ("shipped run: time M_ratio > 1.5 (s)", "s_M_ratio_over_1_5", "{:.2f}")):
        cells = []
        for n in PATHS:
            for d in (old, res):
                r = shipped(d, n)
                cells.append(("" if r.get("converged", True) else "not converged, ") + _fmt(r.get(k), f))
        L.append(f"| {lab} | " + " | ".join(cells) + " |")
    for camp in ("realistic", "stress"):
        for lab in ("converged", "|B-W| 0-3 / 3-9 / 9-18 N", "median settle (s)"):
            cells = []
            for n in PATHS:
                for d in (old, res):
                    rows = d.get("campaigns", {}).get(f"{n}/{camp}")
                    if not rows:
                        cells.append("-")
                        continue
                    sm = _summary(rows)
                    cells.append(f"{sm['converged']} of {sm['runs']} ({sm['converged_pct']:.1f} %)" if lab == "converged"
                                 else _fmt(sm["settle_median_s"], "{:.1f}") if lab.startswith("median") else
                                 " / ".join(_fmt(b["pct"], "{:.0f}") + " %" for b in sm["bins"]))
            L.append(f"| {camp} campaign (seed 1): {lab.replace('|', chr(92) + '|')} | " + " | ".join(cells) + " |")
    for camp in ("realistic", "stress"):                  # like for like where the two campaigns' lengths differ
        lens = [len(d.get("campaigns", {}).get(f"{n}/{camp}", [])) for n in PATHS for d in (old, res)]
        k = min(lens)
        if k and len(set(lens)) > 1:
            cells = [f"{sum(1 for r in d['campaigns'][f'{n}/{camp}'][:k] if r.get('converged'))} of {k}"
                     for n in PATHS for d in (old, res)]
            L.append(f"| {camp} campaign (seed 1): converged in runs 0-{k - 1} (both) | " + " | ".join(cells) + " |")
    cells = []
    for n in PATHS:
        for d in (old, res):
            rows = d.get("roa", {}).get(n)
            cells.append(f"{sum(1 for r in rows if r.get('converged'))} of {len(rows)}" if rows else "-")
    L += [f"| regions of attraction (63 starts) | " + " | ".join(cells) + " |", ""]
    return L


def write_md(res, path, args):
    L = ["# The extended law on the truth plant (issue 27)", "",
         "Made by `python docs/adaptive_truth.py` (numbers in `docs/adaptive_truth.json`); the law is EQUATIONS 26 "
         "(the weight's restoring moment W z_G, the net buoyancy B - W and the trim moment adapted from 0, nothing "
         "told), the plant the 6-DOF truth plant (EQUATIONS 17). Every run is the plain-Python loop of the "
         "co-simulation (`harness.engines.sampled.run_sampled`, bit for bit the FMUs'); converged is "
         "`harness.campaigns.sweep.convergence` (the 0.1 m tube kept after the first entry, last quarter within "
         "0.05 m, |u - u_d| < 0.01 m/s). M_ratio is the controller's output |M| / M_available (EQUATIONS 26.5; "
         "thrusters 22.5 N.m).", ""]
    L += _round4(res)
    if "shipped" in res:
        L += ["## 1. The shipped scenarios", "",
              "`before`: the law before issue 27 (W_zG_known told, the extended terms off, k0 4); `round2`: the extended law "
              "as shipped before round 3's tuning (adaptive_truth.ROUND2: H_B_minus_W 100, H_M_trim 300, H_W_zG 400, "
              "k0 4, no hidden_z1_sat, no angle_error_max); `round3`: as shipped in round 3 (adaptive_truth.ROUND3: "
              "H_B_minus_W 800, H_M_trim 1200, k0 8, hidden_z1_sat 0.01, angle_error_max 0.6); `shipped`: the "
              "scenario as committed (nothing told; round 4's tuning, EQUATIONS 26.8). The issue's targets: converged, settle <= 50 s, max M_ratio <= 1.5.", "",
              "| scenario | law | converged | settle (s) | max M_ratio | after 10 s | time M_ratio > 1.5 (s) | "
              "W z_G^ / true (N.m) | (B-W)^ / true (N) | M_trim^ (N.m) | least altitude (m) | rms altitude error (m) |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in res["shipped"]:
            e, tr = r.get("estimates", {}), r["truth"]
            L.append(f"| {r['scenario']} | {r['variant']} | {r.get('converged')} | {_fmt(r.get('settle_s'), '{:.2f}')} "
                     f"| {_fmt(r.get('max_M_ratio'), '{:.2f}')} | {_fmt(r.get('max_M_ratio_after_10s'), '{:.2f}')} "
                     f"| {_fmt(r.get('s_M_ratio_over_1_5'), '{:.2f}')} "
                     + (f"| told {TOLD_WZG[r['scenario']]:.2f} / {tr['W_zG']:.2f} " if r["variant"] == "before" else
                        f"| {_fmt(e.get('W_zG_hat'), '{:.2f}')} / {tr['W_zG']:.2f} ")
                     + f"| {_fmt(e.get('B_minus_W_hat'), '{:.2f}')} / {tr['B_minus_W']:.2f} "
                     f"| {_fmt(e.get('M_trim_hat'), '{:.2f}')} | {_fmt(r.get('min_altitude'), '{:.2f}')} "
                     f"| {_fmt(r.get('rms_altitude_error'), '{:.3f}')} |")
        L.append("")
    if "campaigns" in res:
        L += ["## 2. Campaigns (seed 1)", "",
              "The same draws as `auvbf sweep SCENARIO --runs N --seed 1 --draws realistic|stress` (the first N of "
              "them); the extended law as shipped unless the row says the law before issue 27.", "",
              "| scenario | draws | runs | converged | \\|B-W\\| 0-3 N | 3-9 N | 9-18 N | failed | median settle (s) "
              "| median of max M_ratio | converged of the draws the thrusters can hold (both stretches) | of the others |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|"]
        feas = _feasible()
        for key, rows in res["campaigns"].items():
            s = _summary(rows)
            name, camp, *law = key.split("/")
            camp += " (law before issue 27: W z_G told)" if law else ""
            bins = " | ".join(f"{b['converged']}/{b['runs']} ({_fmt(b['pct'], '{:.0f}')} %)" for b in s["bins"])
            ok = feas.get((name, camp))
            if ok is not None:
                good = [r for r in rows if r["run"] in ok]
                bad = [r for r in rows if r["run"] not in ok]
                split = (f"{sum(1 for r in good if r.get('converged'))} of {len(good)} | "
                         f"{sum(1 for r in bad if r.get('converged'))} of {len(bad)}")
            else:
                split = "- | -"
            L.append(f"| {name} | {camp} | {s['runs']} | {s['converged']} ({_fmt(s['converged_pct'], '{:.1f}')} %) "
                     f"| {bins} | {s['failed']} | {_fmt(s['settle_median_s'], '{:.1f}')} "
                     f"| {_fmt(s['max_M_ratio_median'], '{:.2f}')} | {split} |")
        base = _baseline()
        for r in base.get("campaigns", []):
            if not r["controller"].startswith("baseline"):
                continue
            s = r["summary"]
            bins = " | ".join(f"{b['converged']}/{b['runs']} ({100.0 * b['converged'] / b['runs']:.0f} %)"
                              for b in s["B_minus_W_bins"])
            L.append(f"| {r['scenario']} | {r['draws']} (the {r['controller']} cascade, EQUATIONS 12.1) | "
                     f"{s['runs']} | {s['converged']} ({100.0 * s['converged'] / s['runs']:.1f} %) | {bins} | "
                     f"{s['runs'] - s['completed']} | {_fmt(s['median_settle_s'], '{:.1f}')} | "
                     f"{_fmt(s.get('median_max_abs_M_over_limit'), '{:.2f}')} (its PID's demand) | - | - |")
        if base:
            L += ["", "The baseline's rows are read from docs/baseline_truth.json (`python docs/baseline_truth.py`: "
                  "`auvbf sweep SCENARIO --runs N --seed 1 --draws DRAWS --controller baseline --workers 1`, the same "
                  "draws run for run; the baseline is not changed by round 3). The last two columns split the runs by "
                  "docs/law_tuning.md section 1: whether the two thrusters can give the steady flight the drawn vehicle "
                  "needs on the path's steepest climb and descent (EQUATIONS 26.8)."]
        L.append("")
    if "roa" in res:
        L += ["## 3. Regions of attraction (63 starts: dz0 -10..10 m x dtheta0 -0.6..0.6 rad)", "",
              "| scenario | controller | converged | of |", "|---|---|---|---|"]
        base = _baseline().get("roa", {})
        for name, rows in res["roa"].items():
            L.append(f"| {name} | adaptive (shipped) | {sum(1 for r in rows if r.get('converged'))} | {len(rows)} |")
            b = [r for r in base.get(name, []) if r.get("controller") == "baseline"]
            if b:
                L.append(f"| {name} | baseline cascade (docs/baseline_truth.json: `auvbf roa {name} --controller "
                         f"baseline --workers 1`) | {sum(1 for r in b if r.get('converged'))} | {len(b)} |")
        L.append("")
    for key, law in (("fins", "the extended law as shipped"), ("fins_before", "the law before issue 27 (W z_G told)")):
        if key not in res:
            continue
        rows = res[key]
        ok = [r for r in rows if r.get("min_altitude") is not None and r["min_altitude"] >= 0.5 * r["altitude_d"]
              and r.get("rms_altitude_error") is not None and r["rms_altitude_error"] <= 0.5]
        import numpy as np
        rms = [r["rms_altitude_error"] for r in rows if r.get("rms_altitude_error") is not None]
        mins = [r["min_altitude"] for r in rows if r.get("min_altitude") is not None]
        lost = sum(1 for r in rows if r.get("min_altitude") is not None and r["min_altitude"] < 0.5 * r["altitude_d"])
        # the plain loop does not stop at the seabed (the FMU engine ends such a run with status "collision"):
        # a run whose true altitude reaches 0 is counted here, and its rows beyond the contact are not physical
        hits = sum(1 for r in rows if r.get("min_altitude") is not None and r["min_altitude"] <= 0.0)
        L += [f"## 4{'' if key == 'fins' else 'b'}. REMUS 100 on fins: bottom-measured-6dof, realistic draws "
              f"(coefficients +-30 %, B - W +-3.3 N), {law}", "",
              f"{len(rows)} runs (seed 1; {lost} go below 0.5 altitude_d at some time): **{len(ok)} ({100.0 * len(ok) / len(rows):.1f} %)** keep the true altitude "
              f">= 0.5 altitude_d (4 m) over the whole run with the rms altitude error (from the first entry into the "
              f"1 m band) <= 0.5 m; collisions (true altitude <= 0; the plain loop flies on, so the least altitude "
              f"below is not physical): {hits}; failed runs: {sum(1 for r in rows if r.get('status') != 'ok')}; median rms "
              f"{_fmt(float(np.median(rms)) if rms else None, '{:.3f}')} m, largest {_fmt(max(rms) if rms else None, '{:.3f}')} "
              f"m; least altitude over the runs {_fmt(min(mins) if mins else None, '{:.2f}')} m.", ""]
    path.write_text("\n".join(L) + "\n")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=str(ROOT / "docs"))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--fins-runs", type=int, default=100)
    ap.add_argument("--parts", default="shipped,campaigns,roa,fins")
    ap.add_argument("--campaigns", default="slope-6dof/realistic,sine-6dof/realistic,slope-6dof/stress,"
                    "sine-6dof/stress", help="NAME/DRAWS[/before][:RUNS[@FIRST]],... (RUNS: default --runs; /before: "
                    "the law before issue 27; @FIRST: runs FIRST.. of the campaign, a part to merge)")
    ap.add_argument("--redo", action="store_true")
    args = ap.parse_args(argv)
    out = pathlib.Path(args.out)
    jf = out / "adaptive_truth.json"
    res = json.loads(jf.read_text()) if jf.exists() else {}

    def save():
        jf.write_text(json.dumps(res, indent=1, sort_keys=True))
        write_md(res, out / "adaptive_truth.md", args)

    parts = args.parts.split(",")
    with Pool(args.workers) as pool:
        if "shipped" in parts and ("shipped" not in res or args.redo):
            jobs = [(n, v) for n in PATHS for v in ("before", "round2", "round3", "shipped")]
            res["shipped"] = pool.map(shipped_job, jobs, chunksize=1)
            save()
            print("shipped done", flush=True)
        if "campaigns" in parts:
            res.setdefault("campaigns", {})
            for spec in args.campaigns.split(","):
                key, _, n = spec.partition(":")                 # NAME/DRAWS[/before][:RUNS[@FIRST]]
                if key in res["campaigns"] and not args.redo:
                    continue
                name, camp, *law = key.split("/")
                t0 = time.perf_counter()
                n, _, first = n.partition("@")                  # runs FIRST.. FIRST + RUNS - 1 (a part, merged later)
                runs, first = (int(n) if n else args.runs), (int(first) if first else 0)
                res["campaigns"][key] = pool.map(campaign_job, [(name, camp, i, *law)
                                                                for i in range(first, first + runs)], chunksize=1)
                save()
                print(key, "done", f"{time.perf_counter() - t0:.0f} s", _summary(res["campaigns"][key])["converged"],
                      flush=True)
        if "roa" in parts:
            from harness.campaigns.roa import parse_grid
            from harness.scenario import load_scenario
            res.setdefault("roa", {})
            for name in PATHS:
                if name in res["roa"] and not args.redo:
                    continue
                g = parse_grid(None, load_scenario(name))
                pts = [(name, dz, dt) for dz in g.dz0 for dt in g.dtheta0]
                res["roa"][name] = pool.map(roa_job, pts, chunksize=1)
                save()
                print("roa", name, "done", flush=True)
        if "fins_before" in parts and ("fins_before" not in res or args.redo):
            res["fins_before"] = pool.map(campaign_job, [("bottom-measured-6dof", "realistic", i, "before")
                                                         for i in range(args.fins_runs)], chunksize=1)
            save()
            print("fins before done", flush=True)
        if "fins" in parts and ("fins" not in res or args.redo):
            res["fins"] = pool.map(campaign_job, [("bottom-measured-6dof", "realistic", i)
                                                  for i in range(args.fins_runs)], chunksize=1)
            save()
            print("fins done", flush=True)
    save()
    print(f"wrote {out / 'adaptive_truth.md'} and adaptive_truth.json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
