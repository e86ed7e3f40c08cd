"""What a new user trips on (issue 29, items 1-6): a misspelled key, --set on every table, rounded XYZ grids, a
relative bottom file inside an FMU, an output folder that cannot be written, results.csv of the size wanted.

Each bad input: exit 2, one line naming the key or the folder (with the closest valid key), no traceback,
nothing written.
"""
import gzip
import json
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from harness.cli import apply_sets, main
from harness.outputs.results import read_csv
from harness.scenario import SCENARIO_DIR, OutputSpec, ScenarioError, load_scenario
from tests.helpers import one_line


def _edited(tmp_path, name, old, new, file="bad.toml"):
    text = (SCENARIO_DIR / f"{name}.toml").read_text()
    assert old in text, old
    p = tmp_path / file
    p.write_text(text.replace(old, new, 1))
    return p


def _refused(capsys, argv, out, *needles):
    """Run the CLI: exit 2, one line holding every needle, no traceback, ``out`` not created."""
    rc = main(argv)
    err = one_line(capsys.readouterr().err)
    assert rc == 2, err
    for n in needles:
        assert n in err, (n, err)
    assert not pathlib.Path(out).exists()
    return err


# ------------------------------------------------------------------------------------------------ item 1
@pytest.mark.parametrize("name, old, new, needles", [
    ("slope", "t_end = 200.0", "tend = 200.0", ("[scenario] has unknown key 'tend'", "did you mean 't_end'?")),
    ("slope", "t_end = 200.0", "t_end = 200.0\nstep = 0.01", ("unknown key 'step'", "did you mean 'step_s'?")),
    ("slope-6dof", 'system = "closed_loop_6dof.toml"', 'sytem = "closed_loop_6dof.toml"',
     ("[scenario] has unknown key 'sytem'", "did you mean 'system'?")),
    ("slope", "[plant]\n", "[plant]\nm_uu = -1.0\n", ("[plant] has unknown key 'm_uu'", "did you mean 'm_u'?",
                                                      "fields of PlantParams in fmu_plant/params.py")),
    ("slope", "[controller]\n", "[controler]\n", ("unknown table(s) ['controler']", "did you mean 'controller'?")),
    ("slope", "[plant]\n", "[output]\ninterval = 0.1\n[plant]\n", ("[output] has unknown key 'interval'",
                                                                    "did you mean 'interval_s'?")),
    ("slope", "[plant]\n", "[output]\nformat = \"csv.gzip\"\n[plant]\n", ("format = 'csv.gzip'",
                                                                          "did you mean 'csv.gz'?")),
])
def test_a_misspelled_key_is_refused_naming_the_closest_one(tmp_path, capsys, name, old, new, needles):
    f = _edited(tmp_path, name, old, new)
    with pytest.raises(ScenarioError) as e:
        load_scenario(f)
    for n in needles:
        assert n in str(e.value)
    out = tmp_path / "out"
    err = _refused(capsys, ["simulate", str(f), "--no-plots", "--out", str(out)], out, "bad.toml", *needles)
    assert len(err) < 300                                   # the closest key, not the list of 60 fields


# ------------------------------------------------------------------------------------------------ item 2
def test_set_reaches_every_table():
    sc = load_scenario("slope-6dof")
    s = apply_sets(sc, ["scenario.t_end=12.5", "scenario.step_s=0.005", "scenario.name=mine", "heading.Kp_psi=2.5",
                        "plant.V_c=0.1", "controller.k0=40", "baseline.Kp_theta=3", "output.interval_s=0.05",
                        "output.columns=time,x,z", "output.format=csv.gz"])
    assert (s.t_end, s.step_s, s.name) == (12.5, 0.005, "mine")
    assert s.params("heading").Kp_psi == 2.5 and s.plant.V_c == 0.1 and s.controller.k0 == 40.0
    assert s.baseline_params().Kp_theta == 3.0
    assert s.output == OutputSpec(0.05, ("time", "x", "z"), "csv.gz")
    assert (sc.t_end, sc.output) == (load_scenario("slope-6dof").t_end, OutputSpec())      # the original unchanged


@pytest.mark.parametrize("item, needles", [
    ("scenario.tend=5", ("[scenario] has unknown key 'tend'", "did you mean 't_end'?")),
    ("scenaro.t_end=5", ("unknown section 'scenaro'", "did you mean 'scenario'?")),
    ("scenario.t_end=-5", ("t_end = -5.0", "> 0")),
    ("scenario.t_end=long", ("scenario.t_end is a number, got 'long'",)),
    ("scenario.system=closed_loop_6dof.toml", ("scenario.system cannot be set from the command line",)),
    ("plant.m_uu=3", ("[plant] has unknown key 'm_uu'", "did you mean 'm_u'?")),
    ("output.colums=x", ("[output] has unknown key 'colums'", "did you mean 'columns'?")),
    ("output.interval_s=-1", ("interval_s = -1.0", ">= 0")),
])
def test_a_bad_set_is_one_line_naming_the_key(tmp_path, capsys, item, needles):
    out = tmp_path / "out"
    _refused(capsys, ["simulate", "slope", "--engine", "monolithic", "--no-plots", "--out", str(out), "--set", item],
             out, *needles)


def test_set_scenario_t_end_is_the_run_length(tmp_path):
    out = tmp_path / "m"
    assert main(["simulate", "slope", "--engine", "monolithic", "--no-plots", "--out", str(out),
                 "--set", "scenario.t_end=1.5"]) == 0
    cols = read_csv(out / "results.csv")
    assert cols["time"][-1] == 1.5 and json.loads((out / "summary.json").read_text())["t_end"] == 1.5


# ------------------------------------------------------------------------------------------------ item 5
def test_an_output_folder_that_is_a_file_is_refused_before_the_run(tmp_path, capsys):
    f = tmp_path / "afile"
    f.write_text("mine\n")
    for out, needle in ((f, f"output folder {f}: is a file, not a folder"),
                        (f / "run", f"output folder {f / 'run'}: cannot be created: {f} is a file, not a folder")):
        rc = main(["simulate", "slope", "--no-plots", "--out", str(out), "--set", "scenario.t_end=0.5"])
        err = one_line(capsys.readouterr().err)
        assert rc == 2 and needle in err, err
    assert f.read_text() == "mine\n" and sorted(p.name for p in tmp_path.iterdir()) == ["afile"]
    # auvbf grid names what is wrong with the folder too (it said "does not exist")
    rc = main(["grid", str(pathlib.Path("harness/grids/jacksboro.asc").resolve()), str(f / "g.asc")])
    err = one_line(capsys.readouterr().err)
    assert rc == 2 and f"output folder {f}: is a file, not a folder" in err, err


@pytest.mark.parametrize("argv", [["stability", "slope"], ["compare", "slope"], ["sweep", "slope", "--runs", "2"],
                                  ["roa", "slope", "--grid", "dz0=-1:1:2,dtheta0=0:0:1"]])
def test_every_command_that_writes_a_folder_checks_it_first(tmp_path, capsys, argv):
    f = tmp_path / "afile"
    f.write_text("mine\n")
    rc = main(argv + ["--out", str(f / "run")])
    err = one_line(capsys.readouterr().err)
    assert rc == 2 and f"output folder {f / 'run'}: cannot be created: {f} is a file, not a folder" in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


def test_a_read_only_output_folder_is_refused_before_the_run():
    """A 0555 folder is read-only to an ordinary user; root writes into it anyway (its capabilities CAP_DAC_OVERRIDE
    and CAP_DAC_READ_SEARCH override the mode), so under root the refused runs are made by a fresh ``auvbf`` process
    without those two capabilities: root then meets the folder's mode as its owner does, r-x; in a folder of /tmp,
    as pytest's own is private to root."""
    import shutil
    import tempfile
    top = pathlib.Path(tempfile.mkdtemp(prefix="auvbf-ro-"))
    try:
        _read_only_case(top)
    finally:
        for d in top.rglob("*"):
            if d.is_dir():
                d.chmod(0o755)
        shutil.rmtree(top)


def _read_only_case(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    assert main(["simulate", "slope", "--engine", "monolithic", "--no-plots", "--out", str(tmp_path / "ok"),
                 "--set", "scenario.t_end=0.1"]) == 0
    tmp_path.chmod(0o755)
    ro.chmod(0o555)
    for out, needle in ((ro, f"output folder {ro}: cannot be written (no write permission)"),
                        (ro / "a" / "b", f"output folder {ro / 'a' / 'b'}: cannot be created in {ro} "
                                         "(no write permission)")):
        rc, err = _as_user(["simulate", "slope", "--engine", "monolithic", "--no-plots", "--out", str(out)])
        assert rc == 2 and one_line(err) == f"auvbf: error: {needle}", err
    assert list(ro.iterdir()) == []


#: Linux capability numbers (linux/capability.h) and prctl's PR_CAPBSET_DROP (linux/prctl.h).
CAP_DAC_OVERRIDE, CAP_DAC_READ_SEARCH, PR_CAPBSET_DROP = 1, 2, 24


def _drop_file_overrides():
    """In the child before exec: drop the two capabilities by which root ignores file modes from the bounding set,
    so that the exec'd interpreter has neither (as root, its permitted set is the bounding set)."""
    import ctypes
    libc = ctypes.CDLL(None, use_errno=True)
    for cap in (CAP_DAC_OVERRIDE, CAP_DAC_READ_SEARCH):
        if libc.prctl(PR_CAPBSET_DROP, cap, 0, 0, 0) != 0:
            raise OSError(ctypes.get_errno(), f"prctl(PR_CAPBSET_DROP, {cap})")


def _as_user(argv):
    """``auvbf argv`` in a fresh interpreter that sees file modes as an ordinary user does (when this process is
    root, without CAP_DAC_OVERRIDE and CAP_DAC_READ_SEARCH): (exit code, stderr).  The child is a whole process
    that exits through the interpreter's own finalisation, so an abort or a crash at its exit is a negative
    return code here, never hidden."""
    p = subprocess.run([sys.executable, "-m", "harness.cli", *argv], capture_output=True, text=True, timeout=600,
                       cwd=str(pathlib.Path(__file__).resolve().parents[2]),
                       preexec_fn=_drop_file_overrides if os.geteuid() == 0 else None)
    if p.returncode < 0:
        raise RuntimeError(f"auvbf {argv} ended with signal {-p.returncode}: {p.stderr[-2000:]!r}")
    return p.returncode, p.stderr


# ------------------------------------------------------------------------------------------------ item 6
def test_output_interval_and_columns_thin_the_file_not_the_figures(tmp_path, fmu_dir):
    """Every 4th row of the full record, bit for bit, the last row kept, only the columns asked for; csv.gz is
    the same text compressed; summary.json's figures are those of the full run."""
    base = ["simulate", "slope", "--no-plots", "--fmu-dir", str(fmu_dir), "--set", "scenario.t_end=1.0125"]
    assert main(base + ["--out", str(tmp_path / "full")]) == 0
    assert main(base + ["--out", str(tmp_path / "thin"), "--set", "output.interval_s=0.01",
                        "--set", "output.columns=z,x,M", "--set", "output.format=csv.gz"]) == 0
    full, thin = read_csv(tmp_path / "full" / "results.csv"), read_csv(tmp_path / "thin" / "results.csv.gz")
    assert list(thin) == ["time", "z", "x", "M"] and not (tmp_path / "thin" / "results.csv").exists()
    n = len(full["time"])                                  # 406 rows: 0 .. 405 steps of 2.5 ms
    assert n == 406
    keep = list(range(0, n, 4)) + [n - 1]                  # 0, 4, ..., 404 and the last, 405
    for k in thin:
        np.testing.assert_array_equal(thin[k], full[k][keep], err_msg=k)
    sf, st = (json.loads((tmp_path / d / "summary.json").read_text()) for d in ("full", "thin"))
    assert st["rows_written"] == len(keep) == 103 and sf["rows_written"] == n
    assert st["results_file"] == "results.csv.gz" and st["columns_written"] == ["time", "z", "x", "M"]
    for k in ("max_abs_M", "max_abs_X", "final", "steps", "t_end"):
        assert st[k] == sf[k], k
    text = gzip.decompress((tmp_path / "thin" / "results.csv.gz").read_bytes()).decode()
    assert text.splitlines()[0] == "time,z,x,M" and len(text.splitlines()) == 104


@pytest.mark.parametrize("item, needles", [
    ("output.interval_s=0.013", ("[output] interval_s = 0.013 is not a whole multiple of the recorded step 0.0025 s",)),
    ("output.columns=time,zz", ("[output] columns has 'zz'", "did you mean 'z'?")),
])
def test_an_output_table_that_cannot_be_met_is_refused_before_the_run(tmp_path, capsys, item, needles):
    out = tmp_path / "out"
    _refused(capsys, ["simulate", "slope", "--no-plots", "--out", str(out), "--set", item], out, *needles)


# ------------------------------------------------------------------------------------------------ item 3
def _xyz(path, e0, n0, de, dn, ne, nn, fmt, jitter=None):
    rng = np.random.default_rng(3)
    with open(path, "w", encoding="utf-8") as fh:
        fh.write("easting,northing,depth\n")
        for i in range(nn):
            for j in range(ne):
                e, n = e0 + j * de, n0 + i * dn
                if jitter is not None:
                    e += jitter * de * rng.uniform(-1, 1)
                fh.write(f"{fmt % e},{fmt % n},{20.0 + 0.05 * i + 0.03 * j:.3f}\n")
    return path


@pytest.mark.parametrize("unit", [1e-3, 1e-6])
@pytest.mark.parametrize("e0, n0", [(0.0, 0.0), (512345.6789, 4123456.789)])
def test_a_regular_xyz_grid_with_rounded_coordinates_is_read_and_snapped(tmp_path, unit, e0, n0):
    """A 5.39... m by 4.77... m grid, coordinates rounded to 1 mm or 1 um: read, the nodes snapped onto the
    regular grid, the spacing within two rounding units over the span of the axis, every depth as written."""
    from auvcore.grid import read_grid
    de, dn, ne, nn = 5.3912345678, 4.7654321, 60, 40
    f = _xyz(tmp_path / f"g{unit:g}.xyz", e0, n0, de, dn, ne, nn, "%.3f" if unit == 1e-3 else "%.6f")
    g = read_grid(str(f))
    assert (len(g.east), len(g.north)) == (ne, nn)
    assert abs(g.de - de) <= 2 * unit / (ne - 1) and abs(g.dn - dn) <= 2 * unit / (nn - 1)
    assert abs(g.e0 - e0) <= unit and abs(g.n0 - n0) <= unit
    assert g.east[-1] - g.east[0] == pytest.approx((ne - 1) * g.de, rel=1e-12)        # on the regular grid
    assert g.rows[7][11] == pytest.approx(20.0 + 0.05 * 7 + 0.03 * 11, abs=1e-12)
    assert g.z(g.north[7], g.east[11]) == pytest.approx(g.rows[7][11], abs=1e-9)


def test_rounding_within_one_percent_is_snapped_and_beyond_it_refused(tmp_path):
    from auvcore.grid import GridError, read_grid
    ok = read_grid(str(_xyz(tmp_path / "j.xyz", 100.0, 200.0, 5.39, 4.0, 20, 10, "%.6f", jitter=0.004)))
    assert ok.de == pytest.approx(5.39, rel=1e-3) and len(ok.east) == 20
    bad = _xyz(tmp_path / "off.xyz", 100.0, 200.0, 5.39, 4.0, 20, 10, "%.6f")
    lines = bad.read_text().splitlines()
    cells = lines[5].split(",")
    cells[0] = f"{float(cells[0]) + 0.02 * 5.39:.6f}"                  # one easting 2 % of the spacing off
    lines[5] = ",".join(cells)
    bad.write_text("\n".join(lines) + "\n")
    with pytest.raises(GridError, match=r"off\.xyz:6: easting .* is not on the regular spacing 5\.39 m .* 0\.108 m "
                                        r"off a node, more than 1% of the spacing"):
        read_grid(str(bad))


# ------------------------------------------------------------------------------------------------ item 4
def test_a_relative_bottom_is_the_fmus_resource_before_the_working_directorys(tmp_path, monkeypatch, plant_fmu):
    """A grid packed into the FMU's resources folder is found by its relative name from any working directory,
    and wins over a file of the same name there (docs/RELIABILITY.md: files named by a scenario)."""
    import shutil
    import zipfile

    import fmpy

    from auvcore.grid import read_grid
    grids = pathlib.Path(__file__).resolve().parents[2] / "harness" / "grids"
    fmu = tmp_path / "AUVPlant.fmu"
    shutil.copy(plant_fmu, fmu)
    with zipfile.ZipFile(fmu, "a") as z:
        z.write(grids / "jacksboro.asc", "resources/seabed.asc")
    work = tmp_path / "work"
    work.mkdir()
    shutil.copy(grids / "topobathy.asc", work / "seabed.asc")     # another grid under the same name
    monkeypatch.chdir(work)
    # z0 = 20 m: the default 40 m is under jacksboro.asc at (0, 0) (37.25 m), a start the plant refuses (EQUATIONS 15.1)
    r = fmpy.simulate_fmu(str(fmu), stop_time=0.01, output_interval=0.01, start_values={"bottom": "seabed.asc", "z0": 20.0},
                          output=["x", "z", "altitude"])
    g = read_grid(str(grids / "jacksboro.asc"))
    assert r["altitude"][0] == pytest.approx(g.z(r["x"][0], 0.0) - r["z"][0], abs=1e-9)
    other = read_grid(str(work / "seabed.asc"))
    assert abs(other.z(r["x"][0], 0.0) - g.z(r["x"][0], 0.0)) > 1.0                 # the two grids differ there


def test_a_missing_bottom_reaches_a_host_that_leaves_the_fmu_logging_off(tmp_path, plant_fmu):
    """fmpy.simulate_fmu with its defaults (loggingOn = False): pythonfmu passes no FMU log message, so the slave
    reports the refusal to Python's logging too; the reason is printed with the places looked in, then fmpy's
    exception.  In a child process: pythonfmu 0.7.0 cannot be trusted after freeing a fatal instance."""
    code = ("import fmpy, sys\n"
            f"fmpy.simulate_fmu({str(plant_fmu)!r}, stop_time=0.01, start_values={{'bottom': 'nothere.xyz'}})\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, cwd=str(tmp_path))
    assert p.returncode == 1
    lines = p.stderr.splitlines()
    reason = [ln for ln in lines if ln.startswith("AUVPlant: grid nothere.xyz")]
    assert reason == ["AUVPlant: grid nothere.xyz: cannot be read (No such file or directory); a relative bottom is "
                      "looked up in the FMU's resources folder (" + reason[0].split("folder (")[1].split(")")[0]
                      + f"), then in the host's working directory ({tmp_path}): 'nothere.xyz' is in neither"], p.stderr
    assert "/resources" in reason[0] and "fmi2ExitInitializationMode failed with status 4 (fatal)" in lines[-1]


def test_the_harness_reports_a_missing_bottom_once_with_where_it_was_looked_for(tmp_path, fmu_dir, capfd):
    from harness.engines.cosim import run_cosim
    sc = load_scenario("slope").replace(plant={"bottom": "nothere.xyz"})
    r = run_cosim(sc, 0.0025, fmu_dir=fmu_dir, t_end=0.01)
    assert r.status == "failed" and r.phase == "initialization"
    assert ("plant: fmi2ExitInitializationMode returned fatal at t = 0 s: grid nothere.xyz: cannot be read (No such "
            "file or directory); a relative bottom is looked up in the FMU's resources folder (") in r.reason
    out, err = capfd.readouterr()
    assert "nothere.xyz" not in out + err                  # the master reports it; logging does not print it again
