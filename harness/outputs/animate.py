"""Animation of a run: the vehicle's outline over the bottom profile and the path (GIF).

    auvbf animate DIR [--out FILE.gif] [--fps N] [--frame-dt S]

reads ``DIR/results.csv`` and ``DIR/summary.json`` (written by ``auvbf
simulate``) and writes ``DIR/animation.gif``.  A survey run (summary key
``survey_waypoints``) is drawn as a map view instead: the vehicle's marker moving
along the track over the seabed's relief (harness/outputs/survey_plots.py).  The outline is a torpedo of the
scaled REMUS length (1.33 m x 1.738 = 2.31 m) and diameter (0.19 m x 1.738 =
0.33 m), drawn at the vehicle's position and pitch (nose-down positive, z down).
The bottom is drawn at the path plus the altitude (the profile itself for a
profile path; 8 m below the path for the paper's paths, which give no altitude), and the outline is drawn
``DRAW_SCALE`` times its true size so that it shows at the scale of the mission.
"""
import json
import math
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.animation import FuncAnimation, PillowWriter  # noqa: E402

from auvcore.paths import make_path  # noqa: E402
from harness.outputs.results import read_csv, results_path  # noqa: E402

__all__ = ["animate_run", "vehicle_outline", "add_cli", "LENGTH_M", "DIAMETER_M", "DRAW_SCALE"]

LENGTH_M = 1.33 * 1.7379
DIAMETER_M = 0.19 * 1.7379
DRAW_ALTITUDE_M = 8.0
#: The outline is drawn this many times its true size, so that it shows on a 200 m wide plot.
DRAW_SCALE = 4.0


def vehicle_outline(x, z, theta, length=LENGTH_M, diameter=DIAMETER_M, n=24):
    """Closed outline (xs, zs) of a torpedo at (x, z) pitched by theta (nose-down positive)."""
    half = length / 2.0
    r = diameter / 2.0
    pts = []
    for k in range(n + 1):                       # upper side, tail to nose (elliptic nose and tail)
        a = -half + length * k / n
        frac = abs(a) / half
        pts.append((a, -r * math.sqrt(max(0.0, 1.0 - frac ** 6))))
    for k in range(n, -1, -1):                   # lower side back to the tail
        a = -half + length * k / n
        frac = abs(a) / half
        pts.append((a, r * math.sqrt(max(0.0, 1.0 - frac ** 6))))
    c, s = math.cos(theta), math.sin(theta)
    xs = [x + a * c - b * s for a, b in pts]     # body x along (cos, sin), body z along (-sin, cos)
    zs = [z + a * s + b * c for a, b in pts]
    return np.array(xs), np.array(zs)


#: Frames of a survey's map animation at most when no frame step is given: a 1900 s survey at 2 s a frame
#: would be 950 frames of the relief (over 10 minutes to render here); 240 frames are a 24 s GIF at 10 fps.
SURVEY_FRAMES = 240


def animate_run(run_dir, out=None, fps=10, frame_dt=None, dpi=80):
    """Write the GIF of the run in ``run_dir``; return its path.

    ``frame_dt``: simulated seconds per frame; default 2 s, and for a survey at least its duration over
    :data:`SURVEY_FRAMES`.
    """
    run_dir = pathlib.Path(run_dir)
    cols = read_csv(results_path(run_dir))          # results.csv, or results.csv.gz ([output] format)
    summary = json.loads((run_dir / "summary.json").read_text())
    if summary.get("survey_waypoints"):        # a survey: the map view over the relief (EQUATIONS 22.5)
        from harness.outputs.survey_plots import animate_survey, bottom_grid
        from harness.survey import read_survey
        out = pathlib.Path(out) if out else run_dir / "animation.gif"
        if frame_dt is None:
            t = cols["time"]
            frame_dt = max(2.0, (float(t[-1]) - float(t[0])) / SURVEY_FRAMES) if len(t) > 1 else 2.0
        return animate_survey(out, cols, read_survey(summary["survey_waypoints"]),
                              bottom_grid(summary.get("bottom_file")), summary.get("scenario", ""), fps,
                              frame_dt, dpi)
    frame_dt = 2.0 if frame_dt is None else frame_dt
    spec = summary.get("path_spec") or {"path": summary.get("scenario", "slope")}
    if spec.get("path") == "measured":                # the path the run built (its recorded x_p, z_p)
        from harness.outputs.plots import RecordedPath
        path = RecordedPath(cols)
    else:
        path = make_path(spec.get("path", "slope"), spec.get("altitude_d", spec.get("altitude", 0.0)),
                         spec.get("path_smoothing", 2.0), spec.get("sine_end", 300.0), spec.get("path_columns", ""),
                         spec.get("path_positive", "auto"))
    altitude = spec.get("altitude_d", spec.get("altitude", 0.0)) or DRAW_ALTITUDE_M
    s = np.linspace(-10.0, path.length + 10.0, 1200)
    pxz = np.array([path.point(v) for v in s])
    t = cols["time"]
    step = max(1, int(round(frame_dt / (t[1] - t[0])))) if len(t) > 1 else 1
    idx = np.arange(0, len(t), step)
    fig, ax = plt.subplots(figsize=(10.0, 3.4), dpi=dpi)
    ax.fill_between(pxz[:, 0], pxz[:, 1] + altitude, pxz[:, 1].max() + altitude + 5.0, color="0.8",
                    label=f"bottom (path + {altitude:g} m)")
    ax.plot(pxz[:, 0], pxz[:, 1], color="0.3", lw=1.0, ls="--", label="desired path")
    track, = ax.plot([], [], color="C0", lw=1.2, label="track")
    body, = ax.fill([], [], color="C1", ec="k", lw=0.6, label=f"vehicle (outline x{DRAW_SCALE:g})")
    label = ax.text(0.01, 0.03, "", transform=ax.transAxes, fontsize=8)
    ax.set_xlim(min(cols["x"].min(), pxz[:, 0].min()) - 5, max(cols["x"].max(), pxz[:, 0].max()) + 5)
    ax.set_ylim(pxz[:, 1].max() + altitude + 5.0, min(cols["z"].min(), pxz[:, 1].min()) - 5.0)
    ax.set_aspect("equal", adjustable="box")   # true geometry: no vertical exaggeration
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z, depth (m)")
    ax.set_title(f"{summary.get('scenario', '')}: {summary.get('engine', '')} run", fontsize=9)
    ax.legend(loc="upper right", fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()

    def frame(k):
        j = idx[k]
        track.set_data(cols["x"][: j + 1], cols["z"][: j + 1])
        xs, zs = vehicle_outline(cols["x"][j], cols["z"][j], cols["theta"][j], LENGTH_M * DRAW_SCALE,
                                 DIAMETER_M * DRAW_SCALE)
        body.set_xy(np.column_stack([xs, zs]))
        label.set_text(f"t = {t[j]:6.1f} s   z_F = {cols['z_F'][j]:+.3f} m   u = {cols['u'][j]:.2f} m/s")
        return track, body, label

    out = pathlib.Path(out) if out else run_dir / "animation.gif"
    tmp = out.with_name("." + out.name + ".tmp.gif")
    try:
        FuncAnimation(fig, frame, frames=len(idx), blit=False).save(str(tmp), writer=PillowWriter(fps=fps))
        tmp.replace(out)
    finally:
        plt.close(fig)
        if tmp.exists():
            tmp.unlink()
    return out


def add_cli(subparsers):
    p = subparsers.add_parser("animate", help="GIF of a run: the vehicle over the bottom and the path")
    p.add_argument("run_dir", help="folder written by 'auvbf simulate'")
    p.add_argument("--out", default=None, help="GIF file (default: RUN_DIR/animation.gif)")
    p.add_argument("--fps", type=int, default=10)
    p.add_argument("--frame-dt", type=float, default=None,
                   help="simulated seconds per frame (default 2; a survey: at least its duration / 240)")

    def run(args):
        out = animate_run(args.run_dir, args.out, args.fps, args.frame_dt)
        print(f"wrote {out}")
        return 0
    p.set_defaults(func=run)
