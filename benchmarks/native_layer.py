"""The FMUs' native layer, before and after issue 26: size, cost of one FMI call, what is left to maintain.

    python benchmarks/native_layer.py [--out FILE.json] [--calls 20000] [--repeat 3] [--cpu N]

Side by side in one process, pinned to one CPU, thread CPU time (``time.thread_time``):

* **after**: the 6-DOF plant FMU as built (its library the project's harness/loader/loader.c);
* **before**: the same FMU with pythonfmu's own library (``libpythonfmu-export.so`` of the installed
  pythonfmu) as its binary.

For each: ``--calls`` times fmi2SetReal of the plant's inputs, fmi2DoStep of 0.05 s, fmi2GetReal of its
outputs, through the master's ctypes bindings (harness.engines.fmi2._FMI2Calls, the loop's own calls),
best of ``--repeat``; then the slave's own set_real / do_step / get_real called the same number of
times in Python on a slave object of the same class (what the call reaches): the difference is what
one FMI call adds.  Also the sizes of the Linux libraries and the lines of native code each needs.
"""
import pathlib
import sys
import tempfile
import time
import zipfile

from _common import base_parser, machine, pin_one_core, table, write_json

CLOCK = time.thread_time
H = 0.05


def _instance(unzip, md):
    from fmpy.fmi2 import FMU2Slave
    from harness.engines.fmi2 import _callbacks
    log = []
    f = FMU2Slave(guid=md.guid, unzipDirectory=str(unzip), modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="plant")
    f.instantiate(callbacks=_callbacks(log), loggingOn=True)
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    return f


def _time_fmi(unzip, md, n):
    from harness.engines.fmi2 import _FMI2Calls
    f = _instance(unzip, md)
    calls = _FMI2Calls(f)
    ins = [v.valueReference for v in md.modelVariables if v.causality == "input"]
    outs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
    set_b, get_b = _FMI2Calls.batch(ins), _FMI2Calls.batch(outs)
    calls.get_real(get_b[0], get_b[2], get_b[1])
    t = [CLOCK()]
    for _ in range(n):
        calls.set_real(set_b[0], set_b[2], set_b[1])
    t.append(CLOCK())
    for k in range(n):
        calls.do_step(k * H, H, 1)
    t.append(CLOCK())
    for _ in range(n):
        calls.get_real(get_b[0], get_b[2], get_b[1])
    t.append(CLOCK())
    f.terminate()
    f.freeInstance()
    return {"set": (t[1] - t[0]) / n, "step": (t[2] - t[1]) / n, "get": (t[3] - t[2]) / n}


def _time_slave(md, n):
    from harness.engines.system import slave_class
    s = slave_class("plant6dof")(instance_name="plant")
    s.enter_initialization_mode()
    s.exit_initialization_mode()
    ins = [v.valueReference for v in md.modelVariables if v.causality == "input"]
    outs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
    zeros = [0.0] * len(ins)
    t = [CLOCK()]
    for _ in range(n):
        s.set_real(ins, zeros)
    t.append(CLOCK())
    for k in range(n):
        s.do_step(k * H, H)
    t.append(CLOCK())
    for _ in range(n):
        s.get_real(outs)
    t.append(CLOCK())
    return {"set": (t[1] - t[0]) / n, "step": (t[2] - t[1]) / n, "get": (t[3] - t[2]) / n}


def _lines(path):
    return sum(1 for _ in open(path, encoding="utf-8", errors="replace"))


def main(argv=None):
    ap = base_parser(__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=20000)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    cpu = pin_one_core(args.cpu)
    import pythonfmu
    import pythonfmu3
    from fmpy import read_model_description
    from harness.fmubuild import build
    from harness.fmuloader import LOADER_C
    fmu = build("plant6dof", tempfile.mkdtemp(prefix="auvbf_native_"))
    md = read_model_description(str(fmu))
    ident = md.coSimulation.modelIdentifier
    theirs = (pathlib.Path(pythonfmu.__file__).parent / "resources" / "binaries" / "linux64"
              / "libpythonfmu-export.so").read_bytes()
    with tempfile.TemporaryDirectory(prefix="auvbf_native_") as tmp:
        dirs = {}
        for label in ("after", "before"):
            d = pathlib.Path(tmp) / label
            with zipfile.ZipFile(fmu) as z:
                z.extractall(d)
            if label == "before":
                (d / "binaries" / "linux64" / f"{ident}.so").write_bytes(theirs)
            dirs[label] = d
        ours = (dirs["after"] / "binaries" / "linux64" / f"{ident}.so").read_bytes()
        runs = {label: [] for label in dirs}
        slave = []
        for _ in range(args.repeat):
            for label, d in dirs.items():
                runs[label].append(_time_fmi(d, md, args.calls))
            slave.append(_time_slave(md, args.calls))
    best = {label: {k: min(r[k] for r in rs) for k in ("set", "step", "get")} for label, rs in runs.items()}
    best_slave = {k: min(r[k] for r in slave) for k in ("set", "step", "get")}
    added = {label: {k: b[k] - best_slave[k] for k in b} for label, b in best.items()}
    rows = [(f"fmi2{name}", f"{best_slave[k] * 1e6:.2f}", f"{best['before'][k] * 1e6:.2f}",
             f"{best['after'][k] * 1e6:.2f}", f"{added['before'][k] * 1e6:.2f}", f"{added['after'][k] * 1e6:.2f}")
            for k, name in (("set", "SetReal"), ("step", "DoStep"), ("get", "GetReal"))]
    table(f"One FMI call of the 6-DOF plant FMU, best of {args.repeat} x {args.calls} (one core, thread CPU time)",
          ["call", "slave method in Python (us)", "before: pythonfmu (us)", "after: loader.c (us)",
           "added, before (us)", "added, after (us)"], rows)
    src = pathlib.Path(pythonfmu3.__file__).parent / "pythonfmu-export" / "src"
    cpp = sorted(p for p in src.rglob("*") if p.suffix in (".cpp", ".hpp"))
    sizes = [("Linux library (bytes)", f"{len(theirs)} (pythonfmu's; the issue-20 loader beside it)", f"{len(ours)}"),
             ("native source lines", f"{sum(_lines(p) for p in cpp)} C++ (pythonfmu3's {len(cpp)} files; "
              "pythonfmu 0.7.0 ships none)", f"{_lines(LOADER_C)} C99 (one file)"),
             ("links", "libstdc++, libgcc_s, libc; libpython expected global in the process", "libc, libdl, libpthread")]
    table("Size and upkeep", ["", "before", "after"], sizes)
    write_json(args.out, {"machine": machine(cpu), "calls": args.calls, "repeat": args.repeat, "clock": "thread_time",
                          "fmu_s_per_call": runs, "slave_s_per_call": slave, "added_s_per_call": added,
                          "library_bytes": {"before_pythonfmu": len(theirs), "after": len(ours)},
                          "loader_c_lines": _lines(LOADER_C), "pythonfmu3_cpp_lines": sum(_lines(p) for p in cpp)})


if __name__ == "__main__":
    sys.exit(main())
