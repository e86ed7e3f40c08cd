"""Summary metrics of a run, shared by every engine (co-simulation, sampled, monolithic)."""
import math

import numpy as np

__all__ = ["summarize", "settle_time", "TUBE_M"]

#: Half-width of the tube around the virtual target used for the settle time (m).
TUBE_M = 0.1


def settle_time(t, x_F, z_F, tube=TUBE_M):
    """Time after which |x_F| and |z_F| stay below ``tube`` to the end; None if never."""
    inside = (np.abs(x_F) < tube) & (np.abs(z_F) < tube)
    if len(inside) == 0 or not inside[-1]:
        return None
    outside = np.nonzero(~inside)[0]
    return float(t[0]) if len(outside) == 0 else float(t[outside[-1] + 1])


def _f(x):
    x = float(x)
    return x if math.isfinite(x) else None


def summarize(columns, u_d, target_altitude=None):
    """Metrics of issue 3 (summary.json) from a results table.

    Returns a dict with ``t_end``, ``final`` (x_F, z_F, theta_err, u_err),
    ``settle_time_s``, ``rms_z_F_settled``, ``max_abs_z_F_settled``,
    ``last_quarter_max_abs_x_F``, ``last_quarter_max_abs_z_F``, ``max_abs_X``,
    ``max_abs_M``, ``mean_abs_M_last_20s``, ``int_abs_M``, ``int_abs_X``; with thrusters also
    ``int_abs_T`` (the integral of |T1| + |T2|), ``max_abs_X_applied``, ``max_abs_M_applied``; with a bottom
    ``min_altitude_m`` (the smallest true altitude) and, given ``target_altitude`` (m), ``rms_altitude_error_m``;
    with a heading autopilot's ``y_track`` column (a 6-DOF system, docs/EQUATIONS.md 18) also
    ``last_quarter_max_abs_cross_track_m``, ``rms_cross_track_m`` and ``max_abs_cross_track_m``.
    """
    t = columns["time"]
    if len(t) == 0:
        return {"t_end": 0.0, "final": None, "settle_time_s": None}
    x_F, z_F, X, M = columns["x_F"], columns["z_F"], columns["X"], columns["M"]
    ts = settle_time(t, x_F, z_F)
    settled = t >= ts if ts is not None else np.zeros(len(t), bool)
    q = t >= t[0] + 0.75 * (t[-1] - t[0])
    last20 = t >= t[-1] - 20.0
    dt = np.diff(t)
    return {
        "t_end": _f(t[-1]),
        "final": {"x_F": _f(x_F[-1]), "z_F": _f(z_F[-1]), "theta_err": _f(columns["theta_err"][-1]),
                  "u_err": _f(columns["u"][-1] - u_d)},
        "settle_time_s": ts,
        "rms_z_F_settled": _f(np.sqrt(np.mean(z_F[settled] ** 2))) if settled.any() else None,
        "max_abs_z_F_settled": _f(np.max(np.abs(z_F[settled]))) if settled.any() else None,
        "last_quarter_max_abs_x_F": _f(np.max(np.abs(x_F[q]))),
        "last_quarter_max_abs_z_F": _f(np.max(np.abs(z_F[q]))),
        "max_abs_X": _f(np.max(np.abs(X))),
        "max_abs_M": _f(np.max(np.abs(M))),
        "mean_abs_M_last_20s": _f(np.mean(np.abs(M[last20]))),
        "int_abs_M": _f(np.sum(0.5 * (np.abs(M[1:]) + np.abs(M[:-1])) * dt)),
        "int_abs_X": _f(np.sum(0.5 * (np.abs(X[1:]) + np.abs(X[:-1])) * dt)),
        **_thrust_metrics(columns, dt),
        **_altitude_metrics(columns, target_altitude),
        **_track_metrics(columns, q),
        **_mission_metrics(columns, target_altitude),
    }


#: The mission's phase codes (fmu_controller.mission.PHASES, docs/EQUATIONS.md 23.1).
PHASE_NAMES = ("descend", "acquire", "follow", "ascend", "surface")


def _mission_metrics(columns, target=None):
    """With a mission (a ``phase`` column that leaves 0, docs/EQUATIONS.md 23): ``mission``, the time each phase
    began (``t_<name>_s``, None if never reached), the last phase, and over the following (phase 2) the least
    true altitude and the rms altitude error; the largest |pitch| before the surface (phases 0-3).  Empty without
    one."""
    ph = columns.get("phase")
    if ph is None or not np.any(np.nan_to_num(np.asarray(ph, dtype=float)) > 0):
        return {}
    ph, t = np.asarray(ph, dtype=float), columns["time"]
    out = {f"t_{n}_s": (_f(t[np.argmax(ph == i)]) if (ph == i).any() else None) for i, n in enumerate(PHASE_NAMES)}
    out["last_phase"] = PHASE_NAMES[int(np.nan_to_num(ph[-1]))]
    a, fol = columns.get("altitude_true"), ph == 2
    if a is not None and fol.any():
        out["min_altitude_following_m"] = _f(np.nanmin(a[fol]))
        if target is not None:
            out["rms_altitude_error_following_m"] = _f(np.sqrt(np.nanmean((a[fol] - float(target)) ** 2)))
    if "theta" in columns:                         # up to the surface: in phase 4 nothing is commanded
        out["max_abs_pitch_before_surface_deg"] = _f(np.degrees(np.nanmax(np.abs(np.asarray(columns["theta"])[ph < 4]))))
    return {"mission": out}


def _track_metrics(columns, last_quarter):
    """With the heading autopilot's cross-track error ``y_track`` (m, docs/EQUATIONS.md 18): its largest
    magnitude over the last quarter of the run and over the whole run, and its RMS over the whole run; empty
    for a table without it (the vertical-plane systems)."""
    y = columns.get("y_track")
    if y is None:
        return {}
    y = np.asarray(y, dtype=float)
    return {"last_quarter_max_abs_cross_track_m": _f(np.max(np.abs(y[last_quarter]))),
            "max_abs_cross_track_m": _f(np.max(np.abs(y))),
            "rms_cross_track_m": _f(np.sqrt(np.mean(y ** 2)))}


#: Half-width of the band around the target altitude whose first entry starts ``rms_altitude_error_m`` (m).
ALTITUDE_BAND_M = 1.0


def _altitude_metrics(columns, target=None):
    """With a bottom (the plant's altitude_true column, docs/EQUATIONS.md 15.1): ``min_altitude_m``, the smallest
    true vertical distance to the bottom over the run; with a ``target`` altitude also ``rms_altitude_error_m``,
    the RMS of (true altitude - target) from the first entry into the band |error| < ALTITUDE_BAND_M on (None
    if it never enters) and ``max_abs_altitude_error_m``, the largest |error| over the same span.  Empty without
    the column or without a bottom."""
    a = columns.get("altitude_true")
    if a is None or not np.isfinite(a).any():
        return {}
    out = {"min_altitude_m": _f(np.nanmin(a))}
    if target is not None:
        err = np.asarray(a, dtype=float) - float(target)
        inside = np.abs(err) < ALTITUDE_BAND_M
        after = err[np.argmax(inside):]
        out["rms_altitude_error_m"] = _f(np.sqrt(np.mean(after ** 2))) if inside.any() else None
        out["max_abs_altitude_error_m"] = _f(np.max(np.abs(after))) if inside.any() else None
    return out


def _thrust_metrics(columns, dt):
    """With the thrusters' columns (docs/EQUATIONS.md 14.1): the integral of |T1| + |T2| applied (N.s, the
    effort a battery pays for) and the largest applied |X|, |M|; empty for a table without them."""
    if "T1_applied" not in columns or not np.any(columns["T1_applied"]) and not np.any(columns["T2_applied"]):
        return {}
    T = np.abs(columns["T1_applied"]) + np.abs(columns["T2_applied"])
    return {"int_abs_T": _f(np.sum(0.5 * (T[1:] + T[:-1]) * dt)),
            "max_abs_X_applied": _f(np.max(np.abs(columns["X_applied"]))),
            "max_abs_M_applied": _f(np.max(np.abs(columns["M_applied"])))}
