"""Adaptive bottom-following controller: pure law, paths and its FMU slave.

The pure modules (:mod:`.dual`, :mod:`.paths`, :mod:`.params`, :mod:`.law`)
import only the standard library and :mod:`fmu_plant` (the heave model the
controller treats as known, and the parameter machinery); ``build.py`` bundles
them into ``BottomFollowingController.fmu``.
"""
from .params import CONTROLLER_INPUTS, CONTROLLER_OUTPUTS, ControllerParams, THETA_NAMES

__all__ = ["ControllerParams", "THETA_NAMES", "CONTROLLER_INPUTS", "CONTROLLER_OUTPUTS"]
