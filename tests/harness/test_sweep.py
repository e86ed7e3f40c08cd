"""Monte Carlo campaigns on Dask (harness/campaigns/sweep.py): reproducible, fault-tolerant, local or remote.

Speed is never asserted here (the machine is shared); benchmarks/sweep_scaling.py measures it.
"""
import json
import math
import os
import pathlib
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from harness.campaigns.sweep import DRAWN, PARAMETERS, SPREAD, SWEEP_COLUMNS, TIMING_COLUMNS, draw_run, read_sweep, run_sweep

T_END = 3.0     # s per run: enough for the FMUs to step, short enough for a test
RUNS = 6
SEED = 11
#: Run 2 fails inside the co-simulation (status "failed" from the master's divergence
#: check); run 4 raises in its worker (a plant parameter out of bounds).
FAULTS = {2: {"run": {"divergence_limit_m": 0.01}}, 4: {"plant": {"m_u": -1.0}}}


@pytest.fixture(scope="module")
def campaigns(fmu_dir, tmp_path_factory):
    """The same small campaign twice, on two fresh local clusters of 2 worker processes."""
    out = []
    for k in range(2):
        d = tmp_path_factory.mktemp(f"sweep{k}")
        out.append(run_sweep("slope", RUNS, SEED, workers=2, out_dir=d, fmu_dir=fmu_dir, t_end=T_END,
                             progress=False, overrides=FAULTS))
    return out


def _without_timing(path):
    rows = read_sweep(path)
    return [{k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in rows]


def test_draws_depend_only_on_seed_and_run_index():
    a = [draw_run(SEED, i) for i in range(5)]
    b = [draw_run(SEED, i) for i in reversed(range(5))][::-1]
    assert a == b
    assert draw_run(SEED, 0) != draw_run(SEED, 1) and draw_run(SEED, 0) != draw_run(SEED + 1, 0)
    assert list(a[0]) == [name for name, _, _ in DRAWN]
    for d in (draw_run(1, i) for i in range(200)):
        assert all(1 - SPREAD <= d[f"f_{p}"] <= 1 + SPREAD for p in PARAMETERS)
        assert 0.0 <= d["V_c"] <= 0.3 and -math.pi <= d["theta_c"] <= math.pi
        assert abs(d["dx0"]) <= 5.0 and abs(d["dz0"]) <= 5.0 and abs(d["dtheta0"]) <= 0.3


def test_campaign_is_reproducible_from_the_seed(campaigns):
    first, second = campaigns
    a, b = _without_timing(first.out_dir / "sweep.csv"), _without_timing(second.out_dir / "sweep.csv")
    assert len(a) == RUNS
    assert a == b                                   # identical apart from wall_s and worker
    # and the files are byte-identical once the timing columns are blanked
    names = [n for n, _, _ in SWEEP_COLUMNS]
    assert list(read_sweep(first.out_dir / "sweep.csv")[0]) == names
    for i, row in enumerate(a):
        assert row["run"] == i
        for name, value in draw_run(SEED, i).items():
            assert row[name] == value               # the drawn values, exactly (repr round trip)


def _direct_row(fmu_dir, i, **run_kw):
    """Run i of the campaign run here, without Dask: (its result, summarize, convergence)."""
    from harness.engines.cosim import run_cosim
    from harness.outputs.metrics import summarize
    from harness.scenario import load_scenario
    from harness.campaigns.sweep import convergence, drawn_scenario
    sc = drawn_scenario(load_scenario("slope"), draw_run(SEED, i))
    r = run_cosim(sc, sc.step_s, "gauss-seidel", fmu_dir=fmu_dir, t_end=T_END, **run_kw)
    return r, summarize(r.columns, sc.controller.u_d), convergence(r.columns, sc.controller.u_d)


def test_failing_runs_are_rows_with_reasons_and_the_campaign_goes_on(campaigns, fmu_dir):
    """Each row is the run it names: its metrics equal those of the same draws run here without
    Dask, exactly (same code, same arithmetic; the CSV keeps repr), the failed ones included."""
    res = campaigns[0]
    rows = {int(r["run"]): r for r in read_sweep(res.out_dir / "sweep.csv")}
    assert rows[2]["status"] == "failed" and "divergence limit" in rows[2]["reason"]
    r, s, _ = _direct_row(fmu_dir, 2, divergence_limit_m=0.01)       # its rows up to the fault
    assert r.status == "failed" and rows[2]["reason"] == r.reason
    assert rows[2]["t_reached_s"] == r.t_end > 0.0 and rows[2]["max_abs_M"] == s["max_abs_M"]
    assert rows[4]["status"] == "failed" and rows[4]["reason"].startswith("ParameterError")
    assert "m_u" in rows[4]["reason"] and rows[4]["max_abs_M"] is None and rows[4]["t_reached_s"] == 0.0
    for i in set(range(RUNS)) - set(FAULTS):
        assert rows[i]["status"] == "ok", rows[i]["reason"]
        assert rows[i]["reason"] == "" and rows[i]["t_reached_s"] == pytest.approx(T_END, abs=1e-9)
        r, s, c = _direct_row(fmu_dir, i)
        for k in ("settle_time_s", "rms_z_F_settled", "max_abs_z_F_settled", "last_quarter_max_abs_z_F",
                  "max_abs_M", "max_abs_X", "mean_abs_M_last_20s"):
            assert rows[i][k] == s[k], (i, k)
        assert rows[i]["final_u_err"] == s["final"]["u_err"] and rows[i]["final_z_F"] == s["final"]["z_F"], i
        assert rows[i]["converged"] == (1.0 if c["converged"] else 0.0), i
    summary = json.loads((res.out_dir / "sweep.json").read_text())
    assert summary["ok"] == RUNS - len(FAULTS) and summary["failed"] == len(FAULTS)
    assert summary["workers_seen"] == 2
    workers = {rows[i]["worker"] for i in rows}
    assert all(w.split(":")[-1] != str(os.getpid()) for w in workers)   # ran in worker processes


def test_csv_is_plain_its_columns_described_in_the_json_and_figures_are_written(campaigns):
    import pandas
    res = campaigns[0]
    text = (res.out_dir / "sweep.csv").read_text().splitlines()
    assert text[0].split(",")[0] == "run" and not any(ln.startswith("#") for ln in text)
    assert len(pandas.read_csv(res.out_dir / "sweep.csv")) == RUNS == len(text) - 1   # one row per run, no options
    meta = json.loads((res.out_dir / "sweep.json").read_text())["sweep_csv"]
    assert meta["title"].startswith(f"auvbf sweep slope: {RUNS} runs, seed {SEED}")
    assert [c["name"] for c in meta["columns"]] == text[0].split(",")
    described = {c["name"]: c for c in meta["columns"]}
    for name, unit, dist in DRAWN:
        assert described[name]["unit"] == unit and dist in described[name]["description"]
    for name in ("histograms.png", "failures.png"):
        p = res.out_dir / name
        assert p.stat().st_size > 10_000 and p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the campaign summary row of each run is finite where present
    for r in read_sweep(res.out_dir / "sweep.csv"):
        for k in ("max_abs_M", "max_abs_X", "final_u_err"):
            assert r[k] is None or np.isfinite(r[k])


# --------------------------------------------------------------------------- --scheduler
def _start(cmd, log):
    return subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)


def _stop(proc):
    """Stop a process this test started (its own process group), within a few seconds."""
    if proc.poll() is not None:
        return
    try:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=15)
    except (ProcessLookupError, subprocess.TimeoutExpired):
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.wait(timeout=15)


def test_scheduler_path_against_dask_scheduler_and_worker_processes(fmu_dir, tmp_path):
    """`auvbf sweep --scheduler ADDRESS` on a `dask scheduler` + `dask worker` started on 127.0.0.1."""
    from harness.cli import main
    dask_cli = pathlib.Path(sys.executable).with_name("dask")
    sched_file = tmp_path / "scheduler.json"
    log = open(tmp_path / "dask.log", "w")
    procs = []
    try:
        procs.append(_start([str(dask_cli), "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                             "--scheduler-file", str(sched_file), "--idle-timeout", "300"], log))
        deadline = time.monotonic() + 60
        while not sched_file.exists() and time.monotonic() < deadline:
            assert procs[0].poll() is None, (tmp_path / "dask.log").read_text()
            time.sleep(0.2)
        address = json.loads(sched_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        procs.append(_start([str(dask_cli), "worker", address, "--nthreads", "1", "--nworkers", "2",
                             "--host", "127.0.0.1", "--no-dashboard", "--death-timeout", "60",
                             "--local-directory", str(tmp_path / "worker")], log))
        from dask.distributed import Client
        with Client(address, timeout="30s") as c:
            c.wait_for_workers(2, timeout=60)
        out = tmp_path / "remote"
        rc = main(["sweep", "slope", "--runs", "3", "--seed", str(SEED), "--scheduler", address, "--out", str(out),
                   "--t-end", "1.0", "--fmu-dir", str(fmu_dir)])
        assert rc == 0
        rows = read_sweep(out / "sweep.csv")
        assert [r["status"] for r in rows] == ["ok"] * 3
        summary = json.loads((out / "sweep.json").read_text())
        assert summary["scheduler"] == address and summary["workers_seen"] == 2
        # the runs ran in the external worker processes, not in this one
        assert all(r["worker"].split(":")[-1] != str(os.getpid()) for r in rows)
        # and drew the same values as a local campaign with the same seed would
        for i, r in enumerate(rows):
            assert all(r[k] == v for k, v in draw_run(SEED, i).items())
    finally:
        for p in reversed(procs):
            _stop(p)
        log.close()
    assert all(p.poll() is not None for p in procs)


_SWEEP_CHILD = """
import sys
from harness.cli import main
sys.exit(main(sys.argv[1:]))
"""


def _comparable(rows):
    """Rows without what differs between any two executions: the wall time and the worker's pid."""
    return [{k: v for k, v in r.items() if k not in ("wall_s", "worker")} for r in rows]


def test_a_killed_campaign_resumes_to_the_uninterrupted_result(fmu_dir, tmp_path):
    """40 runs, the client killed (SIGKILL) after about 15 rows: --resume runs only the rest, and the
    40 rows equal those of a campaign never stopped (recycled every 5 runs per worker on the way).

    Nothing here waits on a fixed time a loaded machine could exceed: the restarts between waves wait up
    to RESTART_TIMEOUT_S for one worker (:func:`harness.campaigns.sweep._restart_workers`), the journal
    wait 1800 s, and the rows compared do not depend on which worker ran them or when."""
    import signal
    import subprocess
    import sys
    import time as _time
    n, t_end = 40, 1.0
    ref = run_sweep("slope", n, SEED, workers=2, out_dir=tmp_path / "ref", fmu_dir=fmu_dir, t_end=t_end,
                    progress=False, plots=False, recycle_every=None)
    out = tmp_path / "stopped"
    cmd = [sys.executable, "-c", _SWEEP_CHILD, "sweep", "slope", "--runs", str(n), "--seed", str(SEED),
           "--workers", "2", "--out", str(out), "--fmu-dir", str(fmu_dir), "--t-end", str(t_end),
           "--recycle-every", "5"]
    child = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    journal = out / "sweep.journal"
    try:
        # no test may depend on an idle machine (issue 29 item 7): the child gets as long as it needs to journal
        # 15 rows (seconds on an idle machine); only a child that has ended fails the wait early
        deadline = _time.monotonic() + 1800
        while _time.monotonic() < deadline:
            if journal.exists() and len(journal.read_text().splitlines()) - 1 >= 15:
                break
            assert child.poll() is None, child.communicate()
            _time.sleep(0.05)
        else:
            pytest.fail(f"the campaign journaled fewer than 15 rows in 1800 s: {journal.read_text()[-500:]!r}"
                        if journal.exists() else "the campaign wrote no journal in 1800 s")
        os.killpg(child.pid, signal.SIGKILL)         # the client and its local cluster, at once
        child.wait(timeout=60)
    finally:
        if child.poll() is None:
            os.killpg(child.pid, signal.SIGKILL)
    recorded = len(journal.read_text().splitlines()) - 1
    assert 15 <= recorded < n and not (out / "sweep.csv").exists()
    res = run_sweep("slope", n, SEED, workers=2, out_dir=out, fmu_dir=fmu_dir, t_end=t_end, progress=False,
                    plots=False, resume=True, recycle_every=5)
    summary = json.loads((out / "sweep.json").read_text())
    assert summary["resumed_runs"] == recorded and summary["recycle_every"] == 5
    assert len(res.rows) == n and [r["run"] for r in res.rows] == list(range(n))
    assert _comparable(res.rows) == _comparable(ref.rows)
    assert _comparable(read_sweep(out / "sweep.csv")) == _comparable(read_sweep(tmp_path / "ref" / "sweep.csv"))
    with pytest.raises(ValueError, match=r"another campaign \(differs in seed"):
        run_sweep("slope", n, SEED + 1, workers=1, out_dir=out, fmu_dir=fmu_dir, t_end=t_end, progress=False,
                  plots=False, resume=True)
