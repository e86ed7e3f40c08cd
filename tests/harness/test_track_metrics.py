"""summary.json's cross-track metrics (harness.outputs.metrics._track_metrics) for a system with a heading autopilot."""
import numpy as np
import pytest

from harness.outputs.metrics import summarize


def _columns(y_track=None):
    t = np.arange(0.0, 100.05, 0.05)
    cols = {"time": t, "x_F": 0.0 * t, "z_F": 0.0 * t, "X": 5.0 + 0 * t, "M": 0.0 * t, "theta_err": 0.0 * t,
            "u": 1.0 + 0 * t}
    if y_track is not None:
        cols["y_track"] = y_track(t)
    return cols


def test_cross_track_metrics_are_the_last_quarter_and_whole_run_figures():
    # 2 m off for the first half, a 0.3 m sine over the second: the last quarter (t >= 75 s) sees |y| <= 0.3 m
    s = summarize(_columns(lambda t: np.where(t < 50.0, 2.0, 0.3 * np.sin(0.5 * t))), 1.0)
    t = np.arange(0.0, 100.05, 0.05)
    y = np.where(t < 50.0, 2.0, 0.3 * np.sin(0.5 * t))
    assert s["last_quarter_max_abs_cross_track_m"] == pytest.approx(np.max(np.abs(y[t >= 75.0])), abs=1e-15)
    assert 0.29 < s["last_quarter_max_abs_cross_track_m"] <= 0.3
    assert s["max_abs_cross_track_m"] == 2.0
    assert s["rms_cross_track_m"] == pytest.approx(np.sqrt(np.mean(y ** 2)), rel=1e-12)


def test_a_vertical_plane_run_has_no_cross_track_metrics():
    s = summarize(_columns(), 1.0)
    assert not {k for k in s if "cross_track" in k}
