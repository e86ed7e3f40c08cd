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

from fmu_controller.discrete import DiscreteController
from fmu_controller.params import CONTROLLER_INPUTS, DIAGNOSTICS, ESTIMATE_OUTPUTS
from fmu_plant.vehicle import Vehicle
from fmu_plant.params import PLANT_ALL_OUTPUTS

__all__ = ["run_sampled", "RESULT_COLUMNS", "MASTERS", "law_row"]

MASTERS = ("gauss-seidel", "jacobi")
#: Columns of every results table (co-simulation, sampled loop and CSV files).
RESULT_COLUMNS = ("time",) + PLANT_ALL_OUTPUTS + ("X", "M") + DIAGNOSTICS + ESTIMATE_OUTPUTS


def law_row(out, ctrl):
    """Controller outputs in RESULT_COLUMNS order (after the plant outputs), as a list."""
    return [out.X, out.M, ctrl.s, out.s_dot, out.x_F, out.z_F, out.theta_F, out.c_c, out.delta, out.chi,
            out.e, out.phi, out.q_d, out.q_d_dot, out.sigma, out.z1, out.z2, out.V, out.path_complete,
            *ctrl.theta_hat]


# law_row lists the diagnostics by hand (no per-step dict); it must follow DIAGNOSTICS.
assert DIAGNOSTICS == ("s", "s_dot", "x_F", "z_F", "theta_F", "c_c", "delta", "chi", "theta_err",
                       "theta_rel", "q_d", "q_d_dot", "sigma", "z1", "z2", "V", "path_complete"), DIAGNOSTICS


class SampledResult:
    """Result of :func:`run_sampled`: ``columns`` maps RESULT_COLUMNS to arrays."""

    def __init__(self, columns, wall_s, steps, status="ok", reason=""):
        self.columns = columns
        self.wall_s = wall_s
        self.steps = steps
        self.status = status
        self.reason = reason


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
    """
    if master not in MASTERS:
        raise ValueError(f"master = {master!r} is not one of {MASTERS}")
    pp, cp = scenario.plant, scenario.controller
    t_end = scenario.t_end if t_end is None else t_end
    n_steps = int(round(t_end / step_s))
    plant = Vehicle(pp)
    y = plant.outputs
    ctrl = DiscreteController(cp)
    pick = [PLANT_ALL_OUTPUTS.index(n) for n in CONTROLLER_INPUTS]   # the wiring by name
    sel = (lambda v: tuple(v[i] for i in pick)) if pick != list(range(len(pick))) else (lambda v: v[:len(pick)])
    out = ctrl.evaluate(sel(y))
    # Rows go into a preallocated array, as in the FMU master (no per-step list or dict).
    rows = np.empty((n_steps + 1 if record else 1, len(RESULT_COLUMNS)))
    rows[0] = (0.0, *y, *law_row(out, ctrl))
    step, advance, evaluate = plant.step, ctrl.advance, ctrl.evaluate
    gauss_seidel = master == "gauss-seidel"
    t0 = time.perf_counter()
    status, reason = "ok", ""
    for n in range(n_steps):
        try:
            y_next = step(out.X, out.M, step_s)              # plant: X, M held over the step
            advance(step_s)                                  # controller state: explicit Euler
            out = evaluate(sel(y_next if gauss_seidel else y))   # Jacobi: the plant one step late
        except (ArithmeticError, ValueError) as exc:         # the loop has diverged (e.g. cos(inf))
            status, reason = "failed", f"{type(exc).__name__} at t = {(n + 1) * step_s:.6g} s: {exc}"
            if record:
                rows[n + 1:] = np.nan
                rows[n + 1:, 0] = np.arange(n + 1, n_steps + 1) * step_s
            break
        y = y_next
        if record:
            rows[n + 1] = ((n + 1) * step_s, *y, *law_row(out, ctrl))
    wall = time.perf_counter() - t0
    if not record:
        rows[0] = (n_steps * step_s, *y, *law_row(out, ctrl))
    cols = {name: rows[:, i] for i, name in enumerate(RESULT_COLUMNS)}
    return SampledResult(cols, wall, n_steps, status, reason)
