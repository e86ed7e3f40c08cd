"""Seabed grids (docs/EQUATIONS.md 21): the readers, the C1 interpolant, its slope bound, the 3-D rays.

* ESRI ASCII and XYZ files the tests write are read with their values at the nodes; every broken
  file (header, cell, NODATA, row length and count, irregular or incomplete XYZ, unknown extension,
  missing file) gives a GridError naming the file and the line or cell;
* the interpolant is exact at the nodes, C1 across the cell edges (value and gradient from the two
  cells' polynomials agree to 1e-9 relative), reproduces a plane, and is the edge value outside;
* ``slope_max`` bounds |grad z| sampled finely (analytic and finite-difference gradients) on the
  shipped grids and on random grids;
* the 3-D ray equals a brute-force 1 cm march on the shipped grids from 200 poses (to 1 cm), gives the
  analytic range over a plane, and the sounder range of the 6-DOF plant changes with heading and roll
  over a sloped grid as the geometry predicts;
* a profile bottom ignores y and the east component and gives the old numbers bit for bit.
"""
import math
import pathlib
import random

import pytest

from auvcore.grid import SLOPE_CONSTANT, Grid, GridError, is_grid_file, read_grid
from auvcore.paths import ProfileError
from auvcore.sensors import RAY_TOL_M, Bottom, grid_ray_range, ray_range
from auvcore.spec import check

ROOT = pathlib.Path(__file__).resolve().parents[2]
SHIPPED = {name: ROOT / "harness" / "grids" / f"{name}.asc" for name in ("jacksboro", "topobathy")}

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


def _write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return str(p)


# --- readers -----------------------------------------------------------------------------------------
def test_esri_ascii_nodes_axes_and_convention(tmp_path):
    f = _write(tmp_path, "g.asc", ESRI)
    g = read_grid(f)                                       # auto: an ESRI grid holds elevations
    assert g.east == (105.0, 115.0, 125.0, 135.0)          # file x (easting) = plant y; corner + half a cell
    assert g.north == (205.0, 215.0, 225.0)                # file y (northing) = plant x; rows north to south
    assert g.rows == ((10.0, 11.0, 12.0, 13.0), (20.0, 21.5, 22.0, 23.0), (30.0, 31.0, 32.0, 34.0))
    for i, n in enumerate(g.north):
        for j, e in enumerate(g.east):
            assert g.z(n, e) == pytest.approx(g.rows[i][j], abs=1e-12)
    down = read_grid(f, positive="down")
    assert down.rows[0] == (-10.0, -11.0, -12.0, -13.0)
    assert read_grid(f, positive="up").rows == g.rows
    # xllcenter/yllcenter and dx/dy (GDAL) give the nodes directly
    text = ESRI.replace("xllcorner 100", "xllcenter 100").replace("yllcorner 200", "YLLCENTER 200")
    text = text.replace("cellsize 10", "dx 10\ndy 5")
    g2 = read_grid(_write(tmp_path, "g2.asc", text))
    assert g2.east == (100.0, 110.0, 120.0, 130.0) and g2.north == (200.0, 205.0, 210.0)


XYZ = [(e, n, 20.0 + 0.1 * e - 0.05 * n + 0.001 * e * n) for e in (0.0, 5.0, 10.0) for n in (0.0, 4.0, 8.0, 12.0)]


@pytest.mark.parametrize("sep", [",", " ", "\t", ";", ", "])
def test_xyz_any_separator_any_order(tmp_path, sep):
    pts = XYZ[:]
    random.Random(3).shuffle(pts)
    text = "# a comment\n\n" + "".join(sep.join(repr(v) for v in p) + "\n" for p in pts)
    g = read_grid(_write(tmp_path, "g.xyz", text))
    assert g.east == (0.0, 5.0, 10.0) and g.north == (0.0, 4.0, 8.0, 12.0)
    for e, n, d in XYZ:
        assert g.rows[g.north.index(n)][g.east.index(e)] == d
        assert g.z(n, e) == pytest.approx(d, abs=1e-12)


def test_xyz_header_names_units_and_elevation(tmp_path):
    text = "Easting (m),Northing [m],Elevation_m,quality\n" + "".join(f"{e},{n},{-d},1\n" for e, n, d in XYZ)
    g = read_grid(_write(tmp_path, "g.xyz", text))                       # auto: elevation -> up
    assert g.rows[0][0] == XYZ[0][2]
    g_down = read_grid(_write(tmp_path, "h.xyz", text), positive="down")
    assert g_down.rows[0][0] == -XYZ[0][2]
    text = "n;e;depth\n" + "".join(f"{n};{e};{d}\n" for e, n, d in XYZ)   # columns in another order
    g = read_grid(_write(tmp_path, "k.xyz", text))
    assert g.east == (0.0, 5.0, 10.0) and g.rows[1][2] == [d for e, n, d in XYZ if (e, n) == (10.0, 4.0)][0]


BROKEN_ESRI = [
    ("bad key", ESRI.replace("cellsize", "cellsise"), ":5: unknown ESRI ASCII header key 'cellsise'"),
    ("header value", ESRI.replace("nrows 3", "nrows three"), ":2: header nrows value 'three' is not a number"),
    ("no cellsize", ESRI.replace("cellsize 10\n", ""), "no cellsize"),
    ("cell", ESRI.replace("-21.5", "inf"), ":8: row 2, column 2: 'inf' is not finite"),
    ("cell text", ESRI.replace("-21.5", "abc"), ":8: row 2, column 2: 'abc' is not a number"),
    ("NODATA", ESRI.replace("-21.5", "-9999").replace("-13", "-9999"),
     ":8: row 2, column 2 is NODATA (-9999); 2 NODATA cell(s)"),
    ("row length", ESRI.replace("-20 -21.5 -22 -23", "-20 -21.5 -22"), ":8: data row 2 has 3 values; ncols = 4"),
    ("too few rows", ESRI.replace("-10 -11 -12 -13\n", ""), "holds 2 data rows; nrows = 3"),
    ("too many rows", ESRI + "-1 -2 -3 -4\n", ":10: more data rows than nrows = 3"),
    ("both corners", ESRI.replace("xllcorner 100", "xllcorner 100\nxllcenter 100"), "exactly one of xllcorner"),
    ("ncols", ESRI.replace("ncols 4", "ncols 4.5"), ":1: ncols = 4.5 must be an integer >= 2"),
]


@pytest.mark.parametrize("case, text, message", BROKEN_ESRI, ids=[c[0] for c in BROKEN_ESRI])
def test_broken_esri_names_file_and_line(tmp_path, case, text, message):
    f = _write(tmp_path, "broken.asc", text)
    with pytest.raises(GridError) as e:
        read_grid(f)
    assert str(e.value).startswith(f"grid {f}")
    assert message in str(e.value)
    assert isinstance(e.value, ProfileError) and isinstance(e.value, ValueError)


def _xyz_text(pts):
    return "".join(f"{e} {n} {d}\n" for e, n, d in pts)


BROKEN_XYZ = [
    ("missing node", _xyz_text([p for p in XYZ if (p[0], p[1]) != (5.0, 8.0)]),
     "incomplete grid: node (easting 5, northing 8) is missing, 1 of the 3 x 4 nodes"),
    ("irregular", _xyz_text(XYZ).replace("\n10.0 4.0", "\n10.0 4.5", 1),
     "northing 4.5 is not on the regular spacing"),
    ("repeated", _xyz_text(XYZ + [XYZ[4]]), ":13: node (easting 5.0, northing 0.0) given again (first on line 5)"),
    ("cell", _xyz_text(XYZ).replace(str(XYZ[2][2]), "deep", 1), ":3: depth cell 'deep' is not a number"),
    ("columns", _xyz_text(XYZ).replace(f" {XYZ[6][2]}\n", "\n", 1), ":7: expected at least 3 columns, got 2"),
    ("unit", "x_ft,y_ft,depth_m\n" + _xyz_text(XYZ), ":1: column 'x_ft' is in 'ft'"),
    ("header", "lon,lat,depth\n" + _xyz_text(XYZ), ":1: header ['lon', 'lat', 'depth'] must name an easting"),
    ("one row", "0 0 1\n5 0 1\n10 0 1\n", "holds 3 node(s)"),
]


@pytest.mark.parametrize("case, text, message", BROKEN_XYZ, ids=[c[0] for c in BROKEN_XYZ])
def test_broken_xyz_names_file_and_line_or_node(tmp_path, case, text, message):
    f = _write(tmp_path, "broken.xyz", text)
    with pytest.raises(GridError) as e:
        read_grid(f)
    assert str(e.value).startswith(f"grid {f}")
    assert message in str(e.value)


def test_unknown_extension_and_missing_file(tmp_path):
    with pytest.raises(GridError, match=r"unknown grid extension '\.grd': a grid file is \.asc .* or \.xyz"):
        read_grid(str(tmp_path / "g.grd"))
    missing = str(tmp_path / "none.asc")
    with pytest.raises(GridError, match=rf"grid {missing}: cannot be read \(No such file"):
        read_grid(missing)
    with pytest.raises(GridError, match="positive = 'sideways'"):
        read_grid(_write(tmp_path, "g.asc", ESRI), positive="sideways")
    assert is_grid_file("a/B.ASC") and is_grid_file("x.xyz") and not is_grid_file("p.csv")
    assert not is_grid_file("p.txt") and not is_grid_file("slope")


def test_an_edited_file_is_read_again(tmp_path):
    f = _write(tmp_path, "g.asc", ESRI)
    assert read_grid(f).rows[0][0] == 10.0
    _write(tmp_path, "g.asc", ESRI.replace("-10 -11", "-15.25 -11"))
    assert read_grid(f).rows[0][0] == 15.25


# --- the interpolant ----------------------------------------------------------------------------------
def _random_grid(seed, nn=9, ne=7, dn=4.0, de=3.0):
    rng = random.Random(seed)
    rows = [[30.0 + rng.uniform(-5.0, 5.0) for _ in range(ne)] for _ in range(nn)]
    return Grid([10.0 + i * dn for i in range(nn)], [-5.0 + j * de for j in range(ne)], rows, "random")


def _cell_poly(g, i, j, t, u):
    """Value and (d/dt, d/du) of cell (i, j)'s polynomial at local (t, u), outside [0, 1] too."""
    a = g._coef(i, j)
    v = sum(a[4 * k + m] * t ** k * u ** m for k in range(4) for m in range(4))
    vt = sum(k * a[4 * k + m] * t ** (k - 1) * u ** m for k in range(1, 4) for m in range(4))
    vu = sum(m * a[4 * k + m] * t ** k * u ** (m - 1) for k in range(4) for m in range(1, 4))
    return v, vt, vu


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_exact_at_the_nodes(seed):
    g = _random_grid(seed)
    for i, n in enumerate(g.north):
        for j, e in enumerate(g.east):
            if i < len(g.north) - 1 and j < len(g.east) - 1:
                assert g.z(n, e) == g.rows[i][j]                       # a00 of the cell: bit for bit
            else:
                assert g.z(n, e) == pytest.approx(g.rows[i][j], abs=1e-12)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_c1_across_every_cell_edge(seed):
    """Value and gradient of the two cells' polynomials on their shared edge agree to 1e-9 (relative)."""
    g = _random_grid(seed)
    nn, ne = len(g.north), len(g.east)
    worst = 0.0
    for s in (0.0, 0.17, 0.5, 0.83, 1.0):
        for i in range(nn - 2):                 # edge between cells (i, j) and (i + 1, j): t = 1 | t = 0
            for j in range(ne - 1):
                a, b = _cell_poly(g, i, j, 1.0, s), _cell_poly(g, i + 1, j, 0.0, s)
                worst = max(worst, *(abs(p - q) / (1.0 + abs(p)) for p, q in zip(a, b)))
        for i in range(nn - 1):                 # edge between (i, j) and (i, j + 1): u = 1 | u = 0
            for j in range(ne - 2):
                a, b = _cell_poly(g, i, j, s, 1.0), _cell_poly(g, i, j + 1, s, 0.0)
                worst = max(worst, *(abs(p - q) / (1.0 + abs(p)) for p, q in zip(a, b)))
    assert worst < 1e-9
    # and through the public z, gradient: across an edge at 1e-7 of a cell the jump is of that order
    i_edge = g.north[4]
    for y in (g.east[1] + 0.3, g.east[4] + 2.0):
        za, zb = g.z(i_edge - 1e-7 * g.dn, y), g.z(i_edge + 1e-7 * g.dn, y)
        ga, gb = g.gradient(i_edge - 1e-7 * g.dn, y), g.gradient(i_edge + 1e-7 * g.dn, y)
        assert abs(za - zb) < 1e-5 and max(abs(p - q) for p, q in zip(ga, gb)) < 1e-5


def test_a_plane_is_reproduced_and_outside_is_the_edge():
    """Inside the edge cells a plane is reproduced; the edge cells flatten to a zero slope across the edge
    (mirrored outer nodes), and outside the bottom is the edge value: C1 across the grid's edge too."""
    rows = [[20.0 + 0.3 * n - 0.2 * e for e in range(0, 50, 5)] for n in range(0, 40, 4)]
    g = Grid(range(0, 40, 4), range(0, 50, 5), rows)
    rng = random.Random(5)
    for _ in range(200):
        x, y = rng.uniform(4.0, 32.0), rng.uniform(5.0, 40.0)
        assert g.z(x, y) == pytest.approx(20.0 + 0.3 * x - 0.2 * y, abs=1e-11)
        gx, gy = g.gradient(x, y)
        assert gx == pytest.approx(0.3, abs=1e-11) and gy == pytest.approx(-0.2, abs=1e-11)
    for y in (7.0, 22.0):
        assert g.gradient(1e-9, y)[0] == pytest.approx(0.0, abs=1e-8)          # zero slope across the edge
        assert g.gradient(36.0 - 1e-9, y)[0] == pytest.approx(0.0, abs=1e-8)
        assert g.z(0.0, y) == pytest.approx(20.0 - 0.2 * y, abs=1e-11)           # still through the nodes
    # outside: the edge value continued horizontally
    assert g.z(-50.0, 10.0) == g.z(0.0, 10.0) and g.z(100.0, 10.0) == pytest.approx(g.z(36.0, 10.0), abs=1e-12)
    assert g.z(10.0, 80.0) == pytest.approx(g.z(10.0, 45.0), abs=1e-12)
    assert g.gradient(-50.0, 10.0) == (0.0, pytest.approx(-0.2, abs=1e-11))
    assert not g.contains(-1.0, 0.0) and g.contains(0.0, 0.0)


def _slopes(g, per_cell):
    """Largest |grad z| over a lattice of per_cell points a cell: analytic, and by central differences."""
    best_a = best_fd = 0.0
    h = 1e-5 * min(g.dn, g.de)
    nn, ne = len(g.north), len(g.east)
    for a in range((nn - 1) * per_cell + 1):
        x = g.north[0] + a * g.dn / per_cell
        for b in range((ne - 1) * per_cell + 1):
            y = g.east[0] + b * g.de / per_cell
            best_a = max(best_a, math.hypot(*g.gradient(x, y)))
            fx = (g.z(x + h, y) - g.z(x - h, y)) / (2 * h) if g.north[0] < x - h and x + h < g.north[-1] else 0.0
            fy = (g.z(x, y + h) - g.z(x, y - h)) / (2 * h) if g.east[0] < y - h and y + h < g.east[-1] else 0.0
            best_fd = max(best_fd, math.hypot(fx, fy))
    return best_a, best_fd


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_slope_max_bounds_the_gradient_of_random_grids(seed):
    g = _random_grid(seed)
    a, fd = _slopes(g, 16)
    assert a <= g.slope_max and fd <= g.slope_max
    assert a == pytest.approx(fd, rel=1e-3)                # the analytic gradient is the numerical one
    assert g.slope_max < 4.0 * a                           # and the bound is not vacuous


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_slope_max_bounds_the_gradient_of_the_shipped_grids(name):
    g = read_grid(str(SHIPPED[name]))
    per_cell = 3 if name == "jacksboro" else 12
    a, fd = _slopes(g, per_cell)
    assert a <= g.slope_max and fd <= g.slope_max
    assert g.slope_max <= math.hypot(g.slope_north, g.slope_east) * (1 + 1e-15)
    assert g.slope_max < 3.5 * a                           # the bound is within a small factor


@pytest.mark.parametrize("seed", [1, 2])
def test_z_low_z_high_bound_the_interpolant(seed):
    g = _random_grid(seed)
    zs = [g.z(g.north[0] + a * g.dn / 8, g.east[0] + b * g.de / 8)
          for a in range(8 * (len(g.north) - 1) + 1) for b in range(8 * (len(g.east) - 1) + 1)]
    assert g.z_low <= min(zs) and max(zs) <= g.z_high
    assert min(zs) < g.depth_min or max(zs) > g.depth_max          # it does overshoot the nodes
    assert SLOPE_CONSTANT == 1.875


# --- rays ---------------------------------------------------------------------------------------------
def _brute(grid, x, y, z, d, r_max, step=0.01):
    """First crossing by a 1 cm march (then bisection), or None."""
    def g(r):
        return z + r * d[2] - grid.z(x + r * d[0], y + r * d[1])
    if g(0.0) >= 0.0:
        return 0.0
    r = 0.0
    while r < r_max:
        hi = min(r + step, r_max)
        if g(hi) >= 0.0:
            lo = r
            for _ in range(40):
                mid = 0.5 * (lo + hi)
                lo, hi = (lo, mid) if g(mid) >= 0.0 else (mid, hi)
            return 0.5 * (lo + hi)
        r = hi
    return None


def _body_ray(phi, theta, psi, a):
    """NED direction of the body vector (cos a, 0, sin a) (a: down-look angle) at roll, pitch, yaw."""
    cph, sph, cth, sth, cps, sps = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta), math.cos(psi), \
        math.sin(psi)
    R = ((cps * cth, -sps * cph + cps * sth * sph, sps * sph + cps * cph * sth),
         (sps * cth, cps * cph + sph * sth * sps, -cps * sph + sth * sps * cph),
         (-sth, cth * sph, cth * cph))
    b = (math.cos(a), 0.0, math.sin(a))
    return tuple(sum(R[k][m] * b[m] for m in range(3)) for k in range(3))


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_grid_ray_equals_a_brute_force_march_from_many_poses(name):
    g = read_grid(str(SHIPPED[name]))
    rng = random.Random(11)
    hits = 0
    for k in range(100):
        x = rng.uniform(g.north[0] + 60.0, g.north[-1] - 60.0)
        y = rng.uniform(g.east[0] + 60.0, g.east[-1] - 60.0)
        z = g.z(x, y) - rng.uniform(2.0, 15.0)
        d = _body_ray(rng.uniform(-0.4, 0.4), rng.uniform(-0.5, 0.5), rng.uniform(-math.pi, math.pi),
                      rng.choice((0.5236, 1.5707963267948966, 0.2)))
        r = grid_ray_range(g, x, y, z, *d, 50.0)
        ref = _brute(g, x, y, z, d, 50.0)
        assert (r is None) == (ref is None), (k, r, ref)
        if r is not None:
            hits += 1
            assert r == pytest.approx(ref, abs=0.01), k
            gap = z + r * d[2] - g.z(x + r * d[0], y + r * d[1])
            assert abs(gap) < 10 * RAY_TOL_M * (1.0 + g.slope_max)
    assert hits >= 60


def test_a_plane_grid_gives_the_analytic_range_and_heading_matters(tmp_path):
    """Over z_b = 40 + a x (deeper to the north), a ray (cos e cos psi, cos e sin psi, sin e) from depth z at
    (x, y) meets the plane at r = (40 + a x - z) / (sin e - a cos e cos psi)."""
    a = 0.2
    rows = [[40.0 + a * n for _ in range(0, 201, 10)] for n in range(0, 301, 10)]
    g = Grid(range(0, 301, 10), range(0, 201, 10), rows)
    x, y, z, e = 150.0, 100.0, 32.0, 0.5236
    ranges = {}
    for psi_deg in range(0, 360, 30):
        psi = math.radians(psi_deg)
        d = (math.cos(e) * math.cos(psi), math.cos(e) * math.sin(psi), math.sin(e))
        r = grid_ray_range(g, x, y, z, *d, 200.0)
        expect = (40.0 + a * x - z) / (math.sin(e) - a * math.cos(e) * math.cos(psi))
        assert r == pytest.approx(expect, abs=2 * RAY_TOL_M)
        ranges[psi_deg] = r
    assert ranges[0] > ranges[90] > ranges[180]            # looking down the slope sees farther
    assert ranges[90] == pytest.approx(ranges[270], abs=2 * RAY_TOL_M)
    # straight down: the altitude; looking up: no return; below the bottom: 0
    assert grid_ray_range(g, x, y, z, 0.0, 0.0, 1.0, 100.0) == pytest.approx(40.0 + a * x - z, abs=2 * RAY_TOL_M)
    assert grid_ray_range(g, x, y, z, 0.0, 0.6, -0.8, 100.0) is None
    assert grid_ray_range(g, x, y, 80.0, 1.0, 0.0, 0.0, 100.0) == 0.0
    assert grid_ray_range(g, x, y, z, 0.0, 0.0, 1.0, 5.0) is None          # beyond r_max


class _Counting:
    def __init__(self, g):
        self.g, self.n = g, 0
        self.slope_max, self.z_low, self.z_high = g.slope_max, g.z_low, g.z_high

    def z(self, x, y=0.0):
        self.n += 1
        return self.g.z(x, y)


def test_rays_that_cannot_return_end_early_even_with_a_huge_range():
    """The 6-DOF plant's body altimeter has a 1e6 m range by default: a ray that climbs or runs level above
    every possible bottom ends at once or once above z_low, not after 1e6 m."""
    g = read_grid(str(SHIPPED["topobathy"]))
    c = _Counting(g)
    assert grid_ray_range(c, 300.0, 500.0, g.z_low - 1.0, 1.0, 0.0, 0.0, 1e6) is None and c.n == 1
    c.n = 0
    assert grid_ray_range(c, 300.0, 500.0, g.z(300.0, 500.0) - 0.5, 0.999, 0.0, -0.0447, 1e6) is None
    assert c.n < 200
    c.n = 0                                     # going down at 1 deg: the crossing within (z_high - z) / dz
    r = grid_ray_range(c, 300.0, 500.0, 10.0, math.cos(0.01745), 0.0, math.sin(0.01745), 1e6)
    assert r is not None and r < (g.z_high - 10.0) / math.sin(0.01745) and c.n < 2000


def test_six_dof_sounder_over_a_sloped_grid_follows_heading_and_roll(tmp_path):
    """The 6-DOF plant's forward sounder and body altimeter over a plane grid: the geometry's ranges."""
    from fmu_6dof.params import SixDofParams
    from fmu_6dof.ports import OUTPUTS
    from fmu_6dof.vehicle import Vehicle
    a = 0.2
    lines = [f"{e} {n} {40.0 + a * n}\n" for n in range(0, 301, 10) for e in range(-100, 101, 10)]
    f = _write(tmp_path, "plane.xyz", "".join(lines))
    seen = {}
    for psi in (0.0, math.pi / 2, math.pi):
        for phi in (0.0, 0.3):
            p = check(SixDofParams(bottom=f, x0=150.0, y0=0.0, z0=32.0, psi0=psi, phi0=phi, theta0=0.0,
                                   sounder_rate=0.0, altimeter_rate=0.0, altimeter_axis="body",
                                   sounder_max_range=300.0))
            out = dict(zip(OUTPUTS, Vehicle(p).outputs))
            d = _body_ray(phi, 0.0, psi, p.sounder_angle)
            expect = (40.0 + a * 150.0 - 32.0) / (d[2] - a * d[0])
            assert out["range_forward"] == pytest.approx(expect, abs=1e-5)
            dz = _body_ray(phi, 0.0, psi, math.pi / 2)
            assert out["altitude"] == pytest.approx(38.0 / (dz[2] - a * dz[0]), abs=1e-5)
            assert out["altitude_true"] == pytest.approx(38.0, abs=1e-11)
            seen[(psi, phi)] = out["range_forward"]
    assert seen[(0.0, 0.0)] > seen[(math.pi / 2, 0.0)] > seen[(math.pi, 0.0)]
    assert seen[(math.pi / 2, 0.3)] != pytest.approx(seen[(math.pi / 2, 0.0)], abs=1e-3)   # roll matters


# --- the Bottom ------------------------------------------------------------------------------------------
def test_profile_and_builtin_bottoms_ignore_y_bit_for_bit():
    prof = str(ROOT / "harness" / "profiles" / "jacksboro.csv")
    for name, offset in (("slope", 8.0), ("sine", 5.0), (prof, 0.0)):
        b = Bottom(name, offset=offset)
        for x in (3.0, 77.7, 140.0):
            old = b.path.zfun(x)[0] + b.offset
            assert b.z(x) == old and b.z(x, 123.0) == old
            assert b.altitude(x, -40.0, 20.0) == old - 20.0
            for dx, dz in ((math.cos(0.5), math.sin(0.5)), (0.0, 1.0)):
                r_old = ray_range(lambda s: b.path.zfun(s)[0] + b.offset, x, 20.0, dx, dz, 60.0)
                assert b.range(x, 55.0, 20.0, dx, 0.7, dz, 60.0) == r_old
    nothing = Bottom("")
    assert math.isnan(nothing.altitude(1.0, 2.0, 3.0)) and nothing.range(0, 0, 0, 0, 0, 1, 10) is None


def test_bottom_on_a_grid_and_its_errors(tmp_path):
    f = str(SHIPPED["topobathy"])
    b = Bottom(f)
    g = read_grid(f)
    assert b.grid is g and b.path is g and b.path.name == f"grid:{f}"
    assert b.z(300.0, 500.0) == g.z(300.0, 500.0) and b.altitude(300.0, 500.0, 5.0) == g.z(300.0, 500.0) - 5.0
    assert b.range(300.0, 500.0, 5.0, 0.0, 0.0, 1.0, 100.0) == grid_ray_range(g, 300.0, 500.0, 5.0, 0, 0, 1, 100.0)
    with pytest.raises(GridError, match="columns = 'x,depth' applies to a profile file"):
        Bottom(f, columns="x,depth")
    with pytest.raises(GridError, match="cannot be read"):
        Bottom(str(tmp_path / "none.xyz"))


def test_three_dof_plant_flies_the_plane_y_0_of_a_grid():
    from fmu_plant.params import PlantParams
    from fmu_plant.ports import OUTPUTS
    from fmu_plant.vehicle import Vehicle
    f = str(SHIPPED["jacksboro"])
    g = read_grid(f)
    p = check(PlantParams(bottom=f, x0=100.0, z0=30.0, theta0=0.1, sounder_rate=0.0))
    v = Vehicle(p)
    out = dict(zip(OUTPUTS, v.outputs))
    assert out["altitude_true"] == g.z(100.0, 0.0) - 30.0 and v.bottom_z(100.0) == g.z(100.0, 0.0)
    a = 0.1 + p.sounder_angle
    r = grid_ray_range(g, 100.0, 0.0, 30.0, math.cos(a), 0.0, math.sin(a), 50.0)
    assert r is not None and out["range_forward"] == r and out["range_forward_valid"] == 1.0
