"""Port table of the plant FMU (``AUVPlant.fmu``): see :mod:`auvcore.ports`.

Inputs X (N), M (N.m) and the thrust commands T1, T2 (N), read from the
controller outputs of the same names (X, M are applied with actuators =
'force', T1, T2 with actuators = 'thrusters', docs/EQUATIONS.md 14.1);
outputs the measured state, then the applied force and torque, the altimeter
and the true position and current (docs/EQUATIONS.md section 13).  The plant
has no direct feedthrough: no output depends on an input at the same instant.
"""
from auvcore.ports import OFF_GRID_OUTPUT, PLANT_PORTS, SAMPLE_COUNT_OUTPUTS, names

__all__ = ["PORTS", "INPUTS", "OUTPUTS", "STATES"]

#: Plant state, in the order of the state vector; the first six outputs.
STATES = ("x", "z", "theta", "u", "w", "q")

#: The table (and its input limits) lives in :mod:`auvcore.ports` (the 6-DOF plant has the same ports and more);
#: the sample counters (EQUATIONS 16.8) are appended last.
PORTS = PLANT_PORTS + SAMPLE_COUNT_OUTPUTS + (OFF_GRID_OUTPUT,)     # off_grid appended last (issue 25)
INPUTS = names(PORTS, "input")
OUTPUTS = names(PORTS, "output")          # the states first (tests/core/test_ports.py)
