"""Figures of harness.outputs.plots drawn from real short runs: files, sizes, content, no open figures."""
import math
import pathlib
import sys

import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2]))

import matplotlib  # noqa: E402
import matplotlib.image  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402

from fmu_controller.params import THETA_NAMES  # noqa: E402
from harness.outputs import plots  # noqa: E402
from harness.engines.monolithic import controller_path, simulate_monolithic, true_theta  # noqa: E402
from harness.engines.sampled import run_sampled  # noqa: E402
from harness.scenario import load_scenario  # noqa: E402

T_END = 20.0
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
#: Expected (width, height) in pixels of each figure of plot_run (figsize x DPI).
RUN_SIZES = {"track.png": (1080, 576), "velocities.png": (960, 840), "controls.png": (960, 720),
             "errors.png": (960, 960), "estimates.png": (1440, 1176), "overview.png": (1320, 900)}


@pytest.fixture(scope="module")
def slope():
    sc = load_scenario("slope")
    return sc, run_sampled(sc, 0.01, t_end=T_END).columns


@pytest.fixture(scope="module")
def sine():
    sc = load_scenario("sine")
    return sc, run_sampled(sc, 0.01, t_end=T_END).columns


@pytest.fixture(autouse=True)
def no_show(monkeypatch):
    """plt.show() must never be called (headless figures only)."""
    def refuse(*a, **k):
        raise AssertionError("plt.show() called")
    monkeypatch.setattr(plt, "show", refuse)
    plt.close("all")
    yield


def check_png(path, size=None, min_px=(300, 200), max_px=(2400, 2000)):
    """A readable, non-blank PNG; returns its (width, height)."""
    path = pathlib.Path(path)
    assert path.is_file(), path
    with open(path, "rb") as fh:
        assert fh.read(8) == PNG_MAGIC, f"{path} is not a PNG"
    img = matplotlib.image.imread(path)
    h, w = img.shape[:2]
    if size is not None:
        ew, eh = size
        assert abs(w - ew) <= 0.05 * ew and abs(h - eh) <= 0.05 * eh, (path.name, (w, h), size)
    assert min_px[0] <= w <= max_px[0] and min_px[1] <= h <= max_px[1], (path.name, (w, h))
    rgb = img[..., :3]
    assert float(rgb.std()) > 0.05, f"{path.name} looks blank (pixel std {rgb.std():.4f})"
    # Not just a frame: a fair share of the pixels are ink (not white).
    ink = float(np.mean(rgb.min(axis=-1) < 0.9))
    assert ink > 0.01, f"{path.name} has almost no ink ({ink:.4f})"
    return w, h


def test_module_contract():
    assert matplotlib.get_backend().lower() == "agg"
    for name in ("plot_run", "plot_comparison", "plot_convergence"):
        assert name in plots.__all__
        assert callable(getattr(plots, name))
        assert "Parameters" in getattr(plots, name).__doc__
    assert plots.RUN_FIGURES == tuple(RUN_SIZES)


def test_plot_run_slope(slope, tmp_path):
    sc, cols = slope
    files = plots.plot_run(cols, controller_path(sc.controller), tmp_path / "slope", title="slope")
    assert plt.get_fignums() == []
    assert [f.name for f in files] == list(RUN_SIZES)
    assert all(isinstance(f, pathlib.Path) and f.parent == tmp_path / "slope" for f in files)
    for f in files:
        check_png(f, RUN_SIZES[f.name])


def test_plot_run_sine_with_reference(sine, tmp_path):
    sc, cols = sine
    ref = simulate_monolithic(sc.plant, sc.controller, T_END).columns
    assert "V3" in ref
    files = plots.plot_run(cols, controller_path(sc.controller), tmp_path / "sine", title="sine",
                           reference=ref, true_theta=true_theta(sc.plant))
    assert plt.get_fignums() == []
    assert [f.name for f in files] == list(RUN_SIZES)
    for f in files:
        check_png(f, RUN_SIZES[f.name])
    # The monolithic columns are a valid run on their own (V3 drawn on errors.png).
    files = plots.plot_run(ref, controller_path(sc.controller), tmp_path / "mono")
    assert plt.get_fignums() == []
    for f in files:
        check_png(f, RUN_SIZES[f.name])


def test_plot_run_missing_column_names_it(slope, tmp_path):
    sc, cols = slope
    partial = {k: v for k, v in cols.items() if k != "z_F"}
    with pytest.raises(KeyError, match="z_F"):
        plots.plot_run(partial, controller_path(sc.controller), tmp_path)
    assert plt.get_fignums() == []


def test_plot_comparison_step_sizes_with_a_diverged_run(slope, tmp_path):
    sc, cols = slope
    runs = {"h = 0.01 s": cols,
            "h = 0.02 s": run_sampled(sc, 0.02, t_end=T_END).columns,
            "jacobi h = 0.01 s": run_sampled(sc, 0.01, master="jacobi", t_end=T_END).columns,
            # h = 0.04 s diverges in the slope start-up: the figure must still be drawn.
            "h = 0.04 s": run_sampled(sc, 0.04, t_end=T_END).columns}
    assert not np.isfinite(runs["h = 0.04 s"]["M"]).all()
    out = plots.plot_comparison(runs, controller_path(sc.controller), tmp_path / "cmp" / "steps.png",
                                title="slope: step sizes")
    assert plt.get_fignums() == []
    assert pathlib.Path(out) == tmp_path / "cmp" / "steps.png"
    check_png(out, (1200, 1080))


def test_plot_comparison_sine(sine, tmp_path):
    sc, cols = sine
    runs = {"gauss-seidel": cols, "jacobi": run_sampled(sc, 0.01, master="jacobi", t_end=T_END).columns}
    out = plots.plot_comparison(runs, controller_path(sc.controller), tmp_path / "sine.png")
    assert plt.get_fignums() == []
    check_png(out, (1200, 1080))
    with pytest.raises(ValueError):
        plots.plot_comparison({}, controller_path(sc.controller), tmp_path / "empty.png")
    assert plt.get_fignums() == []


def test_plot_convergence(slope, sine, tmp_path):
    # Rows as a step-size study writes them: max |z_F(h) - z_F(h_ref)| on the common times.
    rows = []
    h_ref = 0.0025
    for sc, _ in (slope, sine):
        for master in ("gauss-seidel", "jacobi"):
            ref = run_sampled(sc, h_ref, master=master, t_end=5.0).columns["z_F"]
            for h in (0.02, 0.01, 0.005):
                zf = run_sampled(sc, h, master=master, t_end=5.0).columns["z_F"]
                stride = int(round(h / h_ref))
                d = float(np.max(np.abs(zf - ref[::stride])))
                rows.append({"step_s": h, "master": f"{sc.name} {master}", "max_dz_F_m": d})
    rows.append({"step_s": 0.005, "master": "slope gauss-seidel", "max_dz_F_m": 0.0})  # not on log axes
    rows.append({"step_s": 0.04, "master": "slope jacobi", "max_dz_F_m": math.nan})   # diverged
    assert any(r["max_dz_F_m"] > 0 for r in rows)
    out = plots.plot_convergence(rows, tmp_path / "conv" / "convergence.png")
    assert plt.get_fignums() == []
    check_png(out, (840, 600))
    # Synthetic first-order data and a table with nothing plottable still give a figure.
    synth = [{"step_s": h, "master": "gauss-seidel", "max_dz_F_m": 0.3 * h} for h in (0.04, 0.02, 0.01)]
    check_png(plots.plot_convergence(synth, tmp_path / "synth.png"), (840, 600))
    empty = plots.plot_convergence([{"step_s": 0.01, "master": "x", "max_dz_F_m": 0.0}],
                                   tmp_path / "empty.png")
    assert plt.get_fignums() == []
    check_png(empty, (840, 600))


def test_estimate_columns_are_all_drawn(slope, tmp_path):
    sc, cols = slope
    assert len(THETA_NAMES) == 13
    with pytest.raises(KeyError, match=THETA_NAMES[-1] + "_hat"):
        plots.plot_run({k: v for k, v in cols.items() if k != THETA_NAMES[-1] + "_hat"},
                       controller_path(sc.controller), tmp_path)
    assert plt.get_fignums() == []


def test_comparison_draws_applied_force_and_torque_solid_and_commands_dashed_when_limited(tmp_path, monkeypatch):
    """With the thrusters (slope-real) the applied X, M differ from the commands: both are drawn."""
    import harness.outputs.plots as plots
    from harness.engines.sampled import run_sampled
    from harness.scenario import load_scenario
    r = run_sampled(load_scenario("slope-real"), 0.05, t_end=10.0)
    seen = {}
    real_save = plots._save

    def keep(fig, out_path):
        seen["titles"] = [ax.get_title() for ax in fig.axes]
        seen["labels"] = [ln.get_label() for ax in fig.axes for ln in ax.get_lines()]
        return real_save(fig, out_path)
    monkeypatch.setattr(plots, "_save", keep)
    out = plots.plot_comparison({"slope-real": r.columns}, __import__("auvcore.paths").paths.slope_path(8.0),
                                tmp_path / "c.png")
    assert out.stat().st_size > 10_000
    assert "pitch torque M: applied (solid), commanded (dashed)" in seen["titles"]
    assert "surge force X: applied (solid), commanded (dashed)" in seen["titles"]
    assert {"slope-real, applied", "slope-real, commanded"} <= set(seen["labels"])
    # without limits (the paper's scenario) the figure is as before: three panels, the command only
    r2 = run_sampled(load_scenario("slope"), 0.01, t_end=2.0)
    plots.plot_comparison({"slope": r2.columns}, __import__("auvcore.paths").paths.slope_path(2.0), tmp_path / "d.png")
    assert len([t for t in seen["titles"] if t]) == 3 and "pitch torque M" in seen["titles"]
