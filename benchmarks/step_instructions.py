"""Instructions per macro step of a scenario through its FMUs, counted by valgrind (callgrind): a load-free measure.

    python benchmarks/step_instructions.py [--before REV] [--scenario slope-6dof] [--steps 100 900]
                                           [--fmus DIR] [--parts] [--out FILE.json]

The machine this project is measured on is shared (docs/PERFORMANCE.md section 8): CPU time moves by tens of
per cent with the other work, while the number of instructions a step executes does not.  Each tree (this one,
and with ``--before`` the sources of that revision, extracted with ``git archive``, their FMUs built by their own
build) runs ``harness.engines.cosim.run_cosim`` under ``valgrind --tool=callgrind --instr-atstart=no``; its
``step_finished`` hook switches the instrumentation on after step N0 and off after step N1 (through a
three-line C library built here with ``cc`` against valgrind's ``callgrind.h``), so only the stepping loop of
those steps is counted: the master, ctypes, the FMUs' native layer and the three slaves.  Printed: the
instructions (Ir) per macro step.  Repeats of one tree differ by about 0.3 % (tempfile names, hash seeds).
``--fmus DIR`` counts those FMUs under this tree's master instead of building them.

``--parts`` also counts, per tree, each component replayed alone on the inputs of the run (the plain loop of
the slave classes, ``harness.engines.sampled.run_sampled``, recorded uninstrumented first), as
``benchmarks/truth_speed.py`` times them: the plant's ``Vehicle.step``, the heading autopilot's and the bottom
follower's ``advance`` and ``evaluate``, steps N0 to N1 of each (one valgrind run per component).

Needs valgrind and its headers (the Debian package valgrind) and a C compiler.
"""
import json
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile

from _common import ROOT, base_parser, machine, write_json

_TOGGLE_C = """#include <valgrind/callgrind.h>
void cg_start(void) { CALLGRIND_ZERO_STATS; CALLGRIND_START_INSTRUMENTATION; }
void cg_stop(void) { CALLGRIND_STOP_INSTRUMENTATION; CALLGRIND_DUMP_STATS; }
"""


def _child(tree, fmus, scenario, n0, n1, lib):
    """In the valgrind process: the scenario through the FMUs, instrumented from step n0 to step n1 only."""
    import ctypes
    sys.path.insert(0, str(tree))
    import auvcore
    if pathlib.Path(auvcore.__file__).resolve().parent.parent != pathlib.Path(tree).resolve():
        raise RuntimeError(f"--child {tree}: auvcore imported from {auvcore.__file__}")
    from harness.engines.cosim import run_cosim
    from harness.scenario import load_scenario
    toggle = ctypes.CDLL(lib)
    sc = load_scenario(scenario)

    def step_finished(n, t):
        if n == n0:
            toggle.cg_start()
        elif n == n1:
            toggle.cg_stop()

    r = run_cosim(sc, sc.step_s, "gauss-seidel", fmu_dir=pathlib.Path(fmus), t_end=(n1 + 1) * sc.step_s,
                  step_finished=step_finished)
    if r.status != "ok" or r.steps < n1:
        raise RuntimeError(f"{scenario}: {r.status} after {r.steps} steps ({r.reason})")
    return 0


#: The components ``--parts`` replays: (name, role in the system, what is stepped).
PARTS = ("plant", "heading", "controller")


def _child_part(tree, part, scenario, n0, n1, lib):
    """In the valgrind process: one component replayed on the run's recorded inputs, steps n0 to n1 instrumented."""
    import ctypes
    sys.path.insert(0, str(tree))
    import auvcore
    if pathlib.Path(auvcore.__file__).resolve().parent.parent != pathlib.Path(tree).resolve():
        raise RuntimeError(f"--child {tree}: auvcore imported from {auvcore.__file__}")
    from harness.engines.sampled import run_sampled
    from harness.scenario import load_scenario
    sc = load_scenario(scenario)
    h = sc.step_s
    r = run_sampled(sc, h, "gauss-seidel", t_end=(n1 + 2) * h)
    col = {name: list(map(float, r.columns[name])) for name in r.columns}
    if part == "plant":
        from fmu_6dof import ports
        from fmu_6dof.vehicle import Vehicle
        obj = Vehicle(sc.plant)
    elif part == "heading":
        from fmu_heading import ports
        from fmu_heading.discrete import DiscreteHeading
        obj = DiscreteHeading(sc.params("heading"))
    else:
        from fmu_controller import ports
        from fmu_controller.discrete import DiscreteController
        obj = DiscreteController(sc.controller)
    rows = [tuple(col[name][k] for name in ports.INPUTS) for k in range(n1 + 2)]
    toggle = ctypes.CDLL(lib)
    if part == "plant":                              # the plant's step k takes the inputs of row k
        step = obj.step
        for k in range(n1):
            if k == n0:
                toggle.cg_start()
            step(rows[k], h)
    else:                                            # a law: advance over the hold, then evaluate row k
        obj.evaluate(rows[0])
        adv, ev = obj.advance, obj.evaluate
        for k in range(1, n1 + 1):
            if k == n0:
                toggle.cg_start()
            adv(h)
            ev(rows[k])
    toggle.cg_stop()
    return 0


def _count(tree, fmus, scenario, n0, n1, lib, tmp, part=None):
    out = pathlib.Path(tmp) / f"callgrind.{abs(hash((str(tree), str(fmus), part)))}.out"
    extra = ["--fmus", str(fmus)] if part is None else ["--part", part]
    subprocess.run(["valgrind", "--tool=callgrind", "--instr-atstart=no", f"--callgrind-out-file={out}",
                    sys.executable, str(pathlib.Path(__file__).resolve()), "--child", str(tree), *extra,
                    "--scenario", scenario, "--steps", str(n0), str(n1), "--lib", lib],
                   check=True, capture_output=True, text=True)
    total = 0
    for f in pathlib.Path(tmp).glob(out.name + "*"):
        for line in f.read_text().splitlines():
            if line.startswith("totals:"):
                total += int(line.split()[1])
        f.unlink()
    return total / (n1 - n0)


def _build(tree, folder):
    code = ("import sys, pathlib; sys.path.insert(0, sys.argv[1]); from harness.fmubuild import build_all; "
            "build_all(pathlib.Path(sys.argv[2]))")
    subprocess.run([sys.executable, "-c", code, str(tree), str(folder)], check=True, capture_output=True)
    return folder


def main(argv=None):
    ap = base_parser(__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="slope-6dof")
    ap.add_argument("--steps", nargs=2, type=int, default=(100, 900), metavar=("N0", "N1"))
    ap.add_argument("--before", default=None, help="also count the sources of this git revision")
    ap.add_argument("--fmus", default=None, help="count these FMUs under this tree's master (no build)")
    ap.add_argument("--child", default=None, help=__import__("argparse").SUPPRESS)
    ap.add_argument("--parts", action="store_true", help="also count each component replayed alone")
    ap.add_argument("--lib", default=None, help=__import__("argparse").SUPPRESS)
    ap.add_argument("--part", default=None, choices=PARTS, help=__import__("argparse").SUPPRESS)
    a = ap.parse_args(argv)
    n0, n1 = a.steps
    if a.child and a.part:
        return _child_part(a.child, a.part, a.scenario, n0, n1, a.lib)
    if a.child:
        return _child(a.child, a.fmus, a.scenario, n0, n1, a.lib)
    if not shutil.which("valgrind"):
        raise SystemExit("valgrind is not installed (apt-get install valgrind)")
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="auvbf_step_instructions_"))
    try:
        lib = str(tmp / "libcgtoggle.so")
        (tmp / "cgtoggle.c").write_text(_TOGGLE_C)
        subprocess.run(["cc", "-O2", "-shared", "-fPIC", "-o", lib, str(tmp / "cgtoggle.c")], check=True)
        trees = {}
        if a.before:
            sha = subprocess.run(["git", "-C", str(ROOT), "rev-parse", a.before], check=True, capture_output=True,
                                 text=True).stdout.strip()
            before = tmp / "before"
            before.mkdir()
            archive = subprocess.run(["git", "-C", str(ROOT), "archive", sha], check=True, capture_output=True).stdout
            subprocess.run(["tar", "-x", "-C", str(before)], input=archive, check=True)
            trees[f"before ({a.before}, {sha[:10]})"] = (before, _build(before, tmp / "before-fmus"))
        trees["after (this tree)"] = (ROOT, pathlib.Path(a.fmus) if a.fmus else _build(ROOT, tmp / "fmus"))
        counts, parts = {}, {}
        for label, (tree, fmus) in trees.items():
            counts[label] = _count(tree, fmus, a.scenario, n0, n1, lib, tmp)
            print(f"{label:40s} {counts[label]:12.0f} instructions per macro step", flush=True)
            if a.parts:
                parts[label] = {p: _count(tree, None, a.scenario, n0, n1, lib, tmp, p) for p in PARTS}
                for p, v in parts[label].items():
                    print(f"{'  ' + p + ' alone':40s} {v:12.0f} instructions per step", flush=True)
        if len(counts) == 2:
            b, c = counts.values()
            print(f"after / before: {c / b:.4f}")
            if a.parts:
                pb, pc = parts.values()
                print("  alone, after / before: " + ", ".join(f"{p} {pc[p] / pb[p]:.4f}" for p in PARTS))
        out = {"machine": machine(), "scenario": a.scenario, "steps": [n0, n1],
               "instructions_per_step": counts, "os_load_average": list(os.getloadavg())}
        if a.parts:
            out["instructions_per_step_alone"] = parts
        write_json(a.out, out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
