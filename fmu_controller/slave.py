"""FMI 2.0 co-simulation slave of the adaptive bottom-following controller (pythonfmu).

Built into ``dist/BottomFollowingController.fmu`` by ``build.py``, which
bundles the pure modules of :mod:`fmu_controller` and :mod:`fmu_plant` under
package names unique to the build and rewrites the imports below to them.

Semantics of a communication step (docs/EQUATIONS.md section 7): the outputs
are a direct-feedthrough function of the inputs and the internal state; they
are recomputed lazily when an input has been set and an output is read, and
at the end of every ``do_step``.  ``do_step`` first advances the internal
state (s and the 13 estimates) by one explicit Euler step with the rates of
the evaluation that produced the latest outputs, then evaluates the law once
at the new state with the inputs present.  That glue (ports, lazy
feedthrough, input and parameter checks, refusals, saved state) is
:class:`fmu_controller.slaveglue.ControllerSlave`, shared with the baseline
controller; this script defines the one concrete slave class of this FMU.
"""
import copy

from fmu_controller import slaveglue
from fmu_controller.current_observer import CurrentObserver
from fmu_controller.discrete import DiscreteController
from fmu_controller.params import (CONTROLLER_MEASURED, CONTROLLER_OUTPUTS, DIAGNOSTICS, ESTIMATE_OUTPUTS,
                                   ControllerParams)
from fmu_controller.slaveglue import INPUT_DESCRIPTIONS, INPUT_LIMITS, input_problem  # noqa: F401 (re-exported)

#: The measured state among the inputs (the law's direct feedthrough); the applied
#: force and torque only gate the adaptation rates (docs/EQUATIONS.md 13.1).
_MEASURED = CONTROLLER_MEASURED

OUTPUT_DESCRIPTIONS = {
    "X": "Commanded surge force (eq 11/14 corrected; read by the plant input X).",
    "M": "Commanded pitch moment, positive nose-down (eq 11/14 corrected; read by the plant input M).",
    "s": "Arc length of the virtual target along the path (eq 9).",
    "s_dot": "Speed of the virtual target along the path (eq 9 corrected, E5).",
    "x_F": "Along-path position error in the Serret-Frenet frame (eq 6).",
    "z_F": "Cross-path position error, positive below the path (eq 6).",
    "theta_F": "Path angle of the Serret-Frenet frame, positive where the path rises (eq 4).",
    "c_c": "Path curvature at the virtual target (eq 4).",
    "delta": "Approach angle atan(-k0 z_F/(z_F^2+eps)) (eq 8 corrected, E4).",
    "chi": "Course of the nominal ground velocity relative to the path (E6).",
    "theta_err": "Angle error chi - delta wrapped to (-pi, pi] (E6, E7).",
    "theta_rel": "Pitch relative to the path, theta + theta_F (eq 7).",
    "q_d": "Desired pitch rate (eq 12 corrected, E8).",
    "q_d_dot": "Exact time derivative of the desired pitch rate (E9).",
    "sigma": "Gain of q in the derivative of chi (E8).",
    "z1": "Surge error u - u_d.",
    "z2": "Pitch-rate error q - q_d.",
    "V": "Lyapunov value V1 + m_u_hat z1^2/2 + m_q_hat z2^2/2 with the estimates.",
    "path_complete": "1 once the virtual target has passed the end of the path, else 0.",
}
OUTPUT_UNITS = {"X": "N", "M": "N.m", "s": "m", "s_dot": "m/s", "x_F": "m", "z_F": "m", "theta_F": "rad",
                "c_c": "1/m", "delta": "rad", "chi": "rad", "theta_err": "rad", "theta_rel": "rad",
                "q_d": "rad/s", "q_d_dot": "rad/s2", "sigma": "1", "z1": "m/s", "z2": "rad/s", "V": "1",
                "path_complete": "1"}
#: Inputs each output depends on directly (FMI output dependencies); checked by a test.
OUTPUT_DEPENDENCIES = {
    "X": _MEASURED, "M": _MEASURED, "s": (), "s_dot": ("x", "z", "theta", "w"),
    "x_F": ("x", "z"), "z_F": ("x", "z"), "theta_F": (), "c_c": (), "delta": ("x", "z"),
    "chi": ("theta", "w"), "theta_err": ("x", "z", "theta", "w"), "theta_rel": ("theta",),
    "q_d": ("x", "z", "theta", "w"), "q_d_dot": _MEASURED, "sigma": ("theta", "w"),
    "z1": ("u",), "z2": ("x", "z", "theta", "w", "q"), "V": _MEASURED, "path_complete": (),
}
for _n in ESTIMATE_OUTPUTS:
    OUTPUT_DESCRIPTIONS[_n] = f"Adapted estimate of {_n[:-4]} (eq 15)."
    OUTPUT_DEPENDENCIES[_n] = ()


class BottomFollowingController(slaveglue.ControllerSlave):
    """Adaptive bottom-following law of Yang, made consistent (docs/EQUATIONS.md sections 4-6)."""

    author = "AUV bottom-following co-simulation developers"
    description = ("Nonlinear adaptive bottom-following controller (Yang, eqs 8-15, made consistent: "
                   "docs/EQUATIONS.md).")

    PARAMS = ControllerParams
    OUTPUTS = CONTROLLER_OUTPUTS + DIAGNOSTICS + ESTIMATE_OUTPUTS
    OUTPUT_DESCRIPTIONS = OUTPUT_DESCRIPTIONS
    EXTRA_STATE_KEYS = ("_observer",)

    def _make_controller(self, params):
        return DiscreteController(params)

    def _publish_outputs(self, out):
        ctrl = self._ctrl
        self.X, self.M = out.X, out.M
        self.s, self.s_dot, self.x_F, self.z_F = ctrl.s, out.s_dot, out.x_F, out.z_F
        self.theta_F, self.c_c, self.delta, self.chi = out.theta_F, out.c_c, out.delta, out.chi
        self.theta_err, self.theta_rel, self.q_d, self.q_d_dot = out.e, out.phi, out.q_d, out.q_d_dot
        self.sigma, self.z1, self.z2, self.V = out.sigma, out.z1, out.z2, out.V
        self.path_complete = out.path_complete
        for name, v in zip(ESTIMATE_OUTPUTS, ctrl.theta_hat):
            setattr(self, name, v)

    def _snapshot(self):
        ctrl = self._ctrl
        obs = ctrl.observer
        return ctrl.s, list(ctrl.theta_hat), None if obs is None else copy.deepcopy(obs)

    def _rollback(self, snap):
        ctrl = self._ctrl
        ctrl.s, ctrl.theta_hat, obs = snap
        if obs is not None:                    # the current observer's Euler step undone too
            ctrl.observer = obs

    def _extra_state(self):
        obs = self._ctrl.observer
        return {"_observer": obs.state() if obs is not None else None}

    def _restore_internal(self, extra):
        ctrl = self._ctrl
        ctrl.s = self.s
        ctrl.theta_hat = [getattr(self, n) for n in ESTIMATE_OUTPUTS]
        observer = extra.get("_observer")
        if observer is not None and self._meas_eval is not None:   # the current observer's saved state
            cp = ctrl.cp
            ctrl.observer = CurrentObserver(cp.L1, cp.L2, *observer["p_hat"], observer["c_hat"])
