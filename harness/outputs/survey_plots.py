"""Figures of a survey run (docs/EQUATIONS.md 22.5): the map over the seabed's relief, altitude and cross-track
error along the survey, and a map animation.

* :func:`plot_survey_map` -- ``survey_map.png``: the seabed grid as shaded relief (matplotlib's LightSource
  hillshade over the depth colours, a colour bar in m), the planned survey lines, run-in and turns, and the
  track flown; north up: east on the horizontal axis, north on the vertical, equal aspect.
* :func:`plot_survey_profile` -- ``survey_profile.png``: true altitude (and the target) and the cross-track
  error from each planned line, against the along-track distance flown (the heading autopilot's x_along, or
  the arc length of the plant's x, y), each survey line shaded and numbered.
* :func:`animate_survey` -- a GIF of the map view: the vehicle's marker moving along the track over the relief.

The functions take arrays (``grid = (north, east, depth)``: ascending node coordinates in m and the 2-D depth
array ``depth[i, j]`` at north[i], east[j], positive down); :func:`load_grid` reads a grid file through
``auvcore.grid.read_grid`` (imported only when called).
"""
import math
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib import cm, colors, patheffects  # noqa: E402
from matplotlib.colors import LightSource  # noqa: E402

from harness.outputs.plots import DPI, _closes_on_error, _save  # noqa: E402
from harness.outputs.survey_metrics import line_samples, plant_column  # noqa: E402

__all__ = ["plot_survey_map", "plot_survey_profile", "animate_survey", "load_grid", "along_flown", "bottom_grid",
           "survey_figures",
           "SURVEY_FIGURES", "GRID_SUFFIXES"]

SURVEY_FIGURES = ("survey_map.png", "survey_profile.png")
#: Bottom files that are grids (auvcore.grid): ESRI ASCII and XYZ text.
GRID_SUFFIXES = (".asc", ".xyz")
_DEPTH_CMAP = "viridis_r"     # shallow yellow, deep blue


def load_grid(filename):
    """``(north, east, depth)`` numpy arrays of a grid file read by ``auvcore.grid.read_grid`` (imported here)."""
    from auvcore.grid import read_grid
    g = read_grid(str(filename))
    return np.asarray(g.north, float), np.asarray(g.east, float), np.asarray(g.rows, float)


def along_flown(columns):
    """Along-track distance flown (m): the heading autopilot's ``x_along`` column when the run has it, else the
    arc length of the plant's x, y from 0 (EQUATIONS 22.3)."""
    for k in ("x_along", "heading.x_along"):
        if k in columns:
            return np.asarray(columns[k], float)
    x, y = plant_column(columns, "x"), plant_column(columns, "y")
    return np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])


def _relief(ax, grid, fig):
    """Hillshaded depth colours on ``ax`` (east horizontal, north vertical) and a colour bar in m."""
    north, east, depth = (np.asarray(a, float) for a in grid)
    if depth.shape != (len(north), len(east)):
        raise ValueError(f"grid depth has shape {depth.shape}, not (len(north), len(east)) = "
                         f"{(len(north), len(east))}")
    norm = colors.Normalize(vmin=float(np.nanmin(depth)), vmax=float(np.nanmax(depth)))
    cmap = plt.get_cmap(_DEPTH_CMAP)
    dx = (east[-1] - east[0]) / max(1, len(east) - 1)
    dy = (north[-1] - north[0]) / max(1, len(north) - 1)
    extent = (east[0] - dx / 2, east[-1] + dx / 2, north[0] - dy / 2, north[-1] + dy / 2)
    # depth colours, then the hillshade of the elevation -depth (light from the north-west) in grey over them, so
    # that the colours still read on the colour bar; row 0 is the southernmost (origin="lower")
    ax.imshow(depth, origin="lower", extent=extent, cmap=cmap, norm=norm, interpolation="bilinear", zorder=0)
    shade = LightSource(azdeg=315.0, altdeg=45.0).hillshade(-depth, vert_exag=1.0, dx=dx, dy=dy)
    ax.imshow(shade, origin="lower", extent=extent, cmap="gray", vmin=0.0, vmax=1.0, alpha=0.35,
              interpolation="bilinear", zorder=1)
    sm = cm.ScalarMappable(norm=norm, cmap=cmap)
    cb = fig.colorbar(sm, ax=ax, shrink=0.85, pad=0.02)
    cb.set_label("depth (m, positive down)")
    cb.ax.invert_yaxis()                  # shallow at the top


def _draw_plan(ax, survey):
    pts = np.asarray(survey.points, float)
    ax.plot(pts[:, 1], pts[:, 0], color="w", lw=1.2, ls="--", label="planned run-in and turns", zorder=3,
            path_effects=[patheffects.withStroke(linewidth=2.4, foreground="0.2")])
    for k, ln in enumerate(survey.survey_lines()):
        ax.plot([ln.start[1], ln.end[1]], [ln.start[0], ln.end[0]], color="k", lw=2.2, zorder=4,
                label="planned survey lines" if k == 0 else None)
        ax.annotate(f"{ln.number}", (ln.start[1], ln.start[0]), textcoords="offset points", xytext=(4, -10),
                    fontsize=8, color="k", weight="bold", zorder=6,
                    bbox=dict(boxstyle="round,pad=0.15", fc="w", ec="none", alpha=0.8))
    ax.plot(pts[0, 1], pts[0, 0], "o", color="w", mec="k", ms=6, zorder=6, label="start")


def _map_axes(ax, bounds=None):
    """Labels, equal aspect; ``bounds`` (east_min, east_max, north_min, north_max) fixes the limits."""
    if bounds is not None:
        ax.set_xlim(bounds[0], bounds[1])
        ax.set_ylim(bounds[2], bounds[3])
    ax.set_aspect("equal", adjustable="box" if bounds is not None else "datalim")
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    ax.grid(alpha=0.3)


def _bounds(grid, survey, track, pad=10.0):
    """(east_min, east_max, north_min, north_max) holding the grid, the planned points and the track."""
    n, e = [], []
    if grid is not None:
        n += [float(np.min(grid[0])), float(np.max(grid[0]))]
        e += [float(np.min(grid[1])), float(np.max(grid[1]))]
    if survey is not None:
        pts = np.asarray(survey.points, float)
        n += [pts[:, 0].min() - pad, pts[:, 0].max() + pad]
        e += [pts[:, 1].min() - pad, pts[:, 1].max() + pad]
    if track is not None:
        x, y = (np.asarray(a, float) for a in track)
        n += [np.nanmin(x) - pad, np.nanmax(x) + pad]
        e += [np.nanmin(y) - pad, np.nanmax(y) + pad]
    return (min(e), max(e), min(n), max(n)) if n else None


def _map_figsize(bounds, map_height=6.0, max_width=11.0, extra_width=1.9, extra_height=1.7):
    """(width, height) in inches of a map figure whose axes hold ``bounds`` at equal aspect with no blank margin:
    the map ``map_height`` tall (less when it would be wider than ``max_width``), plus room for the colour bar
    and labels (``extra_width``) and for the title and the legend under the map (``extra_height``)."""
    if bounds is None:
        return 8.0, 7.0
    w_m, h_m = max(bounds[1] - bounds[0], 1e-9), max(bounds[3] - bounds[2], 1e-9)
    h = map_height
    w = h * w_m / h_m
    if w > max_width:
        w, h = max_width, max_width * h_m / w_m
    w = max(w, 3.0)                    # a narrow map still leaves the legend its width
    return w + extra_width, h + extra_height


def _map_legend(fig, ax):
    """The legend under the map, outside it: it hides no line, label or track (issue 29 item 11)."""
    handles, labels = ax.get_legend_handles_labels()
    return fig.legend(handles, labels, loc="outside lower center", ncol=len(labels) if len(labels) <= 4 else math.ceil(len(labels) / 2), fontsize=8,
                      frameon=False)


@_closes_on_error
def plot_survey_map(out_path, survey=None, track=None, grid=None, title=""):
    """Write the survey map (PNG) to ``out_path``; return its path.

    ``survey``: a :class:`harness.survey.Survey` (planned lines, run-in and turns); ``track``: (x, y) arrays of
    the plant (north, east in m); ``grid``: (north, east, depth) or None (no relief).  The figure's size follows
    the map's aspect (no blank margin), the legend sits under the map.
    """
    bounds = _bounds(grid, survey, track)
    fig, ax = plt.subplots(figsize=_map_figsize(bounds), layout="constrained")
    if grid is not None:
        _relief(ax, grid, fig)
    if survey is not None:
        _draw_plan(ax, survey)
    if track is not None:
        x, y = (np.asarray(a, float) for a in track)
        ax.plot(y, x, color="C3", lw=1.2, label="track flown", zorder=5)
    _map_axes(ax, bounds)
    _map_legend(fig, ax)
    ax.set_title((title + " -- " if title else "") + "survey map" + (" over the shaded seabed" if grid is not None
                                                                      else ""), fontsize=11)
    return _save(fig, out_path)


@_closes_on_error
def plot_survey_profile(out_path, columns, survey, target_altitude=None, title=""):
    """Write altitude and cross-track error against the along-track distance flown (PNG); return its path."""
    s = along_flown(columns)
    x, y = plant_column(columns, "x"), plant_column(columns, "y")
    cross = np.full(len(x), np.nan)
    spans = []
    for ln, idx, a, c in line_samples(survey, x, y):
        if len(idx):
            cross[idx] = c
            spans.append((ln.number, s[idx[0]], s[idx[-1]]))
    alt = columns.get("plant.altitude_true", columns.get("altitude_true"))
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(10.0, 6.0), sharex=True)
    for ax in (a1, a2):
        for k, (num, s0, s1) in enumerate(spans):
            ax.axvspan(s0, s1, color="C2", alpha=0.12, lw=0, label="survey line" if k == 0 and ax is a1 else None)
        ax.grid(alpha=0.3)
    for num, s0, s1 in spans:
        a1.text(0.5 * (s0 + s1), 1.01, f"line {num}", transform=a1.get_xaxis_transform(), ha="center",
                va="bottom", fontsize=8)
    if alt is not None and np.isfinite(np.asarray(alt, float)).any():
        a1.plot(s, np.asarray(alt, float), color="C0", lw=1.0, label="true altitude")
    else:
        a1.text(0.5, 0.5, "no bottom: no altitude", transform=a1.transAxes, ha="center")
    if target_altitude is not None:
        a1.axhline(target_altitude, color="C3", ls="--", lw=1.0, label=f"target {target_altitude:g} m")
    a1.set_ylabel("altitude (m)")
    a1.legend(loc="lower right", fontsize=8)
    a2.plot(s, cross, color="C1", lw=1.0, label="cross-track error from the planned line (plant x, y)")
    if "y_track" in columns:
        a2.plot(s, np.asarray(columns["y_track"], float), color="0.4", lw=0.6, ls=":",
                label="autopilot y_track (active segment, turns included)")
    a2.axhline(0.0, color="k", lw=0.6)
    a2.set_ylabel("cross-track error (m, > 0 right)")
    a2.set_xlabel("along-track distance flown (m)")
    fin = cross[np.isfinite(cross)]
    if len(fin):
        lim = max(0.5, 1.2 * float(np.max(np.abs(fin))))
        a2.set_ylim(-lim, lim)
    a2.legend(loc="lower right", fontsize=8)
    fig.suptitle((title + " -- " if title else "") + "along the survey", fontsize=11)
    fig.tight_layout()
    return _save(fig, out_path)


def animate_survey(out_path, columns, survey=None, grid=None, title="", fps=10, frame_dt=4.0, dpi=80):
    """Write a GIF of the map view (the vehicle's marker moving along the track over the relief); return its path."""
    from matplotlib.animation import FuncAnimation, PillowWriter
    t = np.asarray(columns["time"], float)
    x, y = plant_column(columns, "x"), plant_column(columns, "y")
    psi = plant_column(columns, "psi") if ("psi" in columns or "plant.psi" in columns) else None
    step = max(1, int(round(frame_dt / (t[1] - t[0])))) if len(t) > 1 else 1
    idx = np.arange(0, len(t), step)
    bounds = _bounds(grid, survey, (x, y))
    fig, ax = plt.subplots(figsize=_map_figsize(bounds, map_height=5.0, max_width=9.0), dpi=dpi, layout="constrained")
    try:
        if grid is not None:
            _relief(ax, grid, fig)
        if survey is not None:
            _draw_plan(ax, survey)
        track, = ax.plot([], [], color="C3", lw=1.2, label="track flown", zorder=5)
        marker, = ax.plot([], [], marker=(3, 0, 0), color="C1", mec="k", ms=12, ls="none", label="vehicle",
                          zorder=7)
        label = ax.text(0.01, 0.01, "", transform=ax.transAxes, fontsize=8,
                        bbox=dict(fc="w", ec="none", alpha=0.8))
        _map_axes(ax, bounds)
        _map_legend(fig, ax)
        ax.set_title((title + ": " if title else "") + "survey, map view", fontsize=9)

        def frame(k):
            j = idx[k]
            track.set_data(y[: j + 1], x[: j + 1])
            marker.set_data([y[j]], [x[j]])
            if psi is not None:      # the triangle's apex along the heading (marker angle counter-clockwise from up)
                marker.set_marker((3, 0, -math.degrees(psi[j])))
            label.set_text(f"t = {t[j]:6.1f} s   north {x[j]:7.1f} m   east {y[j]:7.1f} m")
            return track, marker, label

        out = pathlib.Path(out_path)
        tmp = out.with_name("." + out.name + ".tmp.gif")
        try:
            FuncAnimation(fig, frame, frames=len(idx), blit=False).save(str(tmp), writer=PillowWriter(fps=fps))
            tmp.replace(out)
        finally:
            if tmp.exists():
                tmp.unlink()
    finally:
        plt.close(fig)
    return out


def bottom_grid(bottom):
    """``(north, east, depth)`` of the plant's ``bottom`` parameter when it names a grid file (GRID_SUFFIXES), else
    None (a profile or a built-in bottom has no map relief)."""
    if not isinstance(bottom, str) or pathlib.Path(bottom).suffix.lower() not in GRID_SUFFIXES:
        return None
    return load_grid(bottom)


def survey_figures(columns, survey, out_dir, title="", target_altitude=None, bottom=None):
    """Write :data:`SURVEY_FIGURES` of a survey run into ``out_dir`` (the relief when ``bottom`` names a grid file);
    return their paths."""
    out = pathlib.Path(out_dir)
    x, y = plant_column(columns, "x"), plant_column(columns, "y")
    return [plot_survey_map(out / SURVEY_FIGURES[0], survey, (x, y), bottom_grid(bottom), title),
            plot_survey_profile(out / SURVEY_FIGURES[1], columns, survey, target_altitude, title)]
