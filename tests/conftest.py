"""Shared fixtures: the real FMUs, built once per test session into a temp folder."""
import pathlib

import pytest

# tests/helpers.py holds assertions (one_line, assert_freed, ...): let pytest explain their failures.
pytest.register_assert_rewrite("tests.helpers")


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
