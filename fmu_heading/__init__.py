"""Heading autopilot: integral line-of-sight guidance to a horizontal track, heading PID, rudder.

The horizontal-plane autopilot beside the bottom follower on the 6-DOF plant (issue 19): ILOS
guidance (Borhaug, Pavlov, Pettersen 2008) to a straight track or a polyline, a heading PID with
anti-windup, and the rudder angle through its u^2 authority (docs/EQUATIONS.md section 18).  The
pure modules import only the standard library and :mod:`auvcore`; ``harness.fmubuild`` bundles
them with the core into ``HeadingAutopilot.fmu``.
"""
from .params import HeadingParams

__all__ = ["HeadingParams"]
