"""Cost of the seabed grid (docs/EQUATIONS.md 21): z(x, y), a sounder ray, against the profile's ray.

    python benchmarks/grid_rays.py [--rays 2000] [--out FILE.json] [--cpu N]

On one pinned core: the time of one ``Grid.z`` (cells already cached, and the first touch of a
cell, which computes its 16 coefficients), of one forward-sounder ray (30 deg down-look, random
heading, 4-15 m altitude) and one vertical altimeter ray over each shipped grid, the number of
z evaluations a ray takes, and the same sounder ray over the shipped profile jacksboro.csv
(auvcore.sensors.ray_range, 0.5 m march).  Also the time to read each grid file.
"""
import math
import random
import time

from _common import ROOT, base_parser, machine, pin_one_core, table, write_json

from auvcore.grid import read_grid
from auvcore.sensors import Bottom, grid_ray_range, ray_range

GRIDS = ("jacksboro", "topobathy")


class _Counting:
    """A grid whose z counts its calls (same numbers)."""

    def __init__(self, g):
        self.g, self.n, self.slope_max, self.z_low, self.z_high = g, 0, g.slope_max, g.z_low, g.z_high

    def z(self, x, y=0.0):
        self.n += 1
        return self.g.z(x, y)


def _poses(g, n, seed):
    rng = random.Random(seed)
    out = []
    for _ in range(n):
        x = rng.uniform(g.north[0] + 40.0, g.north[-1] - 40.0)
        y = rng.uniform(g.east[0] + 40.0, g.east[-1] - 40.0)
        psi = rng.uniform(-math.pi, math.pi)
        out.append((x, y, g.z(x, y) - rng.uniform(4.0, 15.0), psi))
    return out


def main(argv=None):
    ap = base_parser(__doc__.splitlines()[0])
    ap.add_argument("--rays", type=int, default=2000)
    a = ap.parse_args(argv)
    cpu = pin_one_core(a.cpu)
    e = 0.5236
    rows, res = [], {"machine": machine(cpu), "rays": a.rays}
    for name in GRIDS:
        f = str(ROOT / "harness" / "grids" / f"{name}.asc")
        t0 = time.perf_counter()
        g = read_grid(f)
        t_read = time.perf_counter() - t0
        poses = _poses(g, a.rays, 1)
        # first touch of every cell (coefficients computed), then cached
        t0 = time.perf_counter()
        for i in range(len(g.north) - 1):
            for j in range(len(g.east) - 1):
                g.z(g.north[i] + 0.5 * g.dn, g.east[j] + 0.5 * g.de)
        ncell = (len(g.north) - 1) * (len(g.east) - 1)
        t_first = (time.perf_counter() - t0) / ncell
        pts = [(x, y) for x, y, _, _ in poses] * 5
        t0 = time.perf_counter()
        for x, y in pts:
            g.z(x, y)
        t_z = (time.perf_counter() - t0) / len(pts)
        c = _Counting(g)
        t0 = time.perf_counter()
        hits = 0
        for x, y, z, psi in poses:
            r = grid_ray_range(g, x, y, z, math.cos(e) * math.cos(psi), math.cos(e) * math.sin(psi), math.sin(e), 50.0)
            hits += r is not None
        t_ray = (time.perf_counter() - t0) / len(poses)
        for x, y, z, psi in poses:
            grid_ray_range(c, x, y, z, math.cos(e) * math.cos(psi), math.cos(e) * math.sin(psi), math.sin(e), 50.0)
        evals = c.n / len(poses)
        t0 = time.perf_counter()
        for x, y, z, psi in poses:
            grid_ray_range(g, x, y, z, 0.0, 0.0, 1.0, 60.0)
        t_alt = (time.perf_counter() - t0) / len(poses)
        res[name] = {"read_s": t_read, "z_us": t_z * 1e6, "first_touch_us": t_first * 1e6, "sounder_ray_us": t_ray * 1e6,
                     "z_per_sounder_ray": evals, "altimeter_ray_us": t_alt * 1e6, "hits": hits,
                     "slope_max": g.slope_max, "nodes": [len(g.east), len(g.north)]}
        rows.append([f"{name}.asc ({len(g.east)} x {len(g.north)})", f"{t_read * 1e3:.0f}", f"{t_z * 1e6:.2f}",
                     f"{t_first * 1e6:.1f}", f"{t_ray * 1e6:.0f}", f"{evals:.1f}", f"{t_alt * 1e6:.0f}",
                     f"{g.slope_max:.3f}"])
    b = Bottom(str(ROOT / "harness" / "profiles" / "jacksboro.csv"))
    rng = random.Random(1)
    poses = [(rng.uniform(20.0, 500.0), 0.0) for _ in range(a.rays)]
    poses = [(x, b.z(x) - rng.uniform(4.0, 15.0)) for x, _ in poses]
    t0 = time.perf_counter()
    for x, z in poses:
        b.z(x)
    t_z = (time.perf_counter() - t0) / len(poses)
    t0 = time.perf_counter()
    for x, z in poses:
        ray_range(b._z_profile, x, z, math.cos(e), math.sin(e), 50.0)
    t_ray = (time.perf_counter() - t0) / len(poses)
    res["profile_jacksboro_csv"] = {"z_us": t_z * 1e6, "sounder_ray_us": t_ray * 1e6}
    rows.append(["profile jacksboro.csv", "", f"{t_z * 1e6:.2f}", "", f"{t_ray * 1e6:.0f}", "", "", ""])
    table(f"Seabed grid costs on one core ({a.rays} random poses, sounder 30 deg down, range 50 m)",
          ["bottom", "read (ms)", "z (us)", "first touch of a cell (us)", "sounder ray (us)", "z per ray",
           "altimeter ray (us)", "slope_max"], rows)
    if a.out:
        write_json(a.out, res)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
