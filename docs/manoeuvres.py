"""The remus100 preset's manoeuvres beside the cited figures: writes docs/manoeuvres.md and docs/manoeuvres.png.

    python docs/manoeuvres.py            (about 10 s)

docs/EQUATIONS.md 17.12; the manoeuvres are fmu_6dof.manoeuvres (the plant's own equations, 20 Hz, depth
held by a stern-plane PD, started in the Newton trim at 1500 rpm).  Each figure is printed beside its
source; where no published figure was found the row says so.
"""
import math
import pathlib
import sys

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from fmu_6dof import manoeuvres as m  # noqa: E402


def main():
    rows = []
    circ = {d: m.turning_circle(d) for d in (15.0, -15.0, 10.0, 5.0)}
    old = {d: m.turning_circle(d, t_end=80.0, Y_vv_scale=0.1, N_rr_scale=0.1) for d in (15.0, 5.0)}
    zz = m.zigzag(10.0, 10.0, t_end=60.0)
    top = m.top_speed()
    cruise = m.top_speed(n=25.0)
    L = 1.6
    lines = ["# remus100 manoeuvres (the 6-DOF truth plant, docs/EQUATIONS.md 17.12)", "",
             "Written by `python docs/manoeuvres.py`: the plant's own equations (fmu_6dof.manoeuvres), 20 Hz, the",
             "depth held by a plain stern-plane PD, started in the Newton trim at 1500 rpm (1.50 m/s), no current.", "",
             "## Turning circles (rudder held, 1500 rpm)", "",
             "| rudder | side | diameter 2U/r (m) | track extent (m) | diameter / length (1.6 m) | speed (m/s) | "
             "drift (deg) | heel (deg) | depth range (m) |", "|---|---|---|---|---|---|---|---|---|"]
    for d, c in circ.items():
        lines.append(f"| {abs(d):.0f} deg | {c['direction']} | {c['diameter_m']:.2f} | {c['track_diameter_m']:.2f} | "
                     f"{c['diameter_m'] / L:.1f} | {c['u']:.3f} | {c['drift_deg']:.2f} | {c['heel_deg']:.2f} | "
                     f"{c['z_range_m']:.3f} |")
    lines += ["", "The lateral drag before issue 25 (Y_vv, N_rr at the vertical plane's -131 kg/m, -9.40 kg.m^2:",
              "`Y_vv_scale = N_rr_scale = 0.1` on the new preset):", "",
              "| rudder | diameter 2U/r (m) | speed (m/s) | drift (deg) | heel (deg) | spin (\\|r\\| > 1 rad/s) |",
              "|---|---|---|---|---|---|"]
    for d, c in old.items():
        lines.append(f"| {d:.0f} deg | {c['diameter_m']:.2f} | {c['u']:.3f} | {c['drift_deg']:.1f} | "
                     f"{c['heel_deg']:.1f} | {c['spin']} |")
    ov = zz["overshoots_deg"]
    revs = zz["reversals_s"]
    half = (revs[-1] - revs[0]) / (len(revs) - 1)
    lines += ["", "## 10/10 zig-zag (1500 rpm)", "",
              f"Overshoots (deg): first {ov[0]:.2f}, second {ov[1]:.2f}; all {len(ov)}: "
              f"{min(ov):.2f} to {max(ov):.2f}. Time between reversals {half:.2f} s.", "",
              "## Speed", "",
              "| propeller | steady speed (m/s) | source |", "|---|---|---|",
              f"| 1500 rpm | {cruise['u']:.3f} | Prestero 2001: cruise about 1.5 m/s at 1500 rpm |",
              f"| {top['rpm']:.0f} rpm (n_max) | {top['u']:.3f} | rated top speed 2.5 m/s, about 5 kt (WHOI "
              "Oceanus, 'Robo-Sailors': 'speeds up to 2.5 meters per second'; Fossen's remus100.py: 2.5 m/s) |",
              "",
              "## Beside the sources", "",
              "* **Top speed**: 2.5 m/s rated; the plant reaches it at n_max = 2500 rpm (the curve through",
              "  Prestero's cruise point, EQUATIONS 19.1: speed proportional to rate). Before issue 25, 1525 rpm",
              "  capped it at 1.53 m/s.",
              "* **Turning circle**: no measured REMUS 100 turning circle or zig-zag was found in the stored public",
              "  sources searched for issue 25 (REMUS 100 turning circle, turning diameter, field trials, Hydroid",
              "  and WHOI pages; Prestero's 2001 thesis and Fodrea's 2002 NPS thesis turned up as title pages only).",
              "  The figures here are those of Prestero's tabulated coefficients with his lateral cross-flow drag",
              "  (Y_vv = -1310 kg/m, N_rr = -94 kg.m^2, as in Hall and Anstee's coefficient file): "
              f"{circ[15.0]['diameter_m']:.1f} m",
              f"  at 15 deg ({circ[15.0]['diameter_m'] / L:.1f} lengths), {circ[5.0]['diameter_m']:.1f} m at 5 deg. "
              "Fossen's",
              "  PythonVehicleSimulator remus100 (a spheroid hull of its own, not Prestero's table) turns on 37-42 m",
              "  (/work/shared/notes/TRUTH-MODEL.md, measured there, not by a command of this repository).",
              "  With the vertical plane's values the hull spins on under 2 m whatever the rudder (table above).",
              "* **Zig-zag**: the overshoots stay below the 10 deg check angle (the rudder stops each swing).", ""]
    (HERE / "manoeuvres.md").write_text("\n".join(lines))
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:          # the figure needs matplotlib (pip install .[tools])
        print("matplotlib missing: no figure")
        return
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.5))
    for d, c in circ.items():
        xs, ys = c["path"]
        a1.plot(ys, xs, label=f"{d:+.0f} deg")
    for d, c in old.items():
        xs, ys = c["path"]
        a1.plot(ys, xs, ls=":", label=f"{d:+.0f} deg, old lateral drag")
    a1.set_aspect("equal")
    a1.set_xlabel("east y (m)")
    a1.set_ylabel("north x (m)")
    a1.set_title("turning circles, 1500 rpm")
    a1.legend(fontsize=7)
    a2.plot(zz["time"], zz["dpsi_deg"], label="heading change (deg)")
    a2.plot(zz["time"], zz["delta_r_deg"], label="rudder (deg)")
    a2.axhline(10, color="k", lw=0.5)
    a2.axhline(-10, color="k", lw=0.5)
    a2.set_xlabel("time (s)")
    a2.set_title("10/10 zig-zag")
    a2.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(HERE / "manoeuvres.png", dpi=110)
    print("wrote docs/manoeuvres.md, docs/manoeuvres.png")


if __name__ == "__main__":
    main()
