"""Seeded random processes of both plants: a drifting current and measurement noise (standard library only).

docs/EQUATIONS.md section 13.2-13.3 (the 3-DOF plant) and 17 (the 6-DOF plant, whose current has three
inertial components).

* **Gauss-Markov drift.** Each inertial component of the current is a first-order Gauss-Markov
  (Ornstein-Uhlenbeck) process around its mean with standard deviation ``sigma`` and correlation
  time ``tau``, advanced exactly over each communication step h:
  ``c <- mean + (c - mean) exp(-h/tau) + sigma sqrt(1 - exp(-2h/tau)) N(0,1)``, the components drawn
  in order from one ``random.Random`` seeded by a parameter.
* **Noise.** Gaussian, zero-mean, added to outputs only, one standard deviation per output.

Both are reproducible for a given seed and step size, and their state (values and generator) can
be saved and restored (getFMUstate).
"""
import math
import random

__all__ = ["GaussMarkov", "Noise", "rng_state", "rng_unstate"]


class GaussMarkov:
    """A vector of independent seeded Gauss-Markov processes around ``mean`` (one per component)."""

    def __init__(self, mean, sigma, tau, seed):
        self.mean = tuple(mean)
        self.c = list(self.mean)
        self.sigma, self.tau = sigma, tau
        self.rng = random.Random(seed)

    def advance(self, h):
        """Advance every component exactly over h (nothing when sigma = 0)."""
        if self.sigma <= 0.0:
            return
        a = math.exp(-h / self.tau)
        b = self.sigma * math.sqrt(1.0 - a * a)
        for i in range(len(self.c)):
            self.c[i] = self.mean[i] + (self.c[i] - self.mean[i]) * a + b * self.rng.gauss(0.0, 1.0)

    def state(self):
        return {"c": list(self.c), "rng": rng_state(self.rng)}

    def restore(self, d):
        self.c = list(d["c"])
        self.rng.setstate(rng_unstate(d["rng"]))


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
        return {"rng": rng_state(self.rng)}

    def restore(self, d):
        self.rng.setstate(rng_unstate(d["rng"]))


def rng_state(rng):
    """A ``random.Random``'s state as JSON-able lists."""
    version, internal, gauss_next = rng.getstate()
    return [version, list(internal), gauss_next]


def rng_unstate(s):
    """The inverse of :func:`rng_state`."""
    return (s[0], tuple(s[1]), s[2])
