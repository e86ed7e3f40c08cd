"""Baseline law: integral line-of-sight guidance, pitch PID, surge PI (standard library only).

docs/EQUATIONS.md section 12. The target runs along the path with the measured
water-relative velocity projected on the path plus ``k_s x_F`` (no knowledge of
the current; the integral terms absorb it).

    chi_d   = -atan((z_F + k_iz z_int) / Delta)        (ILOS, course relative to the path)
    theta_d = clamp(chi_d - theta_F, +-theta_max)      (desired pitch, nose-down positive; pitch limit)
    M       = Kp_theta e_theta + Ki_theta int(e_theta) - Kd_theta q,   e_theta = wrap(theta_d - theta)
    X       = -X_uu_nom u_d|u_d| + Kp_u (u_d - u) + Ki_u int(u_d - u)
    s_dot   = u cos(phi) - w sin(phi) + k_s x_F,        phi = theta + theta_F
"""
import math
from collections import namedtuple

from auvcore.frame import errors_in_frame, wrap_angle

__all__ = ["BaselineOutput", "evaluate"]

BaselineOutput = namedtuple("BaselineOutput", ["X", "M", "s_dot", "int_dot", "x_F", "z_F", "theta_F", "c_c",
                                               "theta_rel", "z1", "path_complete"])


def evaluate(meas, s, integrals, bp, path):
    """Commands and state rates at one instant; ``integrals = (z_int, theta_int, u_int)``."""
    x, z, theta, u, w, q = meas
    z_int, th_int, u_int = integrals
    xp, zp, th_f, c_c, _ = path.frame(s)
    x_F, z_F = errors_in_frame(x, z, xp, zp, th_f)
    phi = theta + th_f
    chi_d = -math.atan((z_F + bp.k_iz * z_int) / bp.lookahead)
    theta_d = chi_d - th_f
    t_max = bp.theta_max
    if theta_d > t_max:                                  # pitch limit (EQUATIONS 14.6)
        theta_d = t_max
    elif theta_d < -t_max:
        theta_d = -t_max
    e_th = wrap_angle(theta_d - theta)
    M = bp.Kp_theta * e_th + bp.Ki_theta * th_int - bp.Kd_theta * q
    e_u = bp.u_d - u
    X = -bp.X_uu_nom * bp.u_d * abs(bp.u_d) + bp.Kp_u * e_u + bp.Ki_u * u_int
    s_dot = u * math.cos(phi) - w * math.sin(phi) + bp.k_s * x_F
    return BaselineOutput(X, M, s_dot, (z_F, e_th, e_u), x_F, z_F, th_f, c_c, phi, u - bp.u_d,
                          1.0 if s >= path.length else 0.0)
