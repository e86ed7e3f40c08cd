"""FMI co-simulation slave of the heading autopilot (pythonfmu; pythonfmu3 for the FMI 3.0 build).

Built into ``HeadingAutopilot.fmu`` by :mod:`harness.fmubuild` (kind ``"heading"``), which bundles
the pure modules of :mod:`fmu_heading` and :mod:`auvcore` under package names unique to the build
and rewrites the imports below to them.

Integral line-of-sight guidance to a horizontal track, a heading PID with anti-windup and the
rudder angle through its u^2 authority (:mod:`fmu_heading.law`, docs/EQUATIONS.md section 18),
with the ports of :data:`fmu_heading.ports.PORTS`: inputs x, y, psi, r, u read from the 6-DOF
plant's outputs of the same names, outputs delta_r (read by the plant input delta_r), N_d,
psi_d, y_track, x_track, x_along (appended: the along-track distance flown, EQUATIONS 22.3).

Step semantics, input and parameter checks, refusals and the saved state are those of the
controllers (docs/EQUATIONS.md section 7), implemented once in :class:`auvcore.fmi.ControllerSlave`:
outputs a direct-feedthrough function of the inputs and the internal state, which is the active
segment, the two clamped integrators (y_int, psi_int) and the anchor of the along-track distance
flown, carried by the saved state as ``_segment``, ``_integrals`` and ``_along``.
"""
from auvcore import fmi
from fmu_heading.discrete import DiscreteHeading
from fmu_heading.params import HeadingParams
from fmu_heading.ports import PORTS


class HeadingAutopilot(fmi.ControllerSlave):
    """Integral LOS guidance, heading PID with anti-windup, rudder allocation (fmu_heading.law)."""

    author = "AUV bottom-following co-simulation developers"
    description = ("Heading autopilot: integral line-of-sight guidance to a horizontal track (Borhaug et al. 2008), "
                   "heading PID with anti-windup, rudder angle through its u^2 authority.")

    PARAMS = HeadingParams
    PORTS = PORTS
    EXTRA_STATE_KEYS = ("_segment", "_integrals", "_along")

    def _make_controller(self, params):
        return DiscreteHeading(params)

    def _extra_state(self):
        a = self._ctrl.anchor
        return {"_segment": self._ctrl.segment, "_integrals": list(self._ctrl.integrals),
                "_along": list(a) if a is not None else None}

    def _restore_internal(self, extra):
        if extra.get("_segment") is not None:
            self._ctrl.segment = int(extra["_segment"])
        if extra.get("_integrals") is not None:
            self._ctrl.integrals = [float(v) for v in extra["_integrals"]]
        a = extra.get("_along")               # None: saved before the first step (or by an FMU without x_along)
        self._ctrl.anchor = tuple(float(v) for v in a) if a is not None else None
