"""The fmpy master: an explicit fixed-step co-simulation of the two FMUs.

Loop (FMPy's style, STYLE.md): time is ``start + n * h`` from an integer step
count; every get/set is one batched FMI call per FMU and direction through
preallocated ctypes arrays; every FMI call's status is checked and a failure
raises :class:`FMUError` naming the instance, the function, the time and the
FMU's own log message; the instances are always ended as the FMI state machine
allows (terminated and freed; after fmi2Fatal left alone, see ``_Instance.close``).

Orders (docs/EQUATIONS.md section 7): ``gauss-seidel`` steps the plant first
and hands its new outputs to the controller before the controller steps;
``jacobi`` steps both on the values exchanged at t_n.

Connections come from a system description file (``harness/systems/
closed_loop.toml``; ``closed_loop_baseline.toml`` puts the baseline controller
in the controller's place), resolved by port name through each
modelDescription.xml.

Faults (docs/RELIABILITY.md): an FMU that returns discard, error or fatal, an
exception inside a slave (pythonfmu reports it as fatal), a run whose |z_F|
passes ``divergence_limit_m`` and Ctrl-C all end the run with status
"failed", a one-line reason naming the instance, the FMI function, the time
and the FMU's own log message, and every row completed before the fault.
Ctrl-C is caught by a SIGINT handler while the loop runs (main thread only),
so it stops the loop between two macro steps instead of landing inside the
Python code of an FMU; a second Ctrl-C raises KeyboardInterrupt at once.
"""
import ctypes
import dataclasses
import math
import pathlib
import shutil
import signal
import sys
import tempfile
import threading
import time
import tomllib

import numpy as np

from fmu_controller.params import ControllerParams
from fmu_plant.params import PlantParams
from auvcore.spec import describe

__all__ = ["run_cosim", "CosimResult", "FMUError", "SystemError_", "load_system", "DEFAULT_SYSTEM",
           "BASELINE_SYSTEM", "MASTERS", "DIVERGENCE_LIMIT_M", "fmu_paths", "check_time"]

#: The master orders (docs/EQUATIONS.md section 7); the one definition every engine and analysis uses.
MASTERS = ("gauss-seidel", "jacobi")
DEFAULT_SYSTEM = pathlib.Path(__file__).resolve().parent / "systems" / "closed_loop.toml"
#: The same loop with the baseline controller FMU (same ports, same connections).
BASELINE_SYSTEM = DEFAULT_SYSTEM.with_name("closed_loop_baseline.toml")
#: |z_F| beyond which a run is stopped as diverged (m).
DIVERGENCE_LIMIT_M = 100.0


#: Prefix of the message pythonfmu logs for an exception raised inside a slave.
_PYTHONFMU_FATAL = "Fatal py exception encountered:"


def _one_line(text):
    """Collapse whitespace and newlines so that a message fits on one line."""
    return " ".join(str(text).split())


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


class SystemError_(ValueError):
    """A system description that cannot be resolved (unknown FMU or port)."""


@dataclasses.dataclass
class CosimResult:
    """Outcome of :func:`run_cosim`; ``columns`` holds every row up to the last good step."""

    columns: dict
    status: str
    reason: str
    t_end: float
    steps: int
    step_s: float
    master: str
    wall_s: float
    log: list
    #: "" when ok, else where the run stopped: "instantiation", "initialization" or "stepping".
    phase: str = ""


def fmu_paths(fmu_dir):
    """``(plant_fmu, controller_fmu)`` paths inside ``fmu_dir`` (default ``dist``)."""
    from harness.fmubuild import CONTROLLER_FMU, PLANT_FMU
    d = pathlib.Path(fmu_dir or "dist")
    return d / PLANT_FMU, d / CONTROLLER_FMU


def load_system(path=None):
    """Read a system description: ``{"fmus": {name: file}, "connections": [(src, dst), ...]}``."""
    path = pathlib.Path(path or DEFAULT_SYSTEM)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise SystemError_(f"system description {path}: {exc}") from None
    fmus = data.get("fmus", {})
    if set(fmus) != {"plant", "controller"}:
        raise SystemError_(f"system description {path}: [fmus] must name 'plant' and 'controller', got {sorted(fmus)}")
    conns = []
    for c in data.get("connections", []):
        try:
            src, dst = c["from"], c["to"]
            s_inst, s_port = src.split(".", 1)
            d_inst, d_port = dst.split(".", 1)
        except (KeyError, ValueError):
            raise SystemError_(f"system description {path}: connection {c!r} needs from = 'fmu.port', "
                               "to = 'fmu.port'") from None
        conns.append(((s_inst, s_port), (d_inst, d_port)))
    return {"fmus": fmus, "connections": conns, "source": str(path)}


class _Instance:
    """One FMU instance with raw, status-checked, batched FMI calls."""

    def __init__(self, fmu_file, instance_name, unzip_root, log):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave
        self.name = instance_name
        self.log = log
        self.mark = 0                      # log length when the current FMI call started
        self.t = 0.0
        self.live = False
        self.worst = 0                     # worst fmi2Status returned so far
        self.initialized = False           # fmi2ExitInitializationMode returned OK
        try:
            self.md = read_model_description(str(fmu_file))
            self.unzip = extract(str(fmu_file), unzipdir=str(pathlib.Path(unzip_root) / instance_name))
            self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzip,
                                 modelIdentifier=self.md.coSimulation.modelIdentifier,
                                 instanceName=instance_name)
            self.fmu.instantiate(callbacks=_callbacks(log), loggingOn=True)
        except Exception as exc:  # a corrupt or foreign FMU file: fmpy raises bare exceptions
            self.check("fmi2Instantiate", 3, [f"{fmu_file}: {type(exc).__name__}: {exc}"])
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.live = True
        f = self.fmu._functions
        self._get = f["fmi2GetReal"]
        self._set = f["fmi2SetReal"]
        self._step = f["fmi2DoStep"]
        self.c = self.fmu.component

    def vr(self, name):
        v = self.vars.get(name)
        if v is None:
            raise SystemError_(f"{self.name} has no variable {name!r}")
        return v.valueReference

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
            self.check("fmi2" + function[0].upper() + function[1:], status if status > 1 else 3,
                       [] if hasattr(exc, "status") else [f"{type(exc).__name__}: {exc}"])
            raise
        if function == "exitInitializationMode":
            self.initialized = True

    def reals(self, names):
        n = len(names)
        vrs = (ctypes.c_uint * n)(*[self.vr(x) for x in names])
        vals = (ctypes.c_double * n)()
        return vrs, vals, n

    def get(self, batch):
        vrs, vals, n = batch
        self.check("fmi2GetReal", self._get(self.c, vrs, n, vals))
        return vals

    def set(self, batch):
        vrs, vals, n = batch
        self.check("fmi2SetReal", self._set(self.c, vrs, n, vals))

    def step(self, t, h):
        self.t = t
        self.mark = len(self.log)
        self.check("fmi2DoStep", self._step(self.c, t, h, 1))

    def set_parameters(self, values):
        reals, strings, bools = [], [], []
        for name, value in values.items():
            v = self.vars.get(name)
            if v is None:
                raise SystemError_(f"{self.name} has no parameter {name!r}")
            (strings if v.type == "String" else bools if v.type == "Boolean" else reals).append((v, value))
        if reals:
            self.call("setReal", [v.valueReference for v, _ in reals], [float(x) for _, x in reals])
        if strings:
            self.call("setString", [v.valueReference for v, _ in strings], [str(x) for _, x in strings])
        if bools:
            self.call("setBoolean", [v.valueReference for v, _ in bools], [bool(x) for _, x in bools])

    def close(self):
        """End the instance as the FMI 2.0 state machine allows after its worst status.

        * OK/warning/discard: fmi2Terminate (once initialized), then fmi2FreeInstance.
        * fmi2Error: fmi2FreeInstance only (terminate is not allowed in the error state).
        * fmi2Fatal: no call at all; the instance is abandoned (its library handle and
          slave object stay in memory).  The standard allows no call after fatal, and
          with pythonfmu 0.7.0 freeing an instance whose slave raised corrupts the
          interpreter: the process crashes (segmentation fault) a few instantiations
          later (docs/RELIABILITY.md).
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


def _param_values(obj):
    return {name: getattr(obj, name) for name, _, _ in describe(type(obj))}


def run_cosim(scenario, step_s=None, master="gauss-seidel", fmu_dir=None, t_end=None, system=None,
              progress=False, divergence_limit_m=DIVERGENCE_LIMIT_M, step_finished=None, controller_params=None):
    """Co-simulate the plant and controller FMUs.

    Parameters
    ----------
    scenario : harness.scenario.Scenario
        Parameters of both FMUs (every field is set, so the FMU defaults do not matter).
    step_s : float, optional
        Communication step h (s); default ``scenario.step_s``.
    master : {"gauss-seidel", "jacobi"}
    fmu_dir : path, optional
        Folder holding the FMUs named in the system description (default ``dist``).
    t_end : float, optional
        End time (s); default ``scenario.t_end``.
    system : path, optional
        System description file (default ``harness/systems/closed_loop.toml``).
    progress : bool
        Show a progress bar (only after the run has lasted 2 s).
    divergence_limit_m : float
        Stop with status "failed" once |z_F| exceeds this (m).
    step_finished : callable, optional
        ``step_finished(n, t)`` after every macro step (e.g. to cancel).
    controller_params : dataclass instance, optional
        Parameters of the controller FMU, every field set by name (default
        ``scenario.controller``); e.g. ``scenario.baseline_params()`` with
        ``system=BASELINE_SYSTEM``.

    Returns
    -------
    CosimResult
        ``status`` "ok" or "failed" (with a one-line ``reason`` and the
        ``phase`` it failed in); ``columns`` always holds every completed step,
        including on failure: none when instantiation or initialization
        failed, rows 0 .. n when the step from t_n failed, the step that passed
        ``divergence_limit_m`` included.  An FMU status other than OK/warning
        (FMUError), the divergence limit and Ctrl-C (KeyboardInterrupt, or
        SIGINT while the loop runs) end the run as "failed".  In every case the
        instances are ended as the FMI 2.0 state machine allows (terminated and
        freed; freed only after fmi2Error; left alone after fmi2Fatal, see
        ``_Instance.close``), their folders are removed from sys.path and disk,
        and the SIGINT handler is restored.

    Raises
    ------
    ParameterError
        ``step_s`` not finite and > 0, or ``t_end`` not finite and >= 0.
    FileNotFoundError
        An FMU file is missing (nothing is instantiated).
    SystemError_
        The system description names an unknown FMU or port.
    """
    from harness.sampled import RESULT_COLUMNS
    if master not in MASTERS:
        raise ValueError(f"master = {master!r} is not one of {MASTERS}")
    h = check_time("step_s", scenario.step_s if step_s is None else step_s, positive=True)
    t_end = check_time("t_end", scenario.t_end if t_end is None else t_end, positive=False)
    n_steps = int(round(t_end / h))
    sysd = load_system(system)
    fmu_dir = pathlib.Path(fmu_dir or "dist")
    for role in ("plant", "controller"):
        f = fmu_dir / sysd["fmus"][role]
        if not f.exists():
            raise FileNotFoundError(f"FMU {f} not found; build it with 'auvbf build --out {fmu_dir}'")
    log = []
    unzip_root = tempfile.mkdtemp(prefix="auvbf_cosim_")
    insts = {}
    rows = np.full((n_steps + 1, len(RESULT_COLUMNS)), np.nan)
    done = 0
    initialized = False
    phase = "instantiation"
    status, reason = "ok", ""
    t0 = time.perf_counter()
    bar = None
    sigint = _SigintFlag()
    try:
        sigint.install()
        for role in ("plant", "controller"):
            insts[role] = _Instance(fmu_dir / sysd["fmus"][role], role, unzip_root, log)
        phase = "initialization"
        plant, ctrl = insts["plant"], insts["controller"]
        # Connections by name.
        p2c_src, p2c_dst, c2p_src, c2p_dst = [], [], [], []
        for (si, sp), (di, dp) in sysd["connections"]:
            if si not in insts or di not in insts:
                raise SystemError_(f"{sysd['source']}: connection {si}.{sp} -> {di}.{dp} names an unknown FMU")
            insts[si].vr(sp), insts[di].vr(dp)
            if si == "plant" and di == "controller":
                p2c_src.append(sp), p2c_dst.append(dp)
            elif si == "controller" and di == "plant":
                c2p_src.append(sp), c2p_dst.append(dp)
            else:
                raise SystemError_(f"{sysd['source']}: connection {si}.{sp} -> {di}.{dp} is not between the two FMUs")
        p_out_names = [v.name for v in plant.md.modelVariables if v.causality == "output"]
        c_out_names = [v.name for v in ctrl.md.modelVariables if v.causality == "output"]
        p_out = plant.reals(p_out_names)
        c_out = ctrl.reals(c_out_names)
        p_in = plant.reals(c2p_dst)
        c_in = ctrl.reals(p2c_dst)
        p_idx = [p_out_names.index(n) for n in p2c_src]       # plant outputs feeding the controller
        c_idx = [c_out_names.index(n) for n in c2p_src]       # controller outputs feeding the plant
        col_of = {name: i for i, name in enumerate(RESULT_COLUMNS)}
        p_cols = np.array([col_of[n] for n in p_out_names])
        c_cols = np.array([col_of[n] for n in c_out_names])

        cparams = scenario.controller if controller_params is None else controller_params
        for inst, obj in ((plant, scenario.plant), (ctrl, cparams)):
            inst.set_parameters(_param_values(obj))
            inst.call("setupExperiment", None, 0.0, t_end)
            inst.call("enterInitializationMode")
        plant.call("exitInitializationMode")
        y = plant.get(p_out)
        cin_vals = c_in[1]
        for k, j in enumerate(p_idx):
            cin_vals[k] = y[j]
        ctrl.set(c_in)
        ctrl.call("exitInitializationMode")
        u = ctrl.get(c_out)
        rows[0, 0] = 0.0
        rows[0, p_cols] = y[:]
        rows[0, c_cols] = u[:]
        initialized = True
        phase = "stepping"
        if sigint.hit:
            raise KeyboardInterrupt
        pin_vals = p_in[1]
        zf_col = c_out_names.index("z_F")
        if progress:
            from tqdm import tqdm
            bar = tqdm(total=n_steps, unit="step", delay=2.0, mininterval=0.5, leave=False)
        gauss_seidel = master == "gauss-seidel"
        for n in range(n_steps):
            t = n * h                                   # start + n * h, start = 0
            for k, j in enumerate(c_idx):
                pin_vals[k] = u[j]
            plant.set(p_in)
            if gauss_seidel:
                plant.step(t, h)
                y = plant.get(p_out)
                for k, j in enumerate(p_idx):
                    cin_vals[k] = y[j]
                ctrl.set(c_in)
                ctrl.step(t, h)
            else:
                for k, j in enumerate(p_idx):
                    cin_vals[k] = y[j]
                ctrl.set(c_in)
                plant.step(t, h)
                ctrl.step(t, h)
                y = plant.get(p_out)
            u = ctrl.get(c_out)
            row = rows[n + 1]
            row[0] = (n + 1) * h
            row[p_cols] = y[:]
            row[c_cols] = u[:]
            done = n + 1
            zf = u[zf_col]
            if not abs(zf) <= divergence_limit_m:
                raise _Diverged(f"|z_F| = {abs(zf):.4g} m exceeds the divergence limit "
                                f"{divergence_limit_m:g} m at t = {(n + 1) * h:.6g} s")
            if bar is not None and (n & 1023) == 0:
                bar.update(1024 if n else 1)
            if step_finished is not None:
                step_finished(n + 1, (n + 1) * h)
            if sigint.hit:
                raise KeyboardInterrupt
    except _Diverged as exc:
        status, reason = "failed", str(exc)
    except FMUError as exc:
        status, reason = "failed", (_interrupted(done * h) + f" ({exc})" if exc.interrupted else str(exc))
    except KeyboardInterrupt:
        status, reason = "failed", _interrupted(done * h)
    finally:
        sigint.restore()
        if bar is not None:
            bar.close()
        for inst in insts.values():
            inst.close()
        _forget_resources(unzip_root)
        shutil.rmtree(unzip_root, ignore_errors=True)
    wall = time.perf_counter() - t0
    kept = rows[: done + 1] if initialized else rows[:0]
    columns = {name: kept[:, i].copy() for i, name in enumerate(RESULT_COLUMNS)}
    return CosimResult(columns, status, reason, done * h, done, h, master, wall, log,
                       "" if status == "ok" else phase)


def check_time(name, value, positive):
    """``float(value)`` if it is a finite number > 0 (``positive``) or >= 0; else ParameterError."""
    from auvcore.spec import ParameterError
    bound = "> 0 and finite" if positive else ">= 0 and finite"
    if isinstance(value, (bool, str, bytes)):
        raise ParameterError(name, value, bound, "master")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, value, bound, "master") from None
    if not (math.isfinite(v) and (v > 0.0 if positive else v >= 0.0)):
        raise ParameterError(name, value, bound, "master")
    return v


def _interrupted(t):
    return f"interrupted by the user (Ctrl-C) at t = {t:.6g} s"


def _forget_resources(unzip_root):
    """Drop the FMUs' resources folders from sys.path and the import caches.

    pythonfmu prepends an instance's ``resources`` folder to ``sys.path`` and
    never removes it (FMI-FACTS.md); without this, every run in a long-lived
    process would leave two dead entries behind (1000 after 500 runs).
    """
    root = str(unzip_root)
    sys.path[:] = [p for p in sys.path if not (isinstance(p, str) and p.startswith(root))]
    for key in [k for k in sys.path_importer_cache if isinstance(k, str) and k.startswith(root)]:
        del sys.path_importer_cache[key]


class _SigintFlag:
    """SIGINT handler for the duration of a run: the first Ctrl-C sets ``hit``, a second one raises.

    Installed only from the main thread (signal handlers cannot be set elsewhere,
    e.g. in a dask worker thread); elsewhere ``hit`` stays False and a
    KeyboardInterrupt, if any, is handled by the run's except clause.
    """

    def __init__(self):
        self.hit = False
        self._old = None

    def _handler(self, signum, frame):
        if self.hit:
            raise KeyboardInterrupt
        self.hit = True

    def install(self):
        if threading.current_thread() is threading.main_thread():
            try:
                self._old = signal.signal(signal.SIGINT, self._handler)
            except (ValueError, OSError):  # e.g. an embedded interpreter without signals
                self._old = None

    def restore(self):
        if self._old is not None:
            signal.signal(signal.SIGINT, self._old)
            self._old = None


class _Diverged(Exception):
    """Internal: the run left the divergence limit."""
