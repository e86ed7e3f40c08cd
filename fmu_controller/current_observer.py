"""Estimating the ocean current instead of being told it (standard library only).

docs/EQUATIONS.md section 13.2.  A linear observer on the measured position p
and the water-relative velocity in {I}, v_w = (u cos theta - w sin theta,
u sin theta + w cos theta):

    p_hat_dot = v_w + c_hat + L1 (p - p_hat)
    c_hat_dot = L2 (p - p_hat)

For a constant current c the errors e_p = p - p_hat, e_c = c - c_hat obey
e_p_dot = e_c - L1 e_p, e_c_dot = -L2 e_p, and its own Lyapunov function
V_o = (L2 |e_p|^2 + |e_c|^2)/2 has V_o_dot = -L1 L2 |e_p|^2 <= 0.  The law uses
the estimate in place of the told current (certainty equivalence): the
combined V3 + V_o is not proved non-increasing, because q_d_dot treats the
current as constant; the estimate settles with the observer's poles
(s^2 + L1 s + L2, both at -0.2 1/s by default).
"""
import math

__all__ = ["CurrentObserver"]


class CurrentObserver:
    """State (p_hat, c_hat) and its explicit Euler update."""

    def __init__(self, L1, L2, x0, z0, c0=(0.0, 0.0)):
        self.L1, self.L2 = L1, L2
        self.p = [x0, z0]
        self.c = list(c0)
        self.rates = (0.0, 0.0, 0.0, 0.0)

    def polar(self):
        """Estimated current as ``(V_c, theta_c)``."""
        return math.hypot(self.c[0], self.c[1]), math.atan2(self.c[1], self.c[0])

    def evaluate(self, meas):
        """Rates of the observer state at the measurement ``(x, z, theta, u, w, q, ...)``."""
        x, z, theta, u, w = meas[0], meas[1], meas[2], meas[3], meas[4]
        ct, st = math.cos(theta), math.sin(theta)
        ex, ez = x - self.p[0], z - self.p[1]
        self.rates = (u * ct - w * st + self.c[0] + self.L1 * ex, u * st + w * ct + self.c[1] + self.L1 * ez,
                      self.L2 * ex, self.L2 * ez)
        return self.rates

    def advance(self, h):
        r = self.rates
        self.p[0] += h * r[0]
        self.p[1] += h * r[1]
        self.c[0] += h * r[2]
        self.c[1] += h * r[3]

    def state(self):
        return {"p_hat": list(self.p), "c_hat": list(self.c)}

    def restore(self, d):
        """Set the state saved by :meth:`state`."""
        self.p = [float(v) for v in d["p_hat"]]
        self.c = [float(v) for v in d["c_hat"]]
