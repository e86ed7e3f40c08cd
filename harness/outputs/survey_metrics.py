"""Per-line metrics of a survey run (docs/EQUATIONS.md 22.4): cross-track error and coverage on each survey line,
the altitude along the survey.

The cross-track error here is computed from the plant's own x, y (columns ``plant.x``/``x``, ``plant.y``/``y``: a
repeated output name is recorded as ``role.name``, harness/engines/cosim.py) against each survey line of
:class:`harness.survey.Survey`, independently of the heading autopilot's ``y_track`` (which is relative to the
segment it follows).  Line j's samples are the run's samples from the first one after line j - 1's where the
vehicle is past line j's start (along-track a >= 0) and within half the distance to the neighbouring lines
(|cross| < ``window``), up to the first where it is past the line's end (a >= length).  Of these, the
**straight part** is a in [settle_m, length]: the first ``settle_m`` (SETTLE_M = 40 m, the settling distance after
a turn measured in EQUATIONS 22.4) are left out of the cross-track statistics.
"""
import math

import numpy as np

from harness.outputs.metrics import ALTITUDE_BAND_M, _altitude_metrics, _f

__all__ = ["survey_metrics", "line_samples", "plant_column", "SETTLE_M", "COVER_BAND_M", "COVER_BIN_M"]

#: Distance (m) from a line's start left out of its cross-track statistics: the settling after the turn
#: (EQUATIONS 22.4).
SETTLE_M = 40.0
#: A 1 m bin of a line is covered when a sample of the line's window lies in it within this cross-track band (m).
COVER_BAND_M = 1.0
COVER_BIN_M = 1.0


def plant_column(columns, name):
    """The plant's output ``name``: ``plant.<name>`` when the name was repeated, else ``<name>``."""
    c = columns.get(f"plant.{name}")
    return np.asarray(columns[name] if c is None else c, dtype=float)


def _frame(line, x, y):
    """Along-track a and cross-track c (m, > 0 right) of (x, y) on the survey line (EQUATIONS 18.1)."""
    c, s = math.cos(line.chi), math.sin(line.chi)
    dx, dy = x - line.start[0], y - line.start[1]
    return dx * c + dy * s, -dx * s + dy * c


def line_samples(survey, x, y, window=None):
    """For each survey line, ``(line, index array of its samples, along a, cross c)`` in the order flown.

    ``window``: the cross-track half-width (m) that assigns a sample to a line; default half the smallest
    distance between the lines' starts (the spacing / 2), 50 m for a single line.
    """
    lines = survey.survey_lines()
    if window is None:
        gaps = [math.dist(a.start, b.end) for a, b in zip(lines, lines[1:])]
        window = 0.5 * min(gaps) if gaps else 50.0
    out, k0 = [], 0
    for ln in lines:
        a, c = _frame(ln, x, y)
        idx = np.array([], dtype=int)
        inside = np.nonzero((np.arange(len(x)) >= k0) & (a >= 0.0) & (np.abs(c) < window))[0]
        if len(inside):
            first = inside[0]
            past = np.nonzero((np.arange(len(x)) > first) & (a >= ln.length))[0]
            last = past[0] if len(past) else len(x) - 1
            idx = np.arange(first, last + 1)
            k0 = last
        out.append((ln, idx, a[idx], c[idx]))
    return out


def survey_metrics(columns, survey, target_altitude=None, settle_m=SETTLE_M):
    """Metrics of a survey run for summary.json (EQUATIONS 22.4).

    Returns ``{"survey": {...}}`` with, per line (``lines``: number, length_m, samples, rms_cross_track_m,
    max_abs_cross_track_m over the straight part a >= settle_m, coverage = the fraction of the line's 1 m bins
    flown within COVER_BAND_M, min_altitude_m), and over all lines the same (``rms_cross_track_m``,
    ``max_abs_cross_track_m``, ``coverage``), ``settle_m``, and along the survey (from the start of the first
    line to the end of the last) the altitude metrics of :func:`harness.outputs.metrics._altitude_metrics`
    (``min_altitude_m``; with ``target_altitude`` ``rms_altitude_error_m`` and ``max_abs_altitude_error_m`` from
    the first entry into the 1 m band); and the flat keys ``survey_rms_cross_track_m``,
    ``survey_max_abs_cross_track_m``, ``survey_coverage``, ``survey_min_altitude_m``,
    ``survey_rms_altitude_error_m``.
    """
    x, y = plant_column(columns, "x"), plant_column(columns, "y")
    alt = columns.get("plant.altitude_true", columns.get("altitude_true"))
    per, all_c, covered, total = [], [], 0, 0
    span = []
    for ln, idx, a, c in line_samples(survey, x, y):
        straight = (a >= settle_m) & (a <= ln.length)
        cs = c[straight]
        nbins = max(1, int(math.ceil(ln.length / COVER_BIN_M)))
        ok = (np.abs(c) <= COVER_BAND_M) & (a >= 0.0) & (a < ln.length)
        bins = np.unique(np.floor(a[ok] / COVER_BIN_M).astype(int)) if ok.any() else np.array([], int)
        covered += len(bins)
        total += nbins
        d = {"line": ln.number, "length_m": _f(ln.length), "heading_deg": _f(math.degrees(ln.chi) % 360.0),
             "samples": int(len(idx)),
             "rms_cross_track_m": _f(np.sqrt(np.mean(cs ** 2))) if len(cs) else None,
             "max_abs_cross_track_m": _f(np.max(np.abs(cs))) if len(cs) else None,
             "coverage": _f(len(bins) / nbins)}
        if alt is not None and len(idx):
            a_line = np.asarray(alt, dtype=float)[idx]
            d["min_altitude_m"] = _f(np.nanmin(a_line)) if np.isfinite(a_line).any() else None
        per.append(d)
        all_c.append(cs)
        if len(idx):
            span.append(idx)
    cs = np.concatenate(all_c) if all_c else np.array([])
    out = {"settle_m": settle_m, "cover_band_m": COVER_BAND_M, "lines": per,
           "rms_cross_track_m": _f(np.sqrt(np.mean(cs ** 2))) if len(cs) else None,
           "max_abs_cross_track_m": _f(np.max(np.abs(cs))) if len(cs) else None,
           "coverage": _f(covered / total) if total else None}
    if alt is not None and span:
        k0, k1 = span[0][0], span[-1][-1]
        out.update(_altitude_metrics({"altitude_true": np.asarray(alt, dtype=float)[k0:k1 + 1]}, target_altitude))
        out["altitude_band_m"] = ALTITUDE_BAND_M
    flat = {f"survey_{k}": out.get(k) for k in ("rms_cross_track_m", "max_abs_cross_track_m", "coverage",
                                                "min_altitude_m", "rms_altitude_error_m")}
    return {"survey": out, **flat}
