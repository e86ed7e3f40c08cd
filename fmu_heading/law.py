"""Heading autopilot law: integral line-of-sight guidance, heading PID, rudder allocation (standard library only).

docs/EQUATIONS.md section 18.  Horizontal plane, NED: x north, y east (m), heading psi
clockwise from north (rad), yaw rate r = d psi/dt (rad/s), yaw moment N positive turning
the nose to starboard (N.m).  A track is a list of straight segments (:class:`Segment`);
on the active one, with its start (x_k, y_k) and azimuth chi_k (clockwise from north),

    x_e =  (x - x_k) cos chi_k + (y - y_k) sin chi_k          along-track (m)          (18.1)
    y_e = -(x - x_k) sin chi_k + (y - y_k) cos chi_k          cross-track, > 0 right  (18.1)
    psi_d = chi_k - atan((y_e + kappa y_int) / Delta)                                 (18.2)
    y_int_dot = Delta y_e / (Delta^2 + (y_e + kappa y_int)^2)                         (18.3)
    e_psi = wrap(psi_d - psi),    r_max = max(|u|, u_min) / R_min
    r_d = clamp(Kp e_psi / Kd, +-r_max)                                               (18.4)
    N_d = Kd (r_d - r) + Ki psi_int,          psi_int_dot = e_psi                      (18.4)
    delta_r = fin_angle(N_d, N_uudr, u, delta_max, u_min)                             (18.5)

(18.4) is the heading PID N_d = Kp e_psi + Ki psi_int - Kd r (derivative on the measured rate)
whenever |Kp e_psi / Kd| <= r_max; for larger errors its proportional part becomes a yaw-rate
command held at the rate of the smallest turning radius R_min.  The limit is what keeps the
vehicle: its sway-yaw motion is open-loop unstable (the Munk moment, pole +0.35 1/s at 1 m/s for
the 160 kg vehicle), the rudder must hold a steady turn against it, and the stern's own sway adds
to the rudder's effective angle, which reaches its stall near 0.1 rad/s: a faster turn cannot be
stopped (section 18.6).

(18.2)-(18.3) are the integral LOS law of Borhaug, Pavlov and Pettersen (2008, Proc. 47th
IEEE CDC, pp. 4984-4991), as in Fossen (2021, Handbook, 2nd ed., chapter 12, integral LOS
for straight-line paths) and his MSS ``GNC/ILOSpsi.m``: the integral builds the crab angle
that holds the vehicle on the track in a cross current, and its rate falls as the vehicle is
far from the track (a natural anti-windup).  (18.5) is the shared inverse of the rudder's
u^2 authority N = N_uudr u|u| delta_r (Prestero 2001; :func:`auvcore.propulsion.fin_angle`,
docs/EQUATIONS.md section 19).  Anti-windup (the integrators held far from the track, conditional
integration at the rudder's and the yaw rate's limits, the bounds) is in :mod:`fmu_heading.discrete`.
"""
import math
from collections import namedtuple

from auvcore.frame import wrap_angle
from auvcore.propulsion import fin_angle

__all__ = ["Segment", "HeadingOutput", "segments", "track_errors", "ilos", "heading_pid", "along_distance",
           "evaluate", "attitude_weight", "y_int_bound", "CRAB_MAX", "Y_INT_MARGIN"]

#: The crab angle the derived ILOS bound holds at most (rad), and its margin over the steady value (EQUATIONS 18.8).
CRAB_MAX = math.radians(60.0)
Y_INT_MARGIN = 1.25

Segment = namedtuple("Segment", ["x0", "y0", "chi", "length", "s0"])
Segment.__doc__ = """One straight segment of the track (docs/EQUATIONS.md 18.1).

Attributes
----------
x0, y0 : float
    Start point, north and east (m).
chi : float
    Azimuth of the segment, clockwise from north (rad).
length : float
    Length (m); ``math.inf`` for the last segment, which extends past its last waypoint.
s0 : float
    Along-track distance of the start point from the track's first point (m).
"""

HeadingOutput = namedtuple("HeadingOutput", ["delta_r", "N_d", "psi_d", "y_track", "x_track", "e_psi", "r_d",
                                             "int_dot", "saturated", "rate_limited", "x_along", "position",
                                             "weight", "y_int_bound"])
HeadingOutput.__doc__ = """The law at one instant.

Attributes
----------
delta_r : float
    Rudder angle command (rad, Prestero's sign: N = N_uudr u^2 delta_r), within +-delta_max.
N_d : float
    Yaw moment demand of the PID (N.m, NED: positive turns the nose to starboard).
psi_d : float
    Desired heading (rad), wrapped to (-pi, pi].
y_track, x_track : float
    Cross-track error (m, positive right of the track) and along-track distance from the track's
    first point (m).
e_psi : float
    Heading error wrap(psi_d - psi) (rad).
r_d : float
    Yaw-rate command Kp e_psi / Kd, within +-r_max (rad/s).
int_dot : tuple of float
    Rates of the integrators (y_int_dot (1), psi_int_dot (rad)).
saturated : int
    0 when the rudder command is within its limit; else +1 or -1, the sign of N_d (the side on
    which the demand exceeds the rudder's authority).
rate_limited : bool
    True when the yaw-rate command is at +-r_max.
x_along : float
    Along-track distance flown (m, EQUATIONS 22.3): the arc length of the horizontal path through the
    positions of the evaluations, from the x_track of the first one (:func:`along_distance`).
position : tuple of float
    The (x, y) the law was evaluated at (m): the next step's anchor of x_along.
weight : float
    The heading term's weight w(theta, phi) in [0, 1] (EQUATIONS 18.8): 1 in level flight, 0 beyond the fade ends.
y_int_bound : float
    The bound on the ILOS integral at this instant (s; EQUATIONS 18.8).
"""


def segments(points):
    """The straight segments through the waypoints ``points`` ((x, y) pairs, m), the last one endless.

    Parameters
    ----------
    points : sequence of (float, float)
        At least two waypoints (north, east) in m; consecutive points distinct.

    Returns
    -------
    tuple of Segment
    """
    out, s0 = [], 0.0
    for k in range(len(points) - 1):
        (xa, ya), (xb, yb) = points[k], points[k + 1]
        length = math.hypot(xb - xa, yb - ya)
        last = k == len(points) - 2
        out.append(Segment(xa, ya, math.atan2(yb - ya, xb - xa), math.inf if last else length, s0))
        s0 += length
    return tuple(out)


def track_errors(x, y, seg):
    """Along-track and cross-track errors (x_e, y_e) of (x, y) on the segment ``seg`` (m), eq 18.1.

    y_e > 0 to the right of the segment (east of a north-going one); x_e from the segment's start.
    """
    c, s = math.cos(seg.chi), math.sin(seg.chi)
    dx, dy = x - seg.x0, y - seg.y0
    return dx * c + dy * s, -dx * s + dy * c


def ilos(y_e, y_int, chi, lookahead, kappa):
    """Integral line-of-sight heading and the integral's rate, eqs 18.2-18.3 (Borhaug et al. 2008).

    Parameters
    ----------
    y_e : float
        Cross-track error (m, positive right of the track).
    y_int : float
        The integral state (s).
    chi : float
        Track azimuth (rad, clockwise from north).
    lookahead : float
        Look-ahead distance Delta (m, > 0).
    kappa : float
        Integral gain (m/s, >= 0; 0 gives the proportional LOS law).

    Returns
    -------
    (float, float)
        psi_d (rad, not wrapped) and y_int_dot (1).
    """
    e = y_e + kappa * y_int
    return chi - math.atan(e / lookahead), lookahead * y_e / (lookahead * lookahead + e * e)


def heading_pid(e_psi, r, psi_int, Kp, Ki, Kd, r_max):
    """Yaw moment demand and yaw-rate command of the rate-limited heading PID, eq 18.4.

    N_d = Kd (r_d - r) + Ki psi_int with r_d = clamp(Kp e_psi / Kd, +-r_max): the PID
    Kp e_psi + Ki psi_int - Kd r (derivative on the measured rate) while |Kp e_psi / Kd| <= r_max.

    Parameters
    ----------
    e_psi : float
        Heading error (rad), wrapped.
    r : float
        Yaw rate (rad/s).
    psi_int : float
        Integral of the heading error (rad.s).
    Kp, Ki, Kd : float
        Gains (N.m per rad, per rad.s, per rad/s); Kd > 0.
    r_max : float
        Yaw-rate limit (rad/s, > 0).

    Returns
    -------
    (float, float, bool)
        N_d (N.m), r_d (rad/s) and whether r_d is at its limit.
    """
    r_d = Kp * e_psi / Kd
    limited = abs(r_d) > r_max
    if limited:
        r_d = r_max if r_d > 0.0 else -r_max
    return Kd * (r_d - r) + Ki * psi_int, r_d, limited


def along_distance(x, y, anchor, x_track):
    """Along-track distance flown to (x, y) (m), EQUATIONS 22.3.

    ``anchor`` is None before the first step (then the distance is the along-track position ``x_track`` on the
    planned track), else ``(s, x_a, y_a)``: the distance s flown to the position (x_a, y_a) of the previous
    step's evaluation, so that s_n = s_(n-1) + hypot(x_n - x_(n-1), y_n - y_(n-1)).  It never decreases, through
    a turn or a segment switch (where the projection x_track jumps back or shrinks).
    """
    if anchor is None:
        return x_track
    s, xa, ya = anchor
    return s + math.hypot(x - xa, y - ya)


def _fade(a, start, end):
    """1 for |a| <= start, 0 for |a| >= end, a cosine blend between (C1)."""
    a = abs(a)
    if a <= start:
        return 1.0
    if a >= end:
        return 0.0
    return 0.5 * (1.0 + math.cos(math.pi * (a - start) / (end - start)))


def attitude_weight(theta, phi, hp):
    """The heading term's weight w(theta, phi) in [0, 1] (EQUATIONS 18.8): it fades with |pitch| and |roll|.

    The yaw angle's rate is psi_dot = (q sin phi + r cos phi) / cos theta: near +-90 deg of pitch the heading is
    ill-conditioned (a small body rotation sweeps it through any angle) and the body yaw the rudder drives no
    longer turns the heading; rolled beyond 90 deg the rudder turns it the wrong way.  So the term that drives
    a turn towards psi_d is faded out between ``pitch_fade_start`` and ``pitch_fade_end`` (and the roll pair),
    leaving the yaw-rate damping -Kd r, which only takes rotation out.
    """
    return _fade(theta, hp.pitch_fade_start, hp.pitch_fade_end) * _fade(phi, hp.roll_fade_start, hp.roll_fade_end)


def y_int_bound(u, hp):
    """The ILOS integral's bound (s), EQUATIONS 18.8: ``y_int_max`` if set, else from ``cross_current_max``.

    In a steady cross current V the integral holds kappa y_int = Delta tan(beta), the crab angle
    beta = asin(V / u) (18.2).  The bound is Y_INT_MARGIN times that for the greatest cross current it is told
    to expect, at the measured speed (at least u_min), beta capped at CRAB_MAX.
    """
    if hp.y_int_max > 0.0:
        return hp.y_int_max
    if hp.kappa <= 0.0:
        return 0.0
    au = abs(u)
    s = hp.cross_current_max / (au if au > hp.u_min else hp.u_min)
    beta = math.asin(s) if s < math.sin(CRAB_MAX) else CRAB_MAX
    return Y_INT_MARGIN * hp.lookahead / hp.kappa * math.tan(beta)


def evaluate(meas, seg, integrals, hp, anchor=None):
    """Commands and the integrators' rates at one instant, eqs 18.1-18.5.

    Parameters
    ----------
    meas : sequence of float
        (x, y, psi, r, u[, theta, phi]): north, east (m), heading (rad), yaw rate (rad/s), surge speed through
        the water (m/s), and (issue 25) the pitch (rad, nose-down) and roll (rad); without them, 0.
    seg : Segment
        The active segment.
    integrals : sequence of float
        (y_int (s), psi_int (rad.s)).
    hp : fmu_heading.params.HeadingParams
    anchor : tuple of float or None
        ``(s, x_a, y_a)``, the along-track distance flown at the previous step's position (None before the first
        step): :func:`along_distance`.

    Returns
    -------
    HeadingOutput
    """
    x, y, psi, r, u = meas[:5]
    theta, phi = (meas[5], meas[6]) if len(meas) > 5 else (0.0, 0.0)
    y_int, psi_int = integrals
    x_e, y_e = track_errors(x, y, seg)
    psi_d, y_int_dot = ilos(y_e, y_int, seg.chi, hp.lookahead, hp.kappa)
    psi_d = wrap_angle(psi_d)
    e_psi = wrap_angle(psi_d - psi)
    au = abs(u)
    r_max = (au if au > hp.u_min else hp.u_min) / hp.turn_radius_min
    w = attitude_weight(theta, phi, hp)
    if w == 1.0 and theta == 0.0:
        N_d, r_d, limited = heading_pid(e_psi, r, psi_int, hp.Kp_psi, hp.Ki_psi, hp.Kd_psi, r_max)
    else:
        # EQUATIONS 18.8: the rate command is the heading rate's, psi_dot = r cos phi / cos theta, so the body rate
        # for it is r_d cos theta (the loop's gain stays that of level flight), and the heading term and its
        # integral fade with w; -Kd r always damps.
        _, r_d, limited = heading_pid(e_psi, r, psi_int, hp.Kp_psi, hp.Ki_psi, hp.Kd_psi, r_max)
        r_d *= w * math.cos(theta)
        N_d = hp.Kd_psi * (r_d - r) + w * hp.Ki_psi * psi_int
    delta_r = fin_angle(N_d, hp.N_uudr, u, hp.delta_max, hp.u_min)
    saturated = 0 if abs(delta_r) < hp.delta_max else (1 if N_d > 0.0 else -1)
    x_track = seg.s0 + x_e
    return HeadingOutput(delta_r, N_d, psi_d, y_e, x_track, e_psi, r_d, (y_int_dot, e_psi), saturated,
                         limited, along_distance(x, y, anchor, x_track), (x, y), w, y_int_bound(u, hp))
