"""Safety envelope: a supervisor in the actuator path that does not depend on the law (docs/EQUATIONS.md 24).

Between the bottom follower and heading autopilot on one side and the plant on the other: it passes their
commands on unchanged (exact copies) while every check holds, and takes over when one trips: least altitude,
greatest depth, pitch and roll bounds, loss of bottom lock, loss of heading control.  The pure modules import
only the standard library and :mod:`auvcore`; ``harness.fmubuild`` bundles them with the core into
``SafetyEnvelope.fmu`` (kind ``envelope``).
"""
from .params import EnvelopeParams

__all__ = ["EnvelopeParams"]
