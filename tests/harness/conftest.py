"""Fixtures of the harness-layer reliability tests (tests/harness/test_reliability_harness.py)."""
import signal
import tempfile

import pytest
from fmpy.fmi2 import FMU2Slave

from harness.engines.cosim import run_cosim
from harness.scenario import load_scenario
from tests.helpers import FAULT_MODES, H, build_faulty_plant, forget_fmu_modules


@pytest.fixture(scope="module")
def faulty(controller_fmu, tmp_path_factory):
    """{mode: fmu_dir} for every fault mode."""
    root = tmp_path_factory.mktemp("faulty")
    yield {m: build_faulty_plant(root / m, m, controller_fmu) for m in FAULT_MODES}
    forget_fmu_modules(root)


@pytest.fixture
def lifecycle(monkeypatch, tmp_path):
    """Record terminate/freeInstance calls and send run_cosim's unzip folders to a private tempdir."""
    calls = []
    orig_term, orig_free = FMU2Slave.terminate, FMU2Slave.freeInstance

    def term(self):
        calls.append(("terminate", self.instanceName))
        return orig_term(self)

    def free(self):
        calls.append(("freeInstance", self.instanceName))
        return orig_free(self)

    monkeypatch.setattr(FMU2Slave, "terminate", term)
    monkeypatch.setattr(FMU2Slave, "freeInstance", free)
    tmp = tmp_path / "tmpdir"
    tmp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(tmp))
    return {"calls": calls, "tmp": tmp}


@pytest.fixture(scope="module")
def reference_run(fmu_dir):
    """A short good run with the real FMUs, to compare the runs after a fault with."""
    r = run_cosim(load_scenario("slope"), H, fmu_dir=fmu_dir, t_end=0.3)
    assert r.status == "ok"
    return r


@pytest.fixture
def default_sigint():
    """SIGINT at Python's default handler for the test (a CI runner may start us with it ignored)."""
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, old)
