"""Fixtures of the FMU-layer tests."""
import pytest
from fmpy import extract

from tests.helpers import forget_fmu_modules


@pytest.fixture(scope="module")
def unzipped(plant_fmu, controller_fmu, tmp_path_factory):
    d = tmp_path_factory.mktemp("unzipped")
    yield {"plant": (plant_fmu, extract(str(plant_fmu), unzipdir=str(d / "plant"))),
           "controller": (controller_fmu, extract(str(controller_fmu), unzipdir=str(d / "controller")))}
    forget_fmu_modules(d)
