"""The fmpy master: an explicit fixed-step co-simulation of the two FMUs.

Three layers:

* **The system** (:func:`harness.system.load_system`, re-exported here): a system description file
  (``harness/systems/closed_loop.toml``; ``closed_loop_baseline.toml`` puts the
  baseline controller in the controller's place) names the two FMUs and the
  connections between their ports; loading it resolves every connection, by
  port name, through each FMU's modelDescription.xml into value references:
  which plant outputs feed which controller inputs and vice versa.
* **The plain master** (:func:`co_simulate`): instantiate, set parameters,
  initialize, step, record, release.  Time is ``start + n * h`` from an
  integer step count; every get/set is one batched FMI call per FMU and
  direction (:class:`harness.fmi2._FMI2Calls`, the one place that goes around
  fmpy's public API, and why); every FMI call's status is checked and a failure
  raises :class:`harness.fmi2.FMUError` naming the instance, the function, the time and the
  FMU's own log message; the instances are always ended as the FMI state
  machine allows (terminated and freed; after fmi2Fatal left alone, see
  ``_Instance.close``).  After every macro step the master calls its step
  hooks, ``hook(n, t, row)``; a hook stops the run by returning a reason.
* **run_cosim**: a scenario's parameters through the master, with the
  divergence guard (:func:`divergence_guard`), the progress bar
  (:class:`ProgressBar`) and the caller's ``step_finished`` as hooks.

Orders (docs/EQUATIONS.md section 7): ``gauss-seidel`` steps the plant first
and hands its new outputs to the controller before the controller steps;
``jacobi`` steps both on the values exchanged at t_n.

Faults (docs/RELIABILITY.md): an FMU that returns discard, error or fatal, an
exception inside a slave (pythonfmu reports it as fatal), a hook that stops
the run (run_cosim: |z_F| past ``divergence_limit_m``) and Ctrl-C all end the
run with status "failed", a one-line reason naming the instance, the FMI
function, the time and the FMU's own log message, and every row completed
before the fault.  Ctrl-C is caught by a SIGINT handler while the loop runs
(main thread only), so it stops the loop between two macro steps instead of
landing inside the Python code of an FMU; a second Ctrl-C raises
KeyboardInterrupt at once.
"""
import math
import shutil
import signal
import sys
import tempfile
import threading
import time

import numpy as np

from auvcore.spec import describe
from harness.fmi2 import FMUError, _FMI2Calls, _Instance  # noqa: F401 (tests patch _Instance.step)
from harness.fmi3 import instance
from harness.run import RESULT_COLUMNS, RunResult
from harness.system import (BASELINE_SYSTEM, DEFAULT_SYSTEM, ROLES, FMUPorts, Link, System,  # noqa: F401
                            SystemDescription, SystemError_, fmu_paths, load_system, read_system)

__all__ = ["run_cosim", "co_simulate", "RunResult", "FMUError", "SystemError_", "SystemDescription", "System",
           "FMUPorts", "Link", "read_system", "load_system", "divergence_guard", "ProgressBar", "DEFAULT_SYSTEM",
           "BASELINE_SYSTEM", "MASTERS", "ROLES", "DIVERGENCE_LIMIT_M", "fmu_paths", "check_time"]

#: The master orders (docs/EQUATIONS.md section 7); the one definition every engine and analysis uses.
MASTERS = ("gauss-seidel", "jacobi")
#: |z_F| beyond which a run is stopped as diverged (m).
DIVERGENCE_LIMIT_M = 100.0


def _param_values(obj):
    return {name: getattr(obj, name) for name, _, _ in describe(type(obj))}


# =============================================================================================
# Step hooks
# =============================================================================================

def divergence_guard(limit_m=DIVERGENCE_LIMIT_M, column=RESULT_COLUMNS.index("z_F")):
    """A step hook that stops the run once |row[column]| (default z_F) exceeds ``limit_m`` or is NaN.

    The row that passed the limit is kept; the reason reads
    ``|z_F| = 105 m exceeds the divergence limit 100 m at t = 0.15 s``.
    """
    def diverged(n, t, row):
        zf = row.item(column)                 # a Python float
        if not abs(zf) <= limit_m:
            return f"|z_F| = {abs(zf):.4g} m exceeds the divergence limit {limit_m:g} m at t = {t:.6g} s"
        return None
    return diverged


class ProgressBar:
    """A step hook drawing a tqdm progress bar of ``total`` macro steps (shown once the run has lasted 2 s).

    Updated every 1024 steps; :meth:`close` removes it.
    """

    def __init__(self, total):
        self.total = total
        self.bar = None

    def __call__(self, n, t, row):
        if ((n - 1) & 1023) == 0:
            if self.bar is None:
                from tqdm import tqdm
                self.bar = tqdm(total=self.total, unit="step", delay=2.0, mininterval=0.5, leave=False)
            self.bar.update(1024 if n > 1 else 1)
        return None

    def close(self):
        if self.bar is not None:
            self.bar.close()
            self.bar = None


# =============================================================================================
# The plain master
# =============================================================================================

def co_simulate(system, parameters, step_s, t_end, master="gauss-seidel", hooks=(), columns=None):
    """Co-simulate a resolved system at a fixed communication step.

    Parameters
    ----------
    system : System
        From :func:`load_system`.
    parameters : dict
        ``{role: {variable name: value}}``, each set before initialization by
        the variable's type in the model description (Real, String, Boolean).
    step_s, t_end : float
        Communication step h > 0 and end time >= 0 (s); ``n = round(t_end / h)``
        macro steps, macro step k from ``t = k * h``.
    master : {"gauss-seidel", "jacobi"}
    hooks : sequence of callables
        ``hook(n, t, row)`` after every macro step, in order: ``n`` steps done,
        ``t = n * h``, ``row`` the results row just recorded (a numpy view;
        read it, do not keep it).  A hook returns None (or any false value) to
        go on, or a one-line reason (str) to stop the run: it then ends
        "failed" in phase "stepping" with that reason, the row kept.  A
        KeyboardInterrupt raised by a hook is a Ctrl-C.
    columns : sequence of str, optional
        The recorded columns, in order: ``"time"``, every output of both FMUs
        by name, and possibly others, which stay NaN (e.g. the estimates in
        RESULT_COLUMNS with the baseline controller, which has none).
        Default: time, the plant's outputs, the controller's, in
        model-description order.

    Returns
    -------
    RunResult
        engine "fmu"; see :func:`run_cosim`.

    Raises
    ------
    ParameterError
        ``step_s`` or ``t_end`` out of bounds.
    SystemError_
        ``columns`` misses time or an output, or names one twice; the two
        FMUs have an output of the same name; a parameter the FMU does not
        have.
    """
    if master not in MASTERS:
        raise ValueError(f"master = {master!r} is not one of {MASTERS}")
    h = check_time("step_s", step_s, positive=True)
    t_end = check_time("t_end", t_end, positive=False)
    n_steps = _step_count(h, t_end)
    outputs = ("time",) + system.plant.outputs + system.controller.outputs
    names = outputs if columns is None else tuple(columns)
    col_of = {name: i for i, name in enumerate(names)}
    if len(set(outputs)) != len(outputs) or len(col_of) != len(names) or not set(outputs) <= set(names):
        raise SystemError_(f"{system.source}: the columns must name time and every output of both FMUs, "
                           f"each once; outputs {list(outputs)}, columns {list(names)}")
    p_cols = np.array([col_of[n] for n in system.plant.outputs])
    c_cols = np.array([col_of[n] for n in system.controller.outputs])
    time_col = col_of["time"]
    log = []
    unzip_root = tempfile.mkdtemp(prefix="auvbf_cosim_")
    insts = {}
    rows = np.full((n_steps + 1, len(names)), np.nan)
    done = 0
    initialized = False
    phase = "instantiation"
    status, reason, interrupted = "ok", "", False
    t0 = time.perf_counter()
    sigint = _SigintFlag()
    try:
        sigint.install()
        for role in ROLES:
            insts[role] = instance(system.ports(role), unzip_root, log)    # FMI 2.0 or 3.0, by the FMU
        phase = "initialization"
        plant, ctrl = insts["plant"], insts["controller"]
        # One batch per FMU and direction: outputs read, inputs written (value references resolved at load).
        p_out = _FMI2Calls.batch(system.plant.output_vrs)
        c_out = _FMI2Calls.batch(system.controller.output_vrs)
        p_in = _FMI2Calls.batch(system.to_plant.dst_vrs)
        c_in = _FMI2Calls.batch(system.to_controller.dst_vrs)
        p_idx = system.to_controller.src_index       # plant outputs feeding the controller
        c_idx = system.to_plant.src_index            # controller outputs feeding the plant

        for inst in (plant, ctrl):
            inst.set_parameters(parameters.get(inst.name, {}))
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
        rows[0, time_col] = 0.0
        rows[0, p_cols] = y[:]
        rows[0, c_cols] = u[:]
        initialized = True
        phase = "stepping"
        if sigint.hit:
            raise KeyboardInterrupt
        pin_vals = p_in[1]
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
            t_next = (n + 1) * h
            row[time_col] = t_next
            row[p_cols] = y[:]
            row[c_cols] = u[:]
            done = n + 1
            for hook in hooks:
                stop = hook(done, t_next, row)
                if stop:
                    raise _Stopped(stop if isinstance(stop, str) else f"stopped by a step hook at t = {t_next:.6g} s")
            if sigint.hit:
                raise KeyboardInterrupt
    except _Stopped as exc:
        status, reason = "failed", str(exc)
    except FMUError as exc:
        status, reason = "failed", (_interrupted(done * h) + f" ({exc})" if exc.interrupted else str(exc))
        interrupted = exc.interrupted
    except KeyboardInterrupt:
        status, reason = "failed", _interrupted(done * h)
        interrupted = True
    finally:
        sigint.restore()
        for inst in insts.values():
            inst.close()
        _forget_resources(unzip_root)
        shutil.rmtree(unzip_root, ignore_errors=True)
    wall = time.perf_counter() - t0
    kept = rows[: done + 1] if initialized else rows[:0]
    return RunResult({name: kept[:, i].copy() for i, name in enumerate(names)}, status, reason,
                     "" if status == "ok" else phase, done, h, done * h, master, "fmu", wall, log,
                     interrupted=interrupted)


def run_cosim(scenario, step_s=None, master="gauss-seidel", fmu_dir=None, t_end=None, system=None,
              progress=False, divergence_limit_m=DIVERGENCE_LIMIT_M, step_finished=None, controller_params=None):
    """Co-simulate the plant and controller FMUs with a scenario's parameters.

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
        ``step_finished(n, t)`` after every macro step (e.g. to time or cancel
        the loop); returning a one-line reason (str) stops the run as failed,
        None goes on.
    controller_params : dataclass instance, optional
        Parameters of the controller FMU, every field set by name (default
        ``scenario.controller``); e.g. ``scenario.baseline_params()`` with
        ``system=BASELINE_SYSTEM``.

    Returns
    -------
    RunResult
        ``engine`` "fmu"; ``columns`` keyed by RESULT_COLUMNS; ``status`` "ok"
        or "failed" (with a one-line ``reason`` and the ``phase`` it failed
        in); ``columns`` always holds every completed step, including on
        failure: none when instantiation or initialization failed, rows 0 .. n
        when the step from t_n failed, the step that passed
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
    if master not in MASTERS:
        raise ValueError(f"master = {master!r} is not one of {MASTERS}")
    h = check_time("step_s", scenario.step_s if step_s is None else step_s, positive=True)
    t_end = check_time("t_end", scenario.t_end if t_end is None else t_end, positive=False)
    t0 = time.perf_counter()
    try:
        sysd = load_system(system, fmu_dir)
    except FMUError as exc:        # not an FMU at all: its instantiation failed, nothing was instantiated
        return RunResult({name: np.zeros(0) for name in RESULT_COLUMNS}, "failed", str(exc), "instantiation",
                         0, h, 0.0, master, "fmu", time.perf_counter() - t0, [])
    cparams = scenario.controller if controller_params is None else controller_params
    parameters = {"plant": _param_values(scenario.plant), "controller": _param_values(cparams)}
    hooks = [divergence_guard(divergence_limit_m)]
    bar = ProgressBar(_step_count(h, t_end)) if progress else None
    if bar is not None:
        hooks.append(bar)
    if step_finished is not None:
        hooks.append(lambda n, t, row: step_finished(n, t))
    try:
        return co_simulate(sysd, parameters, h, t_end, master, hooks, columns=RESULT_COLUMNS)
    finally:
        if bar is not None:
            bar.close()


def _step_count(h, t_end):
    """Macro steps of a run: time is n * h for n = 0 .. round(t_end / h)."""
    return int(round(t_end / h))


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


class _Stopped(Exception):
    """Internal: a step hook stopped the run; the message is its reason."""
