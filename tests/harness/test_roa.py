"""Region of attraction maps on Dask (harness/campaigns/roa.py): the real FMUs, a real LocalCluster.

The map is small (2 x 2 grid, both controllers, 40 s per run at h = 0.005 s on
slope-limited) so the module stays well under a minute.  Known cells, from
runs of the FMUs at these settings: the adaptive controller started 10 m
shallower and 0.6 rad less nose-down (dz0 = -10, dtheta0 = -0.6) enters the
tube at 12.1 s and meets every part of the rule by 40 s; started 10 m deeper
and 0.6 rad more nose-down (dz0 = +10, dtheta0 = +0.6) it never enters the
tube in 40 s; the same converging start with 20 s is too short for the speed
to reach u_d (|u - u_d| >= 0.01 m/s at the end).  Speed is never asserted.
"""
import json
import math

import numpy as np
import pytest

from harness.cli import main
from harness.engines.cosim import run_cosim
from harness.outputs.metrics import summarize
from harness.campaigns.roa import (DEFAULT_GRID, ROA_COLUMNS, GridError, parse_grid, read_roa, run_cell, run_roa)
from harness.scenario import load_scenario
from harness.campaigns.sweep import convergence
from harness.engines.system import BASELINE_SYSTEM

SCENARIO = "slope-limited"
STEP = 0.005          # s, twice the scenario's step: the loop is stable and the cells keep their verdict
T_END = 40.0          # s
GRID = "dz0=-10:10:2,dtheta0=-0.6:0.6:2"
CONVERGES = ("adaptive", -10.0, -0.6)
DIVERGES = ("adaptive", 10.0, 0.6)
REL = 1e-12           # the same FMUs, step and start: the co-simulation is deterministic


@pytest.fixture(scope="module")
def roa_map(fmu_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("roa")
    return run_roa(SCENARIO, controllers=("adaptive", "baseline"), grid=GRID, workers=2, out_dir=out,
                   fmu_dir=fmu_dir, t_end=T_END, step_s=STEP, progress=False)


def _cell(rows, controller, dz0, dtheta0):
    sel = [r for r in rows if r["controller"] == controller and math.isclose(r["dz0"], dz0, abs_tol=1e-12)
           and math.isclose(r["dtheta0"], dtheta0, abs_tol=1e-12)]
    assert len(sel) == 1, sel
    return sel[0]


def _direct(fmu_dir, controller, dz0, dtheta0, t_end=T_END):
    """The same cell straight through run_cosim + convergence, no Dask."""
    sc0 = load_scenario(SCENARIO)
    sc = sc0.replace(plant={"z0": sc0.plant.z0 + dz0, "theta0": sc0.plant.theta0 + dtheta0})
    if controller == "baseline":
        bp = sc.baseline_params()
        r = run_cosim(sc, STEP, fmu_dir=fmu_dir, t_end=t_end, system=BASELINE_SYSTEM, controller_params=bp)
        u_d = bp.u_d
    else:
        r = run_cosim(sc, STEP, fmu_dir=fmu_dir, t_end=t_end)
        u_d = sc.controller.u_d
    return r, convergence(r.columns, u_d), summarize(r.columns, u_d)


def test_csv_has_one_row_per_controller_and_grid_point(roa_map):
    rows = read_roa(roa_map.out_dir / "roa.csv")
    assert [list(r) for r in rows[:1]] == [[n for n, _, _ in ROA_COLUMNS]]
    assert len(rows) == 2 * 2 * 2
    u0 = load_scenario(SCENARIO).plant.u0
    got = sorted((r["controller"], r["dz0"], r["dtheta0"], r["u0"]) for r in rows)
    want = sorted((c, dz, dth, u0) for c in ("adaptive", "baseline") for dz in (-10.0, 10.0) for dth in (-0.6, 0.6))
    assert len(set(got)) == len(got) == len(want)
    for g, w in zip(got, want):
        assert g[0] == w[0] and np.allclose(g[1:], w[1:], rtol=0, atol=1e-12)
    assert all(r["status"] == "ok" and r["reason"] == "" for r in rows)
    assert all(math.isclose(r["t_reached_s"], T_END, rel_tol=1e-9) for r in rows)
    assert all(r["converged"] in (0.0, 1.0) for r in rows)
    assert roa_map.rows and len(roa_map.rows) == len(rows)


def test_json_fractions_equal_the_csv_counts(roa_map):
    rows = read_roa(roa_map.out_dir / "roa.csv")
    doc = json.loads((roa_map.out_dir / "roa.json").read_text())
    assert doc["scenario"] == SCENARIO and doc["step_s"] == STEP and doc["t_end_s"] == T_END
    assert doc["grid"]["dz0"]["values"] == [-10.0, 10.0] and doc["grid"]["dtheta0"]["values"] == [-0.6, 0.6]
    assert doc["grid"]["size"] == 4 and doc["workers_seen"] == 2
    assert doc["wall_s"] > 0
    for c in ("adaptive", "baseline"):
        mine = [r for r in rows if r["controller"] == c]
        conv = sum(1 for r in mine if r["converged"] == 1)
        pc = doc["per_controller"][c]
        assert pc["runs"] == len(mine) == 4 and pc["converged"] == conv and pc["failed"] == 0
        assert math.isclose(pc["converged_fraction"], conv / len(mine), rel_tol=0, abs_tol=1e-15)
        assert math.isclose(roa_map.fractions[c], conv / len(mine), rel_tol=0, abs_tol=1e-15)
    assert 0 < roa_map.fractions["adaptive"] < 1             # the map has both kinds of cell


def test_known_cells_and_a_direct_cross_check(roa_map, fmu_dir):
    rows = read_roa(roa_map.out_dir / "roa.csv")
    good, bad = _cell(rows, *CONVERGES), _cell(rows, *DIVERGES)
    assert good["converged"] == 1 and bad["converged"] == 0
    assert bad["settle_time_s"] is None
    for key, row in ((CONVERGES, good), (DIVERGES, bad), (("baseline", -10.0, -0.6), None)):
        row = row or _cell(rows, *key)
        r, c, s = _direct(fmu_dir, *key)
        assert r.status == "ok"
        assert row["converged"] == (1 if c["converged"] else 0)
        if s["settle_time_s"] is None:
            assert row["settle_time_s"] is None
        else:
            assert math.isclose(row["settle_time_s"], s["settle_time_s"], rel_tol=REL)
        assert math.isclose(row["last_quarter_max_abs_z_F"], s["last_quarter_max_abs_z_F"], rel_tol=REL)
        assert math.isclose(row["max_abs_M"], s["max_abs_M"], rel_tol=REL)
    assert math.isclose(good["settle_time_s"], 12.05, abs_tol=0.1)       # tube entered once, about 12 s
    assert good["last_quarter_max_abs_z_F"] < 0.05


def test_figure_has_a_panel_per_controller(roa_map):
    import matplotlib.image
    (png,) = roa_map.figures
    assert png.name == "roa.png" and png.exists()
    img = matplotlib.image.imread(png)
    # figsize (4.6 * 2 + 0.4, 3.9 * 1 + 0.9) in at 110 dpi: 1056 x 528 px, +-2 px for rounding
    assert abs(img.shape[1] - 1056) <= 2 and abs(img.shape[0] - 528) <= 2
    green = (img[..., 1] > 0.45) & (img[..., 0] < 0.3) & (img[..., 2] < 0.3)     # tab:green cells
    assert green.mean() > 0.005                                                # at least one converged cell


def test_too_short_a_run_is_not_converged_through_the_cli(fmu_dir, tmp_path, capsys):
    out = tmp_path / "short"
    rc = main(["roa", SCENARIO, "--controller", "adaptive", "--grid", "dz0=-10,dtheta0=-0.6", "--workers", "1",
               "--t-end", "20", "--step", str(STEP), "--fmu-dir", str(fmu_dir), "--out", str(out)])
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    assert "adaptive: 0/1 converged (0.0 %)" in cap.out and "roa.csv" in cap.out
    (row,) = read_roa(out / "roa.csv")
    assert row["status"] == "ok" and row["converged"] == 0 and row["controller"] == "adaptive"
    r, c, _ = _direct(fmu_dir, "adaptive", -10.0, -0.6, t_end=20.0)
    assert not c["converged"] and not c["u_ok"]                                # the speed has not reached u_d
    assert math.isclose(row["last_quarter_max_abs_z_F"], float(np.max(np.abs(
        r.columns["z_F"][r.columns["time"] >= 15.0]))), rel_tol=REL)
    doc = json.loads((out / "roa.json").read_text())
    assert doc["per_controller"]["adaptive"]["converged_fraction"] == 0.0 and doc["controllers"] == ["adaptive"]
    assert (out / "roa.png").exists()


def test_a_failing_run_is_a_row_not_an_exception(tmp_path):
    sc = load_scenario(SCENARIO)
    row = run_cell({"controller": "adaptive", "dz0": 1.0, "dtheta0": 0.0, "u0": 0.3, "scenario": sc,
                    "fmu_dir": str(tmp_path / "no-fmus"), "step_s": STEP, "t_end": 1.0})
    assert row["status"] == "failed" and row["converged"] == 0 and row["dz0"] == 1.0
    assert row["reason"].startswith("FileNotFoundError") and "\n" not in row["reason"]


def test_grid_parser_defaults_and_values():
    sc = load_scenario(SCENARIO)
    g = parse_grid(None, sc)
    assert len(g.dz0) == DEFAULT_GRID["dz0"][2] == 9 and len(g.dtheta0) == DEFAULT_GRID["dtheta0"][2] == 7
    assert np.allclose(g.dz0, np.linspace(-10, 10, 9), rtol=0, atol=1e-12)
    assert np.allclose(g.dtheta0, np.linspace(-0.6, 0.6, 7), rtol=0, atol=1e-12)
    assert g.u0 == (sc.plant.u0,) and g.size == 63
    g = parse_grid(" dz0=-5:5:3 , u0=0.3:1.0:3", sc)
    assert np.allclose(g.dz0, (-5, 0, 5), rtol=0, atol=1e-12) and np.allclose(g.u0, (0.3, 0.65, 1.0), atol=1e-12)
    assert len(g.dtheta0) == 7 and g.size == 63 and len(g.points()) == 63
    assert parse_grid("dz0=2", sc).dz0 == (2.0,)
    assert parse_grid({"dz0": [3, -1], "dtheta0": 0.1}, sc).dz0 == (-1.0, 3.0)


@pytest.mark.parametrize("spec, words", [
    ("dq0=1:2:3", ("unknown key", "'dq0'")),
    ("dz0=-10:10:0", ("dz0", "count 0", ">= 1")),
    ("dtheta0=-0.6:0.6:-2", ("dtheta0", "count -2", ">= 1")),
    ("dz0=a:10:3", ("dz0", "'a'", "not a number")),
    ("u0=0.3:1.0:x", ("u0", "'x'", "not an integer")),
    ("dz0=5:-5:3", ("dz0", "LO 5", "< HI -5")),
    ("dz0=1:2:1", ("dz0", "count 1", "LO = HI")),
    ("dz0=nan", ("dz0", "'nan'", "finite")),
    ("dz0=1:2", ("dz0", "LO:HI:N")),
    ("dz0=1,dz0=2", ("'dz0'", "twice")),
    ("", ("empty",)),
])
def test_grid_parser_errors_name_key_value_and_limit(spec, words):
    with pytest.raises(GridError) as ei:
        parse_grid(spec, load_scenario(SCENARIO))
    msg = str(ei.value)
    assert isinstance(ei.value, ValueError) and "\n" not in msg
    for w in words:
        assert w in msg, msg


def test_cli_bad_grid_exits_2_with_one_line(tmp_path, capsys):
    out = tmp_path / "never"
    assert main(["roa", SCENARIO, "--grid", "dz0=-10:10:0", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("auvbf: error: ") and "dz0" in err and "count 0" in err
    assert main(["roa", SCENARIO, "--grid", "dtheta0=-3:3:3", "--out", str(out)]) == 2   # theta0 out of [-pi, pi]
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "theta0" in err and "dtheta0 = 3" in err
    assert not out.exists()                             # refused before anything is built or run


def test_a_resumed_map_reuses_every_recorded_cell_and_runs_only_the_missing(roa_map, fmu_dir, tmp_path):
    """--resume: the cells roa.journal records are taken as they are (their wall times too); the ones it
    lacks are run; the map equals the uninterrupted one."""
    import shutil
    out = tmp_path / "resumed"
    shutil.copytree(roa_map.out_dir, out, ignore=shutil.ignore_patterns("fmus"))
    lines = (out / "roa.journal").read_text().splitlines()
    (out / "roa.journal").write_text("\n".join(lines[:3]) + "\n")       # identity + two cells recorded
    res = run_roa(SCENARIO, controllers=("adaptive", "baseline"), grid=GRID, workers=2, out_dir=out,
                  fmu_dir=fmu_dir, t_end=T_END, step_s=STEP, progress=False, plots=False, resume=True)
    kept = {json.loads(ln)["task"] for ln in lines[1:3]}
    for i, (a, b) in enumerate(zip(res.rows, roa_map.rows)):
        if i in kept:
            assert a == b                                            # reused, not rerun: even wall_s is equal
        else:
            assert {k: v for k, v in a.items() if k != "wall_s"} == {k: v for k, v in b.items() if k != "wall_s"}
    with pytest.raises(ValueError, match="another campaign"):
        run_roa(SCENARIO, controllers=("adaptive",), grid=GRID, workers=1, out_dir=out, fmu_dir=fmu_dir,
                t_end=T_END, step_s=STEP, progress=False, plots=False, resume=True)
