"""Processes that exercise the FMUs' native layer (tests/fmus/test_native_layer.py; docs/RELIABILITY.md, issue 26).

    python tests/fmus/native_stress.py WORK sequence ROUNDS PLANT2 CONTROLLER2 PLANT3 CONTROLLER3
    python tests/fmus/native_stress.py WORK children N PARALLEL PLANT2 PLANT3

WORK: an empty folder for the unzipped FMUs (the caller removes it).

``sequence`` (through fmpy): in this one process, ROUNDS times: the plant instantiated with m_u = -10,
which fmi*ExitInitializationMode refuses with fatal status, terminated and freed as a host does; then
the controller instantiated, initialized, stepped, terminated and freed; ``gc.collect()``; for FMI 2.0
and FMI 3.0.  Before issue 26 the controller's instantiation segfaulted (pythonfmu's double
Py_DECREF; exit -11 in the first round here).  Prints ``sequence: ROUNDS rounds`` and exits 0.

``children`` drives the FMUs through ctypes alone (standard library only), so that a child is cheap to
fork and to end.

``children``: N child processes (forked from this warm process, PARALLEL at a time), each ending one
way (:data:`CASES`, child k takes case k mod 6, FMI 2.0 for even k, 3.0 for odd), each through the
normal exit of the interpreter (sys.exit or an uncaught KeyboardInterrupt: atexit handlers, module
teardown, the C library's exit handlers, _dl_fini), so that a crash at exit shows as -6 (abort)
or -11 (segfault).  Prints one JSON line ``{case: {exit code: count}}``.
"""
import ctypes
import gc
import json
import os
import signal
import sys
import xml.etree.ElementTree as ET
import zipfile

#: case: the exit code the child must end with (-2: killed by SIGINT, Python's exit on an uncaught
#: KeyboardInterrupt).
CASES = {"normal": 0, "run_fails": 3, "init_fails": 4, "abandoned": 5, "interrupt_host": -2,
         "interrupt_slave": -2}
STEP = 0.05


class FMIError(RuntimeError):
    def __init__(self, function, status):
        super().__init__(f"{function} returned {status}")
        self.status = status


_LOG2 = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p)
_LOG3 = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p)


class _Callbacks2(ctypes.Structure):
    _fields_ = [("logger", _LOG2), ("allocateMemory", ctypes.c_void_p), ("freeMemory", ctypes.c_void_p),
                ("stepFinished", ctypes.c_void_p), ("componentEnvironment", ctypes.c_void_p)]


class _Instance:
    """One instance through ctypes (standard library only: a cheap process to fork and to end)."""

    def __init__(self, fmu, name, log):
        self.fmu, self.lib, self.log = fmu, fmu.lib, log
        c_str = ctypes.c_char_p
        if fmu.fmi == 2:
            self._cb_fn = _LOG2(lambda env, inst, status, cat, msg: log.append(msg.decode()))
            self._cb = _Callbacks2(self._cb_fn, None, None, None, None)
            inst = self.lib.fmi2Instantiate
            inst.restype = ctypes.c_void_p
            inst.argtypes = [c_str, ctypes.c_int, c_str, c_str, ctypes.c_void_p, ctypes.c_int, ctypes.c_int]
            self.c = inst(name.encode(), 1, fmu.guid.encode(), fmu.uri.encode(), ctypes.byref(self._cb), 0, 1)
        else:
            self._cb_fn = _LOG3(lambda env, status, cat, msg: log.append(msg.decode()))
            inst = self.lib.fmi3InstantiateCoSimulation
            inst.restype = ctypes.c_void_p
            inst.argtypes = [c_str, c_str, c_str, ctypes.c_bool, ctypes.c_bool, ctypes.c_bool, ctypes.c_bool,
                             ctypes.c_void_p, ctypes.c_size_t, ctypes.c_void_p, _LOG3, ctypes.c_void_p]
            self.c = inst(name.encode(), fmu.guid.encode(), fmu.resources.encode(), False, True, False, False,
                          None, 0, None, self._cb_fn, None)
        if not self.c:
            raise FMIError("instantiate", 4)
        self.c = ctypes.c_void_p(self.c)
        if fmu.fmi == 2:
            self.call("fmi2SetupExperiment", ctypes.c_int(0), ctypes.c_double(0), ctypes.c_double(0),
                      ctypes.c_int(0), ctypes.c_double(0))
            self.call("fmi2EnterInitializationMode")
        else:
            self.call("fmi3EnterInitializationMode", ctypes.c_bool(False), ctypes.c_double(0), ctypes.c_double(0),
                      ctypes.c_bool(False), ctypes.c_double(0))

    def call(self, function, *args):
        status = getattr(self.lib, function)(self.c, *args)
        if status > 1:
            raise FMIError(function, status)

    def exit_init(self):
        self.call(f"fmi{self.fmu.fmi}ExitInitializationMode")

    def set_reals(self, values):
        n = len(values)
        vrs = (ctypes.c_uint * n)(*(self.fmu.vr[k] for k in values))
        vals = (ctypes.c_double * n)(*(float(v) for v in values.values()))
        if self.fmu.fmi == 2:
            self.call("fmi2SetReal", vrs, ctypes.c_size_t(n), vals)
        else:
            self.call("fmi3SetFloat64", vrs, ctypes.c_size_t(n), vals, ctypes.c_size_t(n))

    def step(self, t):
        if self.fmu.fmi == 2:
            self.call("fmi2DoStep", ctypes.c_double(t), ctypes.c_double(STEP), ctypes.c_int(1))
        else:
            b = ctypes.c_bool()
            d = ctypes.c_double()
            self.call("fmi3DoStep", ctypes.c_double(t), ctypes.c_double(STEP), ctypes.c_bool(True),
                      ctypes.byref(b), ctypes.byref(b), ctypes.byref(b), ctypes.byref(d))

    def terminate(self):
        self.call(f"fmi{self.fmu.fmi}Terminate")

    def free(self):
        getattr(self.lib, f"fmi{self.fmu.fmi}FreeInstance")(self.c)


class _FMU:
    """An unzipped FMU and its loaded library (FMI 2.0 or 3.0)."""

    def __init__(self, path, work):
        unzip = os.path.join(work, os.path.basename(path) + str(len(os.listdir(work))))
        with zipfile.ZipFile(path) as z:
            z.extractall(unzip)
        root = ET.parse(os.path.join(unzip, "modelDescription.xml")).getroot()
        self.fmi = 3 if root.get("fmiVersion").startswith("3") else 2
        self.guid = root.get("guid") or root.get("instantiationToken")
        ident = root.find("CoSimulation").get("modelIdentifier")
        self.vr = {v.get("name"): int(v.get("valueReference")) for v in root.find("ModelVariables")}
        self.resources = os.path.join(unzip, "resources") + os.sep
        self.uri = "file://" + os.path.join(unzip, "resources")
        platform = "x86_64-linux" if self.fmi == 3 else "linux64"
        self.lib = ctypes.CDLL(os.path.join(unzip, "binaries", platform, ident + ".so"))

    def new(self, name, log):
        return _Instance(self, name, log)


def _fatal_then_free(fmu, name):
    log = []
    f = fmu.new(name, log)
    f.set_reals({"m_u": -10.0})
    try:
        f.exit_init()
    except FMIError as exc:
        assert exc.status == 4, exc
    else:
        raise AssertionError("m_u = -10 was accepted")
    assert any("m_u = -10.0 violates bound" in m for m in log), log
    try:
        f.terminate()               # refused: the instance is broken (and nothing is released twice)
    except FMIError:
        pass
    f.free()


def _run(fmu, name, steps):
    f = fmu.new(name, [])
    f.exit_init()
    for k in range(steps):
        f.step(k * STEP)
    return f


def sequence(rounds, paths, work):
    """The issue's sequence as fmpy runs it: each instance a new FMU2Slave/FMU3Slave (dlopen at instantiate,
    dlclose at freeInstance), the plant fatal at initialization, then the controller."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    from fmpy.fmi3 import FMU3Slave
    fmus, unzipped = [], {}
    for path in paths:
        md = read_model_description(path)
        if path not in unzipped:
            unzipped[path] = extract(path, unzipdir=os.path.join(work, str(len(unzipped))))
        fmus.append((md, unzipped[path], {v.name: v.valueReference for v in md.modelVariables}))

    def new(fmu, name):
        md, unzip, _ = fmu
        three = str(md.fmiVersion).startswith("3")
        f = (FMU3Slave if three else FMU2Slave)(guid=md.guid, unzipDirectory=unzip, instanceName=name,
                                                 modelIdentifier=md.coSimulation.modelIdentifier)
        f.instantiate(loggingOn=True)
        if three:
            f.enterInitializationMode(startTime=0.0)
        else:
            f.setupExperiment(startTime=0.0)
            f.enterInitializationMode()
        return f, three

    for r in range(rounds):
        for plant, controller in (fmus[0:2], fmus[2:4]):
            f, three = new(plant, f"plant{r}")
            (f.setFloat64 if three else f.setReal)([plant[2]["m_u"]], [-10.0])
            try:
                f.exitInitializationMode()
            except Exception as exc:  # fmpy's FMICallException (a bare Exception subclass)
                assert getattr(exc, "status", None) == 4, exc
            else:
                raise AssertionError("m_u = -10 was accepted")
            try:
                f.terminate()          # refused: the instance is broken (and nothing is released twice)
            except Exception:
                pass
            f.freeInstance()
            gc.collect()                   # the collector walks every object: a freed one still referenced crashes
            f, three = new(controller, f"controller{r}")
            f.exitInitializationMode()
            f.doStep(0.0, STEP)
            f.terminate()
            f.freeInstance()
            gc.collect()
    print(f"sequence: {rounds} rounds")


def _child(case, fmu):
    """The child's work; returns its exit code or raises KeyboardInterrupt (never returns to the loop)."""
    if case == "init_fails":
        _fatal_then_free(fmu, "bad")
        f = _run(fmu, "next", 2)     # the next instance in the same process
        f.terminate()
        f.free()
        return CASES[case]
    f = _run(fmu, "plant", 2)
    if case == "normal":
        f.terminate()
        f.free()
    elif case == "run_fails":
        f.set_reals({"X": float("nan")})
        try:
            f.step(2 * STEP)
        except FMIError as exc:   # refused with discard: the state is kept, the instance still usable
            assert exc.status == 2, exc
        else:
            raise AssertionError("a NaN input was accepted")
        f.terminate()
        f.free()
    elif case == "interrupt_host":
        os.kill(os.getpid(), signal.SIGINT)        # raised in this Python code, between FMI calls
        raise AssertionError("no KeyboardInterrupt")
    elif case == "interrupt_slave":
        signal.signal(signal.SIGALRM, signal.default_int_handler)
        signal.setitimer(signal.ITIMER_REAL, 0.002)
        t = 2 * STEP
        for _ in range(100_000):                   # mostly inside the slave's do_step when the alarm comes
            try:
                f.step(t)
            except FMIError as exc:                # the slave raised it: fatal status, the host goes on
                if exc.status == 4 and any("KeyboardInterrupt" in m for m in f.log):
                    f.free()
                    raise KeyboardInterrupt from None
                raise
            t += STEP
        raise AssertionError("no KeyboardInterrupt in 100000 steps")
    return CASES[case]


def children(n, parallel, paths, work):
    fmus = [_FMU(paths[0], work), _FMU(paths[1], work)]
    for fmu in fmus:                               # warm: the interpreter's FMU modules imported once
        f = _run(fmu, "warm", 1)
        f.terminate()
        f.free()
    gc.freeze()                                    # the children's exit then frees without touching every page
    names = list(CASES)
    codes = {c: {} for c in names}
    running = {}
    k = 0
    sys.stdout.flush()
    while k < n or running:
        while k < n and len(running) < parallel:
            case, fmu = names[k % len(names)], fmus[k % 2]
            pid = os.fork()
            if pid == 0:                           # the child: its normal exit, through the interpreter's
                signal.signal(signal.SIGINT, signal.default_int_handler)
                sys.exit(_child(case, fmu))
            running[pid] = case
            k += 1
        pid, status = os.wait()
        case = running.pop(pid)
        code = os.waitstatus_to_exitcode(status)
        codes[case][str(code)] = codes[case].get(str(code), 0) + 1
    print(json.dumps(codes, sort_keys=True))


if __name__ == "__main__":          # no context manager or finally here: a child's SystemExit passes through
    if sys.argv[2] == "sequence":
        sequence(int(sys.argv[3]), sys.argv[4:8], sys.argv[1])
    else:
        children(int(sys.argv[3]), int(sys.argv[4]), sys.argv[5:7], sys.argv[1])
