"""FMUs that every FMI host loads as they are: the project's loader and ``auvbf build --standalone`` (issue 20).

The library a host loads (``binaries/<platform>/<modelIdentifier>``) is the project's own
(harness/loader/loader.c, built by harness/fmuloader.py: the whole native layer, issue 26); pythonfmu's
library is not in the FMU.  Shown here, with FMUs built by the project's build code:

* the C host (tests/fmus/c_host/host.c) under ``env -i``: plant and controller in one process, the
  ``slope-real`` closed loop bit for bit equal to the plain loop :func:`harness.engines.sampled.run_sampled`
  (bit-identical to the master), FMI 2.0 and FMI 3.0;
* the standalone FMUs with the Python installation hidden (an empty folder bound over
  ``sys.base_prefix`` in a mount namespace): the same bits; the normal FMUs there fail cleanly, naming
  the library they could not load;
* a missing libpython: ``fmi*Instantiate*`` returns NULL with the loader's message;
* 100 load-instantiate-free-unload cycles in one process (tests/fmus/c_host/cycles.c): no crash, RSS
  growth below :data:`CYCLE_GROWTH_BOUND_KIB`;
* the FMI 3.0 FMU's sources/ (buildDescription.xml) and the FMI 2.0 FMU's (SourceFiles) compiled with cc
  give the library's bits, and the rebuilt FMU runs slope-real bit for bit;
* Python hosts (fmpy, libcosimpy, the fmu-manipulation-toolbox container, fmpy.ssp): one libpython in
  the process, the host's own, even with standalone FMUs;
* ``fmpy validate`` clean for both kinds, sizes and build times in benchmarks/loader_sizes.py.
"""
import os
import pathlib
import shutil
import subprocess
import sys
import textwrap
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from harness import fmuloader
from harness.fmubuild import CONTROLLER_FMU, PLANT_FMU, build, is_current
from harness.outputs.results import read_csv
from harness.engines.sampled import RESULT_COLUMNS, run_sampled
from harness.scenario import load_scenario
from tests.fmus.test_other_tools import _host_config, _run_host, c_host  # noqa: F401  (c_host: a fixture)

C_HOST_DIR = pathlib.Path(__file__).resolve().parent / "c_host"
SCENARIO = "slope-real"            # thrusters, 20 Hz (step 0.05 s)
T_END = 220.0                      # s: the whole scenario (its t_end)
#: Bound of the RSS growth from cycle 1 to cycle 100 (measured 2.9 MiB for FMI 2.0: ~30 KiB a cycle, the
#: same as pythonfmu's own library with libpython preloaded; benchmarks/loader_cycles.py).
CYCLE_GROWTH_BOUND_KIB = 8 * 1024
CYCLES = 100


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    """{(fmi, "normal" | "standalone"): folder with the plant and the adaptive controller} (build code)."""
    out = {}
    for fmi in (2, 3):
        for kind in ("normal", "standalone"):
            d = tmp_path_factory.mktemp(f"fmi{fmi}_{kind}")
            with fmuloader.standalone(kind == "standalone"):
                build("plant", d, fmi)
                build("controller", d, fmi)
            out[fmi, kind] = d
    return out


@pytest.fixture(scope="module")
def reference():
    """The slope-real loop without FMI, Gauss-Seidel (harness/engines/sampled.py; the master's computation)."""
    sc = load_scenario(SCENARIO)
    assert sc.t_end == T_END
    return sc, run_sampled(sc, sc.step_s, "gauss-seidel", t_end=T_END).columns


def _libdir(fmi):
    return fmuloader.PLATFORMS[fmi][0]


def _assert_loop_equal(out_csv, ref):
    got = read_csv(out_csv)
    assert len(got["time"]) == len(ref["time"])
    for k in RESULT_COLUMNS:
        np.testing.assert_array_equal(got[k], ref[k], err_msg=k)


def _config(fmus, key, work, reference):
    sc, ref = reference
    return _host_config(fmus[key], work, sc, len(ref["time"]) - 1, "gauss-seidel", step=sc.step_s, fmi=key[0])


# -- what the build puts into the FMU ---------------------------------------------------------------------
@pytest.mark.parametrize("fmi", [2, 3])
def test_the_library_a_host_loads_is_the_projects_and_pythonfmus_is_gone(fmi, fmus):
    """Linux: loader.c compiled, no pythonfmu library or CMake sources left; Windows: the same library where
    mingw-w64 is installed, else pythonfmu's DLL as it is (never dropped); the model description says which."""
    import pythonfmu
    import pythonfmu3
    pkg = pathlib.Path((pythonfmu if fmi == 2 else pythonfmu3).__file__).parent / "resources" / "binaries"
    linux, windows = fmuloader.PLATFORMS[fmi]
    with zipfile.ZipFile(fmus[fmi, "normal"] / PLANT_FMU) as z:
        names = set(z.namelist())
        lib = z.read(f"binaries/{linux}/AUVPlant.so")
        assert fmuloader.binary_kind(lib) == "auvbf" and b"Py_IsInitialized" in lib
        assert not any("pythonfmu-export" in n or n.endswith("CMakeLists.txt") for n in names), names
        assert {"sources/loader.c", "sources/loader_config.h"} <= names
        assert ("sources/buildDescription.xml" in names) is (fmi == 3)
        dll = z.read(f"binaries/{windows}/AUVPlant.dll")
        md = z.read("modelDescription.xml").decode()
        if "windows" in fmuloader.compilers():                       # mingw-w64: the same library for Windows
            assert dll[:2] == b"MZ" and fmuloader.binary_kind(dll) == "auvbf"
            assert "native layer: auvbf harness/loader/loader.c (the same for Windows)" in md
        else:                                                          # pythonfmu's DLL as it is
            assert dll == (pkg / windows / "pythonfmu-export.dll").read_bytes()
            assert "(Windows binary: pythonfmu's own DLL)" in md
    assert not any("/python/" in n for n in names)                   # the normal build carries no interpreter
    assert is_current(fmus[fmi, "normal"] / PLANT_FMU, "plant", fmi)
    if fmi == 2:
        assert '<SourceFiles>' in md and '<File name="loader.c" />' in md


def test_an_fmu_with_another_library_is_not_current(fmus, tmp_path):
    """An FMU built before issue 26 (or from another loader.c) is rebuilt by ensure_built, and the CLI warns."""
    src = fmus[2, "normal"] / PLANT_FMU
    for case, edit in (("other", lambda n, d: d + b"\n/* edited */\n" if n == "sources/loader.c" else d),
                       ("none", lambda n, d: None if n.startswith("sources/") else d)):
        f = tmp_path / case / PLANT_FMU
        f.parent.mkdir()
        with zipfile.ZipFile(src) as z, zipfile.ZipFile(f, "w") as out:
            for info in z.infolist():
                data = edit(info.filename, z.read(info.filename))
                if data is not None:
                    out.writestr(info, data)
        assert not is_current(f, "plant"), case
    assert is_current(src, "plant")


def _pe_exports(objdump, data, tmp_path):
    f = tmp_path / "x.dll"
    f.write_bytes(data)
    text = subprocess.run([objdump, "-p", str(f)], capture_output=True, text=True, check=True).stdout
    table = text.split("[Ordinal/Name Pointer] Table")[1].split("\n\n")[0]
    return {line.split()[-1] for line in table.splitlines() if line.strip().startswith("[")}


@pytest.mark.parametrize("fmi", [2, 3])
def test_the_windows_library_exports_what_pythonfmus_dll_exports_and_imports_no_python(fmi, fmus, tmp_path):
    """Static checks only (objdump -p): nothing runs a Windows binary here (no Windows, no Windows Python)."""
    import pythonfmu
    import pythonfmu3
    objdump = shutil.which("x86_64-w64-mingw32-objdump")
    if "windows" not in fmuloader.compilers() or objdump is None:
        pytest.skip("mingw-w64 is not installed (apt-get install gcc-mingw-w64-x86-64; .ci/run installs it as "
                    "root): pythonfmu's DLL is kept and the build warns")
    windows = fmuloader.PLATFORMS[fmi][1]
    pkg = pathlib.Path((pythonfmu if fmi == 2 else pythonfmu3).__file__).parent / "resources" / "binaries"
    with zipfile.ZipFile(fmus[fmi, "normal"] / PLANT_FMU) as z:
        ours = z.read(f"binaries/{windows}/AUVPlant.dll")
    theirs = (pkg / windows / "pythonfmu-export.dll").read_bytes()
    assert _pe_exports(objdump, ours, tmp_path) >= {n for n in _pe_exports(objdump, theirs, tmp_path)
                                                    if n.startswith("fmi")}
    f = tmp_path / "ours.dll"
    f.write_bytes(ours)
    imports = subprocess.run([objdump, "-p", str(f)], capture_output=True, text=True).stdout
    dlls = sorted(line.split(":")[1].strip() for line in imports.splitlines() if "DLL Name" in line)
    assert not any(d.lower().startswith("python") for d in dlls), dlls     # python3.dll is loaded at run time
    assert dlls == ["KERNEL32.dll", "msvcrt.dll"]


@pytest.mark.parametrize("compiler", ["linux", "windows"])
@pytest.mark.parametrize("fmi", [2, 3])
def test_the_loader_is_clean_c99(fmi, compiler, tmp_path):
    """-std=c99 -Wall -Wextra -pedantic -Werror, for both standards, with gcc and (where installed) mingw-w64."""
    found = fmuloader.compilers()
    if compiler not in found:
        pytest.skip(f"no {compiler} C compiler here (Windows: apt-get install gcc-mingw-w64-x86-64)")
    cfg = tmp_path / "loader_config.h"
    cfg.write_text(fmuloader._config(fmi))
    p = subprocess.run([found[compiler], "-std=c99", "-Wall", "-Wextra", "-pedantic", "-Werror", "-O2", "-c",
                        f"-I{fmuloader._headers()}", "-include", str(cfg), str(fmuloader.LOADER_C),
                        "-o", str(tmp_path / "loader.o")], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr


@pytest.mark.parametrize("fmi", [2, 3])
def test_the_fmus_sources_compile_into_the_same_library(fmi, fmus, reference, c_host, tmp_path):
    """sources/ as a tool that builds from source uses it (FMI 3.0: buildDescription.xml; cc, no project code):
    the same bits as the shipped binary, and the FMU rebuilt with them runs slope-real bit for bit."""
    import xml.etree.ElementTree as ET
    cc = fmuloader.compilers()["linux"]
    for name in (PLANT_FMU, CONTROLLER_FMU):
        work = tmp_path / name
        with zipfile.ZipFile(fmus[fmi, "normal"] / name) as z:
            z.extractall(work)
        ident = read_model_description(str(fmus[fmi, "normal"] / name)).coSimulation.modelIdentifier
        src = work / "sources"
        if fmi == 3:
            bc = ET.parse(src / "buildDescription.xml").getroot().find("BuildConfiguration")
            assert bc.get("modelIdentifier") == ident
            fs = bc.find("SourceFileSet")
            files = [f.get("name") for f in fs.findall("SourceFile")]
            options = fs.get("compilerOptions").split()
            libs = [f"-l{lib.get('name')}" for lib in bc.findall("Library")]
        else:
            files, options, libs = ["loader.c"], list(fmuloader.CFLAGS) + ["-fPIC"], ["-ldl", "-lpthread"]
        out = tmp_path / f"{ident}.so"
        include = [f"-I{d.get('name')}" for d in fs.findall("IncludeDirectory")] if fmi == 3 else ["-I."]
        p = subprocess.run([cc, *options, "-shared", *include, *files, "-o", str(out), *libs], cwd=src,
                           capture_output=True, text=True)
        assert p.returncode == 0, p.stderr
        shipped = work / "binaries" / _libdir(fmi) / f"{ident}.so"
        assert out.read_bytes() == shipped.read_bytes(), name
        shutil.copyfile(out, shipped)
    rebuilt = tmp_path / "rebuilt"
    rebuilt.mkdir()
    for name in (PLANT_FMU, CONTROLLER_FMU):
        shutil.make_archive(str(rebuilt / name), "zip", tmp_path / name)
        (rebuilt / f"{name}.zip").rename(rebuilt / name)
    sc, ref = reference
    cfg = _host_config(rebuilt, tmp_path / "run", sc, len(ref["time"]) - 1, "gauss-seidel", step=sc.step_s, fmi=fmi)
    p = _run_host(c_host, cfg, tmp_path / "out.csv", {})
    assert p.returncode == 0, p.stderr
    _assert_loop_equal(tmp_path / "out.csv", ref)


def test_standalone_fmus_carry_an_interpreter_and_validate(fmus):
    """libpython, the zipped standard-library modules, their extension modules; needsExecutionTool false."""
    for fmi in (2, 3):
        for kind in ("normal", "standalone"):
            for name in (PLANT_FMU, CONTROLLER_FMU):
                f = fmus[fmi, kind] / name
                assert validate_fmu(str(f)) == [], f
                assert read_model_description(str(f)).coSimulation.needsExecutionTool is (kind == "normal")
        with zipfile.ZipFile(fmus[fmi, "standalone"] / PLANT_FMU) as z:
            home = f"binaries/{_libdir(fmi)}/{fmuloader.HOME}/lib"
            names = set(z.namelist())
            ver = f"{sys.version_info[0]}{sys.version_info[1]}"
            assert {f"{home}/{pathlib.Path(fmuloader._built_python()[0]).name}", f"{home}/python{ver}.zip"} <= names
            import io
            modules = set(zipfile.ZipFile(io.BytesIO(z.read(f"{home}/python{ver}.zip"))).namelist())
        assert {"encodings/__init__.pyc", "encodings/utf_8.pyc", "json/__init__.pyc", "dataclasses.pyc"} <= modules
        assert not {"tkinter/__init__.pyc", "unittest/__init__.pyc", "pydoc.pyc"} & modules   # only what it imports


# -- a host that is not Python ----------------------------------------------------------------------------
@pytest.mark.parametrize("fmi", [2, 3])
def test_c_host_with_an_empty_environment_runs_slope_real_bit_for_bit(fmi, fmus, reference, c_host, tmp_path):
    """env -i: no LD_PRELOAD, PYTHONHOME or PATH; the loader loads the libpython the FMUs were built with."""
    cfg = _config(fmus, (fmi, "normal"), tmp_path, reference)
    p = _run_host(c_host, cfg, tmp_path / "out.csv", {})
    assert p.returncode == 0, p.stderr
    assert p.stderr.strip().splitlines()[-1].endswith("instances freed"), p.stderr
    _assert_loop_equal(tmp_path / "out.csv", reference[1])


def _hidden_python(tmp_path):
    """argv prefix that runs a command in a mount namespace where sys.base_prefix is an empty folder."""
    if os.geteuid() != 0:
        pytest.skip("hiding the Python installation needs root (unshare -m, mount --bind)")
    if shutil.which("unshare") is None:
        pytest.skip("hiding the Python installation needs unshare (util-linux)")
    probe = subprocess.run(["unshare", "-m", "true"], capture_output=True, text=True)
    if probe.returncode != 0:
        pytest.skip(f"unshare -m is refused here: {probe.stderr.strip()}")
    empty = tmp_path / "empty"
    empty.mkdir()
    script = 'mount --bind "$1" "$2" && [ -z "$(ls -A "$2")" ] && shift 2 && exec env -i "$@"'
    return ["unshare", "-m", "sh", "-c", script, "sh", str(empty), sys.base_prefix]


@pytest.mark.parametrize("fmi", [2, 3])
def test_standalone_fmus_run_slope_real_bit_for_bit_with_python_hidden(fmi, fmus, reference, c_host, tmp_path):
    """The Python installation (sys.base_prefix, where the venv's python lives too) is an empty folder."""
    hide = _hidden_python(tmp_path)
    cfg = _config(fmus, (fmi, "standalone"), tmp_path, reference)
    p = subprocess.run([*hide, str(c_host), str(cfg), str(tmp_path / "out.csv")], capture_output=True, text=True,
                       timeout=600)
    assert p.returncode == 0, p.stderr
    _assert_loop_equal(tmp_path / "out.csv", reference[1])
    # the normal FMUs there: the libpython they were built with is gone, and they say so
    (tmp_path / "n").mkdir()
    cfg = _config(fmus, (fmi, "normal"), tmp_path / "n", reference)
    p = subprocess.run([*hide, str(c_host), str(cfg), str(tmp_path / "n" / "out.csv")], capture_output=True,
                       text=True, timeout=60)
    lib = fmuloader._built_python()[0]
    assert p.returncode == 1, p.stderr
    assert f"auvbf loader: cannot load the Python runtime {lib} (the FMU was built with): {lib}: cannot open " \
           "shared object file" in p.stderr, p.stderr
    assert "Instantiate" in p.stderr.strip().splitlines()[-1]


@pytest.mark.parametrize("fmi", [2, 3])
def test_a_missing_libpython_is_reported_and_instantiate_returns_null(fmi, fmus, reference, c_host, tmp_path):
    cfg = _config(fmus, (fmi, "normal"), tmp_path, reference)
    bad = tmp_path / "no" / "libpython3.so"
    p = _run_host(c_host, cfg, tmp_path / "out.csv", {fmuloader.LIBPYTHON_ENV: bad})
    assert p.returncode == 1, p.stderr
    assert f"cannot load the Python runtime {bad} (named by AUVBF_LIBPYTHON): {bad}: cannot open shared object " \
           "file: No such file or directory" in p.stderr, p.stderr
    last = p.stderr.strip().splitlines()[-1]
    assert last.startswith("host: fmi") and "Instantiate" in last and "failed for plant" in last


# -- unloading ---------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def cycles_exe(tmp_path_factory):
    gcc = shutil.which("gcc")
    assert gcc is not None, "the cycle test needs gcc on PATH (Debian: apt-get install gcc)"
    exe = tmp_path_factory.mktemp("cycles") / "cycles"
    p = subprocess.run([gcc, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", f"-I{fmuloader._headers()}",
                        str(C_HOST_DIR / "cycles.c"), "-ldl", "-o", str(exe)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return exe


def run_cycles(exe, fmu, work, fmi, n, steps=10, env=None):
    """RSS (KiB) after each of ``n`` load-instantiate-step-free-unload cycles of ``fmu``."""
    with zipfile.ZipFile(fmu) as z:
        z.extractall(work)
    md = read_model_description(str(fmu))
    ident = md.coSimulation.modelIdentifier
    p = subprocess.run(["env", "-i", *(f"{k}={v}" for k, v in (env or {}).items()), str(exe), str(work), ident,
                        md.guid, str(fmi), str(n), str(steps)], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    rss = [int(line.split()[1]) for line in p.stdout.split("\n") if line]
    assert len(rss) == n
    return rss


@pytest.mark.parametrize("fmi", [2, 3])
def test_100_load_instantiate_free_cycles_stay_bounded(fmi, fmus, cycles_exe, tmp_path):
    """A host that dlcloses the library after each use: no crash, RSS growth below the bound, one interpreter
    (started by the first cycle, never finalized; each later load of the library finds it running)."""
    rss = run_cycles(cycles_exe, fmus[fmi, "normal"] / PLANT_FMU, tmp_path / "u", fmi, CYCLES)
    assert rss[-1] - rss[0] < CYCLE_GROWTH_BOUND_KIB, rss


# -- Python hosts --------------------------------------------------------------------------------------------
def test_python_hosts_keep_their_one_interpreter(fmus, tmp_path):
    """fmpy (FMI 2.0 and 3.0, normal and standalone FMUs), libcosim, the container and fmpy.ssp in one Python
    process: the only libpython mapped is the host's own (the standalone FMUs' libpython is not loaded)."""
    script = textwrap.dedent(f"""
        import pathlib, sysconfig
        from fmpy import simulate_fmu
        from harness.export import build_container, export_osp, export_ssp, run_libcosim, run_ssp_fmpy
        from harness.scenario import load_scenario
        d2, s2, d3, s3 = (pathlib.Path(p) for p in {[str(fmus[k]) for k in
                                                      ((2, "normal"), (2, "standalone"), (3, "normal"),
                                                       (3, "standalone"))]!r})
        for d in (d2, s2, d3, s3):
            for f in sorted(d.glob("*.fmu")):
                r = simulate_fmu(str(f), stop_time=0.1, output_interval=0.05)
                assert len(r) == 3, f
        sc = load_scenario("slope")
        work = pathlib.Path({str(tmp_path)!r})
        run_libcosim(export_osp(sc, work / "osp", d2, 0.01), 0.1)
        run_ssp_fmpy(export_ssp(sc, work / "x.ssp", s2, 0.01), 0.1, 0.01)
        simulate_fmu(str(build_container(sc, work / "c.fmu", s2, 0.01)), stop_time=0.1, output_interval=0.01)
        paths = {{line.split(None, 5)[5].strip() for line in open("/proc/self/maps") if len(line.split()) > 5}}
        maps = {{p for p in paths if pathlib.Path(p.split(" (deleted)")[0]).name.startswith("libpython3")}}
        print(sorted(maps))
        own = pathlib.Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("INSTSONAME")
        assert maps == {{str(own)}}, maps
    """)
    p = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=600,
                       cwd=pathlib.Path(__file__).resolve().parents[2])
    assert p.returncode == 0, p.stdout + p.stderr


# -- the build without a compiler, and the command line -----------------------------------------------------
def test_a_build_without_a_c_compiler_says_so_and_ships_pythonfmus_library(tmp_path, monkeypatch, capsys):
    """The one case where pythonfmu's library stays (and the build says what it means for a host)."""
    import pythonfmu
    (tmp_path / "bin").mkdir()
    monkeypatch.setenv("PATH", str(tmp_path / "bin"))            # no cc, gcc or mingw-w64 on it
    monkeypatch.delenv("CC", raising=False)
    f = build("plant", tmp_path / "d")
    err = capsys.readouterr().err
    assert "no C compiler (cc or gcc) found: AUVPlant.fmu keeps pythonfmu's own library" in err
    assert ("warning: AUVPlant.fmu: the Windows binary binaries/win64/AUVPlant.dll is pythonfmu's own DLL, not the "
            "project's library: it imports python3.dll") in err
    pkg = pathlib.Path(pythonfmu.__file__).parent / "resources" / "binaries"
    with zipfile.ZipFile(f) as z:
        assert z.read("binaries/linux64/AUVPlant.so") == (pkg / "linux64" / "libpythonfmu-export.so").read_bytes()
        assert z.read("binaries/win64/AUVPlant.dll") == (pkg / "win64" / "pythonfmu-export.dll").read_bytes()
        assert not any("sources/loader" in n for n in z.namelist())
    assert validate_fmu(str(f)) == [] and is_current(f, "plant")
    with fmuloader.standalone(), pytest.raises(fmuloader.LoaderError, match="--standalone needs a C compiler"):
        build("plant", tmp_path / "s")


def test_auvbf_build_standalone_states_each_size(tmp_path, capsys):
    from harness.cli import main
    from harness.fmubuild import FMU_KINDS
    assert main(["build", "--standalone", "--out", str(tmp_path)]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == len(FMU_KINDS)
    for line, name in zip(lines, FMU_KINDS.values()):
        size = (tmp_path / name).stat().st_size / 1e6
        assert line == f"built {tmp_path / name} (FMI 2.0, standalone, {size:.1f} MB)"
        assert read_model_description(str(tmp_path / name)).coSimulation.needsExecutionTool is False
