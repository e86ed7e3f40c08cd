"""A survey over a seabed grid: the grid in the map figure, the bottom under the track, the bottom known in advance
(harness/outputs/survey_plots.py, harness/cli.py: plant_bottom, harness/campaigns/compare.py: track_profile;
docs/EQUATIONS.md 21, 22)."""
import math

import numpy as np
import pytest

from auvcore.grid import read_grid
from harness.campaigns.compare import known_bottom, track_profile
from harness.cli import plant_bottom
from harness.outputs.survey_plots import load_grid
from harness.scenario import SCENARIO_DIR, load_scenario

GRIDS = SCENARIO_DIR.parent / "grids"


def _plane_grid(tmp_path):
    """A tilted plane z = 30 + 0.1 north - 0.05 east as an ESRI ASCII grid (elevations), 2 m cells."""
    n, e = 60, 50
    rows = []
    for i in range(n - 1, -1, -1):                       # ESRI rows run north to south
        rows.append(" ".join(f"{-(30.0 + 0.1 * 2 * i - 0.05 * 2 * j):.6f}" for j in range(e)))
    f = tmp_path / "plane.asc"
    f.write_text(f"ncols {e}\nnrows {n}\nxllcenter 0\nyllcenter 0\ncellsize 2\n" + "\n".join(rows) + "\n")
    return f


def test_load_grid_gives_the_shipped_grid_as_arrays_north_up():
    north, east, depth = load_grid(GRIDS / "jacksboro.asc")
    g = read_grid(str(GRIDS / "jacksboro.asc"))
    assert depth.shape == (len(north), len(east)) == (170, 130)
    assert np.all(np.diff(north) > 0) and np.all(np.diff(east) > 0)
    i, j = 37, 91
    assert depth[i, j] == g.rows[i][j] == pytest.approx(g.z(north[i], east[j]), abs=1e-12)
    assert 20.0 <= depth.min() and depth.max() <= 47.56      # harness/grids/README.md: depth 20.00-47.55 m


def test_track_profile_is_the_grid_under_the_track_in_the_controllers_x(tmp_path):
    grid = _plane_grid(tmp_path)
    s = np.linspace(0.0, 80.0, 801)                      # a quarter circle of radius 50 m flown at 0.1 m per row
    a = s / 50.0
    cols = {"heading.x_along": s + 3.0, "plant.x": 10.0 + 50.0 * np.sin(a), "plant.y": 10.0 + 50.0 * (1 - np.cos(a))}
    out = track_profile(cols, str(grid), "auto", tmp_path / "known.csv", "heading.x_along")
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    assert data[0, 0] == 3.0 and data[-1, 0] == 83.0 and np.all(np.diff(data[:, 0]) == 1.0)
    aa = (data[:, 0] - 3.0) / 50.0
    n, e = 10.0 + 50.0 * np.sin(aa), 10.0 + 50.0 * (1 - np.cos(aa))
    # linear interpolation of the track between rows 0.1 m apart on a 50 m circle: chord error 2.5e-5 m
    np.testing.assert_allclose(data[:, 1], 30.0 + 0.1 * n - 0.05 * e, atol=1e-4)
    assert not list(tmp_path.glob("*.tmp*"))


def test_track_profile_refuses_a_run_that_covers_no_distance(tmp_path):
    grid = _plane_grid(tmp_path)
    cols = {"x_along": np.zeros(5), "x": np.zeros(5), "y": np.zeros(5)}
    with pytest.raises(ValueError, match="covers no distance"):
        track_profile(cols, str(grid), "auto", tmp_path / "k.csv", "x_along")
    assert not (tmp_path / "k.csv").exists()


def test_plant_bottom_along_the_distance_flown_is_the_grid_under_the_recorded_track(tmp_path):
    grid = _plane_grid(tmp_path)
    sc = load_scenario("survey-measured").replace(plant={"bottom": str(grid)})
    s = np.array([0.0, 10.0, 20.0, 20.0, 30.0])          # a repeated distance (a held row) is skipped
    cols = {"x": np.array([5.0, 15.0, 20.0, 20.0, 20.0]), "y": np.array([5.0, 5.0, 10.0, 10.0, 20.0])}
    b = plant_bottom(sc.plant, cols, along=s)
    for si, (n, e) in ((0.0, (5, 5)), (10.0, (15, 5)), (25.0, (20, 15)), (30.0, (20, 20))):
        assert b.zfun(si)[0] == pytest.approx(30.0 + 0.1 * n - 0.05 * e, abs=1e-9)
    assert plant_bottom(sc.plant, cols) is None           # north does not only increase: no profile in x


def test_the_known_bottom_of_a_grid_scenario_is_made_from_the_run_not_from_the_file():
    sc = load_scenario("survey-measured")
    with pytest.raises(ValueError, match="seabed grid.*track_profile"):
        known_bottom(sc)
