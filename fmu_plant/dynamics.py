"""Vertical-plane AUV dynamics: eqs (1)-(3) of the paper, made consistent.

Pure functions on floats (they also accept the dual numbers of
``auvcore.dual``): no numpy, no FMI.  The model terms (kinematics, heave,
damping) are :mod:`auvcore.model`, shared with the controller; this module
puts them together with the true parameters and integrates them.  Convention: docs/EQUATIONS.md
section 1 (x forward, z down, pitch/q/M positive nose-down).

State vector ``(x, z, theta, u, w, q)`` (m, m, rad, m/s, m/s, rad/s),
inputs ``X`` (N) and ``M`` (N.m).
"""
import math

from auvcore.model import GRAVITY, heave_terms, kinematics, pitch_damping, restoring, surge_damping

from .params import MASS

__all__ = ["surge_accel", "heave_accel", "pitch_accel", "derivatives", "restoring_terms", "rk4_step", "integrate"]


def surge_accel(u, w, q, X, p):
    """Surge equation of eq (3): m_u u_dot = X + d_u (m/s2)."""
    return (X + surge_damping(u, w, q, p.X_uu, p.X_ww, p.X_qq, p.m_wq)) / p.m_u


def heave_accel(u, w, q, p):
    """Heave equation of eq (3): w_dot = a(u, w) + b(u) q (m/s2), see :func:`auvcore.model.heave_terms`."""
    a, b = heave_terms(u, w, p.m_w, p.m_uq, p.Z_uw, p.Z_wabsw)
    return a + b * q


def pitch_accel(u, w, q, M, p):
    """Pitch equation of eq (3): m_q q_dot = M + d_q (rad/s2)."""
    return (M + pitch_damping(u, w, q, p.M_qabsq, p.M_uq, p.M_ww, p.M_uw, p.M_uabsw, p.M_wabsq,
                              p.M_wabsw)) / p.m_q


def derivatives(state, X, M, p, V_c=None, theta_c=None):
    """Time derivative of the plant state (eqs 1 and 3).

    Parameters
    ----------
    state : sequence of 6 floats
        ``(x, z, theta, u, w, q)``.
    X, M : float
        Surge force (N) and pitch moment (N.m, nose-down positive).
    p : PlantParams
        True plant parameters.
    V_c, theta_c : float, optional
        Current speed and direction; default ``p.V_c``, ``p.theta_c``.

    Returns
    -------
    tuple of 6 floats
    """
    _, _, theta, u, w, q = state
    vc = p.V_c if V_c is None else V_c
    tc = p.theta_c if theta_c is None else theta_c
    xd, zd, thd = kinematics(theta, u, w, q, vc, tc)
    if p.z_G != 0.0 or p.B_minus_W != 0.0:          # default off: the paper's plant, bit for bit
        fx, fz, mq = restoring_terms(theta, p)
        return (xd, zd, thd, surge_accel(u, w, q, X + fx, p), heave_accel(u, w, q, p) + fz / p.m_w,
                pitch_accel(u, w, q, M + mq, p))
    return (xd, zd, thd, surge_accel(u, w, q, X, p), heave_accel(u, w, q, p),
            pitch_accel(u, w, q, M, p))


def restoring_terms(theta, p):
    """Restoring surge force, heave force (N) and pitch moment (N.m, nose-down) of z_G and B_minus_W.

    :func:`auvcore.model.restoring` (Fossen 2021, eq 4.6; the 6-DOF plant calls the same function)
    with the inertial down axis in body coordinates k = (sin theta, 0, cos theta) for the nose-down
    pitch theta, the weight W = m g (m = 160 kg, Table 1) at r_G = (0, 0, z_G) and the buoyancy
    B = W + B_minus_W at the body origin.  The pitch moment is -W z_G sin(theta) (nose-down; the
    NED moment changes sign, docs/EQUATIONS.md section 1).
    """
    W = MASS * GRAVITY
    fx, _, fz, _, m_ned, _ = restoring(math.sin(theta), 0.0, math.cos(theta), W, W + p.B_minus_W,
                                       0.0, 0.0, p.z_G, 0.0, 0.0, 0.0)
    return fx, fz, -m_ned


def rk4_step(state, X, M, p, h, V_c=None, theta_c=None):
    """One classical Runge-Kutta step of length h with X, M held (zero-order hold)."""
    k1 = derivatives(state, X, M, p, V_c, theta_c)
    s2 = [a + 0.5 * h * b for a, b in zip(state, k1)]
    k2 = derivatives(s2, X, M, p, V_c, theta_c)
    s3 = [a + 0.5 * h * b for a, b in zip(state, k2)]
    k3 = derivatives(s3, X, M, p, V_c, theta_c)
    s4 = [a + h * b for a, b in zip(state, k3)]
    k4 = derivatives(s4, X, M, p, V_c, theta_c)
    h6 = h / 6.0
    return tuple(a + h6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
                 for a, b1, b2, b3, b4 in zip(state, k1, k2, k3, k4))


def integrate(state, X, M, p, h, V_c=None, theta_c=None):
    """Advance the plant over one communication step h with RK4 substeps.

    The number of substeps is ceil(h / p.max_substep) (docs/EQUATIONS.md
    section 7); X and M are held over the step.
    """
    n = max(1, int(math.ceil(h / p.max_substep - 1e-9)))
    dt = h / n
    for _ in range(n):
        state = rk4_step(state, X, M, p, dt, V_c, theta_c)
    return state
