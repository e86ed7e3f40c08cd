"""Beyond the paper: actuator limits, a drifting current and measurement noise (standard library only).

docs/EQUATIONS.md section 13.

* **Actuators.** The applied force and torque follow the commands through a
  saturation and a rate limit, updated at every RK4 substep and held within
  it: ``applied <- applied + clamp(clamp(cmd, +-limit) - applied, +-rate dt)``.
* **Thrusters** (``actuators = "thrusters"``, section 14.1): two stern
  thrusters at +-d, each clamped to its forward/reverse limit and lagged by a
  first-order spin-up: :func:`integrate_thrusters`.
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

from auvcore.actuators import lag_factors, thrust_target
from auvcore.stochastic import GaussMarkov, Noise

from . import dynamics

__all__ = ["actuate", "integrate_actuated", "integrate_thrusters", "GaussMarkovCurrent", "Noise"]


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


def integrate_thrusters(state, T_cmd, thrust, p, h, V_c=None, theta_c=None):
    """Advance the plant over h driven by two stern thrusters (docs/EQUATIONS.md 14.1).

    Each thrust follows its command clamped to ``[-T_rev_max, T_fwd_max]``
    through the first-order lag ``tau T_dot = T_target - T``, solved exactly
    over each RK4 substep of ``dt``; the substep is driven by the mean thrust
    over it, ``T_target + (T - T_target) (1 - e^-a) / a`` with ``a = dt / tau``
    (the exact impulse), and X = T1 + T2, M = d (T1 - T2) are held within it.

    Returns ``(state, (X_applied, M_applied), (T1, T2))``: the state, the mean
    force and moment over the last substep and the thrusts at the end of the step.
    """
    n = max(1, int(math.ceil(h / p.max_substep - 1e-9)))
    dt = h / n
    fwd, rev, d = p.T_fwd_max, p.T_rev_max, p.thruster_d
    c1, c2 = T_cmd
    g1 = thrust_target(c1, fwd, rev)
    g2 = thrust_target(c2, fwd, rev)
    decay, mean = lag_factors(dt, p.thruster_tau)      # auvcore.actuators, shared with the 6-DOF plant
    T1, T2 = thrust
    Xa = Ma = 0.0
    for _ in range(n):
        m1 = g1 + (T1 - g1) * mean
        m2 = g2 + (T2 - g2) * mean
        Xa, Ma = m1 + m2, d * (m1 - m2)
        state = dynamics.rk4_step(state, Xa, Ma, p, dt, V_c, theta_c)
        T1 = g1 + (T1 - g1) * decay
        T2 = g2 + (T2 - g2) * decay
    return state, (Xa, Ma), (T1, T2)


class GaussMarkovCurrent(GaussMarkov):
    """Current whose two inertial components (x, z) drift as seeded Gauss-Markov processes
    (:class:`auvcore.stochastic.GaussMarkov`, shared with the 6-DOF plant)."""

    def __init__(self, V_c, theta_c, sigma, tau, seed):
        super().__init__((V_c * math.cos(theta_c), V_c * math.sin(theta_c)), sigma, tau, seed)

    def polar(self):
        """Current as ``(V_c, theta_c)``."""
        return math.hypot(self.c[0], self.c[1]), math.atan2(self.c[1], self.c[0])
