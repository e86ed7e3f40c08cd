"""6-DOF equations of motion of the truth plant (pure, standard library only, plain float arithmetic).

docs/EQUATIONS.md section 17.  Fossen's vector form relative to the water (Fossen 2021, *Handbook
of Marine Craft Hydrodynamics and Motion Control*, 2nd ed.; equation numbers below are those of
the 2011 first edition where the 2nd edition was not at hand, marked "2011"):

    M nu_r_dot + C(nu_r) nu_r + D(nu_r) nu_r + g(eta) = tau,        nu_r = nu - nu_c

valid for an irrotational current constant in {n} (Fossen's Property 8.1, 2011 section 8.3: with
C_RB independent of the linear velocity, M_RB nu_dot + C_RB(nu) nu = M_RB nu_r_dot + C_RB(nu_r) nu_r);
the current is held over each communication step (its drift, section 17.2, is advanced between
steps), so the state is nu_r, continuous, as the 3-DOF plant's u, w.

* M = M_RB + M_A (M_RB eq 3.44, 2011; M_A with Prestero's cross terms Y_rdot, Z_qdot, M_wdot,
  N_vdot), :mod:`fmu_6dof.model`;
* C(nu_r) nu_r of the symmetric part of M in the cross-product form of Fossen's Theorem 3.2
  (eq 3.46, 2011; the same form for M_RB and M_A, as his ``m2c``): with P = M_11 v + M_12 omega and
  L = M_21 v + M_22 omega the left-hand side has the force omega x P and the moment v x P + omega x L,
  so nu^T C(nu) nu = 0: kinetic energy is conserved without damping;
* D(nu_r) nu_r and the lift: Prestero's cross-flow drag, the body-lift residuals of his lumped
  coefficients (section 17.4), the fin lift with the effective angle and stall and the propeller
  (:mod:`auvcore.propulsion`), with the damping forms shared with the 3-DOF plant
  (:func:`auvcore.model.surge_damping`, :func:`~auvcore.model.cross_flow_force`,
  :func:`~auvcore.model.pitch_damping`: yaw is the pitch form in (u, v, r), sway the heave form);
* g(eta): :func:`auvcore.model.restoring` (eq 4.6, 2011), the one function both plants call;
* kinematics: p_dot = R(q) v_r + v_c (the current added in {n}), q_dot = 1/2 T(q) omega with the
  unit quaternion q = (eta, eps1, eps2, eps3) (Fossen 2021, section 2.2.2), renormalised after
  every RK4 step.

State (13 floats): ``(x, y, z, e0, e1, e2, e3, u, v, w, p, q, r)``: NED position (m), unit
quaternion, body velocities relative to the water (m/s) and angular rates (rad/s), all NED.
"""
import math

from auvcore.actuators import clamp, lag_factors, servo_step, thrust_target
from auvcore.model import cross_flow_force, pitch_damping, restoring, surge_damping
from auvcore.propulsion import fin_effective_angle, fin_lift, propeller_thrust, propeller_torque

__all__ = ["derivatives", "rk4_step", "integrate", "step", "quaternion", "euler", "euler_of", "rotation", "fin_forces",
           "propeller_forces", "emergence"]


def quaternion(phi, theta, psi):
    """Unit quaternion (e0, e1, e2, e3) of the zyx Euler angles (NED; Fossen 2021, section 2.2.3)."""
    c1, s1 = math.cos(0.5 * phi), math.sin(0.5 * phi)
    c2, s2 = math.cos(0.5 * theta), math.sin(0.5 * theta)
    c3, s3 = math.cos(0.5 * psi), math.sin(0.5 * psi)
    return (c1 * c2 * c3 + s1 * s2 * s3, s1 * c2 * c3 - c1 * s2 * s3,
            c1 * s2 * c3 + s1 * c2 * s3, c1 * c2 * s3 - s1 * s2 * c3)


def rotation(e0, e1, e2, e3):
    """R_b^n of a unit quaternion (flat 3 x 3, row-major; Fossen 2021, section 2.2.2)."""
    return (1.0 - 2.0 * (e2 * e2 + e3 * e3), 2.0 * (e1 * e2 - e3 * e0), 2.0 * (e1 * e3 + e2 * e0),
            2.0 * (e1 * e2 + e3 * e0), 1.0 - 2.0 * (e1 * e1 + e3 * e3), 2.0 * (e2 * e3 - e1 * e0),
            2.0 * (e1 * e3 - e2 * e0), 2.0 * (e2 * e3 + e1 * e0), 1.0 - 2.0 * (e1 * e1 + e2 * e2))


def euler(e0, e1, e2, e3):
    """Roll, pitch, yaw (NED, rad) of a unit quaternion (Fossen 2021, section 2.2.3); pitch in [-pi/2, pi/2].

    phi = atan2(R32, R33), theta = atan2(-R31, hypot(R32, R33)) (= -asin R31, without asin's loss of
    half the digits near +-pi/2), psi = atan2(R21, R11) of R = R_b^n (zyx; docs/EQUATIONS.md 17.1).
    Near theta = +-pi/2 roll and yaw become one angle (gimbal lock): R32, R33, R21, R11 are all of the
    order c = cos(theta), so each of phi and psi is only good to eps / c, but the combination the
    rotation depends on, phi - psi (theta > 0) or phi + psi (theta < 0), is atan2 of R12, R22, which
    stay of order 1.  Within c < 1e-4 (0.0057 deg of the lock) phi is therefore taken from that
    combination and psi: the three angles then rebuild R to rounding, and psi is the heading of the
    body x axis as well as it is defined (tests/core/test_attitude.py).
    """
    return euler_of(rotation(e0, e1, e2, e3))


def euler_of(R):
    """:func:`euler` from the quaternion's rotation R = :func:`rotation` (the entries it reads are formed there by
    the same operations, so the angles are the same bit for bit)."""
    r11, r12, _, r21, r22, _, r31, r32, r33 = R
    c = math.hypot(r32, r33)
    psi = math.atan2(r21, r11)
    if c >= 1e-4:
        return math.atan2(r32, r33), math.atan2(-r31, c), psi
    phi = psi + math.atan2(r12, r22) if r31 < 0.0 else math.atan2(-r12, r22) - psi
    return math.atan2(math.sin(phi), math.cos(phi)), math.atan2(-r31, c), psi


def fin_forces(u, v, w, q, r, ds, dr, md):
    """Stern-plane pair and rudder pair forces ``(Y, Z, M, N)`` (NED), section 17.5.

    One fin's lift 1/2 rho C_L(alpha_eff) S u^2 (:func:`auvcore.propulsion.fin_lift`); the stern
    planes at x_fin see the local heave w - x_fin q, alpha_s = delta_s + atan2(w - x_fin q, u),
    Z = -2 L, M = -x_fin Z; the rudders the local sway v + x_fin r, alpha_r = delta_r - atan2(v +
    x_fin r, u), Y = 2 L, N = x_fin Y (Prestero's signs: Z_uuds < 0, Y_uudr > 0).
    """
    xf, rho, CLa, S, st = md.x_fin, md.rho, md.C_L_alpha, md.S_fin, md.alpha_stall
    Zs = -2.0 * fin_lift(fin_effective_angle(ds, u, xf * q - w), u, rho, CLa, S, st)
    Yr = 2.0 * fin_lift(fin_effective_angle(dr, u, v + xf * r), u, rho, CLa, S, st)
    return Yr, Zs, -xf * Zs, xf * Yr


def propeller_forces(n, u, md):
    """Propeller surge force on the hull (1 - t) T and roll moment -Q (N, N.m), section 17.5.

    :func:`auvcore.propulsion.propeller_thrust` and ``propeller_torque`` at the advance speed
    (1 - w) u; the roll moment on the hull is the reaction -Q (Prestero: K_prop = -0.543 N.m at
    cruise).
    """
    ua = (1.0 - md.wake) * u
    return ((1.0 - md.t_ded) * propeller_thrust(n, ua, md.rho, md.prop_D, md.K_T0, md.K_T1),
            -propeller_torque(n, ua, md.rho, md.prop_D, md.K_Q0, md.K_Q1))


def emergence(z, r31, half):
    """``(f, x_c)``: the fraction f of the hull above the surface z = 0 and the body x of the submerged part's middle.

    docs/EQUATIONS.md 17.13.  The hull is the segment xi in [-half, half] of the body x axis; its point xi is at
    depth z + R31 xi (R31 = -sin theta).  f = 0, x_c = 0 when it is all under water; f = 1 when all out.
    """
    if r31 == 0.0 or (z + r31 * half >= 0.0 and z - r31 * half >= 0.0):
        return (0.0, 0.0) if z >= 0.0 else (1.0, 0.0)
    x0 = -z / r31                       # where the hull meets the surface
    lo, hi = (max(-half, x0), half) if r31 > 0.0 else (-half, min(half, x0))
    if hi <= lo:
        return 1.0, 0.0
    return 1.0 - (hi - lo) / (2.0 * half), 0.5 * (lo + hi)


def derivatives(s, md, X_ext, M_ext, ds, dr, n, cn, ce, cd):
    """Time derivative of the 13-state (section 17.1-17.5).

    Parameters
    ----------
    s : tuple of 13 floats
        ``(x, y, z, e0, e1, e2, e3, u, v, w, p, q, r)``.
    md : fmu_6dof.model.Model
    X_ext, M_ext : float
        Surge force (N) and pitch moment (N.m, NED) applied directly (force inputs or thrusters).
    ds, dr : float
        Stern-plane and rudder angles (rad, Prestero's signs).
    n : float
        Propeller rate (rev/s); 0: no propeller.
    cn, ce, cd : float
        Current in {n} (m/s).
    """
    x, y, z, e0, e1, e2, e3, u, v, w, p, q, r = s
    r11 = 1.0 - 2.0 * (e2 * e2 + e3 * e3)
    r12 = 2.0 * (e1 * e2 - e3 * e0)
    r13 = 2.0 * (e1 * e3 + e2 * e0)
    r21 = 2.0 * (e1 * e2 + e3 * e0)
    r22 = 1.0 - 2.0 * (e1 * e1 + e3 * e3)
    r23 = 2.0 * (e2 * e3 - e1 * e0)
    r31 = 2.0 * (e1 * e3 - e2 * e0)
    r32 = 2.0 * (e2 * e3 + e1 * e0)
    r33 = 1.0 - 2.0 * (e1 * e1 + e2 * e2)
    (X_uu, X_ww, X_qq, X_wq, Y_uv, Y_vv, Y_rr, Y_ur, Z_uw, Z_ww, Z_qq, Z_uq, K_pp, M_qq, M_uq, M_w2, M_uw,
     M_uabsw, M_wabsq, M_ww, N_rr, N_ur, N_v2, N_uv, N_uabsv, N_vabsr, N_vv) = md.hot
    # forces and moments on the right-hand side, NED (the residuals *_res of section 17.4)
    fx = X_ext + surge_damping(u, w, q, X_uu, X_ww, X_qq, X_wq)
    if md.surge_lateral:
        fx += md.X_vv * v * v + md.X_rr_res * r * r + md.X_vr_res * v * r
    fy = cross_flow_force(u, v, Y_uv, Y_vv) + Y_rr * r * abs(r) + Y_ur * u * r
    fz = cross_flow_force(u, w, Z_uw, Z_ww) + Z_qq * q * abs(q) + Z_uq * u * q
    fk = K_pp * p * abs(p)
    fm = M_ext + pitch_damping(u, w, q, M_qq, M_uq, M_w2, M_uw, M_uabsw, M_wabsq, M_ww)
    fn = pitch_damping(u, v, r, N_rr, N_ur, N_v2, N_uv, N_uabsv, N_vabsr, N_vv)
    # the sea surface (17.13): only when some of the hull may be above z = 0, so deeper runs are unchanged
    d = z - md.z_surface                      # depth below the sea surface
    surfaced = md.surface and d < md.hull_half
    B, x_B = md.B, md.x_B
    fins_wet = prop_wet = True
    if surfaced:
        f_out, x_c = emergence(d, r31, md.hull_half)
        if f_out > 0.0:
            B, x_B = md.B * (1.0 - f_out), x_c
            fins_wet = d + r31 * md.x_fin >= 0.0
            prop_wet = d - r31 * md.hull_half >= 0.0
    if md.fins and fins_wet:
        Yf, Zf, Mf, Nf = fin_forces(u, v, w, q, r, ds, dr, md)
        fy += Yf
        fz += Zf
        fm += Mf
        fn += Nf
    if n != 0.0 and prop_wet:
        Xp, Kp = propeller_forces(n, u, md)
        fx += Xp
        fk += Kp
    if md.restoring:
        gx, gy, gz, gk, gm, gn = restoring(r31, r32, r33, md.W, B, md.x_G, md.y_G, md.z_G,
                                           x_B, md.y_B, md.z_B)
        fx += gx
        fy += gy
        fz += gz
        fk += gk
        fm += gm
        fn += gn
    # Coriolis and centripetal terms of M (Fossen 2021 Theorem 3.2, eq 3.46 of 2011): on the right-hand side
    # (P, L) = Msym nu: md.momentum forms these sums without the zero entries' terms (the same values,
    # fmu_6dof.model.sparse_product); these are the sums in full, for a model without it
    momentum = md.momentum
    if momentum is not None:
        Px, Py, Pz, Lx, Ly, Lz = momentum(u, v, w, p, q, r)
    else:
        S = md.Msym
        Px = S[0] * u + S[1] * v + S[2] * w + S[3] * p + S[4] * q + S[5] * r
        Py = S[6] * u + S[7] * v + S[8] * w + S[9] * p + S[10] * q + S[11] * r
        Pz = S[12] * u + S[13] * v + S[14] * w + S[15] * p + S[16] * q + S[17] * r
        Lx = S[18] * u + S[19] * v + S[20] * w + S[21] * p + S[22] * q + S[23] * r
        Ly = S[24] * u + S[25] * v + S[26] * w + S[27] * p + S[28] * q + S[29] * r
        Lz = S[30] * u + S[31] * v + S[32] * w + S[33] * p + S[34] * q + S[35] * r
    fx -= q * Pz - r * Py
    fy -= r * Px - p * Pz
    fz -= p * Py - q * Px
    fk -= v * Pz - w * Py + q * Lz - r * Ly
    fm -= w * Px - u * Pz + r * Lx - p * Lz
    fn -= u * Py - v * Px + p * Ly - q * Lx
    kinematics = (r11 * u + r12 * v + r13 * w + cn,
                  r21 * u + r22 * v + r23 * w + ce,
                  r31 * u + r32 * v + r33 * w + cd,
                  -0.5 * (e1 * p + e2 * q + e3 * r),
                  0.5 * (e0 * p - e3 * q + e2 * r),
                  0.5 * (e3 * p + e0 * q - e1 * r),
                  0.5 * (-e2 * p + e1 * q + e0 * r))
    accel = md.accel                  # nu_dot = Minv f without the zero entries' terms (as momentum above)
    if accel is not None:
        return kinematics + accel(fx, fy, fz, fk, fm, fn)
    A = md.Minv
    return kinematics + (
            A[0] * fx + A[1] * fy + A[2] * fz + A[3] * fk + A[4] * fm + A[5] * fn,
            A[6] * fx + A[7] * fy + A[8] * fz + A[9] * fk + A[10] * fm + A[11] * fn,
            A[12] * fx + A[13] * fy + A[14] * fz + A[15] * fk + A[16] * fm + A[17] * fn,
            A[18] * fx + A[19] * fy + A[20] * fz + A[21] * fk + A[22] * fm + A[23] * fn,
            A[24] * fx + A[25] * fy + A[26] * fz + A[27] * fk + A[28] * fm + A[29] * fn,
            A[30] * fx + A[31] * fy + A[32] * fz + A[33] * fk + A[34] * fm + A[35] * fn)


def rk4_step(s, md, h, X_ext, M_ext, ds, dr, n, cn, ce, cd):
    """One classical RK4 step of length h with the actuation held; the quaternion renormalised after it.

    Written out per state (no zip, no list): each stage state x + (h/2) k, x + h k and the update
    x + h/6 (k1 + 2 k2 + 2 k3 + k4) is formed by the same operations in the same order as the loops
    over the 13 states would form it.
    """
    f = derivatives
    (x0, x1, x2, x3, x4, x5, x6, x7, x8, x9, x10, x11, x12) = s
    k1 = f(s, md, X_ext, M_ext, ds, dr, n, cn, ce, cd)
    (a0, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10, a11, a12) = k1
    hh = 0.5 * h
    k2 = f((x0 + hh * a0, x1 + hh * a1, x2 + hh * a2, x3 + hh * a3, x4 + hh * a4, x5 + hh * a5,
              x6 + hh * a6, x7 + hh * a7, x8 + hh * a8, x9 + hh * a9, x10 + hh * a10, x11 + hh * a11,
              x12 + hh * a12),
           md, X_ext, M_ext, ds, dr, n, cn, ce, cd)
    (b0, b1, b2, b3, b4, b5, b6, b7, b8, b9, b10, b11, b12) = k2
    k3 = f((x0 + hh * b0, x1 + hh * b1, x2 + hh * b2, x3 + hh * b3, x4 + hh * b4, x5 + hh * b5,
              x6 + hh * b6, x7 + hh * b7, x8 + hh * b8, x9 + hh * b9, x10 + hh * b10, x11 + hh * b11,
              x12 + hh * b12),
           md, X_ext, M_ext, ds, dr, n, cn, ce, cd)
    (c0, c1, c2, c3, c4, c5, c6, c7, c8, c9, c10, c11, c12) = k3
    k4 = f((x0 + h * c0, x1 + h * c1, x2 + h * c2, x3 + h * c3, x4 + h * c4, x5 + h * c5, x6 + h * c6,
              x7 + h * c7, x8 + h * c8, x9 + h * c9, x10 + h * c10, x11 + h * c11, x12 + h * c12),
           md, X_ext, M_ext, ds, dr, n, cn, ce, cd)
    (d0, d1, d2, d3, d4, d5, d6, d7, d8, d9, d10, d11, d12) = k4
    h6 = h / 6.0
    y0 = x0 + h6 * (a0 + 2.0 * b0 + 2.0 * c0 + d0)
    y1 = x1 + h6 * (a1 + 2.0 * b1 + 2.0 * c1 + d1)
    y2 = x2 + h6 * (a2 + 2.0 * b2 + 2.0 * c2 + d2)
    y3 = x3 + h6 * (a3 + 2.0 * b3 + 2.0 * c3 + d3)
    y4 = x4 + h6 * (a4 + 2.0 * b4 + 2.0 * c4 + d4)
    y5 = x5 + h6 * (a5 + 2.0 * b5 + 2.0 * c5 + d5)
    y6 = x6 + h6 * (a6 + 2.0 * b6 + 2.0 * c6 + d6)
    y7 = x7 + h6 * (a7 + 2.0 * b7 + 2.0 * c7 + d7)
    y8 = x8 + h6 * (a8 + 2.0 * b8 + 2.0 * c8 + d8)
    y9 = x9 + h6 * (a9 + 2.0 * b9 + 2.0 * c9 + d9)
    y10 = x10 + h6 * (a10 + 2.0 * b10 + 2.0 * c10 + d10)
    y11 = x11 + h6 * (a11 + 2.0 * b11 + 2.0 * c11 + d11)
    y12 = x12 + h6 * (a12 + 2.0 * b12 + 2.0 * c12 + d12)
    inv = 1.0 / math.sqrt(y3 * y3 + y4 * y4 + y5 * y5 + y6 * y6)
    return (y0, y1, y2, y3 * inv, y4 * inv, y5 * inv, y6 * inv, y7, y8, y9, y10, y11, y12)


def integrate(s, md, h, max_substep, X_ext=0.0, M_ext=0.0, ds=0.0, dr=0.0, n=0.0, current=(0.0, 0.0, 0.0)):
    """RK4 over h in ceil(h / max_substep) equal substeps with the actuation held (no actuator dynamics)."""
    k = max(1, int(math.ceil(h / max_substep - 1e-9)))
    dt = h / k
    cn, ce, cd = current
    for _ in range(k):
        s = rk4_step(s, md, dt, X_ext, M_ext, ds, dr, n, cn, ce, cd)
    return s


def step(s, act, cmd, md, p, mode, h, current):
    """Advance the state and the actuators over one communication step h (section 17.5, 17.7).

    Parameters
    ----------
    s : tuple of 13 floats
        The state.
    act : tuple
        Actuator states ``(T1, T2, n, delta_s, delta_r)``.
    cmd : tuple
        Inputs ``(X, M, T1, T2, delta_s, n_prop, delta_r)`` (M nose-down, as the port).
    md : Model
    p : SixDofParams
        Actuator limits and lags, ``max_substep``.
    mode : {"force", "thrusters", "fins"}
    h : float
    current : (cn, ce, cd)

    Returns
    -------
    (state, act, applied)
        ``applied = (X_applied, M_applied_NED, delta_s_mean, delta_r_mean, n_mean)`` of the last substep.

    Each substep: the thrusters' and the propeller's first-order lags solved exactly (the substep
    driven by the mean over it, as the 3-DOF plant's thrusters, docs/EQUATIONS.md 14.1), the fin
    servos (rate limit and lag, :func:`auvcore.actuators.servo_step`) likewise, then one RK4 step.
    """
    X, M, T1c, T2c, dsc, nc, drc = cmd
    T1, T2, n, ds, dr = act
    k = max(1, int(math.ceil(h / p.max_substep - 1e-9)))
    dt = h / k
    cn, ce, cd = current
    dmax = p.fin_delta_max
    dr_target = clamp(drc, -dmax, dmax)
    Xa = Ma = 0.0
    n_mean = ds_mean = 0.0
    if mode == "thrusters":
        fwd, rev, d = p.T_fwd_max, p.T_rev_max, p.thruster_d
        g1, g2 = thrust_target(T1c, fwd, rev), thrust_target(T2c, fwd, rev)
        decay, mean = lag_factors(dt, p.thruster_tau)
    elif mode == "fins":
        ds_target = clamp(dsc, -dmax, dmax)
        n_target = clamp(nc, -md.n_max, md.n_max)
        decay, mean = lag_factors(dt, p.prop_tau)
    else:
        Xa, Ma = X, -M
    for _ in range(k):
        dr, dr_mean = servo_step(dr, dr_target, p.fin_tau, p.fin_rate_max, dt)
        if mode == "thrusters":
            m1 = g1 + (T1 - g1) * mean
            m2 = g2 + (T2 - g2) * mean
            Xa, Ma = m1 + m2, -d * (m1 - m2)
            s = rk4_step(s, md, dt, Xa, Ma, 0.0, dr_mean, 0.0, cn, ce, cd)
            T1 = g1 + (T1 - g1) * decay
            T2 = g2 + (T2 - g2) * decay
        elif mode == "fins":
            n_mean = n_target + (n - n_target) * mean
            n = n_target + (n - n_target) * decay
            ds, ds_mean = servo_step(ds, ds_target, p.fin_tau, p.fin_rate_max, dt)
            s = rk4_step(s, md, dt, 0.0, 0.0, ds_mean, dr_mean, n_mean, cn, ce, cd)
        else:
            s = rk4_step(s, md, dt, Xa, Ma, 0.0, dr_mean, 0.0, cn, ce, cd)
    return s, (T1, T2, n, ds, dr), (Xa, Ma, ds_mean, dr_mean, n_mean)
