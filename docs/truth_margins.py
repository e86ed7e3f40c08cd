#!/usr/bin/env python3
"""Which of the extended law's settings cost slope-6dof's pitch-moment margin (EQUATIONS 25.9, 26.8).

    python docs/truth_margins.py        # writes docs/truth_margins.md (a few minutes)

Each row is slope-6dof as shipped with one setting changed: each key round 4 retuned put back to its round-3
value, then each round-3 setting put back to its round-2 value, round 3's table whole and round 2's whole
(docs/law_tuning.py ROUND3, BASE). Figures: the truth loop at its level trim (harness.stability.truth: loop_system,
loop_trim, loop_linearize; adaptation frozen but the hidden-term estimates, EQUATIONS 25.9), the loop broken at the
pitch moment M (harness.stability.truth_modes.channel_margins: phase margin, min |1 + L|, the gains of the command
that stay stable) and the step limits under the Gauss-Seidel and the Jacobi master (loop_step_limit): the calls
of ``auvbf stability slope-6dof --no-mission`` (docs/law_tuning.py scenario_margins).
"""
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "docs"))

from harness.scenario import load_scenario  # noqa: E402
from law_tuning import BASE, ROUND3, scenario_margins  # noqa: E402


def _g(v):
    return f"{v:g}"


def _s(v):
    return "none found" if v is None else f"{v:.4g}"


def variants(sc):
    """(label, [controller] keys) of every row, from the shipped table and law_tuning's ROUND3 and BASE."""
    cp = sc.controller
    r3 = {**BASE, **ROUND3}
    rows = [("as shipped (round 4)", {})]
    moved = [k for k in r3 if getattr(cp, k) != r3[k]]
    rows += [(f"{k} {_g(getattr(cp, k))} -> {_g(r3[k])} (round 3)", {k: r3[k]}) for k in moved]
    rows += [(f"{k} {_g(getattr(cp, k))} -> {_g(BASE[k])} (round 2)", {k: BASE[k]}) for k in BASE
             if getattr(cp, k) != BASE[k] and k not in moved]
    rows += [("round 3's table (shipped in round 3)", r3), ("round 2's table (all back)", dict(BASE))]
    return rows


def main():
    base = load_scenario("slope-6dof")
    L = ["# slope-6dof: the pitch-moment margin against the law's settings (EQUATIONS 25.9, 26.8)", "",
         "Made by `python docs/truth_margins.py`: the truth loop at its level trim, h = 0.05 s, Gauss-Seidel, the loop "
         "broken at M; the step limits under the Gauss-Seidel and the Jacobi master (the calls of `auvbf stability "
         "slope-6dof --no-mission`). Round 4's constraint (docs/law_tuning.md section 3): Jacobi step limit >= 0.1 s, "
         "phase margin >= 20 deg.", "",
         "| variant | phase margin (deg) | at (rad/s) | min \\|1 + L\\| | stable command gains | step limit Gauss-Seidel (s) "
         "| step limit Jacobi (s) |", "|---|---|---|---|---|---|---|"]
    for label, keys in variants(base):
        sc = base.replace(controller=keys) if keys else base
        m = scenario_margins(sc)
        lo, hi = m["gain_interval"]
        row = (f"| {label} | {m['phase_margin_deg']:.1f} | {m['gain_crossover_rad_s']:.3f} | {m['stability_margin']:.3f} "
               f"| {'< 0.001' if lo is None else f'{lo:.3f}'} to {'> 1000' if hi is None else f'{hi:.2f}'} "
               f"| {_s(m['step_limit_gs_s'])} | {_s(m['step_limit_jacobi_s'])} |")
        print(row, flush=True)
        L.append(row)
    (ROOT / "docs" / "truth_margins.md").write_text("\n".join(L) + "\n")
    print("wrote docs/truth_margins.md")


if __name__ == "__main__":
    main()
