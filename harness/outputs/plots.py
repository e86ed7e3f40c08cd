"""Figures of a run: the paper's Figures 3-8 and the diagnostics behind them.

Every function takes results as a ``columns`` dict of equal-length 1-D arrays
keyed by the names of :data:`harness.engines.sampled.RESULT_COLUMNS` (the monolithic
engine's columns work too) and writes PNG files with matplotlib's Agg backend;
nothing is shown on screen and every figure is closed before returning.

* :func:`plot_run` -- one run: ``track.png`` (paper Figs 3 and 6),
  ``velocities.png`` (Figs 4 and 7), ``controls.png`` (Figs 5 and 8),
  ``errors.png``, ``estimates.png`` and the 2x2 ``overview.png``.
* :func:`plot_comparison` -- several runs overlaid (step-size studies,
  controller comparisons).
* :func:`plot_convergence` -- max |z_F| difference against the step, log-log.

Conventions: z is depth (positive down), so every x-z plot has its z axis
inverted; angles are in rad.  A signal whose peak is more than
:data:`SYMLOG_RATIO` times its settled level (the slope scenario's start-up
spike in X and M) is drawn on a symmetric-log axis, linear below a threshold
stated in the axis label, so that both the spike and the settled behaviour stay
readable.
"""
import functools
import math
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (after the backend is chosen)
import numpy as np  # noqa: E402

from fmu_controller.params import THETA_NAMES  # noqa: E402

__all__ = ["plot_run", "plot_comparison", "plot_convergence", "plot_measured", "RecordedPath", "RUN_FIGURES", "DPI",
           "TUBE_M", "SYMLOG_RATIO"]

#: File names written by :func:`plot_run`, in order.
RUN_FIGURES = ("track.png", "velocities.png", "controls.png", "errors.png", "estimates.png",
               "overview.png")
#: Resolution of every PNG (dots per inch).
DPI = 120
#: Half-width of the shaded tolerance tube around zero position error (m).
TUBE_M = 0.1
#: Peak-to-settled ratio above which X and M are drawn on a symlog axis.
SYMLOG_RATIO = 100.0
#: Desired surge speed drawn as the dashed reference (m/s), paper section 4.
U_D = 1.0

_RUN_COLOR = "C0"
_REF_COLOR = "C3"
_PATH_COLOR = "0.25"

# Units of the 13 adapted parameters (THETA_NAMES order; Table 2).
_THETA_UNITS = dict(zip(THETA_NAMES, ("kg", "kg.m2", "kg", "kg", "kg", "kg", "kg", "kg.m", "kg.m",
                                      "kg.m2", "kg/m", "kg/m", "kg.m")))


# ----------------------------------------------------------------------------- helpers

def _col(columns, name):
    """Column ``name`` as a float array; a clear KeyError when it is missing."""
    try:
        return np.asarray(columns[name], dtype=float)
    except KeyError:
        raise KeyError(f"results have no column {name!r} (have: {sorted(columns)})") from None


def _divergence_time(columns):
    """Time of the first non-finite plant state or control, or None if the run stays finite."""
    t = _col(columns, "time")
    bad = np.zeros(t.shape, dtype=bool)
    for name in ("x", "z", "u", "w", "q", "X", "M"):
        if name in columns:
            bad |= ~np.isfinite(_col(columns, name))
    if not bad.any():
        return None
    return float(t[int(np.argmax(bad))])


def _fit_without(artists, axes):
    """Fit the limits of ``axes`` to their data without ``artists``, then freeze them."""
    for a in artists:
        a.set_visible(False)
    for ax in axes:
        ax.relim(visible_only=True)
        ax.autoscale_view()
        ax.set_autoscale_on(False)
    for a in artists:
        a.set_visible(True)


def _closes_on_error(func):
    """Close the figures ``func`` opened if it raises (no figure is ever left open)."""
    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        before = set(plt.get_fignums())
        try:
            return func(*args, **kwargs)
        except BaseException:
            for num in set(plt.get_fignums()) - before:
                plt.close(num)
            raise
    return wrapper


def _save(fig, out_path):
    """Write ``fig`` to ``out_path`` as PNG, close it and return the path."""
    out_path = pathlib.Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    try:
        fig.savefig(out_path, dpi=DPI, format="png")
    finally:
        plt.close(fig)
    return out_path


def _suptitle(fig, title, what):
    """Figure title: ``what`` alone or ``title -- what``."""
    fig.suptitle(f"{title} -- {what}" if title else what, fontsize=12)


def _path_xz(path, n=1500):
    """Points of ``path`` from s = 0 to its length, as two arrays (x, z)."""
    length = float(path.length)
    ss = np.linspace(0.0, length, n) if length > 0 else np.zeros(1)
    pts = np.array([path.frame(float(s))[:2] for s in ss], dtype=float)
    return pts[:, 0], pts[:, 1]


def _settled_level(y):
    """95th percentile of |y| over the last quarter of the run (the settled level)."""
    a = np.abs(y[np.isfinite(y)])
    if a.size == 0:
        return 0.0
    return float(np.percentile(a[-max(1, a.size // 4):], 95))


def _symlog_threshold(*series):
    """Linear threshold for a symlog axis, or None when a linear axis reads well.

    A symlog axis is chosen when the peak |y| exceeds :data:`SYMLOG_RATIO` times
    the settled level; the threshold is the power of ten at or above the
    settled level (at least peak / 1e5, so a signal settling to 0 still works).
    """
    peak = max((float(np.nanmax(np.abs(y))) for y in series if np.isfinite(y).any()), default=0.0)
    settled = max((_settled_level(y) for y in series), default=0.0)
    if not peak > 0.0 or peak <= SYMLOG_RATIO * settled:
        return None
    lin = max(settled, peak * 1e-3)   # at most ~3 decades of logarithmic range
    return 10.0 ** math.ceil(math.log10(lin))


def _fmt_num(v):
    """Short text for a power of ten (0.01, 1, 100, 1e+04)."""
    return f"{v:g}"


def _signal_axis(ax, ys, name, unit, what=""):
    """Set a symlog scale on ``ax`` when :func:`_symlog_threshold` asks; label it."""
    lin = _symlog_threshold(*ys)
    if lin is None:
        ax.set_ylabel(f"{what}{name} ({unit})")
    else:
        ax.set_yscale("symlog", linthresh=lin, linscale=1.0)
        ax.set_ylabel(f"{what}{name} ({unit})\nsymlog, linear |{name}| < {_fmt_num(lin)}")
    return lin


def _draw_track(ax, columns, path, reference=None, label="vehicle", ref_label="reference",
                legend=True, fontsize=None):
    """Path, printed polyline, vehicle track (and a reference track) in the x-z plane."""
    px, pz = _path_xz(path)
    ax.plot(px, pz, color=_PATH_COLOR, lw=1.6, label=f"desired path ({getattr(path, 'name', 'path')})")
    pts = getattr(path, "points", None)
    if pts:
        ax.plot([p[0] for p in pts], [p[1] for p in pts], color="C2", ls="--", lw=1.0,
                label="printed polyline")
    x, z = _col(columns, "x"), _col(columns, "z")
    ax.plot(x, z, color=_RUN_COLOR, lw=1.8, label=label)
    if reference is not None:
        # Drawn thin and dashed on top, so that agreement shows as red dashes on blue.
        ax.plot(_col(reference, "x"), _col(reference, "z"), color=_REF_COLOR, ls="--", lw=1.0,
                label=ref_label)
    ax.plot(x[:1], z[:1], "o", color=_RUN_COLOR, ms=6, label="start")
    ax.plot(x[-1:], z[-1:], "s", color=_RUN_COLOR, ms=5, mfc="none", label="end")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z, depth (m)")
    if not ax.yaxis_inverted():
        ax.invert_yaxis()
    ax.grid(True, alpha=0.4)
    if legend:
        ax.legend(loc="best", fontsize=fontsize or "small", framealpha=0.85)


def _time_axis(ax, last):
    ax.grid(True, alpha=0.4)
    if last:
        ax.set_xlabel("time t (s)")


# ----------------------------------------------------------------------------- figures

def _fig_track(columns, path, out, title, reference):
    fig, ax = plt.subplots(figsize=(9.0, 4.8), layout="constrained")
    _draw_track(ax, columns, path, reference)
    _suptitle(fig, title, "path and vehicle track (x-z plane, depth down)")
    return _save(fig, out)


def _fig_velocities(columns, out, title, u_d):
    t = _col(columns, "time")
    fig, axs = plt.subplots(3, 1, figsize=(8.0, 7.0), sharex=True, layout="constrained")
    axs[0].plot(t, _col(columns, "u"), color=_RUN_COLOR, label="u")
    axs[0].axhline(u_d, color="k", ls="--", lw=1.0, label=f"u_d = {u_d:g} m/s")
    axs[0].set_ylabel("surge u (m/s)")
    axs[1].plot(t, _col(columns, "w"), color="C1", label="w")
    axs[1].set_ylabel("heave w (m/s)")
    q = _col(columns, "q")
    axs[2].plot(t, q, color="C2", label="q")
    _signal_axis(axs[2], [q], "q", "rad/s", "pitch rate ")
    for i, ax in enumerate(axs):
        ax.axhline(0.0, color="0.6", lw=0.6)
        _time_axis(ax, i == 2)
        ax.legend(loc="best", fontsize="small")
    _suptitle(fig, title, "velocities")
    return _save(fig, out)


def _fig_controls(columns, out, title):
    t = _col(columns, "time")
    fig, axs = plt.subplots(2, 1, figsize=(8.0, 6.0), sharex=True, layout="constrained")
    for ax, name, unit, color, what in ((axs[0], "X", "N", "C0", "surge force X"),
                                        (axs[1], "M", "N.m", "C3", "pitch torque M")):
        y = _col(columns, name)
        ax.plot(t, y, color=color, lw=1.0, label=what)
        ax.axhline(0.0, color="0.6", lw=0.6)
        _signal_axis(ax, [y], name, unit)
        _time_axis(ax, ax is axs[1])
        ax.legend(loc="best", fontsize="small")
    _suptitle(fig, title, "control force and torque")
    return _save(fig, out)


def _fig_errors(columns, out, title):
    t = _col(columns, "time")
    fig, axs = plt.subplots(3, 1, figsize=(8.0, 8.0), sharex=True, layout="constrained")
    ax = axs[0]
    xf, zf = _col(columns, "x_F"), _col(columns, "z_F")
    ax.axhspan(-TUBE_M, TUBE_M, color="C2", alpha=0.18, lw=0, label=f"|error| < {TUBE_M:g} m")
    ax.plot(t, xf, color="C0", lw=1.0, label="x_F (along path)")
    ax.plot(t, zf, color="C1", lw=1.0, label="z_F (across path)")
    peak = float(np.nanmax(np.abs(np.concatenate([xf, zf]))))
    if peak > 10.0 * TUBE_M:
        # Large start-up offset: symlog, linear inside the tube, so the tube stays visible.
        ax.set_yscale("symlog", linthresh=TUBE_M, linscale=1.0)
        ax.set_ylabel(f"position error (m)\nsymlog, linear |e| < {TUBE_M:g}")
    else:
        ax.set_ylabel("position error (m)")
    ax.legend(loc="best", fontsize="small")
    _time_axis(ax, False)

    ax = axs[1]
    ax.plot(t, _col(columns, "theta_err"), color="C4", lw=1.0, label="chi - delta")
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_ylabel("angle error\nchi - delta (rad)")
    ax.legend(loc="best", fontsize="small")
    _time_axis(ax, False)

    ax = axs[2]
    v = _col(columns, "V")
    vp = np.where(v > 0, v, np.nan)
    ax.semilogy(t, vp, color="C5", lw=1.0, label="V (controller)")
    if "V3" in columns:
        v3 = _col(columns, "V3")
        ax.semilogy(t, np.where(v3 > 0, v3, np.nan), color="C7", lw=1.0, ls="--",
                    label="V3 (true parameters)")
    ax.set_ylabel("Lyapunov function V\n(log scale)")
    ax.legend(loc="best", fontsize="small")
    _time_axis(ax, True)
    ax.grid(True, which="major", alpha=0.4)
    _suptitle(fig, title, "tracking errors in the Serret-Frenet frame")
    return _save(fig, out)


def _fig_estimates(columns, out, title, true_theta):
    t = _col(columns, "time")
    ncol = 4
    nrow = int(math.ceil(len(THETA_NAMES) / ncol))
    fig, axs = plt.subplots(nrow, ncol, figsize=(12.0, 2.3 * nrow + 0.6), sharex=True,
                            layout="constrained")
    flat = axs.ravel()
    for i, name in enumerate(THETA_NAMES):
        ax = flat[i]
        y = _col(columns, name + "_hat")
        ax.plot(t, y, color=_RUN_COLOR, lw=1.0, label="estimate")
        if true_theta is not None:
            ax.axhline(float(true_theta[i]), color="k", ls="--", lw=0.9, label="plant value")
        ax.set_title(f"{name}_hat ({_THETA_UNITS.get(name, '-')})", fontsize=10)
        ax.tick_params(labelsize=8)
        ax.grid(True, alpha=0.4)
        ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 4), useOffset=False)
        if i >= len(THETA_NAMES) - ncol:
            ax.set_xlabel("t (s)", fontsize=9)
            ax.xaxis.set_tick_params(labelbottom=True)
    for ax in flat[len(THETA_NAMES):]:
        ax.set_visible(False)
    if true_theta is not None:
        flat[0].legend(loc="best", fontsize="x-small")
    _suptitle(fig, title, "parameter estimates")
    return _save(fig, out)


def _fig_overview(columns, path, out, title, reference, u_d):
    t = _col(columns, "time")
    fig, axs = plt.subplots(2, 2, figsize=(11.0, 7.5), layout="constrained")
    _draw_track(axs[0, 0], columns, path, reference, fontsize="x-small")
    axs[0, 0].set_title("track", fontsize=10)

    ax = axs[0, 1]
    zf = _col(columns, "z_F")
    ax.axhspan(-TUBE_M, TUBE_M, color="C2", alpha=0.18, lw=0, label=f"±{TUBE_M:g} m")
    ax.plot(t, zf, color="C1", lw=1.0, label="z_F")
    if float(np.nanmax(np.abs(zf))) > 10.0 * TUBE_M:
        ax.set_yscale("symlog", linthresh=TUBE_M, linscale=1.0)
        ax.set_ylabel(f"z_F (m), symlog, linear |z_F| < {TUBE_M:g}")
    else:
        ax.set_ylabel("z_F (m)")
    ax.set_title("cross-track error z_F", fontsize=10)
    ax.legend(loc="best", fontsize="x-small")
    _time_axis(ax, True)

    ax = axs[1, 0]
    ax.plot(t, _col(columns, "u"), color=_RUN_COLOR, lw=1.0, label="u")
    ax.axhline(u_d, color="k", ls="--", lw=1.0, label=f"u_d = {u_d:g} m/s")
    ax.set_ylabel("surge u (m/s)")
    ax.set_title("surge speed", fontsize=10)
    ax.legend(loc="best", fontsize="x-small")
    _time_axis(ax, True)

    ax = axs[1, 1]
    m = _col(columns, "M")
    ax.plot(t, m, color="C3", lw=1.0, label="M")
    ax.axhline(0.0, color="0.6", lw=0.6)
    _signal_axis(ax, [m], "M", "N.m")
    ax.set_title("pitch torque", fontsize=10)
    ax.legend(loc="best", fontsize="x-small")
    _time_axis(ax, True)
    _suptitle(fig, title, "overview")
    return _save(fig, out)


# ----------------------------------------------------------------------------- public API

@_closes_on_error
def plot_run(columns, path, out_dir, title="", reference=None, *, true_theta=None, u_d=U_D, figures=RUN_FIGURES):
    """Write the figures of one run as PNG files in ``out_dir``.

    Parameters
    ----------
    columns : dict of str to numpy.ndarray
        Results of one run keyed by :data:`harness.engines.sampled.RESULT_COLUMNS`
        (``time``, ``x``, ``z``, ``u``, ``w``, ``q``, ``X``, ``M``, ``x_F``,
        ``z_F``, ``theta_err``, ``V`` and the 13 ``<name>_hat`` are used; ``V3``
        is drawn too when present).
    path : auvcore.paths.Path
        The desired path; its ``.points`` (SmoothedPolyline) are drawn dashed.
    out_dir : str or pathlib.Path
        Folder for the PNG files; created if missing.
    title : str, optional
        Prefix of every figure title (e.g. the scenario name).
    reference : dict of str to numpy.ndarray, optional
        Another run (e.g. the monolithic reference) whose track is overlaid
        on ``track.png`` and ``overview.png``.
    true_theta : sequence of float, optional
        Plant values of the 13 adapted parameters (THETA_NAMES order, e.g.
        :func:`harness.engines.monolithic.true_theta`), drawn dashed on ``estimates.png``.
    u_d : float, optional
        Desired surge speed (m/s) drawn dashed on the u panels.
    figures : sequence of str, optional
        Which of :data:`RUN_FIGURES` to draw (default all); e.g. without
        ``errors.png`` and ``estimates.png`` for the baseline controller, which
        has no angle error, Lyapunov value or estimates.

    Returns
    -------
    list of pathlib.Path
        The files written, in the order of :data:`RUN_FIGURES`: ``track.png``,
        ``velocities.png``, ``controls.png``, ``errors.png``, ``estimates.png``,
        ``overview.png`` (those asked for).
    """
    unknown = sorted(set(figures) - set(RUN_FIGURES))
    if unknown:
        raise ValueError(f"unknown figure(s) {unknown}; known: {', '.join(RUN_FIGURES)}")
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    t_div = _divergence_time(columns)
    if t_div is not None:
        title = f"{title} (diverged at t = {t_div:.4g} s)".strip()
    f = dict(zip(("track", "velocities", "controls", "errors", "estimates", "overview"),
                 (out_dir / n for n in RUN_FIGURES)))
    draw = {
        "track": lambda: _fig_track(columns, path, f["track"], title, reference),
        "velocities": lambda: _fig_velocities(columns, f["velocities"], title, u_d),
        "controls": lambda: _fig_controls(columns, f["controls"], title),
        "errors": lambda: _fig_errors(columns, f["errors"], title),
        "estimates": lambda: _fig_estimates(columns, f["estimates"], title, true_theta),
        "overview": lambda: _fig_overview(columns, path, f["overview"], title, reference, u_d),
    }
    wanted = set(figures)
    return [draw[key]() for key, name in zip(draw, RUN_FIGURES) if name in wanted]


@_closes_on_error
def plot_comparison(runs, path, out_path, title=""):
    """Overlay the tracks, z_F(t) and M(t) of several runs in one PNG.

    Parameters
    ----------
    runs : dict of str to dict of str to numpy.ndarray
        Label (legend text, e.g. ``"h = 0.01 s"``) to the run's ``columns``;
        each needs ``time``, ``x``, ``z``, ``z_F`` and ``M``.  When a run has ``X_applied`` and
        ``M_applied`` that differ from its commands (actuator limits on), the applied force and
        torque are drawn solid, the commands dashed, and a surge force panel is added.
    path : auvcore.paths.Path
        The desired path drawn under the tracks.
    out_path : str or pathlib.Path
        PNG file to write; its folder is created if missing.
    title : str, optional
        Figure title.

    Returns
    -------
    pathlib.Path
        ``out_path``.
    """
    if not runs:
        raise ValueError("plot_comparison needs at least one run")
    # with actuator limits on (what the plant applied differs from the command), the applied force and
    # torque are drawn solid and the commands dashed; the surge force gets its own panel then
    def _clipped(c):      # the plant applies over a step the command held from its start: one row later
        for a, n in (("M_applied", "M"), ("X_applied", "X")):
            ap, cm = _col(c, a)[1:], _col(c, n)[:-1]
            ok = np.isfinite(ap) & np.isfinite(cm)
            if np.any(ap[ok] != cm[ok]):
                return True
        return False
    limited = any("M_applied" in c and "X_applied" in c and len(_col(c, "M")) > 1 and _clipped(c)
                  for c in runs.values())
    fig = plt.figure(figsize=(10.0, 11.5 if limited else 9.0), layout="constrained")
    gs = fig.add_gridspec(4 if limited else 3, 1, height_ratios=(1.2, 1.0, 1.0, 1.0) if limited else (1.2, 1.0, 1.0))
    ax_tr = fig.add_subplot(gs[0])
    ax_z = fig.add_subplot(gs[1])
    ax_m = fig.add_subplot(gs[2], sharex=ax_z)
    ax_x = fig.add_subplot(gs[3], sharex=ax_z) if limited else None
    xs = []
    px, pz = _path_xz(path)
    ax_tr.plot(px, pz, color=_PATH_COLOR, lw=2.4, alpha=0.5,
               label=f"desired path ({getattr(path, 'name', 'path')})")
    styles = ("-", "--", "-.", ":")
    ax_z.axhspan(-TUBE_M, TUBE_M, color="C2", alpha=0.15, lw=0, label=f"±{TUBE_M:g} m")
    zmax = 0.0
    ms = []
    off_scale = []
    t_div = {label: _divergence_time(cols) for label, cols in runs.items()}
    all_diverged = all(v is not None for v in t_div.values())
    for i, (label, cols) in enumerate(runs.items()):
        td = t_div[label]
        # A diverged run (non-finite tail) would set the scales with its blow-up:
        # the axis limits are fitted without it, so it leaves the frame, and says so.
        scale = td is None or all_diverged
        if td is not None:
            label = f"{label} (diverged at t = {td:.4g} s)"
        kw = dict(color=f"C{i % 10}", ls=styles[(i // 10 + i) % len(styles)], lw=1.1, label=label)
        x, z = _col(cols, "x"), _col(cols, "z")
        lines = ax_tr.plot(x, z, **kw) + ax_tr.plot(x[:1], z[:1], "o", color=kw["color"], ms=4)
        t = _col(cols, "time")
        zf = _col(cols, "z_F")
        m = _col(cols, "M")
        if scale:
            zmax = max(zmax, float(np.nanmax(np.abs(zf))))
            ms.append(m)
        if limited and "M_applied" in cols:
            ma, xa, xc = _col(cols, "M_applied"), _col(cols, "X_applied"), _col(cols, "X")
            dashed = dict(kw, ls="--", lw=0.7, alpha=0.7, label=f"{label}, commanded")
            lines += ax_z.plot(t, zf, **kw) + ax_m.plot(t, ma, **dict(kw, label=f"{label}, applied"))
            lines += ax_m.plot(t, m, **dashed)
            lines += ax_x.plot(t, xa, **dict(kw, label=f"{label}, applied")) + ax_x.plot(t, xc, **dashed)
            if scale:
                ms.append(ma)
                xs += [xa, xc]
        else:
            lines += ax_z.plot(t, zf, **kw) + ax_m.plot(t, m, **kw)
        if not scale:
            off_scale += lines
    ax_tr.set_xlabel("x (m)")
    ax_tr.set_ylabel("z, depth (m)")
    ax_tr.invert_yaxis()
    ax_tr.set_title("tracks (o: start)", fontsize=10)
    if zmax > 10.0 * TUBE_M:
        ax_z.set_yscale("symlog", linthresh=TUBE_M, linscale=1.0)
        ax_z.set_ylabel(f"z_F (m)\nsymlog, linear |z_F| < {TUBE_M:g}")
    else:
        ax_z.set_ylabel("z_F (m)")
    ax_z.set_title("cross-track error z_F", fontsize=10)
    ax_m.axhline(0.0, color="0.6", lw=0.6)
    _signal_axis(ax_m, ms, "M", "N.m")
    ax_m.set_title("pitch torque M" + (": applied (solid), commanded (dashed)" if limited else ""), fontsize=10)
    axes = (ax_tr, ax_z, ax_m)
    if ax_x is not None:
        ax_x.axhline(0.0, color="0.6", lw=0.6)
        _signal_axis(ax_x, xs, "X", "N")
        ax_x.set_title("surge force X: applied (solid), commanded (dashed)", fontsize=10)
        axes += (ax_x,)
    axes[-1].set_xlabel("time t (s)")
    if off_scale:
        _fit_without(off_scale, axes)
    ncol = 1 if len(runs) <= 4 else 2
    for ax in axes:
        ax.grid(True, alpha=0.4)
        ax.legend(loc="best", fontsize="x-small", ncol=ncol, framealpha=0.85)
    if title:
        fig.suptitle(title, fontsize=12)
    return _save(fig, out_path)


@_closes_on_error
def plot_convergence(table_rows, out_path):
    """Log-log plot of the max z_F difference against the communication step.

    Parameters
    ----------
    table_rows : iterable of dict
        Rows with keys ``"step_s"`` (s), ``"master"`` (e.g. ``"gauss-seidel"``)
        and ``"max_dz_F_m"`` (max |z_F - z_F,ref| over the run, m).  One line
        is drawn per master, its legend giving the least-squares log-log slope
        (the observed order); rows whose step or difference is not a positive
        finite number cannot appear on a log axis and are left out.
    out_path : str or pathlib.Path
        PNG file to write; its folder is created if missing.

    Returns
    -------
    pathlib.Path
        ``out_path``.
    """
    groups = {}
    for row in table_rows:
        h, d = float(row["step_s"]), float(row["max_dz_F_m"])
        if h > 0 and d > 0 and math.isfinite(h) and math.isfinite(d):
            groups.setdefault(str(row["master"]), []).append((h, d))
    fig, ax = plt.subplots(figsize=(7.0, 5.0), layout="constrained")
    markers = ("o", "s", "^", "D", "v")
    all_h, all_d = [], []
    for i, (master, pts) in enumerate(groups.items()):
        pts.sort()
        hs, ds = zip(*pts)
        all_h += hs
        all_d += ds
        label = master
        if len(set(hs)) >= 2:
            order = np.polyfit(np.log(hs), np.log(ds), 1)[0]
            label = f"{master} (fitted slope {order:.2f})"
        ax.loglog(hs, ds, marker=markers[i % len(markers)], color=f"C{i % 10}", lw=1.3, label=label)
    if all_h:
        hs = np.array(sorted(set(all_h)))
        if hs.size == 1:
            hs = np.array([hs[0] / 2.0, hs[0] * 2.0])
        # First-order slope anchored at the geometric mean of the data.
        h0 = math.exp(np.mean(np.log(all_h)))
        d0 = math.exp(np.mean(np.log(all_d)))
        ax.loglog(hs, d0 * hs / h0, color="k", ls="--", lw=1.0, label="first order (slope 1)")
    else:
        ax.text(0.5, 0.5, "no positive finite rows to plot", transform=ax.transAxes,
                ha="center", va="center")
    ax.set_xlabel("communication step h (s)")
    ax.set_ylabel("max |z_F - z_F,ref| (m)")
    ax.set_title("convergence of the co-simulation with the step")
    ax.grid(True, which="both", alpha=0.35)
    if all_h:
        ax.legend(loc="best", fontsize="small")
    return _save(fig, out_path)


class RecordedPath:
    """The path a run's controller built (path = 'measured'), from its recorded x_p, z_p against s (drawing only).

    ``frame(s)`` interpolates the recorded points linearly; ``length`` is the last recorded s.
    """

    name = "measured (as built)"

    def __init__(self, columns):
        s = np.asarray(columns["s"], dtype=float)
        ok = np.isfinite(s) & np.isfinite(columns["x_p"]) & np.isfinite(columns["z_p"])
        s, x, z = s[ok], np.asarray(columns["x_p"])[ok], np.asarray(columns["z_p"])[ok]
        keep = np.concatenate(([True], np.diff(s) > 0.0)) if s.size else np.zeros(0, bool)
        self._s, self._x, self._z = s[keep], x[keep], z[keep]
        self.length = float(self._s[-1]) if self._s.size else 0.0

    def frame(self, s):
        return (float(np.interp(s, self._s, self._x)), float(np.interp(s, self._s, self._z)), 0.0, 0.0, 0.0)

    def point(self, s):
        return self.frame(s)[:2]


#: path_mode values and their legend text (docs/EQUATIONS.md 16.6).
_MODE_TEXT = ("following", "lifted (climb / min altitude)", "no forward return", "safe climb (timeout)")


@_closes_on_error
def plot_measured(columns, bottom, out_path, title="", altitude=None, min_altitude=None, known=None,
                  xlabel="x (m)"):
    """The measured-bottom figure (docs/EQUATIONS.md 16): bottom, estimated bottom, path and track; altitude(t).

    Parameters
    ----------
    columns : dict of str to numpy.ndarray
        One run with path = 'measured' (``x``, ``z``, ``x_p``, ``z_p``, ``bottom_hat``, ``path_mode``,
        ``altitude_true``, ``time``).
    bottom : auvcore.paths.Path or None
        The plant's bottom (true), drawn as a filled seabed.
    out_path : path
        PNG file to write.
    altitude, min_altitude : float, optional
        The target and the minimum altitude (m), drawn dashed on the altitude panel.
    known : dict of str to numpy.ndarray, optional
        The same run with the bottom known in advance; its track and altitude are overlaid.
    xlabel : str
        What ``x`` is (a survey draws the distance flown along the track, EQUATIONS 22.3).
    """
    x, z = _col(columns, "x"), _col(columns, "z")
    t = _col(columns, "time")
    fig = plt.figure(figsize=(11.0, 8.0), layout="constrained")
    gs = fig.add_gridspec(2, 1, height_ratios=(1.4, 1.0))
    ax = fig.add_subplot(gs[0])
    ax_a = fig.add_subplot(gs[1])
    xs = np.linspace(float(np.nanmin(x)) - 5.0, float(np.nanmax(x)) + 25.0, 1500)
    if bottom is not None:
        zb = np.array([bottom.zfun(float(v))[0] for v in xs])
        ax.fill_between(xs, zb, np.nanmax(zb) + 5.0, color="0.8", lw=0)
        ax.plot(xs, zb, color="0.35", lw=1.2, label="bottom (true, not given to the controller)")
    ax.plot(_col(columns, "x_p"), _col(columns, "bottom_hat"), color="C1", lw=1.0, ls=":",
            label="bottom estimated from the altimeter and the forward sounder")
    ax.plot(_col(columns, "x_p"), _col(columns, "z_p"), color=_PATH_COLOR, lw=2.2, alpha=0.5,
            label="path built online (at the target)")
    ax.plot(x, z, color=_RUN_COLOR, lw=1.1, label="vehicle")
    if known is not None:
        ax.plot(_col(known, "x"), _col(known, "z"), color="C2", lw=1.0, ls="--", label="vehicle, bottom known")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("z, depth (m)")
    ax.invert_yaxis()
    ax.legend(fontsize=8, loc="best")
    at = _col(columns, "altitude_true")
    ax_a.plot(t, at, color=_RUN_COLOR, lw=1.1, label="true altitude, measured bottom")
    if known is not None:
        ax_a.plot(_col(known, "time"), _col(known, "altitude_true"), color="C2", lw=1.0, ls="--",
                  label="true altitude, bottom known")
    if altitude is not None:
        ax_a.axhline(altitude, color="0.3", ls="--", lw=0.9, label=f"target {altitude:g} m")
    if min_altitude is not None:
        ax_a.axhline(min_altitude, color="C3", ls="--", lw=0.9, label=f"minimum {min_altitude:g} m")
    mode = _col(columns, "path_mode")
    for m in (1, 2, 3):
        on = mode == m
        if on.any():
            ax_a.fill_between(t, 0, 1, where=on, transform=ax_a.get_xaxis_transform(), color=f"C{m + 3}",
                              alpha=0.15, lw=0, label=f"path_mode {m}: {_MODE_TEXT[m]}")
    phase = _col(columns, "phase") if "phase" in columns else None
    if phase is not None and np.nanmax(np.nan_to_num(phase)) > 0:     # a mission (EQUATIONS 23): where each phase begins
        for p, name in enumerate(("descend", "acquire", "follow", "ascend", "surface")):
            on = np.nonzero(phase == p)[0]
            if len(on):
                ax_a.axvline(t[on[0]], color="0.2", lw=0.8, ls=":")
                ax_a.text(t[on[0]], 0.98, f" {p} {name}", transform=ax_a.get_xaxis_transform(), fontsize=7,
                          va="top", rotation=90)
    ax_a.set_ylim(bottom=0.0)
    ax_a.set_xlabel("t (s)")
    ax_a.set_ylabel("altitude (m)")
    ax_a.legend(fontsize=8, loc="upper right", ncol=2)
    if title:
        fig.suptitle(title, fontsize=11)
    return _save(fig, out_path)
