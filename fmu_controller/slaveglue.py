"""FMI glue shared by the controller slaves (pythonfmu): ports, step semantics, checks, saved state.

Both controller FMUs (the adaptive ``BottomFollowingController`` and the
``BaselineController``) have the same input ports, read from the plant outputs
of the same names, and the same communication-step semantics
(docs/EQUATIONS.md section 7):

* the outputs are a direct-feedthrough function of the inputs and the internal
  state, recomputed lazily when an input has been set and an output is read,
  and at the end of every ``do_step``;
* ``do_step`` advances the internal state by one explicit Euler step with the
  rates of the evaluation that produced the latest outputs, then evaluates the
  law once at the new state with the inputs present;
* every input is checked (finite, within :data:`INPUT_LIMITS`) before a step
  and before a lazy evaluation; a refused step leaves the state as it was;
* the parameters are checked against the bounds of their dataclass fields
  when initialization ends;
* the saved FMU state holds the registered variables plus the evaluation's
  inputs, the dirty flag and whatever internal state a subclass names in
  :meth:`ControllerSlave._extra_state`.

:class:`ControllerSlave` implements all of that once; a concrete slave names
its parameter dataclass and outputs and implements the few hooks marked
abstract.  The class is abstract, so pythonfmu never takes it for the model:
a slave script imports this *module* (``from fmu_controller import
slaveglue``) and defines exactly one concrete subclass, so that the script's
namespace holds one Fmi2Slave class only.

Imports pythonfmu, the standard library and the pure modules; no numpy.  The
build bundles it with each controller FMU under that FMU's package name.
"""
import math
from abc import abstractmethod

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Real, String
from pythonfmu.enums import Fmi2Status

from fmu_controller.params import CONTROLLER_INPUTS
from fmu_controller.paths import ProfileError
from fmu_plant import spec

__all__ = ["ControllerSlave", "INPUT_LIMITS", "INPUT_DESCRIPTIONS", "INPUT_UNITS", "input_problem"]

#: Largest |input| accepted per port (m, m, rad, m/s, m/s, rad/s, N, N.m); beyond it do_step
#: refuses the step (docs/EQUATIONS.md section 7, docs/RELIABILITY.md).  The speeds and the
#: rate are far beyond what a 160 kg AUV reaches; x, z and theta only keep the arithmetic sane.
INPUT_LIMITS = {"x": 1.0e6, "z": 1.0e5, "theta": 1.0e3, "u": 50.0, "w": 50.0, "q": 100.0,
                "X_applied": 1.0e6, "M_applied": 1.0e7}

INPUT_DESCRIPTIONS = {
    "x": "Measured horizontal position (read from the plant output x).",
    "z": "Measured depth, positive down (read from the plant output z).",
    "theta": "Measured pitch angle, positive nose-down (read from the plant output theta).",
    "u": "Measured surge speed relative to the water (read from the plant output u).",
    "w": "Measured heave speed relative to the water (read from the plant output w).",
    "q": "Measured pitch rate, positive nose-down (read from the plant output q).",
    "X_applied": "Surge force the plant actually applied (read from the plant output X_applied).",
    "M_applied": "Pitch moment the plant actually applied (read from the plant output M_applied).",
}
INPUT_UNITS = {"x": "m", "z": "m", "theta": "rad", "u": "m/s", "w": "m/s", "q": "rad/s", "X_applied": "N",
               "M_applied": "N.m"}

_MAKERS = {"real": Real, "string": String, "boolean": Boolean}


input_problem = spec.input_problem   # one definition for every FMU (fmu_plant/spec.py)


def _non_finite(out):
    """Names of the fields of the law's output that are not finite: floats first, then rate vectors."""
    fields = getattr(out, "_fields", ())
    bad = [n for n, v in zip(fields, out) if isinstance(v, float) and not math.isfinite(v)]
    bad += [n for n, v in zip(fields, out)
            if isinstance(v, (tuple, list)) and not all(math.isfinite(r) for r in v)]
    return bad


class ControllerSlave(Fmi2Slave):
    """A controller law as an FMI 2.0 co-simulation slave (abstract; see the module docstring).

    A subclass sets :attr:`PARAMS` (the parameter dataclass), :attr:`OUTPUTS`
    (output names in registration order) and :attr:`OUTPUT_DESCRIPTIONS`, and
    implements :meth:`_make_controller`, :meth:`_publish_outputs`,
    :meth:`_snapshot`, :meth:`_rollback`, :meth:`_extra_state` and
    :meth:`_restore_internal`.  The controller object it makes has
    ``evaluate(meas)``, ``advance(h)``, ``cp`` (its parameters) and ``last``
    (the latest evaluation, whose rates ``advance`` uses).
    """

    #: Parameter dataclass (fields with bounds, see fmu_plant.spec); one FMU parameter per field.
    PARAMS = None
    #: Output names in the order they are registered (their value references follow it).
    OUTPUTS = ()
    #: Description of every output.
    OUTPUT_DESCRIPTIONS = {}
    #: Keys the subclass adds to the saved FMU state (see _extra_state).
    EXTRA_STATE_KEYS = ()

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._ctrl = None
        self._dirty = True
        self._meas_eval = None
        for name, default, meta in spec.describe(self.PARAMS):
            setattr(self, name, default)
            self.register_variable(_MAKERS[meta["kind"]](name, causality=Fmi2Causality.parameter,
                                                         variability=Fmi2Variability.fixed,
                                                         description=meta["desc"]))
        self._input_vrs = set()
        for name in CONTROLLER_INPUTS:
            setattr(self, name, 0.0)
            self.register_variable(Real(name, causality=Fmi2Causality.input,
                                        variability=Fmi2Variability.continuous,
                                        description=INPUT_DESCRIPTIONS[name]))
            self._input_vrs.add(len(self.vars) - 1)
        for name in self.OUTPUTS:
            setattr(self, name, 0.0)
            self.register_variable(Real(name, causality=Fmi2Causality.output,
                                        variability=Fmi2Variability.continuous,
                                        description=self.OUTPUT_DESCRIPTIONS[name]))

    # -- hooks of a concrete controller ---------------------------------------
    @abstractmethod
    def _make_controller(self, params):
        """The controller object for checked parameters ``params`` (may raise ProfileError, ValueError)."""

    @abstractmethod
    def _publish_outputs(self, out):
        """Copy one evaluation ``out`` (and the controller's state) to the output variables."""

    @abstractmethod
    def _snapshot(self):
        """The controller's internal state before a step (restored by _rollback on a refusal)."""

    @abstractmethod
    def _rollback(self, snap):
        """Put back the internal state saved by _snapshot."""

    @abstractmethod
    def _extra_state(self):
        """Internal state not held in registered variables, as a JSON-able dict (keys EXTRA_STATE_KEYS)."""

    @abstractmethod
    def _restore_internal(self, extra):
        """Set the controller's internal state from the restored variables and the ``extra`` dict."""

    # -- initialization -------------------------------------------------------
    def _params(self):
        values = {}
        for name, _, meta in spec.describe(self.PARAMS):
            v = getattr(self, name)
            values[name] = bool(v) if meta["kind"] == "boolean" else v
        return spec.check(self.PARAMS(**values), owner=self.instance_name)

    def exit_initialization_mode(self):
        try:
            self._ctrl = self._make_controller(self._params())
        except (spec.ParameterError, ProfileError, ValueError) as exc:
            self.log(f"{self.instance_name}: {exc}", Fmi2Status.error)
            raise
        problem = self._inputs_ok(None)
        if problem is None:
            out, meas, problem = self._law()
            if problem is not None:
                problem = f"{self.instance_name}: {problem} at the initial inputs {meas!r}"
        if problem is not None:
            self._ctrl = None
            self.log(problem + "; initialization refused", Fmi2Status.error)
            raise ValueError(problem)
        self._publish(out, meas)

    # -- direct feedthrough ---------------------------------------------------
    def set_real(self, vrs, values):
        super().set_real(vrs, values)
        if not self._dirty and not self._input_vrs.isdisjoint(vrs):
            self._dirty = True

    def get_real(self, vrs):
        # Inputs that do_step would refuse, or a law that is undefined at them, leave the
        # outputs of the last valid evaluation in place (and the rates the next step uses).
        if self._dirty and self._ctrl is not None and self._inputs_ok(None) is None:
            out, meas, problem = self._law()
            if problem is None:
                self._publish(out, meas)
            else:
                self.log(f"{self.instance_name}: {problem} at the inputs {meas!r}; outputs kept from the "
                         "last valid evaluation", Fmi2Status.warning)
        return super().get_real(vrs)

    def _inputs_ok(self, t):
        """None when every input is finite and within INPUT_LIMITS, else the message naming it."""
        for name in CONTROLLER_INPUTS:
            problem = input_problem(name, getattr(self, name), INPUT_LIMITS[name])
            if problem is not None:
                return (f"{self.instance_name}: {problem}"
                        + (f" at t = {t!r} s" if t is not None else " at initialization"))
        return None

    def _inputs(self):
        return tuple(getattr(self, name) for name in CONTROLLER_INPUTS)

    def _set_inputs(self, values):
        for name, v in zip(CONTROLLER_INPUTS, values):
            setattr(self, name, v)

    def _evaluate_law(self, meas):
        """One evaluation of the controller at the inputs ``meas`` (CONTROLLER_INPUTS order)."""
        return self._ctrl.evaluate(meas)

    def _law(self):
        """Evaluate the law at the present inputs without publishing it.

        Returns ``(out, meas, problem)``; ``problem`` is None, or says why the
        evaluation cannot be used (an exception in the law, or a non-finite
        command, diagnostic or rate).  On a problem the controller's last good
        evaluation (whose rates the next ``advance`` uses) is kept.
        """
        meas = self._inputs()
        ctrl = self._ctrl
        prev = ctrl.last
        try:
            out = self._evaluate_law(meas)
        except (ArithmeticError, ValueError) as exc:
            ctrl.last = prev
            return None, meas, f"the law is undefined ({type(exc).__name__}: {exc})"
        bad = _non_finite(out)
        if bad:
            ctrl.last = prev
            return out, meas, (f"the law gives non-finite {', '.join(bad)} "
                               f"(X = {out.X!r}, M = {out.M!r})")
        return out, meas, None

    def _publish(self, out, meas):
        """Copy one evaluation of the law to the output variables."""
        self._meas_eval = meas
        self._publish_outputs(out)
        self._dirty = False

    def _evaluate(self):
        """Evaluate the law at the present inputs and publish it (no checks)."""
        meas = self._inputs()
        self._publish(self._evaluate_law(meas), meas)

    # -- stepping -------------------------------------------------------------
    def do_step(self, current_time, step_size):
        # Every refusal returns False (fmi2Discard) with a message naming the port or
        # the step, the value and the time; the internal state, the rates and the
        # outputs stay those of before the step.
        if not (step_size > 0.0 and math.isfinite(step_size)):
            self.log(f"{self.instance_name}: communication step {step_size!r} at t = {current_time!r} s "
                     "must be finite and > 0; step refused, state kept", Fmi2Status.error)
            return False
        problem = self._inputs_ok(current_time)
        if problem is not None:
            self.log(problem + "; step refused, state kept", Fmi2Status.discard)
            return False
        ctrl = self._ctrl
        saved = (self._snapshot(), ctrl.last)
        ctrl.advance(step_size)
        out, meas, problem = self._law()
        if problem is not None:
            self._rollback(saved[0])
            ctrl.last = saved[1]
            self.log(f"{self.instance_name}: {problem} after the step from t = {current_time!r} s "
                     f"(h = {step_size!r} s, inputs {meas!r}); step refused, state kept", Fmi2Status.discard)
            return False
        self._publish(out, meas)
        return True

    # -- saved state (canGetAndSetFMUstate, canSerializeFMUstate) -------------
    def _get_fmu_state(self):
        state = super()._get_fmu_state()
        state.update(self._extra_state() if self._ctrl is not None else dict.fromkeys(self.EXTRA_STATE_KEYS))
        state["_meas_eval"] = list(self._meas_eval) if self._meas_eval is not None else None
        state["_dirty"] = self._dirty
        return state

    def _set_fmu_state(self, state):
        state = dict(state)
        extra = {k: state.pop(k, None) for k in self.EXTRA_STATE_KEYS}
        super()._set_fmu_state(state)
        if self._meas_eval is not None:
            params = self._params()                       # the restored parameters
            if self._ctrl is None or self._ctrl.cp != params:
                self._ctrl = self._make_controller(params)   # a state from an instance with other parameters
        if self._ctrl is None:
            return
        self._restore_internal(extra)
        meas = self._meas_eval
        if meas is not None:
            dirty, cur = self._dirty, self._inputs()
            self._set_inputs(meas)
            self._evaluate()                              # recompute the rates of the saved evaluation
            self._set_inputs(cur)
            self._dirty = dirty
