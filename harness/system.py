"""System descriptions: which FMUs, and which port feeds which, resolved by name.

A system description file (``harness/systems/closed_loop.toml``;
``closed_loop_baseline.toml`` puts the baseline controller in the
controller's place) names the two FMUs and the connections between their
ports.  :func:`read_system` reads the file as written; :func:`load_system`
resolves every connection, by port name, through each FMU's
modelDescription.xml into value references.
"""
import dataclasses
import pathlib
import tomllib

from harness.fmi2 import FMUError, SystemError_

__all__ = ["SystemError_", "SystemDescription", "FMUPorts", "Link", "System", "read_system", "load_system",
           "fmu_paths", "ROLES", "DEFAULT_SYSTEM", "BASELINE_SYSTEM"]

#: The two FMUs of a system, in the order they are instantiated (and stepped by Gauss-Seidel).
ROLES = ("plant", "controller")
DEFAULT_SYSTEM = pathlib.Path(__file__).resolve().parent / "systems" / "closed_loop.toml"
#: The same loop with the baseline controller FMU (same ports, same connections).
BASELINE_SYSTEM = DEFAULT_SYSTEM.with_name("closed_loop_baseline.toml")



# =============================================================================================
# The system: its description file, resolved through the FMUs' model descriptions
# =============================================================================================

@dataclasses.dataclass(frozen=True)
class SystemDescription:
    """A system description file as written: FMU files by role and connections by port name."""

    #: The file it was read from.
    source: str
    #: ``{role: FMU file name}`` for the roles in :data:`ROLES`.
    fmus: dict
    #: ``((src_fmu, src_port), (dst_fmu, dst_port))`` in the file's order.
    connections: tuple


@dataclasses.dataclass(frozen=True)
class FMUPorts:
    """One FMU of a system, from its modelDescription.xml."""

    role: str
    file: pathlib.Path
    #: fmpy's ModelDescription (read once, reused by the instance).
    md: object
    #: Every output, in the model description's order, and its value reference.
    outputs: tuple
    output_vrs: tuple

    def variable(self, name):
        """The model variable ``name``; SystemError_ if the FMU has none."""
        for v in self.md.modelVariables:
            if v.name == name:
                return v
        raise SystemError_(f"{self.role} has no variable {name!r}")


@dataclasses.dataclass(frozen=True)
class Link:
    """The resolved connections from one FMU to the other, in the description's order."""

    #: Source and destination FMU roles.
    src: str
    dst: str
    #: Names of the source's outputs and the position of each in ``FMUPorts.outputs`` of the source.
    src_ports: tuple
    src_index: tuple
    #: Names and value references of the destination's inputs they feed.
    dst_ports: tuple
    dst_vrs: tuple


@dataclasses.dataclass(frozen=True)
class System:
    """A resolved system (:func:`load_system`): both FMUs' ports and both directions' connections."""

    description: SystemDescription
    plant: FMUPorts
    controller: FMUPorts
    #: Plant outputs -> controller inputs, and controller outputs -> plant inputs.
    to_controller: Link
    to_plant: Link

    @property
    def source(self):
        return self.description.source

    @property
    def fmus(self):
        return self.description.fmus

    @property
    def connections(self):
        return self.description.connections

    def ports(self, role):
        return self.plant if role == "plant" else self.controller


def read_system(path=None):
    """Read a system description file (default ``harness/systems/closed_loop.toml``) without resolving it.

    Raises SystemError_ for a file that cannot be read or parsed, ``[fmus]`` not
    naming exactly ``plant`` and ``controller``, or a connection not written
    ``from = 'fmu.port'``, ``to = 'fmu.port'``.
    """
    path = pathlib.Path(path or DEFAULT_SYSTEM)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise SystemError_(f"system description {path}: {exc}") from None
    fmus = data.get("fmus", {})
    if set(fmus) != set(ROLES):
        raise SystemError_(f"system description {path}: [fmus] must name 'plant' and 'controller', got {sorted(fmus)}")
    conns = []
    for c in data.get("connections", []):
        try:
            src, dst = c["from"], c["to"]
            s_inst, s_port = src.split(".", 1)
            d_inst, d_port = dst.split(".", 1)
        except (KeyError, ValueError):
            raise SystemError_(f"system description {path}: connection {c!r} needs from = 'fmu.port', "
                               "to = 'fmu.port'") from None
        conns.append(((s_inst, s_port), (d_inst, d_port)))
    return SystemDescription(str(path), dict(fmus), tuple(conns))


def load_system(path=None, fmu_dir=None):
    """Read a system description and resolve its connections through each FMU's modelDescription.xml.

    Parameters
    ----------
    path : path, optional
        System description file (default ``harness/systems/closed_loop.toml``).
    fmu_dir : path, optional
        Folder holding the FMU files it names (default ``dist``).

    Returns
    -------
    System
        Each FMU's outputs and their value references, and for each direction
        which source outputs feed which destination inputs (value references).

    Raises
    ------
    FileNotFoundError
        An FMU file is missing.
    SystemError_
        The description cannot be read; a connection names an unknown FMU or
        port, joins an FMU to itself, does not go from an output to an input,
        or feeds an input already fed.
    FMUError
        An FMU file that is not an FMU (empty, not a zip, no model
        description): reported as the failed instantiation of that FMU
        (``fmi2Instantiate returned error``), as docs/RELIABILITY.md lists it.
    """
    from fmpy import read_model_description
    desc = read_system(path)
    fmu_dir = pathlib.Path(fmu_dir or "dist")
    files = {role: fmu_dir / desc.fmus[role] for role in ROLES}
    for f in files.values():
        if not f.exists():
            raise FileNotFoundError(f"FMU {f} not found; build it with 'auvbf build --out {fmu_dir}'")
    sides = {}
    for role, f in files.items():
        try:
            md = read_model_description(str(f))
        except Exception as exc:  # a corrupt or foreign FMU file: fmpy raises bare exceptions
            raise FMUError(role, "fmi2Instantiate", 3, 0.0, [f"{f}: {type(exc).__name__}: {exc}"]) from None
        outs = [v for v in md.modelVariables if v.causality == "output"]
        sides[role] = FMUPorts(role, f, md, tuple(v.name for v in outs), tuple(v.valueReference for v in outs))
    wires = {(s, d): [] for s in ROLES for d in ROLES if s != d}
    for (si, sp), (di, dp) in desc.connections:
        where = f"{desc.source}: connection {si}.{sp} -> {di}.{dp}"
        if si not in sides or di not in sides:
            raise SystemError_(f"{where} names an unknown FMU")
        try:
            src, dst = sides[si].variable(sp), sides[di].variable(dp)
        except SystemError_ as exc:
            raise SystemError_(f"{where}: {exc}") from None
        if si == di:
            raise SystemError_(f"{where} is not between the two FMUs")
        if src.causality != "output" or dst.causality != "input":
            raise SystemError_(f"{where} must go from an output to an input "
                               f"({si}.{sp} is {src.causality}, {di}.{dp} is {dst.causality})")
        if any(w[2] == dp for w in wires[(si, di)]):
            raise SystemError_(f"{where}: {di}.{dp} is already connected")
        wires[(si, di)].append((sp, sides[si].outputs.index(sp), dp, dst.valueReference))

    def link(s, d):
        w = wires[(s, d)]
        return Link(s, d, tuple(x[0] for x in w), tuple(x[1] for x in w), tuple(x[2] for x in w),
                    tuple(x[3] for x in w))
    return System(desc, sides["plant"], sides["controller"], link("plant", "controller"), link("controller", "plant"))


def fmu_paths(fmu_dir):
    """``(plant_fmu, controller_fmu)`` paths inside ``fmu_dir`` (default ``dist``)."""
    from harness.fmubuild import CONTROLLER_FMU, PLANT_FMU
    d = pathlib.Path(fmu_dir or "dist")
    return d / PLANT_FMU, d / CONTROLLER_FMU
