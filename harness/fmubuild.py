"""Build the two FMUs with pythonfmu and complete their model descriptions.

What ``build.py`` and ``auvbf build`` run.  For each FMU:

1. **Bundle under a unique name.**  The pure modules the slave needs are copied
   into a package named after the FMU and a hash of the bundled sources
   (``auvplant_<hash>``; the controller gets ``bfctrl_<hash>`` and
   ``bfctrl_<hash>_plant``), and the ``fmu_plant``/``fmu_controller`` imports
   in them and in the slave script are rewritten to those names.  An FMU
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

__all__ = ["build_all", "build_plant", "build_controller", "UNIT_BASES", "PLANT_FMU", "CONTROLLER_FMU",
           "BuildError"]

ROOT = pathlib.Path(__file__).resolve().parent.parent
PLANT_FMU = "AUVPlant.fmu"
CONTROLLER_FMU = "BottomFollowingController.fmu"

_PLANT_MODULES = ("__init__.py", "spec.py", "params.py", "dynamics.py")
_CONTROLLER_MODULES = ("__init__.py", "params.py", "dual.py", "paths.py", "law.py", "discrete.py")

#: SI base-unit exponents of every unit string the FMUs use (kg, m, s, rad).
UNIT_BASES = {
    "1": {}, "m": {"m": 1}, "m2": {"m": 2}, "s": {"s": 1}, "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2}, "rad": {"rad": 1}, "rad/s": {"rad": 1, "s": -1},
    "rad/s2": {"rad": 1, "s": -2}, "1/s": {"s": -1}, "1/m": {"m": -1}, "N": {"kg": 1, "m": 1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2}, "kg": {"kg": 1}, "kg.m": {"kg": 1, "m": 1},
    "kg.m2": {"kg": 1, "m": 2}, "kg/m": {"kg": 1, "m": -1}, "kg/s": {"kg": 1, "s": -1},
    "kg.m2/s": {"kg": 1, "m": 2, "s": -1},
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


def build_plant(out_dir):
    """Build ``AUVPlant.fmu`` into ``out_dir``; return its path."""
    from fmu_plant.params import PLANT_OUTPUTS
    from harness.scenario import DEFAULT_STEP_S
    src = ROOT / "fmu_plant"
    slave_units = {"x": "m", "z": "m", "theta": "rad", "u": "m/s", "w": "m/s", "q": "rad/s"}
    init_deps = dict(zip(PLANT_OUTPUTS, (("x0",), ("z0",), ("theta0",), ("u0",), ("w0",), ("q0",))))
    path, _ = _build(src / "slave.py", [(src, _PLANT_MODULES, "auvplant_{tag}")],
                     {"fmu_plant": "auvplant_{tag}"}, "auvplant", pathlib.Path(out_dir) / PLANT_FMU,
                     PlantParams, slave_units, {"X": "N", "M": "N.m"},
                     {n: () for n in PLANT_OUTPUTS}, init_deps, 200.0, DEFAULT_STEP_S)
    return path


def build_controller(out_dir):
    """Build ``BottomFollowingController.fmu`` into ``out_dir``; return its path."""
    from fmu_controller.slave import OUTPUT_DEPENDENCIES, OUTPUT_UNITS
    from harness.scenario import DEFAULT_STEP_S
    csrc, psrc = ROOT / "fmu_controller", ROOT / "fmu_plant"
    in_units = {"x": "m", "z": "m", "theta": "rad", "u": "m/s", "w": "m/s", "q": "rad/s"}
    out_units = dict(OUTPUT_UNITS)
    out_units.update({n + "_hat": metas["unit"] for n, metas in
                      ((n[:-5], m) for n, _, m in spec.describe(ControllerParams) if n.endswith("_hat0"))})
    path, _ = _build(csrc / "slave.py",
                     [(csrc, _CONTROLLER_MODULES, "bfctrl_{tag}"), (psrc, _PLANT_MODULES, "bfctrl_{tag}_plant")],
                     {"fmu_controller": "bfctrl_{tag}", "fmu_plant": "bfctrl_{tag}_plant"}, "bfctrl",
                     pathlib.Path(out_dir) / CONTROLLER_FMU, ControllerParams, out_units, in_units,
                     OUTPUT_DEPENDENCIES, {}, 200.0, DEFAULT_STEP_S)
    return path


def build_all(out_dir="dist"):
    """Build both FMUs into ``out_dir``; return ``(plant_path, controller_path)``."""
    return build_plant(out_dir), build_controller(out_dir)
