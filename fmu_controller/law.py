"""Adaptive bottom-following law: eqs (8), (9), (11)-(12), (14)-(15), made consistent.

Pure functions (standard library only); docs/EQUATIONS.md sections 5-6 derive
every line.  Summary of the corrected design:

* approach angle delta(z_F) = atan(-k0 z_F / (z_F^2 + eps))            (eq 8, E4)
* angle error e = chi - delta, chi the course of the nominal ground velocity
  (surge at u_d, heave w, told current) relative to the path              (E6, E7)
* s_dot = G_x + k2 x_F (G_x = U cos chi)                                 (eq 9, E5)
* q_d solved explicitly with the known heave model: sigma q_d = ...       (eq 12, E8)
* q_d_dot exact, by forward-mode AD along the known vector field          (E9)
* X, M by backstepping with cross terms; 13-parameter gradient adaptation
  with projection of the mass estimates                                   (eqs 11, 14, 15, E10-E13)
"""
import math
from collections import namedtuple

from fmu_plant.dynamics import heave_terms

from .dual import Dual, atan, atan2, cos, sin, sinc, sqrt

__all__ = ["approach_angle", "LawOutput", "evaluate", "lyapunov_kinematic", "errors_in_frame",
           "wrap_angle"]

_PI = math.pi
_TWO_PI = 2.0 * math.pi

LawOutput = namedtuple("LawOutput", [
    "X", "M", "s_dot", "theta_hat_dot",
    "x_F", "z_F", "theta_F", "c_c", "delta", "chi", "e", "phi", "q_d", "q_d_dot", "sigma", "z1", "z2",
    "U", "V", "path_complete"])
LawOutput.__doc__ = """Result of one evaluation of the law at one instant (docs/EQUATIONS.md section 9)."""


def wrap_angle(a):
    """Wrap an angle (rad) to (-pi, pi]."""
    a = math.fmod(a + _PI, _TWO_PI)
    if a <= 0.0:
        a += _TWO_PI
    return a - _PI


def approach_angle(z_F, k0, eps):
    """Eq (8) corrected (E4): delta = atan(-k0 z_F / (z_F^2 + eps)), rad.

    Defined for every z_F, |delta| <= atan(k0 / (2 sqrt(eps))), and
    z_F sin(delta) < 0 for z_F != 0.  Accepts floats or Duals.
    """
    return atan(-k0 * z_F / (z_F * z_F + eps))


def errors_in_frame(x, z, xp, zp, theta_F):
    """Position of the vehicle in the Serret-Frenet frame {F} at the target (eq 5).

    x_F = (x - x_p) cos theta_F - (z - z_p) sin theta_F,
    z_F = (x - x_p) sin theta_F + (z - z_p) cos theta_F (z_F > 0: below the path).
    """
    dx, dz = x - xp, z - zp
    c, s = math.cos(theta_F), math.sin(theta_F)
    return dx * c - dz * s, dx * s + dz * c


def _kinematic(x_F, z_F, phi, w, theta_F, c_c, cp):
    """The kinematic design of section 5 (E6, E8), on floats or Duals.

    Returns (q_d, e, sigma, U, chi, delta, s_dot).  phi = theta + theta_F is the
    pitch relative to the path; the nominal ground velocity in {F} is
    G = (u_d cos phi - w sin phi + V_c cos theta_CF, u_d sin phi + w cos phi + V_c sin theta_CF).
    """
    u_d = cp.u_d
    cph, sph = cos(phi), sin(phi)
    th_cf = cp.theta_c + theta_F                               # theta_CF (eq 7)
    wx = u_d * cph - w * sph                                   # water-relative velocity in {F}
    wz = u_d * sph + w * cph
    gx = wx + cp.V_c * cos(th_cf)                              # nominal ground velocity in {F}
    gz = wz + cp.V_c * sin(th_cf)
    u2 = gx * gx + gz * gz
    U = sqrt(u2)
    chi = atan2(gz, gx)                                        # course relative to the path (E6)
    zz = z_F * z_F + cp.eps
    r = -cp.k0 * z_F / zz
    delta = atan(r)                                            # eq 8 corrected (E4)
    ddelta = (-cp.k0 * (cp.eps - z_F * z_F) / (zz * zz)) / (1.0 + r * r)   # d delta / d z_F
    e = chi - delta
    ev = e.v if isinstance(e, Dual) else e
    if ev > _PI:                                               # representative nearest delta
        e = e - _TWO_PI
    elif ev <= -_PI:
        e = e + _TWO_PI
    s_dot = gx + cp.k2 * x_F                                   # eq 9 corrected (E5): U cos chi + k2 x_F
    zf_dot = gz + c_c * s_dot * x_F                            # z_F_dot at u = u_d (eq 7)
    a, b = heave_terms(u_d, w, cp.m_w, cp.m_uq, cp.Z_uw, cp.Z_wabsw)   # w_dot = a + b q at u_d (E8)
    chi_w = (gx * cph + gz * sph) / u2                         # d chi / d w
    chi_phi = (gx * wx + gz * wz) / u2                         # d chi / d phi
    sigma = chi_phi + chi_w * b                                # gain of q in chi_dot (E8)
    dd = cos(delta + 0.5 * e) * sinc(0.5 * e)                  # (sin chi - sin delta)/(chi - delta) (E6)
    num = -(1.0 / cp.k1) * z_F * U * dd - cp.k3 * e - c_c * s_dot - chi_w * a + ddelta * zf_dot
    sv = sigma.v if isinstance(sigma, Dual) else sigma
    q_d = num / (sigma if sv >= cp.sigma_min else cp.sigma_min)   # eq 12 corrected, explicit
    return q_d, e, sigma, U, chi, delta, s_dot


def evaluate(meas, s, theta_hat, cp, path):
    """Evaluate the whole law at one instant.

    Parameters
    ----------
    meas : sequence of 6 floats
        Measured ``(x, z, theta, u, w, q)`` (m, m, rad, m/s, m/s, rad/s).
    s : float
        Arc length of the virtual target (m).
    theta_hat : sequence of 13 floats
        Parameter estimates in ``THETA_NAMES`` order.
    cp : ControllerParams
    path : fmu_controller.paths.Path

    Returns
    -------
    LawOutput
        Commands X (N), M (N.m), the target rate s_dot (m/s), the estimate
        rates theta_hat_dot and the diagnostics.
    """
    x, z, theta, u, w, q = meas
    xp, zp, th_f, c_c, g_c = path.frame(s)
    x_F, z_F = errors_in_frame(x, z, xp, zp, th_f)
    phi = theta + th_f
    u_d = cp.u_d
    z1 = u - u_d

    # Seeds of the two tangent directions (docs/EQUATIONS.md section 5.4):
    # a = the vector field with the measured u and q, b = its derivative in u.
    cph, sph = math.cos(phi), math.sin(phi)
    th_cf = cp.theta_c + th_f
    gx = u_d * cph - w * sph + cp.V_c * math.cos(th_cf)
    gz = u_d * sph + w * cph + cp.V_c * math.sin(th_cf)
    s_dot = gx + cp.k2 * x_F
    a_u, b_u = heave_terms(u, w, cp.m_w, cp.m_uq, cp.Z_uw, cp.Z_wabsw)
    a_1, b_1 = heave_terms(1.0, w, cp.m_w, cp.m_uq, cp.Z_uw, cp.Z_wabsw)   # heave is linear in u
    d_xF = Dual(x_F, gx + z1 * cph - s_dot * (1.0 + c_c * z_F), cph)
    d_zF = Dual(z_F, gz + z1 * sph + c_c * s_dot * x_F, sph)
    d_phi = Dual(phi, q + c_c * s_dot, 0.0)
    d_w = Dual(w, a_u + b_u * q, a_1 + b_1 * q)
    d_thf = Dual(th_f, c_c * s_dot, 0.0)
    d_cc = Dual(c_c, g_c * s_dot, 0.0)
    qd, e, sigma, U, chi, delta, _ = _kinematic(d_xF, d_zF, d_phi, d_w, d_thf, d_cc, cp)

    q_d, q_d_dot, q1 = qd.v, qd.a, qd.b          # q_d, its exact time derivative, d(q_d_dot)/du
    q0 = q_d_dot - z1 * q1                       # part of q_d_dot at u = u_d
    ev, sig = e.v, sigma.v
    z2 = q - q_d

    (m_u, m_q, m_wq, M_uw, M_uabsw, M_ww, M_wabsw, M_uq, M_wabsq, M_qabsq, X_uu, X_ww,
     X_qq) = theta_hat
    au, aw, aq = abs(u), abs(w), abs(q)
    d_u_hat = X_uu * u * au + X_ww * w * w + X_qq * q * q + m_wq * w * q
    d_q_hat = (M_qabsq * q * aq + M_uq * u * q + M_ww * w * w + M_uw * u * w + M_uabsw * u * aw
               + M_wabsq * w * aq + M_wabsw * w * aw)
    cross = x_F * cph + z_F * sph + cp.k1 * ev * e.b           # z1 terms of V1_dot
    X = m_u * cp.u_d_dot - d_u_hat - cp.k4 * z1 - cross + m_q * q1 * z2        # eq 11/14 corrected
    M = m_q * q0 - d_q_hat - cp.k1 * sig * ev - cp.k5 * z2                    # eq 11/14 corrected

    if cp.adapt:
        H = cp.gains_H()
        reg = (-cp.u_d_dot * z1, -q_d_dot * z2, w * q * z1, u * w * z2, u * aw * z2, w * w * z2,
               w * aw * z2, u * q * z2, w * aq * z2, q * aq * z2, u * au * z1, w * w * z1, q * q * z1)
        rates = [h * g for h, g in zip(H, reg)]
        for i in (0, 1):                                       # projection of m_u, m_q (E13)
            if theta_hat[i] <= cp.m_min and rates[i] < 0.0:
                rates[i] = 0.0
        rates = tuple(rates)
    else:
        rates = (0.0,) * 13

    V = lyapunov_kinematic(x_F, z_F, ev, cp.k1) + 0.5 * m_u * z1 * z1 + 0.5 * m_q * z2 * z2
    return LawOutput(X, M, s_dot, rates, x_F, z_F, th_f, c_c, delta.v, chi.v, ev, phi, q_d, q_d_dot,
                     sig, z1, z2, U.v, V, 1.0 if s >= path.length else 0.0)


def lyapunov_kinematic(x_F, z_F, e, k1):
    """V1 = (x_F^2 + z_F^2 + k1 e^2) / 2 (Theorem 1, with e = chi - delta)."""
    return 0.5 * (x_F * x_F + z_F * z_F + k1 * e * e)
