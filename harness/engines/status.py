"""The status of a run that tells the truth, and the events of a run (docs/EQUATIONS.md 24.5, 24.6).

A run's status says whether the mission did what it was asked, not only whether the run reached t_end:

* ``ok``: reached t_end, no collision, no abort, converged where convergence is the mission (a fixed path:
  the 0.1 m tube of EQUATIONS 10 to the end, ``settle_time_s``), and on a survey a coverage of at least
  :data:`COVERAGE_MIN`;
* ``failed``: the run did not complete (an FMU refusal or fault, divergence, Ctrl-C, a refused start);
* ``collision``: the true altitude reached 0 (the plant's ``altitude_true``); the FMU engine stops the run at the
  first step at or below it (:func:`collision_guard`), the other engines are judged on their rows;
* ``aborted``: the safety envelope aborted the mission (its ``abort`` output, EQUATIONS 24);
* ``incomplete``: the run completed but not the mission (survey coverage below the threshold, or not converged
  where convergence is the mission).

:func:`events` lists what happened with its time and place (x, y, z): the collision, each trip of the envelope
(with the action it took), the abort, the vehicle leaving the grid (the plant's ``off_grid`` output) and the
water (``out_of_water``), each entry and exit.  :func:`check_survey_on_grid` refuses, before anything runs, a
survey whose lines leave the plant's bottom grid.
"""
import math

import numpy as np

__all__ = ["STATUSES", "COVERAGE_MIN", "Stop", "collision_guard", "first_contact", "events", "mission_status",
           "check_survey_on_grid", "column"]

#: Every status a run can end with (summary.json ``status``; ``RunResult.status`` holds the first three).
STATUSES = ("ok", "failed", "collision", "aborted", "incomplete")
#: Least survey coverage (the fraction of each line's 1 m bins flown within 1 m of the line, EQUATIONS 22.4) of a
#: survey that did what it was asked (EQUATIONS 24.5).
COVERAGE_MIN = 0.9


class Stop(str):
    """A step hook's reason to stop the run that also names the status it ends with (``Stop("...", "collision")``).

    A plain ``str`` from a hook ends the run "failed" (harness.engines.cosim.co_simulate); a Stop ends it with its
    ``status``.
    """

    def __new__(cls, reason, status="failed"):
        s = super().__new__(cls, reason)
        s.status = status
        return s


def column(columns, name):
    """The plant's output ``name`` (``plant.<name>`` when repeated; else ``<name>``), or None."""
    c = columns.get(f"plant.{name}")
    return columns.get(name) if c is None else c


def _place(columns, k):
    """``(x, y, z)`` (m) of row ``k``: the true position where the plant records it, y 0 for the 3-DOF plant."""
    x = column(columns, "x_true")
    x = column(columns, "x") if x is None else x
    z = column(columns, "z_true")
    z = column(columns, "z") if z is None else z
    y = column(columns, "y")
    return (float(x[k]), float(y[k]) if y is not None else 0.0, float(z[k]))


def _where(t, xyz):
    return f"t = {t:.6g} s, x = {xyz[0]:.2f} m, y = {xyz[1]:.2f} m, z = {xyz[2]:.2f} m"


def collision_guard(altitude_column, x_column, y_column, z_column):
    """A step hook (harness.engines.cosim) that ends the run with status "collision" at the first step whose true
    altitude (``row[altitude_column]``) is <= 0: the step of the contact is the last row (EQUATIONS 24.6).

    ``y_column`` may be None (the 3-DOF plant).  The reason reads ``collision with the seabed at t = 868.5 s,
    x = ..., y = ..., z = ... (true altitude -0.012 m)``.
    """
    def hook(n, t, row):
        a = row.item(altitude_column)
        if a <= 0.0:
            xyz = (row.item(x_column), row.item(y_column) if y_column is not None else 0.0, row.item(z_column))
            return Stop(f"collision with the seabed at {_where(t, xyz)} (true altitude {a:.4g} m)", "collision")
        return None
    return hook


def first_contact(columns):
    """The first row at or below the seabed: ``{"time_s", "x", "y", "z", "altitude_true_m"}``, or None."""
    a = column(columns, "altitude_true")
    if a is None or len(a) == 0:
        return None
    a = np.asarray(a, dtype=float)
    hit = np.nonzero(a <= 0.0)[0]
    if not len(hit):
        return None
    k = int(hit[0])
    x, y, z = _place(columns, k)
    return {"time_s": float(columns["time"][k]), "x": x, "y": y, "z": z, "altitude_true_m": float(a[k])}


def _event(columns, k, kind, **more):
    x, y, z = _place(columns, k)
    return {"time_s": float(columns["time"][k]), "event": kind, "x": x, "y": y, "z": z, **more}


def _episodes(columns, name, kind):
    """Events at each entry into (``<kind>``) and exit from (``<kind>_end``) ``column > 0.5``."""
    c = column(columns, name)
    if c is None or len(c) == 0:
        return []
    on = np.nan_to_num(np.asarray(c, dtype=float)) > 0.5
    changes = np.nonzero(np.diff(on.astype(int)))[0] + 1
    out = [_event(columns, 0, kind)] if on[0] else []
    for k in changes:
        out.append(_event(columns, int(k), kind if on[k] else f"{kind}_end"))
    return out


def _envelope_column(columns, name):
    return columns.get(name, columns.get(f"envelope.{name}"))


def events(columns):
    """Every event of a run, by time (EQUATIONS 24.6): each a dict with ``time_s``, ``event``, ``x``, ``y``, ``z``.

    ``collision`` (the first row at or below the seabed, with ``altitude_true_m``); each trip of the safety envelope
    (``envelope:<name>``, with ``code`` and ``action``: fmu_envelope.law.EVENTS, ACTIONS), the first row its bit of
    ``envelope_trips`` is set; ``abort``; ``off_grid`` / ``off_grid_end`` (the plant's ``off_grid``) and
    ``out_of_water`` / ``out_of_water_end`` (the 6-DOF plant's ``out_of_water`` > 0.5 of the hull).
    """
    out = []
    if len(columns.get("time", ())) == 0:
        return out
    trips = _envelope_column(columns, "envelope_trips")
    if trips is not None:
        from fmu_envelope.law import ACTIONS, EVENTS
        m = np.nan_to_num(np.asarray(trips, dtype=float)).astype(np.int64)
        for code, name in EVENTS.items():
            on = np.nonzero(m & (1 << (code - 1)))[0]
            if len(on):
                out.append(_event(columns, int(on[0]), f"envelope:{name}", code=code, action=ACTIONS[code]))
    ab = _envelope_column(columns, "abort")
    if ab is not None:
        on = np.nonzero(np.nan_to_num(np.asarray(ab, dtype=float)) > 0.5)[0]
        if len(on):
            out.append(_event(columns, int(on[0]), "abort"))
    out += _episodes(columns, "off_grid", "off_grid") + _episodes(columns, "out_of_water", "out_of_water")
    hit = first_contact(columns)
    if hit is not None:
        out.append({"time_s": hit["time_s"], "event": "collision", "x": hit["x"], "y": hit["y"], "z": hit["z"],
                    "altitude_true_m": hit["altitude_true_m"]})
    out.sort(key=lambda e: e["time_s"])
    return out


def mission_status(run_status, run_reason, columns, summary, convergence_mission, coverage_min=COVERAGE_MIN):
    """``{"status", "reason", "events", "mission"}`` of a run (EQUATIONS 24.5).

    Parameters
    ----------
    run_status, run_reason : str
        The engine's (``RunResult``): "ok", "failed" or "collision" and its one-line reason.
    columns : dict
        The run's results table.
    summary : dict
        The metrics already computed (harness.outputs.metrics.summarize, and on a survey survey_metrics): read
        ``settle_time_s`` and ``survey_coverage``.
    convergence_mission : bool
        True when converging to the path is the mission (a fixed path, no survey).
    coverage_min : float
        Least survey coverage of a survey that is ``ok``.

    ``mission`` holds what was judged: ``reached_t_end``, ``collision``, ``aborted``, ``converged`` (None where it
    is not the mission), ``coverage`` and ``coverage_min`` (None without a survey).  The status is the first that
    applies of failed, collision, aborted, incomplete, ok; the reason is the engine's for failed, else one line
    saying what was found ("" for ok).
    """
    evs = events(columns)
    hit = first_contact(columns)
    ab = _envelope_column(columns, "abort")
    aborted = ab is not None and bool(np.any(np.nan_to_num(np.asarray(ab, dtype=float)) > 0.5))
    cov = summary.get("survey_coverage") if "survey" in summary else None
    converged = (summary.get("settle_time_s") is not None) if convergence_mission else None
    mission = {"reached_t_end": run_status == "ok", "collision": hit is not None, "aborted": aborted,
               "converged": converged, "coverage": cov, "coverage_min": coverage_min if "survey" in summary else None}
    if run_status == "failed":
        status, reason = "failed", run_reason
    elif run_status == "collision" or hit is not None:
        status = "collision"
        reason = run_reason if run_status == "collision" else (
            f"collision with the seabed at {_where(hit['time_s'], (hit['x'], hit['y'], hit['z']))} "
            f"(true altitude {hit['altitude_true_m']:.4g} m)")
    elif aborted:
        first = next(e for e in evs if e["event"] == "abort")
        why = [e["event"].split(":", 1)[1] for e in evs if e["event"].startswith("envelope:")
               and e["time_s"] <= first["time_s"]]
        status = "aborted"
        where = _where(first["time_s"], (first["x"], first["y"], first["z"]))
        reason = f"the safety envelope aborted the mission at {where} ({', '.join(why) or 'abort'})"
    elif "survey" in summary and (cov is None or not cov >= coverage_min):
        status = "incomplete"
        reason = f"survey coverage {_num(cov)} is below the required {coverage_min:g}"
    elif convergence_mission and not converged:
        status = "incomplete"
        reason = "did not converge: |x_F|, |z_F| do not stay below 0.1 m to t_end"
    else:
        status, reason = "ok", ""
    return {"status": status, "reason": reason, "events": evs, "mission": mission}


def _num(v):
    return "none" if v is None or not math.isfinite(v) else f"{v:.3g}"


def check_survey_on_grid(scenario):
    """Refuse a survey whose lines leave the plant's bottom grid (EQUATIONS 24.6): a ScenarioError naming the line,
    the point and the grid's extent.  Nothing to check without a survey or a grid."""
    from harness.survey import scenario_survey
    survey = scenario_survey(scenario)
    bottom = getattr(scenario.plant, "bottom", "")
    if survey is None or not bottom:
        return
    from auvcore.grid import is_grid_file
    if not is_grid_file(bottom):
        return
    from auvcore.sensors import Bottom
    from harness.scenario import ScenarioError
    pp = scenario.plant
    grid = Bottom(pp.bottom, pp.bottom_columns, pp.bottom_positive, pp.bottom_offset).grid
    lines = {ln.first: ln.number for ln in survey.survey_lines()}
    lines.update({ln.last: ln.number for ln in survey.survey_lines()})
    for i, (x, y) in enumerate(survey.points):
        if not grid.contains(x, y):
            what = f"survey line {lines[i]}" if i in lines else f"waypoint {i + 1} (run-in or turn)"
            raise ScenarioError(
                f"{scenario.source}: {what} of {survey.source or 'the survey'} reaches north {x:.6g} m, east {y:.6g} "
                f"m, outside the bottom grid {bottom} (north {grid.north[0]:.6g} .. {grid.north[-1]:.6g} m, east "
                f"{grid.east[0]:.6g} .. {grid.east[-1]:.6g} m): the survey would be flown over no known seabed")
