"""Terms of the vertical-plane vehicle model, eqs (1) and (3), made consistent.

Pure functions on floats or :class:`auvcore.dual.Dual` numbers (standard
library only).  The plant integrates them with the true coefficients
(:mod:`fmu_plant.dynamics`); the controller uses the same functions with the
model it treats as known (the heave equation) or with its estimates (the
surge and pitch damping), so every model term is written once.

Convention (docs/EQUATIONS.md section 1): x forward, z down, pitch theta,
pitch rate q and pitch moment M positive nose-down.
"""
import math

from auvcore.dual import cos, sin

__all__ = ["kinematics", "heave_terms", "surge_damping", "pitch_damping"]


def kinematics(theta, u, w, q, V_c, theta_c):
    """Eq (1), corrected (E1): inertial velocity and pitch rate.

    Returns ``(x_dot, z_dot, theta_dot)`` (m/s, m/s, rad/s) with
    x_dot = u cos(theta) - w sin(theta) + V_c cos(theta_c),
    z_dot = u sin(theta) + w cos(theta) + V_c sin(theta_c), theta_dot = q.
    """
    c, s = cos(theta), sin(theta)
    return (u * c - w * s + V_c * math.cos(theta_c),
            u * s + w * c + V_c * math.sin(theta_c),
            q)


def heave_terms(u, w, m_w, m_uq, Z_uw, Z_wabsw):
    """Heave equation of eq (3), corrected (E8, E12), split as w_dot = a + b*q.

    m_w w_dot = -m_uq u q + Z_uw u w + Z_wabsw w|w|  (nose-down q).
    Returns ``(a, b)`` with a = (Z_uw u w + Z_wabsw w|w|)/m_w (m/s2) and
    b = -m_uq u / m_w (m/s per rad).  The controller uses the same function
    with the desired speed u_d (docs/EQUATIONS.md section 5).
    """
    return ((Z_uw * u * w + Z_wabsw * w * abs(w)) / m_w, -m_uq * u / m_w)


def surge_damping(u, w, q, X_uu, X_ww, X_qq, m_wq):
    """d_u of eq (3), N: X_uu u|u| + X_ww w^2 + X_qq q^2 + m_wq w q (E3: u|u| drag, nose-down m_wq)."""
    return X_uu * u * abs(u) + X_ww * w * w + X_qq * q * q + m_wq * w * q


def pitch_damping(u, w, q, M_qabsq, M_uq, M_ww, M_uw, M_uabsw, M_wabsq, M_wabsw):
    """d_q of eq (3), N.m, in the nose-down convention (even-in-q NED terms flipped, E3).

    M_qabsq q|q| + M_uq u q + M_ww w^2 + M_uw u w + M_uabsw u|w| + M_wabsq w|q| + M_wabsw w|w|.
    """
    return (M_qabsq * q * abs(q) + M_uq * u * q + M_ww * w * w + M_uw * u * w
            + M_uabsw * u * abs(w) + M_wabsq * w * abs(q) + M_wabsw * w * abs(w))
