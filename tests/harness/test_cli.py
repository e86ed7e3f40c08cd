"""The auvbf command line: outputs, determinism, clear errors."""
import hashlib
import json
import os
import subprocess
import sys

import pytest

from harness.cli import main
from harness.results import read_csv
from harness.sampled import RESULT_COLUMNS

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
    assert s["status"] == "ok" and s["engine"] == "fmu" and s["steps"] == 3000 and s["t_end"] == 30.0
    assert set(s["final"]) == {"x_F", "z_F", "theta_err", "u_err"}
    cols = read_csv(out / "results.csv")
    assert list(cols) == list(RESULT_COLUMNS) and len(cols["time"]) == 3001
    for f in ("track.png", "velocities.png", "controls.png", "errors.png", "estimates.png"):
        assert (out / f).stat().st_size > 10_000
    assert not list(out.glob(".*.tmp"))


def test_results_are_byte_identical_across_runs_and_processes(tmp_path, fmu_dir):
    sc = tmp_path / "short.toml"
    sc.write_text(pathlib_read("sine").replace("t_end = 280.0", "t_end = 10.0"))
    args = ["simulate", str(sc), "--step", "0.01", "--no-plots", "--fmu-dir", str(fmu_dir)]
    assert main(args + ["--out", str(tmp_path / "a")]) == 0
    assert main(args + ["--out", str(tmp_path / "b")]) == 0
    env = dict(os.environ, PYTHONHASHSEED="123")
    subprocess.run([sys.executable, "-m", "harness.cli", *args, "--out", str(tmp_path / "c")], check=True, env=env)
    hashes = {_sha(tmp_path / d / "results.csv") for d in "abc"}
    assert len(hashes) == 1


def test_monolithic_engine_from_the_cli(tmp_path):
    sc = tmp_path / "short.toml"
    sc.write_text(pathlib_read("slope").replace("t_end = 200.0", "t_end = 5.0"))
    out = tmp_path / "m"
    assert main(["simulate", str(sc), "--engine", "monolithic", "--no-plots", "--out", str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["engine"] == "monolithic" and s["status"] == "ok"
    assert "V3" in read_csv(out / "results.csv")


@pytest.mark.parametrize("table,key,value,needle", [
    ("controller", "eps", "-1.0", "eps = -1.0"),
    ("controller", "k5", "0.0", "k5 = 0.0"),
    ("plant", "m_q", "-5.0", "m_q = -5.0"),
    ("controller", "u_d", "0.05", "u_d = 0.05"),
    ("controller", "no_such_gain", "1.0", "no_such_gain"),
])
def test_bad_parameter_is_a_one_line_error_and_exit_2(tmp_path, capsys, table, key, value, needle):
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


def test_unknown_scenario_names_the_shipped_ones(capsys):
    assert main(["simulate", "nope", "--no-plots"]) == 2
    err = capsys.readouterr().err
    assert "slope" in err and "sine" in err
