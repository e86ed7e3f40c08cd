"""Scenarios as data: TOML files holding every number of a run.

A scenario file has three tables: ``[scenario]`` (name, description, t_end,
optional step_s, and ``changes``, the list of departures from the paper),
``[plant]`` (overrides of :class:`fmu_plant.params.PlantParams`) and
``[controller]`` (overrides of :class:`fmu_controller.params.ControllerParams`),
and an optional fourth, ``[baseline]`` (overrides of
:class:`fmu_baseline.params.BaselineParams` for the baseline controller, whose
path, path_smoothing, sine_end, altitude_d, s0 and u_d otherwise come from the
``[controller]`` table: :meth:`Scenario.baseline_params`).
Unknown keys and out-of-bounds values are refused with an error naming the
file, the table, the key, the value and the bound.
"""
import dataclasses
import math
import pathlib
import tomllib

from fmu_baseline.params import BaselineParams
from fmu_controller.params import ControllerParams
from fmu_plant.params import PlantParams
from auvcore.spec import ParameterError, check

__all__ = ["Scenario", "ScenarioError", "load_scenario", "scenario_names", "SCENARIO_DIR",
           "DEFAULT_STEP_S", "BASELINE_FROM_CONTROLLER"]

SCENARIO_DIR = pathlib.Path(__file__).resolve().parent / "scenarios"

#: Default communication step of the co-simulation (s); docs/EQUATIONS.md section 10.
DEFAULT_STEP_S = 0.0025
#: Fields of the baseline's parameters taken from the scenario's controller (the task, not the gains).
BASELINE_FROM_CONTROLLER = ("path", "path_smoothing", "sine_end", "altitude_d", "s0", "u_d", "actuators", "thruster_d",
                            "T_fwd_max", "T_rev_max", "path_columns", "path_positive")


class ScenarioError(ValueError):
    """A scenario that cannot be used; the message names the file and the key."""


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

    def replace(self, plant=None, controller=None, baseline=None, **kw):
        """Copy with plant/controller/baseline field overrides (checked) and scenario fields."""
        pp = self.plant if not plant else _apply(PlantParams, self.plant, plant, self.source, "plant")
        cp = (self.controller if not controller
              else _apply(ControllerParams, self.controller, controller, self.source, "controller"))
        bl = self.baseline if not baseline else tuple({**dict(self.baseline), **baseline}.items())
        new = dataclasses.replace(self, plant=pp, controller=cp, baseline=bl, **kw)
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


def scenario_names():
    """Names of the scenarios shipped with the harness."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))


#: Old parameter names still read from scenario files: ``altitude`` became ``altitude_d`` when the
#: controllers gained the altimeter input port ``altitude`` (FMI needs unique variable names).
_RENAMED = {"altitude": "altitude_d"}
#: Parameters naming a profile file: a relative name is looked up beside the scenario file first.
_FILE_KEYS = {"plant": ("bottom",), "controller": ("path",)}
_NOT_FILES = ("", "slope", "sine", "straight", "measured")


def _resolve_file(value, source):
    """A profile file name as given, or beside the scenario file ``source`` when it is there."""
    if not isinstance(value, str) or value in _NOT_FILES or pathlib.Path(value).is_absolute():
        return value
    beside = pathlib.Path(source).resolve().parent / value
    return str(beside.resolve()) if beside.exists() else value


def _apply(cls, base, table, source, section):
    names = {f.name: f for f in dataclasses.fields(cls)}
    changes = {}
    for key, value in table.items():
        if key in _RENAMED and _RENAMED[key] in names and key not in names:
            if _RENAMED[key] in table:
                raise ScenarioError(f"{source}: [{section}] sets both {key!r} and {_RENAMED[key]!r}; "
                                    f"{key!r} is the old name of {_RENAMED[key]!r}")
            key = _RENAMED[key]
        if key in _FILE_KEYS.get(section, ()):
            value = _resolve_file(value, source)
        if key not in names:
            raise ScenarioError(f"{source}: [{section}] has unknown key {key!r}; known: {', '.join(sorted(names))}")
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
    unknown = set(data) - {"scenario", "plant", "controller", "baseline"}
    if unknown:
        raise ScenarioError(f"{src}: unknown table(s) {sorted(unknown)}; expected [scenario], [plant], [controller]"
                            " and optionally [baseline]")
    pp = _apply(PlantParams, PlantParams(), data.get("plant", {}), src, "plant")
    cp = _apply(ControllerParams, ControllerParams(), data.get("controller", {}), src, "controller")
    t_end = head.get("t_end", 200.0)
    step = head.get("step_s", DEFAULT_STEP_S)
    for key, val in (("t_end", t_end), ("step_s", step)):
        if not isinstance(val, (int, float)) or isinstance(val, bool) or not math.isfinite(val) or val <= 0:
            raise ParameterError(key, val, "> 0", f"{src} [scenario]")
    sc = Scenario(name=head.get("name", p.stem), description=head.get("description", ""), plant=pp,
                  controller=cp, t_end=float(t_end), step_s=float(step),
                  changes=tuple(head.get("changes", ())), source=src,
                  baseline=tuple(data.get("baseline", {}).items()))
    sc.baseline_params()                   # a bad [baseline] table is refused at load, naming file and key
    return sc
