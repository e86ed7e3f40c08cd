"""Survey lines: lawnmower waypoints for the heading autopilot (docs/EQUATIONS.md section 22, issue 21).

    auvbf survey --origin N,E --length L (--lines K | --width W) --spacing S [--heading DEG] [--turn right|left]
                 [--run-in R] [--turn-radius-min R_MIN | --scenario SCENARIO] [--out waypoints.csv] [--inline]

A survey is K straight lines of length L, ``spacing`` S apart, flown alternately along ``heading`` and back
(EQUATIONS 22.1), joined by semicircular turns of radius S/2 made of short straight segments (at most
``arc_step_deg`` = 10 deg of arc each), with a run-in line before the first line so that the vehicle is on the
line when it starts.  The waypoints go to the heading autopilot's ``waypoints`` parameter, as a CSV file
(columns ``north_m, east_m, line``: ``line`` is the survey line whose start or end the waypoint is, 0 for the
run-in start and the turns; EQUATIONS 22.2) or as the inline string.  A turn the vehicle cannot fly is refused:
S/2 must be at least ``TURN_MARGIN`` times the autopilot's smallest turning radius ``turn_radius_min``
(EQUATIONS 22.1 gives the measurement behind the margin).

:class:`Survey` holds the waypoints and their line labels; :func:`lawnmower` makes one, :func:`read_survey`
reads one from a waypoint CSV (a user's file with a ``line`` column, or one this module wrote), and
:meth:`Survey.survey_lines` gives the straight survey lines (start, end, heading) the per-line metrics
(:mod:`harness.outputs.survey_metrics`) and the figures use.
"""
import dataclasses
import math
import pathlib

from fmu_heading.params import is_waypoint_file, read_waypoints

__all__ = ["Survey", "SurveyLine", "SurveyError", "lawnmower", "read_survey", "write_waypoints", "TURN_MARGIN",
           "ARC_STEP_DEG", "add_cli"]

#: Smallest ratio of the survey's turn radius S/2 to the autopilot's turn_radius_min (EQUATIONS 22.1): the rate
#: limit r_max = u / R_min is what the vehicle can turn in the water; in a current V_c the ground track of a
#: circle of radius R needs up to (u + V_c) / R, and the guidance needs authority left to correct its errors.
#: Measured on the 6-DOF plant (auv160, 0.2 m/s cross current, tests/harness/test_survey.py, EQUATIONS 22.1).
TURN_MARGIN = 1.5
#: Largest arc of one straight segment of a turn (deg).
ARC_STEP_DEG = 10.0
TURNS = ("right", "left")


class SurveyError(ValueError):
    """Survey geometry that cannot be flown or built; the message names the values."""


@dataclasses.dataclass(frozen=True)
class SurveyLine:
    """One straight survey line: its number (1, 2, ...), its waypoint indices, its ends (north, east in m) and
    its azimuth chi (rad, clockwise from north)."""

    number: int
    first: int
    last: int
    start: tuple
    end: tuple

    @property
    def chi(self):
        return math.atan2(self.end[1] - self.start[1], self.end[0] - self.start[0])

    @property
    def length(self):
        return math.hypot(self.end[0] - self.start[0], self.end[1] - self.start[1])


@dataclasses.dataclass(frozen=True)
class Survey:
    """Waypoints ((north, east), ...) in m and their line labels (the survey line each starts or ends, 0 else)."""

    points: tuple
    lines: tuple
    #: Where the survey came from (a file name) or how it was made, for messages.
    source: str = ""

    def __post_init__(self):
        if len(self.points) != len(self.lines):
            raise SurveyError(f"{len(self.points)} waypoints but {len(self.lines)} line labels")

    def survey_lines(self):
        """The straight survey lines, in the order flown: for each label k > 0 the segment between the first
        and last waypoints labelled k, which must be consecutive (EQUATIONS 22.2)."""
        idx = {}
        for i, k in enumerate(self.lines):
            if k > 0:
                idx.setdefault(k, []).append(i)
        out = []
        for k, ii in idx.items():
            if len(ii) != 2 or ii[1] != ii[0] + 1:
                raise SurveyError(f"{self.source or 'survey'}: line {k} is labelled on waypoints {ii} (0-based); "
                                  "a survey line is two consecutive waypoints, its start and its end")
            out.append(SurveyLine(k, ii[0], ii[1], tuple(self.points[ii[0]]), tuple(self.points[ii[1]])))
        return sorted(out, key=lambda ln: ln.first)

    def inline(self, digits=3):
        """The heading autopilot's inline ``waypoints`` string "x0, y0; x1, y1; ..." (north, east in m)."""
        return "; ".join(f"{_num(n, digits)}, {_num(e, digits)}" for n, e in self.points)

    @property
    def start(self):
        """(north, east, heading in rad) where the vehicle should start: the first waypoint, along the run-in."""
        (n0, e0), (n1, e1) = self.points[0], self.points[1]
        return n0, e0, math.atan2(e1 - e0, n1 - n0)


def _num(v, digits):
    r = round(v, digits)
    return repr(0.0 if r == 0 else r)


def lawnmower(length, spacing, lines=None, width=None, origin=(0.0, 0.0), heading_deg=0.0, turn="right",
              run_in=50.0, turn_radius_min=None, margin=TURN_MARGIN, arc_step_deg=ARC_STEP_DEG):
    """Lawnmower survey lines over an area (EQUATIONS 22.1).

    Parameters
    ----------
    length : float
        Length of each survey line (m, > 0).
    spacing : float
        Distance between neighbouring lines (m, > 0); the turns are semicircles of radius spacing / 2.
    lines : int, optional
        Number of lines (>= 1); or ``width`` (m): the across-track width covered, lines = floor(width / spacing) + 1.
    origin : (float, float)
        Start of the first line (north, east in m).
    heading_deg : float
        Azimuth of the first line (deg, clockwise from north); the lines alternate along it and back.
    turn : str
        ``"right"`` or ``"left"``: the side of the first turn (the side the lines step to).
    run_in : float
        Length of the straight line flown before the first line, along it (m, >= 0); the vehicle starts at its
        beginning (:attr:`Survey.start`).
    turn_radius_min : float, optional
        The heading autopilot's smallest turning radius (m); spacing / 2 < margin * turn_radius_min is refused.
    margin : float
        :data:`TURN_MARGIN` by default.
    arc_step_deg : float
        Largest arc of one segment of a turn (deg, in (0, 90]).

    Returns
    -------
    Survey

    Raises
    ------
    SurveyError
        For values that are not finite or out of range, and for an unflyable turn, naming the values.
    """
    for name, v in (("length", length), ("spacing", spacing)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise SurveyError(f"survey {name} = {v!r} m must be finite and > 0")
    if (lines is None) == (width is None):
        raise SurveyError(f"give the number of lines or the width, not {'both' if lines is not None else 'neither'}")
    if width is not None:
        if not (math.isfinite(width) and width >= 0):
            raise SurveyError(f"survey width = {width!r} m must be finite and >= 0")
        lines = int(math.floor(width / spacing + 1e-9)) + 1
    if int(lines) != lines or lines < 1:
        raise SurveyError(f"survey lines = {lines!r} must be an integer >= 1")
    lines = int(lines)
    if turn not in TURNS:
        raise SurveyError(f"survey turn = {turn!r} must be one of {TURNS}")
    if not (math.isfinite(run_in) and run_in >= 0):
        raise SurveyError(f"survey run_in = {run_in!r} m must be finite and >= 0")
    if not (0.0 < arc_step_deg <= 90.0):
        raise SurveyError(f"survey arc_step_deg = {arc_step_deg!r} must be in (0, 90]")
    if not all(math.isfinite(float(v)) for v in (*origin, heading_deg)):
        raise SurveyError(f"survey origin = {origin!r} and heading = {heading_deg!r} deg must be finite")
    radius = 0.5 * spacing
    if turn_radius_min is not None and lines > 1 and radius < margin * turn_radius_min:
        raise SurveyError(f"survey spacing = {spacing!r} m turns on a radius of spacing/2 = {radius:g} m, below "
                          f"{margin:g} x turn_radius_min = {margin:g} x {turn_radius_min:g} m = "
                          f"{margin * turn_radius_min:g} m that the vehicle can fly (EQUATIONS 22.1): use a "
                          f"spacing of at least {2.0 * margin * turn_radius_min:g} m")
    chi = math.radians(heading_deg)
    d = (math.cos(chi), math.sin(chi))                    # along the first line (north, east)
    side = 1.0 if turn == "right" else -1.0
    n = (-math.sin(chi) * side, math.cos(chi) * side)     # towards the next line
    n_arc = int(math.ceil(180.0 / arc_step_deg - 1e-9))
    o = (float(origin[0]), float(origin[1]))
    pts, lab = [], []
    if run_in > 0:
        pts.append((o[0] - run_in * d[0], o[1] - run_in * d[1]))
        lab.append(0)
    for k in range(lines):
        sgn = 1.0 if k % 2 == 0 else -1.0                 # along d, then back
        a = (o[0] + k * spacing * n[0] + (0.0 if k % 2 == 0 else length * d[0]),
             o[1] + k * spacing * n[1] + (0.0 if k % 2 == 0 else length * d[1]))
        b = (a[0] + sgn * length * d[0], a[1] + sgn * length * d[1])
        pts += [a, b]
        lab += [k + 1, k + 1]
        if k == lines - 1:
            break
        # semicircle from b to the next line's start b + spacing n, bulging forward (along sgn d)
        c = (b[0] + radius * n[0], b[1] + radius * n[1])
        for j in range(1, n_arc):
            phi = math.pi * j / n_arc
            pts.append((c[0] - radius * math.cos(phi) * n[0] + radius * math.sin(phi) * sgn * d[0],
                        c[1] - radius * math.cos(phi) * n[1] + radius * math.sin(phi) * sgn * d[1]))
            lab.append(0)
    src = (f"lawnmower(length={length:g}, spacing={spacing:g}, lines={lines}, origin={o}, "
           f"heading_deg={heading_deg:g}, turn={turn!r}, run_in={run_in:g})")
    return Survey(tuple(pts), tuple(lab), src)


def write_waypoints(survey, filename, digits=4):
    """Write ``survey`` as a waypoint CSV (``north_m,east_m,line``) through a temporary file; return the path.

    A plain CSV, the header first and no comment lines (every tool reads it without options): ``line`` is the
    survey line a waypoint starts or ends, 0 for the run-in and the turns (EQUATIONS 22.2).
    """
    path = pathlib.Path(filename)
    rows = ["north_m,east_m,line"]
    rows += [f"{_num(nn, digits)},{_num(ee, digits)},{k}" for (nn, ee), k in zip(survey.points, survey.lines)]
    from harness.outputs.results import atomic_write_bytes
    return atomic_write_bytes(path, ("\n".join(rows) + "\n").encode("utf-8"))


def read_survey(filename):
    """A :class:`Survey` from a waypoint CSV (:func:`fmu_heading.params.read_waypoints`: the same reader as the
    heading autopilot's); raises its WaypointFileError (a ProfileError naming the file and line)."""
    points, lines = read_waypoints(str(filename))
    return Survey(points, lines, str(filename))


def scenario_survey(scenario):
    """The survey of a scenario, or None: its heading autopilot's ``waypoints`` when they are a file with at
    least one survey line (a ``line`` column with a label > 0)."""
    try:
        hp = scenario.params("heading")
    except (ValueError, AttributeError):
        return None
    wp = getattr(hp, "waypoints", "").strip()
    if not is_waypoint_file(wp):
        return None
    s = read_survey(wp)
    return s if any(k > 0 for k in s.lines) else None


def _pair(text, what):
    try:
        a, b = (float(v) for v in text.split(","))
    except ValueError:
        raise SurveyError(f"--{what} {text!r}: expected two numbers N,E (m)") from None
    return a, b


def add_cli(subparsers):
    p = subparsers.add_parser("survey", help="lawnmower survey lines as heading-autopilot waypoints")
    p.add_argument("--origin", default="0,0", help="start of the first line, N,E in m (default 0,0)")
    p.add_argument("--from", dest="from_file", default=None, metavar="FILE.csv",
                   help="read the survey from a user's waypoint CSV (north, east in m; a line column labels the "
                        "survey lines) instead of making a lawnmower: checked, listed, written with --out")
    p.add_argument("--length", type=float, help="length of each line (m)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--lines", type=int, help="number of lines")
    g.add_argument("--width", type=float, help="across-track width covered (m): lines = floor(width/spacing) + 1")
    p.add_argument("--spacing", type=float, help="distance between lines (m); turns of radius spacing/2")
    p.add_argument("--heading", type=float, default=0.0, help="azimuth of the first line (deg, clockwise from "
                   "north; default 0)")
    p.add_argument("--turn", choices=TURNS, default="right", help="side of the first turn (default right)")
    p.add_argument("--run-in", type=float, default=50.0, help="straight run-in before the first line (m, "
                   "default 50)")
    r = p.add_mutually_exclusive_group()
    r.add_argument("--turn-radius-min", type=float, default=None,
                   help="the autopilot's smallest turning radius (m; default: the scenario's, else the heading "
                        "autopilot's default 25 m)")
    r.add_argument("--scenario", default=None, help="take turn_radius_min from this scenario's [heading] table")
    p.add_argument("--out", default=None, help="waypoint CSV to write (north_m,east_m,line)")
    p.add_argument("--inline", action="store_true", help="print the inline waypoints string")

    def run(args):
        import sys
        if args.from_file is not None:
            s = read_survey(args.from_file)
            return _report(s, args)
        missing = [o for o, v in (("--length", args.length), ("--spacing", args.spacing)) if v is None]
        if args.lines is None and args.width is None:
            missing.append("--lines or --width")
        if missing:
            print(f"auvbf survey: error: give {', '.join(missing)} (or --from FILE.csv)", file=sys.stderr)
            return 2
        if args.turn_radius_min is not None:
            rmin = args.turn_radius_min
        elif args.scenario is not None:
            from harness.scenario import load_scenario
            rmin = load_scenario(args.scenario).params("heading").turn_radius_min
        else:
            from fmu_heading.params import HeadingParams
            rmin = HeadingParams().turn_radius_min
        try:
            s = lawnmower(args.length, args.spacing, lines=args.lines, width=args.width,
                          origin=_pair(args.origin, "origin"), heading_deg=args.heading, turn=args.turn,
                          run_in=args.run_in, turn_radius_min=rmin)
        except SurveyError as exc:
            print(f"auvbf survey: error: {exc}", file=sys.stderr)
            return 2
        return _report(s, args)
    p.set_defaults(func=run)


def _report(s, args):
    """Write/print the survey ``s`` for ``auvbf survey``: the file, the start, the lines' waypoint indices."""
    import sys
    try:
        lines = s.survey_lines()
    except SurveyError as exc:
        print(f"auvbf survey: error: {exc}", file=sys.stderr)
        return 2
    n0, e0, psi0 = s.start
    if args.out:
        write_waypoints(s, args.out)
    print(f"{args.out + ': ' if args.out else ''}{len(s.points)} waypoints, {len(lines)} survey lines; start the "
          f"vehicle at x0 = {n0:g}, y0 = {e0:g} m, psi0 = {psi0:.6g} rad", file=sys.stderr if not args.out else
          sys.stdout)
    for ln in lines:
        print(f"  line {ln.number}: waypoints {ln.first}-{ln.last} (0-based), {ln.length:g} m at "
              f"{math.degrees(ln.chi) % 360.0:g} deg", file=sys.stderr if not args.out else sys.stdout)
    if args.inline or not args.out:
        print(s.inline())
    return 0
