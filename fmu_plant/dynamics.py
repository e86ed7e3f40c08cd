"""Vertical-plane AUV dynamics: eqs (1)-(3) of the paper, made consistent.

Pure functions on floats (they also accept the dual numbers of
``fmu_controller.dual``): no numpy, no FMI.  Convention: docs/EQUATIONS.md
section 1 (x forward, z down, pitch/q/M positive nose-down).

State vector ``(x, z, theta, u, w, q)`` (m, m, rad, m/s, m/s, rad/s),
inputs ``X`` (N) and ``M`` (N.m).
"""
import math

__all__ = ["kinematics", "heave_terms", "surge_accel", "heave_accel", "pitch_accel",
           "derivatives", "rk4_step", "integrate"]


def kinematics(theta, u, w, q, V_c, theta_c):
    """Eq (1), corrected (E1): inertial velocity and pitch rate.

    Returns ``(x_dot, z_dot, theta_dot)`` with
    x_dot = u cos(theta) - w sin(theta) + V_c cos(theta_c),
    z_dot = u sin(theta) + w cos(theta) + V_c sin(theta_c), theta_dot = q.
    """
    c, s = _cos_sin(theta)
    return (u * c - w * s + V_c * math.cos(theta_c),
            u * s + w * c + V_c * math.sin(theta_c),
            q)


def _cos_sin(x):
    """``(cos x, sin x)`` for a float, or for a dual number (value ``v``, tangents ``a``, ``b``).

    The dual case repeats ``fmu_controller.dual.cos``/``sin`` operation for
    operation (this package must not import the controller's).
    """
    try:
        return math.cos(x), math.sin(x)
    except TypeError:
        c, s = math.cos(x.v), math.sin(x.v)
        ms = -s
        return type(x)(c, ms * x.a, ms * x.b), type(x)(s, c * x.a, c * x.b)


def heave_terms(u, w, m_w, m_uq, Z_uw, Z_wabsw):
    """Heave equation of eq (3), corrected (E8, E12), split as w_dot = a + b*q.

    m_w w_dot = -m_uq u q + Z_uw u w + Z_wabsw w|w|  (nose-down q).
    Returns ``(a, b)`` with a = (Z_uw u w + Z_wabsw w|w|)/m_w and
    b = -m_uq u / m_w.  The controller uses the same function with the
    desired speed u_d (docs/EQUATIONS.md section 5).
    """
    return ((Z_uw * u * w + Z_wabsw * w * abs(w)) / m_w, -m_uq * u / m_w)


def surge_accel(u, w, q, X, p):
    """Surge equation of eq (3): m_u u_dot = X + d_u (E3: u|u| drag, nose-down m_wq)."""
    d_u = p.X_uu * u * abs(u) + p.X_ww * w * w + p.X_qq * q * q + p.m_wq * w * q
    return (X + d_u) / p.m_u


def heave_accel(u, w, q, p):
    """Heave equation of eq (3): w_dot = a(u, w) + b(u) q, see :func:`heave_terms`."""
    a, b = heave_terms(u, w, p.m_w, p.m_uq, p.Z_uw, p.Z_wabsw)
    return a + b * q


def pitch_damping(u, w, q, p):
    """d_q of eq (3) in the nose-down convention (even-in-q NED terms flipped, E3)."""
    return (p.M_qabsq * q * abs(q) + p.M_uq * u * q + p.M_ww * w * w + p.M_uw * u * w
            + p.M_uabsw * u * abs(w) + p.M_wabsq * w * abs(q) + p.M_wabsw * w * abs(w))


def pitch_accel(u, w, q, M, p):
    """Pitch equation of eq (3): m_q q_dot = M + d_q."""
    return (M + pitch_damping(u, w, q, p)) / p.m_q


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
    return (xd, zd, thd, surge_accel(u, w, q, X, p), heave_accel(u, w, q, p),
            pitch_accel(u, w, q, M, p))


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
