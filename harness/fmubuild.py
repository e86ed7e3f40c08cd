"""Build the three FMUs with pythonfmu and complete their model descriptions.

What ``build.py`` and ``auvbf build`` run: the plant (``AUVPlant.fmu``), the
adaptive controller (``BottomFollowingController.fmu``) and the baseline
controller (``BaselineController.fmu``, same ports).  For each FMU:

1. **Bundle under a unique name.**  The pure modules the slave needs are copied
   into a package named after the FMU and a hash of the bundled sources
   (``auvplant_<hash>``; the controller gets ``bfctrl_<hash>`` and
   ``bfctrl_<hash>_plant``; the baseline ``blctrl_<hash>`` with the modules of
   ``fmu_controller`` and ``fmu_plant`` it imports, found by following its
   imports, in ``blctrl_<hash>_ctrl`` and ``blctrl_<hash>_plant``), and the
   ``fmu_plant``/``fmu_controller``/``fmu_baseline`` imports in them and in
   the slave script are rewritten to those names.  An FMU
   runs inside its host's interpreter and shares its ``sys.modules``
   (FMI-FACTS.md): without the rename, an FMU loaded by a master that itself
   imports this project would silently run the master's copy of the
   equations, and two FMUs built from different sources would collide.  With
   it, each FMU always runs exactly the code it carries.
2. **Build** with pythonfmu's ``FmuBuilder`` (FMI 2.0 co-simulation).
3. **Complete modelDescription.xml** (pythonfmu writes no units, no
   InitialUnknowns and no dependencies): UnitDefinitions and a unit on every
   Real, min/max from the parameter bounds, the DefaultExperiment of the slope
   scenario with the default communication step, Outputs with their true
   direct-feedthrough dependencies, and InitialUnknowns.
"""
import hashlib
import pathlib
import re
import shutil
import sys
import tempfile
import xml.etree.ElementTree as ET
import zipfile

from fmu_controller.params import ControllerParams
from fmu_plant import spec
from fmu_plant.params import PlantParams

__all__ = ["build", "build_all", "build_plant", "build_controller", "build_baseline", "ensure_built", "is_current",
           "UNIT_BASES", "PLANT_FMU", "CONTROLLER_FMU", "BASELINE_FMU", "FMU_KINDS", "BuildError"]

ROOT = pathlib.Path(__file__).resolve().parent.parent
PLANT_FMU = "AUVPlant.fmu"
CONTROLLER_FMU = "BottomFollowingController.fmu"
BASELINE_FMU = "BaselineController.fmu"
#: FMU file of each kind that ``build_all``/``ensure_built``/``is_current`` know.
FMU_KINDS = {"plant": PLANT_FMU, "controller": CONTROLLER_FMU, "baseline": BASELINE_FMU}

def _pure_modules(package):
    """Every module of a package but its slave (the FMU's script, which defines its one Fmi2Slave class).

    The shared FMI glue (``fmu_controller/slaveglue.py``) is such a module: it is
    bundled like the pure modules and imported by the slave script.
    """
    return tuple(sorted(p.name for p in (ROOT / package).glob("*.py") if p.name != "slave.py"))


_PLANT_MODULES = _pure_modules("fmu_plant")
_PATH_MODULES = ("paths.py",)          # the plant's altimeter needs the bottom profile
_CONTROLLER_MODULES = _pure_modules("fmu_controller")
#: Project packages whose imports are rewritten to bundled names.
_PACKAGES = ("fmu_plant", "fmu_controller", "fmu_baseline")


def _imported_modules(path, package):
    """``{(package, module file)}`` of the project modules that the file ``path`` imports.

    Absolute (``from fmu_controller.law import ...``, ``from fmu_plant import spec``,
    ``import fmu_plant.spec``) and relative (``from .dual import ...``, ``from . import
    dynamics``) imports; a name imported from a package itself (``from fmu_plant import
    PlantParams``) needs its ``__init__.py``.
    """
    import ast
    found = set()

    def add(pkg, names):
        for name in names:
            mod = f"{name}.py"
            found.add((pkg, mod if (ROOT / pkg / mod).exists() else "__init__.py"))

    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                head, _, rest = alias.name.partition(".")
                if head in _PACKAGES:
                    add(head, [rest.split(".")[0]] if rest else ["__init__"])
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                pkg, mod = package, node.module
            else:
                pkg, _, mod = (node.module or "").partition(".")
                if pkg not in _PACKAGES:
                    continue
            if mod:
                add(pkg, [mod.split(".")[0]])
            else:
                add(pkg, [a.name for a in node.names])
    return found


def _import_closure(entries):
    """Every project module that the files ``entries`` (``(package, path)``) import, transitively.

    Returns ``{package: tuple of module file names}`` (sorted); a package whose
    ``__init__.py`` is not needed is bundled with a stub one (see ``_copy_package``).
    """
    todo = [(pkg, p) for pkg, p in entries]
    seen = set()
    while todo:
        pkg, p = todo.pop()
        for dep in _imported_modules(p, pkg):
            if dep not in seen:
                seen.add(dep)
                todo.append((dep[0], ROOT / dep[0] / dep[1]))
    out = {}
    for pkg, mod in seen:
        out.setdefault(pkg, set()).add(mod)
    return {pkg: tuple(sorted(mods)) for pkg, mods in out.items()}

#: SI base-unit exponents of every unit string the FMUs use (kg, m, s, rad).
UNIT_BASES = {
    "1": {}, "m": {"m": 1}, "m2": {"m": 2}, "s": {"s": 1}, "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2}, "rad": {"rad": 1}, "rad/s": {"rad": 1, "s": -1},
    "rad/s2": {"rad": 1, "s": -2}, "1/s": {"s": -1}, "1/m": {"m": -1}, "N": {"kg": 1, "m": 1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2}, "kg": {"kg": 1}, "kg.m": {"kg": 1, "m": 1},
    "kg.m2": {"kg": 1, "m": 2}, "kg/m": {"kg": 1, "m": -1}, "kg/s": {"kg": 1, "s": -1},
    "kg.m2/s": {"kg": 1, "m": 2, "s": -1}, "N/s": {"kg": 1, "m": 1, "s": -3},
    "N.m/s": {"kg": 1, "m": 2, "s": -3}, "kg/s2": {"kg": 1, "s": -2}, "1/s2": {"s": -2}, "N.m.s": {"kg": 1, "m": 2, "s": -1},
"m.s": {"m": 1, "s": 1}, "rad.s": {"rad": 1, "s": 1},
}


class BuildError(RuntimeError):
    """The FMU build failed; the message says which step and why."""


def _source_hash(files):
    h = hashlib.sha256()
    for f in files:
        h.update(f.name.encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:10]


def _rewrite(text, renames):
    """Rewrite ``from/import fmu_plant|fmu_controller`` lines to the bundled names."""
    def repl(m):
        return m.group(1) + renames[m.group(2)]
    pattern = r"^(\s*(?:from|import)\s+)(" + "|".join(map(re.escape, renames)) + r")\b"
    return re.sub(pattern, repl, text, flags=re.MULTILINE)


def _copy_package(src_dir, modules, dest_dir, renames):
    dest_dir.mkdir(parents=True)
    if "__init__.py" not in modules:   # a partial copy of a package: no package-level imports
        (dest_dir / "__init__.py").write_text(f'"""Modules of {src_dir.name} bundled into this FMU."""\n',
                                              encoding="utf-8")
    for name in modules:
        (dest_dir / name).write_text(_rewrite((src_dir / name).read_text(encoding="utf-8"), renames),
                                     encoding="utf-8")


def _build(script_src, packages, renames, tag_prefix, out_path, param_cls, output_units, input_units,
           output_dependencies, initial_dependencies, t_end, step_s):
    from pythonfmu.builder import FmuBuilder  # build-time dependency only

    files = [script_src] + [src / m for src, mods, _ in packages for m in mods]
    tag = _source_hash(files)
    renames = {k: v.format(tag=tag) for k, v in renames.items()}
    with tempfile.TemporaryDirectory(prefix="auvbf_build_") as tmp:
        tmp = pathlib.Path(tmp)
        for src, mods, pkg_name in packages:
            _copy_package(src, mods, tmp / pkg_name.format(tag=tag), renames)
        script = tmp / f"{tag_prefix}_{tag}_slave.py"
        script.write_text(_rewrite(script_src.read_text(encoding="utf-8"), renames), encoding="utf-8")
        out_path.parent.mkdir(parents=True, exist_ok=True)
        if out_path.exists():
            out_path.unlink()
        try:
            built = FmuBuilder.build_FMU(
                script, dest=out_path,
                project_files=[tmp / p.format(tag=tag) for _, _, p in packages],
                needsExecutionTool=True,             # needs a Python 3 interpreter in the host (README)
                canHandleVariableCommunicationStepSize=True,
                canInterpolateInputs=False,
                canBeInstantiatedOnlyOncePerProcess=False,
                canGetAndSetFMUstate=True,
                canSerializeFMUstate=True)
        except Exception as exc:  # pythonfmu raises bare exceptions; name the step
            raise BuildError(f"pythonfmu could not build {out_path.name}: {exc!r}") from exc
        finally:
            # pythonfmu imported the slave and its bundle into this process to write the
            # model description; drop them so that an FMU loaded later in this process
            # imports the copy inside its own resources folder.
            for name in [m for m in sys.modules if tag in m]:
                del sys.modules[name]
            while str(tmp) in sys.path:
                sys.path.remove(str(tmp))
    _complete_model_description(pathlib.Path(built), param_cls, output_units, input_units,
                                output_dependencies, initial_dependencies, t_end, step_s)
    return pathlib.Path(built), tag


def _complete_model_description(fmu, param_cls, output_units, input_units, output_dependencies,
                                initial_dependencies, t_end, step_s):
    with zipfile.ZipFile(fmu) as z:
        entries = {i.filename: z.read(i.filename) for i in z.infolist()}
    root = ET.fromstring(entries["modelDescription.xml"])
    metas = {name: meta for name, _, meta in spec.describe(param_cls)}
    units_used = set()
    svs = root.find("ModelVariables").findall("ScalarVariable")
    index = {sv.get("name"): i + 1 for i, sv in enumerate(svs)}
    for sv in svs:
        name = sv.get("name")
        typ = sv[0]
        if name in metas:
            meta = metas[name]
            if typ.tag == "Real":
                if meta["unit"]:
                    typ.set("unit", meta["unit"])
                    units_used.add(meta["unit"])
                if meta["min"] is not None:
                    typ.set("min", repr(float(meta["min"])))
                if meta["max"] is not None:
                    typ.set("max", repr(float(meta["max"])))
        elif name in output_units or name in input_units:
            unit = output_units.get(name) or input_units.get(name)
            typ.set("unit", unit)
            units_used.add(unit)
        if not sv.get("description"):
            raise BuildError(f"{fmu.name}: variable {name} has no description")
    unknown_units = units_used - set(UNIT_BASES)
    if unknown_units:
        raise BuildError(f"{fmu.name}: units without a definition: {sorted(unknown_units)}")
    # UnitDefinitions directly after CoSimulation (FMI 2.0 schema order).
    ud = ET.Element("UnitDefinitions")
    for unit in sorted(units_used):
        u = ET.SubElement(ud, "Unit", name=unit)
        ET.SubElement(u, "BaseUnit", {k: str(v) for k, v in UNIT_BASES[unit].items()})
    cs_pos = list(root).index(root.find("CoSimulation"))
    root.insert(cs_pos + 1, ud)
    # DefaultExperiment: the slope scenario at the default communication step.
    de = root.find("DefaultExperiment")
    if de is None:
        de = ET.Element("DefaultExperiment")
        root.insert(list(root).index(root.find("ModelVariables")), de)
    de.attrib.clear()
    de.set("startTime", "0.0")
    de.set("stopTime", repr(float(t_end)))
    de.set("stepSize", repr(float(step_s)))
    # ModelStructure: Outputs with dependencies, InitialUnknowns.
    ms = root.find("ModelStructure")
    for child in list(ms):
        ms.remove(child)
    outs = ET.SubElement(ms, "Outputs")
    init = ET.SubElement(ms, "InitialUnknowns")
    for sv in svs:
        if sv.get("causality") != "output":
            continue
        name = sv.get("name")
        deps = " ".join(str(index[d]) for d in output_dependencies[name])
        ET.SubElement(outs, "Unknown", index=str(index[name]), dependencies=deps)
        iu = ET.SubElement(init, "Unknown", index=str(index[name]))
        idep = initial_dependencies.get(name)
        if idep is not None:
            iu.set("dependencies", " ".join(str(index[d]) for d in idep))
    ET.indent(root)
    entries["modelDescription.xml"] = ET.tostring(root, encoding="UTF-8", xml_declaration=True)
    tmp = fmu.with_suffix(".fmu.tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in entries.items():
            z.writestr(name, data)
    tmp.replace(fmu)


def _layout(kind):
    """``(script, packages, renames, tag_prefix)`` of the FMU of ``kind`` (``FMU_KINDS``).

    ``packages`` lists ``(source folder, module files, bundled package name)``;
    the names and ``renames`` hold ``{tag}``, the hash of every bundled source.
    """
    psrc, csrc, bsrc = ROOT / "fmu_plant", ROOT / "fmu_controller", ROOT / "fmu_baseline"
    if kind == "plant":
        return (psrc / "slave.py",
                [(psrc, _PLANT_MODULES, "auvplant_{tag}"), (csrc, _PATH_MODULES, "auvplant_{tag}_paths")],
                {"fmu_plant": "auvplant_{tag}", "fmu_controller": "auvplant_{tag}_paths"}, "auvplant")
    if kind == "controller":
        return (csrc / "slave.py",
                [(csrc, _CONTROLLER_MODULES, "bfctrl_{tag}"), (psrc, _PLANT_MODULES, "bfctrl_{tag}_plant")],
                {"fmu_controller": "bfctrl_{tag}", "fmu_plant": "bfctrl_{tag}_plant"}, "bfctrl")
    if kind == "baseline":
        script, own = bsrc / "slave.py", _pure_modules("fmu_baseline")
        deps = _import_closure([("fmu_baseline", script)] + [("fmu_baseline", bsrc / m) for m in own])
        return (script,
                [(bsrc, own, "blctrl_{tag}"), (csrc, deps.get("fmu_controller", ()), "blctrl_{tag}_ctrl"),
                 (psrc, deps.get("fmu_plant", ()), "blctrl_{tag}_plant")],
                {"fmu_baseline": "blctrl_{tag}", "fmu_controller": "blctrl_{tag}_ctrl",
                 "fmu_plant": "blctrl_{tag}_plant"}, "blctrl")
    raise ValueError(f"kind = {kind!r} is not one of {sorted(FMU_KINDS)}")


def build_plant(out_dir):
    """Build ``AUVPlant.fmu`` into ``out_dir``; return its path."""
    from fmu_plant.params import PLANT_ALL_OUTPUTS
    from harness.scenario import DEFAULT_STEP_S
    from fmu_plant.slave import OUTPUT_UNITS
    init_deps = {"x": ("x0",), "z": ("z0",), "theta": ("theta0",), "u": ("u0",), "w": ("w0",), "q": ("q0",),
                 "x_true": ("x0",), "z_true": ("z0",), "V_c_true": ("V_c",), "theta_c_true": ("theta_c",)}
    path, _ = _build(*_layout("plant"),
                     pathlib.Path(out_dir) / PLANT_FMU, PlantParams, OUTPUT_UNITS, {"X": "N", "M": "N.m"},
                     {n: () for n in PLANT_ALL_OUTPUTS}, init_deps, 200.0, DEFAULT_STEP_S)
    return path


def build_controller(out_dir):
    """Build ``BottomFollowingController.fmu`` into ``out_dir``; return its path."""
    from fmu_controller.slave import OUTPUT_DEPENDENCIES, OUTPUT_UNITS
    from fmu_controller.slaveglue import INPUT_UNITS
    from harness.scenario import DEFAULT_STEP_S
    out_units = dict(OUTPUT_UNITS)
    out_units.update({n + "_hat": metas["unit"] for n, metas in
                      ((n[:-5], m) for n, _, m in spec.describe(ControllerParams) if n.endswith("_hat0"))})
    path, _ = _build(*_layout("controller"),
                     pathlib.Path(out_dir) / CONTROLLER_FMU, ControllerParams, out_units, INPUT_UNITS,
                     OUTPUT_DEPENDENCIES, {}, 200.0, DEFAULT_STEP_S)
    return path


def build_baseline(out_dir):
    """Build ``BaselineController.fmu`` (same ports as the adaptive controller) into ``out_dir``; return its path."""
    from fmu_baseline.params import BaselineParams
    from fmu_baseline.slave import OUTPUT_DEPENDENCIES, OUTPUT_UNITS
    from fmu_controller.slaveglue import INPUT_UNITS
    from harness.scenario import DEFAULT_STEP_S
    path, _ = _build(*_layout("baseline"),
                     pathlib.Path(out_dir) / BASELINE_FMU, BaselineParams, OUTPUT_UNITS, INPUT_UNITS,
                     OUTPUT_DEPENDENCIES, {}, 200.0, DEFAULT_STEP_S)
    return path


_BUILDERS = {"plant": build_plant, "controller": build_controller, "baseline": build_baseline}


def build(kind, out_dir="dist"):
    """Build the FMU of ``kind`` (a key of ``FMU_KINDS``) into ``out_dir``; return its path."""
    if kind not in _BUILDERS:
        raise ValueError(f"kind = {kind!r} is not one of {sorted(FMU_KINDS)}")
    return _BUILDERS[kind](out_dir)


def _expected_slave(kind):
    """Name of the slave script a current build of ``kind`` carries (it embeds the source hash)."""
    script, packages, _, prefix = _layout(kind)
    files = [script] + [src / m for src, mods, _ in packages for m in mods]
    return f"resources/{prefix}_{_source_hash(files)}_slave.py"


def is_current(fmu_path, kind):
    """True when ``fmu_path`` exists and was built from the sources now in the tree."""
    fmu_path = pathlib.Path(fmu_path)
    if not fmu_path.exists():
        return False
    try:
        with zipfile.ZipFile(fmu_path) as z:
            return _expected_slave(kind) in z.namelist()
    except zipfile.BadZipFile:
        return False


def ensure_built(out_dir="dist"):
    """Build whichever FMU in ``out_dir`` is missing or older than the sources.

    Returns the paths ``(plant, controller, baseline)``.
    """
    out_dir = pathlib.Path(out_dir)
    paths = []
    for kind, name in FMU_KINDS.items():
        path = out_dir / name
        if not is_current(path, kind):
            _BUILDERS[kind](out_dir)
        paths.append(path)
    return tuple(paths)


def build_all(out_dir="dist"):
    """Build the three FMUs into ``out_dir``; return ``(plant_path, controller_path, baseline_path)``."""
    return build_plant(out_dir), build_controller(out_dir), build_baseline(out_dir)
