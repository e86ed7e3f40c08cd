#!/usr/bin/env python3
"""How the extended law's gains and keys for slope-6dof and sine-6dof were chosen, and what the vehicle allows
(issue 27, docs/EQUATIONS.md 26.8-26.9): every number of docs/law_tuning.md.

    python docs/law_tuning.py [--out docs] [--parts feasibility,search,margin] [--tune-runs N] [--redo]
                              [--no-fly]

Parts (kept in ``law_tuning.json`` as each is done):

1. ``feasibility``: the steady straight flight each drawn vehicle needs on the paths' steepest stretches
   (slope-6dof: the smoothed slope's 23.0 deg climb and 15.3 deg descent; sine-6dof: its 11.3 deg climb and
   descent), at u = 1 m/s through the water with the drawn plant and current: the pitch, angle of attack, surge
   force and pitch moment from the 6-DOF plant's own equations (:func:`fmu_6dof.dynamics.derivatives`, Newton on
   u = 1, u_dot = w_dot = q_dot = 0 and the ground path angle), and whether the two thrusters (each -40..50 N at
   +-0.25 m) can give that (X, M) at all.  For the 200 draws of ``auvbf sweep NAME --runs 200 --seed 1`` (realistic
   and stress) and the shipped vehicle; for the shipped one also the steepest path angle it can hold.
2. ``search``: the stated tuning method.  Candidate controller settings (the table ``CANDIDATES``, each
   :data:`BASE`, the table as shipped before round 3, plus its keys: the adaptation rates, the keys of 26.8 and the
   budget of 26.5 one at a time and together, then a few values of each gain around the best) are each flown on a
   fixed tuning set that is NOT the reported campaigns: the
   shipped starts of both paths and the first ``--tune-runs`` realistic draws of seed 2 (the reported campaigns are
   seed 1).  Score: most converged (harness.campaigns.sweep.convergence, EQUATIONS 10.1), then the smallest mean
   settle time (a run not converged counts as 300 s).  The winner was what round 3 shipped.
3. ``margin`` (round 4, issue 27): the search of part 2 with the stability margin in the objective.  Each
   candidate of :data:`MARGIN_CANDIDATES` (round 3's winner with H_M_trim, H_B_minus_W, k0 and the other keys
   moved around it) is first put through the truth loop's linear analysis on slope-6dof and sine-6dof
   (:func:`margin_figures`: the level trim, the loop broken at M, the step limits under the Gauss-Seidel and the
   Jacobi master; the functions ``auvbf stability NAME --no-mission`` calls, EQUATIONS 25.3, 25.7, 25.9).  The
   constraint (:data:`MARGIN_CONSTRAINT`): on both paths the Jacobi step limit >= 2 x the shipped step (0.1 s)
   and the phase margin at M >= 20 deg.  A candidate that fails it is listed with its margins and not flown
   (``--no-fly`` stops after the analysis); one that meets it is flown on part 2's tuning set (seed 2) and scored
   as part 2 scores.  The winner: the best score among those that meet the constraint.

Every run is the plain-Python loop (harness.engines.sampled.run_sampled, Gauss-Seidel, the scenario's step), bit
for bit the FMUs' (tests/crosscheck).
"""
import argparse
import json
import math
import pathlib
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

#: The paths' steepest stretches (ground path angle, climb positive, deg): from auvcore.paths (slope with the
#: shipped 8 m fillets: largest theta_F 22.976 deg climbing at x = 40 m, 15.3 deg descending at x = 126 m; the sine
#: z = 10 sin(0.02 x): atan(0.2) = 11.31 deg both ways).
STRETCHES = {"slope-6dof": (("climb", 22.976), ("descent", -15.3)),
             "sine-6dof": (("climb", 11.310), ("descent", -11.310))}
THRUST = {"d": 0.25, "T_fwd": 50.0, "T_rev": 40.0}


def steady(md, gamma, u=1.0, current=(0.0, 0.0, 0.0), tol=1e-10):
    """Steady straight flight at ground path angle ``gamma`` (rad, climb > 0) and surge speed ``u`` through the
    water, with a constant current (north, east, down) (m/s): Newton on the unknowns (ground speed, angle of
    attack, X, M_NED) of the four equations u = u, u_dot = w_dot = q_dot = 0 of the 6-DOF plant (no sideslip:
    the heading crabs into the east current).  Returns theta (NED, nose-up), alpha, w, X, M (NED) and the residual."""
    from fmu_6dof import dynamics
    cn, ce, cd = current

    def res(z):
        Vg, al, X, M = z
        c = (Vg * math.cos(gamma) - cn, -ce, -Vg * math.sin(gamma) - cd)      # water-relative velocity, NED
        ch = math.hypot(c[0], c[1])
        cm = math.sqrt(ch * ch + c[2] * c[2])
        th = math.atan2(-c[2], ch) + al
        uu, ww = cm * math.cos(al), cm * math.sin(al)
        s = (0.0, 0.0, 1.0e3) + dynamics.quaternion(0.0, th, 0.0) + (uu, 0.0, ww, 0.0, 0.0, 0.0)
        d = dynamics.derivatives(s, md, X, M, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        return [uu - u, d[7], d[9], d[11]], th, ww

    z = [u, 0.0, -md.X_uu * u * u, 0.0]
    for _ in range(60):
        r, th, ww = res(z)
        if max(abs(v) for v in r) < tol:
            break
        cols = []
        for j in range(4):
            h = 1e-7 * max(1.0, abs(z[j]))
            zp = list(z)
            zp[j] += h
            cols.append([(a - b) / h for a, b in zip(res(zp)[0], r)])
        A = [[cols[j][i] for j in range(4)] + [-r[i]] for i in range(4)]
        for col in range(4):                                  # Gauss-Jordan with partial pivoting
            piv = max(range(col, 4), key=lambda k: abs(A[k][col]))
            A[col], A[piv] = A[piv], A[col]
            for k in range(4):
                if k != col:
                    f = A[k][col] / A[col][col]
                    A[k] = [a - f * b for a, b in zip(A[k], A[col])]
        z = [a + A[i][4] / A[i][i] for i, a in enumerate(z)]
    r, th, ww = res(z)
    return {"theta": th, "alpha": z[1], "w": ww, "X": z[2], "M": z[3], "residual": max(abs(v) for v in r)}


def thrust_feasible(X, M):
    """True when the two thrusters give (X, M): T1, T2 = X/2 +- M/(2 d) each within [-T_rev, T_fwd] (14.1)."""
    d, tf, tr = THRUST["d"], THRUST["T_fwd"], THRUST["T_rev"]
    t1, t2 = 0.5 * X + 0.5 * M / d, 0.5 * X - 0.5 * M / d
    return -tr <= min(t1, t2) and max(t1, t2) <= tf


def _current(sc):
    pp = sc.plant
    return (pp.V_c * math.cos(pp.theta_c), pp.V_c_east, pp.V_c * math.sin(pp.theta_c))


def feasibility(runs=200):
    from fmu_6dof.model import resolve
    from harness.campaigns.draws import campaign_ranges, draw_run, drawn_scenario, scenario_drawn
    from harness.scenario import load_scenario
    out = {}
    for name, stretches in STRETCHES.items():
        sc0 = load_scenario(name)
        md0 = resolve(sc0.plant)
        entry = {"shipped": {}, "campaigns": {}}
        for label, gdeg in stretches:
            st = steady(md0, math.radians(gdeg), current=_current(sc0))
            st["feasible"] = thrust_feasible(st["X"], st["M"])
            entry["shipped"][label] = st
            sign = 1.0 if gdeg > 0 else -1.0
            lo, hi = 0.0, 0.8                                 # the steepest path angle the shipped vehicle holds
            for _ in range(40):
                g = 0.5 * (lo + hi)
                s = steady(md0, sign * g, current=_current(sc0))
                lo, hi = (g, hi) if thrust_feasible(s["X"], s["M"]) else (lo, g)
            entry["shipped"][label + "_largest_feasible_deg"] = math.degrees(lo)
        for camp in ("realistic", "stress"):
            rows = []
            for i in range(runs):
                d = draw_run(1, i, scenario_drawn(sc0, camp), campaign_ranges(sc0, camp))
                sc = drawn_scenario(sc0, d)
                md = resolve(sc.plant)
                row = {"run": i, "f_z_G": d["f_z_G"], "B_minus_W": d["B_minus_W"]}
                md0b = resolve(sc.replace(plant={"B_minus_W_offset": 0.0}).plant)   # the same draw, B - W = 0
                for label, gdeg in stretches:
                    st = steady(md, math.radians(gdeg), current=_current(sc))
                    s0 = steady(md0b, math.radians(gdeg), current=_current(sc))
                    row[label] = {"M": st["M"], "X": st["X"], "alpha_deg": math.degrees(st["alpha"]),
                                  "feasible": thrust_feasible(st["X"], st["M"]) and st["residual"] < 1e-6,
                                  "M_neutral": s0["M"], "feasible_neutral": thrust_feasible(s0["X"], s0["M"])}
                rows.append(row)
            entry["campaigns"][camp] = rows
        out[name] = entry
    return out


def write_md(res, path):
    L = ["# Tuning the extended law on slope-6dof and sine-6dof, and what the vehicle allows (issue 27)", "",
         "Made by `python docs/law_tuning.py` (numbers in `docs/law_tuning.json`); EQUATIONS 26.8-26.9.", ""]
    if "feasibility" in res:
        L += ["## 1. Steady flight on the paths' steepest stretches: which drawn vehicles the thrusters can hold", "",
              "Steady straight flight at u = 1 m/s through the water on the stretch's ground path angle, with the "
              "drawn plant (z_G, every coefficient, B - W) and current, from the 6-DOF plant's own equations "
              "(`steady`: Newton on u = 1, u_dot = w_dot = q_dot = 0 and the path angle); infeasible: the pitch "
              "moment and surge force it needs are outside what the two thrusters give (each -40..50 N at "
              "+-0.25 m: |M| <= 22.5 N.m only at X = 10 N, 21.2 N.m at the 4.9 N drag of 1 m/s). The angle of "
              "attack is the one at which the hull's lift carries B - W; its Munk moment adds to the weight's.", "",
              "| scenario | draws (seed 1) | runs | infeasible on the climb | on the descent | on either | largest "
              "\\|M\\| needed (N.m) | the same draws with B - W = 0: climb / descent / either |",
              "|---|---|---|---|---|---|---|---|"]
        for name, e in res["feasibility"].items():
            for camp, rows in e["campaigns"].items():
                labels = [k for k in rows[0] if k in ("climb", "descent")]
                bad = {lab: sum(1 for r in rows if not r[lab]["feasible"]) for lab in labels}
                either = sum(1 for r in rows if any(not r[lab]["feasible"] for lab in labels))
                mx = max(abs(r[lab]["M"]) for r in rows for lab in labels)
                b0 = {lab: sum(1 for r in rows if not r[lab]["feasible_neutral"]) for lab in labels}
                e0 = sum(1 for r in rows if any(not r[lab]["feasible_neutral"] for lab in labels))
                L.append(f"| {name} | {camp} | {len(rows)} | {bad['climb']} | {bad['descent']} | {either} | {mx:.1f} "
                         f"| {b0['climb']} / {b0['descent']} / {e0} |")
        L += ["", "The shipped vehicles (nominal plant, the paper's 0.1 m/s current at 45 deg in the north-down plane, "
              "0.2 m/s east):", "", "| scenario | stretch | path angle (deg) | pitch (deg) | M needed (N.m) | X (N) | "
              "feasible | steepest path angle held (deg) |", "|---|---|---|---|---|---|---|---|"]
        for name, e in res["feasibility"].items():
            for label, gdeg in STRETCHES[name]:
                st = e["shipped"][label]
                L.append(f"| {name} | {label} | {gdeg:.2f} | {math.degrees(st['theta']):.2f} | {abs(st['M']):.2f} | "
                         f"{st['X']:.2f} | {st['feasible']} | {e['shipped'][label + '_largest_feasible_deg']:.2f} |")
        L.append("")
    if "search" in res:
        s = res["search"]
        L += ["## 2. The search (tuning set: the shipped starts and realistic draws 0.."
              f"{s['tune_runs'] - 1} of seed 2 on each path, NOT the reported seed-1 campaigns)", "",
              "Score: converged runs (EQUATIONS 10.1), then the mean settle time with 300 s for a run not converged. "
              "Each row is the [controller] table as shipped before round 3 (law_tuning.BASE: H_B_minus_W 100, "
              "H_M_trim 300, H_W_zG 400, k0 4, no hidden_z1_sat, no angle_error_max) with the keys listed changed; "
              "the shipped columns are that row's runs from the scenario's own start.", "",
              "| # | settings | converged | of | mean settle* (s) | slope-6dof shipped: settle (s) / max M_ratio | "
              "sine-6dof shipped | wall (s) |", "|---|---|---|---|---|---|---|---|"]
        for k, row in enumerate(s["rows"]):
            sh = {r["scenario"]: r for r in row["runs"] if r["run"] is None}
            cell = lambda r: (f"{r['settle']:.2f} / {r['mr']:.2f}" if r.get("converged") else   # noqa: E731
                              f"not converged / {_f(r.get('mr'))}")
            L.append(f"| {k} | `{json.dumps(row['settings'], sort_keys=True)}` | {row['converged']} | {row['of']} | "
                     f"{row['mean_settle']:.1f} | {cell(sh['slope-6dof'])} | {cell(sh['sine-6dof'])} | "
                     f"{row['wall_s']:.0f} |")
        L += ["", f"Chosen in round 3: row {s['best']} "
              f"(`{json.dumps(s['rows'][s['best']]['settings'], sort_keys=True)}`); section 3 retunes it.", ""]
    if "margin" in res:
        s = res["margin"]
        c = s["constraint"]
        L += ["## 3. The search with the stability margin in the objective (round 4)", "",
              f"Constraint, on both slope-6dof and sine-6dof: the Jacobi step limit >= {c['jacobi_step_limit_s']:g} s "
              f"(2 x the shipped 0.05 s step) and the phase margin at M >= {c['phase_margin_deg']:g} deg (the truth "
              "loop at its level trim, h = 0.05 s, the loop broken at the pitch moment M; step limits under the "
              "Gauss-Seidel and the Jacobi master: `margin_figures`, the functions `auvbf stability NAME --no-mission` "
              "calls, EQUATIONS 25.3, 25.7, 25.9). Within it, section 2's score on the same tuning set (the shipped "
              "starts and realistic draws 0.."
              f"{s['tune_runs'] - 1} of seed 2 on each path). A candidate that fails the constraint is listed and not "
              "flown ('-'); 'search' marks a row whose settings section 2 flew (the same runs). The margins of "
              "slope-6dof and sine-6dof at the level trim came out equal to the digits shown on every row (the "
              "paths differ only away from the level track), so one set of margin columns is shown; the json "
              "holds both.", "",
              "| # | settings (over law_tuning.BASE) | phase margin at M (deg) | at (rad/s) | min \\|1 + L\\| "
              "| stable command gains | step limit Gauss-Seidel (s) | step limit Jacobi (s) | meets | converged "
              "| of | mean settle* (s) | slope-6dof shipped: settle (s) / max M_ratio | sine-6dof shipped |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for k, row in enumerate(s["rows"]):
            a, b = row["stability"]["slope-6dof"], row["stability"]["sine-6dof"]
            keys = ("phase_margin_deg", "stability_margin", "step_limit_gs_s", "step_limit_jacobi_s")
            same = all(_f(a[q], "{:.4g}") == _f(b[q], "{:.4g}") for q in keys)
            pm = _f(a["phase_margin_deg"], "{:.1f}") + ("" if same else f" (sine {_f(b['phase_margin_deg'], '{:.1f}')})")
            jl = _f(a["step_limit_jacobi_s"], "{:.4g}") + ("" if same else f" (sine {_f(b['step_limit_jacobi_s'], '{:.4g}')})")
            lo, hi = a["gain_interval"]
            gains = f"{'< 0.001' if lo is None else f'{lo:.3f}'} to {'> 1000' if hi is None else f'{hi:.2f}'}"
            if "converged" in row:
                sh = {r["scenario"]: r for r in row["runs"] if r["run"] is None}
                cell = lambda r: (f"{r['settle']:.2f} / {r['mr']:.2f}" if r.get("converged") else  # noqa: E731
                                  f"not converged / {_f(r.get('mr'))}")
                fly = (f"{row['converged']}{' (search)' if row.get('flown_in') else ''} | {row['of']} | "
                       f"{row['mean_settle']:.1f} | {cell(sh['slope-6dof'])} | {cell(sh['sine-6dof'])}")
            else:
                fly = "- | - | - | - | -"
            L.append(f"| {k} | `{json.dumps(row['settings'], sort_keys=True)}` | {pm} "
                     f"| {_f(a['gain_crossover_rad_s'], '{:.3f}')} | {_f(a['stability_margin'], '{:.3f}')} | {gains} "
                     f"| {_f(a['step_limit_gs_s'], '{:.4g}')} | {jl} | {'yes' if row['meets'] else 'no'} | {fly} |")
        if "best" in s:
            L += ["", f"Chosen: row {s['best']} (`{json.dumps(s['rows'][s['best']]['settings'], sort_keys=True)}`), "
                  "what slope-6dof and sine-6dof ship.", ""]
    path.write_text("\n".join(L) + "\n")


def _f(v, fmt="{:.2f}"):
    return "-" if v is None else fmt.format(v)


def tune_run(job):
    """One run of the tuning set: (scenario, draw index or None for the shipped start, settings)."""
    import numpy as np
    from harness.campaigns.draws import campaign_ranges, draw_run, drawn_scenario, scenario_drawn
    from harness.campaigns.sweep import convergence
    from harness.engines.sampled import run_sampled
    from harness.scenario import load_scenario
    name, i, settings = job
    sc = load_scenario(name)
    if i is not None:
        d = draw_run(TUNE_SEED, i, scenario_drawn(sc, "realistic"), campaign_ranges(sc, "realistic"))
        sc = drawn_scenario(sc, d)
    sc = sc.replace(controller={**BASE, **settings})          # the table the search started from, then the row's keys
    row = {"scenario": name, "run": i}
    try:
        r = run_sampled(sc, sc.step_s, "gauss-seidel")
    except (ArithmeticError, ValueError, RuntimeError) as exc:
        row.update(converged=False, settle=None, mr=None, reason=f"{type(exc).__name__}: {exc}")
        return row
    cv = convergence(r.columns, sc.controller.u_d)
    mr = np.asarray(r.columns["M_ratio"])
    row.update(converged=cv["converged"], settle=cv["settle_time_s"], mr=float(mr.max()), status=r.status)
    return row


#: The seed of the tuning set's draws (the reported campaigns use seed 1).
TUNE_SEED = 2
#: The [controller] table the search started from: slope-6dof's and sine-6dof's as shipped before round 3 (the keys
#: the chosen row changed, at their values then; docs/adaptive_truth.py ROUND2).  Every candidate is this plus its keys.
BASE = {"H_B_minus_W": 100.0, "H_M_trim": 300.0, "H_W_zG": 400.0, "k0": 4.0, "hidden_z1_sat": 0.0,
        "angle_error_max": 0.0}


def search(candidates, tune_runs, res, save, pool):
    s = res.setdefault("search", {"tune_runs": tune_runs, "seed": TUNE_SEED, "rows": []})
    done = {json.dumps(r["settings"], sort_keys=True) for r in s["rows"]}
    for label, settings in candidates:
        key = json.dumps(settings, sort_keys=True)
        if key in done:
            continue
        t0 = time.perf_counter()
        jobs = [(n, i, settings) for n in STRETCHES for i in [None] + list(range(tune_runs))]
        runs = pool.map(tune_run, jobs, chunksize=1)
        conv = sum(1 for r in runs if r["converged"])
        mean = sum(r["settle"] if r["converged"] else 300.0 for r in runs) / len(runs)
        s["rows"].append({"label": label, "settings": settings, "converged": conv, "of": len(runs),
                          "mean_settle": mean, "runs": runs, "wall_s": time.perf_counter() - t0})
        s["best"] = max(range(len(s["rows"])), key=lambda k: (s["rows"][k]["converged"], -s["rows"][k]["mean_settle"]))
        save()
        print(f"{label:50s} {conv}/{len(runs)} mean settle* {mean:.1f} s "
              f"[{time.perf_counter() - t0:.0f} s]", flush=True)


#: Every candidate flown, in the order of the search (docs/law_tuning.md section 2): the shipped table, then
#: the adaptation rates and the keys of EQUATIONS 26.8 one at a time, then the gains around the best.
CANDIDATES = [
    ("shipped", {}),
    ("HB25", {"H_B_minus_W": 25.0}),
    ("es.05", {"hidden_e_sat": 0.05}),
    ("q.15", {"q_max": 0.15}),
    ("q.15 es.05", {"hidden_e_sat": 0.05, "q_max": 0.15}),
    ("B pb.95 es.05", {"actuator_budget": True, "hidden_e_sat": 0.05, "pitch_budget": 0.95}),
    ("B pb.95 q.15 es.05", {"actuator_budget": True, "hidden_e_sat": 0.05, "pitch_budget": 0.95, "q_max": 0.15}),
    ("HB400", {"H_B_minus_W": 400.0}),
    ("HT1200", {"H_M_trim": 1200.0}),
    ("HW1600", {"H_W_zG": 1600.0}),
    ("HB400 HT1200", {"H_B_minus_W": 400.0, "H_M_trim": 1200.0}),
    ("HB1600", {"H_B_minus_W": 1600.0}),
    ("HB400 HT1200 hb0.5", {"H_B_minus_W": 400.0, "H_M_trim": 1200.0, "hidden_band": 0.5}),
    ("HB400 HT1200 hb1", {"H_B_minus_W": 400.0, "H_M_trim": 1200.0, "hidden_band": 1.0}),
    ("HB1600 HT1200", {"H_B_minus_W": 1600.0, "H_M_trim": 1200.0}),
    ("HB400 HT1200 k3=1", {"H_B_minus_W": 400.0, "H_M_trim": 1200.0, "k3": 1.0}),
    ("HB400 HT1200 k0=6", {"H_B_minus_W": 400.0, "H_M_trim": 1200.0, "k0": 6.0}),
    ("HB400 HT4800", {"H_B_minus_W": 400.0, "H_M_trim": 4800.0}),
    ("HB400 HT1200 z1s.01", {"H_B_minus_W": 400.0, "H_M_trim": 1200.0, "hidden_z1_sat": 0.01}),
    ("HB400 HT1200 z1s.01 k0=6", {"H_B_minus_W": 400.0, "H_M_trim": 1200.0, "hidden_z1_sat": 0.01, "k0": 6.0}),
    ("z1s.01", {"hidden_z1_sat": 0.01}),
    ("HB400 HT1200 z1s.01 k0=6 ae.6",
     {"H_B_minus_W": 400.0,
      "H_M_trim": 1200.0,
      "angle_error_max": 0.6,
      "hidden_z1_sat": 0.01,
      "k0": 6.0}),
    ("HB1600 HT1200 z1s.01 k0=6", {"H_B_minus_W": 1600.0, "H_M_trim": 1200.0, "hidden_z1_sat": 0.01, "k0": 6.0}),
    ("P k0=8", {"H_B_minus_W": 400.0, "H_M_trim": 1200.0, "angle_error_max": 0.6, "hidden_z1_sat": 0.01, "k0": 8.0}),
    ("P z2s.05",
     {"H_B_minus_W": 400.0,
      "H_M_trim": 1200.0,
      "angle_error_max": 0.6,
      "hidden_z1_sat": 0.01,
      "hidden_z2_sat": 0.05,
      "k0": 6.0}),
    ("P HW1600",
     {"H_B_minus_W": 400.0,
      "H_M_trim": 1200.0,
      "H_W_zG": 1600.0,
      "angle_error_max": 0.6,
      "hidden_z1_sat": 0.01,
      "k0": 6.0}),
    ("P k5=150",
     {"H_B_minus_W": 400.0,
      "H_M_trim": 1200.0,
      "angle_error_max": 0.6,
      "hidden_z1_sat": 0.01,
      "k0": 6.0,
      "k5": 150.0}),
    ("P B pb.95",
     {"H_B_minus_W": 400.0,
      "H_M_trim": 1200.0,
      "actuator_budget": True,
      "angle_error_max": 0.6,
      "hidden_z1_sat": 0.01,
      "k0": 6.0,
      "pitch_budget": 0.95}),
    ("P eps=16",
     {"H_B_minus_W": 400.0,
      "H_M_trim": 1200.0,
      "angle_error_max": 0.6,
      "eps": 16.0,
      "hidden_z1_sat": 0.01,
      "k0": 6.0}),
    ("P k0=10",
     {"H_B_minus_W": 400.0,
      "H_M_trim": 1200.0,
      "angle_error_max": 0.6,
      "hidden_z1_sat": 0.01,
      "k0": 10.0}),
    ("P k0=8 HW1600",
     {"H_B_minus_W": 400.0,
      "H_M_trim": 1200.0,
      "H_W_zG": 1600.0,
      "angle_error_max": 0.6,
      "hidden_z1_sat": 0.01,
      "k0": 8.0}),
    ("P k0=8 HB800",
     {"H_B_minus_W": 800.0,
      "H_M_trim": 1200.0,
      "angle_error_max": 0.6,
      "hidden_z1_sat": 0.01,
      "k0": 8.0}),
    ("P k0=7 HW1600",
     {"H_B_minus_W": 400.0,
      "H_M_trim": 1200.0,
      "H_W_zG": 1600.0,
      "angle_error_max": 0.6,
      "hidden_z1_sat": 0.01,
      "k0": 7.0}),
    ("P k0=8 HT600",
     {"H_B_minus_W": 400.0,
      "H_M_trim": 600.0,
      "angle_error_max": 0.6,
      "hidden_z1_sat": 0.01,
      "k0": 8.0}),
]


#: Round 3's winner (part 2's row 31, what slope-6dof and sine-6dof shipped in round 3), as keys over BASE.
ROUND3 = {"H_B_minus_W": 800.0, "H_M_trim": 1200.0, "angle_error_max": 0.6, "hidden_z1_sat": 0.01, "k0": 8.0}
#: The margin the tuned loop must keep (round 4, issue 27), on both paths: (Jacobi step limit >= this, s; phase
#: margin at M >= this, deg).  0.1 s is twice the shipped 0.05 s step.
MARGIN_CONSTRAINT = {"jacobi_step_limit_s": 0.1, "phase_margin_deg": 20.0}


def _r3(**kw):
    return {**ROUND3, **kw}


#: Part 3's candidates (label, keys over BASE): H_M_trim in {300, 450, 600, 800} (round 3's 1200 beside), then
#: H_B_minus_W, k0, H_W_zG, angle_error_max and hidden_z1_sat moved around round 3's values at those H_M_trim.
MARGIN_CANDIDATES = [
    ("R3 (HT1200)", _r3()),
    ("R3 HT800", _r3(H_M_trim=800.0)),
    ("R3 HT600", _r3(H_M_trim=600.0)),
    ("R3 HT450", _r3(H_M_trim=450.0)),
    ("R3 HT300", _r3(H_M_trim=300.0)),
    ("R3 HT600 HB400", _r3(H_M_trim=600.0, H_B_minus_W=400.0)),
    ("R3 HT600 HB1600", _r3(H_M_trim=600.0, H_B_minus_W=1600.0)),
    ("R3 HT600 k0=6", _r3(H_M_trim=600.0, k0=6.0)),
    ("R3 HT600 k0=10", _r3(H_M_trim=600.0, k0=10.0)),
    ("R3 HT600 HW1600", _r3(H_M_trim=600.0, H_W_zG=1600.0)),
    ("R3 HT600 ae.4", _r3(H_M_trim=600.0, angle_error_max=0.4)),
    ("R3 HT600 z1s.02", _r3(H_M_trim=600.0, hidden_z1_sat=0.02)),
    ("R3 HT450 HB400", _r3(H_M_trim=450.0, H_B_minus_W=400.0)),
    ("R3 HT450 HB1600", _r3(H_M_trim=450.0, H_B_minus_W=1600.0)),
    ("R3 HT450 k0=6", _r3(H_M_trim=450.0, k0=6.0)),
    ("R3 HT450 k0=10", _r3(H_M_trim=450.0, k0=10.0)),
    ("R3 HT450 HW1600", _r3(H_M_trim=450.0, H_W_zG=1600.0)),
    ("R3 HT800 HB400", _r3(H_M_trim=800.0, H_B_minus_W=400.0)),
    ("R3 HT800 k0=6", _r3(H_M_trim=800.0, k0=6.0)),
    ("R3 HT800 HW1600", _r3(H_M_trim=800.0, H_W_zG=1600.0)),
    ("R3 HT300 HB400", _r3(H_M_trim=300.0, H_B_minus_W=400.0)),
    ("R3 HT300 k0=6", _r3(H_M_trim=300.0, k0=6.0)),
    ("R3 HT300 HW1600", _r3(H_M_trim=300.0, H_W_zG=1600.0)),
    # around the best of the rows above (HT600 k0=6): one key at a time, then H_M_trim between 600 and 800
    ("R3 HT600 k0=5", _r3(H_M_trim=600.0, k0=5.0)),
    ("R3 HT600 k0=4", _r3(H_M_trim=600.0, k0=4.0)),
    ("R3 HT600 k0=7", _r3(H_M_trim=600.0, k0=7.0)),
    ("R3 HT600 k0=6 HB600", _r3(H_M_trim=600.0, k0=6.0, H_B_minus_W=600.0)),
    ("R3 HT600 k0=6 HB1200", _r3(H_M_trim=600.0, k0=6.0, H_B_minus_W=1200.0)),
    ("R3 HT600 k0=6 HW800", _r3(H_M_trim=600.0, k0=6.0, H_W_zG=800.0)),
    ("R3 HT600 k0=6 HW200", _r3(H_M_trim=600.0, k0=6.0, H_W_zG=200.0)),
    ("R3 HT600 k0=6 ae.4", _r3(H_M_trim=600.0, k0=6.0, angle_error_max=0.4)),
    ("R3 HT600 k0=6 ae.8", _r3(H_M_trim=600.0, k0=6.0, angle_error_max=0.8)),
    ("R3 HT600 k0=6 z1s.005", _r3(H_M_trim=600.0, k0=6.0, hidden_z1_sat=0.005)),
    ("R3 HT600 k0=6 z1s.02", _r3(H_M_trim=600.0, k0=6.0, hidden_z1_sat=0.02)),
    ("R3 HT650 k0=6", _r3(H_M_trim=650.0, k0=6.0)),
    ("R3 HT700 k0=6", _r3(H_M_trim=700.0, k0=6.0)),
    ("R3 HT700 k0=5", _r3(H_M_trim=700.0, k0=5.0)),
    ("R3 HT700 k0=4", _r3(H_M_trim=700.0, k0=4.0)),
    # around the best of the rows above (HT600 k0=6 z1s.005)
    ("R3 HT600 k0=6 z1s.0025", _r3(H_M_trim=600.0, k0=6.0, hidden_z1_sat=0.0025)),
    ("R3 HT600 k0=7 z1s.005", _r3(H_M_trim=600.0, k0=7.0, hidden_z1_sat=0.005)),
    ("R3 HT600 k0=5 z1s.005", _r3(H_M_trim=600.0, k0=5.0, hidden_z1_sat=0.005)),
    ("R3 HT600 k0=6 z1s.005 HB1200", _r3(H_M_trim=600.0, k0=6.0, hidden_z1_sat=0.005, H_B_minus_W=1200.0)),
    ("R3 HT450 k0=6 z1s.005", _r3(H_M_trim=450.0, k0=6.0, hidden_z1_sat=0.005)),
]


def margin_figures(name, settings):
    """The truth loop's margins for scenario ``name`` with the [controller] table BASE + ``settings``: at the level
    trim (h = the scenario's step, Gauss-Seidel) the loop broken at M (phase margin, its crossover, min |1 + L|, the
    stable command gains), and the step limits under the Gauss-Seidel and the Jacobi master (the calls of
    ``auvbf stability NAME --no-mission``: harness.stability.truth_report.run_truth_stability)."""
    from harness.scenario import load_scenario
    return scenario_margins(load_scenario(name).replace(controller={**BASE, **settings}))


def scenario_margins(sc, step_limits=True):
    """:func:`margin_figures` of a scenario as given (``step_limits`` False: the level trim's margins only)."""
    from harness.stability.truth import jacobi_guess, loop_linearize, loop_system, loop_trim
    from harness.stability.truth_modes import channel_margins, loop_step_limit
    t0 = time.perf_counter()
    lp = loop_system(sc)
    tr = loop_trim(lp)
    lin = loop_linearize(lp, tr["x"])
    m = channel_margins(lin)["M"]
    out = {"stable": bool(lin.stable), "rho_decaying": float(lin.rho_decaying),
           "phase_margin_deg": m["phase_margin_deg"], "gain_crossover_rad_s": m["gain_crossover_rad_s"],
           "stability_margin": m["stability_margin"], "gain_interval": m["gain_interval"]}
    if not step_limits:
        return out
    sg = loop_step_limit(sc, 0.0, tr["x"], sc.step_s)
    lj = loop_system(sc, master="jacobi")
    trj = loop_trim(lj, guess=jacobi_guess(lj, lp, tr["x"]))
    sj = loop_step_limit(sc, 0.0, trj["x"], sc.step_s, master="jacobi")
    out.update(step_limit_gs_s=sg["limit_s"], step_limit_gs_status=sg["status"], step_limit_jacobi_s=sj["limit_s"],
               step_limit_jacobi_status=sj["status"], wall_s=time.perf_counter() - t0)
    return out


def meets_margin(stab):
    """True when every path's figures meet :data:`MARGIN_CONSTRAINT` (a missing figure fails)."""
    c = MARGIN_CONSTRAINT
    return all(f.get("stable") and f.get("step_limit_jacobi_s") is not None and f.get("phase_margin_deg") is not None
               and f["step_limit_jacobi_s"] >= c["jacobi_step_limit_s"] and f["phase_margin_deg"] >= c["phase_margin_deg"]
               for f in stab.values())


def margin_search(candidates, tune_runs, res, save, pool, fly=True):
    """Part 3: the margins of every candidate, then the tuning runs of those that meet the constraint (a row of
    part 2 with the same settings is reused: the same runs)."""
    s = res.setdefault("margin", {"tune_runs": tune_runs, "seed": TUNE_SEED, "constraint": MARGIN_CONSTRAINT,
                                  "rows": []})
    rows = {json.dumps(r["settings"], sort_keys=True): r for r in s["rows"]}
    for label, settings in candidates:
        key = json.dumps(settings, sort_keys=True)
        if key not in rows:
            row = {"label": label, "settings": settings,
                   "stability": {n: margin_figures(n, settings) for n in STRETCHES}}
            row["meets"] = meets_margin(row["stability"])
            s["rows"].append(row)
            rows[key] = row
            save()
            f = row["stability"]["slope-6dof"]
            print(f"{label:24s} PM {_f(f['phase_margin_deg'])} deg, |1+L| {_f(f['stability_margin'])}, "
                  f"Jacobi {_f(f['step_limit_jacobi_s'])} s, GS {_f(f['step_limit_gs_s'])} s: "
                  f"{'meets' if row['meets'] else 'fails'} [{f['wall_s']:.0f} s]", flush=True)
    if not fly:
        return
    flown = {json.dumps(r["settings"], sort_keys=True): r for r in res.get("search", {}).get("rows", [])}
    # every candidate that meets the constraint is flown (H_M_trim alone first, round 3's other keys kept)
    alone = [(lab, st) for lab, st in candidates if set(st) == set(ROUND3)
             and all(st[k] == ROUND3[k] for k in ROUND3 if k != "H_M_trim")]
    for label, settings in alone + [c for c in candidates if c not in alone]:
        key = json.dumps(settings, sort_keys=True)
        row = rows[key]
        if not row["meets"] or "converged" in row:
            continue
        _fly(row, key, flown, tune_runs, pool)
        ok = [k for k, r in enumerate(s["rows"]) if r["meets"] and "converged" in r]
        s["best"] = max(ok, key=lambda k: (s["rows"][k]["converged"], -s["rows"][k]["mean_settle"]))
        save()
        print(f"{label:24s} {row['converged']}/{row['of']} mean settle* {row['mean_settle']:.1f} s", flush=True)


def _fly(row, key, flown, tune_runs, pool):
    """Part 2's tuning runs and score for a part-3 row (those part 2 flew with the same settings reused)."""
    if key in flown:                                          # part 2 flew these settings: the same 22 runs
        old = flown[key]
        row.update(converged=old["converged"], of=old["of"], mean_settle=old["mean_settle"], runs=old["runs"],
                   wall_s=old["wall_s"], flown_in="search")
        return
    t0 = time.perf_counter()
    jobs = [(n, i, row["settings"]) for n in STRETCHES for i in [None] + list(range(tune_runs))]
    runs = pool.map(tune_run, jobs, chunksize=1)
    row.update(converged=sum(1 for r in runs if r["converged"]), of=len(runs), runs=runs,
               mean_settle=sum(r["settle"] if r["converged"] else 300.0 for r in runs) / len(runs),
               wall_s=time.perf_counter() - t0)


def main(argv=None):
    from multiprocessing import Pool
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=str(ROOT / "docs"))
    ap.add_argument("--parts", default="feasibility,search")
    ap.add_argument("--tune-runs", type=int, default=10)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--candidates", default=None, help="a JSON file of [label, settings] pairs (default CANDIDATES)")
    ap.add_argument("--redo", action="store_true")
    ap.add_argument("--no-fly", action="store_true", help="part margin: the linear analysis only, no tuning runs")
    args = ap.parse_args(argv)
    out = pathlib.Path(args.out)
    jf = out / "law_tuning.json"
    res = json.loads(jf.read_text()) if jf.exists() and not args.redo else {}

    def save():
        jf.write_text(json.dumps(res, indent=1, sort_keys=True))
        write_md(res, out / "law_tuning.md")

    parts = args.parts.split(",")
    if "feasibility" in parts and "feasibility" not in res:
        res["feasibility"] = feasibility()
        save()
        print("feasibility done", flush=True)
    if "search" in parts:
        cands = CANDIDATES if args.candidates is None else json.loads(pathlib.Path(args.candidates).read_text())
        with Pool(args.workers) as pool:
            search(cands, args.tune_runs, res, save, pool)
    if "margin" in parts:
        cands = MARGIN_CANDIDATES if args.candidates is None else json.loads(pathlib.Path(args.candidates).read_text())
        with Pool(args.workers) as pool:
            margin_search(cands, args.tune_runs, res, save, pool, fly=not args.no_fly)
    save()
    print(f"wrote {out / 'law_tuning.md'} and law_tuning.json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
