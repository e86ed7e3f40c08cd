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

from .dual import _SINC_SERIES, Dual, atan, atan2, cos, sin, sinc, sqrt

_cos, _sin, _sqrt, _atan, _atan2 = math.cos, math.sin, math.sqrt, math.atan, math.atan2

__all__ = ["approach_angle", "LawOutput", "evaluate", "evaluate_reference", "lyapunov_kinematic",
           "errors_in_frame", "wrap_angle"]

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


def _kinematic(x_F, z_F, phi, w, theta_F, c_c, cp, V_c=None, theta_c=None):
    """The kinematic design of section 5 (E6, E8), on floats or Duals.

    Returns (q_d, e, sigma, U, chi, delta, s_dot).  phi = theta + theta_F is the
    pitch relative to the path; the nominal ground velocity in {F} is
    G = (u_d cos phi - w sin phi + V_c cos theta_CF, u_d sin phi + w cos phi + V_c sin theta_CF).
    """
    u_d = cp.u_d
    cph, sph = cos(phi), sin(phi)
    V_c = cp.V_c if V_c is None else V_c                       # told or estimated current (13.2)
    th_cf = (cp.theta_c if theta_c is None else theta_c) + theta_F   # theta_CF (eq 7)
    wx = u_d * cph - w * sph                                   # water-relative velocity in {F}
    wz = u_d * sph + w * cph
    gx = wx + V_c * cos(th_cf)                                 # nominal ground velocity in {F}
    gz = wz + V_c * sin(th_cf)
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


def _constants(cp):
    """Numbers of ``cp`` the law uses at every evaluation, looked up once per parameter set.

    ``cp`` is a frozen dataclass, so the numbers derived from it cannot change;
    the cache holds the last parameter object (compared by identity, and kept
    alive so that its id cannot be reused).
    """
    cached = _CONSTANTS
    if cached[0] is cp:
        return cached[1]
    consts = (cp.u_d, cp.k0, cp.eps, cp.k1, cp.k2, cp.k3, cp.k4, cp.k5, cp.V_c, cp.theta_c,
              cp.m_w, cp.m_uq, cp.Z_uw, cp.Z_wabsw, cp.sigma_min, cp.u_d_dot, bool(cp.adapt), cp.m_min,
              cp.gains_H(),
              -cp.m_uq * cp.u_d / cp.m_w,               # b(u_d) of heave_terms
              -cp.m_uq * 1.0 / cp.m_w,                  # b(1) of heave_terms
              -(1.0 / cp.k1))
    _CONSTANTS[:] = [cp, consts]
    return consts


_CONSTANTS = [None, None]
_C6 = 1.0 / 6.0
_C120 = 1.0 / 120.0


def evaluate(meas, s, theta_hat, cp, path, current=None):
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

    Notes
    -----
    This is :func:`evaluate_reference` (the Dual-number form that follows
    docs/EQUATIONS.md sections 5-6 line by line) with every Dual operation
    written out on three floats ``(value, direction a, direction b)``, in the
    operation order of :mod:`fmu_controller.dual`: the result is identical bit
    for bit (the benchmark ``benchmarks/macro_step.py`` checks it; only the
    sign of an exactly zero b-tangent may differ, which no output can see).
    Terms multiplied by a tangent that is zero by construction (the b
    components of phi, theta_F and c_c) are left out.  Forward mode never
    feeds a tangent back into a value, so the code is in four blocks: (1) the
    values of the kinematic law, (2) the tangents (q_d_dot and its u
    sensitivity), (3) the commands, (4) the adaptation rates; the profile of
    ``benchmarks/macro_step.py`` attributes time to them.  About 2.5x faster
    than the Dual form: the law runs once per macro step inside the
    controller FMU.
    """
    (u_d, k0, eps, k1, k2, k3, k4, k5, V_c, theta_c, m_w, m_uq, Z_uw, Z_wabsw, sigma_min, u_d_dot,
     adapt, m_min, H, b_ud, b_1, nk1) = _constants(cp)
    if current is not None:                                    # estimated current (section 13.2)
        V_c, theta_c = current
    x, z, theta, u, w, q = meas
    xp, zp, th_f, c_c, g_c = path.frame(s)
    dx, dz = x - xp, z - zp                                    # eq 5 (errors_in_frame)
    c, sn = _cos(th_f), _sin(th_f)
    x_F, z_F = dx * c - dz * sn, dx * sn + dz * c
    phi = theta + th_f
    z1 = u - u_d

    # (1) Values: the kinematic law of section 5 (E4-E8) -----------------------
    cph, sph = _cos(phi), _sin(phi)
    th_cf = theta_c + th_f                                     # theta_CF (eq 7)
    cth, sth = _cos(th_cf), _sin(th_cf)
    gx = u_d * cph - w * sph + V_c * cth                       # nominal ground velocity in {F}
    gz = u_d * sph + w * cph + V_c * sth
    s_dot = gx + k2 * x_F                                      # eq 9 corrected (E5)
    cs = c_c * s_dot
    wx = cph * u_d - w * sph                                   # water-relative velocity in {F}
    wz = sph * u_d + w * cph
    u2 = gx * gx + gz * gz
    U = _sqrt(u2)
    chi = _atan2(gz, gx)                                       # course relative to the path (E6)
    zsq = z_F * z_F
    zz = zsq + eps
    nk0 = -k0
    inv_zz = 1.0 / zz
    r = z_F * nk0 * inv_zz
    den = 1.0 + r * r
    delta = _atan(r)                                           # eq 8 corrected (E4)
    zz2 = zz * zz
    inv_zz2 = 1.0 / zz2
    f1 = (eps - zsq) * nk0 * inv_zz2
    inv_den = 1.0 / den
    dd = f1 * inv_den                                          # d delta / d z_F
    e = chi - delta
    if e > _PI:                                                # representative nearest delta
        e = e - _TWO_PI
    elif e <= -_PI:
        e = e + _TWO_PI
    zfd = gz + cs * x_F                                        # z_F_dot at u = u_d (eq 7)
    aw = abs(w)
    t2 = w * Z_wabsw
    inv_mw = 1.0 / m_w
    f0 = Z_uw * u_d
    av = (w * f0 + t2 * aw) * inv_mw                           # a(u_d, w) of heave_terms (E8)
    inv_u2 = 1.0 / u2
    cw = (gx * cph + gz * sph) * inv_u2                        # d chi / d w
    cf = (gx * wx + gz * wz) * inv_u2                          # d chi / d phi
    sig = cf + cw * b_ud                                       # gain sigma of q in chi_dot (E8)
    he = e * 0.5
    arg = delta + he
    ms = -_sin(arg)
    cg = _cos(arg)
    series = abs(he) < _SINC_SERIES                            # dual.sinc(e/2)
    if not series:
        ch = _cos(he)
        inv_he = 1.0 / he
        sc = _sin(he) * inv_he
    else:
        x2 = he * he
        x4 = x2 * x2
        sc = (1.0 - x2 * _C6) + x4 * _C120
    dv = cg * sc                                               # D = (sin chi - sin delta)/(chi - delta) (E6)
    t1 = z_F * nk1
    t1U = t1 * U
    num = t1U * dv - e * k3 - cs - cw * av + dd * zfd
    clamp = not sig >= sigma_min
    inv_q = 1.0 / (sigma_min if clamp else sig)
    q_d = num * inv_q                                          # eq 12 corrected, explicit

    # (2) Tangents: direction a gives q_d_dot, direction b d(q_d_dot)/du (section 5.4, E9).
    # Seeds: a = the vector field with the measured u and q, b = its derivative in u.
    zw = Z_wabsw * w * aw
    a_u, b_u = (Z_uw * u * w + zw) / m_w, -m_uq * u / m_w     # heave_terms(u, w)
    a_1 = (Z_uw * w + zw) / m_w - zw / m_w                     # a(1, w) - a(0, w) = d a/du (affine in u)
    xa, xb = gx + z1 * cph - s_dot * (1.0 + c_c * z_F), cph    # x_F
    za, zb = gz + z1 * sph + cs * x_F, sph                     # z_F
    pa = q + cs                                                # phi (b = 0)
    wa, wb = a_u + b_u * q, a_1 + b_1 * q                      # w
    ta = cs                                                    # theta_F (b = 0)
    ca = g_c * s_dot                                           # c_c (b = 0)
    cpha, spha = -sph * pa, cph * pa
    wxa = cpha * u_d - (wa * sph + w * spha)
    wxb = -(wb * sph)
    wza = spha * u_d + (wa * cph + w * cpha)
    wzb = wb * cph
    gxa = wxa + -sth * ta * V_c
    gxb = wxb
    gza = wza + cth * ta * V_c
    gzb = wzb
    p1, p2 = gxa * gx, gza * gz
    u2a = (p1 + p1) + (p2 + p2)
    p1, p2 = gxb * gx, gzb * gz
    u2b = (p1 + p1) + (p2 + p2)
    kU = 0.5 / U
    Ua, Ub = kU * u2a, kU * u2b
    chia = (gx * gza - gz * gxa) / u2
    chib = (gx * gzb - gz * gxb) / u2
    p1, p2 = za * z_F, zb * z_F
    zza, zzb = p1 + p1, p2 + p2
    ra = (za * nk0 - r * zza) * inv_zz
    rb = (zb * nk0 - r * zzb) * inv_zz
    dla, dlb = inv_den * ra, inv_den * rb
    n2a, n2b = -zza * nk0, -zzb * nk0
    p1, p2 = zza * zz, zzb * zz
    zz2a, zz2b = p1 + p1, p2 + p2
    f1a = (n2a - f1 * zz2a) * inv_zz2
    f1b = (n2b - f1 * zz2b) * inv_zz2
    p1, p2 = ra * r, rb * r
    dena, denb = p1 + p1, p2 + p2
    dda = (f1a - dd * dena) * inv_den
    ddb = (f1b - dd * denb) * inv_den
    ea, eb = chia - dla, chib - dlb
    sda, sdb = gxa + xa * k2, gxb + xb * k2
    csa, csb = ca * s_dot + c_c * sda, c_c * sdb
    zfda = gza + (csa * x_F + cs * xa)
    zfdb = gzb + (csb * x_F + cs * xb)
    t2a, t2b = wa * Z_wabsw, wb * Z_wabsw
    if w > 0.0:
        awa, awb = wa, wb
    elif w < 0.0:
        awa, awb = -wa, -wb
    else:
        awa = awb = 0.0
    aa = (wa * f0 + (t2a * aw + t2 * awa)) * inv_mw
    ab = (wb * f0 + (t2b * aw + t2 * awb)) * inv_mw
    cwa = (((gxa * cph + gx * cpha) + (gza * sph + gz * spha)) - cw * u2a) * inv_u2
    cwb = ((gxb * cph + gzb * sph) - cw * u2b) * inv_u2
    cfa = (((gxa * wx + gx * wxa) + (gza * wz + gz * wza)) - cf * u2a) * inv_u2
    cfb = (((gxb * wx + gx * wxb) + (gzb * wz + gz * wzb)) - cf * u2b) * inv_u2
    siga, sigb = cfa + cwa * b_ud, cfb + cwb * b_ud
    hea, heb = ea * 0.5, eb * 0.5
    cga, cgb = ms * (dla + hea), ms * (dlb + heb)
    if not series:
        sca = (ch * hea - sc * hea) * inv_he
        scb = (ch * heb - sc * heb) * inv_he
    else:
        p1, p2 = hea * he, heb * he
        x2a, x2b = p1 + p1, p2 + p2
        p1, p2 = x2a * x2, x2b * x2
        sca = -(x2a * _C6) + (p1 + p1) * _C120
        scb = -(x2b * _C6) + (p2 + p2) * _C120
    dva, dvb = cga * sc + cg * sca, cgb * sc + cg * scb
    t1a, t1b = za * nk1, zb * nk1
    t1a, t1b = t1a * U + t1 * Ua, t1b * U + t1 * Ub
    t1a, t1b = t1a * dv + t1U * dva, t1b * dv + t1U * dvb
    numa = t1a - ea * k3 - csa - (cwa * av + cw * aa) + (dda * zfd + dd * zfda)
    numb = t1b - eb * k3 - csb - (cwb * av + cw * ab) + (ddb * zfd + dd * zfdb)
    if clamp:
        q_d_dot, q1 = numa * inv_q, numb * inv_q
    else:
        q_d_dot = (numa - q_d * siga) * inv_q                  # q_d, its exact time derivative,
        q1 = (numb - q_d * sigb) * inv_q                       # and d(q_d_dot)/du

    # (3) Commands, eq 11/14 corrected (section 6) ------------------------------
    q0 = q_d_dot - z1 * q1                       # part of q_d_dot at u = u_d
    z2 = q - q_d
    (m_u, m_q, m_wq, M_uw, M_uabsw, M_ww, M_wabsw, M_uq, M_wabsq, M_qabsq, X_uu, X_ww,
     X_qq) = theta_hat
    au, aq = abs(u), abs(q)
    d_u_hat = X_uu * u * au + X_ww * w * w + X_qq * q * q + m_wq * w * q
    d_q_hat = (M_qabsq * q * aq + M_uq * u * q + M_ww * w * w + M_uw * u * w + M_uabsw * u * aw
               + M_wabsq * w * aq + M_wabsw * w * aw)
    cross = x_F * cph + z_F * sph + k1 * e * eb                # z1 terms of V1_dot
    X = m_u * u_d_dot - d_u_hat - k4 * z1 - cross + m_q * q1 * z2          # eq 11/14 corrected
    M = m_q * q0 - d_q_hat - k1 * sig * e - k5 * z2                        # eq 11/14 corrected
    # V1 + the kinetic terms with the estimates
    V = 0.5 * (x_F * x_F + z_F * z_F + k1 * e * e) + 0.5 * m_u * z1 * z1 + 0.5 * m_q * z2 * z2

    # (4) Adaptation, eq 15: Xi_hat_dot = H Gamma, with projection (E13) ----------
    if adapt:
        (H0, H1, H2, H3, H4, H5, H6, H7, H8, H9, H10, H11, H12) = H
        r0 = H0 * (-u_d_dot * z1)
        r1 = H1 * (-q_d_dot * z2)
        if theta_hat[0] <= m_min and r0 < 0.0:                 # projection of m_u, m_q (E13)
            r0 = 0.0
        if theta_hat[1] <= m_min and r1 < 0.0:
            r1 = 0.0
        rates = (r0, r1, H2 * (w * q * z1), H3 * (u * w * z2), H4 * (u * aw * z2), H5 * (w * w * z2),
                 H6 * (w * aw * z2), H7 * (u * q * z2), H8 * (w * aq * z2), H9 * (q * aq * z2),
                 H10 * (u * au * z1), H11 * (w * w * z1), H12 * (q * q * z1))
    else:
        rates = _NO_RATES

    return LawOutput(X, M, s_dot, rates, x_F, z_F, th_f, c_c, delta, chi, e, phi, q_d, q_d_dot,
                     sig, z1, z2, U, V, 1.0 if s >= path.length else 0.0)


_NO_RATES = (0.0,) * 13


def evaluate_reference(meas, s, theta_hat, cp, path, current=None):
    """Evaluate the whole law at one instant with Dual numbers (the reference form of :func:`evaluate`).

    Follows docs/EQUATIONS.md sections 5-6 line by line through :func:`_kinematic`;
    :func:`evaluate` computes the same numbers about four times faster.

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
    V_c, theta_c = (cp.V_c, cp.theta_c) if current is None else current
    th_cf = theta_c + th_f
    gx = u_d * cph - w * sph + V_c * math.cos(th_cf)
    gz = u_d * sph + w * cph + V_c * math.sin(th_cf)
    s_dot = gx + cp.k2 * x_F
    a_u, b_u = heave_terms(u, w, cp.m_w, cp.m_uq, cp.Z_uw, cp.Z_wabsw)
    # heave is affine in u: d(w_dot)/du = [a(1, w) - a(0, w)] + [b(1) - b(0)] q
    a_1, b_1 = heave_terms(1.0, w, cp.m_w, cp.m_uq, cp.Z_uw, cp.Z_wabsw)
    a_0, b_0 = heave_terms(0.0, w, cp.m_w, cp.m_uq, cp.Z_uw, cp.Z_wabsw)
    a_1, b_1 = a_1 - a_0, b_1 - b_0
    d_xF = Dual(x_F, gx + z1 * cph - s_dot * (1.0 + c_c * z_F), cph)
    d_zF = Dual(z_F, gz + z1 * sph + c_c * s_dot * x_F, sph)
    d_phi = Dual(phi, q + c_c * s_dot, 0.0)
    d_w = Dual(w, a_u + b_u * q, a_1 + b_1 * q)
    d_thf = Dual(th_f, c_c * s_dot, 0.0)
    d_cc = Dual(c_c, g_c * s_dot, 0.0)
    qd, e, sigma, U, chi, delta, _ = _kinematic(d_xF, d_zF, d_phi, d_w, d_thf, d_cc, cp, V_c, theta_c)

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
