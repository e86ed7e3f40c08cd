"""The Serret-Frenet frame {F} at the virtual target: errors, their rates, angles.

Pure functions on floats (standard library only), shared by the controllers,
the python-control systems of the stability analysis and the tests.  Eqs (4)-(7)
of the paper in the convention of docs/EQUATIONS.md section 1 (z down, angles
from x towards z; theta_F > 0 where the path rises).
"""
import math

__all__ = ["errors_in_frame", "frame_to_inertial", "frame_rates", "wrap_angle"]

_PI = math.pi
_TWO_PI = 2.0 * math.pi


def wrap_angle(a):
    """Wrap an angle (rad) to (-pi, pi]."""
    a = math.fmod(a + _PI, _TWO_PI)
    if a <= 0.0:
        a += _TWO_PI
    return a - _PI


def errors_in_frame(x, z, xp, zp, theta_F):
    """Position of the vehicle in {F} at the target point (x_p, z_p) (eq 5), m.

    x_F = (x - x_p) cos theta_F - (z - z_p) sin theta_F,
    z_F = (x - x_p) sin theta_F + (z - z_p) cos theta_F (z_F > 0: below the path).
    """
    dx, dz = x - xp, z - zp
    c, s = math.cos(theta_F), math.sin(theta_F)
    return dx * c - dz * s, dx * s + dz * c


def frame_to_inertial(x_F, z_F, xp, zp, theta_F):
    """Inverse of :func:`errors_in_frame`: the inertial position (x, z), m."""
    c, s = math.cos(theta_F), math.sin(theta_F)
    return xp + x_F * c + z_F * s, zp - x_F * s + z_F * c


def frame_rates(x_dot, z_dot, theta_dot, x_F, z_F, s_dot, theta_F, c_c):
    """Eqs (6)-(7): rates of (x_F, z_F, theta + theta_F) in {F}.

    From the inertial rates (m/s, m/s, rad/s), the errors (m), the target's
    speed s_dot (m/s), the frame angle (rad) and curvature c_c (1/m):
    x_F_dot = x_dot cos theta_F - z_dot sin theta_F - s_dot (1 + c_c z_F),
    z_F_dot = x_dot sin theta_F + z_dot cos theta_F + c_c s_dot x_F,
    phi_dot = theta_dot + c_c s_dot.
    """
    c, s = math.cos(theta_F), math.sin(theta_F)
    return (x_dot * c - z_dot * s - s_dot * (1.0 + c_c * z_F), x_dot * s + z_dot * c + c_c * s_dot * x_F,
            theta_dot + c_c * s_dot)
