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
           "ARC_STEP_DEG", "LENGTH_MIN", "DIVE_ANGLE_DEG", "plan_scenario", "add_cli"]

#: Smallest ratio of the survey's turn radius S/2 to the autopilot's turn_radius_min (EQUATIONS 22.1): the rate
#: limit r_max = u / R_min is what the vehicle can turn in the water; in a current V_c the ground track of a
#: circle of radius R needs up to (u + V_c) / R, and the guidance needs authority left to correct its errors.
#: Measured on the 6-DOF plant (auv160, 0.2 m/s cross current, tests/harness/test_survey.py, EQUATIONS 22.1).
TURN_MARGIN = 1.5
#: Largest arc of one straight segment of a turn (deg).
ARC_STEP_DEG = 10.0
#: Shortest survey line (m): after a turn the cross-track error takes 21-33 m of track to settle within 0.1 m
#: (EQUATIONS 22.1, the 6-DOF plant at the 1.5 margin), so a line much shorter than that is all transient; 10 m
#: refuses typing slips (``--length 0.001``) and keeps every test geometry.
LENGTH_MIN = 10.0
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
    if length < LENGTH_MIN:
        raise SurveyError(f"survey length = {length!r} m is below the shortest line, {LENGTH_MIN:g} m (a survey "
                          "line is straight track the vehicle holds after its turn, EQUATIONS 22.1)")
    if (lines is None) == (width is None):
        raise SurveyError(f"give the number of lines or the width, not {'both' if lines is not None else 'neither'}")
    if width is not None:
        if not (math.isfinite(width) and width >= 0):
            raise SurveyError(f"survey width = {width!r} m must be finite and >= 0")
        if width < spacing:
            raise SurveyError(f"survey width = {width!r} m is below one line spacing ({spacing!r} m): it covers no "
                              "second line; give a width of at least the spacing, or --lines 1 for one line")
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


#: Default dive angle of a start from the surface (deg): the descent to the target altitude at this flight-path
#: angle needs a run-in of (start altitude - target altitude) / tan(angle) (:func:`plan_scenario`).
DIVE_ANGLE_DEG = 20.0
#: The scenario ``auvbf survey --grid`` starts from: the vehicle, sensors, autopilot and bottom follower of it.
TEMPLATE = "survey-measured"
#: t_end = the track's length / u_d x this, + :data:`T_END_PAD_S`: the propeller's spin-up from rest (u falls to about
#: 1 m/s in the first 1.5 s) and the turns' slower ground speed; survey-measured's 2686 m at 1.5 m/s give 1910 s
#: (its hand-set t_end: 1900 s).
T_END_FACTOR = 1.05
T_END_PAD_S = 30.0
STARTS = ("altitude", "surface")


def _template_text():
    """The text of the shipped scenario :data:`TEMPLATE`, read from the installed package."""
    from importlib.resources import files
    return (files("harness") / "scenarios" / f"{TEMPLATE}.toml").read_text(encoding="utf-8")


def _set_key(text, table, key, value, comment=None):
    """``text`` (TOML) with ``key = value`` in ``[table]`` replaced (the line's comment kept, or ``comment``)."""
    import re
    out, section, done = [], None, False
    for line in text.splitlines():
        m = re.match(r"\s*\[([^\]]+)\]\s*$", line)
        if m:
            section = m.group(1).strip()
        elif section == table and not done and re.match(rf"{re.escape(key)}\s*=", line):
            old = line.split("#", 1)[1].strip() if "#" in line.split("=", 1)[1] else ""
            c = comment if comment is not None else old
            line = f"{key} = {value}"
            line = f"{line:29s} # {c}" if c else line
            done = True
        out.append(line)
    if not done:
        raise SurveyError(f"{TEMPLATE}.toml has no key {key!r} in [{table}]")
    return "\n".join(out) + "\n"


def _set_changes(text, changes):
    """``text`` (TOML) with its ``[scenario] changes = [...]`` array replaced by ``changes``."""
    import re
    m = re.search(r"^changes = \[.*?^\][ \t]*$", text, flags=re.S | re.M)
    if m is None:
        raise SurveyError(f"{TEMPLATE}.toml has no changes = [...] array")
    new = "changes = [\n" + "".join(f"  {_toml_str(c)},\n" for c in changes) + "]"
    return text[:m.start()] + new + text[m.end():]


def _toml_str(v):
    return '"' + str(v).replace("\\", "\\\\").replace('"', '\\"') + '"'


def _check_inside(survey, grid, grid_name):
    """Refuse a survey with a waypoint outside the grid's node rectangle, naming the line and the extent."""
    ext = (f"the grid {grid_name} spans north {grid.north[0]:.2f}..{grid.north[-1]:.2f} m, "
           f"east {grid.east[0]:.2f}..{grid.east[-1]:.2f} m")
    ends = {}
    for ln in survey.survey_lines():
        ends[ln.first], ends[ln.last] = (ln.number, "start"), (ln.number, "end")
    last_line = 0
    for i, (n, e) in enumerate(survey.points):
        if i in ends:
            last_line = ends[i][0]
        if grid.contains(n, e):
            continue
        if i in ends:
            what = f"survey line {ends[i][0]}'s {ends[i][1]}"
        elif last_line == 0:
            what = "the run-in start"
        else:
            what = f"the turn after line {last_line}"
        raise SurveyError(f"{what} at north {n:.2f}, east {e:.2f} m is outside the grid: {ext}; move --origin or "
                          "shorten --length/--width")


def _check_position_limits(survey, grid_name):
    """Refuse waypoints beyond the position inputs' range of the FMUs that read them (the heading autopilot's x, y:
    fmu_heading.ports), e.g. a grid kept in UTM coordinates (``auvbf grid --keep-origin``)."""
    from fmu_heading.ports import PORTS
    lim = min(p.limit for p in PORTS if p.name in ("x", "y") and p.causality == "input" and p.limit)
    worst = max(max(abs(n), abs(e)) for n, e in survey.points)
    if worst > lim:
        raise SurveyError(f"the survey's waypoints reach {worst:.2f} m from (0, 0) (grid {grid_name}), beyond the "
                          f"|x|, |y| <= {lim:g} m the heading autopilot's position inputs take: a grid in UTM "
                          "coordinates (auvbf grid --keep-origin) is for a GIS; convert it without --keep-origin "
                          "(its south-west node at (0, 0)) and plan the survey in those metres")


def plan_scenario(survey, grid, out, start="altitude", altitude=None, dive_angle_deg=DIVE_ANGLE_DEG, name=None):
    """Write a scenario that flies ``survey`` over the seabed grid ``grid``; return (scenario path, waypoint path, info).

    The scenario is :data:`TEMPLATE` (survey-measured: REMUS 100 on its fins, its sensors, heading autopilot and
    bottom follower, read from the package) with: the plant's ``bottom`` the grid; the heading autopilot's
    ``waypoints`` the survey, written beside ``out`` as ``<stem>-waypoints.csv``; the start (x0, y0, psi0) at the
    first waypoint (the run-in's start), heading along the run-in; the start depth z0 ``altitude`` (default the
    controller's altitude_d) above the grid there (``start = "altitude"``), or 0 (``start = "surface"``: the run-in
    must then be at least (depth - altitude) / tan(``dive_angle_deg``) long, the descent at that angle);
    t_end the track's length / u_d x :data:`T_END_FACTOR` + :data:`T_END_PAD_S`, rounded up to 10 s.  Every waypoint
    (run-in, lines, turns) must lie inside the grid and within the FMUs' position range.  Paths in the scenario are
    relative to its folder when they lie inside it, else absolute.  The file is
    checked by :func:`harness.scenario.load_scenario` before it is renamed onto ``out`` (nothing is left on error).

    Raises :class:`SurveyError` (geometry, start) or the grid's GridError (a file that cannot be read).
    """
    import os
    import tomllib
    from auvcore.grid import read_grid
    from harness.outputs.results import atomic_write_bytes
    if start not in STARTS:
        raise SurveyError(f"start = {start!r} is not one of {STARTS}")
    if not (math.isfinite(dive_angle_deg) and 0.0 < dive_angle_deg < 90.0):
        raise SurveyError(f"dive angle = {dive_angle_deg!r} deg must be in (0, 90)")
    out = pathlib.Path(out)
    if out.suffix.lower() != ".toml":
        raise SurveyError(f"--out {str(out)!r}: with --grid the output is the scenario, a .toml file")
    if not out.parent.is_dir():
        raise SurveyError(f"--out {str(out)!r}: folder {str(out.parent)!r} does not exist")
    gpath = pathlib.Path(grid).resolve()
    text = _template_text()
    tmpl = tomllib.loads(text)
    altitude_d = float(tmpl["controller"]["altitude_d"]) if altitude is None else float(altitude)
    if not (math.isfinite(altitude_d) and altitude_d > 0):
        raise SurveyError(f"altitude = {altitude!r} m must be finite and > 0")
    g = read_grid(str(gpath), tmpl["plant"].get("bottom_positive", "auto"))
    _check_inside(survey, g, str(grid))
    _check_position_limits(survey, str(grid))
    n0, e0, psi0 = survey.start
    depth = g.z(n0, e0)
    if start == "altitude":
        z0 = depth - altitude_d
        if z0 < 0.0:
            raise SurveyError(f"the grid's depth at the start (north {n0:g}, east {e0:g} m) is {depth:.3f} m, less than "
                              f"the altitude {altitude_d:g} m: the start would be above the surface; use --start surface "
                              "or a lower --altitude")
    else:
        z0 = 0.0
        need = (depth - altitude_d) / math.tan(math.radians(dive_angle_deg))
        first = survey.survey_lines()[0].start
        run_in = math.hypot(first[0] - n0, first[1] - e0)
        if run_in < need:
            d = ((first[0] - n0) / run_in, (first[1] - e0) / run_in) if run_in > 0 else (math.cos(psi0),
                                                                                      math.sin(psi0))
            r = need                      # the run-in that needs no longer one from its own start (fixed point)
            for _ in range(50):
                r_new = (g.z(first[0] - r * d[0], first[1] - r * d[1]) - altitude_d) / math.tan(
                    math.radians(dive_angle_deg))
                if r_new <= r + 1e-6:
                    break
                r = r_new
            raise SurveyError(f"a start from the surface descends {depth - altitude_d:.3f} m (the grid's depth "
                              f"{depth:.3f} m at the start less the altitude {altitude_d:g} m): at a dive angle of "
                              f"{dive_angle_deg:g} deg that needs a run-in of at least {need:.1f} m, not {run_in:g} m; "
                              f"give --run-in {math.ceil(r)} or a steeper --dive-angle")
    u_d = float(tmpl["controller"]["u_d"])
    track = sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(survey.points, survey.points[1:]))
    t_end = math.ceil((track / u_d * T_END_FACTOR + T_END_PAD_S) / 10.0) * 10.0
    # past the last waypoint the autopilot holds the last line's course: where the run ends, at u_d
    (pa, pb), past = survey.points[-2:], t_end * u_d - track
    seg = math.hypot(pb[0] - pa[0], pb[1] - pa[1])
    end = (pb[0] + past * (pb[0] - pa[0]) / seg, pb[1] + past * (pb[1] - pa[1]) / seg)
    ends_outside = not g.contains(*end)
    stem = name or out.stem
    wp = out.with_name(f"{out.stem}-waypoints.csv")
    def rel(p):                     # relative to the scenario's folder when inside it, else absolute
        r = os.path.relpath(p, out.parent.resolve())
        return str(p) if r.startswith("..") else r
    lines = survey.survey_lines()
    desc = (f"{len(lines)} survey line(s) of {lines[0].length:g} m over {gpath.name}, planned by auvbf survey --grid: "
            f"{TEMPLATE}'s REMUS 100, sensors, heading autopilot and bottom follower; start "
            + (f"{altitude_d:g} m above the grid" if start == "altitude" else "at the surface") + ".")
    text = _set_key(text, "scenario", "name", _toml_str(stem), "")
    text = _set_key(text, "scenario", "description", _toml_str(desc), "")
    text = _set_changes(text, [f"{TEMPLATE}'s vehicle, sensors, heading autopilot and bottom follower "
                               f"(harness/scenarios/{TEMPLATE}.toml) over the seabed grid {gpath.name} (EQUATIONS 21), on "
                               f"{survey.source} (EQUATIONS 22), planned by auvbf survey --grid."]
                       + list(tmpl["scenario"].get("changes", []))[1:])
    text = _set_key(text, "scenario", "t_end", f"{t_end:.1f}",
                    f"s: the track's {track:.1f} m at u_d = {u_d:g} m/s x {T_END_FACTOR:g} + {T_END_PAD_S:g} s")
    text = _set_key(text, "plant", "bottom", _toml_str(rel(gpath)), "the seabed grid (a relative path: from this file's folder)")
    text = _set_key(text, "plant", "x0", f"{n0!r}", "m: the run-in's start (north), the first waypoint")
    text = _set_key(text, "plant", "y0", f"{e0!r}", "m: east")
    text = _set_key(text, "plant", "z0", f"{round(z0, 3)!r}",
                    f"m: {altitude_d:g} m above the grid's {depth:.3f} m at the start" if start == "altitude" else
                    f"m: at the surface (the grid's depth at the start: {depth:.3f} m)")
    text = _set_key(text, "plant", "psi0", f"{round(psi0, 9)!r}", "rad: along the run-in")
    text = _set_key(text, "heading", "waypoints", _toml_str(rel(wp.resolve())), survey.source)
    if altitude is not None:
        text = _set_key(text, "controller", "altitude_d", f"{altitude_d!r}")
    body = text[text.index("[scenario]"):]
    head = [f"# Planned by 'auvbf survey --grid' from the shipped scenario {TEMPLATE} (harness/scenarios/{TEMPLATE}.toml:",
            "# every value below that this header does not name is that file's, with its reasons).",
            f"# Survey: {survey.source}.",
            f"# Grid: {gpath} (north {g.north[0]:.2f}..{g.north[-1]:.2f} m, east {g.east[0]:.2f}..{g.east[-1]:.2f} m).",
            f"# Start: north {n0:.2f}, east {e0:.2f} m, heading {math.degrees(psi0) % 360.0:g} deg, z0 = {z0:.3f} m."]
    if start == "surface":
        need = (depth - altitude_d) / math.tan(math.radians(dive_angle_deg))
        head += [f"# A START FROM THE SURFACE: the descent of {depth - altitude_d:.3f} m to {altitude_d:g} m above the grid "
                 f"at {dive_angle_deg:g} deg needs {need:.1f} m",
                 "# of run-in (checked).  The bottom follower flies this only with mission phases (a descent phase "
                 "before the",
                 "# survey); without them it is NOT known to fly: it has not been run here.  Start at altitude "
                 "(--start altitude) to fly it today."]
    text = "\n".join(head) + "\n" + body
    had_wp = wp.exists()
    write_waypoints(survey, wp)
    tmp = out.with_name(f".{out.name}.check.toml")
    try:
        tmp.write_text(text, encoding="utf-8")
        from harness.scenario import load_scenario
        load_scenario(str(tmp))                   # the scenario reader accepts it before it gets its name
        atomic_write_bytes(out, text.encode("utf-8"))
    except BaseException:
        if not had_wp:
            wp.unlink(missing_ok=True)
        raise
    finally:
        tmp.unlink(missing_ok=True)
    return out, wp, {"z0": z0, "depth": depth, "t_end": t_end, "track_m": track, "start": (n0, e0, psi0),
                     "end": end, "ends_outside": ends_outside, "past_m": past}


def _pair(text, what):
    try:
        a, b = (float(v) for v in text.split(","))
    except ValueError:
        raise SurveyError(f"--{what} {text!r}: expected two numbers N,E (m)") from None
    return a, b


def add_cli(subparsers):
    import argparse
    p = subparsers.add_parser(
        "survey", help="lawnmower survey lines as heading-autopilot waypoints; with --grid a ready scenario",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Lawnmower survey lines (docs/EQUATIONS.md 22) as a waypoint CSV for the heading autopilot, or, "
                    f"with --grid, a scenario to run: {TEMPLATE}'s vehicle and controllers over your grid, the start "
                    "at the run-in, z0 from the grid, t_end from the track and the speed.",
        epilog="examples:\n"
               "  auvbf survey --origin 90,100 --length 600 --lines 4 --spacing 50 --out lines.csv\n"
               "  auvbf survey --grid harness/grids/jacksboro.asc --origin 90,100 --length 600 --lines 4 "
               "--spacing 50 --out my-survey.toml\n"
               "  auvbf simulate my-survey.toml")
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
    p.add_argument("--out", default=None, help="waypoint CSV to write (north_m,east_m,line); with --grid the "
                   "scenario .toml (its waypoints beside it, NAME-waypoints.csv)")
    p.add_argument("--inline", action="store_true", help="print the inline waypoints string")
    p.add_argument("--grid", default=None, metavar="GRID.asc",
                   help=f"seabed grid (.asc or .xyz): write a scenario (--out NAME.toml) from {TEMPLATE}'s, every "
                        "waypoint checked to lie inside the grid")
    p.add_argument("--start", choices=STARTS, default="altitude",
                   help="with --grid: start at the controller's altitude above the grid (default), or at the "
                        "surface (needs a run-in long enough to descend at --dive-angle; flies only with mission "
                        "phases)")
    p.add_argument("--altitude", type=float, default=None,
                   help=f"with --grid: altitude above the seabed (m; default {TEMPLATE}'s altitude_d, 8 m)")
    p.add_argument("--dive-angle", type=float, default=DIVE_ANGLE_DEG,
                   help=f"with --start surface: the descent's angle (deg, default {DIVE_ANGLE_DEG:g})")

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
        if args.grid is not None and not (args.out or "").lower().endswith(".toml"):
            print("auvbf survey: error: --grid writes a scenario: give --out NAME.toml", file=sys.stderr)
            return 2
        if args.turn_radius_min is not None:
            rmin = args.turn_radius_min
        elif args.scenario is not None or args.grid is not None:
            from harness.scenario import load_scenario
            rmin = load_scenario(args.scenario or TEMPLATE).params("heading").turn_radius_min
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
        if args.grid is not None:
            return _plan(s, args)
        return _report(s, args)
    p.set_defaults(func=run)


def _plan(s, args):
    """``auvbf survey --grid``: write the scenario and its waypoints, say where the run starts and how long."""
    import sys
    try:
        toml, wp, info = plan_scenario(s, args.grid, args.out, start=args.start, altitude=args.altitude,
                                       dive_angle_deg=args.dive_angle)
    except SurveyError as exc:
        print(f"auvbf survey: error: {exc}", file=sys.stderr)
        return 2
    n0, e0, psi0 = info["start"]
    print(f"wrote {toml} and {wp}: {len(s.survey_lines())} survey lines, {info['track_m']:.1f} m of track, "
          f"t_end {info['t_end']:g} s; start at x0 = {n0:.2f}, y0 = {e0:.2f} m, z0 = {info['z0']:.3f} m "
          f"(the grid's depth there {info['depth']:.3f} m), psi0 = {psi0:.6g} rad")
    if info["ends_outside"]:
        print(f"auvbf survey: note: after the last line the vehicle flies on about {info['past_m']:.0f} m (t_end's "
              f"margin) to north {info['end'][0]:.2f}, east {info['end'][1]:.2f} m, off the grid, where the bottom "
              "is the grid's edge continued (EQUATIONS 21.5); the per-line figures (survey_* in summary.json) count "
              "the lines only",
              file=sys.stderr)
    if args.start == "surface":
        print("auvbf survey: note: a start from the surface flies only with the bottom follower's mission phases "
              "(descent before the survey); the scenario says so", file=sys.stderr)
    print(f"run it: auvbf simulate {toml}")
    return 0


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
