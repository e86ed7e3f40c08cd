"""Survey lines (harness/survey.py, docs/EQUATIONS.md 22): lawnmower geometry, the refusal of an unflyable turn, the
waypoint CSV (round trip through the heading autopilot's own reader, broken files named by file and line), the
scenario's relative waypoint file, the per-line metrics on tracks of known error, the figures and ``auvbf survey``.
"""
import json
import math

import numpy as np
import pytest

from auvcore.paths import ProfileError
from auvcore.spec import check
from fmu_heading.params import HeadingParams, WaypointFileError, read_waypoints, waypoint_list
from harness.cli import main
from harness.outputs.survey_metrics import SETTLE_M, line_samples, survey_metrics
from harness.outputs.survey_plots import (SURVEY_FIGURES, animate_survey, bottom_grid, plot_survey_map,
                                         plot_survey_profile, survey_figures)
from harness.survey import (ARC_STEP_DEG, TURN_MARGIN, Survey, SurveyError, lawnmower, read_survey,
                            scenario_survey, write_waypoints)


def _turns(s):
    """The waypoints of each turn: from a line's end to the next line's start (both included)."""
    lines = s.survey_lines()
    return [np.asarray(s.points[a.last:b.first + 1]) for a, b in zip(lines, lines[1:])]


# ----------------------------------------------------------------------------- geometry

@pytest.mark.parametrize("heading, turn", [(0.0, "right"), (0.0, "left"), (30.0, "right"), (245.0, "left")])
def test_lawnmower_lines_spacing_headings_and_turns(heading, turn):
    L, S, K = 150.0, 80.0, 5
    s = lawnmower(L, S, lines=K, origin=(100.0, -20.0), heading_deg=heading, turn=turn, run_in=40.0,
                  turn_radius_min=25.0)
    lines = s.survey_lines()
    assert [ln.number for ln in lines] == [1, 2, 3, 4, 5]
    chi = math.radians(heading)
    side = 1.0 if turn == "right" else -1.0
    right = (-math.sin(chi), math.cos(chi))
    for k, ln in enumerate(lines):
        assert ln.length == pytest.approx(L, abs=1e-9)
        # along the heading, then back (chi + pi), alternately
        assert math.cos(ln.chi - chi - (math.pi if k % 2 else 0.0)) == pytest.approx(1.0, abs=1e-12)
        # each line is k spacings to the turn side of the first (its start and its end)
        for p in (ln.start, ln.end):
            off = (p[0] - 100.0) * right[0] + (p[1] + 20.0) * right[1]
            assert off == pytest.approx(side * k * S, abs=1e-9)
    assert lines[0].start == (100.0, -20.0)
    # the run-in: 40 m before the first line, along it; the vehicle starts there heading along the line
    n0, e0, psi0 = s.start
    assert math.dist((n0, e0), lines[0].start) == pytest.approx(40.0, abs=1e-9)
    assert math.cos(psi0 - chi) == pytest.approx(1.0, abs=1e-12)
    assert s.lines[0] == 0 and s.lines.count(0) == 1 + (K - 1) * (math.ceil(180.0 / ARC_STEP_DEG) - 1)
    # the turns: semicircles of radius S/2 about the midpoint of the two line ends, segments of <= 10 deg of arc
    for a, b, pts in zip(lines, lines[1:], _turns(s)):
        c = 0.5 * (np.asarray(a.end) + np.asarray(b.start))
        r = np.hypot(*(pts - c).T)
        np.testing.assert_allclose(r, S / 2, atol=1e-9)
        ang = np.unwrap(np.arctan2(pts[:, 1] - c[1], pts[:, 0] - c[0]))
        steps = np.abs(np.diff(ang))
        assert np.all(steps <= math.radians(ARC_STEP_DEG) + 1e-12) and abs(ang[-1] - ang[0]) == pytest.approx(math.pi)
        # the turn bulges forward, past the end of the line it leaves
        fwd = (pts - np.asarray(a.end)) @ np.array([math.cos(a.chi), math.sin(a.chi)])
        assert fwd.min() >= -1e-9 and fwd.max() == pytest.approx(S / 2, abs=1e-9)
    # consecutive waypoints distinct: the autopilot takes them
    assert len(waypoint_list(s.inline(6))) == len(s.points)


def test_width_gives_the_number_of_lines_and_one_line_has_no_turn():
    assert len(lawnmower(100.0, 50.0, width=200.0).survey_lines()) == 5
    assert len(lawnmower(100.0, 50.0, width=199.0).survey_lines()) == 4
    one = lawnmower(100.0, 10.0, lines=1, run_in=0.0, turn_radius_min=25.0)   # no turn: nothing to refuse
    assert one.points == ((0.0, 0.0), (100.0, 0.0)) and one.lines == (1, 1)


@pytest.mark.parametrize("spacing, rmin, text", [
    (60.0, 25.0, "spacing = 60.0 m turns on a radius of spacing/2 = 30 m, below 1.5 x turn_radius_min = 1.5 x 25 m "
                 "= 37.5 m"),
    (40.0, 14.4, "spacing/2 = 20 m, below 1.5 x turn_radius_min = 1.5 x 14.4 m = 21.6 m"),
])
def test_an_unflyable_spacing_is_refused_naming_the_values(spacing, rmin, text):
    with pytest.raises(SurveyError, match=r"at least") as e:
        lawnmower(150.0, spacing, lines=4, turn_radius_min=rmin)
    assert text in str(e.value)
    assert TURN_MARGIN == 1.5
    lawnmower(150.0, 2 * TURN_MARGIN * rmin, lines=4, turn_radius_min=rmin)       # the limit itself is flown


@pytest.mark.parametrize("kw, text", [(dict(length=-1.0, spacing=80.0, lines=2), "length = -1.0"),
                                      (dict(length=100.0, spacing=80.0, lines=0), "lines = 0"),
                                      (dict(length=100.0, spacing=80.0), "neither"),
                                      (dict(length=100.0, spacing=80.0, lines=2, turn="up"), "turn = 'up'")])
def test_bad_survey_values_are_refused(kw, text):
    with pytest.raises(SurveyError, match=text):
        lawnmower(**kw)


# ----------------------------------------------------------------------------- the waypoint file

def test_csv_round_trip_through_the_autopilots_reader(tmp_path):
    s = lawnmower(150.0, 80.0, lines=3, heading_deg=20.0, turn_radius_min=25.0)
    f = write_waypoints(s, tmp_path / "wp.csv")
    back = read_survey(f)
    assert back.lines == s.lines
    np.testing.assert_allclose(back.points, s.points, atol=1e-4)             # written to 0.1 mm
    assert [ln.number for ln in back.survey_lines()] == [1, 2, 3]
    # the heading parameter takes the file name; its track is the file's waypoints
    hp = check(HeadingParams(waypoints=str(f)))
    assert waypoint_list(hp.waypoints) == back.points
    # other headers and no header
    (tmp_path / "a.csv").write_text("x_m,y_m\n0,0\n100,0\n100,80\n")
    (tmp_path / "b.csv").write_text("# comment\nlabel, North (m), East [m]\nA, 0, 0\nB, 100, 0\n")
    (tmp_path / "c.csv").write_text("0,0,0\n10,0,1\n20,0,1\n")
    assert read_waypoints(tmp_path / "a.csv") == (((0.0, 0.0), (100.0, 0.0), (100.0, 80.0)), (0, 0, 0))
    assert read_waypoints(tmp_path / "b.csv")[0] == ((0.0, 0.0), (100.0, 0.0))
    assert read_waypoints(tmp_path / "c.csv") == (((0.0, 0.0), (10.0, 0.0), (20.0, 0.0)), (0, 1, 1))


@pytest.mark.parametrize("text, line, reason", [
    ("north_m,east_m\n0,0\n1,x\n", 3, "east cell 'x' is not a number"),
    ("north_m,east_m\n0,0\n0,0\n", 3, "repeats the previous one"),
    ("north_km,east_km\n0,0\n1,1\n", 1, "is in 'km'"),
    ("depth,east\n0,0\n1,1\n", 1, "must name a north column"),
    ("north,east,line\n0,0,1\n1,1,a\n", 3, "line cell 'a' is not an integer"),
    ("north,east\n0,0\n1\n", 3, "expected at least 2 columns"),
    ("north,east\n0,nan\n1,1\n", 2, "not finite"),
    ("north,east\n0,0\n", 0, "holds 1 waypoint(s)"),
])
def test_a_broken_waypoint_file_is_refused_naming_file_and_line(tmp_path, text, line, reason):
    f = tmp_path / "bad.csv"
    f.write_text(text)
    with pytest.raises(WaypointFileError) as e:
        check(HeadingParams(waypoints=str(f)))
    assert isinstance(e.value, ProfileError)                      # the CLI reports it (exit 2) as a profile's
    where = f"{f}:{line}" if line else f"{f}"
    assert str(e.value).startswith(f"waypoints file {where}: ") and reason in str(e.value)
    with pytest.raises(WaypointFileError, match="cannot be read"):
        read_waypoints(tmp_path / "missing.csv")


def test_a_relative_waypoint_file_is_found_beside_the_scenario(tmp_path):
    s = lawnmower(150.0, 80.0, lines=2, turn_radius_min=25.0)
    write_waypoints(s, tmp_path / "lines.csv")
    (tmp_path / "sv.toml").write_text('[scenario]\nname = "sv"\nsystem = "closed_loop_6dof.toml"\n'
                                      '[plant]\nx0 = -50.0\n[heading]\nwaypoints = "lines.csv"\n[controller]\n')
    from harness.scenario import load_scenario
    sc = load_scenario(tmp_path / "sv.toml")
    assert sc.params("heading").waypoints == str((tmp_path / "lines.csv").resolve())
    assert scenario_survey(sc).lines == s.lines
    inline = sc.replace(tables={"heading": {"waypoints": "0, 0; 100, 0"}})      # an inline list is no file
    assert inline.params("heading").waypoints == "0, 0; 100, 0" and scenario_survey(inline) is None


# ----------------------------------------------------------------------------- per-line metrics

def _flown(s, offset=0.0, ds=0.5):
    """A track along the planned waypoints, ``offset`` m to the right of every segment, sampled every ds m."""
    pts = np.asarray(s.points)
    xs, ys = [], []
    for a, b in zip(pts, pts[1:]):
        d = b - a
        n = max(2, int(np.hypot(*d) / ds))
        u = d / np.hypot(*d)
        f = np.linspace(0.0, 1.0, n, endpoint=False)[:, None]
        p = a + f * d + offset * np.array([-u[1], u[0]])
        xs.append(p[:, 0])
        ys.append(p[:, 1])
    x, y = np.concatenate(xs), np.concatenate(ys)
    return {"time": np.arange(len(x)) * 0.5, "x": x, "y": y, "altitude_true": 8.0 + 0.1 * np.sin(np.arange(len(x)))}


def test_per_line_metrics_of_tracks_of_known_error():
    s = lawnmower(150.0, 80.0, lines=4, turn_radius_min=25.0)
    m = survey_metrics(_flown(s, 0.3), s, target_altitude=8.0)
    sv = m["survey"]
    assert sv["settle_m"] == SETTLE_M == 40.0
    assert [d["line"] for d in sv["lines"]] == [1, 2, 3, 4]
    for d in sv["lines"]:     # to 1e-4 m: the window's last sample is the turn's first, offset from its chord
        assert d["rms_cross_track_m"] == pytest.approx(0.3, abs=1e-4)
        assert d["max_abs_cross_track_m"] == pytest.approx(0.3, abs=1e-4)
        assert d["coverage"] == 1.0 and d["length_m"] == pytest.approx(150.0)
    assert m["survey_rms_cross_track_m"] == pytest.approx(0.3, abs=1e-4)
    # 0.1 sin: least altitude 7.9, rms error 0.1/sqrt(2) along the survey
    assert m["survey_min_altitude_m"] == pytest.approx(7.9, abs=1e-3)
    assert m["survey_rms_altitude_error_m"] == pytest.approx(0.1 / math.sqrt(2), rel=0.02)
    # 1.5 m off: outside the 1 m coverage band, no bin covered; the statistics still count it
    far = survey_metrics(_flown(s, 1.5), s)
    assert far["survey_coverage"] == 0.0 and far["survey_max_abs_cross_track_m"] == pytest.approx(1.5)
    # a track that ends half-way along line 3: line 4 has no samples, line 3 half its bins
    c = _flown(s, 0.0)
    lines = s.survey_lines()
    a3 = (c["x"] - lines[2].start[0]) * math.cos(lines[2].chi) + (c["y"] - lines[2].start[1]) * math.sin(lines[2].chi)
    k3 = np.nonzero((np.arange(len(a3)) > 900) & (np.abs(a3 - 75.0) < 0.3))[0][0]
    part = survey_metrics({k: v[:k3] for k, v in c.items()}, s)["survey"]["lines"]
    assert part[2]["coverage"] == pytest.approx(0.5, abs=0.02) and part[3]["samples"] == 0
    assert part[3]["rms_cross_track_m"] is None
    # the settling distance: an error only within the first 40 m of a line is not counted
    c = _flown(s, 0.0)
    for ln, idx, a, cc in line_samples(s, c["x"], c["y"]):
        c["y"][idx[a < 39.0]] += 2.0 * math.cos(ln.chi)          # 2 m right of a north-going line, left of south
    assert survey_metrics(c, s)["survey_max_abs_cross_track_m"] == pytest.approx(0.0, abs=1e-9)
    assert survey_metrics(c, s, settle_m=0.0)["survey_max_abs_cross_track_m"] == pytest.approx(2.0, abs=1e-6)


def test_the_plant_columns_follow_the_column_rule():
    s = lawnmower(150.0, 80.0, lines=2, turn_radius_min=25.0)
    c = _flown(s, 0.2)
    renamed = {"time": c["time"], "plant.x": c["x"], "plant.y": c["y"], "x": c["x"] * 0.0, "y": c["y"] * 0.0}
    assert survey_metrics(renamed, s)["survey_rms_cross_track_m"] == pytest.approx(0.2, abs=1e-4)


# ----------------------------------------------------------------------------- figures, the CLI

def _grid():
    north, east = np.arange(-100.0, 260.0, 5.0), np.arange(-60.0, 320.0, 4.0)
    n, e = np.meshgrid(north, east, indexing="ij")
    return north, east, 40.0 + 0.05 * e + 3.0 * np.sin(n / 30.0) * np.cos(e / 45.0)


def test_figures_are_written_and_not_empty(tmp_path):
    """The map over a grid this test makes (the plotting functions take arrays; survey_figures reads a grid file
    through auvcore.grid, the grid helper's), the profile, the map animation; and without a grid."""
    s = lawnmower(150.0, 80.0, lines=3, turn_radius_min=25.0)
    c = _flown(s, 0.2)
    figs = [plot_survey_map(tmp_path / SURVEY_FIGURES[0], s, (c["x"], c["y"]), _grid(), "test"),
            plot_survey_profile(tmp_path / SURVEY_FIGURES[1], c, s, 8.0, "test")]
    from PIL import Image
    for p in figs:
        assert p.stat().st_size > 20_000
        im = np.asarray(Image.open(p).convert("L"), float)
        assert im.std() > 10.0                                       # not a blank canvas
    gif = animate_survey(tmp_path / "a.gif", c, s, _grid(), frame_dt=100.0)
    assert Image.open(gif).n_frames >= 5
    # without a grid (a profile bottom): the map has no relief but is drawn
    assert bottom_grid("../profiles/jacksboro.csv") is None and bottom_grid("straight") is None
    figs = survey_figures(c, s, tmp_path / "plain", "test", None, bottom="../profiles/jacksboro.csv")
    assert [p.name for p in figs] == list(SURVEY_FIGURES) and all(p.stat().st_size > 10_000 for p in figs)


def test_auvbf_survey_writes_the_waypoints_and_refuses_an_unflyable_spacing(tmp_path, capsys):
    out = tmp_path / "wp.csv"
    assert main(["survey", "--origin", "10,20", "--length", "150", "--lines", "4", "--spacing", "75",
                 "--heading", "90", "--out", str(out)]) == 0
    assert "start the vehicle at x0 = 10, y0 = -30 m, psi0 = 1.5708 rad" in capsys.readouterr().out
    s = read_survey(out)
    assert s.lines == lawnmower(150.0, 75.0, lines=4, origin=(10.0, 20.0), heading_deg=90.0).lines
    assert main(["survey", "--length", "150", "--lines", "4", "--spacing", "60"]) == 2
    assert "spacing = 60.0 m" in capsys.readouterr().err
    assert main(["survey", "--length", "150", "--lines", "4", "--spacing", "50", "--scenario",
                 "bottom-measured-6dof", "--inline"]) == 0                 # REMUS 100: 14.4 m x 1.5 = 21.6 m <= 25
    assert len(waypoint_list(capsys.readouterr().out.strip())) == 1 + 4 * 2 + 3 * 17
    assert isinstance(Survey((), ()), Survey)
    json.dumps(survey_metrics(_flown(s, 0.1), s))                  # summary.json takes it


def test_auvbf_survey_reads_a_users_file(tmp_path, capsys):
    user = tmp_path / "mine.csv"
    user.write_text("north_m,east_m,line\n-20,0,0\n0,0,1\n100,0,1\n120,40,0\n100,80,2\n0,80,2\n")
    assert main(["survey", "--from", str(user), "--out", str(tmp_path / "w.csv")]) == 0
    out = capsys.readouterr().out
    assert "line 1: waypoints 1-2 (0-based), 100 m at 0 deg" in out and "line 2: waypoints 4-5 (0-based), 100 m at 180 deg" in out
    assert read_survey(tmp_path / "w.csv").points == read_survey(user).points
    user.write_text("north_m,east_m,line\n0,0,1\n10,0,0\n20,0,1\n")
    assert main(["survey", "--from", str(user)]) == 2
    assert "line 1 is labelled on waypoints [0, 2]" in capsys.readouterr().err
    user.write_text("north_m,east_m\n0,0\nfoo,1\n")
    assert main(["survey", "--from", str(user)]) == 2
    assert f"waypoints file {user}:3: north cell 'foo' is not a number" in capsys.readouterr().err


def test_simulate_a_survey_through_the_fmus_writes_the_metrics_and_figures(tmp_path):
    """auvbf simulate on a survey scenario (3 FMUs built by the project's builder; a system file of this test with
    the heading autopilot's x_along read as the bottom follower's x, as the survey system file does): summary.json
    has the per-line metrics, the survey figures are drawn, auvbf animate draws the map view."""
    from harness.engines.system import DEFAULT_SYSTEM
    sysf = (DEFAULT_SYSTEM.parent / "closed_loop_6dof.toml").read_text()
    assert 'from = "plant.x"\nto = "controller.x"' in sysf
    (tmp_path / "sys.toml").write_text(sysf.replace('from = "plant.x"\nto = "controller.x"',
                                                    'from = "heading.x_along"\nto = "controller.x"'))
    assert main(["survey", "--length", "60", "--lines", "2", "--spacing", "75", "--run-in", "30",
                 "--out", str(tmp_path / "lines.csv")]) == 0
    import tomllib
    from harness.scenario import SCENARIO_DIR
    ctrl = tomllib.loads((SCENARIO_DIR / "slope-6dof.toml").read_text())["controller"]   # its bottom follower
    ctrl = {**{k: v for k, v in ctrl.items() if k != "path_smoothing"}, "path": "straight"}
    # its law as before issue 27 (W z_G told, the extended terms of EQUATIONS 26 off): with them this survey's
    # coverage was measured at 0.867, below the 0.9 the survey requires (issue 27's report)
    ctrl = {**{k: v for k, v in ctrl.items() if not k.startswith(("adapt_", "H_W_zG", "H_B_minus_W", "H_M_trim",
                                                                  "W_zG_max", "B_minus_W_max", "M_trim_max",
                                                                  "hidden_", "angle_error_max"))},
            "W_zG_known": 53.4663, "k0": 4.0}                  # and its gains before issue 27 round 3 (EQUATIONS 26.8)
    (tmp_path / "sv.toml").write_text(
        '[scenario]\nname = "survey-test"\nsystem = "sys.toml"\nt_end = 280.0\nstep_s = 0.05\n'
        '[plant]\nvehicle = "auv160"\nactuators = "thrusters"\nthruster_d = 0.25\nx0 = -30.0\nz0 = 0.0\nu0 = 1.0\n'
        'V_c = 0.0\nV_c_east = 0.2\n'
        '[heading]\nwaypoints = "lines.csv"\n[controller]\n'
        + "".join(f"{k} = {json.dumps(v)}\n" for k, v in ctrl.items()))
    out = tmp_path / "out"
    assert main(["simulate", str(tmp_path / "sv.toml"), "--fmu-dir", str(tmp_path / "dist"), "--out", str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "ok" and s["survey_waypoints"] == str((tmp_path / "lines.csv").resolve())
    lines = s["survey"]["lines"]
    assert [d["line"] for d in lines] == [1, 2] and all(d["coverage"] == 1.0 for d in lines)
    # measured: per-line max 0.057 m (line 1, 30 m of run-in) and 0.010 m (line 2)
    assert s["survey_max_abs_cross_track_m"] <= 0.1
    assert set(SURVEY_FIGURES) <= set(s["figures"]) and "plot_error" not in s and "survey_plot_error" not in s
    # the vertical-plane figures are drawn against the controller's x, the distance flown
    from harness.cli import _vertical_plane_columns
    from harness.outputs.results import read_csv
    from harness.scenario import load_scenario
    cols = read_csv(out / "results.csv")
    sc = load_scenario(tmp_path / "sv.toml")
    drawn = _vertical_plane_columns(sc, cols, scenario_survey(sc))
    np.testing.assert_array_equal(drawn["x"], cols["x_along"])
    assert np.min(np.diff(cols["x"])) < 0 < np.min(np.diff(cols["x_along"]))     # line 2 flies south
    assert (out / "track.png").stat().st_size > 10_000
    assert main(["animate", str(out), "--frame-dt", "20"]) == 0
    from PIL import Image
    assert Image.open(out / "animation.gif").n_frames >= 10
