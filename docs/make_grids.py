"""Write the shipped seabed grids of harness/grids/ (docs/EQUATIONS.md 21.8).

    python docs/make_grids.py            # (re)write them and harness/grids/README.md
    python docs/make_grids.py --check    # exit 1 if a shipped file differs from what this writes

Both are ESRI ASCII grids of **elevations** (negative below the surface: the plants' default
``bottom_positive = "auto"`` reads an ``.asc`` as up, so depth = -value), nodes at
``xllcenter + j dx`` east and ``yllcenter + i dy`` north with the centres of the south-west node at
(0, 0): the plant's origin is that node, x north, y east.  Both are scaled by the same factor in the
two horizontal directions and in depth, so the slopes are the real ones.

* ``jacksboro.asc``: terrain.  Rows 29-198, columns 225-354 of the digital elevation model
  ``jacksboro_fault_dem.npz`` that matplotlib distributes as sample data (3 arc-second cells, the
  Jacksboro Fault area of Campbell County, Tennessee, USA; the same file as harness/profiles/
  jacksboro.csv, whose row 112 columns 250-349 lie inside it), turned into a depth (higher ground =
  shallower), scaled 1:20: depth = 20 m + (highest elevation - elevation) / 20.  Licence: distributed
  with matplotlib under the matplotlib licence (PSF-based, BSD-compatible); the elevations are a US
  Geological Survey DEM (a US Government work, public domain).
* ``topobathy.asc``: real bathymetry.  Rows 0-17, columns 0-24 of matplotlib's sample
  ``topobathy.npz`` (elevation ``topo`` in m on a longitude/latitude grid: longitude 234.02-237.98 E
  (126.0-122.0 W), latitude 48.02-49.98 N, 1/30 degree east by 0.0223-0.0214 degree north
  (evenly spaced in Mercator y), about 2.4 km x 2.5 km cells: Vancouver Island, the Strait of Georgia and the Pacific off Washington
  State); the window is the sea floor south-west of Cape Flattery (every node below the sea surface),
  projected by a local equirectangular projection about the window's centre (111320 m per degree of
  latitude, 111320 cos(latitude) per degree of longitude, the mean node spacing of the window's coordinates), scaled 1:48 so that the window is about 1.2 km x 0.9 km: depth = 10 m - elevation / 48.
  Licence: distributed with matplotlib under the matplotlib licence; matplotlib does not state the
  data's source (its sample_data README names none).
"""
import argparse
import math
import pathlib
import sys

OUT = pathlib.Path(__file__).resolve().parent.parent / "harness" / "grids"

#: Metres per degree of latitude (as docs/make_profiles.py and harness/grids.py).
M_PER_DEG = 111320.0

JACKSBORO = {"rows": (29, 199), "cols": (225, 355), "scale": 20.0, "depth_top": 20.0, "decimals": 2}
TOPOBATHY = {"rows": (0, 18), "cols": (0, 25), "scale": 48.0, "depth0": 10.0, "decimals": 3}


def _esri(rows_north_first, dx, dy, decimals):
    """ESRI ASCII text of elevations, rows north first, the south-west node centre at (0, 0)."""
    head = (f"ncols {len(rows_north_first[0])}\nnrows {len(rows_north_first)}\nxllcenter 0\nyllcenter 0\n"
            f"dx {dx:.6f}\ndy {dy:.6f}\n")
    body = "".join(" ".join(f"{v:.{decimals}f}" for v in r) + "\n" for r in rows_north_first)
    return head + body


def jacksboro():
    """(text, stats) of the terrain grid (see the module docstring)."""
    import numpy as np
    from matplotlib import cbook
    j = JACKSBORO
    with np.load(cbook.get_sample_data("jacksboro_fault_dem.npz", asfileobj=False)) as dem:
        elev = dem["elevation"].astype(float)
        nrow = elev.shape[0]
        lat_step = (float(dem["ymax"]) - float(dem["ymin"])) / (nrow - 1)      # < 0: row 0 is the north
        (r0, r1), (c0, c1) = j["rows"], j["cols"]
        win = elev[r0:r1, c0:c1]
        lat_c = float(dem["ymin"]) + 0.5 * (r0 + r1 - 1) * lat_step
        lon0 = float(dem["xmin"]) + c0 * float(dem["dx"])
        dx = float(dem["dx"]) * M_PER_DEG * math.cos(math.radians(lat_c)) / j["scale"]
        dy = abs(float(dem["dy"])) * M_PER_DEG / j["scale"]
        lat_n, lat_s = float(dem["ymin"]) + r0 * lat_step, float(dem["ymin"]) + (r1 - 1) * lat_step
    depth = j["depth_top"] + (win.max() - win) / j["scale"]
    text = _esri((-depth).tolist(), dx, dy, j["decimals"])
    about = (f"terrain: rows {r0}-{r1 - 1} (latitude {lat_n:.4f} to {lat_s:.4f} N), columns {c0}-{c1 - 1} "
             f"(longitude {lon0:.4f} E eastwards) of matplotlib's sample DEM jacksboro_fault_dem.npz (Jacksboro "
             "Fault area, Campbell County, Tennessee, USA; 3 arc-second cells), scaled 1:20 in both horizontal "
             "directions and in depth (slopes unchanged): depth = 20 m + (highest elevation - elevation) / 20. "
             "Licence: matplotlib licence (sample data); the elevations are a USGS DEM (public domain).")
    return text, about


def topobathy():
    """(text, stats) of the bathymetry grid (see the module docstring)."""
    import numpy as np
    from matplotlib import cbook
    t = TOPOBATHY
    with np.load(cbook.get_sample_data("topobathy.npz", asfileobj=False)) as d:
        topo = d["topo"].astype(float)
        lon = d["longitude"].astype(float)
        lat = d["latitude"].astype(float)
    (r0, r1), (c0, c1) = t["rows"], t["cols"]
    win = topo[r0:r1, c0:c1]                          # latitude ascending: row 0 is the south
    if not (win < 0.0).all():
        raise ValueError("topobathy window holds land")
    lat_c = 0.5 * (lat[r0] + lat[r1 - 1])
    # the file's latitudes are evenly spaced in Mercator y (the spacing falls as cos(latitude)): the window's
    # mean spacing, and the largest distance (scaled) of a written node row from its projected latitude
    dlat = (lat[r1 - 1] - lat[r0]) / (r1 - 1 - r0)
    dlon = (lon[c1 - 1] - lon[c0]) / (c1 - 1 - c0)
    dx = dlon * M_PER_DEG * math.cos(math.radians(lat_c)) / t["scale"]
    dy = dlat * M_PER_DEG / t["scale"]
    off = max(abs((lat[r0 + k] - lat[r0] - k * dlat) * M_PER_DEG / t["scale"]) for k in range(r1 - r0))
    depth = t["depth0"] - win / t["scale"]
    text = _esri((-depth[::-1]).tolist(), dx, dy, t["decimals"])
    about = (f"real bathymetry: rows {r0}-{r1 - 1} (latitude {lat[r0]:.3f}-{lat[r1 - 1]:.3f} N), columns "
             f"{c0}-{c1 - 1} (longitude {lon[c0]:.3f}-{lon[c1 - 1]:.3f} E, i.e. {360 - lon[c0]:.3f}-"
             f"{360 - lon[c1 - 1]:.3f} W) of matplotlib's sample topobathy.npz (the continental shelf and slope "
             f"west-southwest of Cape Flattery, off the Olympic Peninsula and southern Vancouver Island; elevations {win.min():.0f} to {win.max():.0f} m on "
             f"cells of {dx * t['scale']:.0f} m x {dy * t['scale']:.0f} m), projected by a local equirectangular "
             "projection about the window's centre and scaled 1:48 in both horizontal directions and in depth "
             "(slopes unchanged): depth = 10 m - elevation / 48. The file's latitudes are evenly spaced in "
             f"Mercator y (spacing {(lat[1] - lat[0]):.5f} deg at {lat[0]:.2f} N, {(lat[-1] - lat[-2]):.5f} deg at "
             f"{lat[-1]:.2f} N); the grid takes the window's mean spacing, so a node row lies at most {off:.2f} m "
             "(scaled) from its projected latitude. Licence: matplotlib licence (sample data); matplotlib does "
             "not state the data's source (its sample_data README names none).")
    return text, about


GRIDS = {"jacksboro": jacksboro, "topobathy": topobathy}


def stats(path):
    """Size, extent, depth range and slope statistics of a written grid through auvcore.grid (the plant's reader)."""
    from auvcore.grid import read_grid
    g = read_grid(str(path))
    def inside(c, k, n, d):                # a node's coordinate, nudged into the grid at its edges
        return c + 1e-6 * d if k == 0 else c - 1e-6 * d if k == n - 1 else c
    nn, ne = len(g.north), len(g.east)
    slopes = [math.hypot(*g.gradient(inside(g.north[i], i, nn, g.dn), inside(g.east[j], j, ne, g.de)))
              for i in range(nn) for j in range(ne)]
    slopes.sort()
    fine = max(math.hypot(*g.gradient(g.north[0] + a * g.dn / 4, g.east[0] + b * g.de / 4))
               for a in range(4 * (nn - 1) + 1) for b in range(4 * (ne - 1) + 1))
    pick = lambda q: slopes[min(len(slopes) - 1, int(q * len(slopes)))]       # noqa: E731
    return {"nodes": f"{len(g.east)} x {len(g.north)} (east x north)",
            "extent": f"{g.east[-1] - g.east[0]:.1f} m east x {g.north[-1] - g.north[0]:.1f} m north",
            "cells": f"{g.de:.3f} m x {g.dn:.3f} m",
            "depth": f"{g.depth_min:.2f}-{g.depth_max:.2f} m",
            "slope": (f"|grad z| at the nodes: median {pick(0.5):.3f}, 90 % {pick(0.9):.3f}, 99 % {pick(0.99):.3f}, "
                      f"max {slopes[-1]:.3f} ({math.degrees(math.atan(slopes[-1])):.1f} deg); of the interpolant on a lattice of "
                      f"4 x 4 points a cell: max {fine:.3f} ({math.degrees(math.atan(fine)):.1f} deg); bound slope_max "
                      f"{g.slope_max:.3f}"),
            "bytes": path.stat().st_size}


def readme(abouts, figures):
    lines = ["# Seabed grids", "",
             "Written by `python docs/make_grids.py` (`--check` compares). ESRI ASCII grids of elevations (m, "
             "negative below the surface; the plants read an `.asc` as elevations by default, "
             "`bottom_positive = \"auto\"`), the south-west node at plant (x, y) = (0, 0), x north, y east. "
             "docs/EQUATIONS.md 21 (section 21.8 for these files). Each is scaled by one factor in both "
             "horizontal directions and in depth, so its slopes are the real ones.", ""]
    for name, about in abouts.items():
        f = figures[name]
        lines += [f"## `{name}.asc`", "", about, "",
                  f"- nodes {f['nodes']}, cells {f['cells']}, extent {f['extent']}, {f['bytes']} bytes",
                  f"- depth {f['depth']}",
                  f"- {f['slope']}", ""]
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare with the shipped files instead of writing")
    a = ap.parse_args(argv)
    OUT.mkdir(parents=True, exist_ok=True)
    bad = []
    texts, abouts = {}, {}
    for name, make in GRIDS.items():
        texts[f"{name}.asc"], abouts[name] = make()
    for fname, text in texts.items():
        f = OUT / fname
        if a.check:
            if not f.exists() or f.read_text(encoding="utf-8") != text:
                bad.append(fname)
        else:
            f.write_text(text, encoding="utf-8")
            print(f"wrote {f}")
    if not bad:
        figures = {name: stats(OUT / f"{name}.asc") for name in GRIDS}
        text = readme(abouts, figures)
        f = OUT / "README.md"
        if a.check:
            if not f.exists() or f.read_text(encoding="utf-8") != text:
                bad.append("README.md")
        else:
            f.write_text(text, encoding="utf-8")
            print(f"wrote {f}")
            for name, fig in figures.items():
                print(name, fig)
    if bad:
        print(f"differ from docs/make_grids.py: {', '.join(bad)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent))
    sys.exit(main())
