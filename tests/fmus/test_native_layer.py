"""The FMUs' native layer never crashes its host (issue 26; docs/RELIABILITY.md "The native layer").

The library every FMU carries is the project's own (harness/loader/loader.c): it calls the pythonfmu
slave objects through the Python C API, holds one reference to each and releases it once, and runs
nothing at exit.  pythonfmu's library released the slave twice after any Python exception (the next
FMU in the process segfaulted) and read freed memory at exit.  Each test runs in processes of its
own (a crash must not take pytest with it) and would have failed on pythonfmu's library:

* the crash sequence: a fatal instance (m_u = -10), then others, 50 rounds in one fmpy process with
  ``gc.collect()``, FMI 2.0 and 3.0 (pythonfmu's library: exit -11 in round 0, docs/RELIABILITY.md);
* valgrind (memcheck, ``--error-exitcode``) on the C host (tests/fmus/c_host/host.c) with the plant and
  the controller, once running and once with the plant fatal at initialization, and on fmpy: no invalid
  read or write, no block definitely lost by an FMU's library;
* 500 child processes that end normally, fail a run, fail at initialization, abandon an instance
  without freeInstance, or get a KeyboardInterrupt (in the host's code or inside the slave): each exits
  with its expected code, never -6 (abort) or -11 (segfault).
"""
import json
import pathlib
import re
import shutil
import subprocess
import sys
import zipfile

import pytest
from fmpy import read_model_description

from harness.fmubuild import CONTROLLER_FMU, PLANT_FMU, build
from tests.fmus.test_other_tools import _host_config, c_host  # noqa: F401  (c_host: a fixture)

HERE = pathlib.Path(__file__).resolve().parent
STRESS = HERE / "native_stress.py"
SUPPRESSIONS = HERE / "valgrind.supp"
ROUNDS = 50
CHILDREN = 500
PARALLEL = 4
#: memcheck: addressability errors (invalid read, write, free) fail the run; uninitialised-value
#: reports inside libpython (its own, docs/RELIABILITY.md) are not counted; leaks are read from the report.
VALGRIND = ["--error-exitcode=99", "--undef-value-errors=no", "--leak-check=full", "--errors-for-leak-kinds=none",
            "--show-leak-kinds=definite", f"--suppressions={SUPPRESSIONS}"]


@pytest.fixture(scope="module")
def fmus3(tmp_path_factory):
    d = tmp_path_factory.mktemp("native_fmi3")
    build("plant", d, 3)
    build("controller", d, 3)
    return d


def _stress(tmp_path, *args, timeout=600):
    work = tmp_path / "work"
    work.mkdir()
    return subprocess.run([sys.executable, str(STRESS), str(work), *map(str, args)], capture_output=True, text=True,
                          timeout=timeout)


def test_a_fatal_instance_then_others_50_rounds_in_one_process_never_crash(fmu_dir, fmus3, tmp_path):
    p = _stress(tmp_path, "sequence", ROUNDS, fmu_dir / PLANT_FMU, fmu_dir / CONTROLLER_FMU, fmus3 / PLANT_FMU,
                fmus3 / CONTROLLER_FMU)
    assert p.returncode == 0, (p.returncode, p.stderr[-3000:])
    assert p.stdout.strip().splitlines()[-1] == f"sequence: {ROUNDS} rounds"
    # the refusal is the slave's own message, then the report of its exception
    assert "parameter plant0.m_u = -10.0 violates bound > 0.0" in p.stdout + p.stderr


def test_500_children_each_end_with_their_expected_code(fmu_dir, fmus3, tmp_path):
    sys.path.insert(0, str(HERE))
    try:
        from native_stress import CASES
    finally:
        sys.path.remove(str(HERE))
    p = _stress(tmp_path, "children", CHILDREN, PARALLEL, fmu_dir / PLANT_FMU, fmus3 / PLANT_FMU)
    assert p.returncode == 0, p.stderr[-3000:]
    codes = json.loads(p.stdout.strip().splitlines()[-1])
    per_case = {case: CHILDREN // len(CASES) + (i < CHILDREN % len(CASES)) for i, case in enumerate(CASES)}
    assert codes == {case: {str(code): per_case[case]} for case, code in CASES.items()}, codes


# -- valgrind ------------------------------------------------------------------------------------------------
def _valgrind():
    exe = shutil.which("valgrind")
    if exe is None:
        pytest.skip("valgrind is not installed (Debian: apt-get install valgrind; .ci/run installs it as root)")
    return exe


def _own_problems(report, libraries):
    """Invalid accesses anywhere, and definitely-lost blocks whose allocation stack names an FMU's library."""
    invalid = re.findall(r"^==\d+== (Invalid (?:read|write|free)\b.*)$", report, re.M)
    lost = [block for block in re.split(r"\n==\d+== \n", report) if "definitely lost in loss record" in block
            and any(lib in block for lib in libraries)]
    return invalid, lost


def _assert_clean(p, libraries):
    report = p.stderr
    assert p.returncode != 99, report[-6000:]
    assert "ERROR SUMMARY: 0 errors" in report, report[-6000:]
    invalid, lost = _own_problems(report, libraries)
    assert not invalid and not lost, (invalid, lost)


def test_valgrind_on_the_c_host_plant_and_controller_one_fatal(c_host, fmu_dir, tmp_path):
    """env -i, PYTHONMALLOC=malloc (each Python object a malloc block memcheck sees); 5 steps, then a run where
    the plant is fatal at initialization and both instances are freed."""
    from harness.scenario import load_scenario
    vg = _valgrind()
    runs = []
    for kind in ("run", "fatal"):
        work = tmp_path / kind
        cfg = _host_config(fmu_dir, work, load_scenario("slope"), 5, "gauss-seidel")
        if kind == "fatal":
            md = read_model_description(str(fmu_dir / PLANT_FMU))
            vr = next(v.valueReference for v in md.modelVariables if v.name == "m_u")
            cfg.write_text(cfg.read_text().replace("\nlink ", f"\nreal plant {vr} -10.0\nlink ", 1))
        runs.append(subprocess.Popen(["env", "-i", "PYTHONMALLOC=malloc", vg, *VALGRIND, str(c_host), str(cfg),
                                      str(work / "out.csv")], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                     text=True))
    done = []
    for proc in runs:
        out, err = proc.communicate(timeout=900)
        done.append(subprocess.CompletedProcess(proc.args, proc.returncode, out, err))
    ok, fatal = done
    _assert_clean(ok, ("AUVPlant.so", "BottomFollowingController.so"))
    assert ok.returncode == 0 and "5 steps" in ok.stderr, ok.stderr[-3000:]
    _assert_clean(fatal, ("AUVPlant.so", "BottomFollowingController.so"))
    assert fatal.returncode == 1 and "m_u = -10.0 violates bound" in fatal.stderr, fatal.stderr[-3000:]
    assert "host: exit initialization mode failed for plant" in fatal.stderr


def test_valgrind_on_fmpy_a_fatal_plant_then_the_controller(fmu_dir, tmp_path):
    """The Python host: one fatal plant freed, one controller step; the FMUs' own libraries clean."""
    vg = _valgrind()
    script = tmp_path / "host.py"
    script.write_text(
        "import sys\n"
        "from fmpy import extract, read_model_description\n"
        "from fmpy.fmi2 import FMU2Slave\n"
        "def new(path, name):\n"
        "    md = read_model_description(path)\n"
        "    f = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), instanceName=name,\n"
        "                  modelIdentifier=md.coSimulation.modelIdentifier)\n"
        "    f.instantiate(loggingOn=True)\n"
        "    f.setupExperiment(startTime=0.0)\n"
        "    f.enterInitializationMode()\n"
        "    return md, f\n"
        "md, p = new(sys.argv[1], 'plant')\n"
        "p.setReal([next(v.valueReference for v in md.modelVariables if v.name == 'm_u')], [-10.0])\n"
        "try:\n"
        "    p.exitInitializationMode()\n"
        "except Exception as exc:\n"
        "    assert exc.status == 4, exc\n"
        "p.freeInstance()\n"
        "md, c = new(sys.argv[2], 'controller')\n"
        "c.exitInitializationMode()\n"
        "c.doStep(0.0, 0.05)\n"
        "c.terminate()\n"
        "c.freeInstance()\n"
        "print('fmpy host done')\n")
    p = subprocess.run([vg, *VALGRIND, sys.executable, str(script), str(fmu_dir / PLANT_FMU),
                        str(fmu_dir / CONTROLLER_FMU)], capture_output=True, text=True, timeout=900,
                       env={"PYTHONMALLOC": "malloc", "PATH": "/usr/bin:/bin"})
    _assert_clean(p, ("AUVPlant.so", "BottomFollowingController.so"))
    assert p.returncode == 0 and "fmpy host done" in p.stdout, p.stderr[-3000:]
    with zipfile.ZipFile(fmu_dir / PLANT_FMU) as z:   # what ran is the project's library, not pythonfmu's
        assert b"_auvbf_bridge" in z.read("binaries/linux64/AUVPlant.so")
