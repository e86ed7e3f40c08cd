"""FMU instances for the master: fmpy underneath, every status checked, errors that name the call.

:class:`FMUError` is what every failed FMI call raises (instance, function,
status, time and the FMU's own log message, on one line).  :class:`_Instance`
wraps one fmpy ``FMU2Slave`` through its life (instantiate, parameters,
initialization, steps, terminate and free as the FMI state machine allows);
:class:`_FMI2Calls` is the one place that calls the FMU's shared library
around fmpy's public API, and says why.
"""
import ctypes
import functools
import logging
import pathlib

__all__ = ["FMUError", "SystemError_"]

# The slaves report a refused initialization to Python's logging too (auvcore.fmi.LOGGER_NAME), for hosts that
# leave the FMU's logging off; this master turns it on and puts the message in FMUError itself, so the record is
# not printed a second time by logging's last-resort handler (a host that configures logging still gets it).
logging.getLogger("auvbf.fmu").addHandler(logging.NullHandler())

#: Prefix of the message the FMUs' library (harness/loader/loader.c, pythonfmu's form) logs for an exception
#: raised inside a slave.
_PYTHONFMU_FATAL = "Fatal py exception encountered:"


def _one_line(text):
    """Collapse whitespace and newlines so that a message fits on one line."""
    return " ".join(str(text).split())


class SystemError_(ValueError):
    """A system description that cannot be resolved (unknown FMU or port, a port of the wrong causality)."""


class FMUError(RuntimeError):
    """An FMI call that did not return fmi2OK/fmi2Warning, or an FMU-side refusal.

    ``messages`` are the instance's log messages of the failing call; the text
    (always one line) quotes the slave's own explanation when it logged one
    (e.g. ``parameter controller.eps = -1.0 violates bound > 0.0``), else
    pythonfmu's report of the exception.
    """

    def __init__(self, instance, function, status, t, messages=()):
        self.instance, self.function, self.status, self.t = instance, function, status, t
        self.messages = tuple(messages)
        label = {2: "discard", 3: "error", 4: "fatal"}.get(status, str(status))
        msg = f"{instance}: {function} returned {label} at t = {t:.6g} s"
        if self.messages:
            msg += ": " + self.explanation
        super().__init__(msg)

    @property
    def explanation(self):
        """The most informative message: the slave's own ones, else pythonfmu's exception report."""
        own = [m for m in self.messages if not m.startswith(_PYTHONFMU_FATAL)]
        if not own:                         # pythonfmu's report: "Fatal py ...: [doStep] ...\nRepr(...)"
            _, _, exc = self.messages[-1].partition("\n")
            return _one_line(f"exception in the slave: {exc}" if exc and exc != "unknown error"
                             else self.messages[-1])
        prefix = f"{self.instance}: "
        return _one_line("; ".join(m[len(prefix):] if m.startswith(prefix) else m for m in own))

    @property
    def interrupted(self):
        """True when the failure is a KeyboardInterrupt raised inside the slave's Python code."""
        return any("KeyboardInterrupt" in m for m in self.messages if m.startswith(_PYTHONFMU_FATAL))


def _unchecked(fn):
    """The C function of the ctypes function ``fn`` through a pointer without argtypes (returns a C int: the
    status); every argument must then be a ctypes object (an array is passed as its address).  A PYFUNCTYPE
    pointer: the call keeps the GIL, which the FMUs' library (harness/loader/loader.c) takes anyway to call the
    slave (PyGILState_Ensure on a thread that holds it costs nothing; dropping and taking it again at every call
    did), and the library clears every Python exception it reports as a status."""
    return ctypes.PYFUNCTYPE(ctypes.c_int)(ctypes.cast(fn, ctypes.c_void_p).value)


class _FMI2Calls:
    """The stepping loop's FMI calls, straight into the FMU's shared library.

    The one place that goes around fmpy's public API (fmpy 0.3.32); everything
    else (instantiate, setupExperiment, initialization, parameters, terminate,
    freeInstance) uses ``fmpy.fmi2.FMU2Slave``'s public methods.  Why the loop
    does not: it makes six FMI calls per macro step (a get, a set and a doStep
    per FMU), 10^5 to 10^6 per run, and

    * ``FMU2Slave.getReal(vrs)`` / ``setReal(vrs, values)`` allocate two ctypes
      arrays from Python lists on every call and return a list: about 3.5 us a
      call more here, 10 % of a ~140 us macro step for the four.  fmpy has no
      call that reads into or writes from arrays allocated once;
    * its array-taking methods (``fmi2GetReal(c, vr, n, value)``, ...,
      ``doStep``) go through ``_FMU._call``, which raises FMICallException on
      discard, error and fatal, where the master wants the fmi2Status to check
      itself (:meth:`_Instance.check`), and costs ~0.4 us a call.

    So this class takes the C function pointers fmpy has already loaded
    (``FMU2Slave._functions``, private), binds the instance's component to
    them (``functools.partial``: no Python frame per call) and is called with
    ctypes arrays allocated once per run (:meth:`batch`); each call returns
    the raw fmi2Status:

    * ``gets[type](vrs, n, values)``, ``sets[type](vrs, n, values)`` for each FMI type of a port
      (docs/EQUATIONS.md 7.1): fmi2GetReal/fmi2SetReal, fmi2GetInteger/fmi2SetInteger,
      fmi2GetBoolean/fmi2SetBoolean (``get_real``, ``set_real``: the Real ones);
    * ``do_step(t, h, 1)``: fmi2DoStep (noSetFMUStatePriorToCurrentPoint = true);
    * ``bind(vrs, values, n, type)``: the get and the set of one batch as calls without arguments: the same C
      functions through pointers without argtypes, bound to the component, the arrays and ``n`` as ctypes objects
      (nothing is converted at a call: about 0.4 us less a call than through fmpy's argtypes).
    """

    #: The C functions of each type: (get, set).
    FUNCTIONS = {"Real": ("fmi2GetReal", "fmi2SetReal"), "Integer": ("fmi2GetInteger", "fmi2SetInteger"),
                 "Boolean": ("fmi2GetBoolean", "fmi2SetBoolean")}
    #: The C type of each type's values (fmi2Real, fmi2Integer = int, fmi2Boolean = int).
    CTYPES = {"Real": ctypes.c_double, "Integer": ctypes.c_int, "Boolean": ctypes.c_int}

    def __init__(self, fmu):
        f = fmu._functions               # fmpy-private: {"fmi2GetReal": ctypes function pointer, ...}
        c = fmu.component
        self.gets = {t: functools.partial(f[g], c) for t, (g, _) in self.FUNCTIONS.items()}
        self.sets = {t: functools.partial(f[s], c) for t, (_, s) in self.FUNCTIONS.items()}
        self.get_real, self.set_real = self.gets["Real"], self.sets["Real"]
        self.do_step = functools.partial(f["fmi2DoStep"], c)
        self._functions, self._component = f, ctypes.c_void_p(c)

    def _arguments(self, vrs, vals, n):
        """The C arguments of a get or set of ``n`` values (fmi2Get/Set<Type>(c, vr, n, values))."""
        return self._component, vrs, n, vals

    def bind(self, vrs, vals, n, type):
        """``(get, set)``: the batch's fmi2Get<type> and fmi2Set<type> as calls without arguments returning the
        status (``vrs``, ``vals``: the batch's ctypes arrays, kept alive by the calls)."""
        args = self._arguments(vrs, vals, ctypes.c_size_t(n))
        return tuple(functools.partial(_unchecked(self._functions[name]), *args) for name in self.FUNCTIONS[type])

    @classmethod
    def batch(cls, vrs, type="Real", values=None):
        """``(value references, values, n, type)``: ctypes arrays for one batched get or set of ``vrs``, all of
        FMI type ``type``; ``values`` (optional) the array of the values, of that C type and length (e.g. a
        part of a larger array made with ``from_buffer``, which the master records in one assignment)."""
        n = len(vrs)
        if values is None:
            values = (cls.CTYPES[type] * n)()
        elif not (isinstance(values, ctypes.Array) and values._type_ is cls.CTYPES[type] and len(values) == n):
            raise TypeError(f"batch of {n} {type} values: the values array must be a ctypes array of {n} "
                            f"{cls.CTYPES[type].__name__}, not {values!r}")
        return (ctypes.c_uint * n)(*vrs), values, n, type


class _Instance:
    """One FMU instance with status-checked, batched FMI calls (FMI 2.0; :class:`harness.engines.fmi3.Instance3`
    changes the names below and how an instance starts)."""

    #: Prefix of the FMI function names in messages, and the names of the real-valued calls.
    FMI = "fmi2"
    INSTANTIATE, GET, SET, STEP = "fmi2Instantiate", "fmi2GetReal", "fmi2SetReal", "fmi2DoStep"
    SET_REALS = "setReal"
    #: fmpy's method that sets parameters of each type (Real, Integer, Boolean, String).
    SETTERS = {"Real": "setReal", "Integer": "setInteger", "Boolean": "setBoolean", "String": "setString"}
    #: The raw calls of the stepping loop (:class:`_FMI2Calls`).
    CALLS = _FMI2Calls

    def __init__(self, ports, unzip_root, log):
        from fmpy import extract
        self.name = ports.role
        self.log = log
        self.mark = 0                      # log length when the current FMI call started
        self.t = 0.0
        self.live = False
        self.worst = 0                     # worst status returned so far
        self.initialized = False           # exitInitializationMode returned OK
        self.md = ports.md
        try:
            self.unzip = extract(str(ports.file), unzipdir=str(pathlib.Path(unzip_root) / self.name))
            self.fmu = self._instantiate(log)
        except Exception as exc:  # a corrupt or foreign FMU file: fmpy raises bare exceptions
            self.check(self.INSTANTIATE, 3, [f"{ports.file}: {type(exc).__name__}: {exc}"])
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.live = True
        fmi = self.CALLS(self.fmu)
        self._fmi, self._step = fmi, fmi.do_step
        self._get_names = {t: g for t, (g, _) in fmi.FUNCTIONS.items()}
        self._set_names = {t: s for t, (_, s) in fmi.FUNCTIONS.items()}

    def batch(self, vrs, type="Real", values=None):
        """One batched get or set of ``vrs`` (all of FMI type ``type``) with this standard's C types:
        ``(value references, values, n, type, get, set)``, ``get()``/``set()`` the bound calls
        (:meth:`_FMI2Calls.bind`); ``values`` as for :meth:`_FMI2Calls.batch`."""
        b = self.CALLS.batch(vrs, type, values)
        return b + self._fmi.bind(*b)

    def _instantiate(self, log):
        """The fmpy slave of this FMU, instantiated with the log callback."""
        from fmpy.fmi2 import FMU2Slave
        fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzip,
                        modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=self.name)
        fmu.instantiate(callbacks=_callbacks(log), loggingOn=True)
        return fmu

    def check(self, function, status, extra=()):
        if status > 1:
            self.worst = max(self.worst, status)
            msgs = [m for (inst, _, m) in self.log[self.mark:] if inst == self.name]
            raise FMUError(self.name, function, status, self.t, msgs[-3:] + list(extra))

    def call(self, function, *args):
        self.mark = len(self.log)
        try:
            getattr(self.fmu, function)(*args)
        except Exception as exc:  # fmpy raises FMICallException (a bare Exception subclass)
            status = getattr(exc, "status", 3)
            self.check(self.FMI + function[0].upper() + function[1:], status if status > 1 else 3,
                       [] if hasattr(exc, "status") else [f"{type(exc).__name__}: {exc}"])
            raise
        if function == "exitInitializationMode":
            self.initialized = True

    # The stepping loop's calls: the status is checked inline (no call of check() while it is OK).  A batch
    # (:meth:`batch`) holds the values of one FMI type: one get or set of that type.
    def get(self, batch):
        status = batch[4]()
        if status > 1:
            self.check(self._get_names[batch[3]], status)
        return batch[1]

    def set(self, batch):
        status = batch[5]()
        if status > 1:
            self.check(self._set_names[batch[3]], status)

    def step(self, t, h):
        self.t = t
        self.mark = len(self.log)
        status = self._step(t, h, 1)
        if status > 1:
            self.check(self.STEP, status)

    def set_parameters(self, values):
        """Set ``{name: value}`` before initialization: one call per type (Real, String, Boolean, Integer)."""
        groups = {"Real": [], "String": [], "Boolean": [], "Integer": []}
        convert = {"Real": float, "String": str, "Boolean": bool, "Integer": int}
        for name, value in values.items():
            v = self.vars.get(name)
            if v is None:
                raise SystemError_(f"{self.name} has no parameter {name!r}")
            kind = {"Float64": "Real", "Int32": "Integer"}.get(v.type, v.type)    # FMI 3.0's names
            kind = kind if kind in groups else "Real"
            groups[kind].append((v, value))
        for kind, items in groups.items():
            if items:
                self.call(self.SETTERS[kind], [v.valueReference for v, _ in items],
                          [convert[kind](x) for _, x in items])

    def close(self):
        """End the instance as the FMI 2.0 state machine allows after its worst status.

        * OK/warning/discard: fmi2Terminate (once initialized), then fmi2FreeInstance.
        * fmi2Error: fmi2FreeInstance only (terminate is not allowed in the error state).
        * fmi2Fatal: no call at all; the instance is abandoned (its library handle and
          slave object stay in memory, reachable from the library's list of live
          instances).  The standard allows no call after fatal.  (With pythonfmu's own
          library freeing such an instance crashed the process a few instantiations
          later; the FMUs' library since issue 26 frees it safely: docs/RELIABILITY.md
          "The native layer".)
        """
        if not self.live:
            return
        self.live = False
        if self.worst >= 4:
            return
        if self.initialized and self.worst < 3:
            try:
                self.fmu.terminate()
            except Exception:  # a refusal to terminate must not prevent freeing
                pass
        try:
            self.fmu.freeInstance()
        except Exception:
            pass


def _callbacks(log):
    from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                           fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
    from fmpy import calloc, free

    def logger(env, instance, status, category, message):
        log.append(((instance or b"").decode("utf-8", "replace"), int(status),
                    (message or b"").decode("utf-8", "replace")))

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(logger)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    cb._keep = logger  # keep the Python callable alive as long as the structure
    return cb
