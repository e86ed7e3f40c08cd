"""Port table of the heading autopilot FMU (``HeadingAutopilot.fmu``): see :mod:`auvcore.ports`.

Inputs: the horizontal state read from the 6-DOF plant's outputs of the same names (NED: x
north, y east, heading psi clockwise from north, yaw rate r, surge speed u through the water).
Outputs: the rudder command (read by the plant input ``delta_r``), then the yaw moment demand,
the desired heading and the track errors (docs/EQUATIONS.md section 18), and, appended last, the
along-track distance flown ``x_along`` (EQUATIONS 22.3: the bottom follower's x on a survey).  Every output is a
direct-feedthrough function of the inputs and the internal state (the active segment and the
two integrators): the dependencies below are the inputs each one reads.
"""
from auvcore.ports import names, port

__all__ = ["PORTS", "INPUTS", "OUTPUTS"]

#: The inputs each output reads (EQUATIONS 18.1-18.5); N_d reads u through the yaw-rate limit.
_TRACK = ("x", "y")
_MOMENT = ("x", "y", "psi", "r", "u", "theta", "phi")

PORTS = (
    port("x", "input", "m", "Measured north position (read from the plant output x).", limit=1.0e6),
    port("y", "input", "m", "Measured east position (read from the plant output y).", limit=1.0e6),
    port("psi", "input", "rad", "Measured heading, NED: clockwise from north (read from the plant output psi).",
         limit=1.0e3),
    port("r", "input", "rad/s", "Measured yaw rate, NED: positive turning to starboard (read from the plant "
         "output r).", limit=100.0),
    port("u", "input", "m/s", "Measured surge speed relative to the water (read from the plant output u).",
         limit=50.0),
    port("delta_r", "output", "rad", "Rudder angle command, Prestero's sign (N = N_uudr u|u| delta_r, N_uudr < 0), "
         "within +-delta_max (read by the plant input delta_r).", _MOMENT),
    port("N_d", "output", "N.m", "Yaw moment demand of the rate-limited heading PID, NED: positive turns the nose "
         "to starboard.", _MOMENT),
    port("psi_d", "output", "rad", "Desired heading of the integral line-of-sight guidance, in (-pi, pi].", _TRACK),
    port("y_track", "output", "m", "Cross-track error, positive to the right of the track (east of a north-going "
         "one).", _TRACK),
    port("x_track", "output", "m", "Along-track distance from the track's first point.", _TRACK),
    # appended (issue 21): existing value references unchanged
    port("x_along", "output", "m", "Along-track distance flown: the arc length of the horizontal path through the "
         "positions (x, y) of the steps, from the first evaluation's x_track; never decreases (EQUATIONS 22.3; the "
         "bottom follower's x on a survey).", _TRACK),
    # appended (issue 25): the attitude the heading term fades with (EQUATIONS 18.8); unconnected 0: as before
    port("theta", "input", "rad", "Measured pitch, positive nose-down (read from the plant output theta; 0 when "
         "unconnected).", limit=10.0),
    port("phi", "input", "rad", "Measured roll, NED (read from the plant output phi; 0 when unconnected).",
         limit=10.0),
)
INPUTS = names(PORTS, "input")
OUTPUTS = names(PORTS, "output")
