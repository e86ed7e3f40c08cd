"""Bottom sensors of the plant: altimeter and forward-looking echo sounder (standard library only).

docs/EQUATIONS.md section 15.1.  The ray, the sample-and-hold and the bottom are
:mod:`auvcore.sensors`, shared with the 6-DOF plant; this module keeps the names the 3-DOF plant
and its tests import.
"""
from auvcore.sensors import RAY_STEP_M, RAY_TOL_M, Bottom, SampledSensor, ray_range

__all__ = ["ray_range", "SampledSensor", "Bottom", "RAY_STEP_M", "RAY_TOL_M"]
