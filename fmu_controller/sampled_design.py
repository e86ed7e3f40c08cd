"""The sampled design of the law (``design = "sampled"``): docs/EQUATIONS.md section 14.

Pure functions and one small state class (standard library and :mod:`auvcore`
only).  The kinematic design is the paper's (section 5, the same
:func:`fmu_controller.law.kinematic_duals`); what changes is how the law is
sampled and how it respects what the actuators can give:

* **Prediction over the hold (14.2).**  The command computed at t_n is held
  over [t_n, t_n + h].  The law is evaluated at the state predicted to the
  middle of that interval, tau = h/2 (+ ``measurement_delay``), with the
  controller's own model (kinematics, known heave, the estimated surge and
  pitch equations) driven by the force and moment it holds, so that the held
  value is the continuous law's value at the midpoint: a hold error of O(h^2)
  instead of O(h).  h is the length of the step just taken (0 before the
  first step: no prediction at initialization).
* **Command filter (14.3).**  The raw virtual control q_d0 of eq (12)
  (corrected) is not differentiated; it passes a second-order filter with a
  magnitude limit q_max and a rate limit q_dot_max,

      q_c_dot = r_c,   r_c_dot = 2 zeta w (S_R(w / (2 zeta) (S_M(q_d0) - q_c)) - r_c),

  whose states give the pitch-rate command q_c and its derivative r_c
  (|r_c| <= q_dot_max), so the torque the law asks for stays bounded.
* **Compensated errors (14.4).**  xi_e, xi_1, xi_2 remove from the errors the
  part caused by the filter and by the actuator limits:

      xi_e_dot = -k3 xi_e + sigma (q_c - q_d0 + xi_2)
      xi_1_dot = (-k4 xi_1 + X_a - X) / m_u_hat
      xi_2_dot = (-k5 xi_2 + M_a - M) / m_q_hat

  with X_a, M_a what the allocation (or the told limits) can give; the
  adaptation runs on z1_bar = z1 - xi_1 and z2_bar = z2 - xi_2 (anti-windup
  by construction: a saturated actuator does not drive the estimates), the
  cross term of M on e_bar = e - xi_e.
* **Accurate internal states (14.5).**  s by the exact solution of its
  error dynamics with the midpoint coefficients frozen over the step (an
  exponential integrator: the stiff rate k2 is solved, not stepped); the
  filter and the compensators by RK4 substeps (|lambda dt| <= 0.25 for their
  fastest rate); the estimates with the midpoint rates.
"""
import math
from collections import namedtuple

from auvcore.allocation import allocate, allocate_fins, split
from auvcore.frame import errors_in_frame
from auvcore.model import heave_terms, kinematics, pitch_damping, surge_damping
from fmu_controller.law import (LawOutput, adaptation_rates, available_moment, buoyancy_force, course_w,
                                hidden_rates, kinematic_duals, lyapunov_kinematic, pitch_torque, restoring_moment)

__all__ = ["SampledOutput", "SampledDesign", "predict", "command_filter_rates", "allocate_commands"]

#: The law's output fields (port names), then the thrust commands, what the actuators give, the
#: forcing the step integration needs (``aux``), the rates of the extended law's estimates
#: (W z_G^, (B - W)^; docs/EQUATIONS.md 26.3) and the pitch moment available (N.m, 26.5).
SampledOutput = namedtuple("SampledOutput", LawOutput._fields + ("T1", "T2", "X_a", "M_a", "aux", "hidden_dot",
                                                                 "M_avail"))


def _model_rates(y, X, M, th, cp, V_c, theta_c, hidden=None):
    """Rates of (x, z, theta, u, w, q) under the controller's model: eq (1), eq (3) with the estimates
    (and the extended law's W z_G^, (B - W)^ where they are adapted: ``hidden``, docs/EQUATIONS.md 26)."""
    if hidden is not None:
        return _model_rates_hidden(y, X, M, th, cp, V_c, theta_c, hidden)
    _, _, theta, u, w, q = y
    m_u, m_q, m_wq, M_uw, M_uabsw, M_ww, M_wabsw, M_uq, M_wabsq, M_qabsq, X_uu, X_ww, X_qq = th
    xd, zd, thd = kinematics(theta, u, w, q, V_c, theta_c)
    a, b = heave_terms(u, w, cp.m_w, cp.m_uq, cp.Z_uw, cp.Z_wabsw)
    d_q = pitch_damping(u, w, q, M_qabsq, M_uq, M_ww, M_uw, M_uabsw, M_wabsq, M_wabsw)
    if cp.W_zG_known != 0.0:                                   # the known restoring moment (EQUATIONS 19.4)
        d_q = d_q + restoring_moment(theta, cp.W_zG_known)
    d_u = surge_damping(u, w, q, X_uu, X_ww, X_qq, m_wq)
    w_dot = a + b * q
    if cp.B_minus_W_known != 0.0:                              # the known net buoyancy (EQUATIONS 19.4)
        f_x, f_z = buoyancy_force(theta, cp.B_minus_W_known)
        d_u = d_u + f_x
        w_dot = w_dot + f_z / cp.m_w
    return (xd, zd, thd, (X + d_u) / m_u, w_dot, (M + d_q) / m_q)


def _model_rates_hidden(y, X, M, th, cp, V_c, theta_c, hidden):
    """:func:`_model_rates` with the extended law's estimates in place of the told W_zG_known, B_minus_W_known
    where they are adapted (docs/EQUATIONS.md 26.4)."""
    _, _, theta, u, w, q = y
    m_u, m_q, m_wq, M_uw, M_uabsw, M_ww, M_wabsw, M_uq, M_wabsq, M_qabsq, X_uu, X_ww, X_qq = th
    W_zG = hidden[0] if cp.adapt_restoring else cp.W_zG_known
    B_W = hidden[1] if cp.adapt_buoyancy else cp.B_minus_W_known
    xd, zd, thd = kinematics(theta, u, w, q, V_c, theta_c)
    a, b = heave_terms(u, w, cp.m_w, cp.m_uq, cp.Z_uw, cp.Z_wabsw)
    d_q = pitch_damping(u, w, q, M_qabsq, M_uq, M_ww, M_uw, M_uabsw, M_wabsq, M_wabsw)
    if W_zG != 0.0:
        d_q = d_q + restoring_moment(theta, W_zG)
    d_u = surge_damping(u, w, q, X_uu, X_ww, X_qq, m_wq)
    w_dot = a + b * q
    if B_W != 0.0:
        f_x, f_z = buoyancy_force(theta, B_W)
        d_u = d_u + f_x
        w_dot = w_dot + f_z / cp.m_w
        if cp.adapt_buoyancy and cp.buoyancy_arm != 0.0:        # its moment through the centres' x offset (26.1)
            d_q = d_q - cp.buoyancy_arm * B_W * math.cos(theta)
    if cp.adapt_trim:                                          # the estimated trim moment (26.1)
        d_q = d_q + hidden[2] * math.cos(theta)
    return (xd, zd, thd, (X + d_u) / m_u, w_dot, (M + d_q) / m_q)


def predict(y, tau, X, M, th, cp, V_c, theta_c, hidden=None):
    """The measured state ``y`` carried forward by ``tau`` (s) with X, M held: one midpoint (RK2) step."""
    y0, y1, y2, y3, y4, y5 = y                 # written out per state (the same operations in the same order)
    k0, k1, k2, k3, k4, k5 = _model_rates(y, X, M, th, cp, V_c, theta_c, hidden)
    ht = 0.5 * tau
    k0, k1, k2, k3, k4, k5 = _model_rates((y0 + ht * k0, y1 + ht * k1, y2 + ht * k2, y3 + ht * k3, y4 + ht * k4,
                                           y5 + ht * k5), X, M, th, cp, V_c, theta_c, hidden)
    return (y0 + tau * k0, y1 + tau * k1, y2 + tau * k2, y3 + tau * k3, y4 + tau * k4, y5 + tau * k5)


def command_filter_rates(q_c, r_c, q_cmd, cp, r_max=None):
    """(q_c_dot, r_c_dot) of the magnitude- and rate-limited second-order filter (14.3); ``r_max`` (None:
    q_dot_max) the rate limit the actuator budget leaves (26.5)."""
    q_max, r_max = cp.q_max, (cp.q_dot_max if r_max is None else r_max)
    target = q_max if q_cmd > q_max else -q_max if q_cmd < -q_max else q_cmd
    zw = cp.filter_zeta * cp.filter_omega
    r_ref = 0.5 * cp.filter_omega / cp.filter_zeta * (target - q_c)
    r_ref = r_max if r_ref > r_max else -r_max if r_ref < -r_max else r_ref
    return r_c, 2.0 * zw * (r_ref - r_c)


def allocate_commands(X, M, cp, u=0.0):
    """``(T1, T2, X_a, M_a, delta_s, n_prop)``: the actuator commands for (X, M) and what they give.

    With ``actuators = "thrusters"`` the allocation of :func:`auvcore.allocation.allocate`
    (pitch first, 14.1); with ``"fins"`` the stern-plane angle and propeller rate of
    :func:`auvcore.allocation.allocate_fins` at the measured speed ``u`` (19.3; T1 = T2 = 0); with
    ``"force"`` the exact split and X, M clipped to the told X_max, M_max.  delta_s = n_prop = 0
    unless ``"fins"``.
    """
    if cp.actuators == "thrusters":
        return allocate(X, M, cp.thruster_d, cp.T_fwd_max, cp.T_rev_max) + (0.0, 0.0)
    if cp.actuators == "fins":
        delta_s, n_prop, X_a, M_a = allocate_fins(X, M, u, cp)
        return 0.0, 0.0, X_a, M_a, delta_s, n_prop
    X_a = cp.X_max if X > cp.X_max else -cp.X_max if X < -cp.X_max else X
    M_a = cp.M_max if M > cp.M_max else -cp.M_max if M < -cp.M_max else M
    T1, T2 = split(X, M, cp.thruster_d)
    return T1, T2, X_a, M_a, 0.0, 0.0


class SampledDesign:
    """Internal state of the sampled design beyond s and the estimates, and its evaluation.

    ``f = [q_c, r_c, xi_e, xi_1, xi_2]`` (rad/s, rad/s2, rad, m/s, rad/s); ``held``:
    the force and moment the actuators give over the current step (N, N.m);
    ``h``: the length of the last step (s).
    """

    def __init__(self, cp, path):
        self.cp = cp
        self.path = path
        self.f = [0.0, 0.0, 0.0, 0.0, 0.0]
        self.held = (0.0, 0.0)
        self.h = 0.0
        self.s_rate = None          # s_dot at the end of the last step (None before the first)
        #: Bound on the compensated angle error e_bar of M's cross term (None: none; a mission outside following
        #: sets it, docs/EQUATIONS.md 23.5).
        self.e_limit = None
        #: Bound on z_F in q_d's cross term (None: none; a mission outside following, 23.5).
        self.z_clip = None
        #: The extended law's estimates [W z_G^, (B - W)^] (docs/EQUATIONS.md 26); held where not adapted.
        self.hidden = [cp.W_zG_hat0, cp.B_minus_W_hat0, cp.M_trim_hat0]
        self._ext = cp.adapt_restoring or cp.adapt_buoyancy or cp.adapt_trim
        #: Round 3's keys (docs/EQUATIONS.md 26.8), read once: the cross terms' bound (None: none) and whether any of
        #: the estimates' error bounds is on (off: their laws are 26.3's, with no per-step test of each key).
        self._e_max = cp.angle_error_max if cp.angle_error_max > 0.0 else None
        self._r3 = (cp.hidden_e_course or cp.hidden_e_sat > 0.0 or cp.hidden_z1_sat > 0.0 or cp.hidden_z2_sat > 0.0
                    or cp.hidden_band > 0.0)

    def evaluate(self, meas, s, theta_hat, current):
        """The commands, diagnostics and rates at the measurement ``meas`` (x, z, theta, u, w, q)."""
        cp, path = self.cp, self.path
        V_c, theta_c = (cp.V_c, cp.theta_c) if current is None else current
        q_c, r_c, xi_e, xi_1, xi_2 = self.f
        tau = (0.5 * self.h if cp.predict else 0.0) + cp.measurement_delay
        ext = self._ext
        hidden = self.hidden if ext else None
        if tau > 0.0:
            X_h, M_h = self.held
            y = predict(meas, tau, X_h, M_h, theta_hat, cp, V_c, theta_c, hidden)
            s_rate = self.s_rate
            if s_rate is None:                                 # before the first step: s_dot at t_n
                xp, zp, th_f, _, _ = path.frame(s)
                x_F, _ = errors_in_frame(meas[0], meas[1], xp, zp, th_f)
                phi = meas[2] + th_f
                s_rate = cp.u_d * math.cos(phi) - meas[4] * math.sin(phi) + V_c * math.cos(theta_c + th_f) \
                    + cp.k2 * x_F
            s_p = s + tau * s_rate                             # s carried forward with its rate at t_n
            q_c_p = q_c + tau * r_c
        else:
            y, s_p, q_c_p, s_rate = tuple(meas), s, q_c, 0.0
        B_hat = hidden[1] if ext and cp.adapt_buoyancy else None
        (x_F, z_F, th_f, c_c, phi, cph, sph, s_dot, z1, qd, e, sigma, U, chi, delta, gx, xp, zp) = kinematic_duals(
            y, s_p, cp, path, current, self.z_clip, B_hat, False)
        u, w, q = y[3], y[4], y[5]
        q_d0, ev, sig = qd, e.v, sigma                        # floats (rate=False); e a DualB
        e_bar = ev - xi_e
        lim = self.e_limit
        if lim is None:                                        # the bounded cross term (26.8; None: off)
            lim = self._e_max
        if lim is not None:                                    # a mission's transient (23.5)
            e_bar = lim if e_bar > lim else -lim if e_bar < -lim else e_bar
        z2 = q - q_c_p
        (m_u, m_q, m_wq, M_uw, M_uabsw, M_ww, M_wabsw, M_uq, M_wabsq, M_qabsq, X_uu, X_ww,
         X_qq) = theta_hat
        d_u_hat = surge_damping(u, w, q, X_uu, X_ww, X_qq, m_wq)                   # eq 3 with the estimates
        d_q_hat = pitch_damping(u, w, q, M_qabsq, M_uq, M_ww, M_uw, M_uabsw, M_wabsq, M_wabsw)
        cross = x_F * cph + z_F * sph + cp.k1 * e_bar * e.b                         # z1 terms of V1_dot (14.4)
        X = m_u * cp.u_d_dot - d_u_hat - cp.k4 * z1 - cross                          # (14.4a)
        if B_hat is not None:                                  # cancel the estimated buoyancy in surge (26.4)
            X -= buoyancy_force(y[2], B_hat)[0]
        elif cp.B_minus_W_known != 0.0:                        # cancel the known buoyancy in surge (19.4)
            X -= buoyancy_force(y[2], cp.B_minus_W_known)[0]
        W_zG = hidden[0] if ext and cp.adapt_restoring else cp.W_zG_known
        M = pitch_torque(m_q, r_c, d_q_hat, cp.k1, sig, e_bar, cp.k5, z2, W_zG, y[2])   # (14.4b)
        if B_hat is not None and cp.buoyancy_arm != 0.0:      # its moment through the centres' x offset (26.4)
            M += cp.buoyancy_arm * B_hat * math.cos(y[2])
        if ext and cp.adapt_trim:                              # the estimated trim moment cancelled (26.4)
            M -= hidden[2] * math.cos(y[2])
        T1, T2, X_a, M_a, delta_s, n_prop = allocate_commands(X, M, cp, meas[3])
        z1b, z2b = z1 - xi_1, z2 - xi_2
        rates = adaptation_rates(theta_hat, cp, u, w, q, z1b, z2b, r_c)             # (14.4c)
        M_avail = available_moment(cp, meas[3])
        if ext:                                                # the extended law's estimates (26.3)
            chi_w = course_w(phi, w, th_f, cp, V_c, theta_c)
            if self._r3:
                hidden_dot = self._hidden_bounded(hidden, y[2], x_F, z_F, z1b, z2b, e_bar, chi_w, chi.v, delta.v, U)
            else:
                hidden_dot = hidden_rates(cp, hidden, y[2], z1b, z2b, e_bar, chi_w)
        else:
            hidden_dot = (0.0, 0.0, 0.0)
        V = lyapunov_kinematic(x_F, z_F, e_bar, cp.k1) + 0.5 * m_u * z1b * z1b + 0.5 * m_q * z2b * z2b
        # for s across the step (14.5): G_x, the vehicle's along-path ground velocity V_t = G_x + z1 cos phi,
        # kappa = 1 + c_c z_F (x_F_dot = V_t - kappa s_dot, eq 6), and x_F at t_n: the midpoint value less
        # the motion the prediction added (the vehicle by tau V_t along the path, the target by tau s_rate)
        v_t, kappa = gx + z1 * cph, 1.0 + c_c * z_F
        r_max, q_f = cp.q_dot_max, q_d0                        # the filter's rate limit and input (26.5)
        if cp.actuator_budget:
            r_max = min(cp.q_dot_max, cp.budget_fraction * M_avail / m_q)
            W_b = W_zG if W_zG > 0.0 else 0.0
            if W_b * 1.0 > cp.pitch_budget * M_avail:          # a pitch the weight's moment would saturate (26.5)
                th_lim = math.asin(cp.pitch_budget * M_avail / W_b)
                q_hi, q_lo = cp.pitch_gain * (th_lim - y[2]), cp.pitch_gain * (-th_lim - y[2])
                q_f = q_hi if q_f > q_hi else q_lo if q_f < q_lo else q_f
        aux = (q_d0, sig, gx, v_t, kappa, x_F - tau * (v_t - kappa * s_rate), r_max, q_f)
        if s_p != s:                                       # the target's point is reported at s, not s_p
            xp, zp = path.point(s)
        return SampledOutput(X, M, s_dot, rates, x_F, z_F, th_f, c_c, delta.v, chi.v, ev, phi, q_c_p, r_c,
                             sig, z1, z2, U, V, 1.0 if s >= path.length else 0.0, xp, zp, delta_s, n_prop,
                             T1, T2, X_a, M_a, aux, hidden_dot, M_avail)

    def _hidden_bounded(self, hidden, theta, x_F, z_F, z1b, z2b, e_bar, chi_w, chi, delta, U):
        """The estimates' rates with round 3's error bounds (docs/EQUATIONS.md 26.8): the errors in their laws
        saturated, the angle error less the approach's designed part, the buoyancy's conditional integration."""
        cp = self.cp
        e_h, es = e_bar, cp.hidden_e_sat
        if cp.hidden_e_course:                                 # less the approach's designed course error
            ed = chi - delta
            ddv = (math.sin(chi) - math.sin(delta)) / ed if abs(ed) > 1e-9 else math.cos(delta)
            e_h = e_h + z_F * U * ddv / (cp.k1 * cp.k3)
        if es > 0.0:                                           # the integral action's error, saturated
            e_h = es if e_h > es else -es if e_h < -es else e_h
        z1_h, us = z1b, cp.hidden_z1_sat
        if us > 0.0:                                           # the surge error, saturated likewise
            z1_h = us if z1_h > us else -us if z1_h < -us else z1_h
        z2_h, qs = z2b, cp.hidden_z2_sat
        if qs > 0.0:                                           # the pitch-rate error, saturated likewise
            z2_h = qs if z2_h > qs else -qs if z2_h < -qs else z2_h
        rates = hidden_rates(cp, hidden, theta, z1_h, z2_h, e_h, chi_w)
        band = cp.hidden_band
        if band > 0.0 and (abs(x_F) >= band or abs(z_F) >= band):   # conditional integration of (B - W)^
            rates = (rates[0], 0.0, rates[2])
        return rates

    def substeps(self, h, m_u_hat, m_q_hat):
        """RK4 substeps for a step h: the fastest rate of the internal states times dt at most 0.25."""
        cp = self.cp
        lam = max(2.0 * cp.filter_zeta * cp.filter_omega, cp.filter_omega / cp.filter_zeta, cp.k3,
                  cp.k4 / m_u_hat, cp.k5 / m_q_hat)
        return max(1, int(math.ceil(h * lam / 0.25 - 1e-9)))

    def advance(self, out, s, h, m_u_hat, m_q_hat):
        """Integrate s and the filter and compensator states over h with the forcing of ``out``; return s.

        s: the exact solution of s_dot = G_x + k2 x_F, x_F_dot = V_t - kappa s_dot with the
        coefficients of the midpoint evaluation frozen over the step (an exponential
        integrator: the target's stiff rate k2 kappa is solved, not stepped).  The filter and
        the compensators: RK4 substeps (14.5).
        """
        cp = self.cp
        q_d0, sig, gx, v_t, kappa, x0, r_max, q_f = out.aux
        k2 = cp.k2
        a = k2 * kappa                                   # decay rate of x_F about its equilibrium
        if a > 1e-9:
            x_inf = (v_t - kappa * gx) / a
            dec = math.exp(-a * h)
            s_new = s + (gx + k2 * x_inf) * h + k2 * (x0 - x_inf) * (-math.expm1(-a * h)) / a
            x_end = x_inf + (x0 - x_inf) * dec
        else:                                            # kappa <= 0 only far off a tight curve: step it
            s_new = s + h * (gx + k2 * x0)
            x_end = x0 + h * (v_t - kappa * (gx + k2 * x0))
        self.s_rate = gx + k2 * x_end
        dX = (out.X_a - out.X) / m_u_hat
        dM = (out.M_a - out.M) / m_q_hat
        k3, a1, a2 = cp.k3, cp.k4 / m_u_hat, cp.k5 / m_q_hat

        def rates(q_c, r_c, xi_e, xi_1, xi_2):
            dq, dr = command_filter_rates(q_c, r_c, q_f, cp, r_max)
            return dq, dr, -k3 * xi_e + sig * (q_c - q_d0 + xi_2), -a1 * xi_1 + dX, -a2 * xi_2 + dM

        n = self.substeps(h, m_u_hat, m_q_hat)
        dt = h / n
        hd, d6 = 0.5 * dt, dt / 6.0          # the factors of a + 0.5 dt b and a + dt / 6 (...), formed once
        q, r, e, x1, x2 = self.f
        for _ in range(n):                   # RK4, written out per state (the same operations in the same order)
            aq, ar, ae, a1_, a2_ = rates(q, r, e, x1, x2)
            bq, br, be, b1_, b2_ = rates(q + hd * aq, r + hd * ar, e + hd * ae, x1 + hd * a1_, x2 + hd * a2_)
            cq, cr, ce, c1_, c2_ = rates(q + hd * bq, r + hd * br, e + hd * be, x1 + hd * b1_, x2 + hd * b2_)
            dq, dr, de, d1_, d2_ = rates(q + dt * cq, r + dt * cr, e + dt * ce, x1 + dt * c1_, x2 + dt * c2_)
            q = q + d6 * (aq + 2.0 * bq + 2.0 * cq + dq)
            r = r + d6 * (ar + 2.0 * br + 2.0 * cr + dr)
            e = e + d6 * (ae + 2.0 * be + 2.0 * ce + de)
            x1 = x1 + d6 * (a1_ + 2.0 * b1_ + 2.0 * c1_ + d1_)
            x2 = x2 + d6 * (a2_ + 2.0 * b2_ + 2.0 * c2_ + d2_)
        self.f = [q, r, e, x1, x2]
        self.held = (out.X_a, out.M_a)
        self.h = h
        return s_new

    def advance_hidden(self, out, h):
        """The extended law's estimates over h with the midpoint rates, projected onto their bounds (26.3)."""
        cp = self.cp
        W_hat = self.hidden[0] + h * out.hidden_dot[0]
        B_hat = self.hidden[1] + h * out.hidden_dot[1]
        W_hat = cp.W_zG_min if W_hat < cp.W_zG_min else cp.W_zG_max if W_hat > cp.W_zG_max else W_hat
        lim = cp.B_minus_W_max
        B_hat = -lim if B_hat < -lim else lim if B_hat > lim else B_hat
        T_hat = self.hidden[2] + h * out.hidden_dot[2]
        lim = cp.M_trim_max
        T_hat = -lim if T_hat < -lim else lim if T_hat > lim else T_hat
        self.hidden = [W_hat, B_hat, T_hat]

    def snapshot(self):
        """The state for :meth:`rollback` (the controller's snapshot before every step): :meth:`state`'s values as a
        tuple, without the dict."""
        return list(self.f), self.held, self.h, self.s_rate, list(self.hidden)

    def rollback(self, snap):
        """Put back the state of :meth:`snapshot` (as :meth:`restore` of :meth:`state` would)."""
        f, self.held, self.h, self.s_rate, hidden = snap
        self.f = list(f)
        self.hidden = list(hidden)

    def state(self):
        d = {"f": list(self.f), "held": list(self.held), "h": self.h, "s_rate": self.s_rate}
        if self._ext:
            d["hidden"] = list(self.hidden)
        return d

    def restore(self, d):
        self.f = [float(v) for v in d["f"]]
        self.held = tuple(float(v) for v in d["held"])
        self.h = float(d["h"])
        self.s_rate = None if d.get("s_rate") is None else float(d["s_rate"])
        if "hidden" in d:
            self.hidden = [float(v) for v in d["hidden"]]
