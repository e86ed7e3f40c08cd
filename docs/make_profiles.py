"""Write the shipped bottom profiles of harness/profiles/ (docs/EQUATIONS.md 16.7).

    python docs/make_profiles.py            # (re)write them
    python docs/make_profiles.py --check    # exit 1 if a shipped file differs from what this writes

Every file is a plain CSV with a unit-suffixed header ``x_m,depth_m`` (depth
positive down, metres) on its first line; what each is, and the real one's
source and licence, are in harness/profiles/README.md beside them.

* ``slope.csv``, ``sine.csv``, ``step.csv``, ``rough.csv``, ``trench.csv``: synthetic bottoms.
* ``jacksboro.csv``: a real terrain transect.  It is row 112, columns 250-349
  of the digital elevation model ``jacksboro_fault_dem.npz`` that matplotlib
  distributes as sample data (``matplotlib.cbook.get_sample_data``; 3 arc-second
  cells, the Jacksboro Fault area of Campbell County, Tennessee, USA), turned
  into a depth (higher ground = shallower) and scaled 1:20 in both directions,
  so its slopes are the terrain's own.  Licence: distributed with matplotlib
  under the matplotlib licence (PSF-based, BSD-compatible); the elevations are
  a US Geological Survey digital elevation model (matplotlib's examples name
  the area, not the survey; a USGS product is a US Government work in the
  public domain).  The same command rebuilds the file from the installed
  matplotlib.
* ``jacksboro_descent.csv`` (issue 21): another row of the same DEM, row 68, columns 300-399, made
  the same way (depth = 40 m - elevation change / 20, 1:20 in both axes, so its slopes are the
  terrain's): a 7 m climb of up to 23 deg, then a 9 m descent of up to 35 deg (0.70) over 15 m.
* ``topobathy_slope.csv`` (issue 21): real bathymetry, column 1 (longitude 234.05 E, i.e.
  125.95 W) of matplotlib's sample ``topobathy.npz`` (2 arc-minute cells, the north-east Pacific off
  Vancouver Island), rows 39 down to 0 running south: the continental slope from 67 m to 1437 m deep.
  Scaled 1:250 along the track and 1:83.33 in depth (a vertical exaggeration of 3: the real slopes, at
  most 0.164 = 9.3 deg over a 2.5 km cell, become at most 0.49 = 26 deg), the first sample put at 30 m.
  Same licence as the sample data above (matplotlib's examples do not name the survey).
* ``descent30.csv`` (issue 21): synthetic, level at 40 m, a 30 deg descent of 23 m, level.
"""
import argparse
import math
import pathlib
import random
import sys

OUT = pathlib.Path(__file__).resolve().parent.parent / "harness" / "profiles"

#: The real transect: DEM row, first column, number of samples, scale (both axes), depth of the first sample.
JACKSBORO = {"row": 112, "col0": 250, "n": 100, "scale": 20.0, "depth0": 40.0}
#: The real transect with a descent steeper than 20 deg (issue 21): the same DEM, made the same way.
JACKSBORO_DESCENT = {"row": 68, "col0": 300, "n": 100, "scale": 20.0, "depth0": 40.0}
#: Real bathymetry (issue 21): topobathy.npz column, first row, rows, scales along the track and in depth, first depth.
TOPOBATHY = {"col": 1, "row0": 0, "n": 40, "scale_x": 250.0, "exaggeration": 3.0, "depth0": 30.0}


def _fmt(rows):
    return "".join(f"{x:.3f},{d:.3f}\n" for x, d in rows)


def slope():
    pts = [(0.0, 40.0), (80.0, 40.0), (130.0, 25.0), (230.0, 25.0), (280.0, 37.0), (400.0, 37.0)]
    return ("# synthetic slope: level 40 m, a 0.3 rise to 25 m, level, a 0.24 descent to 37 m\n", pts)


def sine():
    pts = [(float(x), 40.0 + 5.0 * math.sin(2.0 * math.pi * x / 120.0)) for x in range(0, 401, 2)]
    return ("# synthetic sine: depth 40 + 5 sin(2 pi x / 120 m)\n", pts)


def step():
    pts = [(0.0, 40.0), (150.0, 40.0), (153.0, 32.0), (300.0, 32.0), (303.0, 40.0), (400.0, 40.0)]
    return ("# synthetic step: an 8 m rise over 3 m at x = 150 m (slope 2.7, far steeper than the vehicle can\n"
            "# climb) and an 8 m drop at x = 300 m\n", pts)


def rough():
    rng = random.Random(13)
    waves = [(rng.uniform(1.0, 3.0), rng.uniform(20.0, 80.0), rng.uniform(0.0, 2 * math.pi)) for _ in range(4)]
    pts = []
    for x in range(0, 401, 2):
        d = 40.0 + sum(a * math.sin(2 * math.pi * x / lam + ph) for a, lam, ph in waves) + rng.gauss(0.0, 0.15)
        pts.append((float(x), d))
    return ("# synthetic rough bottom: four seeded sines (1-3 m, 20-80 m) and 0.15 m seeded roughness every 2 m\n",
            pts)


def jacksboro(j=None, what="real terrain transect"):
    """The real transect (see the module docstring): depth from a row of matplotlib's sample DEM."""
    import numpy as np
    from matplotlib import cbook
    j = j or JACKSBORO
    with np.load(cbook.get_sample_data("jacksboro_fault_dem.npz", asfileobj=False)) as dem:
        elev = dem["elevation"][j["row"], j["col0"]:j["col0"] + j["n"]].astype(float)
        lat_step = (float(dem["ymax"]) - float(dem["ymin"])) / (dem["elevation"].shape[0] - 1)
        lat = float(dem["ymin"]) + j["row"] * lat_step
        lon0 = float(dem["xmin"]) + j["col0"] * float(dem["dx"])
        cell = float(dem["dx"]) * 111320.0 * math.cos(math.radians(lat))       # m per DEM column
    pts = [(i * cell / j["scale"], j["depth0"] - (e - elev[0]) / j["scale"]) for i, e in enumerate(elev)]
    head = (f"# {what}, scaled 1:{j['scale']:g} in x and depth (slopes unchanged): row {j['row']}, "
            f"columns {j['col0']}-{j['col0'] + j['n'] - 1} of matplotlib's sample DEM jacksboro_fault_dem.npz\n"
            f"# (Jacksboro Fault area, Tennessee, USA; latitude {lat:.4f}, "
            f"longitude {lon0:.4f} eastwards, 3 arc-second cells of {cell:.1f} m)\n"
            "# depth = 40 m - (elevation - first elevation) / 20; licence: matplotlib licence (sample data), "
            "elevations from a USGS DEM (public domain); docs/make_profiles.py\n")
    return head, pts


def jacksboro_descent():
    """A second real transect of the same DEM with a descent steeper than 20 deg (issue 21)."""
    return jacksboro(JACKSBORO_DESCENT, "a real terrain transect with a 35 deg descent")


def topobathy_slope():
    """Real bathymetry (issue 21): a north-running column of matplotlib's sample topobathy.npz, exaggerated 4x."""
    import numpy as np
    from matplotlib import cbook
    t = TOPOBATHY
    r0, r1 = t["row0"], t["row0"] + t["n"] - 1
    with np.load(cbook.get_sample_data("topobathy.npz", asfileobj=False)) as tb:
        topo = tb["topo"][r0:r1 + 1, t["col"]].astype(float)[::-1]              # southwards: row r1 first
        lat = tb["latitude"].astype(float)
        lon = float(tb["longitude"][t["col"]])
    cell = (lat[1] - lat[0]) * 111320.0                                      # m per row (north)
    scale_z = t["scale_x"] / t["exaggeration"]
    pts = [(i * cell / t["scale_x"], t["depth0"] + (topo[0] - e) / scale_z) for i, e in enumerate(topo)]
    head = (f"# real bathymetry, column {t['col']} (longitude {lon:.4f} E = {360.0 - lon:.4f} W), rows {r1} down to "
            f"{r0}, southwards (latitude {lat[r1]:.4f} to {lat[r0]:.4f}), of matplotlib's sample topobathy.npz\n"
            f"# (north-east Pacific off Vancouver Island: the continental slope, {-topo.max():.0f} m to "
            f"{-topo.min():.0f} m deep, 2 arc-minute cells of {cell:.0f} m north-south)\n"
            f"# scaled 1:{t['scale_x']:g} along the track and 1:{scale_z:.2f} in depth (vertical exaggeration "
            f"{t['exaggeration']:g}: slopes {t['exaggeration']:g} times the real ones); depth = {t['depth0']:g} m + "
            "(first elevation - elevation) / 83.33; licence: matplotlib licence (sample data); docs/make_profiles.py\n")
    return head, pts


def descent30():
    drop = 40.0 * math.tan(math.radians(30.0))
    pts = [(0.0, 40.0), (120.0, 40.0), (160.0, 40.0 + drop), (400.0, 40.0 + drop)]
    return (f"# synthetic 30 deg descent: level at 40 m, down {drop:.1f} m over 40 m from x = 120 m (slope 0.577), "
            "level\n", pts)


def trench():
    pts = [(0.0, 40.0), (120.0, 40.0), (125.0, 62.0), (200.0, 62.0), (204.0, 40.0), (400.0, 40.0)]
    return ("# synthetic trench: 22 m deep between x = 125 and 200 m, beyond a 15 m sensor range, with walls of\n"
            "# slope 4.4 and 5.5 (the dropout and rising-wall case)\n", pts)


PROFILES = {"slope": slope, "sine": sine, "step": step, "rough": rough, "trench": trench, "jacksboro": jacksboro,
            "jacksboro_descent": jacksboro_descent, "topobathy_slope": topobathy_slope, "descent30": descent30}


def render(name):
    """The profile as a plain CSV (the header first: every CSV reader takes it as it is) and its description."""
    head, pts = PROFILES[name]()
    about = " ".join(ln[2:].strip() for ln in head.splitlines())
    return "x_m,depth_m\n" + _fmt(pts), about


def readme(abouts):
    lines = ["# Bottom profiles", "",
             "Written by `python docs/make_profiles.py` (`--check` compares). Each file is a plain CSV, "
             "`x_m,depth_m` (metres, depth positive down), the header first. docs/EQUATIONS.md 15.2 and 16.7.", ""]
    lines += [f"- `{name}.csv`: {about}" for name, about in abouts.items()]
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare with the shipped files instead of writing")
    a = ap.parse_args(argv)
    OUT.mkdir(parents=True, exist_ok=True)
    bad = []
    files, abouts = {}, {}
    for name in PROFILES:
        files[f"{name}.csv"], abouts[name] = render(name)
    files["README.md"] = readme(abouts)
    for fname, text in files.items():
        f = OUT / fname
        if a.check:
            if not f.exists() or f.read_text(encoding="utf-8") != text:
                bad.append(f.name)
        else:
            f.write_text(text, encoding="utf-8")
            print(f"wrote {f}")
    if bad:
        print(f"differ from docs/make_profiles.py: {', '.join(bad)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
