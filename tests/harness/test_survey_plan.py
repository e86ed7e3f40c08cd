"""auvbf survey --grid: a ready scenario from a grid (issue 29 item 8), and the survey's refusals."""
import json
import math
import tomllib

import pytest

from auvcore.grid import read_grid
from harness.cli import main
from harness.scenario import SCENARIO_DIR, load_scenario
from harness.survey import DIVE_ANGLE_DEG, LENGTH_MIN, SurveyError, lawnmower, read_survey

GRID = SCENARIO_DIR.parent / "grids" / "jacksboro.asc"
PLAN = ["survey", "--grid", str(GRID), "--origin", "90,100", "--length", "600", "--lines", "4", "--spacing", "50"]


def _one_error_line(capsys, needle):
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err and needle in err, err
    return err


def test_the_planned_scenario_is_survey_measured_with_the_grid_the_start_and_t_end(tmp_path, capsys):
    out = tmp_path / "my-survey.toml"
    assert main(PLAN + ["--out", str(out)]) == 0
    cap = capsys.readouterr()
    assert f"auvbf simulate {out}" in cap.out
    # t_end's margin carries the vehicle 180 m past the last line's end (north 90), off the grid's south edge: said
    assert "flies on about 180 m (t_end's margin) to north -89.68, east 250.00 m, off the grid" in cap.err
    sc, ref = load_scenario(out), load_scenario("survey-measured")
    g = read_grid(str(GRID))
    # the start: the run-in's first waypoint (north 40, east 100), 8 m (altitude_d) above the grid there
    assert (sc.plant.x0, sc.plant.y0, sc.plant.psi0) == (40.0, 100.0, 0.0)
    assert sc.plant.z0 == pytest.approx(g.z(40.0, 100.0) - 8.0, abs=5e-4)
    # the same survey as the shipped one (auvbf survey --origin 90,100 ... made it)
    shipped = read_survey(SCENARIO_DIR.parent / "surveys" / "jacksboro-4x600.csv")
    mine = read_survey(tmp_path / "my-survey-waypoints.csv")
    assert mine.lines == shipped.lines
    assert max(math.dist(a, b) for a, b in zip(mine.points, shipped.points)) < 1e-3
    # t_end: the track's 2685.3 m at u_d 1.5 m/s x 1.05 + 30 s, up to 10 s; the hand-set 1900 s within 1 %
    assert sc.t_end == 1910.0 and sc.t_end == pytest.approx(ref.t_end, rel=0.01)
    # everything else is the template's, value for value
    a, b = tomllib.loads(out.read_text()), tomllib.loads((SCENARIO_DIR / "survey-measured.toml").read_text())
    for table in ("plant", "heading", "controller"):
        diff = {k for k in b[table] if a[table].get(k) != b[table][k]}
        assert diff <= {"bottom", "x0", "y0", "z0", "psi0", "waypoints"}, (table, diff)
    assert pathlib_same(sc.plant.bottom, GRID)


def pathlib_same(a, b):
    import pathlib
    return pathlib.Path(a).resolve() == pathlib.Path(b).resolve()


def test_the_planned_scenario_runs_through_the_fmus(tmp_path, fmu_dir):
    out = tmp_path / "short.toml"
    assert main(PLAN + ["--lines", "2", "--length", "100", "--out", str(out)]) == 0
    text = out.read_text()
    t_end_line = next(ln for ln in text.splitlines() if ln.startswith("t_end"))
    out.write_text(text.replace(t_end_line, "t_end = 20.0"))     # a short run: the start and the first metres
    run = tmp_path / "run"
    assert main(["simulate", str(out), "--out", str(run), "--fmu-dir", str(fmu_dir), "--no-plots"]) == 0
    s = json.loads((run / "summary.json").read_text())
    # 20 s of a two-line survey: it runs to t_end clear of the seabed, and the status says the lines were not
    # flown (EQUATIONS 24.5: coverage below the required 0.9 is incomplete, exit code 0)
    assert s["status"] == "incomplete" and "coverage" in s["reason"] and s["t_end"] == pytest.approx(20.0)
    assert s["mission"]["reached_t_end"] and not s["mission"]["collision"] and s["min_altitude_m"] > 4.0


def test_a_start_from_the_surface_needs_the_run_in_to_descend_at_the_dive_angle(tmp_path, capsys):
    out = tmp_path / "s.toml"
    assert main(PLAN + ["--out", str(out), "--start", "surface"]) == 2
    g = read_grid(str(GRID))
    need = (g.z(40.0, 100.0) - 8.0) / math.tan(math.radians(DIVE_ANGLE_DEG))      # 97.1 m
    err = _one_error_line(capsys, f"at least {need:.1f} m, not 50 m")
    assert "--run-in" in err and list(tmp_path.iterdir()) == []
    # the run-in the message asks for is enough
    k = int(err.split("--run-in ")[1].split()[0])
    assert main(PLAN + ["--out", str(out), "--start", "surface", "--run-in", str(k), "--origin", "140,100"]) == 0
    sc = load_scenario(out)
    assert sc.plant.z0 == 0.0
    assert "NOT known to fly" in out.read_text() and "mission phases" in out.read_text()


@pytest.mark.parametrize("args, needle", [
    (["--length", "800"], "survey line 1's end at north 890.00, east 100.00 m is outside the grid"),
    (["--origin", "90,400"], "the turn after line 2"),
    (["--origin=-10,100"], "the run-in start at north -60.00"),
    (["--length", "0.001"], f"below the shortest line, {LENGTH_MIN:g} m"),
    (["--lines", "0"], "lines = 0"),
])
def test_a_plan_that_does_not_fit_is_one_line_exit_2_and_nothing_written(tmp_path, capsys, args, needle):
    rc = main(PLAN + args + ["--out", str(tmp_path / "x.toml")])
    assert rc == 2
    err = _one_error_line(capsys, needle)
    if "outside" in needle:
        assert "spans north 0.00..783.88 m, east 0.00..480.12 m" in err
    assert list(tmp_path.iterdir()) == []


def test_a_width_below_one_spacing_and_a_tiny_length_are_refused():
    with pytest.raises(SurveyError, match="width = 40.0 m is below one line spacing"):
        lawnmower(100.0, 50.0, width=40.0)
    with pytest.raises(SurveyError, match="length = 0.001 m"):
        lawnmower(0.001, 50.0, lines=2)
    assert len(lawnmower(100.0, 50.0, width=50.0).survey_lines()) == 2
    assert len(lawnmower(LENGTH_MIN, 50.0, lines=1).survey_lines()) == 1


def test_grid_needs_a_toml_out(tmp_path, capsys):
    assert main(PLAN + ["--out", str(tmp_path / "x.csv")]) == 2
    _one_error_line(capsys, "--out NAME.toml")
    assert list(tmp_path.iterdir()) == []


def test_a_grid_kept_in_utm_is_refused_naming_the_autopilots_position_range(tmp_path, capsys):
    """auvbf grid --keep-origin keeps UTM northings (millions of metres), beyond the FMUs' |x| <= 1e6 m inputs:
    the plan says so before anything is written, not the heading FMU at initialisation."""
    rows = "\n".join(" ".join("-30" for _ in range(20)) for _ in range(20))
    g = tmp_path / "utm.asc"
    g.write_text(f"ncols 20\nnrows 20\nxllcenter 372000\nyllcenter 5361000\ncellsize 50\n{rows}\n")
    before = sorted(tmp_path.iterdir())
    assert main(["survey", "--grid", str(g), "--origin", "5361100,372300", "--length", "600", "--lines", "3",
                 "--spacing", "50", "--out", str(tmp_path / "x.toml")]) == 2
    _one_error_line(capsys, "beyond the |x|, |y| <= 1e+06 m the heading autopilot's position inputs take")
    assert sorted(tmp_path.iterdir()) == before
