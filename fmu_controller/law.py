"""Adaptive bottom-following law: eqs (8), (9), (11)-(12), (14)-(15), made consistent.

Pure functions (standard library and :mod:`auvcore` only); docs/EQUATIONS.md
sections 5-6 derive every line.  Summary of the corrected design:

* approach angle delta(z_F) = atan(-k0 z_F / (z_F^2 + eps))            (eq 8, E4)
* angle error e = chi - delta, chi the course of the nominal ground velocity
  (surge at u_d, heave w, told current) relative to the path              (E6, E7)
* s_dot = G_x + k2 x_F (G_x = U cos chi)                                 (eq 9, E5)
* q_d solved explicitly with the known heave model: sigma q_d = ...       (eq 12, E8)
* q_d_dot exact, by forward-mode AD along the known vector field          (E9)
* X, M by backstepping with cross terms; 13-parameter gradient adaptation
  with projection of the mass estimates                                   (eqs 11, 14, 15, E10-E13)

Each equation is written once: :func:`evaluate` calls :func:`approach_angle`,
:func:`auvcore.frame.errors_in_frame` and the model terms of
:mod:`auvcore.model` (heave, surge and pitch damping), on the dual numbers of
:mod:`auvcore.dual` where a time derivative is needed.
"""
import math
from collections import namedtuple

from auvcore.dual import Dual, DualB, atan, atan2, cos, div, sin, sinc, sqrt, value
from auvcore.frame import errors_in_frame
from auvcore.model import heave_terms, pitch_damping, restoring, restoring_force, surge_damping

__all__ = ["approach_angle", "LawOutput", "evaluate", "kinematic_duals", "adaptation_rates", "lyapunov_kinematic",
           "pitch_torque", "restoring_moment", "buoyancy_force", "buoyancy_heave", "available_moment", "hidden_rates",
           "course_w"]

_PI = math.pi
#: The dual number types the kinematic design runs on (both directions, or u's alone: auvcore.dual).
_DUALS = (Dual, DualB)
_TWO_PI = 2.0 * math.pi

LawOutput = namedtuple("LawOutput", [
    "X", "M", "s_dot", "theta_hat_dot",
    "x_F", "z_F", "theta_F", "c_c", "delta", "chi", "theta_err", "theta_rel", "q_d", "q_d_dot", "sigma", "z1", "z2",
    "U", "V", "path_complete", "x_p", "z_p", "delta_s", "n_prop"])
LawOutput.__doc__ = """Result of one evaluation of the law at one instant (docs/EQUATIONS.md section 9); ``delta_s``,
``n_prop`` are the fin allocation's commands (section 19.3), 0 from :func:`evaluate` (the controller allocates)."""

_NO_RATES = (0.0,) * 13
#: (parameters, their gains_H()) of the last adaptation_rates call: the 13 gains read once per parameter set
#: (ControllerParams is frozen, so the same object has the same gains).
_GAINS = (None, None)


def approach_angle(z_F, k0, eps, slope_derivatives=True):
    """Eq (8) corrected (E4): delta = atan(-k0 z_F / (z_F^2 + eps)) (rad) and d delta / d z_F (rad/m).

    Defined for every z_F, |delta| <= atan(k0 / (2 sqrt(eps))), and
    z_F sin(delta) < 0 for z_F != 0.  Accepts floats or Duals; returns
    ``(delta, ddelta_dz_F)``.  With ``slope_derivatives=False`` the slope is formed on the values alone
    (a float, the Dual slope's value bit for bit: the divisions by :func:`auvcore.dual.div`).
    """
    zz = z_F * z_F + eps
    r = -k0 * z_F / zz
    delta = atan(r)
    if not slope_derivatives:
        z_F, zz, r = value(z_F), value(zz), value(r)
    return delta, div(div(-k0 * (eps - z_F * z_F), zz * zz), 1.0 + r * r)


def _kinematic(x_F, z_F, phi, w, theta_F, c_c, cp, V_c=None, theta_c=None, z_clip=None, B_minus_W=None, rate=True):
    """The kinematic design of section 5 (E6, E8), on floats or Duals.

    Returns (q_d, e, sigma, U, chi, delta, s_dot).  phi = theta + theta_F is the
    pitch relative to the path; the nominal ground velocity in {F} is
    G = (u_d cos phi - w sin phi + V_c cos theta_CF, u_d sin phi + w cos phi + V_c sin theta_CF).
    ``z_clip`` (None: none; a mission outside following, docs/EQUATIONS.md 23.5): z_F in the cross term
    -(1/k1) z_F U dd of q_d is bounded by it, so a large depth error turns the course at most
    z_clip U / (k1 k3) beyond the approach angle.

    ``rate=False`` (the sampled design, on :class:`auvcore.dual.DualB`: it uses the derivatives of e alone):
    e, chi and delta come as duals, everything after them is formed on their values (q_d, sigma, U and s_dot
    floats), each division by :func:`auvcore.dual.div`, so every value is the dual run's bit for bit.
    """
    u_d = cp.u_d
    cph, sph = cos(phi), sin(phi)
    V_c = cp.V_c if V_c is None else V_c                       # told or estimated current (13.2)
    th_cf = (cp.theta_c if theta_c is None else theta_c) + theta_F   # theta_CF (eq 7)
    wx = u_d * cph - w * sph                                   # water-relative velocity in {F}
    wz = u_d * sph + w * cph
    gx = wx + V_c * cos(th_cf)                                 # nominal ground velocity in {F}
    gz = wz + V_c * sin(th_cf)
    chi = atan2(gz, gx)                                        # course relative to the path (E6)
    delta, ddelta = approach_angle(z_F, cp.k0, cp.eps, rate)  # eq 8 corrected (E4)
    e = chi - delta
    ev = e.v if isinstance(e, _DUALS) else e
    if ev > _PI:                                               # representative nearest delta
        e = e - _TWO_PI
    elif ev <= -_PI:
        e = e + _TWO_PI
    a, b = heave_terms(u_d, w, cp.m_w, cp.m_uq, cp.Z_uw, cp.Z_wabsw)   # w_dot = a + b q at u_d (E8)
    e_out, delta_v = e, delta
    if not rate:                                               # from here on the values alone
        x_F, z_F, phi, theta_F, c_c = x_F.v, z_F.v, phi.v, theta_F.v, c_c.v
        cph, sph, wx, wz, gx, gz, e, delta_v, a = cph.v, sph.v, wx.v, wz.v, gx.v, gz.v, e.v, delta.v, a.v
    dd = cos(delta_v + 0.5 * e) * sinc(0.5 * e, div)          # (sin chi - sin delta)/(chi - delta) (E6)
    u2 = gx * gx + gz * gz
    U = sqrt(u2)
    s_dot = gx + cp.k2 * x_F                                   # eq 9 corrected (E5): U cos chi + k2 x_F
    zf_dot = gz + c_c * s_dot * x_F                            # z_F_dot at u = u_d (eq 7)
    if B_minus_W is not None:                                  # the estimated net buoyancy in heave (26.2)
        a = a + div(buoyancy_heave(phi - theta_F, B_minus_W), cp.m_w)
    elif cp.B_minus_W_known != 0.0:                            # the known net buoyancy in heave (19.4)
        a = a + div(buoyancy_heave(phi - theta_F, cp.B_minus_W_known), cp.m_w)
    chi_w = div(gx * cph + gz * sph, u2)                       # d chi / d w
    chi_phi = div(gx * wx + gz * wz, u2)                       # d chi / d phi
    sigma = chi_phi + chi_w * b                                # gain of q in chi_dot (E8)
    z_x = z_F
    if z_clip is not None:                                     # a mission's transient (23.5): a constant beyond it
        zv = z_F.v if isinstance(z_F, _DUALS) else z_F
        if zv > z_clip:
            z_x = z_clip
        elif zv < -z_clip:
            z_x = -z_clip
    num = -(1.0 / cp.k1) * z_x * U * dd - cp.k3 * e - c_c * s_dot - chi_w * a + ddelta * zf_dot
    sv = sigma.v if isinstance(sigma, _DUALS) else sigma
    q_d = div(num, sigma if sv >= cp.sigma_min else cp.sigma_min)   # eq 12 corrected, explicit
    return q_d, e_out, sigma, U, chi, delta, s_dot


def evaluate(meas, s, theta_hat, cp, path, current=None):
    """Evaluate the whole law at one instant.

    Follows docs/EQUATIONS.md sections 5-6 line by line: the kinematic design
    (:func:`_kinematic`) runs on dual numbers seeded with the closed-loop
    vector field, so q_d comes with its exact time derivative and its
    sensitivity to the surge speed (section 5.4, E9); the commands and the
    adaptation rates follow on floats.

    Parameters
    ----------
    meas : sequence of 6 floats
        Measured ``(x, z, theta, u, w, q)`` (m, m, rad, m/s, m/s, rad/s).
    s : float
        Arc length of the virtual target (m).
    theta_hat : sequence of 13 floats
        Parameter estimates in ``THETA_NAMES`` order.
    cp : ControllerParams
    path : auvcore.paths.Path

    Returns
    -------
    LawOutput
        Commands X (N), M (N.m), the target rate s_dot (m/s), the estimate
        rates theta_hat_dot and the diagnostics.
    """
    (x_F, z_F, th_f, c_c, phi, cph, sph, s_dot, z1, qd, e, sigma, U, chi, delta, _, xp, zp) = kinematic_duals(
        meas, s, cp, path, current)
    u, w, q = meas[3], meas[4], meas[5]
    q_d, q_d_dot, q1 = qd.v, qd.a, qd.b          # q_d, its exact time derivative, d(q_d_dot)/du
    q0 = q_d_dot - z1 * q1                       # part of q_d_dot at u = u_d
    ev, sig = e.v, sigma.v
    z2 = q - q_d

    (m_u, m_q, m_wq, M_uw, M_uabsw, M_ww, M_wabsw, M_uq, M_wabsq, M_qabsq, X_uu, X_ww,
     X_qq) = theta_hat
    d_u_hat = surge_damping(u, w, q, X_uu, X_ww, X_qq, m_wq)                  # eq 3 with the estimates
    d_q_hat = pitch_damping(u, w, q, M_qabsq, M_uq, M_ww, M_uw, M_uabsw, M_wabsq, M_wabsw)
    cross = x_F * cph + z_F * sph + cp.k1 * ev * e.b           # z1 terms of V1_dot
    X = m_u * cp.u_d_dot - d_u_hat - cp.k4 * z1 - cross + m_q * q1 * z2        # eq 11/14 corrected
    if cp.B_minus_W_known != 0.0:                              # cancel the known buoyancy in surge (19.4)
        X -= buoyancy_force(meas[2], cp.B_minus_W_known)[0]
    M = pitch_torque(m_q, q0, d_q_hat, cp.k1, sig, ev, cp.k5, z2, cp.W_zG_known, meas[2])   # eq 11/14 corrected

    rates = adaptation_rates(theta_hat, cp, u, w, q, z1, z2, q_d_dot)       # eq 15 corrected

    V = lyapunov_kinematic(x_F, z_F, ev, cp.k1) + 0.5 * m_u * z1 * z1 + 0.5 * m_q * z2 * z2
    return LawOutput(X, M, s_dot, rates, x_F, z_F, th_f, c_c, delta.v, chi.v, ev, phi, q_d, q_d_dot,
                     sig, z1, z2, U.v, V, 1.0 if s >= path.length else 0.0, xp, zp, 0.0, 0.0)


def restoring_moment(theta, W_zG):
    """The hydrostatic restoring moment -W z_G sin(theta) (N.m), nose-down positive (docs/EQUATIONS.md 19.4).

    Fossen 2021 eq 4.6 (g(eta), fifth row, r_B at the origin) in NED is M_NED = -W z_G sin(theta_NED);
    with theta = -theta_NED and M = -M_NED (section 1) it keeps its form, M = -W z_G sin(theta): a
    bottom-heavy vehicle (W z_G > 0) pitched nose-down (theta > 0) feels a nose-up moment.  The plants'
    function :func:`auvcore.model.restoring` with the 3-DOF plant's down axis k = (sin theta, 0, cos theta);
    W z_G enters only as their product, passed as W = W_zG at z_G = 1 m (B at the origin).
    """
    m_ned = restoring(math.sin(theta), 0.0, math.cos(theta), W_zG, W_zG, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)[4]
    return -m_ned


def buoyancy_force(theta, B_minus_W):
    """Surge and heave force (N) of the net buoyancy B - W at the nose-down pitch theta (docs/EQUATIONS.md 19.4).

    :func:`auvcore.model.restoring` with W - B = -B_minus_W and the down axis k = (sin theta, 0, cos theta):
    ``(-(B - W) sin theta, -(B - W) cos theta)``, the 3-DOF plant's terms (section 3, B_minus_W).  Floats or
    Duals (the kinematic design evaluates it along the vector field).
    """
    r = restoring_force(sin(theta), 0.0, cos(theta), 0.0, B_minus_W)
    return r[0], r[2]


def buoyancy_heave(theta, B_minus_W):
    """The heave force of :func:`buoyancy_force` alone, -(B - W) cos theta (N), the same value: the z component of
    :func:`auvcore.model.restoring_force`, which needs no sin theta (floats or Duals)."""
    return restoring_force(0.0, 0.0, cos(theta), 0.0, B_minus_W)[2]


def pitch_torque(m_q_hat, q_ref_dot, d_q_hat, k1, sigma, e, k5, z2, W_zG=0.0, theta=0.0):
    """The pitch moment of both designs, M = m_q^ q_ref_dot - d_q^ - k1 sigma e - k5 z2 (N.m).

    Eq (11)/(14) corrected (docs/EQUATIONS.md section 6; the paper design passes Q0, e, z2 = q - q_d)
    and (14.4b) (the sampled design passes r_c, e_bar, z2 = q - q_c): one expression, evaluated in
    this order.  With ``W_zG != 0`` the known restoring moment is cancelled by feed-forward,
    M - restoring_moment(theta, W_zG) = M + W_zG sin(theta) (section 19.4); with 0 nothing is added.
    """
    M = m_q_hat * q_ref_dot - d_q_hat - k1 * sigma * e - k5 * z2
    if W_zG != 0.0:
        M -= restoring_moment(theta, W_zG)
    return M


def kinematic_duals(meas, s, cp, path, current=None, z_clip=None, B_minus_W=None, rate=True):
    """The kinematic design (section 5) at one instant, on dual numbers seeded with the closed loop.

    The two tangent directions (docs/EQUATIONS.md section 5.4): ``a`` is the
    vector field with the measured u and q, ``b`` its derivative in u.  Shared
    by the paper design (:func:`evaluate`) and the sampled design
    (:mod:`fmu_controller.sampled_design`).  ``rate=False`` (the sampled design, which uses no time
    derivative of q_d and no derivative but e's): direction b alone, on :class:`auvcore.dual.DualB`
    numbers, whose values and b parts are the two-direction run's bit for bit (the seeds of a and the
    heave at the measured u are not formed), and q_d, sigma, U as floats, the duals' values bit for bit
    (:func:`_kinematic`).

    Returns ``(x_F, z_F, theta_F, c_c, phi, cos phi, sin phi, s_dot, z1, q_d, e, sigma, U, chi, delta, G_x,
    x_p, z_p)``: floats up to ``z1``, Duals from ``q_d`` to ``delta``, then the floats G_x (the
    along-path nominal ground velocity of E6) and the target's point (x_p, z_p) at ``s`` (eq 4).
    ``B_minus_W`` (None: the told ``cp.B_minus_W_known``) is the net buoyancy the heave model carries:
    the extended law's estimate (docs/EQUATIONS.md 26).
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
    V_c, theta_c = (cp.V_c, cp.theta_c) if current is None else current
    th_cf = theta_c + th_f                                     # theta_CF (eq 7)
    gx = u_d * cph - w * sph + V_c * math.cos(th_cf)           # nominal ground velocity G in {F} (E6)
    gz = u_d * sph + w * cph + V_c * math.sin(th_cf)
    s_dot = gx + cp.k2 * x_F                                   # eq 9 corrected (E5)
    # heave is affine in u: d(w_dot)/du = [a(1, w) - a(0, w)] + [b(1) - b(0)] q
    a_1, b_1 = heave_terms(1.0, w, cp.m_w, cp.m_uq, cp.Z_uw, cp.Z_wabsw)
    a_0, b_0 = heave_terms(0.0, w, cp.m_w, cp.m_uq, cp.Z_uw, cp.Z_wabsw)
    a_1, b_1 = a_1 - a_0, b_1 - b_0
    if rate:
        a_u, b_u = heave_terms(u, w, cp.m_w, cp.m_uq, cp.Z_uw, cp.Z_wabsw)
        if B_minus_W is not None:                              # the estimated net buoyancy in heave (26.2)
            a_u = a_u + buoyancy_heave(theta, B_minus_W) / cp.m_w
        elif cp.B_minus_W_known != 0.0:                        # the known net buoyancy in heave (19.4)
            a_u = a_u + buoyancy_heave(theta, cp.B_minus_W_known) / cp.m_w
        # direction a: eqs 6-7 in {F} (the ground velocity at the measured u is G + z1 (cos phi, sin phi)),
        # heave of eq 3, theta_F_dot = c_c s_dot and c_c_dot = g_c s_dot (eq 4); direction b: d/du of each
        d_xF = Dual(x_F, gx + z1 * cph - s_dot * (1.0 + c_c * z_F), cph)
        d_zF = Dual(z_F, gz + z1 * sph + c_c * s_dot * x_F, sph)
        d_phi = Dual(phi, q + c_c * s_dot, 0.0)
        d_w = Dual(w, a_u + b_u * q, a_1 + b_1 * q)
        d_thf = Dual(th_f, c_c * s_dot, 0.0)
        d_cc = Dual(c_c, g_c * s_dot, 0.0)
    else:                                                      # direction b alone: the same b seeds
        d_xF = DualB(x_F, cph)
        d_zF = DualB(z_F, sph)
        d_phi = DualB(phi, 0.0)
        d_w = DualB(w, a_1 + b_1 * q)
        d_thf = DualB(th_f, 0.0)
        d_cc = DualB(c_c, 0.0)
    qd, e, sigma, U, chi, delta, _ = _kinematic(d_xF, d_zF, d_phi, d_w, d_thf, d_cc, cp, V_c, theta_c, z_clip,
                                                B_minus_W, rate)
    return x_F, z_F, th_f, c_c, phi, cph, sph, s_dot, z1, qd, e, sigma, U, chi, delta, gx, xp, zp


def adaptation_rates(theta_hat, cp, u, w, q, z1, z2, q_ref_dot):
    """Xi^_dot = H Gamma (eq 15 corrected, E10, E11), with the projection of m_u^, m_q^ (E13).

    Gamma = (-u_d_dot z1, -q_ref_dot z2, w q z1, u w z2, u|w| z2, w^2 z2, w|w| z2, u q z2, w|q| z2,
    q|q| z2, u|u| z1, w^2 z1, q^2 z1): the paper design passes z1, z2 and q_d_dot, the sampled
    design the compensated errors and r_c (docs/EQUATIONS.md 14.4).  Zero rates with ``adapt`` off.
    """
    if not cp.adapt:
        return _NO_RATES
    global _GAINS
    last, gains = _GAINS                                       # one read: another thread may replace the pair
    if last is not cp:                                         # the gains of this parameter set, read once
        gains = cp.gains_H()
        _GAINS = (cp, gains)
    H0, H1, H2, H3, H4, H5, H6, H7, H8, H9, H10, H11, H12 = gains
    au, aw, aq = abs(u), abs(w), abs(q)
    r0, r1 = H0 * (-cp.u_d_dot * z1), H1 * (-q_ref_dot * z2)   # H_i Gamma_i, Gamma in the order above
    m_min = cp.m_min
    if theta_hat[0] <= m_min and r0 < 0.0:                     # projection of m_u, m_q (E13)
        r0 = 0.0
    if theta_hat[1] <= m_min and r1 < 0.0:
        r1 = 0.0
    return (r0, r1, H2 * (w * q * z1), H3 * (u * w * z2), H4 * (u * aw * z2), H5 * (w * w * z2),
            H6 * (w * aw * z2), H7 * (u * q * z2), H8 * (w * aq * z2), H9 * (q * aq * z2), H10 * (u * au * z1),
            H11 * (w * w * z1), H12 * (q * q * z1))


def lyapunov_kinematic(x_F, z_F, e, k1):
    """V1 = (x_F^2 + z_F^2 + k1 e^2) / 2 (Theorem 1, with e = chi - delta)."""
    return 0.5 * (x_F * x_F + z_F * z_F + k1 * e * e)


def course_w(phi, w, theta_F, cp, V_c, theta_c):
    """chi_w = d chi / d w (s/m) at u = u_d: (G_x cos phi + G_z sin phi) / |G|^2 (E8), the gain by which a heave
    acceleration the design model misses enters the angle error's rate (docs/EQUATIONS.md 26.2)."""
    cph, sph = math.cos(phi), math.sin(phi)
    th_cf = theta_c + theta_F
    gx = cp.u_d * cph - w * sph + V_c * math.cos(th_cf)
    gz = cp.u_d * sph + w * cph + V_c * math.sin(th_cf)
    return (gx * cph + gz * sph) / (gx * gx + gz * gz)


def hidden_rates(cp, hidden, theta, z1, z2, e, chi_w):
    """Rates of the extended law's estimates (W z_G^, (B - W)^, M_trim^) (docs/EQUATIONS.md 26.3), with their
    projection.

    W z_G^_dot = -H_W z2 sin(theta), within [W_zG_min, W_zG_max];
    M_trim^_dot = H_T z2 cos(theta), within +-M_trim_max (the moment (x_G W - x_B B) cos(theta), nose-down);
    (B - W)^_dot = -H_B (z1 sin(theta) + k1 e chi_w cos(theta) / m_w + arm z2 cos(theta)), within
    +-B_minus_W_max (arm = ``buoyancy_arm``, the x offset of the centres: the moment of B - W).
    The sampled design passes the compensated errors z1_bar, z2_bar, e_bar (14.4: no windup under
    saturation).  A rate that would leave its bound at the bound is zero; an estimate off is held (rate 0).
    """
    W_hat, B_hat, T_hat = hidden
    st, ct = math.sin(theta), math.cos(theta)
    rW = rB = rT = 0.0
    if cp.adapt_restoring:
        rW = -cp.H_W_zG * z2 * st
        if (W_hat <= cp.W_zG_min and rW < 0.0) or (W_hat >= cp.W_zG_max and rW > 0.0):
            rW = 0.0
    if cp.adapt_buoyancy:
        rB = -cp.H_B_minus_W * (z1 * st + cp.k1 * e * chi_w * ct / cp.m_w + cp.buoyancy_arm * z2 * ct)
        lim = cp.B_minus_W_max
        if (B_hat <= -lim and rB < 0.0) or (B_hat >= lim and rB > 0.0):
            rB = 0.0
    if cp.adapt_trim:
        rT = cp.H_M_trim * z2 * ct
        lim = cp.M_trim_max
        if (T_hat <= -lim and rT < 0.0) or (T_hat >= lim and rT > 0.0):
            rT = 0.0
    return rW, rB, rT


def available_moment(cp, u):
    """The pitch moment the actuators can give (N.m, > 0) at the measured surge speed u (docs/EQUATIONS.md 26.5).

    thrusters: d (T_fwd + T_rev), pitch first (14.1); fins: -M_uuds u^2 delta_s_max, the stern planes'
    authority falling with u^2 (19.3; at least 1e-9); force: the told M_max.
    """
    if cp.actuators == "thrusters":
        return cp.thruster_d * (cp.T_fwd_max + cp.T_rev_max)
    if cp.actuators == "fins":
        return max(-cp.M_uuds * u * u * cp.delta_s_max, 1e-9)
    return cp.M_max
