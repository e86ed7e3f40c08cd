"""Parameters of the heading autopilot (docs/EQUATIONS.md section 18).

Sized for the 160 kg vehicle at u = 1 m/s with a 0.2 m/s cross current (section 18.6):
the REMUS 100 rudder and yaw inertia of Prestero (2001, MIT/WHOI thesis) scaled by
geometric similarity as the 6-DOF plant's ``auv160`` preset and the 3-DOF plant are
(:data:`auvcore.model.LAMBDA` = (160/30.48)^(1/3) = 1.7379, :func:`auvcore.model.scaled`: a
coefficient in kg.m^k scales with lambda^(3+k)):

* yaw inertia with added inertia J = (I_z - N_rdot) lambda^5 = (3.45 + 4.88) 15.85 = 132.1 kg.m^2;
* rudder authority N_uudr lambda^3 u^2 = -6.15 x 5.249 = -32.28 N.m/rad at 1 m/s, so
  |N| <= 8.45 N.m at delta_max = 15 deg.

The heading PID places the yaw loop, taken as J r_dot = N, at omega_n = 0.8 rad/s with
zeta = 0.9: Kp = J omega_n^2, Kd = 2 zeta omega_n J, Ki = 0.1 omega_n Kp; the look-ahead, the
integral gain and the smallest turning radius were then chosen on a sway-yaw model with Prestero's
coefficients and the 6-DOF plant's rudder (effective angle with the stern's sway, stall), and
checked on the 6-DOF plant's equations (section 18.6, with the closed-loop poles and the runs).
"""
import math
from dataclasses import dataclass

from auvcore.model import LAMBDA, scaled
from auvcore.paths import ProfileError, _pick, table_rows, text_lines
from auvcore.propulsion import FIN_U_MIN, REMUS100_DELTA_MAX, REMUS100_N_UUDR
from auvcore.spec import ParameterError, param

__all__ = ["HeadingParams", "YAW_INERTIA", "waypoint_list", "read_waypoints", "is_waypoint_file", "WaypointFileError",
           "NORTH_NAMES", "EAST_NAMES", "LINE_NAMES"]

#: Yaw inertia with added inertia of the 160 kg vehicle, (I_z - N_rdot) lambda^5 (kg.m^2), Prestero
#: 2001: I_z = 3.45 kg.m^2, N_rdot = -4.88 kg.m^2 at 30.48 kg.  Used to size the gains (section 18.6).
YAW_INERTIA = (3.45 + 4.88) * LAMBDA ** 5
_OMEGA, _ZETA = 0.8, 0.9                     # the yaw loop's natural frequency (rad/s) and damping


#: Header names of a waypoint file's north, east and survey-line columns (EQUATIONS 22.2), compared in lower
#: case with the unit suffix taken off as for a profile (``x_m``, ``north (m)``: :func:`auvcore.paths._header_cell`).
NORTH_NAMES = ("x", "north", "n", "northing")
EAST_NAMES = ("y", "east", "e", "easting")
LINE_NAMES = ("line",)


class WaypointFileError(ProfileError):
    """A waypoint file that cannot be read; names the file and the line (as a profile's ProfileError does)."""

    def __init__(self, path, line, reason):
        super().__init__(path, line, reason)
        where = f"{path}:{line}" if line else f"{path}"
        self.args = (f"waypoints file {where}: {reason}",)

    def __str__(self):
        return self.args[0]


def read_waypoints(filename):
    """Read a waypoint CSV: ``(points, lines)``, points ((north, east), ...) in m, lines (int, ...) (EQUATIONS 22.2).

    Lines starting with ``#`` and blank lines are ignored.  The first other line may be a header naming the
    columns with or without a unit suffix in metres (``x_m,y_m``, ``north_m,east_m``, ``north (m)``; another unit
    is refused naming it): north is the first of :data:`NORTH_NAMES`, east the first of :data:`EAST_NAMES`, an
    optional ``line`` column (:data:`LINE_NAMES`) the survey line each waypoint starts or ends (an integer, 0
    for the run-in and the turns: :mod:`harness.survey`); other columns are ignored.  Without a header: north,
    east in the first two columns, then an optional line number.  ``lines`` is all zeros without a line
    column.  At least two points, consecutive points distinct.  Raises :class:`WaypointFileError` (a
    ProfileError) naming the file and the line.
    """
    text = text_lines(filename, WaypointFileError)
    cols, points, lines = (0, 1, None), [], []
    for lineno, cells, first, parsed in table_rows(text):
        if first:
            if parsed is not None:
                names = [n for n, _ in parsed]
                found = []
                for what, wanted in (("north", NORTH_NAMES), ("east", EAST_NAMES), ("line", LINE_NAMES)):
                    found.append(next((_pick(names, cells, w, what, filename, lineno) for w in wanted
                                       if w in names), None))
                if found[0] is None or found[1] is None:
                    raise WaypointFileError(filename, lineno, f"header {cells!r} must name a north column "
                                            f"({', '.join(NORTH_NAMES)}) and an east column "
                                            f"({', '.join(EAST_NAMES)}), in m")
                for i in found[:2]:
                    if parsed[i][1] not in ("", "m"):
                        raise WaypointFileError(filename, lineno, f"column {cells[i]!r} is in {parsed[i][1]!r}; "
                                                "north and east must be in metres (m)")
                cols = tuple(found)
                continue
            if len(cells) >= 3:
                cols = (0, 1, 2)
        need = max(i for i in cols if i is not None) + 1
        if len(cells) < need:
            raise WaypointFileError(filename, lineno, f"expected at least {need} columns, got {len(cells)}")
        p = []
        for i, what in zip(cols[:2], ("north", "east")):
            try:
                v = float(cells[i])
            except ValueError:
                raise WaypointFileError(filename, lineno, f"{what} cell {cells[i]!r} is not a number") from None
            if not math.isfinite(v):
                raise WaypointFileError(filename, lineno, f"{what} cell {cells[i]!r} is not finite")
            p.append(v)
        if points and tuple(p) == points[-1]:
            raise WaypointFileError(filename, lineno, f"waypoint {tuple(p)!r} repeats the previous one")
        k = 0
        if cols[2] is not None:
            try:
                k = int(cells[cols[2]])
            except ValueError:
                raise WaypointFileError(filename, lineno, f"line cell {cells[cols[2]]!r} is not an integer") \
                    from None
        points.append(tuple(p))
        lines.append(k)
    if len(points) < 2:
        raise WaypointFileError(filename, 0, f"holds {len(points)} waypoint(s); a track needs at least 2")
    return tuple(points), tuple(lines)


def is_waypoint_file(text):
    """True when the ``waypoints`` value ``text`` names a file: not empty, neither ``;`` nor ``,`` in it."""
    text = text.strip()
    return bool(text) and ";" not in text and "," not in text


def waypoint_list(text, owner="HeadingParams"):
    """The waypoints of the ``waypoints`` parameter as ((x, y), ...) in m; () for the empty string.

    Format: ``"x0, y0; x1, y1; ..."`` (north, east in m), at least two points, consecutive points
    distinct.  Raises :class:`auvcore.spec.ParameterError` naming ``waypoints`` otherwise.  A value with neither
    ``;`` nor ``,`` is the name of a waypoint CSV file (:func:`read_waypoints`, EQUATIONS 22.2; a broken file raises
    :class:`WaypointFileError` naming the file and the line).
    """
    text = text.strip()
    if not text:
        return ()
    if is_waypoint_file(text):
        return read_waypoints(text)[0]
    bound = "'x0, y0; x1, y1; ...' (north, east in m): two or more distinct consecutive points"
    points = []
    for item in text.split(";"):
        parts = item.split(",")
        if len(parts) != 2:
            raise ParameterError("waypoints", text, bound, owner)
        try:
            p = (float(parts[0]), float(parts[1]))
        except ValueError:
            raise ParameterError("waypoints", text, bound, owner) from None
        if not (math.isfinite(p[0]) and math.isfinite(p[1])) or (points and p == points[-1]):
            raise ParameterError("waypoints", text, bound, owner)
        points.append(p)
    if len(points) < 2:
        raise ParameterError("waypoints", text, bound, owner)
    return tuple(points)


@dataclass(frozen=True)
class HeadingParams:
    """ILOS guidance to a straight track (or a polyline), heading PID, rudder through its u^2 authority."""

    track_x0: float = param(0.0, "m", "North coordinate of the track's start point.", "EQUATIONS 18.1")
    track_y0: float = param(0.0, "m", "East coordinate of the track's start point.", "EQUATIONS 18.1")
    track_chi: float = param(0.0, "rad", "Azimuth of the straight track, clockwise from north (0: north-going).",
                             "EQUATIONS 18.1", min=-2.0 * math.pi, max=2.0 * math.pi)
    waypoints: str = param("", "", "Polyline track 'x0, y0; x1, y1; ...' (north, east in m), followed segment by "
                           "segment and past its last point, or the name of a waypoint CSV file (columns north, "
                           "east in m, e.g. header x_m,y_m; optional line); empty: the straight track of "
                           "track_x0, track_y0, track_chi.", "EQUATIONS 18.1, 22.2", kind="string")
    lookahead: float = param(8.0, "m", "Line-of-sight look-ahead distance Delta (about 3.5 lengths of the 2.3 m "
                             "vehicle).", "EQUATIONS 18.2, 18.6", min=0.0, min_exclusive=True)
    kappa: float = param(0.5, "m/s", "Integral gain of the ILOS law (0: proportional LOS, no integral action).",
                         "EQUATIONS 18.2, 18.6", min=0.0)
    y_int_max: float = param(0.0, "s", "Anti-windup bound on the ILOS integral; 0 (default): derived at each step "
                             "from cross_current_max, the crab angle asin(V / u) the integral must hold, "
                             "1.25 (Delta / kappa) tan(asin(V / max(|u|, u_min))), the crab capped at 60 deg "
                             "(EQUATIONS 18.5, 18.8).", "EQUATIONS 18.3, 18.5, 18.8", min=0.0)
    y_int_band: float = param(8.0, "m", "The integrators run only while the cross-track error is within this band "
                              "(acquisition from farther away without integral windup); at least the offset "
                              "Delta tan(crab) the proportional LOS law would leave.", "EQUATIONS 18.5, 18.6",
                              min=0.0, min_exclusive=True)
    Kp_psi: float = param(round(YAW_INERTIA * _OMEGA ** 2, 1), "N.m",
                          "Heading PID proportional gain (N.m per rad): J omega_n^2.", "EQUATIONS 18.4, 18.6",
                          min=0.0)
    Ki_psi: float = param(round(0.1 * _OMEGA * YAW_INERTIA * _OMEGA ** 2, 1), "N.m/s",
                          "Heading PID integral gain (N.m per rad.s): 0.1 omega_n Kp.", "EQUATIONS 18.4, 18.6",
                          min=0.0)
    Kd_psi: float = param(round(2.0 * _ZETA * _OMEGA * YAW_INERTIA, 1), "N.m.s",
                          "Heading PID derivative gain on the yaw rate r (N.m per rad/s): 2 zeta omega_n J.",
                          "EQUATIONS 18.4, 18.6", min=0.0, min_exclusive=True)
    turn_radius_min: float = param(25.0, "m", "Smallest turning radius commanded: the yaw-rate command Kp e_psi / "
                                   "Kd is held within max(|u|, u_min) / turn_radius_min (0.04 rad/s at 1 m/s).",
                                   "EQUATIONS 18.4, 18.6", min=0.0, min_exclusive=True)
    psi_int_max: float = param(0.5, "rad.s", "Anti-windup bound on the heading-error integral (Ki psi_int_max = "
                               "3.4 N.m at the defaults, 0.4 of the rudder's authority at 1 m/s).",
                               "EQUATIONS 18.4", min=0.0)
    anti_windup: bool = param(True, "", "Conditional integration: the integrators are held while the rudder is at "
                              "its limit and their growth would push the demand further out, and both while the "
                              "yaw-rate command is at its limit (false: they integrate on, "
                              "within their bounds).", "EQUATIONS 18.5", kind="boolean")
    N_uudr: float = param(scaled(REMUS100_N_UUDR, 3), "kg",
                          "Rudder yaw-moment coefficient N = N_uudr u|u| delta_r (kg/rad, NED; Prestero 2001: "
                          "-6.15 kg/rad at 30.48 kg, scaled by lambda^3).", "EQUATIONS 18.5, 19", max=0.0,
                          max_exclusive=True)
    delta_max: float = param(REMUS100_DELTA_MAX, "rad", "Rudder deflection limit (15 deg, as the 6-DOF plant's "
                             "fins).", "EQUATIONS 18.5, 19", min=0.0, min_exclusive=True, max=0.5 * math.pi)
    u_min: float = param(FIN_U_MIN, "m/s", "Low-speed floor of the rudder authority: below it the angle is that "
                         "for u_min (the command stays bounded; the rudder then gives less than demanded).",
                         "EQUATIONS 18.5, 19", min=0.0, min_exclusive=True)

    # --- issue 25 (EQUATIONS 18.8), appended ---------------------------------------------------------------
    cross_current_max: float = param(0.5, "m/s", "Greatest cross current the autopilot is told to expect: the ILOS "
                                     "integral's bound holds the crab angle asin(cross_current_max / u) (with "
                                     "y_int_max = 0).", "EQUATIONS 18.8", min=0.0, max=10.0)
    pitch_fade_start: float = param(math.radians(30.0), "rad", "Pitch |theta| beyond which the heading term fades "
                                    "(the yaw angle grows ill-conditioned as 1 / cos theta).", "EQUATIONS 18.8",
                                    min=0.0, max=0.5 * math.pi)
    pitch_fade_end: float = param(math.radians(50.0), "rad", "Pitch |theta| from which the heading term is gone: the "
                                  "rudder only damps the yaw rate (never drives a turn).", "EQUATIONS 18.8",
                                  min=0.0, max=0.5 * math.pi)
    roll_fade_start: float = param(math.radians(45.0), "rad", "Roll |phi| beyond which the heading term fades (the "
                                   "rudder's moment turns the heading by cos phi / cos theta).", "EQUATIONS 18.8",
                                   min=0.0, max=math.pi)
    roll_fade_end: float = param(math.radians(75.0), "rad", "Roll |phi| from which the heading term is gone.",
                                 "EQUATIONS 18.8", min=0.0, max=math.pi)

    def check_relations(self, owner=None):
        waypoint_list(self.waypoints, owner or type(self).__name__)
        owner = owner or type(self).__name__
        if not self.pitch_fade_end > self.pitch_fade_start:
            raise ParameterError("pitch_fade_end", self.pitch_fade_end,
                                 f"> pitch_fade_start = {self.pitch_fade_start!r}", owner)
        if not self.roll_fade_end > self.roll_fade_start:
            raise ParameterError("roll_fade_end", self.roll_fade_end, f"> roll_fade_start = {self.roll_fade_start!r}",
                                 owner)
