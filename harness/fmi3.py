"""One FMI 3.0 co-simulation instance for the master: :class:`harness.fmi2._Instance` for fmpy's FMU3Slave.

The master (:mod:`harness.cosim`) drives both standards through one interface
(``call``, ``get``, ``set``, ``step``, ``set_parameters``, ``close``, ``check``);
:func:`instance` picks the class by the FMU's ``fmiVersion``.  What differs in
FMI 3.0, and how it is mapped:

* no setupExperiment: its start and stop time are kept and passed to
  fmi3EnterInitializationMode (tolerance not defined);
* values are Float64 (fmi3GetFloat64 / fmi3SetFloat64 take the number of
  values too); parameters are set with fmi3SetFloat64 / String / Boolean;
* fmi3DoStep reports an event, a termination request, an early return and the
  last successful time; the master asks for none of them (no event mode, no
  early return) and a termination request is a refusal;
* the log callback gets no instance name: the instance's own name is used.

As for FMI 2.0 (:class:`harness.fmi2._FMI2Calls`), the stepping loop's calls go
straight to the C functions fmpy has loaded (``_functions``, fmpy-private) with
ctypes arrays allocated once per run.
"""
import ctypes
import functools
import pathlib

from harness.fmi2 import SystemError_, _Instance

__all__ = ["Instance3", "instance"]


class _FMI3Calls:
    """fmi3GetFloat64, fmi3SetFloat64 and fmi3DoStep bound to one instance, returning the raw fmi3Status."""

    def __init__(self, fmu):
        f = fmu._functions               # fmpy-private: {"fmi3GetFloat64": ctypes function pointer, ...}
        c = fmu.component
        get, put, step = f["fmi3GetFloat64"], f["fmi3SetFloat64"], f["fmi3DoStep"]
        self._event, self._term = ctypes.c_bool(), ctypes.c_bool()
        self._early, self._last = ctypes.c_bool(), ctypes.c_double()
        refs = (ctypes.byref(self._event), ctypes.byref(self._term), ctypes.byref(self._early),
                ctypes.byref(self._last))
        self.get_real = lambda vrs, n, vals: get(c, vrs, n, vals, n)
        self.set_real = lambda vrs, n, vals: put(c, vrs, n, vals, n)
        self._step = functools.partial(step, c)
        self._refs = refs

    def do_step(self, t, h, no_set_prior):
        status = self._step(t, h, bool(no_set_prior), *self._refs)
        if status <= 1 and self._term.value:
            return 2                     # the FMU asks to end the simulation: the master treats it as a refusal
        return status


class Instance3(_Instance):
    """One FMI 3.0 co-simulation instance with status-checked, batched calls (same interface as FMI 2.0's)."""

    def __init__(self, ports, unzip_root, log):
        from fmpy import extract
        from fmpy.fmi3 import FMU3Slave
        self.name = instance_name = ports.role
        self.log = log
        self.mark = 0
        self.t = 0.0
        self.live = False
        self.worst = 0
        self.initialized = False
        self.md = ports.md
        self._experiment = (0.0, None)
        try:
            self.unzip = extract(str(ports.file), unzipdir=str(pathlib.Path(unzip_root) / instance_name))
            self.fmu = FMU3Slave(guid=self.md.guid, unzipDirectory=self.unzip,
                                 modelIdentifier=self.md.coSimulation.modelIdentifier,
                                 instanceName=instance_name)

            def logger(env, status, category, message):
                log.append((instance_name, int(status), (message or b"").decode("utf-8", "replace")))
            self.fmu.instantiate(loggingOn=True, logMessage=logger)
        except Exception as exc:  # a corrupt or foreign FMU file: fmpy raises bare exceptions
            self.check("fmi3InstantiateCoSimulation", 3, [f"{ports.file}: {type(exc).__name__}: {exc}"])
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.live = True
        fmi = _FMI3Calls(self.fmu)
        self._get, self._set, self._step = fmi.get_real, fmi.set_real, fmi.do_step

    def call(self, function, *args):
        if function == "setupExperiment":            # FMI 3.0 has none: kept for enterInitializationMode
            _tolerance, start, stop = args
            self._experiment = (start, stop)
            return
        if function == "enterInitializationMode":
            args = (None, *self._experiment)
        function = {"setReal": "setFloat64"}.get(function, function)
        self.mark = len(self.log)
        try:
            getattr(self.fmu, function)(*args)
        except Exception as exc:  # fmpy raises FMICallException (a bare Exception subclass)
            status = getattr(exc, "status", 3)
            self.check("fmi3" + function[0].upper() + function[1:], status if status > 1 else 3,
                       [] if hasattr(exc, "status") else [f"{type(exc).__name__}: {exc}"])
            raise
        if function == "exitInitializationMode":
            self.initialized = True

    def get(self, batch):
        vrs, vals, n = batch
        self.check("fmi3GetFloat64", self._get(vrs, n, vals))
        return vals

    def set(self, batch):
        vrs, vals, n = batch
        self.check("fmi3SetFloat64", self._set(vrs, n, vals))

    def step(self, t, h):
        self.t = t
        self.mark = len(self.log)
        self.check("fmi3DoStep", self._step(t, h, 1))

    def set_parameters(self, values):
        floats, strings, bools = [], [], []
        for name, value in values.items():
            v = self.vars.get(name)
            if v is None:
                raise SystemError_(f"{self.name} has no parameter {name!r}")
            (strings if v.type == "String" else bools if v.type == "Boolean" else floats).append((v, value))
        if floats:
            self.call("setFloat64", [v.valueReference for v, _ in floats], [float(x) for _, x in floats])
        if strings:
            self.call("setString", [v.valueReference for v, _ in strings], [str(x) for _, x in strings])
        if bools:
            self.call("setBoolean", [v.valueReference for v, _ in bools], [bool(x) for _, x in bools])


def instance(ports, unzip_root, log):
    """The instance class for the FMU's standard: :class:`harness.fmi2._Instance` (2.0) or :class:`Instance3`."""
    if str(ports.md.fmiVersion).startswith("3"):
        return Instance3(ports, unzip_root, log)
    return _Instance(ports, unzip_root, log)

