"""FMI co-simulation slave of the safety envelope (pythonfmu; pythonfmu3 for the FMI 3.0 build).

Built into ``SafetyEnvelope.fmu`` by :mod:`harness.fmubuild` (kind ``"envelope"``), which bundles the pure modules
of :mod:`fmu_envelope` and :mod:`auvcore` under package names unique to the build and rewrites the imports below.

A supervisor in the actuator path (docs/EQUATIONS.md 24): the commands of the bottom follower and the heading
autopilot pass through it unchanged while every check holds; least altitude, greatest depth, pitch and roll
bounds, loss of bottom lock and loss of heading control each trip it (:mod:`fmu_envelope.law`), and it then flies
the climb itself and sends ``abort``.  Step semantics, checks, refusals and the saved state are the controllers'
(:class:`auvcore.fmi.ControllerSlave`); the internal state (latches, timers) travels as ``_envelope``.
"""
from auvcore import fmi
from fmu_envelope.discrete import DiscreteEnvelope
from fmu_envelope.law import State
from fmu_envelope.params import EnvelopeParams
from fmu_envelope.ports import PORTS


class SafetyEnvelope(fmi.ControllerSlave):
    """Least altitude, greatest depth, attitude, bottom lock and heading control, watched apart from the law."""

    author = "AUV bottom-following co-simulation developers"
    description = ("Safety envelope: passes the commands through while the vehicle is within its limits; on a "
                   "trip climbs at the fins' or thrusters' limit and aborts (IMC OperationalLimits, LRAUV).")

    PARAMS = EnvelopeParams
    PORTS = PORTS
    EXTRA_STATE_KEYS = ("_envelope",)

    def _make_controller(self, params):
        return DiscreteEnvelope(params)

    def _extra_state(self):
        return {"_envelope": list(self._ctrl.state)}

    def _restore_internal(self, extra):
        s = extra.get("_envelope")
        if s is not None:
            self._ctrl.state = State(int(s[0]), int(s[1]), bool(s[2]), bool(s[3]), bool(s[4]), bool(s[5]),
                                     float(s[6]), float(s[7]), float(s[8]))
