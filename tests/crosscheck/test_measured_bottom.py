"""The measured-bottom scenario through the real FMUs (docs/EQUATIONS.md 16): the FMU pair against the
plain-Python loop, the comparison with the bottom known in advance, the shipped profiles."""
import json
import subprocess
import sys

import numpy as np
import pytest

from auvcore.paths import read_profile
from harness.campaigns.compare import compare, known_bottom
from harness.engines.cosim import run_cosim
from harness.engines.sampled import run_sampled
from harness.scenario import load_scenario

T_END = 40.0      # s: the start from 10 m altitude, the first rise of the transect, the first path_mode 1 lift


def test_fmu_pair_runs_the_measured_path_bit_for_bit_like_the_plain_loop(fmu_dir):
    sc = load_scenario("bottom-measured")
    a = run_cosim(sc, sc.step_s, "gauss-seidel", fmu_dir=fmu_dir, t_end=T_END)
    b = run_sampled(sc, sc.step_s, t_end=T_END)
    assert a.status == b.status == "ok"
    for col in ("z", "theta", "s", "z_p", "bottom_hat", "path_mode", "T1", "altitude_true"):
        np.testing.assert_array_equal(a.columns[col], b.columns[col], err_msg=col)
    at = np.asarray(a.columns["altitude_true"])
    assert at.min() >= sc.controller.min_altitude          # never below the minimum altitude
    assert abs(at[-1] - sc.controller.altitude_d) < 0.5     # at the altitude by 40 s (from 10 m)
    assert set(np.unique(a.columns["path_mode"])) <= {0.0, 1.0, 2.0}


def test_compare_against_the_known_bottom_writes_both_runs_with_altitude_metrics(fmu_dir, tmp_path):
    res = compare("bottom-measured", tmp_path, fmu_dir=fmu_dir, t_end=T_END, against="known")
    assert set(res["controllers"]) == {"measured", "known"}
    assert res["known_path"].endswith("jacksboro.csv")
    for c in res["controllers"].values():
        assert c["status"] == "ok" and c["min_altitude_m"] > 1.5 and c["rms_altitude_error_m"] < 1.0
    assert json.loads((tmp_path / "compare.json").read_text())["against"] == "known"
    assert (tmp_path / "compare.png").stat().st_size > 10_000
    with pytest.raises(ValueError, match="needs a scenario whose controller path is 'measured'"):
        known_bottom(load_scenario("slope-real"))


def test_shipped_profiles_are_what_the_generator_writes_and_are_read_unchanged():
    r = subprocess.run([sys.executable, "docs/make_profiles.py", "--check"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    sc = load_scenario("bottom-measured")                    # the relative name is found beside the scenario
    assert sc.plant.bottom.endswith("harness/profiles/jacksboro.csv")
    pts = read_profile(sc.plant.bottom)                      # header x_m,depth_m, comment lines: no edit needed
    assert len(pts) == 100 and pts[0] == (0.0, 40.0)
    assert max(abs(b[1] - a[1]) / (b[0] - a[0]) for a, b in zip(pts, pts[1:])) < 0.4   # the terrain's own slopes


def test_simulate_writes_the_measured_figure_and_the_summary_metrics_and_animate_draws_it(fmu_dir, tmp_path):
    from harness.outputs.animate import animate_run
    from harness.cli import simulate
    sc = load_scenario("bottom-measured").replace(t_end=30.0)
    s = simulate(sc, "fmu", "gauss-seidel", None, tmp_path / "run", True, fmu_dir)
    assert s["status"] == "ok" and "measured.png" in s["figures"]
    assert s["min_altitude_m"] >= sc.controller.min_altitude
    assert s["rms_altitude_error_m"] is not None and s["max_abs_altitude_error_m"] >= s["rms_altitude_error_m"]
    assert (tmp_path / "run" / "measured.png").stat().st_size > 20_000
    gif = animate_run(tmp_path / "run")
    assert gif.stat().st_size > 10_000
