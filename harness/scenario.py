"""Scenarios as data: TOML files holding every number of a run.

A scenario file has a ``[scenario]`` table (name, description, t_end,
optional step_s, ``changes``, the list of departures from the paper, and
optional ``system``, the system description it runs) and one table per FMU
role of that system, named after the role, holding overrides of the
parameter dataclass of the role's FMU kind (:data:`harness.fmubuild.FMU_KINDS`:
file name -> kind -> parameters).  The default system
(``harness/systems/closed_loop.toml``) has two roles: ``[plant]`` (overrides
of :class:`fmu_plant.params.PlantParams`) and ``[controller]`` (overrides of
:class:`fmu_controller.params.ControllerParams`).  ``system =
"closed_loop_6dof.toml"`` (a file beside the scenario, or a name in
``harness/systems/``) runs another system: its roles are the tables (e.g.
``[plant]``, ``[heading]``, ``[controller]``); every system a scenario runs has a
``plant`` and a ``controller``.  An optional ``[baseline]`` table holds overrides of
:class:`fmu_baseline.params.BaselineParams` for the baseline controller put in
the controller's role, whose path, path_smoothing, sine_end, altitude_d, s0
and u_d otherwise come from the ``[controller]`` table
(:meth:`Scenario.baseline_params`).
An optional ``[output]`` table says what results.csv holds (:class:`OutputSpec`:
``interval_s``, ``columns``, ``format``); the summary's figures are always computed
from every step.
Unknown tables and keys and out-of-bounds values are refused with an error
naming the file, the table, the key, the value and the bound; an unknown table
or key names the closest valid one ("did you mean 't_end'?", difflib) instead of
listing them all.
"""
import dataclasses
import difflib
import math
import pathlib
import tomllib

from fmu_baseline.params import BaselineParams
from fmu_controller.params import ControllerParams
from fmu_plant.params import PlantParams
from auvcore.spec import ParameterError, check
from harness.catalogue import DEFAULT_STEP_S  # re-exported: the default communication step (EQUATIONS 10)
from harness.engines.system import DEFAULT_SYSTEM, ROLES, SystemError_, fmu_kind, kind_params, read_system, system_file

__all__ = ["Scenario", "ScenarioError", "load_scenario", "scenario_names", "same_system", "SCENARIO_DIR",
           "DEFAULT_STEP_S", "BASELINE_FROM_CONTROLLER", "OutputSpec", "SCENARIO_KEYS", "SCENARIO_SET_KEYS",
           "OUTPUT_KEYS", "OUTPUT_FORMATS", "did_you_mean", "scenario_value", "output_spec"]

SCENARIO_DIR = pathlib.Path(__file__).resolve().parent / "scenarios"

#: Fields of the baseline's parameters taken from the scenario's controller (the task, not the gains).
BASELINE_FROM_CONTROLLER = ("path", "path_smoothing", "sine_end", "altitude_d", "s0", "u_d", "actuators", "thruster_d",
                            "T_fwd_max", "T_rev_max", "path_columns", "path_positive")


class ScenarioError(ValueError):
    """A scenario that cannot be used; the message names the file and the key."""


#: Keys of the ``[scenario]`` table (anything else is refused, naming the closest of these).
SCENARIO_KEYS = ("name", "description", "t_end", "step_s", "changes", "system")
#: The ``[scenario]`` keys ``--set scenario.KEY=VALUE`` can change (``system`` changes the tables, ``changes`` is a
#: list: both only in the file).
SCENARIO_SET_KEYS = ("name", "description", "t_end", "step_s")
#: Keys of the ``[output]`` table (:class:`OutputSpec`).
OUTPUT_KEYS = ("interval_s", "columns", "format")
#: Formats of the results table: plain CSV, or the same CSV compressed with gzip (``results.csv.gz``).
OUTPUT_FORMATS = ("csv", "csv.gz")


def did_you_mean(word, choices):
    """``"; did you mean 'X'?"``, X the closest of ``choices`` to ``word`` (difflib), or ``""`` when none is close."""
    close = difflib.get_close_matches(str(word), [str(c) for c in choices], n=1, cutoff=0.6)
    return f"; did you mean {close[0]!r}?" if close else ""


@dataclasses.dataclass(frozen=True)
class OutputSpec:
    """What results.csv holds: the ``[output]`` table of a scenario (``--set output.KEY=VALUE``).

    ``interval_s``: keep the row of every multiple of this time (s; a whole multiple of the communication
    step), and the last row; 0 keeps every step.  ``columns``: the columns to keep (``time`` always comes
    first); () keeps every column.  ``format``: ``"csv"`` (results.csv) or ``"csv.gz"`` (results.csv.gz,
    the same text compressed with gzip).  The summary's figures are computed from every step whatever
    this says; only the file is thinned.
    """

    interval_s: float = 0.0
    columns: tuple = ()
    format: str = "csv"


@dataclasses.dataclass(frozen=True)
class Scenario:
    """A complete run specification."""

    name: str
    description: str
    plant: PlantParams
    controller: ControllerParams
    t_end: float
    step_s: float
    changes: tuple
    source: str
    #: The ``[baseline]`` table: ``((key, value), ...)`` overrides of BaselineParams (checked at load).
    baseline: tuple = ()
    #: The system description file the scenario runs (``[scenario] system``; default closed_loop.toml).
    system: str = str(DEFAULT_SYSTEM)
    #: The system's roles, in its order (the Gauss-Seidel order).
    roles: tuple = ROLES
    #: Parameters of the roles other than plant and controller: ``((role, dataclass instance or None), ...)``
    #: (None: an FMU of no kind this project builds, run with its own start values).
    others: tuple = ()
    #: The ``[output]`` table: what results.csv holds (:class:`OutputSpec`).
    output: OutputSpec = OutputSpec()

    def params(self, role):
        """The parameters of ``role`` (``plant``, ``controller`` or another role of the scenario's system)."""
        if role == "plant":
            return self.plant
        if role == "controller":
            return self.controller
        for r, p in self.others:
            if r == role:
                return p
        raise ScenarioError(f"{self.source}: no FMU in role {role!r} (roles: {', '.join(self.roles)})")

    def replace(self, plant=None, controller=None, baseline=None, tables=None, **kw):
        """Copy with plant/controller/baseline field overrides (checked) and scenario fields.

        ``tables`` maps any role of the scenario (plant and controller included)
        to field overrides of that role's parameters, checked the same way.
        """
        tables = dict(tables or {})
        for role, table in (("plant", plant), ("controller", controller)):
            if table:
                tables[role] = {**tables.get(role, {}), **table}
        new_params = {}
        for role, table in tables.items():
            base = self.params(role)
            if not table:
                continue
            if base is None:
                raise ScenarioError(f"{self.source}: [{role}] cannot be set: its FMU is of no kind this project "
                                    "builds (no parameter dataclass to check it against)")
            new_params[role] = _apply(type(base), base, table, self.source, role)
        bl = self.baseline if not baseline else tuple({**dict(self.baseline), **baseline}.items())
        others = tuple((r, new_params.get(r, p)) for r, p in self.others)
        new = dataclasses.replace(self, plant=new_params.get("plant", self.plant),
                                  controller=new_params.get("controller", self.controller), baseline=bl,
                                  others=others, **kw)
        if baseline:
            new.baseline_params()          # checked now, like the other tables
        return new

    def baseline_params(self):
        """Parameters of the baseline controller for this scenario.

        :data:`BASELINE_FROM_CONTROLLER` (the path and the speed) from the
        controller's parameters, every other field the BaselineParams default,
        then the ``[baseline]`` table's overrides; checked against the bounds.
        """
        base = BaselineParams(**{k: getattr(self.controller, k) for k in BASELINE_FROM_CONTROLLER})
        return _apply(BaselineParams, base, dict(self.baseline), self.source, "baseline")

    @property
    def default_system(self):
        """True when the scenario runs the default two-FMU system (closed_loop.toml, as written)."""
        return same_system(self.system, DEFAULT_SYSTEM)


def same_system(a, b):
    """True when system description files ``a`` and ``b`` name the same FMUs in the same roles and order and
    the same connections."""
    if pathlib.Path(a).resolve() == pathlib.Path(b).resolve():
        return True
    da, db = read_system(a), read_system(b)
    return list(da.fmus.items()) == list(db.fmus.items()) and da.connections == db.connections


def scenario_names():
    """Names of the scenarios shipped with the harness."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))


#: Old parameter names still read from scenario files: ``altitude`` became ``altitude_d`` when the
#: controllers gained the altimeter input port ``altitude`` (FMI needs unique variable names).
_RENAMED = {"altitude": "altitude_d"}
#: Parameters naming a profile file (or the heading autopilot's waypoint file, EQUATIONS 22.2): a relative name is
#: looked up beside the scenario file first (the tables of the FMU roles; not [baseline], whose path comes from
#: [controller]).  An inline waypoint list ("x0, y0; x1, y1") is no file there and stays as written.
_FILE_KEYS = ("bottom", "path", "waypoints")
_NOT_FILES = ("", "slope", "sine", "straight", "measured")


def _resolve_file(value, source):
    """A file name of a scenario as an absolute path: beside the scenario file ``source`` when it is there, else in
    the working directory when it is there; else as written (the reader then names it as missing)."""
    if not isinstance(value, str) or value in _NOT_FILES or pathlib.Path(value).is_absolute():
        return value
    beside = pathlib.Path(source).resolve().parent / value
    if beside.exists():
        return str(beside.resolve())
    here = pathlib.Path(value)             # else the working directory's, absolute for the FMU (docs/RELIABILITY.md)
    return str(here.resolve()) if here.exists() else value


def _apply(cls, base, table, source, section):
    names = {f.name: f for f in dataclasses.fields(cls)}
    changes = {}
    for key, value in table.items():
        if key in _RENAMED and _RENAMED[key] in names and key not in names:
            if _RENAMED[key] in table:
                raise ScenarioError(f"{source}: [{section}] sets both {key!r} and {_RENAMED[key]!r}; "
                                    f"{key!r} is the old name of {_RENAMED[key]!r}")
            key = _RENAMED[key]
        if key in _FILE_KEYS and section != "baseline":
            value = _resolve_file(value, source)
        if key not in names:
            raise ScenarioError(f"{source}: [{section}] has unknown key {key!r}{did_you_mean(key, names)} (the keys "
                                f"of [{section}] are the fields of {cls.__name__} in "
                                f"{cls.__module__.replace('.', '/')}.py)")
        kind = names[key].metadata.get("kind", "real")
        if kind == "real" and isinstance(value, (int, float)) and not isinstance(value, bool):
            value = float(value)
        changes[key] = value
    obj = dataclasses.replace(base, **changes)
    try:
        return check(obj, owner=f"{source} [{section}]")
    except ParameterError:
        raise


def load_scenario(name_or_file):
    """Load a shipped scenario by name (``slope``, ``sine``, ...) or a TOML file."""
    p = pathlib.Path(name_or_file)
    if not p.suffix and not p.exists():
        p = SCENARIO_DIR / f"{name_or_file}.toml"
        if not p.exists():
            raise ScenarioError(f"unknown scenario {name_or_file!r}; shipped: {', '.join(scenario_names())}, "
                                "or give a .toml file")
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ScenarioError(f"scenario file {p}: cannot be read ({exc.strerror or exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"scenario file {p}: not valid TOML ({exc})") from None
    src = str(p)
    head = data.get("scenario", {})
    if not isinstance(head, dict):
        raise ScenarioError(f"{src}: [scenario] must be a table")
    for key in head:                       # first: a misspelled 'system' must not be blamed on the tables
        if key not in SCENARIO_KEYS:
            raise ScenarioError(f"{src}: [scenario] has unknown key {key!r}{did_you_mean(key, SCENARIO_KEYS)} "
                                f"(keys: {', '.join(SCENARIO_KEYS)})")
    system, roles, kinds = _scenario_system(head, p, src)
    unknown = set(data) - {"scenario", "baseline", "output", *roles}
    if unknown:
        first = sorted(unknown)[0]
        raise ScenarioError(f"{src}: unknown table(s) {sorted(unknown)}; expected [scenario], "
                            + ", ".join(f"[{r}]" for r in roles) + " and optionally [baseline], [output]"
                            + ("" if system is None else f" (the roles of {system})")
                            + did_you_mean(first, ["scenario", "baseline", "output", *roles]))
    params = {}
    for role in roles:
        cls = kinds[role]
        table = data.get(role, {})
        if cls is None:
            if table:
                raise ScenarioError(f"{src}: [{role}] sets parameters of {_fmu_of(system, role)}, which is of no "
                                    "FMU kind this project builds (no parameter dataclass to check them against)")
            params[role] = None
            continue
        params[role] = _apply(cls, cls(), table, src, role)
    t_end = scenario_value("t_end", head.get("t_end", 200.0), src)
    step = scenario_value("step_s", head.get("step_s", DEFAULT_STEP_S), src)
    name = scenario_value("name", head.get("name", p.stem), src)
    description = scenario_value("description", head.get("description", ""), src)
    output = data.get("output", {})
    if not isinstance(output, dict):
        raise ScenarioError(f"{src}: [output] must be a table")
    sc = Scenario(name=name, description=description, plant=params["plant"],
                  controller=params["controller"], t_end=t_end, step_s=step, output=output_spec(output, src),
                  changes=tuple(head.get("changes", ())), source=src,
                  baseline=tuple(data.get("baseline", {}).items()),
                  system=str(DEFAULT_SYSTEM if system is None else system), roles=roles,
                  others=tuple((r, params[r]) for r in roles if r not in ROLES))
    sc.baseline_params()                   # a bad [baseline] table is refused at load, naming file and key
    return sc


def scenario_value(key, value, src):
    """A ``[scenario]`` value checked: ``t_end`` and ``step_s`` finite numbers > 0 (as floats), ``name`` and
    ``description`` strings.  Raises ParameterError or ScenarioError naming ``src``, the key and the value."""
    if key in ("t_end", "step_s"):
        if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value) or value <= 0:
            raise ParameterError(key, value, "> 0", f"{src} [scenario]")
        return float(value)
    if key in ("name", "description"):
        if not isinstance(value, str):
            raise ScenarioError(f"{src}: [scenario] {key} = {value!r} must be a string")
        return value
    raise ScenarioError(f"{src}: [scenario] has unknown key {key!r}{did_you_mean(key, SCENARIO_KEYS)}")


def output_spec(table, src, base=OutputSpec()):
    """The :class:`OutputSpec` of an ``[output]`` table (``{key: value}``; values as TOML gives them, or text from
    ``--set``) over ``base``.  Raises ScenarioError or ParameterError naming ``src``, the key and the value."""
    where = f"{src} [output]"
    changes = {}
    for key, value in table.items():
        if key not in OUTPUT_KEYS:
            raise ScenarioError(f"{src}: [output] has unknown key {key!r}{did_you_mean(key, OUTPUT_KEYS)} "
                                f"(keys: {', '.join(OUTPUT_KEYS)})")
        if key == "interval_s":
            if isinstance(value, str):
                try:
                    value = float(value)
                except ValueError:
                    raise ScenarioError(f"{src}: [output] interval_s = {value!r} is not a number") from None
            if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value) \
                    or value < 0:
                raise ParameterError("interval_s", value, ">= 0 and finite (0: every step)", where)
            changes[key] = float(value)
        elif key == "columns":
            names = value.split(",") if isinstance(value, str) else value
            if not isinstance(names, (list, tuple)) or not all(isinstance(n, str) for n in names):
                raise ScenarioError(f"{src}: [output] columns = {value!r} must be a list of column names")
            names = [n.strip() for n in names]
            if any(not n for n in names):
                raise ScenarioError(f"{src}: [output] columns = {value!r} has an empty name")
            changes[key] = tuple(dict.fromkeys(names))
        else:
            if value not in OUTPUT_FORMATS:
                raise ScenarioError(f"{src}: [output] format = {value!r} is not one of "
                                    f"{', '.join(OUTPUT_FORMATS)}{did_you_mean(value, OUTPUT_FORMATS)}")
            changes[key] = value
    return dataclasses.replace(base, **changes)


def _fmu_of(system, role):
    return read_system(system or DEFAULT_SYSTEM).fmus[role]


def _scenario_system(head, path, src):
    """``(system file or None for the default, roles, {role: parameter class or None})`` of a scenario.

    ``[scenario] system`` names a file beside the scenario or in harness/systems/.
    The roles must include ``plant`` and ``controller`` (the metrics read their
    outputs) and not ``baseline`` (the name of the table of the adaptive/baseline swap).
    """
    name = head.get("system")
    if name is None:
        system = None
        desc = read_system(DEFAULT_SYSTEM)
    else:
        if not isinstance(name, str) or not name:
            raise ScenarioError(f"{src}: [scenario] system = {name!r} must name a system description file")
        try:
            system = system_file(name, beside=path)
            desc = read_system(system)
        except SystemError_ as exc:
            raise ScenarioError(f"{src}: [scenario] system: {exc}") from None
    roles = desc.roles
    missing = [r for r in ROLES if r not in roles]
    if missing:
        raise ScenarioError(f"{src}: the system {desc.source} has no FMU in role(s) {missing}; a scenario's system "
                            f"has a 'plant' and a 'controller' (roles: {', '.join(roles)})")
    if "baseline" in roles:
        raise ScenarioError(f"{src}: the system {desc.source} has a role 'baseline'; in a scenario [baseline] is the "
                            "table of the baseline controller put in the controller's role: name the role otherwise")
    kinds = {}
    for role, f in desc.fmus.items():
        kind = fmu_kind(f)
        if kind is None and role in ROLES:
            from harness.catalogue import FMU_KINDS
            raise ScenarioError(f"{src}: the system {desc.source} puts {f} in role {role!r}, which is of no FMU kind "
                                f"this project builds ({', '.join(sorted(FMU_KINDS.values()))})")
        kinds[role] = kind_params(kind) if kind is not None else None
    return system, roles, kinds
