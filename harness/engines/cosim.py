"""The fmpy master: an explicit fixed-step co-simulation of any number of FMUs.

Three layers:

* **The system** (:func:`harness.engines.system.load_system`, re-exported here): a system description file
  (``harness/systems/closed_loop.toml``; ``closed_loop_baseline.toml`` puts the
  baseline controller in the controller's place; ``closed_loop_6dof.toml`` the
  6-DOF plant, the heading autopilot and the bottom follower) names the FMUs by
  role, in the Gauss-Seidel order, and the connections between their ports;
  loading it resolves every connection, by port name, through each FMU's
  modelDescription.xml into value references: which outputs feed which inputs.
* **The plain master** (:func:`co_simulate`): instantiate, set parameters,
  initialize, step, record, release.  Time is ``start + n * h`` from an
  integer step count; every get/set is one batched FMI call per FMU,
  direction and port type (Real, Integer, Boolean: docs/EQUATIONS.md 7.1;
  :class:`harness.engines.fmi2._FMI2Calls`, the one place that goes around
  fmpy's public API, and why); every FMI call's status is checked and a failure
  raises :class:`harness.engines.fmi2.FMUError` naming the instance, the function, the time and the
  FMU's own log message; the instances are always ended as the FMI state
  machine allows (terminated and freed; after fmi2Fatal left alone, see
  ``_Instance.close``).  After every macro step the master calls its step
  hooks, ``hook(n, t, row)``; a hook stops the run by returning a reason.
* **run_cosim**: a scenario's parameters through the master, one table per
  role of the scenario's system (:func:`role_parameters`), with the
  divergence guard (:func:`divergence_guard`), the progress bar
  (:class:`ProgressBar`) and the caller's ``step_finished`` as hooks.

Orders (docs/EQUATIONS.md section 7): ``gauss-seidel`` steps the FMUs in the
system file's order, each on the newest outputs of those before it and the
previous step's of those after it (for the default system: the plant first,
its new outputs to the controller before the controller steps); ``jacobi``
steps every FMU on the values exchanged at t_n.  The recorded columns are
:func:`column_names`'s: time, every FMU's outputs, a name already recorded by
an earlier FMU prefixed with the role (``pilot.X``).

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
import ctypes
import math
import shutil
import signal
import sys
import tempfile
import threading
import time

import numpy as np

from auvcore.spec import describe
from harness.engines.fmi2 import FMUError, _FMI2Calls, _Instance  # noqa: F401 (tests patch _Instance.step)
from harness.engines.fmi3 import instance
from harness.engines.run import RESULT_COLUMNS, RunResult
from harness.engines.system import (BASELINE_SYSTEM, DEFAULT_SYSTEM, ROLES, FMUPorts, Link, System,  # noqa: F401
                            SystemDescription, SystemError_, fmu_paths, load_system, read_system, typed_groups)

__all__ = ["run_cosim", "co_simulate", "RunResult", "FMUError", "SystemError_", "SystemDescription", "System",
           "FMUPorts", "Link", "read_system", "load_system", "divergence_guard", "ProgressBar", "DEFAULT_SYSTEM",
           "BASELINE_SYSTEM", "MASTERS", "ROLES", "DIVERGENCE_LIMIT_M", "fmu_paths", "check_time", "column_names",
           "result_columns", "role_parameters", "scenario_system"]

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

def column_names(members):
    """The recorded columns of a system and the column of each FMU output: the naming rule.

    Parameters
    ----------
    members : sequence of (role, outputs)
        Each FMU's role and its output names (model-description order), in the
        system's order.

    Returns
    -------
    columns : tuple of str
        ``"time"``, then every FMU's outputs in the system's order, each FMU's
        in its model description's order.  An output whose name an earlier FMU
        already recorded is recorded as ``"<role>.<name>"`` (the first FMU in
        the file's order keeps the bare name).  The FMU in the role
        ``controller`` records the adaptive controller's output table
        (``fmu_controller.ports.OUTPUTS``) first, then any output of its own
        beyond it: a baseline controller there leaves the estimates it does
        not have as NaN columns, as in every results table so far.  For the
        default two-FMU systems the columns are :data:`harness.engines.run.RESULT_COLUMNS`.
    names : dict
        ``{role: (column name of each output, in the order given)}``.
    """
    from fmu_controller import ports as controller_ports
    columns, names, taken = ["time"], {}, {"time"}
    for role, outputs in members:
        own = tuple(outputs)
        listed = (tuple(controller_ports.OUTPUTS) + tuple(o for o in own if o not in controller_ports.OUTPUTS)
                  if role == "controller" else own)
        col = {}
        for o in listed:
            c = o if o not in taken else f"{role}.{o}"
            if c in taken:
                raise SystemError_(f"output {o!r} of {role}: column {c!r} is taken twice")
            taken.add(c)
            columns.append(c)
            col[o] = c
        names[role] = tuple(col[o] for o in own)
    return tuple(columns), names


def result_columns(system):
    """The columns a run of ``system`` records (:func:`column_names` of its FMUs' outputs)."""
    return column_names([(r, system.ports(r).outputs) for r in system.roles])[0]


def co_simulate(system, parameters, step_s, t_end, master="gauss-seidel", hooks=(), columns=None):
    """Co-simulate a resolved system of any number of FMUs at a fixed communication step.

    Orders (docs/EQUATIONS.md section 7), over the FMUs in the system file's
    order: ``gauss-seidel`` sets each FMU's inputs, steps it and reads its
    outputs before the next FMU is set, so each FMU steps on the newest outputs
    of the FMUs before it (those of t_{n+1}) and on the previous step's of those
    after it (t_n); ``jacobi`` sets every FMU's inputs from the values exchanged
    at t_n, then steps them all, then reads them all.  Initialization follows
    the file's order too: each FMU's inputs fed by FMUs before it are set to
    their initial outputs before it leaves initialization mode; inputs fed by
    FMUs after it keep their start values until the first step.  Every set and
    get is one batched FMI call per FMU, direction and port type (Real, Integer,
    Boolean; none for an FMU with no connected input or no output of a type; an Integer or Boolean input
    batch is set only when a value differs from the one set last, the FMU holding it meanwhile);
    the recorded rows hold every value as a float (a Boolean 1.0/0.0).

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
        The recorded columns, in order: ``"time"``, every output of every FMU
        under its column name (:func:`column_names`), and possibly others,
        which stay NaN.  Default: :func:`result_columns` of the system.

    Returns
    -------
    RunResult
        engine "fmu"; see :func:`run_cosim`.

    Raises
    ------
    ParameterError
        ``step_s`` or ``t_end`` out of bounds.
    SystemError_
        ``columns`` misses time or an output, or names one twice; a parameter
        the FMU does not have.
    """
    if master not in MASTERS:
        raise ValueError(f"master = {master!r} is not one of {MASTERS}")
    h = check_time("step_s", step_s, positive=True)
    t_end = check_time("t_end", t_end, positive=False)
    n_steps = _step_count(h, t_end)
    roles = system.roles
    default, out_cols = column_names([(r, system.ports(r).outputs) for r in roles])
    names = default if columns is None else tuple(columns)
    col_of = {name: i for i, name in enumerate(names)}
    needed = ("time",) + tuple(c for r in roles for c in out_cols[r])
    if len(col_of) != len(names) or not set(needed) <= set(names):
        raise SystemError_(f"{system.source}: the columns must name time and every output of every FMU, "
                           f"each once; outputs {list(needed)}, columns {list(names)}")
    cols = {r: np.array([col_of[c] for c in out_cols[r]], dtype=int) for r in roles}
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
        for role in roles:
            insts[role] = instance(system.ports(role), unzip_root, log)    # FMI 2.0 or 3.0, by the FMU
        phase = "initialization"
        # One batch per FMU, direction and FMI type (Real, Integer, Boolean: EQUATIONS 7.1): outputs read, inputs
        # written (value references resolved at load).  where[r][j]: (the output array, position) of output j.
        # The values of every Real output batch are parts of one ctypes array (``real_out``, in the roles' order),
        # so that a step's Real outputs are recorded with one numpy assignment from its view (``real_view``).
        outs, where = {}, {}
        groups = {r: typed_groups(system.ports(r).output_types) for r in roles}
        n_real = sum(len(pos) for r in roles for kind, pos in groups[r] if kind == "Real")
        real_out = (ctypes.c_double * n_real)()
        real_at = 0
        for r in roles:
            ports = system.ports(r)
            outs[r], where[r] = [], {}
            for kind, pos in groups[r]:
                values = None
                if kind == "Real":
                    values = (ctypes.c_double * len(pos)).from_buffer(real_out, real_at * ctypes.sizeof(ctypes.c_double))
                    real_at += len(pos)
                b = insts[r].batch([ports.output_vrs[j] for j in pos], kind, values)
                outs[r].append((b, pos))
                where[r].update((j, (b[1], i)) for i, j in enumerate(pos))
        # Each input's value comes from its source's output array of the same type (updated in place by every
        # get): ins[r] = ((input batch, ((position, source array, index), ...)), ...).
        # The Real inputs are set at every step; an Integer or Boolean batch (flags, codes, counters) only when one
        # of its values differs from what was set last (an FMU keeps an input's value until it is set again:
        # fewer calls, the same values in the FMU): ``last`` is None for a Real batch, else the values set last.
        ins = {}
        for r in roles:
            inp = system.inputs[r]
            ins[r] = tuple((insts[r].batch([inp.vrs[k] for k in pos], kind),
                            tuple((i, *where[inp.sources[k][0]][inp.sources[k][1]]) for i, k in enumerate(pos)),
                            None if kind == "Real" else [])
                           for kind, pos in typed_groups(inp.types))
        rank = {r: i for i, r in enumerate(roles)}
        for role in roles:
            inst = insts[role]
            inst.set_parameters(parameters.get(role, {}))
            inst.call("setupExperiment", None, 0.0, t_end)
            inst.call("enterInitializationMode")
        for role in roles:                          # in the file's order: earlier FMUs' initial outputs in
            inst, inp = insts[role], system.inputs[role]
            early = [k for k, (src, _) in enumerate(inp.sources) if rank[src] < rank[role]]
            for kind, pos in typed_groups([inp.types[k] for k in early]):
                batch = inst.batch([inp.vrs[early[i]] for i in pos], kind)
                for m, i in enumerate(pos):
                    src, j = inp.sources[early[i]]
                    arr, a = where[src][j]
                    batch[1][m] = arr[a]
                inst.set(batch)
            inst.call("exitInitializationMode")
            for b, _ in outs[role]:
                inst.get(b)
        rows[0, time_col] = 0.0
        for role in roles:
            for b, pos in outs[role]:
                rows[0, cols[role][list(pos)]] = b[1][:]
        initialized = True
        phase = "stepping"
        if sigint.hit:
            raise KeyboardInterrupt
        # The loop's plan: (instance, its input batches with their feeds, its output batches) per FMU, in the
        # file's order; every output array, recorded into its columns with one assignment per step.
        # The Real outputs are recorded from the view of ``real_out`` into their columns (``real_cols``, in the
        # array's order) with one assignment per step; the Integer and Boolean ones (``others``) batch by batch.
        plan = tuple((insts[r], ins[r], tuple(b for b, _ in outs[r])) for r in roles)
        real_view = np.ctypeslib.as_array(real_out) if n_real else None
        real_cols = np.array([c for r in roles for b, pos in outs[r] if b[3] == "Real" for c in cols[r][list(pos)]],
                             dtype=int)
        others = tuple((b[1], cols[r][list(pos)]) for r in roles for b, pos in outs[r] if b[3] != "Real")
        gauss_seidel = master == "gauss-seidel"
        for n in range(n_steps):
            t = n * h                                   # start + n * h, start = 0
            if gauss_seidel:
                for inst, inbs, outbs in plan:
                    for inb, feed, last in inbs:
                        vals = inb[1]
                        for k, src, j in feed:
                            vals[k] = src[j]
                        if last is None:
                            inst.set(inb)
                        elif last != vals[:]:
                            inst.set(inb)
                            last[:] = vals[:]
                    inst.step(t, h)
                    for outb in outbs:
                        inst.get(outb)
            else:
                for inst, inbs, _ in plan:              # every input from the values exchanged at t_n
                    for inb, feed, last in inbs:
                        vals = inb[1]
                        for k, src, j in feed:
                            vals[k] = src[j]
                        if last is None:
                            inst.set(inb)
                        elif last != vals[:]:
                            inst.set(inb)
                            last[:] = vals[:]
                for inst, _, _ in plan:
                    inst.step(t, h)
                for inst, _, outbs in plan:
                    for outb in outbs:
                        inst.get(outb)
            row = rows[n + 1]
            t_next = (n + 1) * h
            row[time_col] = t_next
            if real_view is not None:
                row[real_cols] = real_view
            for vals, where_cols in others:
                row[where_cols] = vals[:]
            done = n + 1
            for hook in hooks:
                stop = hook(done, t_next, row)
                if stop:
                    raise _Stopped(stop if isinstance(stop, str) else f"stopped by a step hook at t = {t_next:.6g} s")
            if sigint.hit:
                raise KeyboardInterrupt
    except _Stopped as exc:                     # a hook's harness.engines.status.Stop names its status (collision)
        status, reason = getattr(exc.args[0], "status", "failed"), str(exc)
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


def scenario_system(scenario, system=None):
    """The system description a run of ``scenario`` uses: ``system`` (a file or a SystemDescription) if given,
    else the scenario's own (``[scenario] system``; default ``harness/systems/closed_loop.toml``)."""
    if isinstance(system, SystemDescription):
        return system
    return read_system(system if system is not None else getattr(scenario, "system", None) or DEFAULT_SYSTEM)


def role_parameters(scenario, desc, controller_params=None):
    """``{role: parameter dataclass instance or None}`` for every FMU of system description ``desc``.

    Each role's parameters are the scenario's table of that role
    (:meth:`harness.scenario.Scenario.params`); ``controller_params`` replaces
    the controller's.  A role the scenario does not have gets its kind's
    defaults; an FMU of no kind this project builds gets None (its own start
    values).  The controller role played by the baseline FMU while the
    scenario's controller is the adaptive one gets ``scenario.baseline_params()``
    (the adaptive/baseline swap).  Raises SystemError_ when a role's parameters
    are not of the class its FMU takes, naming the role and both classes.
    """
    from harness.engines.system import fmu_kind, kind_params
    out = {}
    roles = getattr(scenario, "roles", ROLES)
    for role, f in desc.fmus.items():
        kind = fmu_kind(f)
        cls = kind_params(kind) if kind is not None else None
        if role == "controller" and controller_params is not None:
            p = controller_params
        elif role in roles:
            p = scenario.params(role) if hasattr(scenario, "params") else getattr(scenario, role)
        else:
            p = cls() if cls is not None else None
        if cls is not None and p is not None and not isinstance(p, cls):
            if role == "controller" and kind == "baseline" and hasattr(scenario, "baseline_params"):
                p = scenario.baseline_params()
            else:
                raise SystemError_(f"{desc.source}: {role} is {f}, which takes {cls.__name__}; the scenario "
                                   f"gives {type(p).__name__}")
        out[role] = p
    return out


def run_cosim(scenario, step_s=None, master="gauss-seidel", fmu_dir=None, t_end=None, system=None,
              progress=False, divergence_limit_m=DIVERGENCE_LIMIT_M, step_finished=None, controller_params=None,
              collision="auto"):
    """Co-simulate the FMUs of a scenario's system with the scenario's parameters.

    Parameters
    ----------
    scenario : harness.scenario.Scenario
        Parameters of every FMU (every field is set, so the FMU defaults do not matter).
    step_s : float, optional
        Communication step h (s); default ``scenario.step_s``.
    master : {"gauss-seidel", "jacobi"}
    fmu_dir : path, optional
        Folder holding the FMUs named in the system description (default ``dist``).
    t_end : float, optional
        End time (s); default ``scenario.t_end``.
    system : path or SystemDescription, optional
        System description (default: the scenario's ``[scenario] system``,
        else ``harness/systems/closed_loop.toml``).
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
        ``system=BASELINE_SYSTEM``.  See :func:`role_parameters`.
    collision : {"auto", True, False}
        End the run with status "collision" at the first step whose true altitude is <= 0
        (:func:`harness.engines.status.collision_guard`, EQUATIONS 24.6).  "auto": when the plant's seabed is
        one the scenario states (a profile file or a grid); the built-in bottoms (slope, sine, straight lowered by
        bottom_offset) are the paper scenarios' altimeter geometry, which their starts and the sweep's and the
        region-of-attraction map's offsets are not placed against (their runs are judged on their rows by
        :func:`harness.engines.status.mission_status`).

    Returns
    -------
    RunResult
        ``engine`` "fmu"; ``columns`` keyed by :func:`result_columns` (for the
        two-FMU systems RESULT_COLUMNS); ``status`` "ok"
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
    desc = scenario_system(scenario, system)
    params = role_parameters(scenario, desc, controller_params)
    try:
        sysd = load_system(desc, fmu_dir)
    except FMUError as exc:        # not an FMU at all: its instantiation failed, nothing was instantiated
        cols = RESULT_COLUMNS if set(desc.fmus) == set(ROLES) else ("time",)
        return RunResult({name: np.zeros(0) for name in cols}, "failed", str(exc), "instantiation",
                         0, h, 0.0, master, "fmu", time.perf_counter() - t0, [])
    parameters = {role: _param_values(p) for role, p in params.items() if p is not None}
    columns = result_columns(sysd)
    hooks = [divergence_guard(divergence_limit_m, columns.index("z_F"))] if "z_F" in columns else []
    if collision == "auto":                    # a seabed the scenario states: a profile file or a grid (EQUATIONS 24.6)
        bottom = getattr(getattr(scenario, "plant", None), "bottom", "slope")
        collision = bottom not in ("", "slope", "sine", "straight")
    if collision and "altitude_true" in columns:    # a true altitude <= 0 ends the run: status "collision"
        from harness.engines.status import collision_guard
        pick = [columns.index(c) if c in columns else None for c in ("altitude_true", "x_true", "y", "z_true")]
        hooks.insert(0, collision_guard(*pick))
    bar = ProgressBar(_step_count(h, t_end)) if progress else None
    if bar is not None:
        hooks.append(bar)
    if step_finished is not None:
        hooks.append(lambda n, t, row: step_finished(n, t))
    try:
        return co_simulate(sysd, parameters, h, t_end, master, hooks, columns=columns)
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
