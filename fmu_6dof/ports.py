"""Port table of the 6-DOF plant FMU (``AUV6DOF.fmu``): see :mod:`auvcore.ports`.

Every port of the 3-DOF plant (:data:`auvcore.ports.PLANT_PORTS`) with the same name and meaning,
in the bottom follower's convention (x north = along the straight track, z depth, theta and q
positive nose-down, u and w relative to the water in the body frame; docs/EQUATIONS.md 1 and 17.1),
then the inputs of the propeller and the fins and the outputs of the other degrees of freedom
(NED: psi clockwise from north, phi, p, r as Fossen's).  No direct feedthrough.
"""
from auvcore.ports import OFF_GRID_OUTPUT, PLANT_PORTS, SAMPLE_COUNT_OUTPUTS, names, port

__all__ = ["PORTS", "INPUTS", "OUTPUTS", "STATES"]

#: The first six outputs, as the 3-DOF plant's.
STATES = ("x", "z", "theta", "u", "w", "q")

PORTS = PLANT_PORTS + (
    port("delta_s", "input", "rad", "Stern-plane angle command (Prestero's sign: positive lifts the tail, "
         "nose down; actuators = 'fins').", limit=10.0),
    port("n_prop", "input", "1/s", "Propeller rate command (rev/s; rpm = 60 n; actuators = 'fins').", limit=1.0e4),
    port("delta_r", "input", "rad", "Rudder angle command (Prestero's sign: positive pushes the tail to "
         "starboard, yaw to port).", limit=10.0),
    port("y", "output", "m", "East position (NED).", initial=("y0",)),
    port("psi", "output", "rad", "Heading (NED: clockwise from north).", initial=("psi0",)),
    port("phi", "output", "rad", "Roll angle (NED: starboard down positive).", initial=("phi0",)),
    port("v", "output", "m/s", "Sway speed relative to the water (body frame, starboard positive).",
         initial=("v0",)),
    port("p", "output", "rad/s", "Roll rate (NED).", initial=("p0",)),
    port("r", "output", "rad/s", "Yaw rate (NED).", initial=("r0",)),
    port("delta_s_applied", "output", "rad", "Stern-plane angle after its servo (rate limit, lag, deflection "
         "limit)."),
    port("delta_r_applied", "output", "rad", "Rudder angle after its servo (rate limit, lag, deflection limit)."),
    port("n_applied", "output", "1/s", "Propeller rate after its first-order lag (rev/s)."),
) + SAMPLE_COUNT_OUTPUTS + (                # appended: the sample counters (EQUATIONS 16.8), then issue 25's
    OFF_GRID_OUTPUT,
    port("out_of_water", "output", "1", "Fraction 0..1 of the hull's length above the sea surface z = 0: its "
         "buoyancy, and the lift of a fin or the thrust of the propeller out of the water, are gone (EQUATIONS "
         "17.13)."),
)
INPUTS = names(PORTS, "input")
OUTPUTS = names(PORTS, "output")
