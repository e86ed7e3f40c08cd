"""Each user format of a seabed grid read in a test from a file the test writes (docs/EQUATIONS.md 21.7).

NetCDF written with real xarray (netCDF4), GeoTIFF with real rasterio, XYZ and ESRI ASCII as text; each
converted by ``harness.grids.convert`` (and ``auvbf grid``) to the ESRI ASCII grid the plants read, and
read back by the plants' own reader with its values checked at every node: the vertical convention,
the scaling, the degrees-to-metres projection about the centre, the crop.  A broken source (missing
cells, no grid variable, not a NetCDF file, uneven coordinates, nodata, rotated transform, unknown
extension, missing file) gives an error naming the file and what is wrong, and leaves no output file
(or the previous one untouched).
"""
import math
import os
import pathlib

import numpy as np
import pytest
import rasterio
import xarray as xr
from rasterio.transform import Affine

from auvcore.grid import GridError, read_grid
from harness.cli import main
from harness.grids import M_PER_DEG, GridConversionError, convert

LAT = np.linspace(48.0, 48.1, 11)            # 0.01 deg
LON = np.linspace(-125.0, -124.8, 21)        # 0.01 deg
ELEV = -100.0 - 3.0 * np.add.outer(np.arange(11.0), 0.5 * np.arange(21.0)) - np.add.outer(
    np.sin(np.arange(11.0)), np.cos(np.arange(21.0)))


def _nodes_equal(g, depth_south_first, decimals=3):
    rows = np.asarray(g.rows)
    assert rows.shape == np.asarray(depth_south_first).shape
    assert np.max(np.abs(rows - np.asarray(depth_south_first))) <= 0.5 * 10.0 ** -decimals + 1e-12


def _files(folder):
    return sorted(p.name for p in folder.iterdir())


def test_netcdf_lat_lon_elevation(tmp_path):
    src = tmp_path / "gebco.nc"
    xr.Dataset({"elevation": (("lat", "lon"), ELEV, {"units": "m"})},
               coords={"lat": ("lat", LAT, {"units": "degrees_north"}),
                       "lon": ("lon", LON, {"units": "degrees_east"})}).to_netcdf(src)
    dst = tmp_path / "out.asc"
    info = convert(src, dst, h_scale=0.05, v_scale=0.1, depth_offset=5.0)
    g = read_grid(str(dst))
    _nodes_equal(g, -ELEV * 0.1 + 5.0)
    lat_c = 48.05
    assert g.dn == pytest.approx(0.01 * M_PER_DEG * 0.05, rel=1e-6)
    assert g.de == pytest.approx(0.01 * M_PER_DEG * math.cos(math.radians(lat_c)) * 0.05, rel=1e-6)
    assert g.north[0] == 0.0 and g.east[0] == 0.0
    assert info["variable"] == "elevation" and info["degrees"] and info["source_up"]
    assert g.z(g.north[3], g.east[7]) == pytest.approx(-ELEV[3, 7] * 0.1 + 5.0, abs=5e-4)


def test_netcdf_descending_latitude_projected_depth_and_positive_attribute(tmp_path):
    src = tmp_path / "desc.nc"
    xr.Dataset({"Band1": (("latitude", "longitude"), ELEV[::-1, :])},
               coords={"latitude": LAT[::-1], "longitude": LON}).to_netcdf(src)
    convert(src, tmp_path / "a.asc")
    _nodes_equal(read_grid(str(tmp_path / "a.asc")), -ELEV)          # flipped back to ascending north
    # projected x/y in metres, a variable named depth (positive down)
    src = tmp_path / "proj.nc"
    x, y = 1000.0 + 25.0 * np.arange(21), 5000.0 + 20.0 * np.arange(11)
    xr.Dataset({"depth": (("y", "x"), -ELEV)}, coords={"x": ("x", x, {"units": "m"}),
                                                         "y": ("y", y, {"units": "m"})}).to_netcdf(src)
    info = convert(src, tmp_path / "b.asc", h_scale=0.5)
    g = read_grid(str(tmp_path / "b.asc"))
    _nodes_equal(g, -ELEV)
    assert (g.de, g.dn) == (12.5, 10.0) and not info["degrees"] and not info["source_up"]
    # z with the CF attribute positive = "down"; crop in source metres
    src = tmp_path / "z.nc"
    xr.Dataset({"z": (("y", "x"), -ELEV, {"positive": "down"})}, coords={"x": x, "y": y}).to_netcdf(src)
    convert(src, tmp_path / "c.asc", crop=(1100.0, 1300.0, 5040.0, 5100.0))
    _nodes_equal(read_grid(str(tmp_path / "c.asc")), -ELEV[2:6, 4:13])
    convert(src, tmp_path / "d.asc", positive="up")                          # an explicit convention wins
    _nodes_equal(read_grid(str(tmp_path / "d.asc")), ELEV)


def test_geotiff_projected_and_geographic(tmp_path):
    src = tmp_path / "utm.tif"
    with rasterio.open(src, "w", driver="GTiff", height=11, width=21, count=1, dtype="float64", crs="EPSG:32610",
                       transform=Affine(30.0, 0.0, 500000.0, 0.0, -30.0, 5330000.0)) as ds:
        ds.write(ELEV[::-1, :], 1)                                  # raster row 0 is the north
    convert(src, tmp_path / "utm.asc", h_scale=0.1, v_scale=0.1)
    g = read_grid(str(tmp_path / "utm.asc"))
    _nodes_equal(g, -ELEV * 0.1)
    assert g.de == pytest.approx(3.0) and g.dn == pytest.approx(3.0)
    src = tmp_path / "geo.tif"
    with rasterio.open(src, "w", driver="GTiff", height=11, width=21, count=1, dtype="float32", crs="EPSG:4326",
                       transform=Affine(0.01, 0.0, -125.005, 0.0, -0.01, 48.105)) as ds:
        ds.write(ELEV[::-1, :].astype("float32"), 1)
    convert(src, tmp_path / "geo.asc", decimals=2)
    g = read_grid(str(tmp_path / "geo.asc"))
    _nodes_equal(g, -ELEV.astype("float32").astype(float), decimals=2)
    assert g.dn == pytest.approx(0.01 * M_PER_DEG, rel=1e-6)
    assert g.de == pytest.approx(0.01 * M_PER_DEG * math.cos(math.radians(48.05)), rel=1e-5)


def test_xyz_and_esri_through_the_converter_and_the_plant_reader(tmp_path):
    xyz = tmp_path / "survey.xyz"
    xyz.write_text("easting_m northing_m depth_m\n" + "".join(
        f"{1000 + 5 * j} {2000 + 4 * i} {-ELEV[i, j]:.4f}\n" for i in range(11) for j in range(21)), encoding="utf-8")
    _nodes_equal(read_grid(str(xyz)), -ELEV, decimals=4)                      # the plant reads it as it is
    convert(xyz, tmp_path / "x.asc", h_scale=2.0, v_scale=0.5, depth_offset=-10.0)
    g = read_grid(str(tmp_path / "x.asc"))
    written = np.round(-ELEV, 4) * 0.5 - 10.0
    _nodes_equal(g, written)
    assert (g.de, g.dn) == (10.0, 8.0)
    asc = tmp_path / "x.asc"
    convert(asc, tmp_path / "y.asc", crop=(0.0, 40.0, 8.0, 24.0))            # crop an .asc in plant metres
    _nodes_equal(read_grid(str(tmp_path / "y.asc")), np.round(written, 3)[1:4, 0:5])


def _nan_nc(tmp_path):
    src = tmp_path / "holes.nc"
    e = ELEV.copy()
    e[4, 6] = np.nan
    e[5, 6] = np.nan
    xr.Dataset({"elevation": (("lat", "lon"), e)}, coords={"lat": LAT, "lon": LON}).to_netcdf(src)
    return src


BROKEN = {
    "missing cells": (_nan_nc, "2 of 231 cells are missing (NaN, fill or nodata), the first at x = -124.94"),
    "no variable": (lambda p: xr.Dataset({"a": (("lat",), LAT), "b": (("lon",), LON)}).to_netcdf(p / "v.nc")
                    or p / "v.nc", "no variable named elevation"),
    "not netcdf": (lambda p: (p / "t.nc").write_text("hello\n") and p / "t.nc", "is not a NetCDF file xarray can open"),
    "uneven": (lambda p: xr.Dataset({"elevation": (("lat", "lon"), ELEV)},
                                    coords={"lat": LAT + np.r_[0, 0.004, np.zeros(9)], "lon": LON}).to_netcdf(p / "u.nc")
               or p / "u.nc", "coordinate lat is not evenly spaced"),
    "unknown extension": (lambda p: (p / "g.json").write_text("{}") and p / "g.json", "unknown source extension '.json'"),
    "missing file": (lambda p: p / "none.tif", "cannot be read (no such file)"),
    "crop outside": (lambda p: xr.Dataset({"elevation": (("lat", "lon"), ELEV)}, coords={"lat": LAT, "lon": LON})
                     .to_netcdf(p / "c.nc") or p / "c.nc", "keeps 0 x 0 nodes"),
}


def _nodata_tif(p):
    src = p / "nodata.tif"
    e = ELEV[::-1, :].copy()
    e[0, 3] = -9999.0
    with rasterio.open(src, "w", driver="GTiff", height=11, width=21, count=1, dtype="float64", crs="EPSG:32610",
                       nodata=-9999.0, transform=Affine(30.0, 0.0, 500000.0, 0.0, -30.0, 5330000.0)) as ds:
        ds.write(e, 1)
    return src


def _rotated_tif(p):
    src = p / "rot.tif"
    with rasterio.open(src, "w", driver="GTiff", height=11, width=21, count=1, dtype="float64", crs="EPSG:32610",
                       transform=Affine(30.0, 5.0, 500000.0, 5.0, -30.0, 5330000.0)) as ds:
        ds.write(ELEV, 1)
    return src


BROKEN["nodata"] = (_nodata_tif, "1 of 231 cells are missing")
BROKEN["rotated"] = (_rotated_tif, "is rotated or sheared")


@pytest.mark.parametrize("case", sorted(BROKEN))
def test_a_broken_source_names_the_file_and_leaves_nothing(tmp_path, case):
    make, message = BROKEN[case]
    src = make(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    before = _files(out)
    crop = (0.0, 1.0, 0.0, 1.0) if case == "crop outside" else None
    with pytest.raises(GridConversionError) as e:
        convert(src, out / "g.asc", crop=crop)
    assert str(e.value).startswith(f"grid {src}"), str(e.value)
    assert message in str(e.value)
    assert isinstance(e.value, GridError) and isinstance(e.value, ValueError)
    assert _files(out) == before == []                          # no output, no temporary file


def test_a_failed_conversion_keeps_the_previous_output(tmp_path):
    dst = tmp_path / "g.asc"
    src = tmp_path / "ok.nc"
    xr.Dataset({"elevation": (("lat", "lon"), ELEV)}, coords={"lat": LAT, "lon": LON}).to_netcdf(src)
    convert(src, dst)
    text = dst.read_text()
    with pytest.raises(GridConversionError):
        convert(_nan_nc(tmp_path), dst)
    assert dst.read_text() == text and sorted(os.listdir(tmp_path)) == ["g.asc", "holes.nc", "ok.nc"]
    with pytest.raises(GridConversionError, match="the output must be an ESRI ASCII grid named .asc"):
        convert(src, tmp_path / "g.xyz")
    with pytest.raises(GridConversionError, match="h_scale = 0.0 must be finite and > 0"):
        convert(src, dst, h_scale=0.0)


def test_auvbf_grid_command(tmp_path, capsys):
    src = tmp_path / "gebco.nc"
    xr.Dataset({"elevation": (("lat", "lon"), ELEV)}, coords={"lat": LAT, "lon": LON}).to_netcdf(src)
    dst = tmp_path / "g.asc"
    assert main(["grid", str(src), str(dst), "--h-scale", "0.05", "--v-scale", "0.1", "--depth-offset", "5",
                 "--crop=-125,-124.9,48.0,48.05", "--decimals", "2"]) == 0
    out = capsys.readouterr().out
    assert f"wrote {dst}: 11 x 6 nodes (east x north)" in out and "degrees projected about the centre" in out
    _nodes_equal(read_grid(str(dst)), -ELEV[0:6, 0:11] * 0.1 + 5.0, decimals=2)
    assert main(["grid", str(_nan_nc(tmp_path)), str(tmp_path / "h.asc")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("auvbf: error: grid ") and "cells are missing" in err[0]
    assert not (tmp_path / "h.asc").exists()


def test_simulate_refuses_a_broken_grid_before_anything_runs(tmp_path, capsys):
    bad = tmp_path / "bad.xyz"
    bad.write_text("0 0 10\n10 0 10\n20 0 10\n0 10 10\n20 10 10\n", encoding="utf-8")
    out = tmp_path / "run"
    assert main(["simulate", "bottom-measured-6dof", "--set", f"plant.bottom={bad}", "--out", str(out),
                 "--fmu-dir", str(tmp_path / "fmus")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"auvbf: error: grid {bad}: incomplete grid: node (easting 10, northing 10) is missing, 1 of the "
                   "3 x 2 nodes in all"]
    assert not out.exists() and not (tmp_path / "fmus").exists()


def test_the_figures_draw_the_grid_under_the_track():
    from auvcore.grid import read_grid
    from fmu_6dof.params import SixDofParams
    from fmu_plant.params import PlantParams
    from harness.cli import plant_bottom
    f = str(pathlib.Path(__file__).resolve().parents[2] / "harness" / "grids" / "topobathy.asc")
    g = read_grid(f)
    xs = np.linspace(100.0, 400.0, 50)
    cols = {"x": xs, "y": 600.0 + 0.1 * (xs - 100.0)}
    b = plant_bottom(SixDofParams(bottom=f), cols)
    for x in (100.0, 250.0, 399.0):
        assert b.zfun(x)[0] == pytest.approx(g.z(x, 600.0 + 0.1 * (x - 100.0)), abs=1e-9)
    assert plant_bottom(SixDofParams(bottom=f), {"x": xs[::-1], "y": cols["y"]}) is None   # x not increasing
    assert plant_bottom(PlantParams(bottom=f)).zfun(250.0)[0] == g.z(250.0, 0.0)            # the 3-DOF plane y = 0


def _utm_tif(tmp_path):
    src = tmp_path / "utm.tif"
    with rasterio.open(src, "w", driver="GTiff", height=11, width=21, count=1, dtype="float64", crs="EPSG:32610",
                       transform=Affine(30.0, 0.0, 500000.0, 0.0, -30.0, 5330000.0)) as ds:
        ds.write(ELEV[::-1, :], 1)
    return src


def test_a_utm_origin_is_said_or_kept_with_its_crs_beside_the_grid(tmp_path, capsys):
    """Issue 29 item 9: a GeoTIFF's projected origin is not dropped without a word."""
    src = _utm_tif(tmp_path)
    sw = (500015.0, 5330000.0 - 10 * 30.0 - 15.0)                  # the south-west pixel centre
    assert main(["grid", str(src), str(tmp_path / "zero.asc")]) == 0
    out = capsys.readouterr().out.splitlines()
    assert "slope bound" in out[0] and " m/m (" in out[0] and " deg)" in out[0]
    assert out[1] == (f"  origin: the source's south-west node, east {sw[0]:.2f}, north {sw[1]:.2f} m (EPSG:32610), "
                      "is (0, 0) in the written grid (plant x north, y east from it); --keep-origin keeps the "
                      "source's coordinates and writes the CRS to a .prj")
    g0 = read_grid(str(tmp_path / "zero.asc"))
    assert (g0.e0, g0.n0) == (0.0, 0.0) and not (tmp_path / "zero.prj").exists()
    assert main(["grid", str(src), str(tmp_path / "kept.asc"), "--keep-origin"]) == 0
    assert "kept: the south-west node at east 500015.00, north 5329685.00 m (EPSG:32610); the CRS in" in \
        capsys.readouterr().out
    g = read_grid(str(tmp_path / "kept.asc"))
    assert (g.e0, g.n0) == sw and (g.de, g.dn) == (30.0, 30.0)
    assert g.rows == g0.rows                                         # the same values, only the origin moved
    assert g.z(sw[1] + 45.0, sw[0] + 75.0) == pytest.approx(g0.z(45.0, 75.0), abs=1e-9)
    prj = (tmp_path / "kept.prj").read_text()
    assert prj.startswith('PROJCS["WGS_1984_UTM_Zone_10N"')
    assert rasterio.crs.CRS.from_wkt(prj).to_epsg() == 32610
    # what cannot be kept is refused in one line, nothing written
    for args, needle in ((["--h-scale", "0.1"], "--keep-origin with h_scale = 0.1"),):
        assert main(["grid", str(src), str(tmp_path / "no.asc"), "--keep-origin"] + args) == 2
        err = capsys.readouterr().err.strip()
        assert "\n" not in err and needle in err
    geo = tmp_path / "geo.tif"
    with rasterio.open(geo, "w", driver="GTiff", height=11, width=21, count=1, dtype="float64", crs="EPSG:4326",
                       transform=Affine(0.01, 0.0, -125.005, 0.0, -0.01, 48.105)) as ds:
        ds.write(ELEV[::-1, :], 1)
    assert main(["grid", str(geo), str(tmp_path / "no.asc"), "--keep-origin"]) == 2
    assert "the source is in degrees" in capsys.readouterr().err
    assert not (tmp_path / "no.asc").exists() and not (tmp_path / "no.prj").exists()


@pytest.mark.parametrize("umask", [0o022, 0o027, 0o002])
def test_the_written_grid_gets_the_users_umask(tmp_path, umask):
    """Issue 29 item 9: not mkstemp's 0600."""
    src = _utm_tif(tmp_path)
    old = os.umask(umask)
    try:
        convert(src, tmp_path / "g.asc", keep_origin=True)
    finally:
        os.umask(old)
    for name in ("g.asc", "g.prj"):
        assert (tmp_path / name).stat().st_mode & 0o777 == 0o666 & ~umask, name
