"""The plants know the seabed is solid and where the sea ends (issue 25; docs/EQUATIONS.md 15.1, 17.13).

Both plants: the altimeter's blanking distance (below it no return, the reading held, never negative),
the off_grid flag, a start at or under the seabed refused by name.  The 6-DOF plant: the sea surface
(out_of_water; no buoyancy from the part above z = 0, no fin lift or thrust out of the water).
"""
import dataclasses
import math

import pytest

from auvcore.sensors import Bottom, SampledSensor
from auvcore.spec import ParameterError
from fmu_6dof import dynamics as d6
from fmu_6dof.model import resolve
from fmu_6dof.params import SixDofParams
from fmu_6dof.ports import OUTPUTS as OUT6
from fmu_6dof.vehicle import Vehicle as Vehicle6
from fmu_plant.params import PlantParams
from fmu_plant.ports import OUTPUTS as OUT3
from fmu_plant.vehicle import Vehicle as Vehicle3

ESRI = """ncols 4
nrows 3
xllcorner 100
yllcorner 200
cellsize 10
NODATA_value -9999
-30 -31 -32 -34
-20 -21.5 -22 -23
-10 -11 -12 -13
"""


def test_blanking_distance_no_return_reading_held_never_negative():
    s = SampledSensor(0.0, 0.0, 1, blanking=0.5)
    assert s.update(0.0, lambda: 3.0) == (3.0, 1.0)
    assert s.update(0.05, lambda: 0.49) == (3.0, 0.0)       # inside the blanking distance: held, invalid
    assert s.update(0.10, lambda: -2.0) == (3.0, 0.0)       # under the bottom: no negative reading
    assert s.update(0.15, lambda: 0.5) == (0.5, 1.0)
    noisy = SampledSensor(0.0, 5.0, 7, blanking=0.0)
    vals = [noisy.update(0.05 * k, lambda: 0.1)[0] for k in range(200)]
    assert min(vals) >= 0.0 and max(vals) > 0.1               # noise never makes a range negative


@pytest.mark.parametrize("plant", ["3dof", "6dof"])
def test_altitude_below_blanking_is_invalid_in_both_plants(plant):
    """bottom 'straight' lowered 8 m (the path is z = 0): z0 = 7.7 m puts the vehicle 0.3 m above it."""
    if plant == "3dof":
        p = PlantParams(bottom="straight", z0=7.7)
        v, out = Vehicle3(p), OUT3
    else:
        p = SixDofParams(bottom="straight", z0=7.7)
        v, out = Vehicle6(p), OUT6
    o = dict(zip(out, v.outputs))
    assert o["altitude_true"] == pytest.approx(0.3, abs=1e-9)
    assert o["altitude_valid"] == 0.0 and o["altitude"] == 0.0     # no return yet: 0 with the flag 0
    p2 = dataclasses.replace(p, z0=7.0)
    o2 = dict(zip(out, (Vehicle3 if plant == "3dof" else Vehicle6)(p2).outputs))
    assert o2["altitude_valid"] == 1.0 and o2["altitude"] == pytest.approx(1.0, abs=1e-9)
    assert o2["off_grid"] == 0.0
    p0 = dataclasses.replace(p, altimeter_blanking=0.0)
    o0 = dict(zip(out, (Vehicle3 if plant == "3dof" else Vehicle6)(p0).outputs))
    assert o0["altitude_valid"] == 1.0 and o0["altitude"] == pytest.approx(0.3, abs=1e-9)


@pytest.mark.parametrize("plant", ["3dof", "6dof"])
def test_a_start_at_or_under_the_seabed_is_refused_by_name(plant, tmp_path):
    """A real seabed (a profile file here, 8 m deep at x = 0; a grid alike) refuses a start at or under it; the
    paper scenarios' synthetic bottom (a built-in path lowered by bottom_offset) does not (EQUATIONS 15.3)."""
    cls, P = (Vehicle3, PlantParams) if plant == "3dof" else (Vehicle6, SixDofParams)
    prof = tmp_path / "p.csv"
    prof.write_text("x,depth\n-50,8\n50,8\n100,12\n", encoding="utf-8")
    for z0 in (8.01, 20.0):
        with pytest.raises(ParameterError, match=r"z0 = (8\.01|20\.0) violates bound < 8\.0.*at or below the seabed"):
            cls(P(bottom=str(prof), z0=z0))
    cls(P(bottom=str(prof), z0=7.99))                         # just above: accepted
    cls(P(bottom="straight", z0=20.0))                        # the synthetic bottom: the campaigns' starts run


def test_off_grid_over_a_grid_and_a_profile(tmp_path):
    g = tmp_path / "g.asc"
    g.write_text(ESRI, encoding="utf-8")
    b = Bottom(str(g))
    n0, n1, e0, e1 = b.grid.north[0], b.grid.north[-1], b.grid.east[0], b.grid.east[-1]
    assert b.off_grid(0.5 * (n0 + n1), 0.5 * (e0 + e1)) == 0.0
    assert b.off_grid(n1 + 1.0, e0) == 1.0 and b.off_grid(n0, e0 - 0.1) == 1.0
    prof = tmp_path / "p.csv"
    prof.write_text("x,depth\n0,20\n50,25\n100,22\n", encoding="utf-8")
    bp = Bottom(str(prof))
    assert bp.off_grid(50.0, 3.0) == 0.0 and bp.off_grid(-0.1, 0.0) == 1.0 and bp.off_grid(100.5, 0.0) == 1.0
    assert Bottom("slope", offset=8.0).off_grid(1e4, 0.0) == 0.0 and Bottom("").off_grid(0.0, 0.0) == 0.0
    # the 6-DOF plant's output over the grid, east of it
    v = Vehicle6(SixDofParams(bottom=str(g), x0=0.5 * (n0 + n1), y0=e1 + 5.0, z0=1.0))
    assert dict(zip(OUT6, v.outputs))["off_grid"] == 1.0


def test_emergence_fraction_and_middle():
    h = 0.5
    assert d6.emergence(2.0, 0.0, h) == (0.0, 0.0) and d6.emergence(-0.1, 0.0, h) == (1.0, 0.0)
    # nose up 30 deg (R31 = -sin theta = -0.5) with the middle at 0.1 m: the nose part above the surface
    f, xc = d6.emergence(0.1, -0.5, h)
    # depth z - 0.5 xi < 0 for xi > 0.2: 0.3 of 1.0 out; submerged [-0.5, 0.2], middle -0.15
    assert f == pytest.approx(0.3) and xc == pytest.approx(-0.15)
    assert d6.emergence(-3.0, -0.5, h) == (1.0, 0.0)


def test_out_of_the_water_no_buoyancy_no_thrust_no_fin_lift():
    p = SixDofParams(vehicle="remus100")
    md = resolve(p)
    q = d6.quaternion(0.0, 0.0, 0.0)
    deep = (0.0, 0.0, 5.0) + q + (1.5, 0.0, 0.0, 0.0, 0.0, 0.0)
    up = (0.0, 0.0, -1.0) + q + (1.5, 0.0, 0.0, 0.0, 0.0, 0.0)
    a = d6.derivatives(deep, md, 0.0, 0.0, 0.1, 0.1, 25.0, 0.0, 0.0, 0.0)
    b = d6.derivatives(up, md, 0.0, 0.0, 0.1, 0.1, 25.0, 0.0, 0.0, 0.0)
    # out of the water the weight alone acts down (heave: g, less what the drag and added mass change):
    # the difference of the heave accelerations is the lost buoyancy and fin lift
    nothing = md.replace(fins=False, B=0.0)
    c = d6.derivatives(deep, nothing, 0.0, 0.0, 0.1, 0.1, 0.0, 0.0, 0.0, 0.0)
    assert b[9] == pytest.approx(c[9], rel=1e-12)               # w_dot: no buoyancy, no stern-plane lift
    assert b[7] == pytest.approx(c[7], rel=1e-12)               # u_dot: no thrust
    assert abs(a[7] - b[7]) > 0.05
    v = Vehicle6(SixDofParams(vehicle="remus100", z0=-1.0, bottom=""))
    assert dict(zip(OUT6, v.outputs))["out_of_water"] == 1.0
    v = Vehicle6(SixDofParams(vehicle="remus100", z0=3.0, bottom=""))
    assert dict(zip(OUT6, v.outputs))["out_of_water"] == 0.0


def test_a_buoyant_hull_floats_at_the_surface_and_stays_in_the_water():
    """remus100 is 3.3 N buoyant: released at 2 m with no thrust it rises and settles with its axis at the surface."""
    p = SixDofParams(vehicle="remus100", z0=2.0, u0=0.0, bottom="")
    v = Vehicle6(p)
    zs = []
    for _ in range(int(120 / 0.05)):
        o = dict(zip(OUT6, v.step((0.0,) * 7, 0.05)))
        zs.append(o["z"])
    assert min(zs) > -0.2 and abs(zs[-1]) < 0.05 and math.isfinite(zs[-1])
