"""Thrust allocation for two stern thrusters at +-d from the axis (standard library only).

docs/EQUATIONS.md section 14.1.  The paper's vehicle has "two identical back
thrusters mounted symmetrically with respect to its longitudinal axis"; in
the vertical plane they sit at z = -d (upper, T1) and z = +d (lower, T2):

    X = T1 + T2                  (N)
    M = d (T1 - T2)              (N.m, positive nose-down: the upper thruster
                                  pushing forward turns the nose down)

Each thrust lies in [-T_rev, T_fwd] (a propeller gives less in reverse).  The
attainable set is the parallelogram |M| <= d (T_fwd + T_rev) and, for a given
M, X in [2 max(-T_rev, -T_rev - M/d) + M/d, 2 min(T_fwd, T_fwd - M/d) + M/d].

Priority, when (X, M) lies outside it: **the pitch moment first**.  M is clipped
to +-d (T_fwd + T_rev), then X to the interval left for that M.  Pitch keeps the
vehicle on its path and off the bottom; a shortfall of surge force only slows
the vehicle, and the speed loop recovers it once the pitch demand falls.
Both controllers use this one function, so their comparison is on equal terms.
"""
from auvcore.spec import ParameterError, param

__all__ = ["allocate", "split", "ACTUATORS", "check_actuators", "thruster_d_param", "T_fwd_param", "T_rev_param"]

#: Values of the plant's and the controllers' ``actuators`` parameter.
ACTUATORS = ("force", "thrusters")


def check_actuators(value, owner):
    """Refuse an ``actuators`` value that is not one of :data:`ACTUATORS` (ParameterError naming it)."""
    if value not in ACTUATORS:
        raise ParameterError("actuators", value, f"one of {ACTUATORS}", owner)


# The thruster geometry and limits, declared once for the plant and both controllers (REALISM.md:
# a T200-class thruster gives about 5 kgf forward and 4 kgf reverse; +-0.25 m from the axis).
# ``told``: what the owner adds to the description (the controllers are told the plant's values).
def thruster_d_param(told=""):
    return param(0.25, "m", f"Distance of each stern thruster from the longitudinal axis{told} (REALISM.md).",
                 "EQUATIONS 14.1", min=0.05, max=5.0)


def T_fwd_param(told=""):
    return param(50.0, "N", f"Largest forward thrust of one thruster{told} (T200 class: ~5 kgf; REALISM.md).",
                 "EQUATIONS 14.1", min=0.0, min_exclusive=True)


def T_rev_param(told=""):
    return param(40.0, "N", f"Largest reverse thrust of one thruster{told} (T200 class: ~4 kgf; REALISM.md).",
                 "EQUATIONS 14.1", min=0.0, min_exclusive=True)


def split(X, M, d):
    """The exact inverse of X = T1 + T2, M = d (T1 - T2), without limits: ``(T1, T2)``."""
    a = 0.5 * X
    b = 0.5 * M / d
    return a + b, a - b


def allocate(X, M, d, T_fwd, T_rev):
    """Thrusts for the demand (X, M) within [-T_rev, T_fwd], pitch moment first.

    Parameters
    ----------
    X, M : float
        Demanded surge force (N) and pitch moment (N.m, nose-down positive).
    d : float
        Distance of each thruster from the longitudinal axis (m, > 0).
    T_fwd, T_rev : float
        Largest forward and reverse thrust of one thruster (N, > 0).

    Returns
    -------
    (T1, T2, X_a, M_a)
        The thrust commands of the upper and lower thruster (N) and the force
        and moment they give (N, N.m); ``(X_a, M_a) == (X, M)`` when the demand
        is attainable.
    """
    m_lim = d * (T_fwd + T_rev)
    M_a = m_lim if M > m_lim else -m_lim if M < -m_lim else M
    r = M_a / d                                   # T1 - T2
    lo = 2.0 * max(-T_rev, -T_rev - r) + r        # X range left for this moment
    hi = 2.0 * min(T_fwd, T_fwd - r) + r
    X_a = hi if X > hi else lo if X < lo else X
    T2 = 0.5 * (X_a - r)
    T1 = T2 + r
    # clamp the rounding of the last bit so that the thrusts never leave their range
    T1 = T_fwd if T1 > T_fwd else -T_rev if T1 < -T_rev else T1
    T2 = T_fwd if T2 > T_fwd else -T_rev if T2 < -T_rev else T2
    return T1, T2, X_a, M_a
