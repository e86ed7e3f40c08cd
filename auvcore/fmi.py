"""FMI glue shared by every slave (pythonfmu): ports, step checks, refusals, saved state.

Each FMU's slave script defines one concrete subclass of a class here; the
class names its parameter dataclass (:attr:`PortSlave.PARAMS`) and its port
table (:attr:`PortSlave.PORTS`, :mod:`auvcore.ports`), from which the FMU
variables are registered: one parameter per dataclass field (fixed), one
input or output per port, each with its description.  The generic part:

* the parameters are checked against the bounds of their dataclass fields when
  initialization ends (:class:`auvcore.spec.ParameterError` names the
  parameter, the value and the bound, in the FMU log at error level);
* ``do_step`` refuses (returns False, ``fmi2Discard``) a step that is not
  finite and > 0, and an input that is not finite or beyond its port's
  ``limit``, with a message naming the port, the value and the time, before
  any state is touched; a subclass's step that fails is refused the same way
  and leaves the state as it was.

:class:`ControllerSlave` adds the controllers' semantics (docs/EQUATIONS.md
section 7): outputs a direct-feedthrough function of the inputs and the
internal state, recomputed lazily when an input has been set and an output is
read, and at the end of every ``do_step``, which first advances the internal
state over the step with the rates of the evaluation that produced the latest
outputs.

The classes are abstract, so pythonfmu never takes them for the model: a slave
script imports this *module* (``from auvcore import fmi``) and defines exactly
one concrete subclass, so that the script's namespace holds one Fmi2Slave class.

Imports pythonfmu (which every FMU bundles), the standard library and the
core; no numpy.  The build bundles it with each FMU under that FMU's names.
"""
import logging
import math
import operator
import os
from abc import abstractmethod

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Status

from auvcore import ports as _ports
from auvcore import spec
from auvcore.paths import ProfileError

__all__ = ["PortSlave", "PlantSlave", "ControllerSlave", "InitializationRefused", "FILE_PARAMETERS", "LOGGER_NAME"]

#: Parameters that may name a file (a profile or grid ``bottom``, a profile ``path``, a ``waypoints`` file): a relative
#: name is looked up in the FMU's resources folder first, then in the host's working directory
#: (docs/RELIABILITY.md "Files named by a scenario").
FILE_PARAMETERS = ("bottom", "path", "waypoints")
#: The Python logger a refused initialization is also reported to, at error level: a host that does not turn the
#: FMU's logging on (fmpy's default, loggingOn = False) gets nothing through the FMI logger from pythonfmu 0.7.0,
#: while a Python host (fmpy) shares its interpreter, so logging's default handler prints it on stderr.
LOGGER_NAME = "auvbf.fmu"

_MAKERS = {"real": Real, "string": String, "boolean": Boolean}
#: The variable class of each port type (auvcore.ports.TYPES; FMI 3.0: Float64, Int32, Boolean through auvcore.fmi3).
_PORT_MAKERS = {_ports.REAL: Real, _ports.INTEGER: Integer, _ports.BOOLEAN: Boolean}

def _picker(items):
    """A function returning the items ``items`` (indices or attribute names) of its argument as a tuple."""
    items = tuple(items)
    if not items:
        return lambda obj: ()
    names = isinstance(items[0], str)
    get = operator.attrgetter(*items) if names else operator.itemgetter(*items)
    if len(items) == 1:
        return lambda obj: (get(obj),)
    return get


#: Per (type, length) of a law's output: the pickers of the fields that were not tuples or lists when it was first
#: seen (the numbers) and of those that were (the rate vectors), for :func:`_all_finite`.
_OUTPUT_PLANS = {}


def _all_finite(out):
    """True when every number field and every element of every tuple/list field of ``out`` is finite (fast path).

    A sum of numbers is finite only if every term is (an inf or a nan propagates); a sum that overflows (or
    cancels an inf against an inf: nan) gives a False here, and the caller then names the fields with
    :func:`_non_finite`, which is exact.  The plan is kept
    per type and length of ``out`` (a law's output namedtuple), its fields split by what they were the first
    time: a field that is later of another kind makes a sum raise (a tuple in ``sum``, a number as a rate vector, a
    string or a dual number anywhere: TypeError), which also gives False.  An int or bool field is summed as a
    number (finite; an int too large for a float overflows: False).
    """
    key = (type(out), len(out))
    plan = _OUTPUT_PLANS.get(key)
    if plan is None:
        if len(_OUTPUT_PLANS) > 64:
            return False
        seq = [isinstance(v, (tuple, list)) for v in out]
        plan = _OUTPUT_PLANS[key] = (_picker(i for i, q in enumerate(seq) if not q),
                                     _picker(i for i, q in enumerate(seq) if q))
    try:
        return math.isfinite(sum(plan[0](out), 0.0) + sum(map(sum, plan[1](out)), 0.0))
    except (TypeError, ValueError, OverflowError):
        return False


def _all_finite_values(values):
    """``all(math.isfinite(v) for v in values)``, first as one sum (finite only if every term is; an overflow
    or a value that is not a number goes to the exact test, which then gives the answer or the error)."""
    try:
        if math.isfinite(sum(values, 0.0)):
            return True
    except TypeError:
        pass
    return all(math.isfinite(v) for v in values)


def _non_finite(out):
    """Names of the fields of a law's output that are not finite: floats first, then rate vectors."""
    if _all_finite(out):
        return []
    fields = getattr(out, "_fields", ())
    bad = [n for n, v in zip(fields, out) if isinstance(v, float) and not math.isfinite(v)]
    bad += [n for n, v in zip(fields, out)
            if isinstance(v, (tuple, list)) and not all(math.isfinite(r) for r in v)]
    return bad


class InitializationRefused(ValueError):
    """Initialization cannot complete; the message (already in the FMU log) says why."""


class PortSlave(Fmi2Slave):
    """A model as an FMI 2.0 co-simulation slave, its variables generated from PARAMS and PORTS (abstract).

    A subclass sets :attr:`PARAMS` and :attr:`PORTS` and implements
    :meth:`_initialize` (build the model from checked parameters, return the
    initial outputs) and :meth:`_step` (advance over a step, return the
    outputs, or a string saying why the step is refused).
    """

    #: Parameter dataclass (fields with bounds, see auvcore.spec); one FMU parameter per field.
    PARAMS = None
    #: Port table (auvcore.ports): one FMU input or output per entry, in registration order.
    PORTS = ()

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._input_names = _ports.names(self.PORTS, "input")
        self._output_names = _ports.names(self.PORTS, "output")
        self._limits = tuple(p.limit for p in _ports.inputs(self.PORTS))
        for name, default, meta in spec.describe(self.PARAMS):
            setattr(self, name, default)
            self.register_variable(_MAKERS[meta["kind"]](name, causality=Fmi2Causality.parameter,
                                                         variability=Fmi2Variability.fixed,
                                                         description=meta["desc"]))
        self._input_vrs = set()
        self._port_vrs = {t: {} for t in _ports.TYPES}        # {type: {value reference: port name}}
        for p in self.PORTS:
            # Every port's value is a float inside the slave (0.0/1.0 for a Boolean, a whole number for an
            # Integer): the equations see what they always saw; get/set_integer and get/set_boolean convert at
            # the interface (EQUATIONS 7.1).  Only a Real may be continuous (FMI 2.0 and 3.0): the others are
            # discrete.  One value-reference numbering over every type, in registration order.
            setattr(self, p.name, 0.0)
            causality = Fmi2Causality.input if p.causality == "input" else Fmi2Causality.output
            variability = Fmi2Variability.continuous if p.type == _ports.REAL else Fmi2Variability.discrete
            self.register_variable(_PORT_MAKERS[p.type](p.name, causality=causality, variability=variability,
                                                        description=p.description))
            vr = len(self.vars) - 1
            self._port_vrs[p.type][vr] = p.name
            if p.causality == "input":
                self._input_vrs.add(vr)
        self._fast_tables()

    # -- the fast paths of the glue (the same values, checks and messages as pythonfmu's and the slow paths) ----
    #: Most distinct value-reference lists whose get/set plans one instance keeps (each a tuple key).
    PLAN_CACHE = 64

    def _plain_attribute(self, name):
        """True when ``name`` is stored as a plain instance attribute (no property or other descriptor on the
        class, no ``__setattr__`` of its own, no dotted name): the fast paths may then read and write
        ``self.__dict__`` in one operation, exactly as pythonfmu's getter and setter (getattr/setattr) would."""
        cls = type(self)
        return ("." not in name and name in self.__dict__ and cls.__setattr__ is object.__setattr__
                and not hasattr(type(getattr(cls, name, None)), "__set__"))

    def _fast_tables(self):
        """Precompute, once per instance, what the fast paths use.

        ``_real_names``: value reference -> attribute name of each Real variable registered here whose
        getter and setter are pythonfmu's defaults on a plain attribute (the ports, the real parameters);
        a value reference not in it (FMI 3.0's ``time``, a variable a subclass registers) takes pythonfmu's
        path.  ``_get_inputs``: the inputs as a tuple in one call.  ``_limits_fast``: the inputs' limits as
        floats when all are finite, for the one-pass check of :meth:`_inputs_problem`.  ``_publish_fast``:
        the outputs may be published with one ``__dict__.update``.
        """
        real = _MAKERS["real"]
        self._real_names = {vr: var.name for vr, var in self.vars.items()
                            if type(var) is real and var.name in self.__dict__ and self._plain_attribute(var.name)}
        # The Integer and Boolean ports (the typed fast paths serve ports only: a Boolean parameter takes
        # pythonfmu's path and keeps the value as given).
        self._typed_names = {t: {vr: n for vr, n in self._port_vrs[t].items() if self._plain_attribute(n)}
                             for t in (_ports.INTEGER, _ports.BOOLEAN)}
        mine = set(self._real_names.values()).union(*(d.values() for d in self._typed_names.values()))
        self._get_plans, self._set_plans = {}, {}
        self._last_get = self._last_set = PortSlave._last_get
        self._typed_get_plans = {t: {} for t in self._typed_names}
        self._typed_set_plans = {t: {} for t in self._typed_names}
        # the plans of the Integer and Boolean gets and sets, looked up by the fast paths directly
        self._int_gets, self._bool_gets = (self._typed_get_plans[t] for t in (_ports.INTEGER, _ports.BOOLEAN))
        self._int_sets, self._bool_sets = (self._typed_set_plans[t] for t in (_ports.INTEGER, _ports.BOOLEAN))
        self._get_inputs = _picker(self._input_names)
        limits = self._limits
        self._limits_fast = (tuple(float(x) for x in limits)
                             if all(isinstance(x, (int, float)) and math.isfinite(x) for x in limits) else None)
        self._publish_fast = all(n in mine for n in self._output_names)

    def _plan(self, key):
        """The attribute names of the value references ``key`` when every one is in ``_real_names``, else None."""
        names = self._real_names
        if not all(vr in names for vr in key):
            return None
        return tuple(names[vr] for vr in key)

    #: The value-reference tuple of the last get_real and set_real with a plan, and the plan (the FMUs' library
    #: passes the same tuple object at every call of a batch: no hashing then).
    _last_get = _last_set = (object(), None)      # (a key no caller has, no plan)

    def get_real(self, vrs):
        """pythonfmu's get_real (``float`` of each variable, in the order asked) as one attrgetter call per list
        of value references seen before; any other list takes pythonfmu's path (its errors and messages)."""
        last, get = self._last_get
        if vrs is last:
            return list(map(float, get(self)))
        key = tuple(vrs)
        get = self._get_plans.get(key)
        if get is not None and key is vrs:
            self._last_get = (vrs, get)
        if get is None:
            names = self._plan(key) if key else None
            if names is None:
                return super().get_real(vrs)
            get = _picker(names)
            if len(self._get_plans) < self.PLAN_CACHE:
                self._get_plans[key] = get
        return list(map(float, get(self)))

    def set_real(self, vrs, values):
        """pythonfmu's set_real (each value stored as given) as one ``__dict__.update`` per list of value
        references seen before, when as many values as references are given; else pythonfmu's path."""
        last, names = self._last_set
        if vrs is not last:
            key = tuple(vrs)
            names = self._set_plans.get(key)
            if names is None:
                names = self._plan(key) if key else None
                if names is None:
                    return super().set_real(vrs, values)
                if len(self._set_plans) < self.PLAN_CACHE:
                    self._set_plans[key] = names
            elif key is vrs:
                self._last_set = (vrs, names)
        if len(values) != len(names):
            return super().set_real(vrs, values)
        self.__dict__.update(zip(names, values))
        return None

    # -- Integer and Boolean ports (EQUATIONS 7.1): the value kept as a float, converted at the interface ------
    def _typed_get(self, kind, convert, vrs):
        """The ports ``vrs`` of type ``kind`` as ``convert`` (int, bool) of their float values, in one attrgetter
        call per list seen before; None when a value reference is not such a port (then pythonfmu's path)."""
        key = tuple(vrs)
        plans = self._typed_get_plans[kind]
        get = plans.get(key)
        if get is None:
            names = self._typed_names[kind]
            if not key or not all(vr in names for vr in key):
                return None
            get = _picker(names[vr] for vr in key)
            if len(plans) < self.PLAN_CACHE:
                plans[key] = get
        return list(map(convert, get(self)))

    def _typed_set(self, kind, vrs, values):
        """Store ``values`` as floats in the ports ``vrs`` of type ``kind`` (one ``__dict__.update``); False when a
        value reference is not such a port or the counts differ (then pythonfmu's path)."""
        key = tuple(vrs)
        plans = self._typed_set_plans[kind]
        names = plans.get(key)
        if names is None:
            table = self._typed_names[kind]
            if not key or not all(vr in table for vr in key):
                return False
            names = tuple(table[vr] for vr in key)
            if len(plans) < self.PLAN_CACHE:
                plans[key] = names
        if len(values) != len(names):
            return False
        self.__dict__.update(zip(names, map(float, values)))
        return True

    def get_integer(self, vrs):
        """pythonfmu's get_integer (``int`` of each variable) on the Integer ports' float values; any other
        list takes pythonfmu's path (its errors and messages)."""
        get = self._int_gets.get(tuple(vrs))         # a list seen before: one attrgetter call
        if get is not None:
            return list(map(int, get(self)))
        got = self._typed_get(_ports.INTEGER, int, vrs)
        return super().get_integer(vrs) if got is None else got

    def get_boolean(self, vrs):
        """pythonfmu's get_boolean (``bool`` of each variable: 1.0 is True) on the Boolean ports; else its path
        (the Boolean parameters)."""
        get = self._bool_gets.get(tuple(vrs))
        if get is not None:
            return list(map(bool, get(self)))
        got = self._typed_get(_ports.BOOLEAN, bool, vrs)
        return super().get_boolean(vrs) if got is None else got

    def set_integer(self, vrs, values):
        """Store Integer port values as floats (2 -> 2.0); anything else takes pythonfmu's path."""
        names = self._int_sets.get(tuple(vrs))
        if names is not None and len(values) == len(names):
            self.__dict__.update(zip(names, map(float, values)))
        elif not self._typed_set(_ports.INTEGER, vrs, values):
            return super().set_integer(vrs, values)
        return None

    def set_boolean(self, vrs, values):
        """Store Boolean port values as 1.0/0.0; anything else (a Boolean parameter) takes pythonfmu's path."""
        names = self._bool_sets.get(tuple(vrs))
        if names is not None and len(values) == len(names):
            self.__dict__.update(zip(names, map(float, values)))
        elif not self._typed_set(_ports.BOOLEAN, vrs, values):
            return super().set_boolean(vrs, values)
        return None

    # -- hooks ------------------------------------------------------------------
    @abstractmethod
    def _initialize(self, params):
        """Build the model from checked ``params``; return the initial outputs (may raise ValueError)."""

    @abstractmethod
    def _step(self, current_time, step_size, inputs):
        """Advance over one step with ``inputs`` (checked); return the outputs or a refusal message.

        On a refusal the model's state must be as it was before the call.
        """

    def _step_size_problem(self, current_time, step_size):
        """Why ``step_size`` cannot be taken (None when it can); subclasses add their own limits."""
        if not (step_size > 0.0 and math.isfinite(step_size)):
            return f"communication step {step_size!r} at t = {current_time!r} s must be finite and > 0"
        return None

    # -- generic parts ----------------------------------------------------------
    def _params(self):
        values = {}
        for name, _, meta in spec.describe(self.PARAMS):
            v = getattr(self, name)
            values[name] = bool(v) if meta["kind"] == "boolean" else v
            if name in FILE_PARAMETERS:
                values[name] = self._resource_file(values[name])
        return spec.check(self.PARAMS(**values), owner=self.instance_name)

    def _resource_file(self, value):
        """A relative file name as the path of that file in the FMU's resources folder when it is there, else as
        written (then opened from the host's working directory)."""
        if not isinstance(value, str) or not value or os.path.isabs(value):
            return value
        res = getattr(self, "resources", None)
        if res:
            here = os.path.join(str(res), value)
            if os.path.isfile(here):
                return here
        return value

    def _missing_files(self):
        """Where each relative file parameter naming no file was looked up (for the refusal's message)."""
        res = getattr(self, "resources", None)
        out = []
        for name in FILE_PARAMETERS:
            v = getattr(self, name, None)
            if (isinstance(v, str) and os.path.splitext(v)[1] and not os.path.isabs(v) and ";" not in v
                    and "," not in v and not os.path.isfile(v) and self._resource_file(v) == v):
                out.append(f"a relative {name} is looked up in the FMU's resources folder ({res}), then in the "
                           f"host's working directory ({os.getcwd()}): {v!r} is in neither")
        return out

    def _inputs(self):
        return self._get_inputs(self)

    def _set_inputs(self, values):
        for name, v in zip(self._input_names, values):
            setattr(self, name, v)

    def _inputs_problem(self, t, values):
        """None when every input value is finite and within its port's limit, else the message naming it."""
        fast = self._limits_fast
        if fast is not None:
            # One pass in C: float.__abs__ refuses a value that is not a float (TypeError), and |v| <= a finite
            # limit is False for inf and nan; anything not accepted here is examined one by one below.
            try:
                if all(map(float.__le__, map(float.__abs__, values), fast)):
                    return None
            except TypeError:
                pass
        for name, value, limit in zip(self._input_names, values, self._limits):
            problem = spec.input_problem(name, value, limit)
            if problem is not None:
                return (f"{self.instance_name}: {problem}"
                        + (f" at t = {t!r} s" if t is not None else " at initialization"))
        return None

    def _publish(self, values):
        """Copy output values (in port order) to the output variables."""
        if self._publish_fast:
            self.__dict__.update(zip(self._output_names, values))
            return
        for name, v in zip(self._output_names, values):
            setattr(self, name, v)

    def exit_initialization_mode(self):
        self._h_ok = None
        try:
            self._publish(self._initialize(self._params()))
        except InitializationRefused:
            raise
        except (spec.ParameterError, ProfileError, ValueError) as exc:
            msg = "; ".join([f"{self.instance_name}: {exc}"] + self._missing_files())
            self.log(msg, Fmi2Status.error)
            logging.getLogger(LOGGER_NAME).error("%s", msg)     # a host without FMU logging sees it too
            raise

    #: The last communication step :meth:`_step_size_problem` accepted (None: none yet).  The check depends on the
    #: step alone and on parameters fixed once initialization ends (``PlantSlave``: max_substep), so a step equal to
    #: it is not checked again; whatever changes those parameters (initialization, a restored FMU state) resets it.
    _h_ok = None

    def do_step(self, current_time, step_size):
        # Every refusal returns False (fmi2Discard) with a message naming the port or
        # the step, the value and the time; the state stays as it was before the step.
        if step_size != self._h_ok:                 # (a NaN step is never equal: always checked)
            problem = self._step_size_problem(current_time, step_size)
            if problem is not None:
                self.log(f"{self.instance_name}: {problem}; step refused, state kept", Fmi2Status.error)
                return False
            self._h_ok = step_size
        inputs = self._inputs()
        problem = self._inputs_problem(current_time, inputs)
        if problem is not None:
            self.log(problem + "; step refused, state kept", Fmi2Status.discard)
            return False
        result = self._step(current_time, step_size, inputs)
        if isinstance(result, str):
            self.log(f"{self.instance_name}: {result}; step refused, state kept", Fmi2Status.discard)
            return False
        self._publish(result)
        return True


class PlantSlave(PortSlave):
    """A plant as a slave: a vehicle object stepped with the inputs held, its state saved (abstract).

    Both plants' slaves (``fmu_plant/slave.py``, ``fmu_6dof/slave.py``) are this class with their
    parameters, ports and vehicle: :meth:`_make_vehicle` returns an object with ``propose(inputs, h)``
    (the step computed, nothing changed), ``commit(proposal, h)`` (accept it, return the outputs),
    ``outputs``, ``save()``/``restore(d)`` and ``pp`` (its parameters).  No direct feedthrough: the
    outputs are the vehicle's after the last step.  Before initialization ends the outputs named in
    :attr:`INITIAL_STATES` already are their initial values, the parameters ``<name>0`` (the
    model description's InitialUnknowns), and x_true, z_true, V_c_true, theta_c_true are x0, z0,
    V_c, theta_c.
    """

    #: Most RK4 substeps one communication step may take (h / max_substep); a longer step is refused.
    MAX_SUBSTEPS = 1_000_000
    #: Outputs equal to the parameter of the same name + "0" before initialization ends.
    INITIAL_STATES = ()

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._pp = self.PARAMS()
        self._vehicle = None

    @abstractmethod
    def _make_vehicle(self, params):
        """The vehicle object for checked ``params``."""

    def _propose(self, inputs, h):
        """The vehicle's proposal for one step of h with the ``inputs`` (in port order) held."""
        return self._vehicle.propose(inputs, h)

    def get_real(self, vrs):
        if self._vehicle is None:
            for name in self.INITIAL_STATES:
                setattr(self, name, getattr(self, name + "0"))
            self.x_true, self.z_true = self.x0, self.z0
            self.V_c_true, self.theta_c_true = self.V_c, self.theta_c
        return PortSlave.get_real(self, vrs)

    def _initialize(self, params):
        self._pp = params
        self._vehicle = self._make_vehicle(params)
        return self._vehicle.outputs

    def _step_size_problem(self, current_time, step_size):
        problem = super()._step_size_problem(current_time, step_size)
        if problem is None and step_size / self._pp.max_substep > self.MAX_SUBSTEPS:
            problem = (f"communication step {step_size!r} s at t = {current_time!r} s needs more than "
                       f"{self.MAX_SUBSTEPS} substeps of max_substep = {self._pp.max_substep!r} s")
        return problem

    def _step(self, current_time, step_size, inputs):
        vehicle = self._vehicle
        try:
            proposal = self._propose(inputs, step_size)
        except (ArithmeticError, ValueError) as exc:   # e.g. cos(inf) once the state has overflowed
            return (f"the dynamics are undefined in the step from t = {current_time!r} s "
                    f"(h = {step_size!r} s, {type(exc).__name__}: {exc})")
        if not _all_finite_values(proposal[0]):
            return f"state became non-finite in the step from t = {current_time!r} s (h = {step_size!r} s)"
        return vehicle.commit(proposal, step_size)

    # -- saved state (canGetAndSetFMUstate, canSerializeFMUstate) -------------
    def _set_fmu_state(self, state):
        """Restore the registered variables, then the checked parameter record built from them.

        pythonfmu's saved state holds every registered variable (the parameters,
        the inputs, the outputs); the vehicle's own state (true state, actuators,
        current drift and noise generators) is saved beside it.  ``self._pp`` is
        derived from the parameters at initialization: it is rebuilt, so that a
        state restored into another instance runs with the saved parameters, not
        with that instance's.
        """
        state = dict(state)
        saved = state.pop("_vehicle", None)
        self._h_ok = None                   # the restored max_substep may differ
        super()._set_fmu_state(state)
        try:
            self._pp = self._params()
        except spec.ParameterError:
            self._vehicle = None
            return  # a state saved before initialization; exit_initialization_mode checks the values
        if saved is not None:
            if self._vehicle is None or self._vehicle.pp != self._pp:
                self._vehicle = self._make_vehicle(self._pp)
            self._vehicle.restore(saved)
        else:
            self._vehicle = None

    def _get_fmu_state(self):
        state = super()._get_fmu_state()
        state["_vehicle"] = self._vehicle.save() if self._vehicle is not None else None
        return state


class ControllerSlave(PortSlave):
    """A controller law as a slave: lazy direct feedthrough, internal state, saved state (abstract).

    A subclass sets :attr:`PARAMS`, :attr:`PORTS` and
    :attr:`EXTRA_STATE_KEYS`, and implements :meth:`_make_controller`,
    :meth:`_extra_state` and :meth:`_restore_internal`.  The controller
    object it makes has ``evaluate(inputs)``, ``advance(h)``, ``outputs()``
    (the output values in port order), ``snapshot()``/``rollback(snap)`` (its
    internal state), ``cp`` (its parameters) and ``last`` (the latest
    evaluation, whose rates ``advance`` uses).
    """

    #: Keys the subclass adds to the saved FMU state (see _extra_state).
    EXTRA_STATE_KEYS = ()

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._ctrl = None
        self._dirty = True
        self._meas_eval = None
        cls = type(self)
        self._inline_step = all(getattr(cls, m) is getattr(ControllerSlave, m) for m in self._INLINED)

    # -- hooks of a concrete controller ---------------------------------------
    @abstractmethod
    def _make_controller(self, params):
        """The controller object for checked parameters ``params`` (may raise ProfileError, ValueError)."""

    @abstractmethod
    def _extra_state(self):
        """Internal state not held in registered variables, as a JSON-able dict (keys EXTRA_STATE_KEYS)."""

    @abstractmethod
    def _restore_internal(self, extra):
        """Set the controller's internal state from the restored variables and the ``extra`` dict."""

    # -- initialization -------------------------------------------------------
    def _initialize(self, params):
        self._ctrl = self._make_controller(params)
        meas = self._inputs()
        problem = self._inputs_problem(None, meas)
        if problem is None:
            problem = self._law(meas)
            if problem is not None:
                problem = f"{self.instance_name}: {problem} at the initial inputs {meas!r}"
        if problem is not None:
            self._ctrl = None
            self.log(problem + "; initialization refused", Fmi2Status.error)
            logging.getLogger(LOGGER_NAME).error("%s; initialization refused", problem)
            raise InitializationRefused(problem)
        return self._evaluated(meas)

    # -- direct feedthrough ---------------------------------------------------
    def set_real(self, vrs, values):
        PortSlave.set_real(self, vrs, values)
        if not self._dirty and not self._input_vrs.isdisjoint(vrs):
            self._dirty = True

    def set_integer(self, vrs, values):
        PortSlave.set_integer(self, vrs, values)
        if not self._dirty and not self._input_vrs.isdisjoint(vrs):
            self._dirty = True

    def set_boolean(self, vrs, values):
        PortSlave.set_boolean(self, vrs, values)
        if not self._dirty and not self._input_vrs.isdisjoint(vrs):
            self._dirty = True

    def _refresh(self):
        """Evaluate the law at the inputs set since the last evaluation (before any get).

        Inputs that do_step would refuse, or a law that is undefined at them, leave the
        outputs of the last valid evaluation in place (and the rates the next step uses)."""
        meas = self._inputs()
        if self._inputs_problem(None, meas) is not None:
            return
        problem = self._law(meas)
        if problem is None:
            self._publish(self._evaluated(meas))
        else:
            self.log(f"{self.instance_name}: {problem} at the inputs {meas!r}; outputs kept from the "
                     "last valid evaluation", Fmi2Status.warning)

    def get_real(self, vrs):
        if self._dirty and self._ctrl is not None:
            self._refresh()
        return PortSlave.get_real(self, vrs)

    def get_integer(self, vrs):
        if self._dirty and self._ctrl is not None:
            self._refresh()
        return PortSlave.get_integer(self, vrs)

    def get_boolean(self, vrs):
        if self._dirty and self._ctrl is not None:
            self._refresh()
        return PortSlave.get_boolean(self, vrs)

    def _law(self, meas):
        """Evaluate the law at the inputs ``meas`` without publishing it.

        Returns None, or a message saying why the evaluation cannot be used (an exception in the law, or a non-finite
        command, diagnostic or rate).  On a problem the controller's last good
        evaluation (whose rates the next ``advance`` uses) is kept.
        """
        ctrl = self._ctrl
        prev = ctrl.last
        try:
            out = ctrl.evaluate(meas)
        except (ArithmeticError, ValueError) as exc:
            ctrl.last = prev
            return f"the law is undefined ({type(exc).__name__}: {exc})"
        bad = _non_finite(out)
        if bad:
            ctrl.last = prev
            return f"the law gives non-finite {', '.join(bad)} (X = {out.X!r}, M = {out.M!r})"
        return None

    def _evaluated(self, meas):
        """The outputs of the evaluation just made at ``meas``; the outputs are then current."""
        self._meas_eval = meas
        self._dirty = False
        return self._ctrl.outputs()

    # -- stepping -------------------------------------------------------------
    def _step(self, current_time, step_size, inputs):
        ctrl = self._ctrl
        saved = ctrl.snapshot()
        ctrl.advance(step_size)
        problem = self._law(inputs)            # on a problem it keeps the last good evaluation
        if problem is not None:
            ctrl.rollback(saved)
            return (f"{problem} after the step from t = {current_time!r} s "
                    f"(h = {step_size!r} s, inputs {inputs!r})")
        return self._evaluated(inputs)

    #: The methods :meth:`do_step` forms inline; a subclass that overrides any of them gets PortSlave's do_step.
    _INLINED = ("_step", "_law", "_evaluated", "_inputs", "_publish", "_step_size_problem")

    def do_step(self, current_time, step_size):
        """:meth:`PortSlave.do_step` with :meth:`_step`, :meth:`_law` and :meth:`_evaluated` formed inline: the
        same calls of the controller object in the same order, the same checks, refusals, messages and state,
        a few Python calls fewer per step (issue 26 item 3)."""
        if not self._inline_step:
            return super().do_step(current_time, step_size)
        if step_size != self._h_ok:                 # as PortSlave.do_step
            problem = self._step_size_problem(current_time, step_size)
            if problem is not None:
                self.log(f"{self.instance_name}: {problem}; step refused, state kept", Fmi2Status.error)
                return False
            self._h_ok = step_size
        inputs = self._get_inputs(self)
        problem = self._inputs_problem(current_time, inputs)
        if problem is not None:
            self.log(problem + "; step refused, state kept", Fmi2Status.discard)
            return False
        ctrl = self._ctrl                           # _step
        saved = ctrl.snapshot()
        ctrl.advance(step_size)
        prev = ctrl.last                            # _law
        try:
            out = ctrl.evaluate(inputs)
        except (ArithmeticError, ValueError) as exc:
            ctrl.last = prev
            problem = f"the law is undefined ({type(exc).__name__}: {exc})"
        else:
            bad = [] if _all_finite(out) else _non_finite(out)
            if bad:
                ctrl.last = prev
                problem = f"the law gives non-finite {', '.join(bad)} (X = {out.X!r}, M = {out.M!r})"
        if problem is not None:
            ctrl.rollback(saved)
            self.log(f"{self.instance_name}: {problem} after the step from t = {current_time!r} s "
                     f"(h = {step_size!r} s, inputs {inputs!r}); step refused, state kept", Fmi2Status.discard)
            return False
        self._meas_eval = inputs                    # _evaluated
        self._dirty = False
        values = ctrl.outputs()
        if self._publish_fast:                      # _publish
            self.__dict__.update(zip(self._output_names, values))
        else:
            self._publish(values)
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
            self._ctrl.evaluate(meas)                     # recompute the rates of the saved evaluation
            self._publish(self._evaluated(meas))
            self._set_inputs(cur)
            self._dirty = dirty
