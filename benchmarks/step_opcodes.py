"""Where one component's bytecodes go: the opcodes it executes per step, by file and by source line.

    python benchmarks/step_opcodes.py [--part controller|plant|heading] [--scenario slope-6dof]
                                      [--steps 50 150] [--top 30] [--tree DIR] [--out FILE.json]

The component is replayed on the inputs of a plain-loop run (``harness.engines.sampled.run_sampled``), as
``benchmarks/step_instructions.py --parts`` counts it (the plant's ``Vehicle.step``; a law's ``advance`` and
``evaluate``), and ``sys.settrace`` with opcode events counts every bytecode executed from step N0 to N1, per
file and per line.  A load-free profile that names the lines (callgrind's instruction counts do not see Python
functions); an opcode is not a fixed cost (a call or a division costs more than a local load), so the
instruction counts stay the measure and this says where to look.  ``--tree DIR``: another checkout's sources.
"""
import collections
import linecache
import pathlib
import sys

from _common import base_parser, write_json


def _rows(sc, part, n):
    from harness.engines.sampled import run_sampled
    r = run_sampled(sc, sc.step_s, "gauss-seidel", t_end=(n + 2) * sc.step_s)
    col = {name: list(map(float, r.columns[name])) for name in r.columns}
    ports = {"plant": "fmu_6dof.ports", "heading": "fmu_heading.ports", "controller": "fmu_controller.ports"}[part]
    inputs = __import__(ports, fromlist=["INPUTS"]).INPUTS
    return [tuple(col[name][k] for name in inputs) for k in range(n + 2)]


def count(part, scenario, n0, n1):
    """{(file, line): opcodes} over steps n0..n1 of the component replayed alone."""
    from harness.scenario import load_scenario
    sc = load_scenario(scenario)
    h = sc.step_s
    rows = _rows(sc, part, n1)
    if part == "plant":
        from fmu_6dof.vehicle import Vehicle
        obj = Vehicle(sc.plant)

        def one(k):
            obj.step(rows[k], h)
    else:
        if part == "heading":
            from fmu_heading.discrete import DiscreteHeading
            obj = DiscreteHeading(sc.params("heading"))
        else:
            from fmu_controller.discrete import DiscreteController
            obj = DiscreteController(sc.controller)
        obj.evaluate(rows[0])

        def one(k):
            obj.advance(h)
            obj.evaluate(rows[k])
    cnt = collections.Counter()

    def trace(frame, event, arg):
        frame.f_trace_opcodes = True
        if event == "opcode":
            cnt[(frame.f_code.co_filename, frame.f_lineno)] += 1
        return trace

    for k in range(1 if part != "plant" else 0, n0):
        one(k)
    sys.settrace(trace)
    try:
        for k in range(n0, n1):
            one(k)
    finally:
        sys.settrace(None)
    return cnt


def main(argv=None):
    ap = base_parser(__doc__.splitlines()[0])
    ap.add_argument("--part", default="controller", choices=("controller", "plant", "heading"))
    ap.add_argument("--scenario", default="slope-6dof")
    ap.add_argument("--steps", nargs=2, type=int, default=(50, 150), metavar=("N0", "N1"))
    ap.add_argument("--top", type=int, default=30)
    ap.add_argument("--tree", default=None, help="the sources of another checkout")
    a = ap.parse_args(argv)
    if a.tree:
        sys.path.insert(0, str(pathlib.Path(a.tree).resolve()))
        import auvcore
        if pathlib.Path(auvcore.__file__).resolve().parent.parent != pathlib.Path(a.tree).resolve():
            raise RuntimeError(f"--tree {a.tree}: auvcore imported from {auvcore.__file__}")
    n0, n1 = a.steps
    cnt = count(a.part, a.scenario, n0, n1)
    steps = n1 - n0
    total = sum(cnt.values()) / steps
    files = collections.Counter()
    for (f, _), c in cnt.items():
        files["/".join(pathlib.Path(f).parts[-2:])] += c
    print(f"{a.scenario}, {a.part} replayed alone, steps {n0}-{n1}: {total:.0f} opcodes a step")
    for f, c in files.most_common(12):
        print(f"  {c / steps:8.0f}  {100.0 * c / steps / total:5.1f} %  {f}")
    lines = []
    for (f, line), c in cnt.most_common(a.top):
        src = linecache.getline(f, line).strip()
        lines.append({"file": "/".join(pathlib.Path(f).parts[-2:]), "line": line, "opcodes_per_step": c / steps,
                      "source": src})
        print(f"  {c / steps:8.1f}  {lines[-1]['file']}:{line}  {src[:90]}")
    write_json(a.out, {"scenario": a.scenario, "part": a.part, "steps": [n0, n1], "opcodes_per_step": total,
                       "by_file": {f: c / steps for f, c in files.most_common()}, "top_lines": lines,
                       "tree": a.tree})
    return 0


if __name__ == "__main__":
    sys.exit(main())
