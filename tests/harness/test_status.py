"""A status that tells the truth, the events of a run and the one-line summary (docs/EQUATIONS.md 24.5-24.7).

* The forced collision (scenario collision-slope, the real FMUs): status "collision" at the first step at or
  below the seabed (the row before it is above), the time and the place in summary.json and in the one line,
  exit code 1; the plain-Python loop, which runs on, finds the same contact in its rows.
* A survey whose lines leave the grid is refused before anything runs (exit 2, one line, nothing written).
* mission_status on tables of known content: ok, incomplete (coverage, convergence), aborted, failed.
* The one line: rounded numbers, no "None".
"""
import json

import numpy as np
import pytest

from harness.cli import main
from harness.engines.sampled import run_sampled
from harness.engines.status import COVERAGE_MIN, STATUSES, check_survey_on_grid, first_contact, mission_status
from harness.outputs.summary import summary_line
from harness.scenario import ScenarioError, load_scenario


def test_the_forced_collision_ends_with_status_collision_within_one_step_of_the_contact(fmu_dir, tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["simulate", "collision-slope", "--no-plots", "--out", str(out), "--fmu-dir", str(fmu_dir)]) == 1
    line = capsys.readouterr().out.strip()
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "collision" and s["mission"]["collision"] and not s["mission"]["reached_t_end"]
    rows = np.genfromtxt(out / "results.csv", delimiter=",", names=True)
    a, t = rows["altitude_true"], rows["time"]
    assert a[-1] <= 0.0 < a[-2] and np.all(a[:-1] > 0.0)            # the run ends at the step of the contact
    hit = [e for e in s["events"] if e["event"] == "collision"]
    assert len(hit) == 1 and hit[0]["time_s"] == t[-1] == s["t_end"] == pytest.approx(29.44, abs=0.02)
    assert hit[0]["x"] == rows["x_true"][-1] and hit[0]["z"] == rows["z_true"][-1]
    assert line.startswith("collision-slope: collision") and f"t = {t[-1]:.6g} s" in line and "None" not in line
    # the plain-Python loop has no hook and runs on: its rows give the same first contact
    sc = load_scenario("collision-slope")
    r = run_sampled(sc, sc.step_s, t_end=31.0)
    c = first_contact(r.columns)
    assert c["time_s"] == hit[0]["time_s"] and c["x"] == hit[0]["x"]
    assert mission_status(r.status, r.reason, r.columns, {"settle_time_s": 1.0}, True)["status"] == "collision"


def test_survey_lines_that_leave_the_grid_are_refused_before_the_run(tmp_path, capsys):
    (tmp_path / "lines.csv").write_text("north_m,east_m,line\n40,100,0\n90,100,1\n2000,100,1\n")
    sc = load_scenario("survey-measured").replace(tables={"heading": {"waypoints": str(tmp_path / "lines.csv")}})
    with pytest.raises(ScenarioError, match=r"survey line 1 .* north 2000 m, east 100 m, outside the bottom grid"):
        check_survey_on_grid(sc)
    check_survey_on_grid(load_scenario("survey-measured"))           # the shipped survey lies on its grid
    out = tmp_path / "out"
    assert main(["simulate", "survey-measured", "--set", f"heading.waypoints={tmp_path / 'lines.csv'}",
                 "--no-plots", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "outside the bottom grid" in err and not out.exists()


def _table(n=101, altitude=5.0, abort=None, trips=None):
    t = np.linspace(0.0, 10.0, n)
    cols = {"time": t, "x": t, "z": np.full(n, 30.0), "altitude_true": np.full(n, altitude),
            "x_F": np.zeros(n), "z_F": np.zeros(n)}
    if abort is not None:
        cols["abort"], cols["envelope_trips"] = abort, trips
    return cols


def test_mission_status_on_tables_of_known_content():
    assert STATUSES == ("ok", "failed", "collision", "aborted", "incomplete")
    cols = _table()
    assert mission_status("ok", "", cols, {"settle_time_s": 3.0}, True)["status"] == "ok"
    m = mission_status("ok", "", cols, {"settle_time_s": None}, True)
    assert m["status"] == "incomplete" and "did not converge" in m["reason"]
    assert mission_status("ok", "", cols, {"settle_time_s": None}, False)["status"] == "ok"    # not its mission
    low = {"survey": {}, "survey_coverage": COVERAGE_MIN - 0.01}
    m = mission_status("ok", "", cols, low, False)
    assert m["status"] == "incomplete" and m["mission"]["coverage_min"] == COVERAGE_MIN
    assert f"survey coverage {COVERAGE_MIN - 0.01:.3g} is below" in m["reason"]
    assert mission_status("ok", "", cols, {**low, "survey_coverage": COVERAGE_MIN}, False)["status"] == "ok"
    ab = np.zeros(101)
    ab[40:] = 1.0
    m = mission_status("ok", "", _table(abort=ab, trips=4.0 * ab), {"settle_time_s": 3.0}, True)
    assert m["status"] == "aborted" and "at t = 4 s" in m["reason"] and "(pitch)" in m["reason"]
    assert [(e["event"], e["time_s"]) for e in m["events"]] == [("envelope:pitch", 4.0), ("abort", 4.0)]
    m = mission_status("failed", "FMU fault at t = 2 s", cols, {}, True)
    assert (m["status"], m["reason"], m["mission"]["reached_t_end"]) == ("failed", "FMU fault at t = 2 s", False)


def test_the_one_line_summary_rounds_and_never_prints_none():
    s = {"status": "ok", "wall_s": 3.14159, "settle_time_s": 225.10000000000002, "final": {"z_F": 1.2345e-5},
         "events": []}
    line = summary_line("slope", s, "out/slope")
    assert line == ("slope: ok in 3.14 s wall; converged at t = 225.1 s (|x_F|, |z_F| < 0.1 m to the end); "
                    "final z_F = 1.23e-05 m; results in out/slope/")
    sv = {"status": "incomplete", "reason": "survey coverage 0.5 is below the required 0.9", "wall_s": 54.0,
          "survey": {"min_altitude_m": 4.9213, "rms_altitude_error_m": None, "rms_cross_track_m": 0.2131},
          "survey_coverage": 0.5, "mission": {"coverage_min": 0.9}, "path_spec": {"altitude_d": 8.0},
          "settle_time_s": None, "final": {"z_F": 0.1}, "events": []}
    line = summary_line("survey-measured", sv)
    assert "None" not in line and "rms altitude error n/a" in line and "least true altitude 4.92 m (target 8 m)" in line
    assert line.startswith("survey-measured: incomplete in 54.00 s wall; survey coverage 0.5 is below")


def test_the_mission_figure_draws_altitude_depth_phase_and_events(tmp_path):
    from harness.outputs.events_plot import plot_mission
    ab = np.zeros(101)
    ab[40:] = 1.0
    cols = {**_table(abort=ab, trips=4.0 * ab), "phase": np.minimum(np.arange(101) // 25, 4).astype(float),
            "envelope_active": ab}
    m = mission_status("ok", "", cols, {"settle_time_s": 3.0}, True)
    p = plot_mission(cols, m["events"], tmp_path / "mission.png", "test", target=5.0)
    assert p.stat().st_size > 20_000
