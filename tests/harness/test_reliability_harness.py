"""Reliability of the master and the CLI: docs/RELIABILITY.md (R).

1. parameters: refused by the CLI (one line, exit 2) and by run_cosim / simulate before or at
   initialization, with the parameter, its value and its bound (``PARAM_CASES``, tests/helpers.py);
2. the end of the path in a full run;
3. profile files through the CLI and run_cosim (``PROFILE_CASES``);
4. faults mid-run: deliberately faulty FMUs built into temp folders (``faulty``,
   tests/harness/conftest.py), an error status, Ctrl-C (hook, a real SIGINT and the CLI),
   a failing figure, atomic result files;
5. determinism across runs and processes, 500 short runs in one process.

The same cases at the pure functions are in tests/core/test_reliability_core.py, at the FMUs
in tests/fmus/test_reliability_fmus.py; the fuzz tests are in tests/fmus/test_fuzz.py.
"""
import dataclasses
import gc
import hashlib
import json
import math
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import threading

import numpy as np
import pytest

from auvcore.paths import EXTENSION, make_path
from auvcore.spec import ParameterError
from fmu_controller.params import ControllerParams
from harness.engines import cosim
from harness.cli import main, simulate
from harness.engines.cosim import DIVERGENCE_LIMIT_M, run_cosim
from harness.fmubuild import CONTROLLER_FMU, PLANT_FMU
from harness.outputs.results import FILE_MODE, atomic_write_bytes, read_csv, write_json
from harness.engines.sampled import RESULT_COLUMNS
from harness.scenario import load_scenario
from tests.helpers import (FAULT_MODES, PARAM_CASES, PARAM_IDS, PROFILE_CASES, H, T_FAULT, _profile, assert_freed,
                           assert_same_columns, one_line, scenario_file)


# =============================================================================================
# 1. Parameters
# =============================================================================================


@pytest.mark.parametrize("role,name,value,fragment", PARAM_CASES, ids=PARAM_IDS)
def test_cli_bad_parameter_is_one_line_and_exit_2(tmp_path, capsys, role, name, value, fragment):
    f = scenario_file(tmp_path, fname="bad.toml", **{role: {name: value}})
    out = tmp_path / "out"
    assert main(["simulate", str(f), "--no-plots", "--out", str(out)]) == 2
    err = one_line(capsys.readouterr().err)
    assert err.startswith("auvbf: error: ") and fragment in err and "bad.toml" in err
    assert not out.exists(), "nothing is written for a user-input error"


@pytest.mark.parametrize("role,name,value,fragment", [PARAM_CASES[2], PARAM_CASES[10], PARAM_CASES[18]],
                         ids=[PARAM_IDS[2], PARAM_IDS[10], PARAM_IDS[18]])
def test_harness_turns_fmu_initialization_error_into_one_line_failed_result(fmu_dir, lifecycle, role, name,
                                                                             value, fragment):
    """A scenario built in code bypasses the loader: the FMU itself refuses; run_cosim reports it."""
    sc = load_scenario("slope")
    sc = dataclasses.replace(sc, **{role: dataclasses.replace(getattr(sc, role), **{name: value})})
    r = run_cosim(sc, H, fmu_dir=fmu_dir, t_end=0.1)
    assert r.status == "failed" and r.phase == "initialization" and r.steps == 0
    assert len(r.columns["time"]) == 0
    assert "\n" not in r.reason
    assert r.reason.startswith(f"{role}: fmi2ExitInitializationMode returned fatal at t = 0 s: ")
    assert f"parameter {role}.{fragment}" in r.reason
    if role == "plant":      # the plant fails first; the controller never left initialization mode
        assert_freed(lifecycle, terminated=(), freed_only=("controller",), abandoned=("plant",))
    else:
        assert_freed(lifecycle, terminated=("plant",), abandoned=("controller",))


def test_simulate_checks_a_scenario_built_in_code_before_running(tmp_path, fmu_dir):
    sc = load_scenario("slope")
    sc = dataclasses.replace(sc, controller=dataclasses.replace(sc.controller, eps=-1.0))
    with pytest.raises(ParameterError, match=r"eps = -1.0 violates bound > 0.0"):
        simulate(sc, out_dir=tmp_path / "o", plots=False, fmu_dir=fmu_dir)
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("step", ["0", "-0.01", "nan", "inf", "-inf", "0.0"])
def test_cli_bad_communication_step_is_one_line_and_exit_2(tmp_path, capsys, fmu_dir, step):
    f = scenario_file(tmp_path, t_end=1.0)
    out = tmp_path / "out"
    rc = main(["simulate", str(f), f"--step={step}", "--no-plots", "--out", str(out), "--fmu-dir", str(fmu_dir)])
    err = one_line(capsys.readouterr().err)
    assert rc == 2
    assert f"step_s = {float(step)!r} violates bound > 0 and finite" in err
    assert not out.exists()


def test_cli_unwritable_output_folder_is_one_line_and_exit_2(tmp_path, capsys, fmu_dir):
    (tmp_path / "a_file").write_text("x")
    f = scenario_file(tmp_path, t_end=0.1)
    rc = main(["simulate", str(f), "--no-plots", "--out", str(tmp_path / "a_file" / "run"),
               "--fmu-dir", str(fmu_dir)])
    err = one_line(capsys.readouterr().err)
    assert rc == 2 and err.startswith("auvbf: error: ") and "a_file" in err


@pytest.mark.parametrize("step", [0.0, -0.01, math.nan, math.inf, "0.01", True])
def test_run_cosim_refuses_bad_step_before_instantiating(fmu_dir, lifecycle, step):
    with pytest.raises(ParameterError, match="step_s"):
        run_cosim(load_scenario("slope"), step, fmu_dir=fmu_dir, t_end=0.1)
    assert lifecycle["calls"] == []


@pytest.mark.parametrize("t_end", [-1.0, math.nan, math.inf])
def test_run_cosim_refuses_bad_end_time(fmu_dir, t_end):
    with pytest.raises(ParameterError, match="t_end"):
        run_cosim(load_scenario("slope"), H, fmu_dir=fmu_dir, t_end=t_end)


# =============================================================================================
# 2. End of the path
# =============================================================================================


def test_end_of_path_sets_path_complete_and_the_run_continues_on_the_extension(tmp_path, fmu_dir):
    """A 20 m profile: path_complete turns 1, tracking continues along the formula extension
    (60 m) and then along the end tangent, with |z_F| < 0.1 m over the last 20 s."""
    prof = tmp_path / "short.csv"
    prof.write_text("x,depth\n0,35\n12,35\n20,33\n", encoding="utf-8")
    sc = load_scenario("slope").replace(controller={"path": str(prof)})
    length = make_path(str(prof)).length
    r = run_cosim(sc, 0.02, fmu_dir=fmu_dir, t_end=150.0)
    c = r.columns
    assert r.status == "ok", r.reason
    assert all(np.isfinite(v).all() for v in c.values())
    pc = c["path_complete"]
    assert pc[0] == 0.0 and pc[-1] == 1.0 and np.all(np.diff(pc) >= 0.0)
    first = int(np.argmax(pc > 0.5))
    assert c["s"][first] >= length > c["s"][first - 1]
    assert c["s"][-1] > length + EXTENSION                     # past the formula extension too
    assert np.max(np.abs(c["z_F"][c["time"] > 130.0])) < 0.1


# =============================================================================================
# 3. Profile files
# =============================================================================================


@pytest.mark.parametrize("case,data,line,fragment", PROFILE_CASES, ids=[c[0] for c in PROFILE_CASES])
def test_cli_broken_profile_is_one_line_naming_file_and_line(tmp_path, capsys, fmu_dir, case, data, line,
                                                             fragment):
    f = _profile(tmp_path, case, data)
    sc = scenario_file(tmp_path, t_end=1.0, controller={"path": str(f)})
    out = tmp_path / "out"
    rc = main(["simulate", str(sc), "--no-plots", "--out", str(out), "--fmu-dir", str(fmu_dir)])
    err = one_line(capsys.readouterr().err)
    assert rc == 2
    assert err.startswith(f"auvbf: error: profile {f}" + (f":{line}: " if line else ": ")) and fragment in err
    assert not out.exists()


@pytest.mark.parametrize("case", ["folds-back", "nan", "missing"])
def test_controller_fmu_refuses_broken_profile_with_file_and_line(tmp_path, fmu_dir, lifecycle, case):
    """What a caller of run_cosim (no CLI pre-check) sees: a failed run naming file and line."""
    _, data, line, fragment = next(c for c in PROFILE_CASES if c[0] == case)
    f = _profile(tmp_path, case, data)
    sc = dataclasses.replace(load_scenario("slope"),
                             controller=dataclasses.replace(ControllerParams(), path=str(f)))
    r = run_cosim(sc, H, fmu_dir=fmu_dir, t_end=0.1)
    assert r.status == "failed" and r.phase == "initialization" and len(r.columns["time"]) == 0
    assert r.reason.startswith("controller: fmi2ExitInitializationMode returned fatal at t = 0 s: profile ")
    assert (f"{f}:{line}: " if line else f"{f}: ") in r.reason and fragment in r.reason
    assert_freed(lifecycle, terminated=("plant",), abandoned=("controller",))


# =============================================================================================
# 4. Faults mid-run
# =============================================================================================


#: mode -> (phase, rows kept, fragments of the reason, how the instances end for assert_freed).
BOTH = {"terminated": ("plant", "controller")}
FAULT_EXPECT = {
    "raise": ("stepping", 11, ["plant: fmi2DoStep returned fatal at t = 0.1 s",
                               "exception in the slave: RuntimeError('injected fault at t = 0.1 s')"],
              {"terminated": ("controller",), "abandoned": ("plant",)}),
    "discard": ("stepping", 11, ["plant: fmi2DoStep returned discard at t = 0.1 s",
                                 "injected refusal at t = 0.1 s"], BOTH),
    "nan": ("stepping", 11, ["controller: fmi2DoStep returned discard at t = 0.1 s",
                             "input z = nan is not finite at t = 0.1 s; step refused, state kept"], BOTH),
    "drift": ("stepping", 16, [f"exceeds the divergence limit {DIVERGENCE_LIMIT_M:g} m at t = 0.15 s"], BOTH),
    "init": ("initialization", 0, ["plant: fmi2ExitInitializationMode returned fatal at t = 0 s",
                                   "exception in the slave: RuntimeError('injected fault at initialization')"],
             {"terminated": (), "freed_only": ("controller",), "abandoned": ("plant",)}),
}


@pytest.mark.parametrize("mode", FAULT_MODES)
def test_fault_mid_run_keeps_rows_frees_instances_and_next_run_works(faulty, fmu_dir, reference_run, lifecycle,
                                                                     mode):
    phase, rows, fragments, ending = FAULT_EXPECT[mode]
    r = run_cosim(load_scenario("slope"), H, fmu_dir=faulty[mode], t_end=1.0)
    assert r.status == "failed" and r.phase == phase, r.reason
    assert "\n" not in r.reason and all(f in r.reason for f in fragments), r.reason
    t = r.columns["time"]
    assert len(t) == rows and r.steps == max(rows - 1, 0)
    np.testing.assert_array_equal(t, np.arange(rows) * H)
    for k in RESULT_COLUMNS:
        assert np.isfinite(r.columns[k]).all(), k
    if mode == "drift":
        zf = np.abs(r.columns["z_F"])
        assert zf[-1] > DIVERGENCE_LIMIT_M >= zf[-2]
    assert_freed(lifecycle, **ending)
    after = run_cosim(load_scenario("slope"), H, fmu_dir=fmu_dir, t_end=0.3)
    assert after.status == "ok"
    assert_same_columns(after.columns, reference_run.columns)


@pytest.mark.parametrize("garbage", [b"", b"not a zip file", b"PK\x03\x04truncated"])
def test_corrupt_fmu_file_is_a_failed_instantiation(tmp_path, capsys, controller_fmu, lifecycle, garbage):
    d = tmp_path / "fmus"
    d.mkdir()
    (d / PLANT_FMU).write_bytes(garbage)
    shutil.copy(controller_fmu, d / CONTROLLER_FMU)
    r = run_cosim(load_scenario("slope"), H, fmu_dir=d, t_end=0.1)
    assert r.status == "failed" and r.phase == "instantiation" and len(r.columns["time"]) == 0
    assert r.reason.startswith(f"plant: fmi2Instantiate returned error at t = 0 s: {d / PLANT_FMU}: ")
    assert "\n" not in r.reason
    assert list(lifecycle["tmp"].iterdir()) == []
    out = tmp_path / "run"
    f = scenario_file(tmp_path, t_end=0.1)
    assert main(["simulate", str(f), "--no-plots", "--out", str(out), "--fmu-dir", str(d)]) == 1
    err = one_line(capsys.readouterr().err)
    assert "fmi2Instantiate returned error" in err and f"no results; summary in {out}/" in err
    assert json.loads((out / "summary.json").read_text())["failed_phase"] == "instantiation"


def test_fmi2_error_status_mid_run(fmu_dir, lifecycle, monkeypatch):
    """A plant whose fmi2DoStep returns fmi2Error (3) at t = 0.1 s (pythonfmu cannot produce it:
    the status is injected at the master's status check)."""
    orig = cosim._Instance.step

    def step(self, t, h):
        if self.name == "plant" and t >= T_FAULT - 1e-9:
            self.t = t
            self.mark = len(self.log)
            self.log.append(("plant", 3, "plant: injected error status"))
            return self.check("fmi2DoStep", 3)
        return orig(self, t, h)

    monkeypatch.setattr(cosim._Instance, "step", step)
    r = run_cosim(load_scenario("slope"), H, fmu_dir=fmu_dir, t_end=1.0)
    assert r.status == "failed" and r.phase == "stepping"
    assert r.reason == "plant: fmi2DoStep returned error at t = 0.1 s: injected error status"
    assert len(r.columns["time"]) == 11
    assert_freed(lifecycle, terminated=("controller",), freed_only=("plant",))


def test_keyboard_interrupt_in_the_loop_keeps_rows(fmu_dir, lifecycle, reference_run, default_sigint):
    def hook(n, t):
        if n == 7:
            raise KeyboardInterrupt

    r = run_cosim(load_scenario("slope"), H, fmu_dir=fmu_dir, t_end=1.0, step_finished=hook)
    assert r.status == "failed" and r.reason == "interrupted by the user (Ctrl-C) at t = 0.07 s"
    assert len(r.columns["time"]) == 8
    for k in RESULT_COLUMNS:        # the kept rows are those of an uninterrupted run
        np.testing.assert_array_equal(r.columns[k], reference_run.columns[k][:8], err_msg=k)
    assert_freed(lifecycle)
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_sigint_during_a_run_stops_between_steps(fmu_dir, lifecycle, default_sigint):
    """A real SIGINT while the loop runs (in this process): the run stops cleanly, handler restored."""
    def hook(n, t):
        if n == 5:
            os.kill(os.getpid(), signal.SIGINT)
            for _ in range(100):      # give the interpreter bytecode boundaries to run the handler at
                pass

    r = run_cosim(load_scenario("slope"), H, fmu_dir=fmu_dir, t_end=1.0, step_finished=hook)
    assert r.status == "failed" and r.reason == "interrupted by the user (Ctrl-C) at t = 0.05 s"
    assert len(r.columns["time"]) == 6
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    assert_freed(lifecycle)


_CHILD = """
import sys
import harness.engines.cosim as cosim
run = cosim.run_cosim
def announced(*a, **k):
    k["step_finished"] = lambda n, t: n == 200 and print("RUNNING", flush=True)
    return run(*a, **k)
cosim.run_cosim = announced
from harness.cli import main
sys.exit(main(sys.argv[1:]))
"""


def test_ctrl_c_on_the_cli_writes_results_and_summary_and_exits_130(tmp_path, fmu_dir):
    out = tmp_path / "run"
    child = subprocess.Popen([sys.executable, "-c", _CHILD, "simulate", "slope", "--step", "0.01", "--no-plots",
                              "--fmu-dir", str(fmu_dir), "--out", str(out)],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "RUNNING"
        child.send_signal(signal.SIGINT)
        _, err = child.communicate(timeout=60)
    finally:
        if child.poll() is None:
            child.kill()
    assert child.returncode == 130                      # 128 + SIGINT, as shells and schedulers expect
    line = one_line(err)
    assert line.startswith("auvbf: slope failed: interrupted by the user (Ctrl-C) at t = ")
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "failed" and s["reason"].startswith("interrupted by the user (Ctrl-C) at t = ")
    assert s["interrupted"] is True
    t_stop = s["failed_at_s"]
    assert 2.0 <= t_stop < 200.0 and s["reason"].endswith(f"at t = {t_stop:.6g} s")
    cols = read_csv(out / "results.csv")
    assert len(cols["time"]) == s["rows_kept"] == round(t_stop / 0.01) + 1
    assert cols["time"][-1] == t_stop
    assert not list(out.glob(".*.tmp"))


@pytest.mark.parametrize("mode", FAULT_MODES)
def test_cli_fault_writes_kept_rows_and_failed_summary_and_exits_1(tmp_path, capsys, faulty, mode):
    phase, rows, fragments, _ = FAULT_EXPECT[mode]
    f = scenario_file(tmp_path, t_end=1.0)
    out = tmp_path / "run"
    rc = main(["simulate", str(f), "--step", str(H), "--no-plots", "--out", str(out),
               "--fmu-dir", str(faulty[mode])])
    err = one_line(capsys.readouterr().err)
    assert rc == 1
    assert err.startswith("auvbf: slope failed: ") and all(x in err for x in fragments)
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "failed" and s["failed_phase"] == phase and s["rows_kept"] == rows
    assert all(x in s["reason"] for x in fragments)
    cols = read_csv(out / "results.csv")
    assert list(cols) == list(RESULT_COLUMNS) and len(cols["time"]) == rows
    if rows:
        assert s["failed_at_s"] == cols["time"][-1] == pytest.approx((rows - 1) * H, abs=1e-12)
        assert f"results up to t = {s['failed_at_s']:.6g} s in {out}/" in err
    else:
        assert s["failed_at_s"] == 0.0 and f"no results; summary in {out}/" in err
    assert not list(out.glob(".*.tmp"))


def test_a_failing_figure_does_not_lose_results(tmp_path, capsys, fmu_dir, monkeypatch):
    import harness.outputs.plots

    def broken(*a, **k):
        raise RuntimeError("no display")

    monkeypatch.setattr(harness.outputs.plots, "plot_run", broken)
    f = scenario_file(tmp_path, t_end=0.5)
    out = tmp_path / "run"
    assert main(["simulate", str(f), "--step", str(H), "--out", str(out), "--fmu-dir", str(fmu_dir)]) == 0
    err = capsys.readouterr().err
    assert "auvbf: warning: figures not drawn: RuntimeError: no display" in err
    s = json.loads((out / "summary.json").read_text())
    assert s["mission"]["reached_t_end"] and s["plot_error"] == "RuntimeError: no display"    # 0.5 s: incomplete
    assert len(read_csv(out / "results.csv")["time"]) == 51


def test_atomic_write_failure_keeps_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    target = tmp_path / "summary.json"
    write_json(target, {"status": "ok", "n": 1})
    old = target.read_bytes()

    def fail(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(OSError):
        write_json(target, {"status": "failed", "n": 2})
    monkeypatch.undo()
    assert target.read_bytes() == old
    assert [p.name for p in tmp_path.iterdir()] == ["summary.json"]


def test_atomic_write_interrupted_mid_write_keeps_the_old_file(tmp_path, monkeypatch):
    target = tmp_path / "results.csv"
    atomic_write_bytes(target, b"old\n")
    real_fsync = os.fsync

    def interrupted(fd):
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "fsync", interrupted)
    with pytest.raises(KeyboardInterrupt):
        atomic_write_bytes(target, b"new\n" * 1000)
    monkeypatch.setattr(os, "fsync", real_fsync)
    assert target.read_bytes() == b"old\n" and len(list(tmp_path.iterdir())) == 1


def test_a_reader_never_sees_a_half_written_file(tmp_path):
    """A reader thread polling while the file is rewritten 200 times sees only complete versions."""
    target = tmp_path / "results.csv"
    versions = [bytes([65 + i]) * 500_000 for i in range(4)]
    atomic_write_bytes(target, versions[0])
    seen, stop = [], threading.Event()

    def reader():
        while not stop.is_set():
            seen.append(hashlib.sha256(target.read_bytes()).digest())

    th = threading.Thread(target=reader)
    th.start()
    try:
        for i in range(200):
            atomic_write_bytes(target, versions[i % 4])
    finally:
        stop.set()
        th.join()
    allowed = {hashlib.sha256(v).digest() for v in versions}
    assert len(seen) > 10 and set(seen) <= allowed


def test_result_files_get_ordinary_permissions(tmp_path):
    p = write_json(tmp_path / "summary.json", {})
    assert (p.stat().st_mode & 0o777) == FILE_MODE
    assert FILE_MODE & 0o600 == 0o600


# =============================================================================================
# 5. Determinism and memory
# =============================================================================================


def _sha(p):
    return hashlib.sha256(pathlib.Path(p).read_bytes()).hexdigest()


@pytest.mark.parametrize("case", ["ok-jacobi-profile", "failed-drift", "failed-raise"])
def test_ok_and_failed_runs_give_identical_files_across_runs_and_processes(tmp_path, fmu_dir, faulty, case):
    """Also: the processes exit with the documented code (a fatal instance left alone at exit is harmless)."""
    if case == "ok-jacobi-profile":
        prof = tmp_path / "bottom.csv"
        prof.write_text("x,depth\n0,45\n30,40\n70,50\n100,47\n", encoding="utf-8")
        f = scenario_file(tmp_path, t_end=5.0, controller={"path": str(prof), "altitude_d": 10.0})
        args = ["--master", "jacobi", "--fmu-dir", str(fmu_dir)]
        rc = 0
    else:
        f = scenario_file(tmp_path, t_end=1.0)
        args = ["--fmu-dir", str(faulty[case.split("-")[1]])]
        rc = 1
    args = ["simulate", str(f), "--step", str(H), "--no-plots", *args]
    assert main(args + ["--out", str(tmp_path / "a")]) == rc
    assert main(args + ["--out", str(tmp_path / "b")]) == rc
    env = dict(os.environ, PYTHONHASHSEED="987")
    p = subprocess.run([sys.executable, "-m", "harness.cli", *args, "--out", str(tmp_path / "c")], env=env,
                       capture_output=True, text=True)
    assert p.returncode == rc, p.stderr
    assert len({_sha(tmp_path / d / "results.csv") for d in "abc"}) == 1
    summaries = [json.loads((tmp_path / d / "summary.json").read_text()) for d in "abc"]
    for s in summaries:
        s.pop("wall_s")
    assert summaries[0] == summaries[1] == summaries[2]


def _rss_kib():
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    raise RuntimeError("no VmRSS")


def test_500_short_runs_in_one_process_do_not_crash_or_grow_without_bound(fmu_dir, lifecycle, capsys):
    """500 runs of 5 steps (t_end = 0.05 s) after 20 warm-up runs.

    Bounds: RSS growth < 64 MiB (measured about 25 MiB: pythonfmu 0.7.0 keeps a fresh copy of
    the slave class per instantiation, about 25 KiB per FMU instance, docs/RELIABILITY.md);
    sys.path, open file descriptors and mapped regions do not grow; no temp folder is left.
    """
    sc = load_scenario("slope")
    for _ in range(20):
        assert run_cosim(sc, H, fmu_dir=fmu_dir, t_end=0.05).status == "ok"
    gc.collect()
    rss0, path0 = _rss_kib(), list(sys.path)
    fds0 = len(os.listdir("/proc/self/fd"))
    maps0 = sum(1 for _ in open("/proc/self/maps"))
    first = None
    for i in range(500):
        r = run_cosim(sc, H, fmu_dir=fmu_dir, t_end=0.05)
        assert r.status == "ok" and r.steps == 5, r.reason
        if first is None:
            first = r.columns
        elif i % 100 == 0:
            assert_same_columns(r.columns, first)
    gc.collect()
    growth_mib = (_rss_kib() - rss0) / 1024.0
    maps1 = sum(1 for _ in open("/proc/self/maps"))
    with capsys.disabled():
        print(f"\n500 short runs: RSS growth {growth_mib:.1f} MiB ({growth_mib * 1024 / 500:.1f} KiB/run), "
              f"mapped regions {maps0} -> {maps1}")
    assert growth_mib < 64.0
    assert sys.path == path0
    assert len(os.listdir("/proc/self/fd")) <= fds0
    assert maps1 <= maps0 + 8
    assert list(lifecycle["tmp"].iterdir()) == []


def test_ctrl_c_during_compare_exits_130_with_what_ran_written(tmp_path, fmu_dir):
    """auvbf compare: Ctrl-C in the first run ends it (exit 130), compare.json records it as interrupted and the
    second run is not started."""
    out = tmp_path / "cmp"
    child = subprocess.Popen([sys.executable, "-c", _CHILD, "compare", "slope", "--step", "0.01",
                              "--fmu-dir", str(fmu_dir), "--out", str(out)],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "RUNNING"
        child.send_signal(signal.SIGINT)
        child.communicate(timeout=120)
    finally:
        if child.poll() is None:
            child.kill()
    assert child.returncode == 130
    res = json.loads((out / "compare.json").read_text())
    assert list(res["controllers"]) == ["adaptive"]
    assert res["controllers"]["adaptive"]["interrupted"] is True
    assert res["controllers"]["adaptive"]["reason"].startswith("interrupted by the user (Ctrl-C) at t = ")
