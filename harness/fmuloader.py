"""The project's FMU library: FMUs that every FMI host loads as they are and that never crash it (issues 20, 26).

pythonfmu's shared library calls the Python C API without being linked to libpython, so a host that
is not Python cannot load it (``undefined symbol: _Py_NoneStruct``; PythonFMU issues #202, #184,
#110), and it has two defects that crash or corrupt the host (docs/RELIABILITY.md "The native layer":
a double ``Py_DECREF`` after any Python exception, a use-after-free at exit).  :func:`install` therefore
replaces pythonfmu's library, in an FMU that pythonfmu (or pythonfmu3) has just built, by
``harness/loader/loader.c`` compiled with the machine's C compiler: the whole native layer, one library
per FMU, which finds the process's interpreter or loads libpython itself (the one ``AUVBF_LIBPYTHON``
names, else the one the FMU carries, else the one it was built with, recorded in the library) and calls
the slave object that pythonfmu's Python package defines through the Python C API.  pythonfmu's
library is not kept in the FMU.

The FMU carries the library's sources (``sources/loader.c``, ``sources/loader_config.h`` and the FMI
headers it includes): FMI 3.0 with ``sources/buildDescription.xml`` (they compile into the same bits,
tests/fmus/test_loader.py), FMI 2.0 with the ``SourceFiles`` element of its model description, whose
``generationTool`` also says what the FMU is made of.

``auvbf build --standalone`` (:func:`standalone`) also puts an interpreter into the FMU, under
``binaries/<platform>/python``: libpython (stripped), ``lib/pythonXY.zip`` with compiled copies of
only the standard-library modules that the FMU's code imports (found by :mod:`modulefinder` from the
slave module in ``resources``) and what the interpreter needs at start-up (:data:`STARTUP_MODULES`,
the whole ``encodings`` package: the locale's codec is chosen at run time), and the extension modules
of ``lib-dynload`` among them.  Its model description then says ``needsExecutionTool="false"``.

Windows: where ``x86_64-w64-mingw32-gcc`` is installed the same library is built as the FMU's Windows
DLL (it imports no python DLL: it finds ``python3.dll`` or ``python3X.dll`` in the process, or loads the
one ``AUVBF_LIBPYTHON`` names, or ``python3.dll`` from the DLL search path).  Elsewhere pythonfmu's own
Windows DLL stays (it imports ``python3.dll`` and has pythonfmu's defects) and the build warns on
stderr.  Where there is no C compiler the FMU stays as pythonfmu built it and the build says so.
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

__all__ = ["install", "standalone", "LOADER_C", "PLATFORMS", "LIBPYTHON_ENV", "STARTUP_MODULES", "CFLAGS",
           "LoaderError", "compilers", "binary_kind", "build_from_sources"]

LOADER_C = pathlib.Path(__file__).resolve().parent / "loader" / "loader.c"
#: The environment variable that names the libpython a loader loads when the process has none.
LIBPYTHON_ENV = "AUVBF_LIBPYTHON"
#: Binary folders of each FMI version: (Linux, Windows).
PLATFORMS = {2: ("linux64", "win64"), 3: ("x86_64-linux", "x86_64-windows")}
#: Modules the interpreter imports at start-up or the library's Python part imports (standalone build).
STARTUP_MODULES = ("encodings", "site", "traceback", "importlib", "inspect", "re")
#: The folder under ``binaries/<platform>`` that holds a standalone FMU's interpreter (its home).
HOME = "python"
#: The FMI headers the library includes, per standard (carried in sources/ with it).
HEADERS = {2: ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"),
           3: ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h")}

#: The compiler options of every build of the library (buildDescription.xml states them too).
CFLAGS = ("-std=c99", "-O2", "-Wall", "-Wextra", "-fvisibility=hidden", "-s")
_LINUX_FLAGS = ("-fPIC",)
_LINUX_LIBS = ("-ldl", "-lpthread")
_WINDOWS_FLAGS = ("-static-libgcc",)
_standalone = contextvars.ContextVar("auvbf_standalone", default=False)


class LoaderError(RuntimeError):
    """The library or the standalone interpreter could not be put into the FMU; the message says why."""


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


def _config(fmi):
    """The text of sources/loader_config.h for FMI ``fmi`` (the Linux and the Windows values)."""
    built = _built_python()
    if built:
        lib, home, name = built
    else:                                   # a static interpreter: a host needs AUVBF_LIBPYTHON
        lib, home, name = f"libpython{sys.version_info[0]}.{sys.version_info[1]}.so.1.0", "", ""

    def defs(values):
        return "".join(f"#define {k} {v}\n" for k, v in values.items())
    linux = {"AUVBF_LIBPYTHON_NAME": _c_string(name or lib), "AUVBF_BUILT_LIBPYTHON": _c_string(lib),
             "AUVBF_BUILT_HOME": _c_string(home)}
    windows = {"AUVBF_LIBPYTHON_NAME": _c_string("python3.dll"), "AUVBF_BUILT_LIBPYTHON": _c_string("python3.dll"),
               "AUVBF_BUILT_HOME": _c_string("")}      # found on the DLL search path
    return ("/* The build's settings of loader.c (harness/fmuloader.py): the FMI standard, and the libpython a\n"
            "   host without Python gets (docs/OTHER-TOOLS.md). */\n"
            f"#define AUVBF_FMI {fmi}\n#if defined(_WIN32)\n{defs(windows)}#else\n{defs(linux)}#endif\n")


def _sources(fmi):
    """{file name: bytes} of the library's sources as the FMU carries them in sources/."""
    files = {"loader.c": LOADER_C.read_bytes(), "loader_config.h": _config(fmi).encode("utf-8")}
    for h in HEADERS[fmi]:
        files[h] = (_headers() / h).read_bytes()
    return files


def _compile_command(compiler, src_dir, out):
    """The command that compiles the library in ``src_dir`` (its sources/ folder) into ``out``."""
    windows = "mingw" in pathlib.Path(compiler).name
    return [compiler, *CFLAGS, *(_WINDOWS_FLAGS if windows else _LINUX_FLAGS), "-shared", f"-I{src_dir}",
            "loader.c", "-o", str(out), *(() if windows else _LINUX_LIBS)]


def build_from_sources(compiler, src_dir, out):
    """Compile the library from a sources/ folder (``src_dir``) into ``out``, as buildDescription.xml says."""
    cmd = _compile_command(compiler, pathlib.Path(src_dir).resolve(), pathlib.Path(out).resolve())
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=src_dir)
    if p.returncode != 0:
        raise LoaderError(f"{' '.join(cmd)} failed:\n{p.stderr}")
    return pathlib.Path(out)


@functools.lru_cache(maxsize=16)
def _compiled(compiler, fmi, source_sha):
    """The library compiled by ``compiler`` for FMI ``fmi`` from :func:`_sources` (cached by its inputs)."""
    windows = "mingw" in pathlib.Path(compiler).name
    with tempfile.TemporaryDirectory(prefix="auvbf_loader_") as tmp:
        src = pathlib.Path(tmp) / "sources"
        src.mkdir()
        for name, data in _sources(fmi).items():
            (src / name).write_bytes(data)
        out = pathlib.Path(tmp) / ("loader.dll" if windows else "loader.so")
        return build_from_sources(compiler, src, out).read_bytes()


def binary_kind(data):
    """What a binary of an FMU is: "auvbf" (this library), "pythonfmu" (pythonfmu's own) or "unknown"."""
    if b"_auvbf_bridge" in data:
        return "auvbf"
    if b"PySlaveInstance" in data or b"pythonfmu" in data.lower():
        return "pythonfmu"
    return "unknown"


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


def _build_description(ident, fmi):
    """sources/buildDescription.xml (FMI 3.0): how sources/ compiles into binaries/<platform>/<ident>."""
    root = ET.Element("fmiBuildDescription", fmiVersion="3.0")
    bc = ET.SubElement(root, "BuildConfiguration", modelIdentifier=ident,
                       description="The FMU's whole native layer (harness/loader/loader.c of auvbf): "
                                   "the FMI 3.0 functions calling the Python slave in resources/")
    fs = ET.SubElement(bc, "SourceFileSet", language="C99", compilerOptions=" ".join(CFLAGS + _LINUX_FLAGS))
    ET.SubElement(fs, "SourceFile", name="loader.c")
    ET.SubElement(fs, "IncludeDirectory", name=".")
    for lib in ("dl", "pthread"):
        ET.SubElement(bc, "Library", name=lib, description="Linux only")
    ET.indent(root)
    head = ("<!-- Compiled with: cc " + " ".join(CFLAGS + _LINUX_FLAGS) + " -shared -I. "
            f"loader.c -o {ident}.so -ldl -lpthread (in this folder); Windows: x86_64-w64-mingw32-gcc, "
            + " ".join(CFLAGS + _WINDOWS_FLAGS) + " instead of -fPIC and the libraries -->\n")
    return (b'<?xml version="1.0" encoding="UTF-8"?>\n' + head.encode("utf-8")
            + ET.tostring(root, encoding="UTF-8"))


def install(fmu, fmi):
    """Put the project's library into the FMU at ``fmu`` that pythonfmu (FMI ``fmi``) has just built, in place.

    The Linux library (and the Windows one where mingw-w64 is installed) becomes the compiled
    ``loader.c``; pythonfmu's libraries and sources are removed, the library's sources are added
    (module doc).  Inside :func:`standalone` the FMU also carries its interpreter.  Without a C
    compiler the FMU is left as it is and stderr says so (``--standalone`` then raises
    :class:`LoaderError`); a Windows binary that stays pythonfmu's is said on stderr too.
    Returns ``{platform: "auvbf" | "pythonfmu"}``.
    """
    fmu = pathlib.Path(fmu)
    with zipfile.ZipFile(fmu) as z:
        entries = {i.filename: z.read(i.filename) for i in z.infolist()}
    root = ET.fromstring(entries["modelDescription.xml"])
    ident = _model_identifier(root)
    found = compilers()
    sha = hashlib.sha256(LOADER_C.read_bytes() + _config(fmi).encode("utf-8")).hexdigest()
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
                                      "apt-get install gcc) to build the FMU's library")
                _say(f"no C compiler (cc or gcc) found: {fmu.name} keeps pythonfmu's own library, which a host "
                     f"that is not Python can load only with libpython preloaded and which crashes the host "
                     f"after a Python exception (docs/OTHER-TOOLS.md); install gcc and rebuild")
            else:
                _say(f"warning: {fmu.name}: the Windows binary {lib} is pythonfmu's own DLL, not the project's "
                     f"library: it imports python3.dll and has pythonfmu's defects (docs/OTHER-TOOLS.md, "
                     f"'Windows'); install mingw-w64 (Debian: gcc-mingw-w64-x86-64) and rebuild")
            continue
        entries[lib] = _compiled(found[system], fmi, sha)
        done[platform] = "auvbf"
    if done.get(PLATFORMS[fmi][0]) == "auvbf":
        for name in [n for n in entries if n.startswith("sources/")
                     or n.rsplit("/", 1)[-1] in ("libpythonfmu-export.so", "pythonfmu-export.dll")]:
            del entries[name]
        for name, data in _sources(fmi).items():
            entries[f"sources/{name}"] = data
        if fmi == 3:
            entries["sources/buildDescription.xml"] = _build_description(ident, fmi)
        else:
            _source_files2(root)
        _generation_tool(root, done, fmi)
    if _standalone.get():
        _add_interpreter(entries, root, PLATFORMS[fmi][0])
    from harness.catalogue import write_model_description   # the one writer of a completed FMU
    write_model_description(fmu, entries, root)
    return done


def _source_files2(root):
    """FMI 2.0: the CoSimulation element lists sources/loader.c (SourceFiles, the 2.0 way of saying it)."""
    cs = root.find("CoSimulation")
    for old in cs.findall("SourceFiles"):
        cs.remove(old)
    ET.SubElement(ET.SubElement(cs, "SourceFiles"), "File", name="loader.c")


def _generation_tool(root, done, fmi):
    """generationTool: pythonfmu's Python part, the project's library, and what the Windows binary is."""
    gen = root.get("generationTool", "")
    if "auvbf" in gen:
        return
    win = PLATFORMS[fmi][1]
    windows = {"auvbf": "the same for Windows", "pythonfmu": "Windows binary: pythonfmu's own DLL"}.get(
        done.get(win), "no Windows binary")
    root.set("generationTool", f"{gen} slave classes; native layer: auvbf harness/loader/loader.c ({windows})")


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
