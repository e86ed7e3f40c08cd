"""The baseline controller as a sampled-data system (same semantics as fmu_controller.discrete)."""
from fmu_baseline import law
from fmu_controller.paths import make_path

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
        self.last = law.evaluate(meas, self.s, self.integrals, self.cp, self.path)
        return self.last

    def advance(self, h):
        """Explicit Euler step with the last evaluation's rates; integrators clamped (anti-windup)."""
        out, bp, it = self.last, self.cp, self.integrals
        self.s += h * out.s_dot
        for i, bound in enumerate((bp.z_int_max, bp.theta_int_max, bp.u_int_max)):
            v = it[i] + h * out.int_dot[i]
            it[i] = bound if v > bound else -bound if v < -bound else v
