"""Beyond the paper: actuator limits, a drifting current and measurement noise (standard library only).

docs/EQUATIONS.md section 13.

* **Actuators.** The applied force and torque follow the commands through a
  saturation and a rate limit, updated at every RK4 substep and held within
  it: ``applied <- applied + clamp(clamp(cmd, +-limit) - applied, +-rate dt)``.
* **Current drift.** Each inertial component of the current is a first-order
  Gauss-Markov (Ornstein-Uhlenbeck) process around the mean
  ``(V_c cos theta_c, V_c sin theta_c)`` with standard deviation ``sigma`` and
  correlation time ``tau``, advanced exactly over each communication step h:
  ``c <- mean + (c - mean) exp(-h/tau) + sigma sqrt(1 - exp(-2h/tau)) N(0,1)``.
* **Noise.** Gaussian, zero-mean, added to the outputs only (the state stays
  true), from a ``random.Random`` seeded by a parameter: reproducible for a
  given seed and step size.
"""
import math
import random

from . import dynamics

__all__ = ["actuate", "integrate_actuated", "GaussMarkovCurrent", "Noise"]


def actuate(cmd, applied, limit, rate, dt):
    """One update of an actuator with saturation ``limit`` and rate limit ``rate`` over ``dt``."""
    target = limit if cmd > limit else -limit if cmd < -limit else cmd
    step = rate * dt
    d = target - applied
    if d > step:
        d = step
    elif d < -step:
        d = -step
    return applied + d


def integrate_actuated(state, X_cmd, M_cmd, applied, p, h, V_c=None, theta_c=None):
    """Advance the plant over h with actuator dynamics; return ``(state, (X_applied, M_applied))``.

    Substeps as :func:`fmu_plant.dynamics.integrate`; the applied values are
    updated at the start of each substep and held within it.
    """
    n = max(1, int(math.ceil(h / p.max_substep - 1e-9)))
    dt = h / n
    Xa, Ma = applied
    for _ in range(n):
        Xa = actuate(X_cmd, Xa, p.X_max, p.X_rate_max, dt)
        Ma = actuate(M_cmd, Ma, p.M_max, p.M_rate_max, dt)
        state = dynamics.rk4_step(state, Xa, Ma, p, dt, V_c, theta_c)
    return state, (Xa, Ma)


class GaussMarkovCurrent:
    """Current whose inertial components drift as seeded Gauss-Markov processes."""

    def __init__(self, V_c, theta_c, sigma, tau, seed):
        self.mean = (V_c * math.cos(theta_c), V_c * math.sin(theta_c))
        self.c = list(self.mean)
        self.sigma, self.tau = sigma, tau
        self.rng = random.Random(seed)

    def polar(self):
        """Current as ``(V_c, theta_c)``."""
        return math.hypot(self.c[0], self.c[1]), math.atan2(self.c[1], self.c[0])

    def advance(self, h):
        if self.sigma <= 0.0:
            return
        a = math.exp(-h / self.tau)
        b = self.sigma * math.sqrt(1.0 - a * a)
        for i in (0, 1):
            self.c[i] = self.mean[i] + (self.c[i] - self.mean[i]) * a + b * self.rng.gauss(0.0, 1.0)

    def state(self):
        return {"c": list(self.c), "rng": _rng_state(self.rng)}

    def restore(self, d):
        self.c = list(d["c"])
        self.rng.setstate(_rng_unstate(d["rng"]))


class Noise:
    """Seeded Gaussian measurement noise with one standard deviation per output."""

    def __init__(self, sigmas, seed):
        self.sigmas = tuple(sigmas)
        self.on = any(s > 0.0 for s in self.sigmas)
        self.rng = random.Random(seed)

    def apply(self, values):
        if not self.on:
            return tuple(values)
        g = self.rng.gauss
        return tuple(v + (g(0.0, s) if s > 0.0 else 0.0) for v, s in zip(values, self.sigmas))

    def state(self):
        return {"rng": _rng_state(self.rng)}

    def restore(self, d):
        self.rng.setstate(_rng_unstate(d["rng"]))


def _rng_state(rng):
    version, internal, gauss_next = rng.getstate()
    return [version, list(internal), gauss_next]


def _rng_unstate(s):
    return (s[0], tuple(s[1]), s[2])
