"""The baseline controller as a sampled-data system (same semantics as fmu_controller.discrete)."""
from operator import itemgetter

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
        self.path = path if path is not None else make_path(bp.path, bp.altitude, bp.path_smoothing, bp.sine_end)
        self.s = bp.s0
        self.integrals = [0.0, 0.0, 0.0]
        self.last = None

    def evaluate(self, meas):
        """Evaluate the law at the inputs (x, z, theta, u, w, q[, X_applied, M_applied]); the last two are unused."""
        self.last = law.evaluate(meas[:6], self.s, self.integrals, self.cp, self.path)
        return self.last

    def outputs(self):
        """The output values in port order (fmu_baseline.ports.OUTPUTS)."""
        o = self.last
        return (o.X, o.M, self.s) + _PICK(o)

    def snapshot(self):
        return self.s, list(self.integrals)

    def rollback(self, snap):
        self.s, self.integrals = snap[0], list(snap[1])

    def advance(self, h):
        """Explicit Euler step with the last evaluation's rates; integrators clamped (anti-windup)."""
        out, bp, it = self.last, self.cp, self.integrals
        self.s += h * out.s_dot
        for i, bound in enumerate((bp.z_int_max, bp.theta_int_max, bp.u_int_max)):
            v = it[i] + h * out.int_dot[i]
            it[i] = bound if v > bound else -bound if v < -bound else v
