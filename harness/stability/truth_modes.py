"""Modes, margins, step limit and decay checks of the truth loop (docs/EQUATIONS.md 25.3, 25.6).

The loop and its linearisation are :mod:`harness.stability.truth` (:class:`TruthLoop`,
:func:`loop_linearize`, :class:`TruthLinear`); this module reads them.  Each eigenvalue of A is named
by its participation factors (heave-pitch, surge, sway-yaw, roll, actuator); each channel's loop is
broken at the plant input: with the disturbance d added at the plant (x+ = A x + B d, command c = C x),
the open loop from the plant input u = c + d to c is (A - B C, B, C), L = -that (a discrete
``control.ss``, dt = h); its margins are found on a dense frequency grid from its modal sum, and the
gain interval independently from the eigenvalues of A - B C + k B C (the two agree;
``control.stability_margins``' frd fallback misplaces the crossings at the near-undamped roll
resonance).  The step limit: the spectral radius of A at each h (its own fixed point, by
continuation), scanned and bisected.  The decay checks fly the nonlinear loop from the trim displaced
along a mode and fit the predicted rate and frequency.
"""
import math
import time

import control as ct
import numpy as np

from harness.stability.truth import NEUTRAL_TOL, TruthLinear, TruthLoop, _newton, loop_linearize

__all__ = ["name_modes", "channel_margins", "loop_step_limit", "step_limit_check", "truth_points", "fit_mode", "decay_check", "check_modes"]

def name_modes(lin, zero_tol=1e-9):
    """The modes: one row per eigenvalue (complex pairs once), its continuous equivalent, name and participation.

    Parameters
    ----------
    lin : TruthLinear
    zero_tol : float
        |z| below which an eigenvalue is dead-beat.

    Rows: ``name``, ``z`` [re, im], ``lambda`` [re (1/s), im (rad/s)], ``wn_rad_s``, ``damping``,
    ``time_constant_s``, ``period_s``, ``participation`` {group: fraction}, ``neutral`` (an estimate's mode that
    neither decays nor grows, :attr:`TruthLinear.neutral`, EQUATIONS 25.9).  A z below
    ``zero_tol`` in modulus (a state the step overwrites: dead-beat) has no continuous equivalent.
    """
    rows, neutral = [], set(lin.neutral)
    for k, zk in enumerate(lin.z):
        if zk.imag < -1e-12:
            continue
        p = np.abs(lin.V[:, k] * lin.W[k, :])
        p = p / p.sum() if p.sum() > 0 else p
        groups = {}
        for i, pi in enumerate(p):
            g = lin.loop.group_of(i)
            groups[g] = groups.get(g, 0.0) + float(pi)
        name = max(groups, key=groups.get)
        if abs(zk) < zero_tol:
            lam = None
        else:
            lam = complex(np.log(complex(zk)) / lin.h)
        row = {"name": name, "z": [float(zk.real), float(zk.imag)], "abs_z": float(abs(zk)),
               "lambda": None if lam is None else [lam.real, lam.imag],
               "wn_rad_s": None if lam is None else abs(lam),
               "damping": None if lam is None or abs(lam) == 0 else -lam.real / abs(lam),
               "time_constant_s": None if lam is None or lam.real >= 0 else -1.0 / lam.real,
               "period_s": None if lam is None or abs(lam.imag) < 1e-12 else 2 * math.pi / abs(lam.imag),
               "participation": {g: round(v, 4) for g, v in sorted(groups.items(), key=lambda kv: -kv[1])},
               "index": k, "neutral": k in neutral}
        rows.append(row)
    rows.sort(key=lambda r: -r["abs_z"])
    return rows


def channel_margins(lin):
    """Margins of each channel's loop broken at the plant input (the others closed), dict per channel.

    Parameters
    ----------
    lin : TruthLinear
    """
    out = {}
    A, B, C = lin.A, lin.B, lin.C
    for j, ch in enumerate(lin.loop.channel_names):
        b, c = B[:, [j]], C[[j], :]
        Aol = A - b @ c
        L = ct.ss(Aol, b, -c, np.zeros((1, 1)), dt=lin.h)
        gm, pm, sm, wpc, wgc = _dense_margins(L, lin.h)
        ol_rho = float(np.max(np.abs(np.linalg.eigvals(Aol))))
        k_lo, k_hi = _gain_interval(Aol, b @ c, n_neutral=len(lin.neutral))
        out[ch] = {"unit": lin.loop.channels[ch],
                   "gain_interval": [k_lo, k_hi],
                   "gain_interval_db": [_db(k_lo) if k_lo else None, _db(k_hi) if k_hi else None],
                   "gain_margin_db": _db(gm), "gain_margin": _fin(gm),
                   "phase_margin_deg": _fin(pm), "stability_margin": _fin(sm),
                   "phase_crossover_rad_s": _fin(wpc), "gain_crossover_rad_s": _fin(wgc),
                   "open_loop_spectral_radius": ol_rho,
                   "note": "L = -(plant input -> command), loop broken at the plant input, the other channels "
                           "closed; None = no crossing (infinite margin). gain_interval: the factors k on the "
                           "channel's command between which the linearised loop stays stable (eigenvalues of "
                           "A - B C + k B C; None: beyond 1e-3 or 1e3)"}
    return out


#: Points of the frequency grid of the margins (log-spaced from 1e-5 rad/s to the Nyquist frequency pi/h).
MARGIN_GRID = 40000


def _dense_margins(L, h):
    """(gain margin, phase margin deg, min |1 + L|, phase-crossover and gain-crossover frequency) of the discrete
    loop L on a dense grid: crossings located between grid points by linear interpolation.  The gain margin is the
    crossing of the negative real axis nearest |L| = 1 (in dB); the phase margin the smallest |180 + angle L| at
    |L| = 1.  (control.stability_margins' frd fallback misplaces crossings at the near-undamped roll resonance.)"""
    w = np.geomspace(1e-5, math.pi / h, MARGIN_GRID)
    lam, V = np.linalg.eig(L.A)                 # L(z) = sum_i (C V)_i (V^-1 B)_i / (z - lam_i): the modal sum
    cv, wb = (L.C @ V).reshape(-1), np.linalg.solve(V, L.B).reshape(-1)
    zs = np.exp(1j * w * h)
    Lw = (cv * wb / (zs[:, None] - lam[None, :])).sum(axis=1) + complex(L.D[0, 0])
    re, im, mag = Lw.real, Lw.imag, np.abs(Lw)
    gms, pms = [], []
    for i in np.nonzero(np.sign(im[:-1]) != np.sign(im[1:]))[0]:
        f = im[i] / (im[i] - im[i + 1])
        r = re[i] + f * (re[i + 1] - re[i])
        if r < 0:
            gms.append((1.0 / -r, w[i] + f * (w[i + 1] - w[i])))
    for z_end, w_end in ((1.0, 0.0), (-1.0, math.pi / h)):     # L is real at z = 1 and z = -1: crossings there
        L_end = complex((cv * wb / (z_end - lam)).sum() + complex(L.D[0, 0]))
        if L_end.real < 0 and math.isfinite(L_end.real):
            gms.append((1.0 / -L_end.real, w_end))
    for i in np.nonzero(np.sign(mag[:-1] - 1) != np.sign(mag[1:] - 1))[0]:
        f = (mag[i] - 1) / (mag[i] - mag[i + 1])
        z = Lw[i] + f * (Lw[i + 1] - Lw[i])
        ph = math.degrees(math.atan2(z.imag, z.real))
        pms.append(((ph + 180.0) % 360.0 if ph < 0 else ph - 180.0, w[i] + f * (w[i + 1] - w[i])))
    gm, wpc = min(gms, key=lambda g: abs(math.log(g[0]))) if gms else (math.inf, math.nan)
    pm, wgc = min(pms, key=lambda p: abs(p[0])) if pms else (math.inf, math.nan)
    return gm, pm, float(np.min(np.abs(1.0 + Lw))), wpc, wgc


def _gain_interval(Aol, BC, k_min=1e-3, k_max=1e3, n=61, rtol=1e-4, n_neutral=0):
    """The gains k of the channel's command (x+ = Aol + k B C) around k = 1 with spectral radius < 1: (k_lo, k_hi);
    k_lo None when stable down to k_min (or to 0), k_hi None when stable up to k_max.  Eigenvalues only: no
    frequency response, so it holds where lightly damped modes make the margins' crossovers ill-conditioned.
    ``n_neutral``: the loop's neutral modes (EQUATIONS 25.9), left out: up to that many eigenvalues within
    NEUTRAL_TOL of the unit circle do not count."""
    def stable(k):
        a = np.sort(np.abs(np.linalg.eigvals(Aol + k * BC)))[::-1]
        drop = 0
        while drop < n_neutral and drop < a.size and abs(a[drop] - 1.0) < NEUTRAL_TOL:
            drop += 1
        return bool(a.size == drop or float(a[drop]) < 1.0)

    if not stable(1.0):
        return None, None
    ks = np.geomspace(k_min, k_max, n)
    lo = next((k for k in ks[ks < 1.0][::-1] if not stable(k)), None)
    hi = next((k for k in ks[ks > 1.0] if not stable(k)), None)

    def bisect(a, b):                      # a stable, b unstable
        while abs(b - a) > rtol * max(a, b):
            m = math.sqrt(a * b)
            a, b = (m, b) if stable(m) else (a, m)
        return a

    k_lo = None if lo is None else bisect(min(1.0, min(k for k in ks if k > lo)), lo)
    k_hi = None if hi is None else bisect(max(k for k in ks if k < hi), hi)
    return k_lo, k_hi


def _fin(v):
    v = float(v)
    return v if math.isfinite(v) else None


def _db(gm):
    gm = float(gm)
    return 20.0 * math.log10(gm) if math.isfinite(gm) and gm > 0 else None


def loop_step_limit(scenario, theta_F, x_ref, h_ref, h_lo=0.01, h_hi=1.0, n_scan=12, rtol=1e-3,
                    master="gauss-seidel"):
    """Largest h with spectral radius < 1 (neutral modes left out), each h at its own fixed point by continuation from (x_ref, h_ref).

    Parameters
    ----------
    scenario : harness.scenario.Scenario
    theta_F : float
        Path angle (rad).
    x_ref, h_ref : array, float
        A trim and its step (s), where the continuation starts.
    h_lo, h_hi : float
        Scanned range (s).
    n_scan : int
        Points of the log scan.
    rtol : float
        Relative width of the final bisection bracket.
    master : {"gauss-seidel", "jacobi"}
        The master's order (``x_ref`` a trim of that order's map).
    """
    t0 = time.perf_counter()
    grid = np.geomspace(h_lo, h_hi, n_scan)
    # continue up and down from h_ref, which is in the scan (its trim x_ref is known)
    below = [h for h in grid if h < h_ref][::-1]
    above = [h for h in grid if h > h_ref]
    scan = {}

    def at(h, guess):
        lp = TruthLoop(scenario, h, theta_F, master=master)
        try:
            x, res, _ = _newton(lp, guess)
        except (ArithmeticError, ValueError):
            return None, None
        if not res < 1e-8:
            return None, None
        return loop_linearize(lp, x), x

    lin_ref, _ = at(h_ref, x_ref)
    scan[float(h_ref)] = None if lin_ref is None else lin_ref.rho_decaying
    for seq in (below, above):
        g = x_ref
        for h in seq:
            lin, x = at(h, g)
            if lin is None:
                scan[float(h)] = None
                break
            scan[float(h)] = lin.rho_decaying
            g = x
    hs = sorted(scan)
    rho = [scan[h] for h in hs]

    def failing(r):
        return None if r is not None and r < 1.0 else ("no trim" if r is None else "unstable")

    # the limit is the top of the stable run of steps that holds h_ref (or, when h_ref fails, the largest step
    # below it that is stable): scanned steps below a failing one are not reached by the continuation
    status, lo, hi, why = "stable over the scan", None, None, None
    i_ref = hs.index(float(h_ref))
    if failing(scan[float(h_ref)]) is None:
        lo = h_ref
        for h in hs[i_ref + 1:]:
            if failing(scan[h]):
                hi, why = h, failing(scan[h])
                break
            lo = h
    else:
        hi, why = h_ref, failing(scan[float(h_ref)])
        for h in reversed(hs[:i_ref]):
            if failing(scan[h]) is None:
                lo = h
                break
            hi, why = h, failing(scan[h])
    if hi is not None and lo is not None:
        status = "found"
        lin_lo, x_lo = at(lo, x_ref)
        while hi - lo > rtol * hi and lin_lo is not None:
            mid = math.sqrt(lo * hi)
            lin, x = at(mid, x_lo)
            if lin is not None and lin.stable:
                lo, x_lo = mid, x
            else:
                hi, why = mid, "no trim" if lin is None else "unstable"
    elif hi is not None:
        status = ("unstable at the smallest step" if why == "unstable" else
                  "no trim at the smallest step (Newton found no fixed point there: not a verdict on stability)")
    return {"master": master, "limit_s": lo, "first_unstable_s": hi, "first_failing_reason": why, "status": status,
            "scan": [{"h_s": h, "rho": r} for h, r in zip(hs, rho)],
            "note": "rho = spectral radius of the one-step map linearised at its own trim at each h, over the modes "
                    "that decay (an estimate's neutral mode left out: EQUATIONS 25.9); None: no fixed point found "
                    "there (the loop is not a small perturbation of the trim); first_unstable_s is the first step "
                    "found unstable or without a trim (first_failing_reason)",
            "wall_s": time.perf_counter() - t0}


def step_limit_check(scenario, theta_F, x_ref, h_limit, factors=(0.8, 1.25), amplitude=1e-3, n_steps=200,
                     master="gauss-seidel"):
    """The nonlinear loop at ``factors`` x the linear step limit, from its own trim + ``amplitude`` along the
    dominant eigenvector: the largest deviation over the last fifth of ``n_steps`` against the start's.

    Parameters
    ----------
    scenario : harness.scenario.Scenario
    theta_F : float
        Path angle (rad).
    x_ref : array
        A trim to start Newton from.
    h_limit : float
        The linear step limit (s).
    factors : sequence of float
    amplitude : float
        Largest entry of the perturbation.
    n_steps : int
    master : {"gauss-seidel", "jacobi"}
    """
    out = {}
    for f in factors:
        h = f * h_limit
        lp = TruthLoop(scenario, h, theta_F, master=master)
        x, res, _ = _newton(lp, x_ref)
        lin = loop_linearize(lp, x)
        neutral = set(lin.neutral)                   # a neutral mode neither decays nor grows (EQUATIONS 25.9)
        k = max((j for j in range(lin.z.size) if j not in neutral), key=lambda j: abs(lin.z[j]))
        v = np.real(lin.V[:, k])
        v = v / np.max(np.abs(v)) * amplitude
        xs, dev = x + v, []
        status = "ok"
        try:
            for _ in range(n_steps):
                xs = lp(xs)
                dev.append(float(np.max(np.abs(xs - x))))
                if not math.isfinite(dev[-1]) or dev[-1] > 1e3:
                    status = "diverged"
                    break
        except (ArithmeticError, ValueError) as exc:
            status = f"failed: {exc}"
        tail = dev[-max(1, len(dev) // 5):]
        out[f"{f:g}x"] = {"step_s": h, "trim_residual": res, "rho": lin.rho_decaying, "status": status,
                          "initial_deviation": amplitude, "final_deviation": max(tail) if tail else None,
                          "decays": bool(status == "ok" and tail and max(tail) < amplitude)}
    return out


def truth_points(scenario):
    """The straight operating points: the level track, and the steepest descent and climb of the scenario's path.

    Parameters
    ----------
    scenario : harness.scenario.Scenario
    """
    cp = scenario.controller
    pts = [("level", 0.0)]
    if cp.path not in ("straight", "measured"):
        from auvcore.paths import make_path
        try:
            path = make_path(cp.path, cp.altitude_d, cp.path_smoothing, cp.sine_end, cp.path_columns,
                             cp.path_positive)
            ss = np.linspace(0.0, path.length, 2001)
            th = np.array([path.frame(s)[2] for s in ss])
            if th.min() < -1e-3:
                pts.append(("descent", float(th.min())))
            if th.max() > 1e-3:
                pts.append(("climb", float(th.max())))
        except (ValueError, OSError):
            pass
    else:
        a = math.atan(getattr(cp, "climb_slope_max", 0.0) or 0.0) / 2.0
        if a > 1e-3:
            pts += [("descent", -a), ("climb", a)]
    return pts


# -------------------------------------------------------------------------------------------------
# Predicted against simulated: a perturbation along a mode, the nonlinear loop, a model-free fit.
# -------------------------------------------------------------------------------------------------

def fit_mode(t, y, complex_mode):
    """Decay rate sigma (1/s) and frequency omega (rad/s) of the samples ``y(t)`` (uniform t) by least-squares
    linear prediction: order 2 (a damped oscillation) or 1 (a real exponential).

    Parameters
    ----------
    t, y : array
        Uniform sample times (s) and the samples.
    complex_mode : bool
        Fit a damped oscillation (order 2) rather than an exponential.
    """
    y = np.asarray(y, dtype=float)
    dt = float(t[1] - t[0])
    if complex_mode:
        Amat = np.column_stack([y[1:-1], y[:-2]])
        a, *_ = np.linalg.lstsq(Amat, y[2:], rcond=None)
        roots = np.roots([1.0, -a[0], -a[1]])
        zr = roots[np.argmax(np.abs(roots.imag))]
    else:
        a = float(np.dot(y[:-1], y[1:]) / np.dot(y[:-1], y[:-1]))
        zr = complex(a)
    lam = np.log(complex(zr)) / dt
    return float(lam.real), float(abs(lam.imag))


def decay_check(lin, mode, amplitude=1e-3, periods=2.0, max_time_s=60.0, adapt_loop=None):
    """Start the nonlinear loop at trim + a perturbation along ``mode``'s eigenvector and measure its decay.

    Parameters
    ----------
    lin : TruthLinear
    mode : dict
        A row of :func:`name_modes`.
    amplitude : float
    periods : float
    max_time_s : float
    adapt_loop : TruthLoop, optional

    The perturbation is the real part of the eigenvector (phase-aligned) scaled so that its largest
    entry among the plant's body states (m, rad, m/s, rad/s) is ``amplitude``; the run lasts
    ``periods`` periods (real modes: 3 time constants), at most ``max_time_s``; the signal fitted
    is that plant state's deviation from the trim, by :func:`fit_mode` (model-free).
    ``adapt_loop`` (a :class:`TruthLoop` with the adaptation on, its estimates starting at the frozen
    values): the same perturbed run minus the unperturbed run of the adapting loop, fitted the same way.
    """
    loop = lin.loop
    k = mode["index"]
    vk = lin.V[:, k]
    body = [i for i, nm in enumerate(loop.names) if nm.startswith(loop.plant_role + ".")
            and nm.split(".", 1)[1] in ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")]
    j = body[int(np.argmax(np.abs(vk[body])))]
    if abs(vk[j]) < 1e-6 * np.max(np.abs(vk)):      # a controller-internal mode the plant does not see
        j = int(np.argmax(np.abs(vk)))
    v = np.real(vk * np.exp(-1j * np.angle(vk[j])))
    v = v / abs(v[j]) * amplitude
    lam = mode["lambda"]
    cplx = abs(lam[1]) > 1e-9
    span = periods * 2 * math.pi / abs(lam[1]) if cplx else 3.0 / max(1e-6, -lam[0])
    span = min(span, max_time_s)
    n = max(20, int(round(span / lin.h)))

    def run(lp, x0):
        x = np.array(x0, dtype=float)
        xs = [x]
        for _ in range(n):
            x = lp(x)
            xs.append(x)
        return np.array(xs)

    t = np.arange(n + 1) * lin.h
    ys = run(loop, lin.x + v)[:, j] - lin.x[j]
    sig, om = fit_mode(t, ys, cplx)
    out = {"mode": mode["name"], "signal": loop.names[j], "amplitude": amplitude, "t_end_s": float(t[-1]),
           "predicted_sigma_1_s": lam[0], "predicted_omega_rad_s": abs(lam[1]),
           "simulated_sigma_1_s": sig, "simulated_omega_rad_s": om,
           "sigma_rel_err": abs(sig - lam[0]) / abs(lam[0]) if lam[0] else None,
           "omega_rel_err": abs(om - abs(lam[1])) / abs(lam[1]) if cplx else None}
    if adapt_loop is not None:
        xa = _with_estimates(adapt_loop, loop, lin.x)
        ja = adapt_loop.names.index(loop.names[j])
        ya = run(adapt_loop, _with_estimates(adapt_loop, loop, lin.x + v))[:, ja] - run(adapt_loop, xa)[:, ja]
        sa, oa = fit_mode(t, ya, cplx)
        out.update({"adapting_sigma_1_s": sa, "adapting_omega_rad_s": oa,
                    "adapting_sigma_rel_diff": abs(sa - sig) / abs(sig) if sig else None,
                    "adapting_omega_rel_diff": abs(oa - om) / om if cplx and om else None})
    return out


def check_modes(lin):
    """The modes :func:`decay_check` checks: per named mode (heave-pitch, sway-yaw, surge, roll) the slowest
    (surge: the two slowest), and the slowest oscillatory one of heave-pitch and sway-yaw where that is another.

    Parameters
    ----------
    lin : TruthLinear
    """
    rows = [m for m in name_modes(lin) if m["lambda"] is not None and m["name"] != "actuator"]
    pick = []
    for g in ("heave-pitch", "sway-yaw", "surge", "roll"):
        mg = [m for m in rows if m["name"] == g]
        if not mg:
            continue
        pick.append(mg[0])
        if g == "surge" and len(mg) > 1:
            pick.append(mg[1])
        osc = [m for m in mg if abs(m["lambda"][1]) > 1e-3 and m["damping"] is not None and m["damping"] < 0.9]
        if osc and osc[0] is not mg[0] and g in ("heave-pitch", "sway-yaw"):
            pick.append(osc[0])
    return pick


def _with_estimates(adapt_loop, loop, x):
    full = np.zeros(len(adapt_loop.names))
    for i, nm in enumerate(adapt_loop.names):
        if nm in loop.names:
            full[i] = x[loop.names.index(nm)]
    cp = adapt_loop.adapters[adapt_loop.ctrl_role].obj.cp
    from fmu_controller.params import THETA_NAMES
    for nm, v in zip(THETA_NAMES, cp.theta_hat0()):
        full[adapt_loop.names.index(f"{adapt_loop.ctrl_role}.{nm}_hat")] = v
    return full
