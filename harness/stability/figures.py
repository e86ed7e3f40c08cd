"""The figures of ``auvbf stability``, drawn from the report and the linear models.

This module holds :func:`_plot_all`, which writes the :data:`FIGURES` into the
output folder, and one ``_fig_*`` function per figure: closed-loop
eigenvalues of every point, Bode and Nyquist plots of the broken loops,
spectral radius against the communication step, the linear model against the
co-simulation from an offset, and the co-simulations just below and above
the predicted largest stable step.  matplotlib is imported when drawing.
"""
import math

import control as ct
import numpy as np

from harness.engines.cosim import MASTERS
from harness.stability.margins import loop_margins, loop_transfer
from harness.stability.sampled_data import discrete_loop, spectral_radius

__all__ = ["FIGURES"]

#: Figures written by :func:`harness.stability.run_stability`.
FIGURES = ("poles.png", "loops_bode.png", "loops_nyquist.png", "spectral_radius.png",
           "offset_response.png", "step_limit.png")


# ---------------------------------------------------------------------------------------------
# Figures.
# ---------------------------------------------------------------------------------------------

def _plot_all(report, lins, primary, out_dir):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    title = report["scenario"]
    _fig_poles(plt, report, out_dir / "poles.png", title)
    _fig_bode(plt, primary, lins, out_dir / "loops_bode.png", title)
    _fig_nyquist(plt, primary, out_dir / "loops_nyquist.png", title)
    _fig_rho(plt, report, lins, out_dir / "spectral_radius.png", title)
    _fig_offset(plt, report, out_dir / "offset_response.png", title)
    _fig_step_limit(plt, report, out_dir / "step_limit.png", title)


def _save(plt, fig, path):
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _fig_poles(plt, report, path, title):
    fig, axes = plt.subplots(1, 2, figsize=(12, 5.2), sharey=False)
    for ax, adaptation in zip(axes, ("true", "initial")):
        pts = [r for r in report["operating_points"] if r["adaptation"] == adaptation]
        cmap = plt.get_cmap("tab10")
        for k, r in enumerate(pts):
            ev = np.array(r["eigenvalues"])
            marker = "x" if r["kind"] == "straight" else "o"
            ax.scatter(ev[:, 0], ev[:, 1], marker=marker, s=40, color=cmap(k % 10),
                       facecolors="none" if marker == "o" else None,
                       label=f"{r['label']}{'' if r['stable'] else ' (UNSTABLE)'}")
        ax.axvline(0.0, color="k", lw=0.8)
        ax.axhline(0.0, color="k", lw=0.4)
        ax.set_xscale("symlog", linthresh=0.1)
        re_min = min((min(e[0] for e in r["eigenvalues"]) for r in pts), default=-1.0)
        ax.set_xlim(2.0 * min(re_min, -1.0), 1.0)
        ax.set_xlabel("Re(lambda) (1/s, symlog, linear for |Re| < 0.1)")
        ax.set_ylabel("Im(lambda) (rad/s)")
        ax.set_title(f"estimates frozen at {'true values' if adaptation == 'true' else 'Table 2 initial'}")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    fig.suptitle(f"{title}: closed-loop eigenvalues in error coordinates (x: straight, o: curved)")
    fig.tight_layout()
    _save(plt, fig, path)


def _wrapped_phase(r):
    """Unwrapped phase (deg), shifted by a multiple of 360 so that it ends in (-270, 90]."""
    ph = np.unwrap(np.angle(r)) * 180.0 / math.pi
    return ph - 360.0 * math.ceil((ph[-1] - 90.0) / 360.0)


def _fig_bode(plt, primary, lins, path, title):
    fig, axes = plt.subplots(2, 2, figsize=(12, 7.5), sharex=True)
    w = np.logspace(-3, 3, 1200)
    for col, ch in enumerate(("X", "M")):
        L = loop_transfer(primary, ch)
        resp = ct.frequency_response(L, w)
        mag = np.abs(np.squeeze(resp.complex))
        ph = _wrapped_phase(np.squeeze(resp.complex))
        mg = loop_margins(L)
        axes[0, col].loglog(w, mag, color="C0", label="straight, true parameters")
        axes[1, col].semilogx(w, ph, color="C0")
        for lin in lins:
            if lin is primary or lin.point.adaptation != "true" or lin.point.kind != "curved":
                continue
            r = np.squeeze(ct.frequency_response(loop_transfer(lin, ch), w).complex)
            axes[0, col].loglog(w, np.abs(r), color="C1", lw=0.7, alpha=0.6)
            axes[1, col].semilogx(w, _wrapped_phase(r), color="C1", lw=0.7, alpha=0.6)
        axes[0, col].plot([], [], color="C1", lw=0.7, label="curved points, true parameters")
        axes[0, col].axhline(1.0, color="k", lw=0.6)
        axes[1, col].axhline(-180.0, color="k", lw=0.6)
        if mg["w_gc_rad_s"]:
            axes[0, col].axvline(mg["w_gc_rad_s"], color="C2", ls="--", lw=0.8)
            axes[1, col].axvline(mg["w_gc_rad_s"], color="C2", ls="--", lw=0.8)
        up = "inf" if mg["gain_margin_upper_db"] is None else f"{mg['gain_margin_upper_db']:.1f} dB"
        lo = "none" if mg["gain_margin_lower_db"] is None else f"{mg['gain_margin_lower_db']:.1f} dB"
        pm = "inf" if mg["phase_margin_deg"] is None else f"{mg['phase_margin_deg']:.1f} deg"
        dm = "inf" if mg["disk_alpha"] is None else f"{mg['disk_alpha']:.2f}"
        axes[0, col].set_title(f"loop broken at {ch} (straight line, true parameters)\n"
                               f"GM lower {lo}, upper {up}; PM {pm}; disk alpha {dm}", fontsize=10)
        axes[0, col].set_ylabel("|L(jw)|")
        axes[1, col].set_ylabel("phase L(jw) (deg)")
        axes[1, col].set_xlabel("w (rad/s)")
        axes[0, col].grid(True, which="both", alpha=0.3)
        axes[1, col].grid(True, which="both", alpha=0.3)
        axes[0, col].legend(fontsize=8)
    fig.suptitle(f"{title}: Bode plots of the broken loops (L = -G; dashed: gain crossover)")
    fig.tight_layout()
    _save(plt, fig, path)


def _fig_nyquist(plt, primary, path, title):
    fig, axes = plt.subplots(1, 2, figsize=(12, 5.5))
    w = np.logspace(-4, 4, 4000)
    for ax, ch in zip(axes, ("X", "M")):
        L = loop_transfer(primary, ch)
        r = np.squeeze(ct.frequency_response(L, w).complex)
        ax.plot(r.real, r.imag, color="C0", label="w > 0")
        ax.plot(r.real, -r.imag, color="C0", ls=":", label="w < 0")
        ax.plot([-1.0], [0.0], "r+", ms=12, mew=2, label="-1")
        mg = loop_margins(L)
        if mg["disk_alpha"]:
            a = mg["disk_alpha"]   # balanced disk: centre -(1 + a^2/4)/(1 - a^2/4), radius a/(1 - a^2/4)
            if a < 2.0:
                c0 = -(1 + a * a / 4) / (1 - a * a / 4)
                rad = a / (1 - a * a / 4)
                th = np.linspace(0, 2 * math.pi, 200)
                ax.fill(c0 + rad * np.cos(th), rad * np.sin(th), color="r", alpha=0.12,
                        label=f"excluded disk (alpha = {a:.2f})")
        lim = max(2.5, min(10.0, 1.2 * float(np.max(np.abs(r)))))
        ax.text(0.02, 0.98, f"max |L| = {float(np.max(np.abs(r))):.3g}", transform=ax.transAxes, va="top",
                fontsize=8)
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_aspect("equal")
        ax.axhline(0, color="k", lw=0.4)
        ax.axvline(0, color="k", lw=0.4)
        ax.grid(True, alpha=0.3)
        ax.set_xlabel("Re L(jw)")
        ax.set_ylabel("Im L(jw)")
        ax.set_title(f"loop broken at {ch} (straight, true parameters)")
        ax.legend(fontsize=8, loc="lower right")
    fig.suptitle(f"{title}: Nyquist plots of the broken loops")
    fig.tight_layout()
    _save(plt, fig, path)


def _fig_rho(plt, report, lins, path, title):
    fig, axes = plt.subplots(1, 2, figsize=(12, 5), sharey=True)
    hm = [v for r in report["operating_points"] if r["adaptation"] == "true"
          for v in r["max_stable_step_s"].values() if v]
    h_top = 2.0 * max(hm) if hm else 1.0
    hs = np.linspace(h_top / 400.0, h_top, 400)
    cmap = plt.get_cmap("tab10")
    primary = next(lin for lin in lins if lin.point.label == "straight" and lin.point.adaptation == "true")
    for ax, m in zip(axes, MASTERS):
        mods = np.array([np.sort(np.abs(np.linalg.eigvals(discrete_loop(primary, h, m)))) for h in hs])
        for j in range(mods.shape[1]):
            ax.plot(hs * 1e3, mods[:, j], color="0.75", lw=0.6, label="|eigenvalues|, straight" if j == 0 else None)
        k = 0
        for lin in lins:
            if lin.point.adaptation != "true":
                continue
            rho = [spectral_radius(lin, h, m) for h in hs]
            lw = 2.2 if lin is primary else 0.9
            ax.plot(hs * 1e3, rho, color=cmap(k % 10), lw=lw, label=f"rho, {lin.point.label}")
            k += 1
        ax.axhline(1.0, color="k", lw=0.8)
        prim = report["max_stable_step_s"][m]
        if prim:
            ax.axvline(prim * 1e3, color="k", ls="--", lw=0.8)
            ax.text(prim * 1e3, 0.02, f" h_max = {prim * 1e3:.2f} ms", rotation=90, va="bottom", fontsize=8,
                    transform=ax.get_xaxis_transform())
        ax.axvline(report["method"]["scenario_step_s"] * 1e3, color="grey", ls=":", lw=0.8)
        ax.set_xlabel("communication step h (ms)  (dotted: scenario step)")
        ax.set_title(f"{m}")
        ax.grid(True, alpha=0.3)
        ax.set_xlim(0.0, h_top * 1e3)
        ax.set_ylim(0.0, 2.0)
        ax.legend(fontsize=7, loc="upper left")
    axes[0].set_ylabel("spectral radius rho of the sampled loop")
    fig.suptitle(f"{title}: spectral radius against the communication step (estimates at true values)")
    fig.tight_layout()
    _save(plt, fig, path)


def _fig_offset(plt, report, path, title):
    c = report["cosim_checks"]["offset_response"]
    fig, axes = plt.subplots(2, 1, figsize=(10, 7), sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    t = np.array(c["time"])
    zl = np.array(c["z_F_linear"])
    axes[0].plot(t, zl, color="C0", lw=2.0, label=f"linear sampled model (h = {c['step_s']:g} s)")
    axes[0].plot(c["time_continuous"], c["z_F_continuous_linear"], color="C2", ls=":", lw=1.5,
                 label="linear continuous model")
    if len(c["z_F_cosim"]) == len(t):
        zc = np.array(c["z_F_cosim"])
        axes[0].plot(t, zc, color="C1", ls="--", lw=1.2, label=f"co-simulation ({report['runner']})")
        axes[1].plot(t, (zc - zl) * 1e3, color="C3")
        axes[1].set_title(f"co-simulation - linear: max |diff| = {c['max_abs_diff_m'] * 1e3:.3g} mm", fontsize=9)
    axes[0].set_ylabel("z_F (m)")
    axes[0].set_title(f"response to z_F offset {c['offset_z_F_m']} m on a straight line, {c['master']}")
    axes[0].legend()
    axes[0].grid(True, alpha=0.3)
    axes[1].set_ylabel("difference (mm)")
    axes[1].set_xlabel("t (s)")
    axes[1].grid(True, alpha=0.3)
    fig.suptitle(f"{title}: linear model against the nonlinear co-simulation")
    fig.tight_layout()
    _save(plt, fig, path)


def _fig_step_limit(plt, report, path, title):
    checks = report["cosim_checks"]["step_limit"]
    offset = report["cosim_checks"]["offset_response"]["offset_z_F_m"]
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8), sharey=True)
    for ax, m in zip(axes, MASTERS):
        c = checks.get(m, {})
        for tag, color in (("below", "C0"), ("above", "C3")):
            r = c.get(tag)
            if not r or not r["time"]:
                continue
            d = np.array([np.nan if v is None else v for v in r["deviation_m"]])
            ax.semilogy(r["time"], np.maximum(d, 1e-12), color=color,
                        label=f"{r['factor']} x h_max = {r['step_s'] * 1e3:.2f} ms (rho = {r['rho']:.3f}, "
                              f"{r['status']})")
        ax.axhline(offset, color="k", lw=0.6, ls=":")
        hmax = c.get("h_max_s")
        ax.set_title(f"{m}: predicted h_max = {hmax * 1e3:.2f} ms" if hmax else f"{m}: no limit")
        ax.set_xlabel("t (s)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_ylabel("max(|x_F - x_F*|, |z_F - z_F*|) (m)")
    fig.suptitle(f"{title}: co-simulation just below and above the predicted largest stable step")
    fig.tight_layout()
    _save(plt, fig, path)
