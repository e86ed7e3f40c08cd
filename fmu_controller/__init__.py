"""Adaptive bottom-following controller: its law and its FMU slave.

The pure modules (:mod:`.params`, :mod:`.ports`, :mod:`.law`,
:mod:`.discrete`, :mod:`.current_observer`) import only the standard library
and :mod:`auvcore`; ``build.py`` bundles them with the core into
``BottomFollowingController.fmu``.
"""
from .params import THETA_NAMES, ControllerParams

__all__ = ["ControllerParams", "THETA_NAMES"]
