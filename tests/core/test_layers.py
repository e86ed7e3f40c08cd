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


# ---------------------------------------------------------------------------------------------
# No import circle among the project's modules (issue 28 item 6): every import statement counts,
# the ones inside functions too, since a circle that only bites at call time is still a circle
# (harness/engines/system.py -> fmubuild -> fmuloader -> scenario -> system was one).
# ---------------------------------------------------------------------------------------------
PROJECT_PACKAGES = tuple(sorted(p.parent.name for p in ROOT.glob("*/__init__.py")))


def _module_files(root, packages):
    """``{dotted module name: file}`` of every module of ``packages`` under ``root`` (packages by __init__)."""
    mods = {}
    for pkg in packages:
        for f in sorted((root / pkg).rglob("*.py")):
            parts = f.relative_to(root).with_suffix("").parts
            mods[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = f
    return mods


def _edges(mods):
    """``{module: set of project modules it imports}``: ``from a.b import c`` is a.b.c when that is a module,
    else a.b (the package's __init__, which is what runs); relative imports resolved."""
    graph = {}
    for name, f in mods.items():
        found = set()
        for node in ast.walk(ast.parse(f.read_text(encoding="utf-8"), filename=str(f))):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    pkg = name.split(".") if f.name == "__init__.py" else name.split(".")[:-1]
                    pkg = pkg[:len(pkg) - (node.level - 1)]
                    base = ".".join(pkg + ([base] if base else []))
                targets = [base] + [f"{base}.{a.name}" for a in node.names]
            else:
                continue
            for t in targets:
                while t and t not in mods:
                    t = t.rpartition(".")[0]
                if t and t != name:
                    found.add(t)
        graph[name] = found
    return graph


def _circles(graph):
    """The strongly connected components of more than one module (Tarjan, iterative), each sorted."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter[0]; counter[0] += 1; stack.append(root); on.add(root)
        while work:
            v, it = work[-1]
            w = next(it, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = counter[0]; counter[0] += 1; stack.append(w); on.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                elif w in on:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = []
                while True:
                    w = stack.pop(); on.discard(w); comp.append(w)
                    if w == v:
                        break
                if len(comp) > 1:
                    out.append(sorted(comp))
    return out


def test_no_import_circle_among_the_project_modules():
    mods = _module_files(ROOT, PROJECT_PACKAGES)
    assert {"harness.catalogue", "harness.fmubuild", "harness.engines.system", "auvcore.fmi"} <= set(mods)
    assert len(mods) > 100, f"only {len(mods)} modules read: the reader misses packages"
    assert _circles(_edges(mods)) == []


def test_the_catalogue_is_at_the_bottom_of_the_harness():
    """harness/catalogue.py imports only the standard library and the core: everything above may import it."""
    imported = _imports(ROOT / "harness" / "catalogue.py", "harness")
    assert imported <= STDLIB | {"auvcore"}, imported


def test_the_circle_finder_sees_circles_through_functions_and_packages(tmp_path):
    """A planted circle: a -> b at the top, b -> a inside a function, c -> the package p whose __init__ imports c."""
    (tmp_path / "q").mkdir()
    (tmp_path / "q" / "__init__.py").write_text("")
    (tmp_path / "q" / "a.py").write_text("from q.b import f\n")
    (tmp_path / "q" / "b.py").write_text("def f():\n    from . import a\n    return a\n")
    (tmp_path / "p").mkdir()
    (tmp_path / "p" / "__init__.py").write_text("from p.c import g\n")
    (tmp_path / "p" / "c.py").write_text("import math\n\ndef g():\n    from p import g as h\n    return h\n")
    (tmp_path / "p" / "d.py").write_text("import q.a\n")
    graph = _edges(_module_files(tmp_path, ("p", "q")))
    assert sorted(_circles(graph)) == [["p", "p.c"], ["q.a", "q.b"]]
