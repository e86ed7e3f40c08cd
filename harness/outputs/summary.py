"""The one-line summary of a run that ``auvbf simulate`` prints (docs/EQUATIONS.md 24.7).

It says what happened: the status and, for a completed run, whether it converged (a fixed path: the time it
entered the 0.1 m tube for good) or, on a survey, the coverage, the least true altitude against the target, the
rms altitude error and the rms cross-track error; a collision, an abort or an incomplete mission with its reason.
Numbers are rounded to what they mean (no ``225.10000000000002``), and a figure that does not exist is named, not
printed as ``None``.
"""
import math

__all__ = ["summary_line", "fmt"]


def fmt(v, unit="", digits=4):
    """``v`` to ``digits`` significant figures with its unit, or ``"n/a"`` for None or a non-finite value."""
    if v is None or isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        return "n/a"
    return f"{v:.{digits}g}" + (f" {unit}" if unit else "")


def summary_line(name, s, out=None):
    """The one line for the summary dict ``s`` of a run of scenario ``name`` (results in folder ``out``)."""
    status = s.get("status", "?")
    head = f"{name}: {status}" + (f" in {s['wall_s']:.2f} s wall" if isinstance(s.get("wall_s"), float) else "")
    parts = []
    if status != "ok":
        parts.append(" ".join(str(s.get("reason", "")).split()))
    if "survey" in s:
        sv = s["survey"]
        parts.append(f"survey coverage {fmt(s.get('survey_coverage'), digits=3)}"
                     + (f" (required {fmt(s['mission']['coverage_min'], digits=3)})"
                        if s.get("mission", {}).get("coverage_min") is not None else ""))
        target = s.get("path_spec", {}).get("altitude_d")
        parts.append(f"least true altitude {fmt(sv.get('min_altitude_m'), 'm', 3)}"
                     + (f" (target {fmt(target, 'm', 3)})" if target is not None else ""))
        parts.append(f"rms altitude error {fmt(sv.get('rms_altitude_error_m'), 'm', 3)}")
        parts.append(f"rms cross-track {fmt(sv.get('rms_cross_track_m'), 'm', 3)}")
    elif status in ("ok", "incomplete") and s.get("final"):
        ts = s.get("settle_time_s")
        if ts is not None:
            parts.append(f"converged at t = {fmt(ts, 's')} (|x_F|, |z_F| < 0.1 m to the end)")
        elif status == "ok":                       # incomplete already says it in its reason
            parts.append("not converged (|x_F|, |z_F| not within 0.1 m to the end)")
        parts.append(f"final z_F = {fmt(s['final'].get('z_F'), 'm', 3)}")
        if s.get("min_altitude_m") is not None and s.get("rms_altitude_error_m") is not None:
            parts.append(f"least true altitude {fmt(s['min_altitude_m'], 'm', 3)}, rms altitude error "
                         f"{fmt(s['rms_altitude_error_m'], 'm', 3)}")
    evs = [e for e in s.get("events", ()) if e.get("event") not in ("collision",)]
    if evs:
        parts.append(f"{len(evs)} event(s), first {evs[0]['event']} at t = {fmt(evs[0]['time_s'], 's')}")
    tail = f"; results in {out}/" if out is not None else ""
    return head + ("; " + "; ".join(p for p in parts if p) if parts else "") + tail
