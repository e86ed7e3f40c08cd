"""The controller as a sampled-data system: one law evaluation per macro step.

This is the exact computation the controller FMU performs (docs/EQUATIONS.md
section 7), usable without FMI (the plain-Python loop of the benchmarks and
the bit-exact cross-check of the co-simulation).

Semantics of one communication step from t_n to t_n + h:

* the outputs for t_n, ``g(y_n, xi_n)``, and the internal-state derivative
  ``f(y_n, xi_n)`` come from one evaluation of the law at the inputs ``y_n``
  present when the outputs were computed;
* ``advance(h)`` moves the internal state (s and the 13 estimates) by one
  explicit Euler step with that derivative: xi_{n+1} = xi_n + h f(y_n, xi_n);
* ``evaluate(y)`` then computes the outputs for t_n + h from the inputs now
  present.

With ``design = "sampled"`` (docs/EQUATIONS.md section 14) the law is
:class:`fmu_controller.sampled_design.SampledDesign`: evaluated at the state
predicted to the middle of the hold, s integrated across the step exactly
(its error dynamics frozen over the step), the filter and compensators by RK4
substeps (section 14.5).  Either design's X, M are allocated to the thrust
commands T1, T2 (:mod:`auvcore.allocation`), or with ``actuators = "fins"`` to the stern-plane
angle delta_s and the propeller rate n_prop (section 19.3; the adaptation gated while they fall
short of the demand, as with saturated thrusters).

Beyond the paper (docs/EQUATIONS.md section 13): with ``estimate_current`` the
law uses the current estimated by :class:`CurrentObserver` (advanced with the
same Euler step); the adaptation of the surge (pitch) parameters is gated off
while the surge force (pitch moment) is saturated, i.e. while the command
exceeds the told limit ``X_max`` (``M_max``) or the applied value read from the
plant sits at it.
"""
from operator import itemgetter

from auvcore.allocation import allocate, allocate_fins, split
from auvcore.paths import make_path
from fmu_controller import law
from fmu_controller.current_observer import CurrentObserver
from fmu_controller.mission import FOLLOW, SURFACE, Mission
from fmu_controller.sampled_design import SampledDesign
from fmu_controller.params import THETA_NAMES
from fmu_controller.terrain_path import TerrainPath
from fmu_controller.ports import DIAGNOSTICS

__all__ = ["DiscreteController"]

#: Adapted parameters of the surge equation and of the pitch equation (THETA_NAMES indices).
_SURGE = tuple(THETA_NAMES.index(n) for n in ("m_u", "m_wq", "X_uu", "X_ww", "X_qq"))
_PITCH = tuple(i for i in range(len(THETA_NAMES)) if i not in _SURGE)
#: The diagnostics after s, picked from the law's output by their port names.
_PICK = itemgetter(*(law.LawOutput._fields.index(n) for n in DIAGNOSTICS[1:]))


class DiscreteController:
    """Internal state of the controller and its two operations."""

    def __init__(self, cp, path=None):
        self.cp = cp
        #: The path built from the sensors (path = "measured", docs/EQUATIONS.md 16); None: a fixed path.
        self.terrain = TerrainPath(cp) if path is None and cp.path == "measured" else None
        if self.terrain is not None:
            self.path = self.terrain
        else:
            self.path = path if path is not None else make_path(cp.path, cp.altitude_d, cp.path_smoothing,
                                                                 cp.sine_end, cp.path_columns, cp.path_positive)
        self.meas = None
        self.s = cp.s0
        self.theta_hat = list(cp.theta_hat0())
        self.last = None
        self.observer = None
        self.gated = (False, False)
        #: The sampled design's filter, compensators and hold (docs/EQUATIONS.md 14); None: the paper's design.
        self.design = SampledDesign(cp, self.path) if cp.design == "sampled" else None
        #: The mission's phases (docs/EQUATIONS.md 23); None: mission = false (no phase, bit for bit as before).
        self.mission = Mission(cp) if cp.mission and self.terrain is not None else None
        if self.mission is not None:
            self._apply_phase()

    def evaluate(self, meas):
        """Evaluate the law at the measurement ``meas`` (x, z, theta, u, w, q[, X_applied, M_applied])."""
        cp = self.cp
        current = None
        self.meas = meas
        terrain = self.terrain
        if terrain is not None and not terrain.updated:   # the initial path, from the inputs at the start
            terrain.start(meas)
        mission = self.mission
        if mission is not None:
            mission.start(meas)
        if cp.estimate_current:
            if self.observer is None:                  # starts at the first measured position
                self.observer = CurrentObserver(cp.L1, cp.L2, meas[0], meas[1])
            self.observer.evaluate(meas)
            current = self.observer.polar()
        if self.design is not None:
            out = self.design.evaluate(meas[:6], self.s, self.theta_hat, current)
            if mission is not None:                        # the phase's commands and adaptation (23.5)
                out = mission.shape(out, True, meas[3])
            self.last = out
            return out
        out = law.evaluate(meas[:6], self.s, self.theta_hat, cp, self.path, current)
        applied = meas[6:8] if len(meas) >= 8 else (0.0, 0.0)
        gx = abs(out.X) > cp.X_max or abs(applied[0]) >= cp.X_max * (1.0 - 1e-9)
        gm = abs(out.M) > cp.M_max or abs(applied[1]) >= cp.M_max * (1.0 - 1e-9)
        if cp.actuators == "fins":             # stern plane and propeller (EQUATIONS 19.3): gated while short
            delta_s, n_prop, X_a, M_a = allocate_fins(out.X, out.M, meas[3], cp)
            out = out._replace(delta_s=delta_s, n_prop=n_prop)
            gx = gx or X_a != out.X
            gm = gm or M_a != out.M
        if gx or gm:
            r = list(out.theta_hat_dot)
            for i in (_SURGE if gx else ()) + (_PITCH if gm else ()):
                r[i] = 0.0
            out = out._replace(theta_hat_dot=tuple(r))
        self.gated = (gx, gm)
        if mission is not None:                            # the phase's commands and adaptation (23.5)
            out = mission.shape(out, False, meas[3])
        self.last = out
        return out

    def advance(self, h):
        """Move the internal state over h: the paper's design by one explicit Euler step with the last
        evaluation's rates; the sampled design integrates s exactly and its filter and compensators by
        RK4 substeps (docs/EQUATIONS.md 14.5), the estimates with the midpoint rates."""
        out = self.last
        if self.mission is not None:           # the phase over this step, from the last evaluation (23.1)
            phase = self.mission.update(self.meas, out.x_p, h)
            self._apply_phase()
            if phase == SURFACE:               # done: the law's state is frozen (23.5)
                return
        if self.terrain is not None:           # the samples of the last evaluation; the path ahead of the lock
            self.terrain.update(self.meas, self.s, h)
        if self.design is not None:
            self.s = self.design.advance(out, self.s, h, self.theta_hat[0], self.theta_hat[1])
            if self.mission is not None and (self.mission.phase != FOLLOW or self.cp.mission_follow_bounds):
                self.design.f[2] = 0.0                     # no filter-compensator windup outside following (23.5, 23.8)
            if self.design._ext and (self.mission is None or self.mission.phase == FOLLOW):
                self.design.advance_hidden(out, h)         # the extended law's estimates (EQUATIONS 26.3)
        else:
            self.s += h * out.s_dot
        th = self.theta_hat                    # in place (the same list object), written out per estimate
        t0, t1, t2, t3, t4, t5, t6, t7, t8, t9, t10, t11, t12 = th
        r0, r1, r2, r3, r4, r5, r6, r7, r8, r9, r10, r11, r12 = out.theta_hat_dot
        th[:] = (t0 + h * r0, t1 + h * r1, t2 + h * r2, t3 + h * r3, t4 + h * r4, t5 + h * r5, t6 + h * r6,
                 t7 + h * r7, t8 + h * r8, t9 + h * r9, t10 + h * r10, t11 + h * r11, t12 + h * r12)
        m_min = self.cp.m_min
        if th[0] < m_min:                      # projection keeps the mass estimates >= m_min (E13)
            th[0] = m_min
        if th[1] < m_min:
            th[1] = m_min
        if self.observer is not None:
            self.observer.advance(h)

    def _apply_phase(self):
        """Tell the path and the sampled design the mission's phase (docs/EQUATIONS.md 23.2, 23.5)."""
        phase = self.mission.phase
        self.terrain.phase = phase
        if self.design is not None:
            cp = self.cp
            follow = phase == FOLLOW and not cp.mission_follow_bounds    # the bounds in phase 2 too (23.8)
            self.design.e_limit = None if follow else cp.mission_angle_error_max
            # z_F in q_d's cross term: the course at most mission_angle_error_max beyond the approach angle (23.5)
            self.design.z_clip = None if follow else cp.mission_angle_error_max * cp.k1 * cp.k3 / cp.u_d

    @property
    def thrusts(self):
        """The thrust commands (T1, T2) of the last evaluation (EQUATIONS 14.1): the sampled design's
        allocation; for the paper's law, its X, M allocated pitch first (thrusters) or split exactly (force)."""
        o, cp = self.last, self.cp
        if self.design is not None:
            return o.T1, o.T2
        if cp.actuators == "thrusters":
            return allocate(o.X, o.M, cp.thruster_d, cp.T_fwd_max, cp.T_rev_max)[:2]
        if cp.actuators == "fins":             # no thrusters: the stern plane and the propeller (19.3)
            return 0.0, 0.0
        return split(o.X, o.M, cp.thruster_d)

    def path_outputs(self):
        """(x_p, z_p, bottom_hat, path_mode) at the virtual target (docs/EQUATIONS.md 16.6); the point is the
        one the last evaluation found at s."""
        o = self.last
        xp, zp = o.x_p, o.z_p
        t = self.terrain
        if t is None:
            return xp, zp, zp + self.cp.altitude_d, 0.0
        b = t.bottom_estimate(xp)
        return xp, zp, (b if b == b else zp + self.cp.altitude_d), float(t.mode(self.s))

    def outputs(self):
        """The output values in port order (fmu_controller.ports.OUTPUTS): commands, diagnostics, estimates,
        thrusts, the target's point, the bottom below it, the path's mode, the fin commands, the phase, then
        the extended law's estimates and the ratio of commanded to available pitch moment (EQUATIONS 26)."""
        o = self.last
        return ((o.X, o.M, self.s) + _PICK(o) + tuple(self.theta_hat) + self.thrusts + self.path_outputs()
                + (o.delta_s, o.n_prop, self.phase) + self.hidden_outputs())

    def hidden_outputs(self):
        """(W_zG_hat, B_minus_W_hat, M_trim_hat, M_ratio): the extended law's estimates (the sampled design's; else the
        initial ones) and |M| / the pitch moment available at the measured u (EQUATIONS 26.5)."""
        o, cp, des = self.last, self.cp, self.design
        W_hat, B_hat, T_hat = des.hidden if des is not None else (cp.W_zG_hat0, cp.B_minus_W_hat0, cp.M_trim_hat0)
        avail = o.M_avail if des is not None else law.available_moment(cp, self.meas[3])
        return W_hat, B_hat, T_hat, abs(o.M) / avail

    @property
    def phase(self):
        """The mission's phase as the output holds it (docs/EQUATIONS.md 23.1); 0.0 with mission = false."""
        return 0.0 if self.mission is None else float(self.mission.phase)

    def snapshot(self):
        """The internal state, for :meth:`rollback` after a refused step."""
        obs, des, ter, mis = self.observer, self.design, self.terrain, self.mission
        return (self.s, list(self.theta_hat), None if obs is None else (obs.state(), obs.rates),
                None if des is None else des.snapshot(), None if ter is None else ter.state(),
                None if mis is None else mis.state())

    def rollback(self, snap):
        self.s, theta_hat, obs, des, ter, mis = snap
        if mis is not None:
            self.mission.restore(mis)
            self._apply_phase()
        if ter is not None:
            self.terrain.restore(ter)
        self.theta_hat[:] = theta_hat
        if obs is not None:                    # the current observer's step undone too
            self.observer.restore(obs[0])
            self.observer.rates = obs[1]
        if des is not None:
            self.design.rollback(des)

    def state(self):
        """Internal state as a dict (saved and restored with the FMU state)."""
        d = {"s": self.s}
        if self.design is not None:
            d.update(self.design.state())
        d.update({n + "_hat": v for n, v in zip(THETA_NAMES, self.theta_hat)})
        if self.observer is not None:
            d.update(self.observer.state())
        return d
