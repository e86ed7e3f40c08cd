"""Shared fixtures: the real FMUs, built once per test session into a temp folder."""
import pathlib

import pytest


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory):
    """Folder with AUVPlant.fmu, BottomFollowingController.fmu and BaselineController.fmu built by build.py's code."""
    from harness.fmubuild import build_all
    d = tmp_path_factory.mktemp("fmus")
    build_all(d)
    return pathlib.Path(d)


@pytest.fixture(scope="session")
def plant_fmu(fmu_dir):
    from harness.fmubuild import PLANT_FMU
    return fmu_dir / PLANT_FMU


@pytest.fixture(scope="session")
def controller_fmu(fmu_dir):
    from harness.fmubuild import CONTROLLER_FMU
    return fmu_dir / CONTROLLER_FMU


# Leave the test process without running the interpreter's teardown.  A process
# that has hosted pythonfmu FMUs (their native wrapper) and numpy's OpenBLAS
# occasionally aborts in an exit handler ("corrupted double-linked list",
# docs/PERFORMANCE.md); the test results are all reported by then, so the exit
# status is passed on unchanged and nothing else is skipped but that teardown.
_EXIT = {}


def pytest_sessionfinish(session, exitstatus):
    _EXIT["status"] = int(exitstatus)


def pytest_unconfigure(config):
    if "status" in _EXIT and not hasattr(config, "workerinput"):
        import os
        import sys
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(_EXIT["status"])
