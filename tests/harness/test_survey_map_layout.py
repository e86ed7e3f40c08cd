"""The survey map and its animation as a reader sees them (issue 29 item 11): the legend hides no survey line, no
line number and no track (it sits under the map, outside it), and the figure has no large blank margin."""
import numpy as np
import pytest
from matplotlib import pyplot as plt

from harness.outputs import survey_plots
from harness.survey import lawnmower

SURVEY = lawnmower(600.0, 50.0, lines=4, origin=(90.0, 100.0), run_in=50.0)
NORTH, EAST = np.linspace(0.0, 784.0, 50), np.linspace(0.0, 480.0, 31)
DEPTH = 30.0 + 0.01 * np.add.outer(NORTH, EAST)
GRID = (NORTH, EAST, DEPTH)


def _track():
    pts = np.asarray(SURVEY.points)
    return pts[:, 0], pts[:, 1]


def _check_layout(fig):
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    ax = fig.axes[0]
    ab = ax.get_window_extent(r)
    legends = fig.legends + ([ax.get_legend()] if ax.get_legend() else [])
    assert len(legends) == 1
    lb = legends[0].get_window_extent(r)
    assert lb.y1 <= ab.y0 + 1.0, "the legend overlaps the map"
    texts = [t.get_text() for t in legends[0].get_texts()]
    assert "planned survey lines" in texts and "track flown" in texts
    W = fig.bbox.width
    # the map with its labels and colour bar fill the width: at most 5 % of it blank on either side
    tight = ax.get_tightbbox(r)
    assert tight.x0 / W < 0.05, f"blank left margin {tight.x0 / W:.0%}"
    right = max(a.get_tightbbox(r).x1 for a in fig.axes)
    assert (W - right) / W < 0.05, f"blank right margin {(W - right) / W:.0%}"
    for t in ax.texts:                                  # every line number is inside the axes, none under the legend
        tb = t.get_window_extent(r)
        assert ab.x0 <= tb.x0 and tb.x1 <= ab.x1 and not tb.overlaps(lb)


def test_the_map_legend_is_under_the_map_and_the_map_fills_the_figure(tmp_path, monkeypatch):
    figs = []
    real = survey_plots._save
    monkeypatch.setattr(survey_plots, "_save", lambda fig, p: (_check_layout(fig), figs.append(fig), real(fig, p))[2])
    out = survey_plots.plot_survey_map(tmp_path / "m.png", SURVEY, _track(), GRID, "t")
    assert figs and out.stat().st_size > 10_000
    # before: an 8 x 7 in figure for a map 1.6 times taller than wide left 28 % blank; now the size follows it
    w, h = survey_plots._map_figsize(survey_plots._bounds(GRID, SURVEY, _track()))
    assert h > w and w == pytest.approx(6.0 * (480.0 + 0.0) / 784.0 + 1.9, rel=0.05)


def test_the_animation_has_the_same_layout(tmp_path, monkeypatch):
    seen = []
    real_close = plt.close
    monkeypatch.setattr(plt, "close", lambda fig=None: (seen.append(fig), _check_layout(fig) if fig else None,
                                                        real_close(fig))[2])
    x, y = _track()
    t = np.linspace(0.0, 10.0, len(x))
    cols = {"time": t, "x": x, "y": y, "psi": np.zeros(len(x))}
    out = survey_plots.animate_survey(tmp_path / "a.gif", cols, SURVEY, GRID, "t", frame_dt=5.0)
    assert out.stat().st_size > 1000 and seen
