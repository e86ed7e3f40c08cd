"""Loop transfer functions of the linearised loop broken at one plant input, and their margins.

This module holds :func:`loop_transfer` (the loop broken at X or M, the other
input and the target rate closed), :func:`loop_margins` (gain, phase,
stability and disk margins from python-control's ``stability_margins`` and
``disk_margins``) and :func:`gain_interval`, the eigenvalue-based stable gain
interval that cross-checks the gain margins, with the frequency grid they use.
"""
import math

import control as ct
import numpy as np

from harness.stability.systems import FRAME_INPUTS

__all__ = ["loop_transfer", "gain_interval", "loop_margins", "OMEGA"]

#: Frequency grid of the margins and Bode plots (rad/s).
OMEGA = np.logspace(-5, 4, 1500)


def loop_transfer(lin, channel):
    """Loop transfer function with the loop broken at plant input ``channel``.

    Parameters
    ----------
    lin : LinearModel
    channel : {"X", "M"}

    Returns
    -------
    control.StateSpace

    Notes
    -----
    The other plant input and the target rate stay closed.  The loop is the
    positive interconnection u_plant = u_controller; in the negative-feedback
    convention of ``control.stability_margins`` (closed loop L / (1 + L)) the
    loop transfer function is L = -G, G from the plant input to the
    controller's command.
    """
    i = FRAME_INPUTS.index(channel)
    others = [j for j in range(len(FRAME_INPUTS)) if j != i]
    A = lin.A_f + lin.B_f[:, others] @ lin.K[others, :]
    return ct.ss(A, lin.B_f[:, [i]], -lin.K[[i], :], 0.0, inputs=[channel + "_in"],
                 outputs=[channel + "_cmd"], name="L_" + channel)


def _finite(v):
    v = float(v)
    return v if math.isfinite(v) else None


def gain_interval(lin, channel, k_lo=1e-4, k_hi=1e4, n_grid=161, rtol=1e-8):
    """Interval of gains k on the command ``channel`` for which the linear loop is stable.

    The loop is A_f + B_f diag(k, 1, 1) K (k on the broken channel); a log grid
    from ``k_lo`` to ``k_hi`` plus k = 0 locates the stable run containing
    k = 1, bisection refines its ends.  This is the eigenvalue-based
    counterpart of the gain margins: ``(lower, upper)``, lower 0.0 when the
    loop stays stable down to k = 0 (the open loop is stable) and upper None
    when it stays stable up to ``k_hi``.

    Parameters
    ----------
    lin : LinearModel
    channel : {"X", "M"}
    k_lo, k_hi : float
        Range of the log grid of gains.
    n_grid : int
        Points of the grid.
    rtol : float
        Relative width of the bisection brackets.

    Returns
    -------
    (float, float or None)
        ``(None, None)`` when the loop is unstable at k = 1.
    """
    i = FRAME_INPUTS.index(channel)

    def stable(k):
        Kk = lin.K.copy()
        Kk[i] *= k
        return bool(np.all(np.linalg.eigvals(lin.A_f + lin.B_f @ Kk).real < 0.0))

    if not stable(1.0):
        return None, None

    def edge(a, b):                            # stable at a, unstable at b
        while abs(b - a) > rtol * max(abs(a), abs(b)):
            m = math.sqrt(a * b) if a > 0 and b > 0 else 0.5 * (a + b)
            a, b = (m, b) if stable(m) else (a, m)
        return a

    ks = np.geomspace(k_lo, k_hi, n_grid)
    up = ks[ks > 1.0]
    upper = next((edge(prev, k) for prev, k in zip(np.concatenate([[1.0], up[:-1]]), up) if not stable(k)),
                 None)
    down = ks[ks < 1.0][::-1]
    lower = next((edge(prev, k) for prev, k in zip(np.concatenate([[1.0], down[:-1]]), down) if not stable(k)),
                 None)
    if lower is None:
        lower = 0.0 if stable(0.0) else edge(float(down[-1]), 0.0)
    return lower, upper


def loop_margins(L, lin=None, channel=None, omega=OMEGA):
    """Gain, phase, stability and disk margins of a SISO loop transfer function.

    Parameters
    ----------
    L : control.StateSpace
        Loop transfer function (:func:`loop_transfer`).
    lin : LinearModel, optional
        With ``channel``: also the eigenvalue-based stable gain interval
        (:func:`gain_interval`), the cross-check of the gain margins.
    channel : str, optional
    omega : array
        Frequency grid (rad/s) of the stability and disk margins.

    Returns
    -------
    dict
        From every crossover that ``control.stability_margins(returnall=True)``
        finds: ``gain_margin_upper`` (smallest gain factor > 1 at a phase
        crossover; None = infinite) and ``gain_margin_lower`` (largest factor
        < 1; None = no lower limit), in ratio and dB, with their phase
        crossover frequencies; ``phase_margin_deg`` (smallest over the gain
        crossovers; None = no crossover) with ``w_gc_rad_s``;
        ``stability_margin`` min |1 + L(jw)| on ``omega`` (``w_sm_rad_s`` at
        the grid's last frequency: approached as w -> inf); the balanced disk
        margin ``disk_alpha`` (``control.disk_margins``) with its gain (dB) and
        phase (deg) margins; ``open_loop_rhp_poles`` and
        ``open_loop_origin_poles`` of L (|Re| <= 1e-9 counts as the origin;
        with RHP poles the Nyquist criterion needs that many
        counter-clockwise encirclements, and a lower gain margin exists).
    """
    gm, pm, sm, wpc, wgc, wms = (np.atleast_1d(np.asarray(v, dtype=float))
                                 for v in ct.stability_margins(L, returnall=True))
    up = [(g, w) for g, w in zip(gm, wpc) if g > 1.0]
    lo = [(g, w) for g, w in zip(gm, wpc) if 0.0 < g < 1.0]
    g_up, w_up = min(up) if up else (math.inf, math.nan)
    g_lo, w_lo = max(lo) if lo else (0.0, math.nan)
    k = int(np.argmin(np.abs(pm))) if pm.size else None
    resp = np.squeeze(ct.frequency_response(L, omega).complex)
    dm, dgm, dpm = ct.disk_margins(L, omega)
    ol = np.linalg.eigvals(np.asarray(L.A)) if L.nstates else np.zeros(0)
    out = {"gain_margin_upper": _finite(g_up), "gain_margin_upper_db": _finite(20.0 * math.log10(g_up)),
           "w_pc_upper_rad_s": _finite(w_up),
           "gain_margin_lower": _finite(g_lo) if g_lo > 0 else None,
           "gain_margin_lower_db": _finite(20.0 * math.log10(g_lo)) if g_lo > 0 else None,
           "w_pc_lower_rad_s": _finite(w_lo),
           "phase_margin_deg": _finite(pm[k]) if k is not None else None,
           "w_gc_rad_s": _finite(wgc[k]) if k is not None else None,
           "stability_margin": float(np.min(np.abs(1.0 + resp))),
           "w_sm_rad_s": float(omega[int(np.argmin(np.abs(1.0 + resp)))]),
           "disk_alpha": _finite(dm), "disk_gain_margin_db": _finite(dgm), "disk_phase_margin_deg": _finite(dpm),
           "open_loop_rhp_poles": int(np.sum(ol.real > 1e-9)),
           "open_loop_origin_poles": int(np.sum(np.abs(ol.real) <= 1e-9))}
    if lin is not None and channel is not None:
        k_lo, k_hi = gain_interval(lin, channel)
        out["stable_gain_interval"] = [k_lo, k_hi]
    return out
