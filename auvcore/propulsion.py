"""Propeller and fin forces, and their inverses (standard library only).

docs/EQUATIONS.md section 19.  Pure functions on floats with explicit
arguments (no parameter objects): the 6-DOF plant integrates the forward
maps, the bottom-following controllers allocate their demands through the
inverses, so each actuator law is written once and both sides use the same
one.

Propeller (Fossen 2021, Handbook, section 9.1, propeller thrust and torque; the linear
K_T(J), K_Q(J) of PythonVehicleSimulator ``vehicles/remus100.py``, from the
Wageningen B-series): with the advance ratio J = u_a / (n D),

    T = rho D^4 K_T(J) n|n| = rho D^4 (K_T0 n|n| + K_T1 (u_a/D) |n|)     (N)
    Q = rho D^5 K_Q(J) n|n| = rho D^5 (K_Q0 n|n| + K_Q1 (u_a/D) |n|)     (N.m)

written once for both signs of n (rev/s), so that T(-n, -u_a) = -T(n, u_a).
With K_T1 < 0 the thrust falls as J grows and vanishes at J_0 = -K_T0/K_T1.
The advance speed is u_a = (1 - w_wake) u and the force on the hull
(1 - t_ded) T (wake fraction and thrust deduction, Fossen 2021 section 9.1; the
REMUS values of Allen, Vorus and Prestero 2000 as used by Fossen: w = 0.056,
t = 0.1); the caller applies them.

Fin (Prestero 2001, MIT/WHOI thesis, section 3.6.3, "control fin forces and
moments"): the lift of one fin

    L = 1/2 rho C_L(alpha_eff) S u_r^2,     alpha_eff = delta - atan2(u_n, u_r)

with u_r the local axial and u_n the local cross-flow velocity at the fin
(the caller forms them from the body velocities and the fin's position:
:func:`fin_effective_angle` takes the local velocities).
C_L(alpha) = C_L_alpha alpha up to the stall angle; beyond it the lift falls
linearly to zero at 90 deg (a stall model of this project's choosing, section
19; the flow from behind is handled by reducing alpha to (-pi/2, pi/2]).

The fin angle for a demanded moment inverts the small-angle law
M = M_uud u|u| delta (Prestero's M_uuds u^2 delta_s written odd in u) with
the authority taken at u_min below |u| = u_min, so that the command stays
bounded at low speed, and clipped to +-delta_max.
"""
import math

__all__ = [
    "propeller_thrust", "propeller_torque", "propeller_rate",
    "fin_effective_angle", "fin_lift_coefficient", "fin_lift", "fin_angle",
    "REMUS100_RHO", "REMUS100_PROP_D", "REMUS100_KT0", "REMUS100_KT1", "REMUS100_KQ0", "REMUS100_KQ1",
    "REMUS100_WAKE_FRACTION", "REMUS100_THRUST_DEDUCTION", "REMUS100_N_MAX", "REMUS100_N_CRUISE",
    "REMUS100_U_CRUISE", "REMUS100_X_PROP_CRUISE", "REMUS100_K_PROP_CRUISE",
    "REMUS100_CL_ALPHA", "REMUS100_S_FIN", "REMUS100_X_FIN", "REMUS100_Z_UUDS", "REMUS100_M_UUDS",
    "REMUS100_Y_UUDR", "REMUS100_N_UUDR", "REMUS100_DELTA_MAX", "REMUS100_ALPHA_STALL",
    "FIN_U_MIN",
]

# ---------------------------------------------------------------------------------------------
# REMUS 100 constants, defined once for the 6-DOF plant's preset and the controllers' defaults.
# ---------------------------------------------------------------------------------------------
#: Water density (kg/m^3): 1030, Prestero 2001 (as in Hall and Anstee 2011's coefficient file).
REMUS100_RHO = 1030.0
#: Propeller diameter (m): 5.5 in (Allen, Vorus, Prestero 2000; PythonVehicleSimulator remus100.py).
REMUS100_PROP_D = 0.14
#: Wake fraction: u_a = 0.944 u (Allen et al. 2000, as in PythonVehicleSimulator remus100.py).
REMUS100_WAKE_FRACTION = 0.056
#: Thrust deduction t: the hull feels (1 - t) T (PythonVehicleSimulator remus100.py, t_prop = 0.1).
REMUS100_THRUST_DEDUCTION = 0.1
#: Bollard thrust and torque coefficients K_T(0), K_Q(0): Wageningen B3, blade-area ratio 0.718,
#: P/D = 1 (PythonVehicleSimulator remus100.py, ``wageningen(0, 1, 0.718, 3)``).
REMUS100_KT0 = 0.4566
REMUS100_KQ0 = 0.0700
#: Prestero's cruise point (2001, the propeller terms of his model; TRUTH-MODEL.md): 1500 rpm at
#: 1.5 m/s with X_prop = 3.86 N on the hull and K_prop = -0.543 N.m (roll reaction on the hull).
REMUS100_N_CRUISE = 1500.0 / 60.0           # rev/s
REMUS100_U_CRUISE = 1.5                     # m/s
REMUS100_X_PROP_CRUISE = 3.86               # N
REMUS100_K_PROP_CRUISE = -0.543             # N.m
#: Largest propeller rate (rev/s): 2500 rpm, the rate at which the curve below (through Prestero's cruise
#: point) drives the remus100 hull at its rated top speed, 2.5 m/s (about 5 kt: WHOI's REMUS, "speeds up
#: to 2.5 meters per second", WHOI Oceanus magazine, "Robo-Sailors"; Fossen's remus100.py: 2.5 m/s at its
#: 1525 rpm, with its own hull and propeller).  At fixed advance ratio the thrust and the drag both go as
#: u^2, so the steady speed is proportional to the rate: 1500 rpm -> 1.502 m/s, 2500 rpm -> 2.505 m/s (trim, EQUATIONS 17.12).
#: It was 1525 rpm (Fossen's nMax), which capped the preset at 1.53-1.59 m/s (issue 25).
REMUS100_N_MAX = 2500.0 / 60.0
# The slopes K_T1, K_Q1.  Fossen's Wageningen line, K_T = 0.4566 + (0.1798 - 0.4566)/0.6632 J,
# gives 71 N at Prestero's cruise point, 18 times the 3.86 N that balances Prestero's hull drag
# (his propeller is lightly loaded, near its zero-thrust advance ratio).  The 6-DOF preset must
# cruise at Prestero's speed at his setting (issue 19), so the bollard values are kept and the
# slopes are calibrated through the cruise point: K_T(J_c) (1 - t) rho D^4 n_c^2 = X_prop,
# K_Q(J_c) rho D^5 n_c^2 = |K_prop|, J_c = (1 - w) u_c / (n_c D) = 0.4046.  Section 19.
_J_CRUISE = (1.0 - REMUS100_WAKE_FRACTION) * REMUS100_U_CRUISE / (REMUS100_N_CRUISE * REMUS100_PROP_D)
_KT_CRUISE = REMUS100_X_PROP_CRUISE / ((1.0 - REMUS100_THRUST_DEDUCTION) * REMUS100_RHO
                                       * REMUS100_PROP_D ** 4 * REMUS100_N_CRUISE ** 2)
_KQ_CRUISE = -REMUS100_K_PROP_CRUISE / (REMUS100_RHO * REMUS100_PROP_D ** 5 * REMUS100_N_CRUISE ** 2)
#: dK_T/dJ and dK_Q/dJ (1), calibrated through Prestero's cruise point (about -1.086 and -0.134).
REMUS100_KT1 = (_KT_CRUISE - REMUS100_KT0) / _J_CRUISE
REMUS100_KQ1 = (_KQ_CRUISE - REMUS100_KQ0) / _J_CRUISE

#: Fin lift slope (1/rad) and area of one fin (m^2), Prestero 2001 (3.12, 0.00665; as in Hall and Anstee 2011).
REMUS100_CL_ALPHA = 3.12
REMUS100_S_FIN = 0.00665
#: Fin post position (m, body x, NED): x_fin = -M_uuds / Z_uuds = -0.638 (Prestero's tabulated
#: fin coefficients; some copies give -0.6827, e.g. Hall and Anstee 2011's coefficient file).
REMUS100_X_FIN = -0.638
#: Prestero's (NED) control-surface coefficients (2001; Hall and Anstee 2011): Z_uuds = -9.64 kg/(m rad),
#: M_uuds = -6.15 kg/rad (stern planes), Y_uudr = 9.64 kg/(m rad), N_uudr = -6.15 kg/rad (rudders).
#: In the project's nose-down pitch convention the stern-plane moment is M = -M_uuds u^2 delta_s.
REMUS100_Z_UUDS = -9.64
REMUS100_M_UUDS = -6.15
REMUS100_Y_UUDR = 9.64
REMUS100_N_UUDR = -6.15
#: Fin deflection limit (rad): 15 deg (PythonVehicleSimulator lib/actuator.py; REALISM.md lists
#: +-13.6 deg for Prestero, unconfirmed, and +-20 deg for MSS remus100.m; the current
#: PythonVehicleSimulator vehicles/remus100.py allows 30 deg).
REMUS100_DELTA_MAX = math.radians(15.0)
#: Stall angle (rad): 20 deg, this project's choice (low-aspect-ratio fins stall at 15-25 deg;
#: not a measured REMUS figure).  Section 19.
REMUS100_ALPHA_STALL = math.radians(20.0)
#: Default low-speed floor of the fin authority (m/s), section 19.
FIN_U_MIN = 0.5


def propeller_thrust(n, u_a, rho, D, KT0, KT1):
    """Propeller thrust T = rho D^4 (K_T0 n|n| + K_T1 (u_a/D) |n|) (N), section 19.1.

    Fossen 2021, section 9.1, with the linear K_T(J) = K_T0 + K_T1 J, J = u_a/(n D), of
    PythonVehicleSimulator ``vehicles/remus100.py`` (there for n > 0 only; here for both
    signs, odd in (n, u_a)).

    Parameters
    ----------
    n : float
        Propeller rate (rev/s; rpm = 60 n).
    u_a : float
        Advance speed (m/s), (1 - w) u.
    rho : float
        Water density (kg/m^3).
    D : float
        Propeller diameter (m).
    KT0, KT1 : float
        K_T at J = 0 and dK_T/dJ (1).

    Returns
    -------
    float
        Thrust (N) along the body x axis, before the thrust deduction.
    """
    an = abs(n)
    return rho * D ** 4 * (KT0 * n * an + KT1 * (u_a / D) * an)


def propeller_torque(n, u_a, rho, D, KQ0, KQ1):
    """Propeller shaft torque Q = rho D^5 (K_Q0 n|n| + K_Q1 (u_a/D) |n|) (N.m), section 19.1.

    Fossen 2021, section 9.1, with the linear K_Q(J) of PythonVehicleSimulator ``remus100.py``.
    Q has the sign of n (the torque the shaft delivers to the propeller); the roll moment on
    the hull is its reaction, whose sign depends on the propeller's hand (Prestero: K_prop =
    -0.543 N.m at cruise): the caller applies it.
    """
    an = abs(n)
    return rho * D ** 5 * (KQ0 * n * an + KQ1 * (u_a / D) * an)


def propeller_rate(T, u_a, rho, D, KT0, KT1):
    """The rate n (rev/s) that gives the thrust T at the advance speed u_a: the inverse of
    :func:`propeller_thrust`, section 19.1.  Not clipped (the caller clips to its n_max).

    With c = rho D^4, b = K_T1 u_a / D and the rotation's sign s = sign(T) (+1 for T = 0), |n|
    solves K_T0 |n|^2 + s b |n| - |T|/c = 0; the root taken is the positive one,
    |n| = (-s b + sqrt(b^2 + 4 K_T0 |T|/c)) / (2 K_T0), written without cancellation.  It is
    the root with the rotation's sign on which thrust rises with the rate (dT/dn =
    c sqrt(b^2 + 4 K_T0 |T|/c) > 0): a forward demand spins the propeller forward, a braking
    demand in reverse.  At forward speed a zero demand gives the zero-thrust rate
    u_a / (D J_0), J_0 = -K_T0/K_T1, not 0.

    Parameters
    ----------
    T : float
        Demanded thrust (N), before the thrust deduction.
    u_a, rho, D, KT0, KT1 : float
        As in :func:`propeller_thrust`; KT0 > 0.

    Returns
    -------
    float
        Propeller rate (rev/s).
    """
    c = rho * D ** 4
    s = 1.0 if T >= 0.0 else -1.0
    t = abs(T) / c
    beta = s * KT1 * (u_a / D)
    root = math.sqrt(beta * beta + 4.0 * KT0 * t)
    if beta > 0.0:
        m = 2.0 * t / (beta + root)
    else:
        m = (root - beta) / (2.0 * KT0)
    return s * m


def fin_effective_angle(delta, u_r, u_n):
    """Effective angle of attack alpha_eff = delta - atan2(u_n, u_r) (rad), section 19.2.

    Prestero 2001, section 3.6.3: the fin's angle relative to the local flow.  ``u_r`` is the
    fin's axial speed through the water and ``u_n`` its velocity through the water along the
    direction of its positive lift (m/s), formed by the caller from the body velocities
    relative to the water and the fin's position (rigid-body velocity v + omega x r_fin):

    * stern plane at x_fin (NED; a positive delta_s lifts the tail, Z_uuds < 0): the fin moves
      down at w - x_fin q, so u_n = -(w - x_fin q) and alpha_eff = delta_s + atan2(w - x_fin q, u);
    * rudder at x_fin (NED; a positive delta_r pushes the tail to starboard, Y_uudr > 0):
      u_n = v + x_fin r.

    Linearised at small angles this gives Prestero's fin damping terms (Z_wf = -1/2 rho C_L_alpha
    S u per fin, Z_qf = 1/2 rho C_L_alpha S x_fin u, as in Hall and Anstee 2011, DSTO-TR-2576).
    """
    return delta - math.atan2(u_n, u_r)


def fin_lift_coefficient(alpha, CL_alpha, alpha_stall):
    """Lift coefficient C_L(alpha) (1) with stall, section 19.2 (this project's stall model).

    alpha is first reduced to (-pi/2, pi/2] (a fin in reversed flow: the angle from the
    reversed flow).  Then C_L = C_L_alpha alpha for |alpha| <= alpha_stall and, beyond,
    C_L = C_L_alpha alpha_stall (pi/2 - |alpha|) / (pi/2 - alpha_stall) sign(alpha): continuous,
    odd, largest at the stall angle and zero at 90 deg.
    """
    half = 0.5 * math.pi
    if alpha > half or alpha <= -half:
        alpha = math.remainder(alpha, math.pi)   # in [-pi/2, pi/2]
        if alpha <= -half:
            alpha = half
    a = abs(alpha)
    if a <= alpha_stall:
        return CL_alpha * alpha
    cl = CL_alpha * alpha_stall * (half - a) / (half - alpha_stall)
    return cl if alpha > 0.0 else -cl


def fin_lift(alpha_eff, u_r, rho, CL_alpha, S, alpha_stall):
    """Lift of one fin L = 1/2 rho C_L(alpha_eff) S u_r^2 (N), section 19.2 (Prestero 2001, 3.6.3).

    Positive for a positive effective angle; the direction (perpendicular to the local flow,
    in the fin's lift plane) is the caller's.
    """
    return 0.5 * rho * fin_lift_coefficient(alpha_eff, CL_alpha, alpha_stall) * S * u_r * u_r


def fin_angle(M_d, M_uud, u, delta_max, u_min):
    """Fin angle for a demanded moment through its u^2 authority, section 19.3.

    delta = M_d / (M_uud u_e |u_e|), clipped to +-delta_max, with u_e = u where |u| >= u_min and
    u_e = u_min sign(u) (sign(0) = +1) below: at low speed the authority is taken at u_min, so
    the command stays bounded (and saturates) instead of growing as 1/u^2.

    Parameters
    ----------
    M_d : float
        Demanded moment (N.m) in the convention of ``M_uud``.
    M_uud : float
        Moment per u|u| and per radian of deflection (kg/rad), nonzero, in the same convention
        as M_d (the project's nose-down pitch: -M_uuds of Prestero, i.e. +6.15 for REMUS 100).
    u : float
        Speed through the water (m/s).
    delta_max : float
        Deflection limit (rad, > 0).
    u_min : float
        Low-speed floor of the authority (m/s, > 0).

    Returns
    -------
    float
        Fin angle (rad) in [-delta_max, delta_max].
    """
    au = abs(u)
    if au < u_min:
        au = u_min
    delta = M_d / (M_uud * au * au) if u >= 0.0 else -M_d / (M_uud * au * au)
    return delta_max if delta > delta_max else -delta_max if delta < -delta_max else delta
