"""Port table of the plant FMU (``AUVPlant.fmu``): see :mod:`auvcore.ports`.

Inputs X (N), M (N.m) and the thrust commands T1, T2 (N), read from the
controller outputs of the same names (X, M are applied with actuators =
'force', T1, T2 with actuators = 'thrusters', docs/EQUATIONS.md 14.1);
outputs the measured state, then the applied force and torque, the altimeter
and the true position and current (docs/EQUATIONS.md section 13).  The plant
has no direct feedthrough: no output depends on an input at the same instant.
"""
from auvcore.ports import names, port

__all__ = ["PORTS", "INPUTS", "OUTPUTS", "STATES"]

#: Plant state, in the order of the state vector; the first six outputs.
STATES = ("x", "z", "theta", "u", "w", "q")

#: Largest |X| and |M| accepted are about 1000 times anything the law commands in the
#: shipped scenarios (docs/EQUATIONS.md section 7, docs/RELIABILITY.md).  T1, T2 accept
#: 1e9 N: the controllers' exact split X/2 +- M/(2d) of the largest accepted X, M at the
#: smallest thruster_d (0.05 m) is 1e8 N, and with actuators = "force" they are not applied.
PORTS = (
    port("X", "input", "N", "Surge force of the thrusters (read from the controller output X).", limit=1.0e6),
    port("M", "input", "N.m", "Pitch moment of the thrusters, positive nose-down (read from the controller output M).",
         limit=1.0e7),
    port("T1", "input", "N", "Thrust command of the upper stern thruster (actuators = 'thrusters'; read from the "
         "controller output T1).", limit=1.0e9),
    port("T2", "input", "N", "Thrust command of the lower stern thruster (actuators = 'thrusters'; read from the "
         "controller output T2).", limit=1.0e9),
    port("x", "output", "m", "Horizontal position of the vehicle (inertial frame).", initial=("x0",)),
    port("z", "output", "m", "Depth of the vehicle, positive down (inertial frame).", initial=("z0",)),
    port("theta", "output", "rad", "Pitch angle, positive nose-down.", initial=("theta0",)),
    port("u", "output", "m/s", "Surge speed relative to the water (body frame).", initial=("u0",)),
    port("w", "output", "m/s", "Heave speed relative to the water (body frame, positive down).", initial=("w0",)),
    port("q", "output", "rad/s", "Pitch rate, positive nose-down.", initial=("q0",)),
    port("X_applied", "output", "N", "Surge force actually applied after saturation and rate limit."),
    port("M_applied", "output", "N.m",
         "Pitch moment actually applied after saturation and rate limit, positive nose-down."),
    port("altitude", "output", "m", "Altimeter: vertical distance from the vehicle down to the bottom."),
    port("x_true", "output", "m", "True horizontal position (without measurement noise).", initial=("x0",)),
    port("z_true", "output", "m", "True depth (without measurement noise).", initial=("z0",)),
    port("V_c_true", "output", "m/s", "True current speed (drifts when current_sigma > 0).", initial=("V_c",)),
    port("theta_c_true", "output", "rad", "True current direction, from x towards z.", initial=("theta_c",)),
    port("T1_applied", "output", "N", "Thrust of the upper stern thruster (0 with actuators = 'force')."),
    port("T2_applied", "output", "N", "Thrust of the lower stern thruster (0 with actuators = 'force')."),
    port("altitude_valid", "output", "1", "1 when the altimeter's last sample found the bottom, 0 after a dropout "
         "(altitude then holds its last valid sample)."),
    port("range_forward", "output", "m", "Forward echo sounder: range to the bottom along its down-look ray "
         "(held between samples; its last valid sample after a dropout)."),
    port("range_forward_valid", "output", "1", "1 when the forward echo sounder's last sample found the bottom "
         "within its range, 0 after a dropout."),
    port("altitude_true", "output", "m", "True vertical distance from the vehicle down to the bottom."),
)
INPUTS = names(PORTS, "input")
OUTPUTS = names(PORTS, "output")          # the states first (tests/core/test_ports.py)
