#!/usr/bin/env python3
"""Which of the extended law's round-3 settings (EQUATIONS 26.8) costs slope-6dof's pitch-moment margin (25.9).

    python docs/truth_margins.py        # writes docs/truth_margins.md (about a minute)

Each row is slope-6dof as shipped with one round-3 setting put back to its round-2 value (or all of them): the
truth loop at its level trim (harness.stability.truth: loop_system, loop_trim, loop_linearize; adaptation frozen
but the hidden-term estimates, EQUATIONS 25.9) and the loop broken at the pitch moment M
(harness.stability.truth_modes.channel_margins): phase margin, min |1 + L|, the gains of the command that stay stable.
"""
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from harness.scenario import load_scenario  # noqa: E402
from harness.stability.truth import loop_linearize, loop_system, loop_trim  # noqa: E402
from harness.stability.truth_modes import channel_margins  # noqa: E402

#: (label, the [controller] keys put back to their round-2 values)
VARIANTS = (("as shipped (round 3)", {}), ("k0 8 -> 4", {"k0": 4.0}), ("H_B_minus_W 800 -> 100", {"H_B_minus_W": 100.0}),
            ("H_M_trim 1200 -> 300", {"H_M_trim": 300.0}), ("angle_error_max 0.6 -> 0", {"angle_error_max": 0.0}),
            ("hidden_z1_sat 0.01 -> 0", {"hidden_z1_sat": 0.0}),
            ("all five back (round 2)", {"k0": 4.0, "H_B_minus_W": 100.0, "H_M_trim": 300.0, "angle_error_max": 0.0,
                                         "hidden_z1_sat": 0.0}))


def main():
    base = load_scenario("slope-6dof")
    L = ["# slope-6dof: the pitch-moment margin against the law's round-3 settings (EQUATIONS 25.9, 26.8)", "",
         "Made by `python docs/truth_margins.py`: the truth loop at its level trim, h = 0.05 s, Gauss-Seidel, the loop "
         "broken at M.", "",
         "| variant | phase margin (deg) | at (rad/s) | min \\|1 + L\\| | stable command gains |", "|---|---|---|---|---|"]
    for label, keys in VARIANTS:
        sc = base.replace(controller=keys) if keys else base
        lp = loop_system(sc)
        lin = loop_linearize(lp, loop_trim(lp)["x"])
        m = channel_margins(lin)["M"]
        lo, hi = m["gain_interval"]
        row = (f"| {label} | {m['phase_margin_deg']:.1f} | {m['gain_crossover_rad_s']:.3f} | {m['stability_margin']:.3f} "
               f"| {'< 0.001' if lo is None else f'{lo:.3f}'} to {'> 1000' if hi is None else f'{hi:.2f}'} |")
        print(row, flush=True)
        L.append(row)
    (ROOT / "docs" / "truth_margins.md").write_text("\n".join(L) + "\n")
    print("wrote docs/truth_margins.md")


if __name__ == "__main__":
    main()
