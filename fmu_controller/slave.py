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
at the new state with the inputs present.
"""
import math

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Real, String
from pythonfmu.enums import Fmi2Status

from fmu_controller.discrete import DiscreteController
from fmu_controller.params import (CONTROLLER_INPUTS, CONTROLLER_OUTPUTS, DIAGNOSTICS, ESTIMATE_OUTPUTS,
                                   THETA_NAMES, ControllerParams)
from fmu_controller.paths import ProfileError
from fmu_plant import spec

#: Largest |input| accepted per port (m, m, rad, m/s, m/s, rad/s); beyond it do_step refuses the step.
INPUT_LIMITS = {"x": 1.0e6, "z": 1.0e5, "theta": 1.0e3, "u": 50.0, "w": 50.0, "q": 100.0}

INPUT_DESCRIPTIONS = {
    "x": "Measured horizontal position (read from the plant output x).",
    "z": "Measured depth, positive down (read from the plant output z).",
    "theta": "Measured pitch angle, positive nose-down (read from the plant output theta).",
    "u": "Measured surge speed relative to the water (read from the plant output u).",
    "w": "Measured heave speed relative to the water (read from the plant output w).",
    "q": "Measured pitch rate, positive nose-down (read from the plant output q).",
}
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
    "X": CONTROLLER_INPUTS, "M": CONTROLLER_INPUTS, "s": (), "s_dot": ("x", "z", "theta", "w"),
    "x_F": ("x", "z"), "z_F": ("x", "z"), "theta_F": (), "c_c": (), "delta": ("x", "z"),
    "chi": ("theta", "w"), "theta_err": ("x", "z", "theta", "w"), "theta_rel": ("theta",),
    "q_d": ("x", "z", "theta", "w"), "q_d_dot": CONTROLLER_INPUTS, "sigma": ("theta", "w"),
    "z1": ("u",), "z2": ("x", "z", "theta", "w", "q"), "V": CONTROLLER_INPUTS, "path_complete": (),
}
for _n in ESTIMATE_OUTPUTS:
    OUTPUT_DESCRIPTIONS[_n] = f"Adapted estimate of {_n[:-4]} (eq 15)."
    OUTPUT_DEPENDENCIES[_n] = ()


class BottomFollowingController(Fmi2Slave):
    """Adaptive bottom-following law of Yang, made consistent (docs/EQUATIONS.md sections 4-6)."""

    author = "AUV bottom-following co-simulation developers"
    description = ("Nonlinear adaptive bottom-following controller (Yang, eqs 8-15, made consistent: "
                   "docs/EQUATIONS.md).")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._ctrl = None
        self._dirty = True
        self._meas_eval = None
        makers = {"real": Real, "string": String, "boolean": Boolean}
        for name, default, meta in spec.describe(ControllerParams):
            setattr(self, name, default)
            self.register_variable(makers[meta["kind"]](name, causality=Fmi2Causality.parameter,
                                                        variability=Fmi2Variability.fixed,
                                                        description=meta["desc"]))
        self._input_vrs = set()
        for name in CONTROLLER_INPUTS:
            setattr(self, name, 0.0)
            self.register_variable(Real(name, causality=Fmi2Causality.input,
                                        variability=Fmi2Variability.continuous,
                                        description=INPUT_DESCRIPTIONS[name]))
            self._input_vrs.add(len(self.vars) - 1)
        for name in CONTROLLER_OUTPUTS + DIAGNOSTICS + ESTIMATE_OUTPUTS:
            setattr(self, name, 0.0)
            self.register_variable(Real(name, causality=Fmi2Causality.output,
                                        variability=Fmi2Variability.continuous,
                                        description=OUTPUT_DESCRIPTIONS[name]))

    # -- initialization -------------------------------------------------------
    def _params(self):
        values = {name: getattr(self, name) for name, _, _ in spec.describe(ControllerParams)}
        values["adapt"] = bool(values["adapt"])
        return spec.check(ControllerParams(**values), owner=self.instance_name)

    def exit_initialization_mode(self):
        try:
            cp = self._params()
            self._ctrl = DiscreteController(cp)
        except (spec.ParameterError, ProfileError, ValueError) as exc:
            self.log(f"{self.instance_name}: {exc}", Fmi2Status.error)
            raise
        self._evaluate()

    # -- direct feedthrough ---------------------------------------------------
    def set_real(self, vrs, values):
        super().set_real(vrs, values)
        if not self._dirty and not self._input_vrs.isdisjoint(vrs):
            self._dirty = True

    def get_real(self, vrs):
        if self._dirty and self._ctrl is not None and self._inputs_ok(None) is None:
            self._evaluate()
        return super().get_real(vrs)

    def _inputs_ok(self, t):
        for name in CONTROLLER_INPUTS:
            v = getattr(self, name)
            if not (isinstance(v, float) and math.isfinite(v)) or abs(v) > INPUT_LIMITS[name]:
                return (f"{self.instance_name}: input {name} = {v!r}"
                        + (f" at t = {t!r} s" if t is not None else "")
                        + f" is not finite or exceeds |{name}| <= {INPUT_LIMITS[name]:g}")
        return None

    def _evaluate(self):
        meas = (self.x, self.z, self.theta, self.u, self.w, self.q)
        ctrl = self._ctrl
        out = ctrl.evaluate(meas)
        self._meas_eval = meas
        self.X, self.M = out.X, out.M
        self.s, self.s_dot, self.x_F, self.z_F = ctrl.s, out.s_dot, out.x_F, out.z_F
        self.theta_F, self.c_c, self.delta, self.chi = out.theta_F, out.c_c, out.delta, out.chi
        self.theta_err, self.theta_rel, self.q_d, self.q_d_dot = out.e, out.phi, out.q_d, out.q_d_dot
        self.sigma, self.z1, self.z2, self.V = out.sigma, out.z1, out.z2, out.V
        self.path_complete = out.path_complete
        for name, v in zip(ESTIMATE_OUTPUTS, ctrl.theta_hat):
            setattr(self, name, v)
        self._dirty = False

    # -- stepping -------------------------------------------------------------
    def do_step(self, current_time, step_size):
        if not (step_size > 0.0 and math.isfinite(step_size)):
            self.log(f"{self.instance_name}: communication step {step_size!r} at t = {current_time!r} s "
                     "must be finite and > 0", Fmi2Status.error)
            return False
        problem = self._inputs_ok(current_time)
        if problem is not None:
            self.log(problem + "; step refused, state kept", Fmi2Status.discard)
            return False
        ctrl = self._ctrl
        saved = (ctrl.s, list(ctrl.theta_hat), ctrl.last, self._meas_eval)
        ctrl.advance(step_size)
        try:
            self._evaluate()
        except (ValueError, ZeroDivisionError, OverflowError) as exc:
            ctrl.s, ctrl.theta_hat, ctrl.last, self._meas_eval = saved
            self.log(f"{self.instance_name}: law undefined after the step from t = {current_time!r} s "
                     f"({exc}); step refused, state kept", Fmi2Status.discard)
            return False
        if not (math.isfinite(self.X) and math.isfinite(self.M)):
            ctrl.s, ctrl.theta_hat, ctrl.last, self._meas_eval = saved
            self.log(f"{self.instance_name}: commands not finite after the step from t = {current_time!r} s "
                     f"(X = {self.X!r}, M = {self.M!r}); step refused, state kept", Fmi2Status.discard)
            return False
        return True

    # -- saved state (canGetAndSetFMUstate, canSerializeFMUstate) -------------
    def _get_fmu_state(self):
        state = super()._get_fmu_state()
        state["_meas_eval"] = list(self._meas_eval) if self._meas_eval is not None else None
        state["_dirty"] = self._dirty
        return state

    def _set_fmu_state(self, state):
        super()._set_fmu_state(state)
        if self._ctrl is None:
            return
        self._ctrl.s = self.s
        self._ctrl.theta_hat = [getattr(self, n) for n in ESTIMATE_OUTPUTS]
        meas = self._meas_eval
        if meas is not None:
            dirty, cur = self._dirty, (self.x, self.z, self.theta, self.u, self.w, self.q)
            self.x, self.z, self.theta, self.u, self.w, self.q = meas
            self._evaluate()                           # recompute the rates of the saved evaluation
            self.x, self.z, self.theta, self.u, self.w, self.q = cur
            self._dirty = dirty
