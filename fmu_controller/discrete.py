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
"""
from fmu_controller import law
from fmu_controller.paths import make_path
from fmu_controller.params import THETA_NAMES

__all__ = ["DiscreteController"]


class DiscreteController:
    """Internal state of the controller and its two operations."""

    def __init__(self, cp, path=None):
        self.cp = cp
        self.path = path if path is not None else make_path(cp.path, cp.altitude, cp.path_smoothing,
                                                             cp.sine_end)
        self.s = cp.s0
        self.theta_hat = list(cp.theta_hat0())
        self.last = None

    def evaluate(self, meas):
        """Evaluate the law at the measurement ``meas`` and the current state."""
        self.last = law.evaluate(meas, self.s, self.theta_hat, self.cp, self.path)
        return self.last

    def advance(self, h):
        """One explicit Euler step of s and the estimates with the last evaluation's rates."""
        out = self.last
        self.s += h * out.s_dot
        th = self.theta_hat
        for i, r in enumerate(out.theta_hat_dot):
            th[i] += h * r
        m_min = self.cp.m_min
        for i in (0, 1):                       # projection keeps the mass estimates >= m_min (E13)
            if th[i] < m_min:
                th[i] = m_min

    def state(self):
        """Internal state as a dict (saved and restored with the FMU state)."""
        d = {"s": self.s}
        d.update({n + "_hat": v for n, v in zip(THETA_NAMES, self.theta_hat)})
        return d
