"""Plant of the AUV bottom-following co-simulation: its model and its FMU slave.

The pure modules (:mod:`.params`, :mod:`.ports`, :mod:`.dynamics`,
:mod:`.environment`, :mod:`.vehicle`) import only the standard library and
:mod:`auvcore`; ``build.py`` bundles them with the core into ``AUVPlant.fmu``.
"""
from auvcore.spec import ParameterError

from .params import PlantParams
from .ports import INPUTS, OUTPUTS, STATES

__all__ = ["PlantParams", "INPUTS", "OUTPUTS", "STATES", "ParameterError"]
