"""FMI 2.0 co-simulation slave of the baseline controller (pythonfmu).

Built into ``dist/BaselineController.fmu`` by ``build.py``, which bundles the
pure modules of :mod:`fmu_baseline` and the modules of :mod:`fmu_controller`
and :mod:`fmu_plant` they import under package names unique to the build and
rewrites the imports below to them.

A conventional autopilot (integral line-of-sight guidance, pitch PID, surge PI:
:mod:`fmu_baseline.law`) with the ports of the adaptive controller: the same
inputs, read from the plant outputs of the same names, and the outputs X, M
and the diagnostics of :data:`fmu_baseline.params.BASELINE_DIAGNOSTICS` (same
names and meanings as the adaptive controller's).  It plugs into the same
plant by name (``harness/systems/closed_loop_baseline.toml``).  The applied
force and torque are read (and checked) but not used: no output depends on them.

Step semantics, input and parameter checks, refusals and the saved state are
those of the adaptive controller (docs/EQUATIONS.md section 7), implemented once
in :class:`fmu_controller.slaveglue.ControllerSlave`; the internal state is the
arc length s and the three clamped integrators (z_int, theta_int, u_int), which
the saved state carries as ``_integrals``.
"""
from fmu_baseline.discrete import DiscreteBaseline
from fmu_baseline.params import BASELINE_DIAGNOSTICS, BaselineParams
from fmu_controller import slaveglue
from fmu_controller.params import CONTROLLER_MEASURED, CONTROLLER_OUTPUTS
from fmu_controller.slaveglue import INPUT_LIMITS  # noqa: F401 (the limits this FMU checks)

OUTPUTS = CONTROLLER_OUTPUTS + BASELINE_DIAGNOSTICS

OUTPUT_DESCRIPTIONS = {
    "X": "Commanded surge force: drag feed-forward plus surge PI (read by the plant input X).",
    "M": "Commanded pitch moment, positive nose-down: pitch PID on the line-of-sight pitch (read by the "
         "plant input M).",
    "s": "Arc length of the virtual target along the path.",
    "s_dot": "Speed of the virtual target along the path: water-relative velocity on the path plus k_s x_F.",
    "x_F": "Along-path position error in the Serret-Frenet frame (eq 6).",
    "z_F": "Cross-path position error, positive below the path (eq 6).",
    "theta_F": "Path angle of the Serret-Frenet frame, positive where the path rises (eq 4).",
    "c_c": "Path curvature at the virtual target (eq 4).",
    "theta_rel": "Pitch relative to the path, theta + theta_F (eq 7).",
    "z1": "Surge error u - u_d.",
    "path_complete": "1 once the virtual target has passed the end of the path, else 0.",
}
OUTPUT_UNITS = {"X": "N", "M": "N.m", "s": "m", "s_dot": "m/s", "x_F": "m", "z_F": "m", "theta_F": "rad",
                "c_c": "1/m", "theta_rel": "rad", "z1": "m/s", "path_complete": "1"}
#: Inputs each output depends on directly (FMI output dependencies); checked by a test.
#: X_applied and M_applied feed nothing.
OUTPUT_DEPENDENCIES = {
    "X": ("u",), "M": ("x", "z", "theta", "q"), "s": (), "s_dot": ("x", "z", "theta", "u", "w"),
    "x_F": ("x", "z"), "z_F": ("x", "z"), "theta_F": (), "c_c": (), "theta_rel": ("theta",),
    "z1": ("u",), "path_complete": (),
}
_N_MEASURED = len(CONTROLLER_MEASURED)


class BaselineController(slaveglue.ControllerSlave):
    """Integral line-of-sight guidance with a pitch PID and a surge PI (fmu_baseline.law)."""

    author = "AUV bottom-following co-simulation developers"
    description = ("Baseline controller: integral line-of-sight guidance, pitch PID, surge PI "
                   "(the kind Fossen's MSS toolbox ships), with the adaptive controller's ports.")

    PARAMS = BaselineParams
    OUTPUTS = OUTPUTS
    OUTPUT_DESCRIPTIONS = OUTPUT_DESCRIPTIONS
    EXTRA_STATE_KEYS = ("_integrals",)

    def _make_controller(self, params):
        return DiscreteBaseline(params)

    def _evaluate_law(self, meas):
        return self._ctrl.evaluate(meas[:_N_MEASURED])      # the measured state only

    def _publish_outputs(self, out):
        self.X, self.M = out.X, out.M
        self.s, self.s_dot, self.x_F, self.z_F = self._ctrl.s, out.s_dot, out.x_F, out.z_F
        self.theta_F, self.c_c, self.theta_rel = out.theta_F, out.c_c, out.phi
        self.z1, self.path_complete = out.z1, out.path_complete

    def _snapshot(self):
        return self._ctrl.s, list(self._ctrl.integrals)

    def _rollback(self, snap):
        self._ctrl.s, self._ctrl.integrals = snap

    def _extra_state(self):
        return {"_integrals": list(self._ctrl.integrals)}

    def _restore_internal(self, extra):
        self._ctrl.s = self.s
        if extra.get("_integrals") is not None:
            self._ctrl.integrals = [float(v) for v in extra["_integrals"]]
