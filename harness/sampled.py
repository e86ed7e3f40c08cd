"""The co-simulation's sampled-data loop in plain Python, without FMI.

Runs exactly the computation of the two FMUs under the master
(docs/EQUATIONS.md section 7) by calling the same pure classes directly:
the plant's :class:`fmu_plant.vehicle.Vehicle` and
:class:`fmu_controller.discrete.DiscreteController`.  It is the bit-exact
cross-check of the FMU co-simulation and the "no FMI" side of the benchmarks.

Master orders (macro step n, t_n = n h):

* ``gauss-seidel`` (plant first): u_n = g(y_n, xi_n); y_{n+1} = Phi_h(y_n, u_n);
  xi_{n+1} = xi_n + h f(y_n, xi_n).
* ``jacobi``: both step on the values read at t_n, so the controller sees the
  plant one step late: u_n = g(y_{n-1}, xi_n), xi_{n+1} = xi_n + h f(y_{n-1}, xi_n).
"""
import time

import numpy as np

from fmu_controller import ports as controller_ports
from fmu_controller.discrete import DiscreteController
from fmu_plant import ports as plant_ports
from fmu_plant.vehicle import Vehicle
from harness.cosim import MASTERS
from harness.run import RESULT_COLUMNS, RunResult

#: RESULT_COLUMNS is defined in harness.run (next to RunResult) and re-exported here.
__all__ = ["run_sampled", "RESULT_COLUMNS"]


def run_sampled(scenario, step_s, master="gauss-seidel", t_end=None, record=True):
    """Run the sampled-data loop of the co-simulation without FMI.

    Parameters
    ----------
    scenario : harness.scenario.Scenario
    step_s : float
        Communication step h (s).
    master : {"gauss-seidel", "jacobi"}
    t_end : float, optional
        End time (s); default ``scenario.t_end``.
    record : bool
        Keep every step's row (False: only the last, for timing).

    Returns
    -------
    RunResult
        ``engine`` "sampled", ``columns`` keyed by RESULT_COLUMNS.  When the
        loop breaks down (an ArithmeticError or ValueError in a step, e.g.
        ``cos(inf)`` after divergence) the run is "failed" in phase
        "stepping", ``steps``/``t_end`` name the last good step and the rows
        after it are NaN (their times filled in).  There is no divergence
        guard (the FMU master's :func:`harness.cosim.divergence_guard`).
    """
    if master not in MASTERS:
        raise ValueError(f"master = {master!r} is not one of {MASTERS}")
    pp, cp = scenario.plant, scenario.controller
    t_end = scenario.t_end if t_end is None else t_end
    n_steps = int(round(t_end / step_s))
    plant = Vehicle(pp)
    y = plant.outputs
    ctrl = DiscreteController(cp)
    pick = [plant_ports.OUTPUTS.index(n) for n in controller_ports.INPUTS]   # the wiring by name
    sel = (lambda v: tuple(v[i] for i in pick)) if pick != list(range(len(pick))) else (lambda v: v[:len(pick)])
    ctrl.evaluate(sel(y))
    # plant inputs (X, M, T1, T2) from the controller outputs of the same names
    iX, iM, iT1, iT2 = [controller_ports.OUTPUTS.index(n) for n in plant_ports.INPUTS]
    outputs = ctrl.outputs
    # Rows go into a preallocated array, as in the FMU master (no per-step list or dict).
    rows = np.empty((n_steps + 1 if record else 1, len(RESULT_COLUMNS)))
    c = outputs()
    rows[0] = (0.0, *y, *c)
    step, advance, evaluate = plant.step, ctrl.advance, ctrl.evaluate
    gauss_seidel = master == "gauss-seidel"
    t0 = time.perf_counter()
    status, reason, done = "ok", "", n_steps
    for n in range(n_steps):
        try:
            y_next = step(c[iX], c[iM], step_s, c[iT1], c[iT2])   # plant: X, M, T1, T2 held over the step
            advance(step_s)                                  # controller state (discrete.py)
            evaluate(sel(y_next if gauss_seidel else y))     # Jacobi: the plant one step late
            c = outputs()
        except (ArithmeticError, ValueError) as exc:         # the loop has diverged (e.g. cos(inf))
            status, reason, done = "failed", f"{type(exc).__name__} at t = {(n + 1) * step_s:.6g} s: {exc}", n
            if record:
                rows[n + 1:] = np.nan
                rows[n + 1:, 0] = np.arange(n + 1, n_steps + 1) * step_s
            break
        y = y_next
        if record:
            rows[n + 1] = ((n + 1) * step_s, *y, *c)
    wall = time.perf_counter() - t0
    if not record:
        rows[0] = (n_steps * step_s, *y, *ctrl.outputs())
    cols = {name: rows[:, i] for i, name in enumerate(RESULT_COLUMNS)}
    return RunResult(cols, status, reason, "" if status == "ok" else "stepping", done, step_s, done * step_s,
                     master, "sampled", wall)
