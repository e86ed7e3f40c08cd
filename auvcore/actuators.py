"""Actuator lags shared by both plants (standard library only).

docs/EQUATIONS.md sections 14.1 (the stern thrusters' spin-up) and 17 (the 6-DOF plant's
thrusters, propeller and fin servos).  A first-order lag ``tau y_dot = y_target - y`` with the
target held over a substep of dt is solved exactly:

    y(dt) = y_target + (y - y_target) e^-a,      a = dt / tau,
    mean over the substep = y_target + (y - y_target) (1 - e^-a) / a     (the exact impulse).

A fin servo adds a rate limit |y_dot| <= rate: while |y_target - y| > rate tau the servo slews
at the rate limit, then relaxes exponentially; :func:`servo_step` solves both pieces exactly.
"""
import math

__all__ = ["lag_factors", "clamp", "thrust_target", "servo_step"]


def lag_factors(dt, tau):
    """``(e^-a, (1 - e^-a)/a)`` with a = dt/tau: the decay and the mean factor of a first-order lag."""
    a = dt / tau
    return math.exp(-a), -math.expm1(-a) / a        # (1 - e^-a) / a without cancellation


def clamp(x, lo, hi):
    """x limited to [lo, hi]."""
    return hi if x > hi else lo if x < lo else x


def thrust_target(cmd, fwd, rev):
    """A thrust command limited to [-rev, fwd] (N), docs/EQUATIONS.md 14.1."""
    return fwd if cmd > fwd else -rev if cmd < -rev else cmd


def servo_step(y, target, tau, rate, dt):
    """Exact step of the rate-limited lag ``y_dot = clamp((target - y)/tau, +-rate)`` over dt.

    Returns ``(y_end, y_mean)``: the value after dt and its mean over the step.  With e = target -
    y, the servo slews at ``rate`` for t1 = (|e| - rate tau)/rate while |e| > rate tau, then
    relaxes as e^-t/tau.
    """
    e = target - y
    ae = abs(e)
    s = 1.0 if e >= 0.0 else -1.0
    edge = rate * tau
    if ae > edge:
        t1 = (ae - edge) / rate
        if t1 >= dt:                                # slewing over the whole step
            y_end = y + s * rate * dt
            return y_end, 0.5 * (y + y_end)
        y1 = target - s * edge                     # where the slew ends
        decay, mean = lag_factors(dt - t1, tau)
        rest = dt - t1
        y_end = target + (y1 - target) * decay
        y_mean = (0.5 * (y + y1) * t1 + (target + (y1 - target) * mean) * rest) / dt
        return y_end, y_mean
    decay, mean = lag_factors(dt, tau)
    return target + (y - target) * decay, target + (y - target) * mean
