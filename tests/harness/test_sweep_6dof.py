"""The campaign's draws on the 6-DOF truth plant (harness.campaigns.sweep.DRAWN_6DOF, drawn_scenario)."""
import math

import pytest

from harness.scenario import load_scenario
from harness.campaigns.sweep import (DRAWN, DRAWN_6DOF, PARAMETERS_6DOF, RANGES, check_drawable, draw_run, drawn_scenario,
                           scenario_drawn, sweep_columns)


@pytest.fixture(scope="module")
def slope6():
    return load_scenario("slope-6dof")


def test_the_6dof_scenario_draws_the_6dof_columns_and_the_3dof_one_its_own(slope6):
    assert scenario_drawn(slope6) is DRAWN_6DOF
    assert scenario_drawn(load_scenario("slope-real")) is DRAWN
    check_drawable(slope6)                                  # every drawn field exists
    names = [n for n, _, _ in sweep_columns(DRAWN_6DOF)]
    assert names[4:4 + len(DRAWN_6DOF)] == [n for n, _, _ in DRAWN_6DOF]
    assert {"f_z_G", "B_minus_W", "current_speed", "current_azimuth", "current_elevation"} <= set(names)


def test_6dof_draws_are_reproducible_and_inside_their_ranges():
    a = [draw_run(7, i, DRAWN_6DOF) for i in range(50)]
    assert a == [draw_run(7, i, DRAWN_6DOF) for i in range(50)]
    assert a[0] != a[1] and a[0] != draw_run(8, 0, DRAWN_6DOF)
    for d in a:
        assert list(d) == [n for n, _, _ in DRAWN_6DOF]
        for name, value in d.items():
            lo, hi = RANGES[name]
            assert lo <= value <= hi, (name, value)


def test_a_drawn_6dof_run_scales_the_coefficients_and_splits_the_3d_current(slope6):
    d = draw_run(3, 11, DRAWN_6DOF)
    sc = drawn_scenario(slope6, d)
    pp, p0 = sc.plant, slope6.plant
    for name in PARAMETERS_6DOF:
        assert getattr(pp, f"{name}_scale") == pytest.approx(getattr(p0, f"{name}_scale") * d[f"f_{name}"], rel=1e-15)
    assert pp.B_minus_W_offset == pytest.approx(p0.B_minus_W_offset + d["B_minus_W"], abs=1e-12)
    speed, az, el = d["current_speed"], d["current_azimuth"], d["current_elevation"]
    north, east, down = speed * math.cos(el) * math.cos(az), speed * math.cos(el) * math.sin(az), speed * math.sin(el)
    # the plant's north-down current (V_c, theta_c) and its east part make up the drawn 3-D current
    assert pp.V_c * math.cos(pp.theta_c) == pytest.approx(north, abs=1e-15)
    assert pp.V_c * math.sin(pp.theta_c) == pytest.approx(down, abs=1e-15)
    assert pp.V_c_east == pytest.approx(east, abs=1e-15)
    assert math.hypot(pp.V_c, pp.V_c_east) == pytest.approx(speed, rel=1e-12)
    # the controller is told the north-down part only (the paper's known current in its plane)
    assert (sc.controller.V_c, sc.controller.theta_c) == (pp.V_c, pp.theta_c)
    assert (pp.x0, pp.z0, pp.theta0) == pytest.approx((p0.x0 + d["dx0"], p0.z0 + d["dz0"], p0.theta0 + d["dtheta0"]),
                                                      abs=1e-12)
    assert sc.params("heading") == slope6.params("heading")    # the autopilot is not told anything
