"""The co-simulation's sampled-data loop in plain Python, without FMI.

Runs exactly the computation of the two FMUs under the master
(docs/EQUATIONS.md section 7) by calling the same pure classes directly:
the plant's :func:`fmu_plant.dynamics.integrate` and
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
from fmu_controller.params import DIAGNOSTICS, ESTIMATE_OUTPUTS
from fmu_plant import dynamics
from fmu_plant.params import PLANT_OUTPUTS

__all__ = ["run_sampled", "RESULT_COLUMNS", "MASTERS", "law_row"]

MASTERS = ("gauss-seidel", "jacobi")
#: Columns of every results table (co-simulation, sampled loop and CSV files).
RESULT_COLUMNS = ("time",) + PLANT_OUTPUTS + ("X", "M") + DIAGNOSTICS + ESTIMATE_OUTPUTS


def law_row(out, ctrl):
    """Controller outputs in RESULT_COLUMNS order (after the plant outputs)."""
    d = {"s": ctrl.s, "s_dot": out.s_dot, "x_F": out.x_F, "z_F": out.z_F, "theta_F": out.theta_F,
         "c_c": out.c_c, "delta": out.delta, "chi": out.chi, "theta_err": out.e, "theta_rel": out.phi,
         "q_d": out.q_d, "q_d_dot": out.q_d_dot, "sigma": out.sigma, "z1": out.z1, "z2": out.z2,
         "V": out.V, "path_complete": out.path_complete}
    return [out.X, out.M] + [d[k] for k in DIAGNOSTICS] + list(ctrl.theta_hat)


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
    y = (pp.x0, pp.z0, pp.theta0, pp.u0, pp.w0, pp.q0)
    ctrl = DiscreteController(cp)
    out = ctrl.evaluate(y)
    rows = [[0.0, *y, *law_row(out, ctrl)]] if record else []
    t0 = time.perf_counter()
    for n in range(n_steps):
        X, M = out.X, out.M
        if master == "gauss-seidel":
            y = dynamics.integrate(y, X, M, pp, step_s)
            ctrl.advance(step_s)
            out = ctrl.evaluate(y)
        else:
            y_old = y
            y = dynamics.integrate(y, X, M, pp, step_s)
            ctrl.advance(step_s)
            out = ctrl.evaluate(y_old)
        if record:
            rows.append([(n + 1) * step_s, *y, *law_row(out, ctrl)])
    wall = time.perf_counter() - t0
    if not record:
        rows = [[n_steps * step_s, *y, *law_row(out, ctrl)]]
    arr = np.array(rows, dtype=float)
    cols = {name: arr[:, i] for i, name in enumerate(RESULT_COLUMNS)}
    cols["s"] = cols["s"]
    return SampledResult(cols, wall, n_steps)
