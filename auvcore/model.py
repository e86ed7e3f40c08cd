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

__all__ = ["kinematics", "heave_terms", "surge_damping", "pitch_damping", "cross_flow_force", "restoring",
           "restoring_force",
           "GRAVITY", "LAMBDA", "scaled"]

#: Acceleration of gravity (m/s2), as in Prestero 2001 and Hall and Anstee 2011 (9.81).
GRAVITY = 9.81

#: Geometric scale factor from REMUS 100 (30.48 kg, Prestero 2001) to the paper's 160 kg vehicle
#: (docs/EQUATIONS.md section 3): lambda = (160/30.48)^(1/3).
LAMBDA = (160.0 / 30.48) ** (1.0 / 3.0)


def scaled(value, power):
    """A REMUS 100 value scaled by lambda**power, rounded to 4 decimals (docs/EQUATIONS.md section 3).

    Geometric similarity: kg scales with lambda^3, kg/m with lambda^2, kg.m with lambda^4, kg.m^2
    with lambda^5, m with lambda.  Both plants' 160 kg coefficients come from here.
    """
    return round(value * LAMBDA ** power, 4)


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
    return (cross_flow_force(u, w, Z_uw, Z_wabsw) / m_w, -m_uq * u / m_w)


def cross_flow_force(u, w, Z_uw, Z_wabsw):
    """Lift and cross-flow drag of a body of revolution across its axis, N: Z_uw u w + Z_wabsw w|w|.

    The heave force of eq (3) (docs/EQUATIONS.md section 3, E12); with (v, Y_uv, Y_vabsv) it is
    the sway force of the same hull (Prestero 2001: the lateral and vertical planes of a body of
    revolution have the same form), used by the 6-DOF plant (section 17).
    """
    return Z_uw * u * w + Z_wabsw * w * abs(w)


def surge_damping(u, w, q, X_uu, X_ww, X_qq, m_wq):
    """d_u of eq (3), N: X_uu u|u| + X_ww w^2 + X_qq q^2 + m_wq w q (E3: u|u| drag, nose-down m_wq)."""
    return X_uu * u * abs(u) + X_ww * w * w + X_qq * q * q + m_wq * w * q


def pitch_damping(u, w, q, M_qabsq, M_uq, M_ww, M_uw, M_uabsw, M_wabsq, M_wabsw):
    """d_q of eq (3), N.m, in the nose-down convention (even-in-q NED terms flipped, E3).

    M_qabsq q|q| + M_uq u q + M_ww w^2 + M_uw u w + M_uabsw u|w| + M_wabsq w|q| + M_wabsw w|w|.
    """
    aq, aw = abs(q), abs(w)               # each formed once (the same value wherever it appears)
    return (M_qabsq * q * aq + M_uq * u * q + M_ww * w * w + M_uw * u * w
            + M_uabsw * u * aw + M_wabsq * w * aq + M_wabsw * w * aw)


def restoring(kx, ky, kz, W, B, x_G, y_G, z_G, x_B, y_B, z_B):
    """Restoring force and moment of a submerged body in {b}, -g(eta) (Fossen 2021, section 4.1; eq 4.6 of 2011).

    ``(kx, ky, kz)`` is the unit vector of the inertial down axis in body coordinates (the third
    row of the rotation matrix R_b^n: (-sin theta, cos theta sin phi, cos theta cos phi) in Euler
    angles, NED); the weight W acts at r_G = (x_G, y_G, z_G), the buoyancy B at r_B = (x_B, y_B,
    z_B), both from the body origin (m, body axes x forward, z towards the keel).  Returns
    ``(X, Y, Z, K, M, N)`` (N, N.m), the right-hand side of the equations of motion:
    f = (W - B) k, m = r_G x (W k) - r_B x (B k).  Both plants call it: the 6-DOF plant with its
    quaternion's k (docs/EQUATIONS.md section 17), the 3-DOF plant with k = (sin theta, 0,
    cos theta) of its nose-down pitch (section 3, z_G and B_minus_W).
    """
    fx, fy, fz = restoring_force(kx, ky, kz, W, B)
    gx, gy, gz = W * x_G - B * x_B, W * y_G - B * y_B, W * z_G - B * z_B
    return (fx, fy, fz, gy * kz - gz * ky, gz * kx - gx * kz, gx * ky - gy * kx)


def restoring_force(kx, ky, kz, W, B):
    """The force of :func:`restoring` alone, f = (W - B) k (N): its first three components, the same values.

    Each component is (W - B) times the same component of k, so one of them needs that component of k
    only (the controller's heave term passes kx = ky = 0: docs/EQUATIONS.md 26.2).
    """
    d = W - B
    return (d * kx, d * ky, d * kz)
