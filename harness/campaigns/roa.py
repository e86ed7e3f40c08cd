"""Region of attraction: a grid of initial offsets, each co-simulated through the FMUs on Dask.

    auvbf roa SCENARIO [--controller adaptive|baseline|both] [--grid SPEC]
                       [--workers W | --scheduler ADDRESS] [--out DIR] [--t-end T] [--step H]
                       [--fmu-dir DIR]

Each grid point is one co-simulation of the real FMUs under the fmpy master
(:func:`harness.engines.cosim.run_cosim`, Gauss-Seidel, the scenario's own step
``step_s`` unless ``--step``), started from the scenario's initial state moved
by the point: plant ``z0 + dz0`` (m), ``theta0 + dtheta0`` (rad) and surge speed
``u0`` (m/s, absolute).  Everything else is the scenario's.  Every point runs
once per controller: ``adaptive`` (the BottomFollowingController FMU with the
scenario's ``[controller]`` table, ``harness/systems/closed_loop.toml``) and
``baseline`` (the BaselineController FMU, ``closed_loop_baseline.toml``, with
``scenario.baseline_params()``); ``--controller both`` (the default) runs both.

Grid: ``--grid`` is a comma-separated list of ``KEY=LO:HI:N`` (N values evenly
spaced from LO to HI, both included; N = 1 needs LO = HI) or ``KEY=VALUE`` (one
value), KEY one of dz0, dtheta0, u0, e.g. ``dz0=-10:10:9,dtheta0=-0.6:0.6:7,u0=0.3:1.0:3``.
A key not given keeps its default: dz0 = -10:10:9 m, dtheta0 = -0.6:0.6:7 rad
(about +-34 deg) and u0 = the scenario's u0 (one value).  An unknown key, a
value that is not a finite number, a count that is not an integer in 1..1000
or LO >= HI with N > 1 is refused (:class:`GridError`, a ValueError, naming the
key, the value and the limit; ``auvbf roa`` prints it on one line and exits 2),
and so is a grid point whose initial state is outside the plant's bounds
(theta0 must stay in [-pi, pi]), before any FMU is built or any run started.

Converged: the run ended with status "ok" and meets the convergence numbers of
docs/EQUATIONS.md section 10 (:func:`harness.campaigns.sweep.convergence`): it stays in
the 0.1 m tube around the virtual target (|x_F|, |z_F| < 0.1 m) after first
entering it, |x_F| and |z_F| stay below 0.05 m over the last quarter of the run
and |u - u_d| < 0.01 m/s at the end.  The rule depends on ``t_end``: a run too
short to reach the tube and the speed is not converged.  A run that fails
(status "failed", an exception in its worker, a dead worker) is a row with its
reason and ``converged = 0``; the map goes on.

Execution as in :mod:`harness.campaigns.sweep`: a Dask ``LocalCluster`` of ``workers``
one-thread worker processes (default: the number of CPUs) or an existing
scheduler at ``scheduler``; the FMUs are built once, before the runs, into
``out_dir/fmus`` unless ``fmu_dir`` is given (then it must hold them, at the
same path on every worker).

Output in ``out_dir`` (default ``out/roa-SCENARIO``): ``roa.csv`` (one row per
run, controllers in the order given, then u0, dz0, dtheta0 ascending; its ``#``
header lines describe every column), ``roa.json`` (scenario, step, t_end, the
grid, per controller the runs, converged count and fraction, failed count and
summed run wall time; the campaign wall time) and ``roa.png`` (one panel per
controller and u0 value, a row of panels per u0: dtheta0 across, dz0 up; a
converged cell green with its settle time, not converged red, failed grey with
a cross; the scenario's own start marked by a star; the converged fraction of
the panel in its title).
"""
import argparse
import dataclasses
import math
import os
import pathlib
import sys
import time

import numpy as np

__all__ = ["run_roa", "add_cli", "parse_grid", "run_cell", "read_roa", "Grid", "GridError", "RoaError", "RoaResult",
           "ROA_COLUMNS", "GRID_KEYS", "DEFAULT_GRID", "CONTROLLERS", "MAX_COUNT"]

#: Controllers a map can run (``--controller both`` = all of them, in this order).
CONTROLLERS = ("adaptive", "baseline")
#: Grid keys, their unit and meaning.
GRID_KEYS = {"dz0": ("m", "initial depth offset, added to the scenario's plant z0 (z down)"),
             "dtheta0": ("rad", "initial pitch offset, added to the scenario's theta0 (nose-down positive)"),
             "u0": ("m/s", "initial surge speed relative to the water (absolute)")}
#: Default axes ``(lo, hi, count)``; u0 defaults to the scenario's value.
DEFAULT_GRID = {"dz0": (-10.0, 10.0, 9), "dtheta0": (-0.6, 0.6, 7)}
#: Largest number of values on one axis.
MAX_COUNT = 1000

#: Columns of roa.csv, in order: (name, unit, description).
ROA_COLUMNS = (("controller", "", "adaptive or baseline"),
               ("dz0", "m", GRID_KEYS["dz0"][1]),
               ("dtheta0", "rad", GRID_KEYS["dtheta0"][1]),
               ("u0", "m/s", GRID_KEYS["u0"][1]),
               ("status", "", "ok, or failed (the co-simulation failed, raised, or its worker died)"),
               ("reason", "", "why the run failed (empty when ok)"),
               ("t_reached_s", "s", "simulated time reached"),
               ("converged", "1", "1 if status ok and the run meets docs/EQUATIONS.md section 10: stays in the "
                                  "0.1 m tube after first entering it, last-quarter |x_F|, |z_F| < 0.05 m, "
                                  "|u - u_d| < 0.01 m/s at the end; else 0"),
               ("settle_time_s", "s", "time after which |x_F| and |z_F| stay below 0.1 m (empty: never)"),
               ("last_quarter_max_abs_z_F", "m", "largest |z_F| over the last quarter of the run"),
               ("max_abs_M", "N.m", "peak |M| commanded by the controller"),
               ("wall_s", "s", "wall time of the run in its worker (timing; varies between runs)"))


class RoaError(ValueError):
    """An argument of a map that cannot be used (``auvbf roa`` prints it on one line and exits 2)."""


class GridError(RoaError):
    """A grid specification or grid point that cannot be used; the message names the key and the value."""


@dataclasses.dataclass(frozen=True)
class Grid:
    """The initial offsets of a map: ascending tuples of floats per axis, and the spec they came from."""

    dz0: tuple
    dtheta0: tuple
    u0: tuple
    spec: str

    @property
    def size(self):
        return len(self.dz0) * len(self.dtheta0) * len(self.u0)

    def points(self):
        """Every ``(dz0, dtheta0, u0)``, u0 slowest, dtheta0 fastest."""
        return [(dz, dth, u) for u in self.u0 for dz in self.dz0 for dth in self.dtheta0]

    def as_dict(self):
        return {"spec": self.spec, "size": self.size,
                **{k: {"unit": GRID_KEYS[k][0], "values": list(getattr(self, k))} for k in GRID_KEYS}}


@dataclasses.dataclass
class RoaResult:
    """What :func:`run_roa` returns: one dict per run (roa.csv's rows) and the map's facts."""

    rows: list
    fractions: dict          # controller -> converged runs / runs
    out_dir: pathlib.Path
    wall_s: float
    figures: list
    grid: Grid = None
    counts: dict = None      # controller -> {"runs", "converged", "failed"}


# --------------------------------------------------------------------------- grid
def _axis(lo, hi, n):
    """``n`` values evenly spaced from ``lo`` to ``hi``, rounded to 12 significant digits (0.4, not 0.39999...)."""
    return tuple(float(f"{v:.12g}") for v in np.linspace(lo, hi, n)) if n > 1 else (float(lo),)


def _number(key, text):
    try:
        v = float(text)
    except ValueError:
        raise GridError(f"grid {key}: {text.strip()!r} is not a number") from None
    if not math.isfinite(v):
        raise GridError(f"grid {key}: {text.strip()!r} must be a finite number")
    return v


def _parse_axis(key, text):
    parts = text.split(":")
    if len(parts) == 1:
        return (_number(key, parts[0]),)
    if len(parts) != 3:
        raise GridError(f"grid {key}={text!r}: write {key}=LO:HI:N or {key}=VALUE")
    lo, hi = _number(key, parts[0]), _number(key, parts[1])
    try:
        n = int(parts[2])
    except ValueError:
        raise GridError(f"grid {key}: count {parts[2].strip()!r} is not an integer (limit: 1..{MAX_COUNT})") from None
    if not 1 <= n <= MAX_COUNT:
        raise GridError(f"grid {key}: count {n} must be >= 1 and <= {MAX_COUNT}")
    if n == 1 and lo != hi:
        raise GridError(f"grid {key}: count 1 needs LO = HI, got {lo:g}:{hi:g}; write {key}=VALUE for one value")
    if n > 1 and not lo < hi:
        raise GridError(f"grid {key}: LO {lo:g} must be < HI {hi:g} with count {n}")
    return _axis(lo, hi, n)


def _check_values(key, values):
    try:
        vals = [float(v) for v in values]
    except (TypeError, ValueError):
        raise GridError(f"grid {key}: {values!r} is not a list of numbers") from None
    if not vals:
        raise GridError(f"grid {key}: no value (count 0; the limit is >= 1)")
    bad = [v for v in vals if not math.isfinite(v)]
    if bad:
        raise GridError(f"grid {key}: {bad[0]!r} must be a finite number")
    if len(set(vals)) != len(vals):
        raise GridError(f"grid {key}: values {vals} repeat a value")
    return tuple(sorted(vals))


def parse_grid(spec=None, scenario=None):
    """The :class:`Grid` of ``spec``: None (the default), a ``--grid`` string, or a mapping.

    A mapping gives each key a sequence of values (or one number).  Keys not
    given keep their defaults (:data:`DEFAULT_GRID`; u0: ``scenario.plant.u0``,
    0.3 m/s without a scenario).  Raises :class:`GridError`.
    """
    axes = {}
    if spec is None:
        text = ""
    elif isinstance(spec, str):
        text = spec.strip()
        if not text:
            raise GridError("grid: empty specification; write e.g. dz0=-10:10:9,dtheta0=-0.6:0.6:7")
        for item in text.split(","):
            key, sep, val = item.partition("=")
            key = key.strip()
            if not sep:
                raise GridError(f"grid item {item.strip()!r}: write KEY=LO:HI:N or KEY=VALUE, KEY one of "
                                f"{', '.join(GRID_KEYS)}")
            if key not in GRID_KEYS:
                raise GridError(f"grid: unknown key {key!r} (in {item.strip()!r}); known: {', '.join(GRID_KEYS)}")
            if key in axes:
                raise GridError(f"grid: key {key!r} given twice")
            axes[key] = _parse_axis(key, val)
    elif isinstance(spec, dict):
        for key, values in spec.items():
            if key not in GRID_KEYS:
                raise GridError(f"grid: unknown key {key!r}; known: {', '.join(GRID_KEYS)}")
            if isinstance(values, (int, float)) and not isinstance(values, bool):
                values = (values,)
            axes[key] = _check_values(key, values)
        text = ",".join(f"{k}=" + ";".join(f"{v:g}" for v in axes[k]) for k in GRID_KEYS if k in axes)
    else:
        raise GridError(f"grid: {spec!r} is not a specification string or a mapping")
    for key, (lo, hi, n) in DEFAULT_GRID.items():
        axes.setdefault(key, _axis(lo, hi, n))
    axes.setdefault("u0", (float(scenario.plant.u0) if scenario is not None else 0.3,))
    return Grid(spec=text, **axes)


def _point_scenario(scenario, dz0, dtheta0, u0):
    """The scenario started from one grid point (the plant's bounds checked)."""
    from auvcore.spec import ParameterError
    pp = scenario.plant
    try:
        return scenario.replace(plant={"z0": pp.z0 + dz0, "theta0": pp.theta0 + dtheta0, "u0": u0})
    except ParameterError as exc:
        raise GridError(f"grid point dz0 = {dz0:g} m, dtheta0 = {dtheta0:g} rad, u0 = {u0:g} m/s: "
                        f"{' '.join(str(exc).split())}") from None


# --------------------------------------------------------------------------- one run
def run_cell(task):
    """One grid point with one controller, in a worker process: the co-simulation and its row.

    ``task`` holds ``controller``, ``dz0``, ``dtheta0``, ``u0``, ``scenario`` (already
    started from the point), ``fmu_dir``, ``step_s`` and ``t_end``.  Never raises:
    an exception becomes the row's reason (status "failed", converged 0).
    """
    row = {"controller": task["controller"], "dz0": task["dz0"], "dtheta0": task["dtheta0"], "u0": task["u0"],
           "status": "failed", "reason": "", "t_reached_s": 0.0, "converged": 0, "settle_time_s": None,
           "last_quarter_max_abs_z_F": None, "max_abs_M": None}
    t0 = time.perf_counter()
    try:
        from harness.campaigns.compare import controller_systems
        from harness.engines.cosim import run_cosim
        from harness.outputs.metrics import summarize
        from harness.campaigns.sweep import convergence
        sc = task["scenario"]
        if task["controller"] == "baseline":        # the baseline FMU in the controller's role of the same system
            bp = sc.baseline_params()
            r = run_cosim(sc, task["step_s"], "gauss-seidel", fmu_dir=task["fmu_dir"], t_end=task["t_end"],
                          system=controller_systems(sc)[1], controller_params=bp)
            u_d = bp.u_d
        else:
            r = run_cosim(sc, task["step_s"], "gauss-seidel", fmu_dir=task["fmu_dir"], t_end=task["t_end"])
            u_d = sc.controller.u_d
        row["status"], row["reason"], row["t_reached_s"] = r.status, " ".join(r.reason.split()), float(r.t_end)
        if len(r.columns["time"]):
            s = summarize(r.columns, u_d)
            c = convergence(r.columns, u_d)
            row.update({k: s.get(k) for k in ("settle_time_s", "last_quarter_max_abs_z_F", "max_abs_M")})
            row["converged"] = 1 if (c["converged"] and r.status == "ok") else 0
    except Exception as exc:  # a run's failure is data: record it, the map goes on
        row["status"], row["reason"] = "failed", " ".join(f"{type(exc).__name__}: {exc}".split())
        row["converged"] = 0
    row["wall_s"] = time.perf_counter() - t0
    return row


# --------------------------------------------------------------------------- the map
def _controllers(controllers):
    if isinstance(controllers, str):
        controllers = CONTROLLERS if controllers == "both" else (controllers,)
    controllers = tuple(controllers)
    if not controllers:
        raise RoaError("controllers: none given")
    for c in controllers:
        if c not in CONTROLLERS:
            raise RoaError(f"controller = {c!r} is not one of {CONTROLLERS} (or 'both')")
    if len(set(controllers)) != len(controllers):
        raise RoaError(f"controllers {controllers} repeat a controller")
    return controllers


def _needed_fmus(fmu_dir, controllers, scenario=None):
    from harness.campaigns.compare import controller_systems
    from harness.fmubuild import FMU_KINDS
    d = pathlib.Path(fmu_dir)
    if scenario is not None:                      # every FMU of the scenario's system, each controller in its role
        systems = controller_systems(scenario)
        files = dict.fromkeys(f for c in controllers for f in systems[CONTROLLERS.index(c)].fmus.values())
        missing = [str(d / f) for f in files if not (d / f).exists()]
    else:
        kinds = ["plant"] + ["controller" if c == "adaptive" else "baseline" for c in controllers]
        missing = [str(d / FMU_KINDS[k]) for k in kinds if not (d / FMU_KINDS[k]).exists()]
    if missing:
        raise FileNotFoundError(f"FMU folder {d}: missing {', '.join(missing)}; run 'auvbf build --out {d}' "
                                "or leave out --fmu-dir")


def run_roa(scenario, controllers=CONTROLLERS, grid=None, workers=None, scheduler=None, out_dir=None, fmu_dir=None,
            t_end=None, step_s=None, progress=True, plots=True, resume=False, recycle_every=None):
    """Map the region of attraction of ``scenario`` over a grid of initial offsets, on Dask.

    Parameters
    ----------
    scenario : harness.scenario.Scenario or str
        The scenario (a name or a .toml file is loaded).
    controllers : sequence of {"adaptive", "baseline"} or "both"
    grid : None, str or mapping
        See :func:`parse_grid`; None is the default grid.
    workers : int, optional
        Worker processes of a local Dask cluster (default: the number of CPUs).
    scheduler : str, optional
        Address of an existing Dask scheduler; excludes ``workers``.
    out_dir : path, optional
        Folder for roa.csv, roa.json and roa.png (default ``out/roa-SCENARIO``).
    fmu_dir : path, optional
        Folder with the FMUs, reachable by every worker; default: built into ``out_dir/fmus``.
    t_end : float, optional
        Simulated time of each run (s); default the scenario's.
    step_s : float, optional
        Communication step (s); default the scenario's.
    progress : bool
        Show a progress bar (tqdm) while the runs complete.
    plots : bool
        Draw roa.png.

    Returns
    -------
    RoaResult

    Raises
    ------
    RoaError (GridError), ParameterError, ScenarioError, ProfileError, FileNotFoundError
        Bad input, before any FMU is built or any run started.
    """
    from harness.cli import check_inputs
    from harness.engines.cosim import check_time
    from harness.scenario import load_scenario
    from harness.campaigns.sweep import campaign_fmu_dir, map_on_dask
    if workers is not None and scheduler is not None:
        raise RoaError("give workers or scheduler, not both")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise RoaError(f"workers = {workers!r} must be an integer >= 1")
    if isinstance(scenario, (str, os.PathLike)):
        scenario = load_scenario(scenario)
    controllers = _controllers(controllers)
    try:
        from harness.campaigns.compare import controller_systems
        controller_systems(scenario)              # the controller role is the adaptive FMU, to swap for the baseline
    except ValueError as exc:
        raise RoaError(str(exc)) from None
    for c in controllers:
        h = check_inputs(scenario, step_s, c)
    t_end = check_time("t_end", scenario.t_end if t_end is None else t_end, positive=False)
    g = grid if isinstance(grid, Grid) else parse_grid(grid, scenario)
    starts = {p: _point_scenario(scenario, *p) for p in g.points()}    # every point checked before any run
    out = pathlib.Path(out_dir if out_dir is not None else f"out/roa-{scenario.name}")
    if fmu_dir is not None:
        _needed_fmus(fmu_dir, controllers, scenario)
    from harness.outputs.results import check_output_dir
    check_output_dir(out)                     # refused before any run (a file, a read-only folder)
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    fmu_dir = campaign_fmu_dir(out, fmu_dir)
    tasks = [{"index": i, "controller": c, "dz0": p[0], "dtheta0": p[1], "u0": p[2], "scenario": starts[p],
              "fmu_dir": fmu_dir, "step_s": h, "t_end": t_end}
             for i, (c, p) in enumerate((c, p) for c in controllers for p in g.points())]
    if workers is None and scheduler is None:
        workers = os.cpu_count() or 1
    from concurrent.futures import CancelledError
    from dask.distributed import KilledWorker

    def failed_row(task, exc):          # the worker died or was lost
        return {**{n: None for n, _, _ in ROA_COLUMNS}, **{k: task[k] for k in ("controller", "dz0", "dtheta0", "u0")},
                "status": "failed", "reason": " ".join(f"{type(exc).__name__}: {exc}".split()),
                "t_reached_s": 0.0, "converged": 0}
    stamp = time.time_ns()
    from harness.campaigns.sweep import Journal, _source_digest
    journal = Journal(out / "roa.journal", {"command": "roa", "scenario": scenario.name,
                                            "source": _source_digest(scenario), "controllers": list(controllers),
                                            "grid": g.as_dict(), "step_s": h, "t_end_s": t_end})
    done = journal.read() if resume else {}
    journal.start(keep=resume)
    try:
        ordered, n_workers, compute_s = map_on_dask(
            run_cell, tasks, lambda task: f"auvbf-roa-{task['index']}-{stamp}", failed_row, workers, scheduler,
            errors=(KilledWorker, CancelledError, OSError, TimeoutError),
            desc=f"roa {scenario.name}" if progress else None, journal=journal, done=done,
            recycle_every=recycle_every)
    finally:
        journal.close()
    counts, fractions = {}, {}
    for c in controllers:
        mine = [r for r in ordered if r["controller"] == c]
        conv = sum(1 for r in mine if r["converged"] == 1)
        counts[c] = {"runs": len(mine), "converged": conv, "failed": sum(1 for r in mine if r["status"] != "ok"),
                     "run_wall_s": sum(r["wall_s"] or 0.0 for r in mine)}
        fractions[c] = conv / len(mine)
    write_roa_csv(out / "roa.csv", ordered, scenario.name, g, h, t_end)
    from harness.outputs.results import write_json

    def report(figures, wall):
        return write_json(out / "roa.json", {
            "scenario": scenario.name, "source": scenario.source, "master": "gauss-seidel", "step_s": h,
            "t_end_s": t_end, "grid": g.as_dict(), "controllers": list(controllers),
            "per_controller": {c: {**counts[c], "converged_fraction": fractions[c]} for c in controllers},
            "base_initial_state": {"z0": scenario.plant.z0, "theta0": scenario.plant.theta0,
                                   "u0": scenario.plant.u0},
            "workers": workers, "scheduler": scheduler, "workers_seen": n_workers, "fmu_dir": fmu_dir,
            "wall_s": wall, "compute_s": compute_s, "figures": [p.name for p in figures],
            "roa_csv": roa_csv_metadata(scenario.name, g, h, t_end),
            "criterion": "status ok and docs/EQUATIONS.md section 10 (harness.campaigns.sweep.convergence): stays in "
                         "the 0.1 m tube after first entry, last-quarter |x_F|, |z_F| < 0.05 m, "
                         "|u - u_d| < 0.01 m/s at the end"})

    report([], time.perf_counter() - t_start)          # the numbers are safe before the figure
    figures = [plot_roa(ordered, out / "roa.png", scenario, g, controllers, h, t_end)] if plots else []
    wall = time.perf_counter() - t_start
    report(figures, wall)
    return RoaResult(ordered, fractions, out, wall, figures, g, counts)


# --------------------------------------------------------------------------- files
def _roa_title(scenario_name, grid, step_s, t_end):
    return (f"auvbf roa {scenario_name}: grid {len(grid.dz0)} dz0 x {len(grid.dtheta0)} dtheta0 x "
            f"{len(grid.u0)} u0, h = {step_s:g} s, gauss-seidel, t_end = {t_end:g} s")


def roa_csv_metadata(scenario_name, grid, step_s, t_end):
    """The title of roa.csv and the unit and meaning of each column (kept in roa.json)."""
    from harness.outputs.results import rows_csv_metadata
    return rows_csv_metadata(_roa_title(scenario_name, grid, step_s, t_end), ROA_COLUMNS)


def write_roa_csv(path, rows, scenario_name, grid, step_s, t_end):
    """roa.csv: a plain CSV, the header then one row per run (its columns described in roa.json)."""
    from harness.outputs.results import write_rows_csv
    return write_rows_csv(path, _roa_title(scenario_name, grid, step_s, t_end), ROA_COLUMNS, rows)


def read_roa(path):
    """Rows of a roa.csv as dicts (numbers as floats, empty cells as None; controller, status, reason as text)."""
    from harness.outputs.results import read_rows_csv
    return read_rows_csv(path, text=("controller", "status", "reason"))


# --------------------------------------------------------------------------- figure
def _edges(values):
    v = np.asarray(values, dtype=float)
    if len(v) == 1:
        half = max(abs(v[0]) * 0.1, 0.5)
        return np.array([v[0] - half, v[0] + half])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])


def plot_roa(rows, path, scenario, grid, controllers, step_s, t_end):
    """roa.png: a panel per (u0, controller), dtheta0 across and dz0 up; returns its path."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch
    nu, nc = len(grid.u0), len(controllers)
    ni, nj = len(grid.dz0), len(grid.dtheta0)
    fig, axes = plt.subplots(nu, nc, figsize=(4.6 * nc + 0.4, 3.9 * nu + 0.9), squeeze=False)
    cmap = ListedColormap(["tab:red", "tab:green", "0.75"])       # 0 not converged, 1 converged, 2 failed
    xe, ye = _edges(grid.dtheta0), _edges(grid.dz0)
    index = {(r["controller"], r["u0"], r["dz0"], r["dtheta0"]): r for r in rows}
    annotate = ni * nj <= 150
    for a, u0 in enumerate(grid.u0):
        for b, c in enumerate(controllers):
            ax = axes[a][b]
            cells = np.zeros((ni, nj))
            n_conv = n_fail = 0
            for i, dz in enumerate(grid.dz0):
                for j, dth in enumerate(grid.dtheta0):
                    r = index[(c, u0, dz, dth)]
                    if r["status"] != "ok":
                        cells[i, j] = 2
                        n_fail += 1
                        ax.plot(dth, dz, marker="x", color="k", ms=7, mew=1.5)
                    elif r["converged"] == 1:
                        cells[i, j] = 1
                        n_conv += 1
                        if annotate and r["settle_time_s"] is not None:
                            ax.text(dth, dz, f"{r['settle_time_s']:.0f}", ha="center", va="center", fontsize=6.5,
                                    color="white")
            ax.pcolormesh(xe, ye, cells, cmap=cmap, vmin=-0.5, vmax=2.5, edgecolors="white", linewidth=0.6,
                          zorder=0)
            if xe[0] <= 0.0 <= xe[-1] and ye[0] <= 0.0 <= ye[-1] and math.isclose(u0, scenario.plant.u0):
                ax.plot(0.0, 0.0, marker="*", color="k", ms=9, mfc="yellow", zorder=3)
            n = ni * nj
            ax.set_title(f"{c}, u0 = {u0:g} m/s: {n_conv}/{n} converged ({100 * n_conv / n:.0f} %)"
                         + (f", {n_fail} failed" if n_fail else ""), fontsize=9)
            ax.set_xlabel("dtheta0 (rad, added to theta0)")
            ax.set_ylabel("dz0 (m, added to z0)")
            ax.set_xlim(xe[0], xe[-1])
            ax.set_ylim(ye[0], ye[-1])
    handles = [Patch(color="tab:green", label="converged (settle time, s)"), Patch(color="tab:red",
               label="not converged"), Patch(color="0.75", label="failed (x)")]
    fig.legend(handles=handles, loc="lower center", ncol=3, fontsize=8, frameon=False)
    fig.suptitle(f"region of attraction, {scenario.name}: z0 = {scenario.plant.z0:g} m + dz0, "
                 f"theta0 = {scenario.plant.theta0:.4g} rad + dtheta0 (star: the scenario's start); "
                 f"h = {step_s:g} s, t_end = {t_end:g} s", fontsize=9)
    fig.tight_layout(rect=(0, 0.05, 1, 0.96))
    path = pathlib.Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


# --------------------------------------------------------------------------- CLI
def _cmd_roa(args):
    from harness.scenario import load_scenario
    sc = load_scenario(args.scenario)
    out = args.out or f"out/roa-{sc.name}"
    try:
        grid = parse_grid(args.grid, sc)
        res = run_roa(sc, controllers=args.controller, grid=grid, workers=args.workers, scheduler=args.scheduler,
                      out_dir=out, fmu_dir=args.fmu_dir, t_end=args.t_end, step_s=args.step,
                      progress=sys.stderr.isatty(), resume=args.resume, recycle_every=args.recycle_every or None)
    except (RoaError, ValueError) as exc:
        if isinstance(exc, ValueError) and not isinstance(exc, RoaError) and "--resume" not in str(exc):
            raise
        print(f"auvbf: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"auvbf: roa {sc.name} interrupted; the runs done are in {out}/roa.journal: take it up with the same "
              "command and --resume", file=sys.stderr)
        return 130
    g = res.grid
    print(f"{sc.name}: {len(res.rows)} runs ({len(g.dz0)} dz0 x {len(g.dtheta0)} dtheta0 x {len(g.u0)} u0 x "
          f"{len(res.fractions)} controller{'s' if len(res.fractions) > 1 else ''}) in {res.wall_s:.1f} s wall")
    for c, frac in res.fractions.items():
        k = res.counts[c]
        print(f"  {c}: {k['converged']}/{k['runs']} converged ({100 * frac:.1f} %), {k['failed']} failed")
    print(f"  wrote {out}/roa.csv, roa.json" + (", roa.png" if res.figures else ""))
    return 0 if any(r["status"] == "ok" for r in res.rows) else 1


def add_cli(subparsers):
    """Register ``auvbf roa``."""
    from harness.campaigns.sweep import RECYCLE_EVERY
    p = subparsers.add_parser("roa", help="region of attraction: a grid of initial offsets on Dask",
                              description=__doc__.split("\n\n")[1],
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("scenario", help="slope, sine, ... or a scenario .toml file")
    p.add_argument("--controller", choices=CONTROLLERS + ("both",), default="both",
                   help="which controller(s) to map (default: both)")
    p.add_argument("--grid", default=None, metavar="SPEC",
                   help="e.g. dz0=-10:10:9,dtheta0=-0.6:0.6:7[,u0=0.3:1.0:3] (KEY=LO:HI:N or KEY=VALUE; "
                        "default dz0=-10:10:9, dtheta0=-0.6:0.6:7, u0 = the scenario's)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--workers", type=int, default=None, metavar="W",
                   help="local Dask worker processes (default: CPUs)")
    g.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="address of a running Dask scheduler, tcp://host:port")
    p.add_argument("--out", default=None, metavar="DIR", help="output folder (default out/roa-SCENARIO)")
    p.add_argument("--t-end", type=float, default=None, metavar="T",
                   help="simulated time per run (s; default: the scenario's)")
    p.add_argument("--step", type=float, default=None, metavar="H",
                   help="communication step h (s; default: the scenario's)")
    p.add_argument("--fmu-dir", default=None, metavar="DIR",
                   help="folder with the FMUs, seen by every worker (default: built into OUT/fmus)")
    p.add_argument("--resume", action="store_true", help="take up a stopped map in OUT: run only the cells its "
                   "roa.journal does not record (same scenario, controllers, grid, step, t_end)")
    p.add_argument("--recycle-every", type=int, default=RECYCLE_EVERY,
                   help=f"restart the workers after this many runs each (0: never; default {RECYCLE_EVERY})")
    p.set_defaults(func=_cmd_roa)
    return p
