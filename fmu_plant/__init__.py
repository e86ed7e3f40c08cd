"""Plant of the AUV bottom-following co-simulation: pure model and its FMU slave.

The pure modules (:mod:`.spec`, :mod:`.params`, :mod:`.dynamics`) import only
the standard library; they are bundled into ``AUVPlant.fmu`` by ``build.py``.
"""
from .params import PLANT_INPUTS, PLANT_OUTPUTS, PLANT_STATES, PlantParams
from .spec import ParameterError

__all__ = ["PlantParams", "PLANT_INPUTS", "PLANT_OUTPUTS", "PLANT_STATES", "ParameterError"]
