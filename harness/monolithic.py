"""Monolithic reference integration of the closed loop (issue: accuracy oracle).

The whole loop, plant states (6), virtual-target abscissa s (1) and the 13
parameter estimates, is one ODE integrated by scipy's ``solve_ivp`` at tight
tolerance.  The right-hand side calls the same pure functions the FMUs call
(:func:`fmu_plant.dynamics.derivatives`, :func:`fmu_controller.law.evaluate`):
there is no second copy of the equations.
"""
import dataclasses
import math
import time

import numpy as np
from scipy.integrate import solve_ivp

from fmu_controller import law
from fmu_controller.params import THETA_NAMES
from auvcore.paths import make_path
from fmu_plant import dynamics

__all__ = ["closed_loop_rhs", "simulate_monolithic", "true_theta", "lyapunov_V3",
           "lyapunov_V3_dot_formula", "controller_path", "MonolithicResult"]

N_PLANT = 6
N_STATE = 6 + 1 + len(THETA_NAMES)


def controller_path(cp):
    """The path object the controller uses for parameters ``cp``."""
    return make_path(cp.path, cp.altitude, cp.path_smoothing, cp.sine_end)


def true_theta(pp):
    """The plant's true values of the 13 adapted parameters (THETA_NAMES order)."""
    return tuple(getattr(pp, n) for n in THETA_NAMES)


def closed_loop_rhs(pp, cp, path):
    """Return ``f(t, y) -> dy/dt`` of the continuous closed loop."""
    def f(t, y):
        meas = (y[0], y[1], y[2], y[3], y[4], y[5])
        out = law.evaluate(meas, y[6], y[7:], cp, path)
        d = dynamics.derivatives(meas, out.X, out.M, pp)
        return (*d, out.s_dot, *out.theta_hat_dot)
    return f


def initial_state(pp, cp):
    """Initial closed-loop state: plant initial state, s0 and the initial estimates."""
    return np.array([pp.x0, pp.z0, pp.theta0, pp.u0, pp.w0, pp.q0, cp.s0, *cp.theta_hat0()], dtype=float)


@dataclasses.dataclass
class MonolithicResult:
    """Dense samples of a monolithic run; columns as in the co-simulation results."""

    t: np.ndarray
    y: np.ndarray
    columns: dict
    wall_s: float
    nfev: int
    status: str
    message: str


def _diagnostics(t, y, pp, cp, path):
    cols = {k: np.empty(len(t)) for k in ("X", "M", "s_dot", "x_F", "z_F", "theta_F", "c_c", "delta",
                                          "chi", "theta_err", "theta_rel", "q_d", "q_d_dot", "sigma",
                                          "z1", "z2", "V", "V3", "path_complete")}
    for j in range(len(t)):
        yj = y[:, j]
        out = law.evaluate(tuple(yj[:6]), yj[6], tuple(yj[7:]), cp, path)
        for k, v in (("X", out.X), ("M", out.M), ("s_dot", out.s_dot), ("x_F", out.x_F),
                     ("z_F", out.z_F), ("theta_F", out.theta_F), ("c_c", out.c_c), ("delta", out.delta),
                     ("chi", out.chi), ("theta_err", out.theta_err), ("theta_rel", out.theta_rel), ("q_d", out.q_d),
                     ("q_d_dot", out.q_d_dot), ("sigma", out.sigma), ("z1", out.z1), ("z2", out.z2),
                     ("V", out.V), ("path_complete", out.path_complete)):
            cols[k][j] = v
        cols["V3"][j] = lyapunov_V3(out, yj[7:], pp, cp)
    return cols


def simulate_monolithic(pp, cp, t_end, dt_out=0.05, rtol=1e-8, atol=1e-9, method="DOP853",
                        max_step=0.05):
    """Integrate the continuous closed loop from t = 0 to t_end.

    Parameters
    ----------
    pp : PlantParams
    cp : ControllerParams
    t_end : float
        End time (s).
    dt_out : float
        Output sample interval (s); samples at ``n * dt_out``.
    rtol, atol : float
        solve_ivp tolerances.
    method : str
        solve_ivp method.
    max_step : float
        Largest integrator step (s), so that the transient is resolved.

    Returns
    -------
    MonolithicResult
        ``columns`` holds every plant state, ``s``, the estimates ``<name>_hat`` and
        the law's diagnostics, plus the true Lyapunov function ``V3``.
    """
    path = controller_path(cp)
    f = closed_loop_rhs(pp, cp, path)
    n_out = int(round(t_end / dt_out))
    t_eval = np.array([i * dt_out for i in range(n_out + 1)])
    t0 = time.perf_counter()
    sol = solve_ivp(f, (0.0, t_eval[-1]), initial_state(pp, cp), method=method, t_eval=t_eval,
                    rtol=rtol, atol=atol, max_step=max_step)
    wall = time.perf_counter() - t0
    cols = {"time": sol.t}
    for i, n in enumerate(("x", "z", "theta", "u", "w", "q")):
        cols[n] = sol.y[i]
    cols["s"] = sol.y[6]
    for i, n in enumerate(THETA_NAMES):
        cols[n + "_hat"] = sol.y[7 + i]
    cols.update(_diagnostics(sol.t, sol.y, pp, cp, path))
    return MonolithicResult(sol.t, sol.y, cols, wall, sol.nfev, "ok" if sol.success else "failed",
                            sol.message)


def lyapunov_V3(out, theta_hat, pp, cp):
    """V3 of section 3.3 with the true parameters (docs/EQUATIONS.md section 6).

    V3 = (x_F^2 + z_F^2 + k1 e^2)/2 + m_u z1^2/2 + m_q z2^2/2 + sum_i (Xi_i - Xi_hat_i)^2 / (2 r_i).
    """
    v = law.lyapunov_kinematic(out.x_F, out.z_F, out.theta_err, cp.k1)
    v += 0.5 * pp.m_u * out.z1 ** 2 + 0.5 * pp.m_q * out.z2 ** 2
    for tv, th, r in zip(true_theta(pp), theta_hat, cp.gains_H()):
        v += 0.5 * (tv - th) ** 2 / r
    return v


def lyapunov_V3_dot_formula(out, cp):
    """dV3/dt = -k2 x_F^2 + z_F U sin(delta) - k1 k3 e^2 - k4 z1^2 - k5 z2^2 (<= 0).

    Holds while sigma >= sigma_min and the projection is inactive (otherwise
    dV3/dt is smaller still); the true and told current and heave model agree.
    """
    return (-cp.k2 * out.x_F ** 2 + out.z_F * out.U * math.sin(out.delta) - cp.k1 * cp.k3 * out.theta_err ** 2
            - cp.k4 * out.z1 ** 2 - cp.k5 * out.z2 ** 2)
