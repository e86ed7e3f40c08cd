"""The project's FMU loader: FMUs that every FMI host loads as they are (issue 20, docs/OTHER-TOOLS.md).

pythonfmu's shared library calls the Python C API without being linked to libpython, so a host that
is not Python cannot load it (``undefined symbol: _Py_NoneStruct``; PythonFMU issues #202, #184,
#110).  :func:`install` replaces it, in an FMU that pythonfmu (or pythonfmu3) has just built, by
``harness/loader/loader.c`` compiled with the machine's C compiler, and keeps pythonfmu's library beside
it under its own file name (:data:`INNER`).  The loader finds the process's interpreter or loads
libpython itself (the one ``AUVBF_LIBPYTHON`` names, else the one the FMU carries, else the one it was
built with, recorded in the loader), then forwards every FMI function to pythonfmu's library.

``auvbf build --standalone`` (:func:`standalone`) also puts an interpreter into the FMU, under
``binaries/<platform>/python``: libpython (stripped), ``lib/pythonXY.zip`` with compiled copies of
only the standard-library modules that the FMU's code imports (found by :mod:`modulefinder` from the
slave module in ``resources``) and what the interpreter needs at start-up (:data:`STARTUP_MODULES`,
the whole ``encodings`` package: the locale's codec is chosen at run time), and the extension modules
of ``lib-dynload`` among them.  Its model description then says ``needsExecutionTool="false"``.

Windows: where ``x86_64-w64-mingw32-gcc`` is installed the same loader is built as the FMU's
Windows DLL (it finds ``python3.dll`` in the process or loads the one ``AUVBF_LIBPYTHON`` names, or
the one on the DLL search path); elsewhere pythonfmu's Windows DLL stays as it is.  No Windows binary
is ever dropped.  Where there is no C compiler the FMU stays as pythonfmu built it and the build says
so on stderr.
"""
import contextlib
import contextvars
import functools
import hashlib
import io
import modulefinder
import os
import pathlib
import py_compile
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import xml.etree.ElementTree as ET
import zipfile

__all__ = ["install", "standalone", "LOADER_C", "INNER", "PLATFORMS", "LIBPYTHON_ENV", "STARTUP_MODULES",
           "LoaderError", "compilers"]

LOADER_C = pathlib.Path(__file__).resolve().parent / "loader" / "loader.c"
#: The environment variable that names the libpython a loader loads when the process has none.
LIBPYTHON_ENV = "AUVBF_LIBPYTHON"
#: Binary folders of each FMI version: (Linux, Windows).
PLATFORMS = {2: ("linux64", "win64"), 3: ("x86_64-linux", "x86_64-windows")}
#: File name pythonfmu's own library keeps in the FMU once the loader takes ``<modelIdentifier>``.
INNER = {"linux": "libpythonfmu-export.so", "windows": "pythonfmu-export.dll"}
#: Modules the interpreter imports at start-up or pythonfmu's library imports itself (standalone build).
STARTUP_MODULES = ("encodings", "site", "traceback")
#: The folder under ``binaries/<platform>`` that holds a standalone FMU's interpreter (its home).
HOME = "python"

_CFLAGS = ("-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-fvisibility=hidden", "-s")
_standalone = contextvars.ContextVar("auvbf_standalone", default=False)


class LoaderError(RuntimeError):
    """The loader or the standalone interpreter could not be put into the FMU; the message says why."""


def _say(msg):
    print(f"auvbf build: {msg}", file=sys.stderr)


def compilers():
    """``{"linux": cc, "windows": mingw gcc}`` of the compilers found on PATH (``CC`` first for Linux)."""
    found = {}
    for name in ([os.environ["CC"]] if os.environ.get("CC") else []) + ["cc", "gcc"]:
        path = shutil.which(name)
        if path:
            found["linux"] = path
            break
    mingw = shutil.which("x86_64-w64-mingw32-gcc")
    if mingw:
        found["windows"] = mingw
    return found


def _headers():
    """The FMI headers of the standard (fmpy ships them in ``fmpy/c-code``)."""
    import fmpy  # a dependency of the project
    return pathlib.Path(fmpy.__file__).resolve().parent / "c-code"


def _c_string(text):
    """``text`` as a C string literal (every byte outside printable ASCII as an octal escape)."""
    out = []
    for b in text.encode("utf-8"):
        c = chr(b)
        out.append("\\" + c if c in '"\\' else c if 32 <= b < 127 and c != "?" else f"\\{b:03o}")
    return '"' + "".join(out) + '"'


def _built_python():
    """(path of the build interpreter's shared libpython, its prefix, its file name); None if not shared."""
    name = sysconfig.get_config_var("INSTSONAME")
    path = pathlib.Path(sysconfig.get_config_var("LIBDIR") or "") / (name or "")
    if not sysconfig.get_config_var("Py_ENABLE_SHARED") or not name or not path.is_file():
        return None
    return str(path), sys.base_prefix, name


def _config(fmi, system):
    """The text of loader_config.h for FMI ``fmi`` on ``system`` ("linux" or "windows")."""
    built = _built_python()
    if system == "windows":                 # pythonfmu's DLL imports python3.dll; found on the search path
        lib, home, name = "python3.dll", "", "python3.dll"
    elif built:
        lib, home, name = built
    else:                                   # a static interpreter: a host needs AUVBF_LIBPYTHON
        lib, home, name = f"libpython{sys.version_info[0]}.{sys.version_info[1]}.so.1.0", "", ""
    defs = {"AUVBF_FMI": str(fmi), "AUVBF_INNER_NAME": _c_string(INNER[system]),
            "AUVBF_LIBPYTHON_NAME": _c_string(name or lib), "AUVBF_BUILT_LIBPYTHON": _c_string(lib),
            "AUVBF_BUILT_HOME": _c_string(home)}
    return "".join(f"#define {k} {v}\n" for k, v in defs.items())


@functools.lru_cache(maxsize=16)
def _compiled(compiler, config, source_sha):
    """The loader library compiled by ``compiler`` with ``config`` (cached per process by its inputs)."""
    windows = "mingw" in pathlib.Path(compiler).name
    with tempfile.TemporaryDirectory(prefix="auvbf_loader_") as tmp:
        tmp = pathlib.Path(tmp)
        (tmp / "loader_config.h").write_text(config, encoding="utf-8")
        out = tmp / ("loader.dll" if windows else "loader.so")
        cmd = [compiler, *_CFLAGS, "-shared", f"-I{_headers()}", "-include", str(tmp / "loader_config.h"),
               str(LOADER_C), "-o", str(out)]
        cmd += ["-static-libgcc"] if windows else ["-fPIC", "-ldl", "-lpthread"]
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0:
            raise LoaderError(f"{' '.join(cmd)} failed:\n{p.stderr}")
        return out.read_bytes()


def _model_identifier(root):
    cs = root.find("CoSimulation")
    if cs is None:
        raise LoaderError("the model description has no CoSimulation element")
    return cs.get("modelIdentifier")


@contextlib.contextmanager
def standalone(on=True):
    """Within this context every FMU the build code makes carries its interpreter (``--standalone``)."""
    token = _standalone.set(on)
    try:
        yield
    finally:
        _standalone.reset(token)


def install(fmu, fmi):
    """Put the loader into the FMU at ``fmu`` that pythonfmu (FMI ``fmi``) has just built, in place.

    The Linux library (and the Windows one where mingw-w64 is installed) becomes the compiled loader,
    pythonfmu's library is kept beside it as :data:`INNER`.  Inside :func:`standalone` the FMU also
    carries its interpreter.  Without a C compiler the FMU is left as it is and stderr says so
    (``--standalone`` then raises :class:`LoaderError`).  Returns ``{platform: "loader" | "pythonfmu"}``.
    """
    fmu = pathlib.Path(fmu)
    with zipfile.ZipFile(fmu) as z:
        entries = {i.filename: z.read(i.filename) for i in z.infolist()}
    root = ET.fromstring(entries["modelDescription.xml"])
    ident = _model_identifier(root)
    found = compilers()
    sha = hashlib.sha256(LOADER_C.read_bytes()).hexdigest()
    done = {}
    for system, platform, suffix in (("linux", PLATFORMS[fmi][0], ".so"), ("windows", PLATFORMS[fmi][1], ".dll")):
        lib = f"binaries/{platform}/{ident}{suffix}"
        if lib not in entries:
            continue
        if system not in found:
            done[platform] = "pythonfmu"
            if system == "linux":
                if _standalone.get():
                    raise LoaderError(f"{fmu.name}: --standalone needs a C compiler (cc or gcc; Debian: "
                                      "apt-get install gcc) to build the FMU's loader")
                _say(f"no C compiler (cc or gcc) found: {fmu.name} keeps pythonfmu's own library, which a host "
                     f"that is not Python can load only with libpython preloaded (docs/OTHER-TOOLS.md); "
                     f"install gcc and rebuild")
            continue
        entries[f"binaries/{platform}/{INNER[system]}"] = entries[lib]
        entries[lib] = _compiled(found[system], _config(fmi, system), sha)
        done[platform] = "loader"
    if _standalone.get():
        _add_interpreter(entries, root, PLATFORMS[fmi][0])
    from harness.fmubuild import _write_model_description   # the one writer of a completed FMU
    _write_model_description(fmu, entries, root)
    return done


# -- the standalone interpreter ----------------------------------------------------------------------------
def _stdlib_dirs():
    """(the build interpreter's standard-library folder, its lib-dynload folder)."""
    return pathlib.Path(sysconfig.get_paths()["stdlib"]), pathlib.Path(sysconfig.get_config_var("DESTSHARED"))


class _ImportFinder(modulefinder.ModuleFinder):
    """Every import of the FMU's own code (its bundle, pythonfmu's Python part, the slave), and the imports that
    the standard library's modules run when they are imported (their module-level code, not the imports inside
    their functions: ``pydoc`` imports ``tkinter`` only when asked to show help, and the FMU never asks)."""

    def __init__(self, stdlib, path):
        super().__init__(path=path)
        self._stdlib = stdlib

    def scan_code(self, co, m):
        f = getattr(m, "__file__", None)
        if co is not m.__code__ and f and self._stdlib in pathlib.Path(f).parents:
            return
        super().scan_code(co, m)


def _needed_modules(resources):
    """{module name: file} of the standard-library modules the slave in ``resources`` imports
    (:class:`_ImportFinder`), plus :data:`STARTUP_MODULES` and every module of ``encodings``."""
    stdlib, dynload = _stdlib_dirs()
    slave = (resources / "slavemodule.txt").read_text(encoding="utf-8").splitlines()[0].strip()
    encodings = sorted(p.stem for p in (stdlib / "encodings").glob("*.py") if p.stem != "__init__")
    names = [slave, *STARTUP_MODULES, *(f"encodings.{e}" for e in encodings)]
    script = resources / "_auvbf_imports.py"
    script.write_text("".join(f"import {n}\n" for n in names), encoding="utf-8")
    try:
        finder = _ImportFinder(stdlib, [str(resources), str(stdlib), str(dynload)])
        finder.run_script(str(script))
    finally:
        script.unlink()
    missing = [n for n in (slave, *STARTUP_MODULES) if n not in finder.modules]
    if missing:
        raise LoaderError(f"the standalone build cannot find the modules {missing}")
    out = {}
    for name, mod in finder.modules.items():
        f = getattr(mod, "__file__", None)
        if not f:
            continue                                     # built into libpython
        f = pathlib.Path(f)
        if stdlib in f.parents and "site-packages" not in f.parts:
            out[name] = f
    return out


def _strip(data, tmp, name):
    """``data`` (a shared library) without its symbol tables where ``strip`` is installed."""
    strip = shutil.which("strip")
    if not strip:
        return data
    f = tmp / name
    f.write_bytes(data)
    subprocess.run([strip, "--strip-unneeded", str(f)], check=True, capture_output=True)
    return f.read_bytes()


def _add_interpreter(entries, root, platform):
    """binaries/<platform>/python: libpython, the zipped modules, the extension modules (see module doc)."""
    built = _built_python()
    if built is None:
        raise LoaderError("--standalone needs a Python built with --enable-shared (this one has no shared "
                          "libpython: sysconfig Py_ENABLE_SHARED)")
    lib, _, soname = built
    stdlib, dynload = _stdlib_dirs()
    ver = f"{sys.version_info[0]}{sys.version_info[1]}"
    home = f"binaries/{platform}/{HOME}"
    with tempfile.TemporaryDirectory(prefix="auvbf_standalone_") as tmp:
        tmp = pathlib.Path(tmp)
        res = tmp / "resources"
        for name, data in entries.items():
            if name.startswith("resources/"):
                (tmp / name).parent.mkdir(parents=True, exist_ok=True)
                (tmp / name).write_bytes(data)
        modules = _needed_modules(res)
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
            for name, f in sorted(modules.items()):
                if f.parent == dynload:
                    entries[f"{home}/lib/python{sys.version_info[0]}.{sys.version_info[1]}/lib-dynload/{f.name}"] = \
                        _strip(f.read_bytes(), tmp, f.name)
                    continue
                rel = f.relative_to(stdlib).with_suffix(".pyc")
                pyc = tmp / "pyc" / rel
                py_compile.compile(str(f), cfile=str(pyc), dfile=str(f.relative_to(stdlib)), doraise=True,
                                   invalidation_mode=py_compile.PycInvalidationMode.UNCHECKED_HASH)
                info = zipfile.ZipInfo(rel.as_posix(), date_time=(2026, 1, 1, 0, 0, 0))
                info.compress_type = zipfile.ZIP_DEFLATED
                z.writestr(info, pyc.read_bytes())
        entries[f"{home}/lib/python{ver}.zip"] = buf.getvalue()
        entries[f"{home}/lib/{soname}"] = _strip(pathlib.Path(lib).read_bytes(), tmp, soname)
    root.find("CoSimulation").set("needsExecutionTool", "false")      # it carries its interpreter
