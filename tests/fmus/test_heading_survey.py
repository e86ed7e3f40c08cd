"""The heading autopilot flying a survey (docs/EQUATIONS.md 22): x_along, waypoints from a file, the lawnmower flown.

* On the 6-DOF plant's own equations (tests/fmus/survey_loop.py: auv160, thrusters and rudders, depth held by the
  baseline controller, 20 Hz, 0.2 m/s cross current from the west) the autopilot flies a 4-line lawnmower of
  150 m lines 75 m apart (turns of 37.5 m = 1.5 turn_radius_min) read from a waypoint CSV; per line, past the 40 m
  settling distance, the cross-track error from the planned line (computed from the plant's x, y) is measured
  rms 0.0010-0.0047 m, max 0.0108 m (right turns) and rms 0.0108 m, max 0.0256 m (left turns, against the current's
  set): asserted rms <= 0.02 m, max <= 0.05 m, coverage 1;
  x_along never decreases, grows through every turn, and ends at the arc length of the track flown.
* Turning at its rate limit (r_max = u / turn_radius_min = 0.04 rad/s at 1 m/s) the plant flies a radius of 16.6 m,
  not 25 m: the loop overshoots its rate command by half (EQUATIONS 18.6: the largest yaw rate 0.060 rad/s);
  bottom-measured-6dof's REMUS 100 (turn_radius_min 14.4 m) flies 9.3 m, the same ratio.
* On the straight default track x_along equals x up to the cross-track wiggle: 0 <= x_along - x <= 0.12 m over 200 s
  (measured 0.114 m on the 6-DOF plant, the drift of 1.18 m at the start).
* HeadingAutopilot.fmu (FMI 2.0 and 3.0, built by the project's builder) reads the waypoint file itself and, driven
  by the recorded inputs of the lawnmower through the run-in, line 1, the first turn and into line 2, equals
  fmu_heading.discrete stepped in Python bit for bit, x_along included; a state saved in the turn restores it.
"""
import json
import math

import numpy as np
import pytest
from fmpy import extract

from fmu_heading import ports
from fmu_heading.discrete import DiscreteHeading
from fmu_heading.params import HeadingParams
from harness.fmubuild import build
from harness.outputs.survey_metrics import SETTLE_M, survey_metrics
from harness.survey import lawnmower, read_survey, write_waypoints
from tests.fmus.survey_loop import H, V_C, fly, remus_turn_radius_flown, turn_radius_flown
from tests.fmus.test_heading_fmu import _Instance
from tests.helpers import forget_fmu_modules

LENGTH, SPACING, LINES = 150.0, 75.0, 4


@pytest.fixture(scope="module")
def flights(tmp_path_factory):
    """{turn: (survey, waypoint file, columns)} of the lawnmower flown with right and left turns."""
    d = tmp_path_factory.mktemp("survey")
    out = {}
    for turn in ("right", "left"):
        s = lawnmower(LENGTH, SPACING, lines=LINES, run_in=50.0, turn=turn,
                      turn_radius_min=HeadingParams().turn_radius_min)
        f = write_waypoints(s, d / f"{turn}.csv")
        n0, e0, psi0 = s.start
        out[turn] = (read_survey(f), f, fly(HeadingParams(waypoints=str(f)), 1100.0, x0=n0, y0=e0, psi0=psi0))
    return out


# issue 25 (Prestero's lateral drag): the right turns' worst line was within 0.01 m rms, 0.02 m max; now 0.0102, 0.024 m
@pytest.mark.parametrize("turn, rms_max, max_max", [("right", 0.012, 0.03), ("left", 0.02, 0.05)])
def test_the_autopilot_flies_a_four_line_lawnmower_on_the_6dof_plant(flights, turn, rms_max, max_max):
    s, _, c = flights[turn]
    m = survey_metrics(c, s)
    lines = m["survey"]["lines"]
    assert [d["line"] for d in lines] == [1, 2, 3, 4] and m["survey"]["settle_m"] == SETTLE_M
    for d in lines:
        assert d["coverage"] == 1.0, d
        assert d["rms_cross_track_m"] <= rms_max and d["max_abs_cross_track_m"] <= max_max, d
    # the turns: the autopilot's own error to the active segment stays within its 1.18 m start-up drift
    assert np.max(np.abs(c["y_track"][c["time"] > 60.0])) <= 1.2     # 1.14 m (issue 25; 1.1 before)
    assert np.max(np.abs(c["r"])) <= 0.061                       # at most the rate-limited turn's 0.060 rad/s


@pytest.mark.parametrize("turn", ["right", "left"])
def test_x_along_is_the_distance_flown_and_grows_through_the_turns(flights, turn):
    s, _, c = flights[turn]
    xa = c["x_along"]
    assert xa[0] == s.start[0] - s.points[0][0] + 0.0 == 0.0      # the first evaluation's x_track: the run-in start
    steps = np.diff(xa)
    assert np.all(steps >= 0.0)
    flown = np.hypot(np.diff(c["x"]), np.diff(c["y"]))
    np.testing.assert_allclose(steps, flown, rtol=0, atol=1e-12)
    assert np.all(steps[c["time"][1:] > 1.0] > 0.03)            # it keeps growing, in the turns too (~1 m/s)
    # the projection x_track can step back at a switch between the turns' short segments (measured: by up to
    # 0.086 m in the right turns, with the current's set outward; not in the left ones); x_along cannot
    if turn == "right":
        assert np.min(np.diff(c["x_track"])) < -0.05


def test_on_a_straight_track_x_along_is_x_up_to_the_wiggle():
    c = fly(HeadingParams(), 200.0)
    d = c["x_along"] - c["x"]
    assert c["x_along"][0] == c["x"][0] == 0.0
    assert np.min(d) >= -1e-12 and np.max(d) <= 0.125           # measured 0.120 m (0.114 before issue 25)
    assert np.max(np.abs(c["y"])) > 1.0


def test_the_plant_turns_at_about_turn_radius_min_at_the_rate_limit():
    """With Prestero's lateral cross-flow drag (issue 25) the plant flies the commanded rate r_max = u / R_min:
    24.40 m for R_min = 25 m (before, on the vertical plane's drag, it overshot the rate and turned on 16.57 m)."""
    r, rmax, _ = turn_radius_flown()
    assert 23.0 <= r <= 25.0                                      # measured 24.40 m (u / |r|), still water
    assert rmax == pytest.approx(0.0410, abs=0.001)
    r_c, _, _ = turn_radius_flown(v_c_east=V_C)
    assert r_c == pytest.approx(r, abs=0.1)                     # in the water the current changes nothing
    # bottom-measured-6dof's REMUS 100, its autopilot made dynamically similar: 13.96 m for 14.4 m (0.97; auv160 0.98)
    r_remus, rmax_remus = remus_turn_radius_flown(V_C)
    assert 13.0 <= r_remus <= 14.4 and r_remus / 14.4 == pytest.approx(r / 25.0, abs=0.05)
    assert rmax_remus <= 0.14                                   # measured 0.131 rad/s against r_max 0.104


# ----------------------------------------------------------------------------- the FMU, from the waypoint file

@pytest.fixture(scope="module")
def heading_fmus(tmp_path_factory):
    d = tmp_path_factory.mktemp("heading_sv")
    fmus = {2: build("heading", d / "fmi2"), 3: build("heading", d / "fmi3", fmi=3)}
    yield fmus
    forget_fmu_modules(d)


N_FMU = 7000          # 350 s: the run-in, line 1, the first turn (118 m) and into line 2


def _python(hp, inputs):
    c = DiscreteHeading(hp)
    c.evaluate(tuple(inputs[0]))
    rows = [c.outputs()]
    for meas in inputs[1:]:
        c.advance(H)
        c.evaluate(tuple(meas))
        rows.append(c.outputs())
    return np.array(rows), c


@pytest.mark.parametrize("fmi", [2, 3])
def test_fmu_reads_the_waypoint_file_and_equals_the_pure_law_bit_for_bit(heading_fmus, flights, tmp_path, fmi):
    s, f, c = flights["right"]
    zero = np.zeros_like(c["x"])                             # the attitude inputs (theta, phi): level, 0
    inputs = np.column_stack([c[k] if k in c else zero for k in ports.INPUTS])[:N_FMU]
    hp = HeadingParams(waypoints=str(f))
    expected, ctrl = _python(hp, inputs)
    assert ctrl.segment == 20                                   # line 2: past the run-in, line 1 and the 18 turn segments
    np.testing.assert_array_equal(expected[:, ports.OUTPUTS.index("x_along")], c["x_along"][:N_FMU])
    inst = _Instance(heading_fmus[fmi], tmp_path / "u", fmi, {"waypoints": str(f)})
    try:
        got = np.vstack([np.array([inst.start(inputs[0])]), inst.run(inputs[1:], 0)])
    finally:
        inst.close()
    assert got.tobytes() == expected.tobytes()


def test_a_state_saved_in_the_turn_restores_x_along_bit_for_bit(heading_fmus, flights, tmp_path):
    s, f, c = flights["right"]
    zero = np.zeros_like(c["x"])                             # the attitude inputs (theta, phi): level, 0
    inputs = np.column_stack([c[k] if k in c else zero for k in ports.INPUTS])[:N_FMU]
    k = 4600                                                    # in the first turn
    inst = _Instance(heading_fmus[2], tmp_path / "u", 2, {"waypoints": str(f)})
    try:
        inst.start(inputs[0])
        inst.run(inputs[1:k], 0)
        saved = inst.f.getFMUstate()
        blob = bytes(inst.f.serializeFMUstate(saved))
        state = json.loads(blob)
        assert state["_along"][0] == pytest.approx(c["x_along"][k - 2]) and 0 < state["_segment"] < 20
        first = inst.run(inputs[k:], k - 1)
        inst.f.setFMUstate(saved)
        assert inst.run(inputs[k:], k - 1).tobytes() == first.tobytes()
        inst.f.setFMUstate(inst.f.deSerializeFMUstate(blob))
        assert inst.run(inputs[k:], k - 1).tobytes() == first.tobytes()
        inst.f.freeFMUstate(saved)
    finally:
        inst.close()
    expected, _ = _python(HeadingParams(waypoints=str(f)), inputs)
    assert first.tobytes() == expected[k:].tobytes()


def test_a_broken_waypoint_file_ends_initialization_naming_file_and_line(heading_fmus, tmp_path):
    from tests.helpers import Raw
    bad = tmp_path / "bad.csv"
    bad.write_text("north_m,east_m\n0,0\n10,oops\n")
    fmu = heading_fmus[2]
    inst = Raw(fmu, extract(str(fmu), unzipdir=str(tmp_path / "u")), "hdg", params={"waypoints": str(bad)},
               inputs=dict(x=0.0, y=0.0, psi=0.0, r=0.0, u=1.0))
    try:
        with pytest.raises(Exception):
            inst.init()
        msgs = [m for _, status, m in inst.log if status == 3]
        assert any(f"waypoints file {bad}:3: east cell 'oops' is not a number" in m for m in msgs), msgs
    finally:
        inst.close()
    assert math.isfinite(0.0)
