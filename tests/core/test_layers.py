"""The layers of the code, read from the imports of every module (STYLE.md, issue: one core).

* ``auvcore`` imports only the standard library and itself; its FMI glue
  (``auvcore/fmi.py``) also pythonfmu, which every FMU bundles.
* ``fmu_plant``, ``fmu_controller`` and ``fmu_baseline`` import only the
  standard library, ``auvcore`` and themselves (their slave scripts also
  pythonfmu): never each other, never numpy or the harness.  So each FMU needs
  only its own package and the core bundled, and it loads in a host whose
  Python has no numpy.
* Nothing in the core or the FMU packages imports the harness.
"""
import ast
import pathlib
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
STDLIB = set(sys.stdlib_module_names)
PACKAGES = ("auvcore", "fmu_plant", "fmu_controller", "fmu_baseline", "fmu_heading", "fmu_6dof", "fmu_envelope")


def _imports(path, package):
    """Top-level names of every module ``path`` imports (relative imports resolve to ``package``)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
        if isinstance(node, ast.Import):
            found.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            found.add(package if node.level else (node.module or "").split(".")[0])
    return found


def _allowed(package, path):
    allowed = STDLIB | {"auvcore", package}
    if path.name in ("fmi.py", "slave.py"):            # the FMI glue and the slave scripts
        allowed.add("pythonfmu")
    if package == "auvcore" and path.name == "fmi3.py":  # the glue's FMI 3.0 backend (bundled by that build only)
        allowed.add("pythonfmu3")
    return allowed


MODULES = [(pkg, p) for pkg in PACKAGES for p in sorted((ROOT / pkg).glob("*.py"))]


@pytest.mark.parametrize("package, path", MODULES, ids=[f"{pkg}/{p.name}" for pkg, p in MODULES])
def test_module_imports_only_its_layer(package, path):
    bad = sorted(_imports(path, package) - _allowed(package, path))
    assert not bad, f"{package}/{path.name} imports {bad}; allowed: the standard library, auvcore, {package}"


def test_every_package_is_checked():
    """The table above reads every module of the four packages (no package silently left out)."""
    assert {pkg for pkg, _ in MODULES} == set(PACKAGES)
    assert len(MODULES) >= 20


def test_the_checker_catches_a_forbidden_import(tmp_path):
    """The reader sees absolute, dotted and relative imports, so a violation cannot slip through."""
    f = tmp_path / "m.py"
    f.write_text("import numpy.linalg\nfrom fmu_controller.law import evaluate\nfrom . import x\nimport math\n")
    assert _imports(f, "fmu_plant") - _allowed("fmu_plant", f) == {"numpy", "fmu_controller"}
