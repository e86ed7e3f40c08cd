"""Measurements of docs/EQUATIONS.md section 25 (issue 28): writes docs/truth_stability.md and .json.

    python docs/truth_stability.py [--fmu-dir dist]

1. predicted against simulated decay rate and frequency (harness.stability.truth.decay_check) on
   slope-6dof and sine-6dof (level track) and bottom-measured-6dof;
2. the monolithic reference (harness.engines.monolithic.simulate_system) against the co-simulation's
   plain-Python twin (harness.engines.sampled.run_sampled, bit for bit the FMUs) on slope-6dof at
   h, h/2, h/4: max |z| and |y| difference over 10 s, and the order;
3. FMU-route against equation-route one-step Jacobians (harness.stability.fmu_route.fmu_jacobians).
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

from harness.engines.monolithic import simulate_system  # noqa: E402
from harness.engines.sampled import run_sampled  # noqa: E402
from harness.scenario import load_scenario  # noqa: E402
from harness.stability.fmu_route import fmu_jacobians  # noqa: E402
from harness.stability.truth import check_modes, decay_check, loop_linearize, loop_system, loop_trim  # noqa: E402


def decay_table(name):
    sc = load_scenario(name)
    lp = loop_system(sc)
    tr = loop_trim(lp)
    lin = loop_linearize(lp, tr["x"])
    la = loop_system(sc, adapt=True)
    return [decay_check(lin, m, adapt_loop=la) for m in check_modes(lin)]


def order_table(name="slope-6dof", h0=0.05, t_end=10.0):
    sc = load_scenario(name)
    rows = []
    for k in range(3):
        h = h0 / 2 ** k
        t0 = time.perf_counter()
        m = simulate_system(sc, h, t_end)
        c = run_sampled(sc, h, t_end=t_end)
        step = 2 ** k                      # compare on the coarse grid
        ez = float(np.max(np.abs(m.columns["plant.z"][::step] - c.columns["z"][::step])))
        ey = float(np.max(np.abs(m.columns["plant.y"][::step] - c.columns["y"][::step])))
        rows.append({"h_s": h, "max_abs_dz_m": ez, "max_abs_dy_m": ey, "wall_s": time.perf_counter() - t0})
    for a, b in zip(rows, rows[1:]):
        b["order_z"] = math.log2(a["max_abs_dz_m"] / b["max_abs_dz_m"])
        b["order_y"] = math.log2(a["max_abs_dy_m"] / b["max_abs_dy_m"])
    return rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--fmu-dir", default="dist")
    a = ap.parse_args()
    t0 = time.perf_counter()
    out = {"decay": {n: decay_table(n) for n in ("slope-6dof", "sine-6dof", "bottom-measured-6dof")},
           "order": order_table(),
           "fmu_route": {n: {r: {k: v for k, v in rec.items() if k.endswith("rel_diff") or k in ("inputs", "outputs")}
                             for r, rec in fmu_jacobians(load_scenario(n), a.fmu_dir).items()}
                         for n in ("slope-6dof", "bottom-measured-6dof")}}
    out["wall_s"] = time.perf_counter() - t0
    (ROOT / "docs" / "truth_stability.json").write_text(json.dumps(out, indent=1))
    L = ["# Stability of the truth loop: measurements (docs/EQUATIONS.md 25)", "",
         "Written by `python docs/truth_stability.py` "
         f"({out['wall_s']:.0f} s here). Adaptation frozen at the initial estimates unless 'adapting'.", "",
         "## Predicted against simulated (level track, perturbation 1e-3 along the mode)", "",
         "| scenario | mode | signal | predicted decay (1/s) | simulated (1/s) | rel err | predicted freq (rad/s) | "
         "simulated (rad/s) | rel err | adapting decay (1/s) | adapting freq (rad/s) |", "|" + "---|" * 11]
    f = lambda v, p=4: "n/a" if v is None else f"{v:.{p}g}"  # noqa: E731
    for n, rows in out["decay"].items():
        for r in rows:
            L.append(f"| {n} | {r['mode']} | {r['signal']} | {f(r['predicted_sigma_1_s'])} | {f(r['simulated_sigma_1_s'])} "
                     f"| {f(r['sigma_rel_err'], 2)} | {f(r['predicted_omega_rad_s'])} | {f(r['simulated_omega_rad_s'])} "
                     f"| {f(r['omega_rel_err'], 2)} | {f(r.get('adapting_sigma_1_s'))} | {f(r.get('adapting_omega_rad_s'))} |")
    L += ["", "## Monolithic against co-simulation (slope-6dof, 10 s, Gauss-Seidel)", "",
          "| h (s) | max abs dz (m) | order | max abs dy (m) | order |", "|---|---|---|---|---|"]
    for r in out["order"]:
        L.append(f"| {r['h_s']:g} | {r['max_abs_dz_m']:.3e} | {f(r.get('order_z'), 3)} | {r['max_abs_dy_m']:.3e} | "
                 f"{f(r.get('order_y'), 3)} |")
    L += ["", "## FMU route against equation route (row-normalised max difference)", "",
          "| scenario | FMU | dy/du after one step | dy/du feedthrough | dy/dx0 after one step |", "|---|---|---|---|---|"]
    for n, roles in out["fmu_route"].items():
        for r, rec in roles.items():
            L.append(f"| {n} | {r} | {f(rec.get('dy_du_step_rel_diff'), 3)} | {f(rec.get('dy_du_feedthrough_rel_diff'), 3)} "
                     f"| {f(rec.get('dy_dx0_rel_diff'), 3)} |")
    (ROOT / "docs" / "truth_stability.md").write_text("\n".join(L) + "\n")
    print("\n".join(L))


if __name__ == "__main__":
    main()
