"""The auvbf command line: outputs, determinism, clear errors."""
import hashlib
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from harness.cli import main
from harness.outputs.metrics import summarize
from harness.engines.monolithic import simulate_monolithic
from harness.outputs.plots import RUN_FIGURES
from harness.outputs.results import read_csv
from harness.engines.sampled import RESULT_COLUMNS
from harness.scenario import SCENARIO_DIR, load_scenario

SUMMARY_KEYS = {"status", "engine", "master", "step_s", "t_end", "steps", "wall_s", "final", "settle_time_s",
                "rms_z_F_settled", "max_abs_X", "max_abs_M", "mean_abs_M_last_20s"}


def _sha(p):
    return hashlib.sha256(p.read_bytes()).hexdigest()


def _scenario_file(tmp_path, extra):
    text = (pathlib_read("slope") + "\n" + extra)
    p = tmp_path / "short.toml"
    p.write_text(text)
    return p


def pathlib_read(name):
    from harness.scenario import SCENARIO_DIR
    return (SCENARIO_DIR / f"{name}.toml").read_text()


def test_simulate_writes_results_summary_and_figures(tmp_path, fmu_dir):
    sc = tmp_path / "short.toml"
    sc.write_text(pathlib_read("slope").replace("t_end = 200.0", "t_end = 30.0"))
    out = tmp_path / "run"
    rc = main(["simulate", str(sc), "--step", "0.01", "--out", str(out), "--fmu-dir", str(fmu_dir)])
    assert rc == 0
    s = json.loads((out / "summary.json").read_text())
    assert SUMMARY_KEYS <= set(s)
    # 30 s of the slope mission: completed, not converged (EQUATIONS 24.5: the status says so; exit code 0)
    assert s["status"] == "incomplete" and s["mission"]["reached_t_end"] and s["mission"]["converged"] is False
    assert s["engine"] == "fmu" and s["steps"] == 3000 and s["t_end"] == 30.0
    assert set(s["final"]) == {"x_F", "z_F", "theta_err", "u_err"}
    cols = read_csv(out / "results.csv")
    assert list(cols) == list(RESULT_COLUMNS) and len(cols["time"]) == 3001
    np.testing.assert_allclose(cols["time"][-1], 30.0, rtol=0, atol=1e-9)      # 3000 steps of 0.01 s
    # The summary is the metrics of the table written beside it, exactly (results.csv holds 17
    # significant digits, a lossless round trip): final errors = the last row, u_err = u - u_d.
    u_d = load_scenario(sc).controller.u_d
    assert {k: s[k] for k in summarize(cols, u_d)} == summarize(cols, u_d)
    assert s["final"]["z_F"] == cols["z_F"][-1] and s["final"]["u_err"] == cols["u"][-1] - u_d
    assert s["max_abs_M"] == np.max(np.abs(cols["M"]))
    assert s["figures"] == list(RUN_FIGURES)
    for f in RUN_FIGURES:
        assert (out / f).stat().st_size > 10_000
    assert not list(out.glob(".*.tmp"))


def test_sine_run_gives_identical_files_across_runs_and_processes(tmp_path, fmu_dir):
    """The sine scenario (Gauss-Seidel, the default master); the slope, a profile, Jacobi and
    failed runs are in tests/harness/test_reliability_harness.py."""
    sc = tmp_path / "short.toml"
    sc.write_text(pathlib_read("sine").replace("t_end = 280.0", "t_end = 10.0"))
    args = ["simulate", str(sc), "--step", "0.01", "--no-plots", "--fmu-dir", str(fmu_dir)]
    assert main(args + ["--out", str(tmp_path / "a")]) == 0
    assert main(args + ["--out", str(tmp_path / "b")]) == 0
    env = dict(os.environ, PYTHONHASHSEED="123")
    subprocess.run([sys.executable, "-m", "harness.cli", *args, "--out", str(tmp_path / "c")], check=True, env=env)
    hashes = {_sha(tmp_path / d / "results.csv") for d in "abc"}
    assert len(hashes) == 1
    summaries = [json.loads((tmp_path / d / "summary.json").read_text()) for d in "abc"]
    for s in summaries:
        s.pop("wall_s")
    assert summaries[0] == summaries[1] == summaries[2]
    assert summaries[0]["steps"] == 1000


def test_monolithic_engine_from_the_cli(tmp_path):
    sc = tmp_path / "short.toml"
    sc.write_text(pathlib_read("slope").replace("t_end = 200.0", "t_end = 5.0"))
    out = tmp_path / "m"
    assert main(["simulate", str(sc), "--engine", "monolithic", "--no-plots", "--out", str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["engine"] == "monolithic" and s["status"] == "incomplete" and s["mission"]["reached_t_end"]  # 5 s
    # results.csv is the monolithic engine's run of the scenario file, to the last bit (17 digits)
    scenario = load_scenario(sc)
    ref = simulate_monolithic(scenario.plant, scenario.controller, 5.0).columns
    cols = read_csv(out / "results.csv")
    assert list(cols) == [c for c in RESULT_COLUMNS if c in ref] + ["V3"]
    for k in cols:
        np.testing.assert_array_equal(cols[k], ref[k], err_msg=k)
    assert s["steps"] == len(cols["time"]) - 1 and cols["time"][-1] == 5.0


# Out-of-bounds values are tests/harness/test_reliability_harness.py::test_cli_bad_parameter_is_one_line_and_exit_2.
@pytest.mark.parametrize("table,key,value,needle", [
    ("controller", "no_such_gain", "1.0", "[controller] has unknown key 'no_such_gain'"),
    ("plant", "no_such_mass", "1.0", "[plant] has unknown key 'no_such_mass'"),
])
def test_unknown_parameter_key_is_a_one_line_error_and_exit_2(tmp_path, capsys, table, key, value, needle):
    text = pathlib_read("slope")
    text = text.replace(f"[{table}]\n", f"[{table}]\n{key} = {value}\n", 1)
    import re
    text = re.sub(rf"(?m)^{key} = (?!{re.escape(value)}).*\n", "", text)
    sc = tmp_path / "bad.toml"
    sc.write_text(text)
    rc = main(["simulate", str(sc), "--no-plots", "--out", str(tmp_path / "x")])
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert len(err.splitlines()) == 1 and needle in err and "bad.toml" in err
    assert "Traceback" not in err
    assert not (tmp_path / "x").exists()


def test_unknown_scenario_names_the_shipped_ones(capsys):
    assert main(["simulate", "nope", "--no-plots"]) == 2
    err = capsys.readouterr().err.strip()
    shipped = sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))
    assert len(shipped) >= 6
    assert err == f"auvbf: error: unknown scenario 'nope'; shipped: {', '.join(shipped)}, or give a .toml file"


@pytest.mark.parametrize("name, override, needle", [
    ("slope-real", "", "design = 'sampled'"),
    ("slope", "\n[plant]\nactuators = \"thrusters\"\n", "actuators = 'thrusters'"),
])
def test_monolithic_engine_refuses_what_it_cannot_integrate(tmp_path, capsys, name, override, needle):
    """The continuous loop has neither the sampled design nor thruster lags: exit 2, one line, nothing written."""
    text = (SCENARIO_DIR / f"{name}.toml").read_text()
    if override:                        # append to the [plant] table by rewriting its header
        text = text.replace("[plant]\n", override.lstrip("\n"), 1)
    f = tmp_path / f"{name}.toml"
    f.write_text(text)
    out = tmp_path / "out"
    assert main(["simulate", str(f), "--engine", "monolithic", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and needle in err and "use the fmu or sampled engine" in err
    assert not out.exists()


def test_set_overrides_name_the_profile_columns_from_the_command_line(tmp_path):
    """auvbf simulate --set plant.bottom=... --set plant.bottom_columns=...: a user's file runs unchanged."""
    from harness.cli import apply_sets
    from harness.scenario import ScenarioError, load_scenario
    f = tmp_path / "line.csv"
    f.write_text("distance_m,elevation_m\n0,-40\n100,-30\n200,-30\n")
    sc = apply_sets(load_scenario("slope"), [f"plant.bottom={f}", "plant.bottom_columns=distance_m,elevation_m",
                                             "plant.bottom_positive=up", "controller.k0=40"])
    assert sc.plant.bottom == str(f) and sc.plant.bottom_positive == "up" and sc.controller.k0 == 40.0
    from fmu_plant.vehicle import Vehicle
    import dataclasses                  # z0 = 40 m would be on this bottom: refused since issue 25 (EQUATIONS 15.3)
    assert Vehicle(dataclasses.replace(sc.plant, z0=30.0)).bottom_z(0.0) == pytest.approx(40.0, abs=1e-9)
    with pytest.raises(ScenarioError, match="controller.k0 is a number"):
        apply_sets(sc, ["controller.k0=fast"])
    with pytest.raises(ScenarioError, match="expected SECTION.KEY=VALUE"):
        apply_sets(sc, ["k0=3"])


def test_every_csv_the_project_ships_is_a_plain_csv_with_its_header_first():
    """Files every tool reads: no comment lines, the header on line 1, one data row per line (pandas, no options)."""
    import pathlib

    import pandas
    root = pathlib.Path(__file__).resolve().parents[2]
    files = sorted(p for d in ("docs", "harness") for p in (root / d).rglob("*.csv"))
    assert len(files) >= 13                      # profiles, the 200-run sweeps, the ROA maps
    for f in files:
        lines = f.read_text(encoding="utf-8").splitlines()
        assert not any(ln.startswith("#") for ln in lines), f
        assert len(pandas.read_csv(f)) == len(lines) - 1, f


def test_monolithic_engine_of_a_truth_system_against_its_fmus(tmp_path, fmu_dir, capsys):
    """auvbf simulate SCENARIO --engine monolithic on a system file with the 6-DOF plant (EQUATIONS 25.4):
    the plant integrated by solve_ivp between the controllers' samples, the columns named as the co-simulation
    names them; its difference from the FMUs is the co-simulation's step error (7.9e-5 m in z over 3 s at
    h = 0.05 s here: second order, docs/truth_stability.md), and Jacobi is refused before anything runs."""
    runs = {}
    for engine in ("monolithic", "fmu"):
        out = tmp_path / engine
        rc = main(["simulate", "slope-6dof", "--engine", engine, "--set", "scenario.t_end=3", "--no-plots",
                   "--out", str(out), "--fmu-dir", str(fmu_dir)])
        assert rc == 0
        runs[engine] = (read_csv(out / "results.csv"), json.loads((out / "summary.json").read_text()))
    (mono, sm), (fmu, sf) = runs["monolithic"], runs["fmu"]
    assert list(mono) == list(fmu) and len(mono["time"]) == len(fmu["time"]) == 61
    assert sm["engine"] == "monolithic-system" and sm["status"] == sf["status"] == "incomplete"
    for k, tol in (("z", 1e-3), ("theta", 1e-3), ("u", 1e-3), ("y", 1e-3), ("psi", 1e-3)):
        d = np.max(np.abs(np.asarray(mono[k]) - np.asarray(fmu[k])))
        assert 0 < d < tol, (k, d)                 # not the same numbers, and within the step error
    rc = main(["simulate", "slope-6dof", "--engine", "monolithic", "--master", "jacobi", "--out",
               str(tmp_path / "j")])
    assert rc == 2 and not (tmp_path / "j").exists()
    assert "Gauss-Seidel order" in capsys.readouterr().err
