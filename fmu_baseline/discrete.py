"""The baseline controller as a sampled-data system (same semantics as fmu_controller.discrete)."""
from operator import itemgetter

from auvcore.allocation import allocate, allocate_fins, split
from auvcore.paths import make_path
from fmu_baseline import law
from fmu_baseline.ports import DIAGNOSTICS

#: The diagnostics after s, picked from the law's output by their port names.
_PICK = itemgetter(*(law.BaselineOutput._fields.index(n) for n in DIAGNOSTICS[1:]))

__all__ = ["DiscreteBaseline"]


class DiscreteBaseline:
    """Internal state (s and three clamped integrators) and its two operations."""

    def __init__(self, bp, path=None):
        self.cp = bp
        self.path = path if path is not None else make_path(bp.path, bp.altitude_d, bp.path_smoothing,
                                                            bp.sine_end, bp.path_columns, bp.path_positive)
        self.s = bp.s0
        self.integrals = [0.0, 0.0, 0.0]
        self.last = None
        self.u = 0.0                    # the measured speed of the last evaluation (the fin allocation's)

    def evaluate(self, meas):
        """Evaluate the law at the inputs (x, z, theta, u, w, q[, X_applied, M_applied]); the last two are unused."""
        self.u = meas[3]
        self.last = law.evaluate(meas[:6], self.s, self.integrals, self.cp, self.path)
        return self.last

    def _allocation(self):
        """(T1, T2, X_a, M_a, delta_s, n_prop) of the last evaluation's X, M (auvcore.allocation: the thrusters,
        the stern plane and propeller with fins (T1 = T2 = 0; EQUATIONS 19.3), the exact split with force)."""
        o, bp = self.last, self.cp
        if bp.actuators == "thrusters":
            return allocate(o.X, o.M, bp.thruster_d, bp.T_fwd_max, bp.T_rev_max) + (0.0, 0.0)
        if bp.actuators == "fins":
            delta_s, n_prop, X_a, M_a = allocate_fins(o.X, o.M, self.u, bp)
            return 0.0, 0.0, X_a, M_a, delta_s, n_prop
        return split(o.X, o.M, bp.thruster_d) + (o.X, o.M, 0.0, 0.0)

    @property
    def thrusts(self):
        """The thrust commands (T1, T2) of the last evaluation (EQUATIONS 14.1)."""
        return self._allocation()[:2]

    def outputs(self):
        """The output values in port order (fmu_baseline.ports.OUTPUTS): commands, diagnostics, thrusts, fin
        commands."""
        o = self.last
        a = self._allocation()
        return (o.X, o.M, self.s) + _PICK(o) + a[:2] + a[4:]

    def snapshot(self):
        return self.s, list(self.integrals)

    def rollback(self, snap):
        self.s, self.integrals = snap[0], list(snap[1])

    def advance(self, h):
        """Explicit Euler step with the last evaluation's rates; integrators clamped (anti-windup)."""
        out, bp, it = self.last, self.cp, self.integrals
        self.s += h * out.s_dot
        _, _, X_a, M_a, _, _ = self._allocation()     # the side on which X (M) is clipped, if it is (14.6)
        sx, sm = (out.X > X_a) - (out.X < X_a), (out.M > M_a) - (out.M < M_a)
        # conditional integration: an integrator whose growth would push a clipped command further
        # out is held (the pitch integrator and the ILOS integrator with M, the surge one with X)
        hold = (sm != 0 and out.int_dot[0] * bp.k_iz * sm < 0.0,   # z_int raises chi_d by -z_int: M falls
                sm != 0 and out.int_dot[1] * sm > 0.0,
                sx != 0 and out.int_dot[2] * sx > 0.0)
        for i, bound in enumerate((bp.z_int_max, bp.theta_int_max, bp.u_int_max)):
            if hold[i]:
                continue
            v = it[i] + h * out.int_dot[i]
            it[i] = bound if v > bound else -bound if v < -bound else v
