"""Baseline controller: line-of-sight guidance with a pitch PID and a surge PI.

A conventional autopilot of the kind Fossen's MSS toolbox ships, with the same
ports as the adaptive controller, so that it plugs into the same plant by name.
The pure modules import only the standard library, :mod:`fmu_plant` (parameter
machinery) and :mod:`fmu_controller` (paths); ``build.py`` bundles them.
"""
from .params import BaselineParams

__all__ = ["BaselineParams"]
