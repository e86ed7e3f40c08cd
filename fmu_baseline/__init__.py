"""Baseline controller: line-of-sight guidance with a pitch PID and a surge PI.

A conventional autopilot of the kind Fossen's MSS toolbox ships, with the same
ports as the adaptive controller, so that it plugs into the same plant by name.
The pure modules import only the standard library and :mod:`auvcore`;
``build.py`` bundles them with the core into ``BaselineController.fmu``.
"""
from .params import BaselineParams

__all__ = ["BaselineParams"]
