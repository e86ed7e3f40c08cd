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

Stern planes and a propeller (``actuators = "fins"``, the controllers only; docs/EQUATIONS.md
section 19.3): :func:`allocate_fins`, pitch first as well.  The stern-plane angle comes from
the demanded M through its u^2 authority, the propeller rate from X through the propeller's
inverse at the measured speed (:mod:`auvcore.propulsion`, the functions the 6-DOF plant
integrates); the two are independent actuators, so "pitch first" only means that the angle is
chosen from M alone.
"""
from auvcore import propulsion
from auvcore.spec import ParameterError, param

__all__ = ["allocate", "split", "allocate_fins", "ACTUATORS", "CONTROLLER_ACTUATORS", "FIN_FIELDS",
           "check_actuators", "thruster_d_param", "T_fwd_param", "T_rev_param", "fin_param"]

#: Values of the 3-DOF plant's ``actuators`` parameter (it has no fins: it refuses "fins").
ACTUATORS = ("force", "thrusters")
#: Values of the controllers' ``actuators`` parameter: "fins" allocates (X, M) to a stern-plane
#: angle and a propeller rate (outputs delta_s, n_prop; EQUATIONS 19.3).
CONTROLLER_ACTUATORS = ACTUATORS + ("fins",)


def check_actuators(value, owner, allowed=ACTUATORS):
    """Refuse an ``actuators`` value that is not one of ``allowed`` (ParameterError naming it).

    ``allowed`` is :data:`ACTUATORS` for the 3-DOF plant and :data:`CONTROLLER_ACTUATORS` for
    the controllers; a controller-only value given to a plant says where it belongs.
    """
    if value not in allowed:
        bound = f"one of {allowed}"
        if value in CONTROLLER_ACTUATORS:
            bound += (f" ({value!r} is a controller's allocation to stern planes and a propeller: the 6-DOF "
                      "plant has them, this plant does not; docs/EQUATIONS.md 19.3)")
        raise ParameterError("actuators", value, bound, owner)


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


#: The controllers' parameters of the fin and propeller allocation (EQUATIONS 19.3), declared with
#: :func:`fin_param` by both controllers: name -> (default, unit, description, bounds).  The
#: defaults are the REMUS 100 values of :mod:`auvcore.propulsion`, which the 6-DOF plant's
#: ``remus100`` preset uses too.
_FIN = {
    "M_uuds": (propulsion.REMUS100_M_UUDS, "kg", "Stern-plane moment coefficient per u^2 and per radian, "
               "Prestero's NED sign (REMUS 100: -6.15 kg/rad, Prestero 2001); the nose-down moment is "
               "-M_uuds u^2 delta_s", dict(max=0.0, max_exclusive=True)),
    "delta_s_max": (propulsion.REMUS100_DELTA_MAX, "rad", "Stern-plane deflection limit the command respects "
                    "(15 deg: PythonVehicleSimulator's fin servo; REALISM.md)",
                    dict(min=0.0, min_exclusive=True, max=1.5707963267948966)),
    "fin_u_min": (propulsion.FIN_U_MIN, "m/s", "Speed below which the fin authority is taken at this speed, so "
                  "that the commanded angle stays bounded (it saturates instead of growing as 1/u^2)",
                  dict(min=0.0, min_exclusive=True)),
    "n_max": (propulsion.REMUS100_N_MAX, "1/s", "Largest propeller rate, rev/s (REMUS 100: 2500 rpm, "
              "its rated 2.5 m/s on the plant's propeller curve, EQUATIONS 17.12); the command is clipped to +-n_max",
              dict(min=0.0, min_exclusive=True)),
    "rho": (propulsion.REMUS100_RHO, "kg/m3", "Water density (Prestero 2001: 1030 kg/m^3)",
            dict(min=0.0, min_exclusive=True)),
    "prop_D": (propulsion.REMUS100_PROP_D, "m", "Propeller diameter (REMUS 100: 5.5 in, Allen et al. 2000)",
               dict(min=0.0, min_exclusive=True)),
    "prop_KT0": (propulsion.REMUS100_KT0, "1", "Propeller thrust coefficient K_T at J = 0 (Wageningen B3-71.8, "
                 "P/D = 1, as in PythonVehicleSimulator remus100.py)", dict(min=0.0, min_exclusive=True)),
    "prop_KT1": (propulsion.REMUS100_KT1, "1", "Slope dK_T/dJ of the propeller's thrust coefficient (calibrated "
                 "to Prestero's cruise: 3.86 N at 1500 rpm and 1.5 m/s; EQUATIONS 19.1)", dict(max=0.0)),
    "wake_fraction": (propulsion.REMUS100_WAKE_FRACTION, "1", "Wake fraction w: the advance speed is (1 - w) u "
                      "(Allen et al. 2000)", dict(min=0.0, max=1.0, max_exclusive=True)),
    "thrust_deduction": (propulsion.REMUS100_THRUST_DEDUCTION, "1", "Thrust deduction t: the hull feels "
                         "(1 - t) T (PythonVehicleSimulator remus100.py)", dict(min=0.0, max=1.0, max_exclusive=True)),
}
#: The names of the fin and propeller allocation parameters, in declaration order.
FIN_FIELDS = tuple(_FIN)


def fin_param(name, told=""):
    """The parameter field ``name`` of :data:`FIN_FIELDS` (EQUATIONS 19.3); ``told`` as for the thrusters."""
    default, unit, desc, bounds = _FIN[name]
    return param(default, unit, f"{desc}{told}; used with actuators = 'fins'.", "EQUATIONS 19.3", **bounds)


def allocate_fins(X, M, u, p):
    """Stern-plane angle and propeller rate for the demand (X, M) at the measured speed u, pitch first.

    docs/EQUATIONS.md 19.3.  ``p`` carries the :data:`FIN_FIELDS` (a controller's parameters).

    * delta_s = :func:`auvcore.propulsion.fin_angle` of M with the nose-down authority -M_uuds u|u|
      (taken at fin_u_min below it), clipped to +-delta_s_max;
    * n_prop = :func:`auvcore.propulsion.propeller_rate` of the thrust X / (1 - t) at the advance
      speed (1 - w) u, clipped to +-n_max.

    Returns
    -------
    (delta_s, n_prop, X_a, M_a)
        The commands (rad, rev/s) and the force and moment they give at u by the controller's own
        model (N, N.m): ``M_a = -M_uuds u|u| delta_s``, ``X_a = (1 - t) T(n_prop, (1 - w) u)``, and
        exactly ``(X, M)`` where the demand is met (no clipping, |u| >= fin_u_min).
    """
    k = -p.M_uuds                                  # nose-down moment per u|u| and radian (EQUATIONS 19.3)
    dmax = p.delta_s_max
    delta = propulsion.fin_angle(M, k, u, dmax, p.fin_u_min)
    if abs(u) >= p.fin_u_min and -dmax < delta < dmax:
        M_a = M
    else:
        M_a = k * u * abs(u) * delta
    keep = 1.0 - p.thrust_deduction
    u_a = (1.0 - p.wake_fraction) * u
    n = propulsion.propeller_rate(X / keep, u_a, p.rho, p.prop_D, p.prop_KT0, p.prop_KT1)
    n_max = p.n_max
    if n > n_max or n < -n_max:
        n = n_max if n > 0.0 else -n_max
        X_a = keep * propulsion.propeller_thrust(n, u_a, p.rho, p.prop_D, p.prop_KT0, p.prop_KT1)
    else:
        X_a = X
    return delta, n, X_a, M_a
