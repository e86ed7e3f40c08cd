"""Speed of the 6-DOF closed loop: slope-6dof at 20 Hz through the three FMUs, and where the time goes.

    python benchmarks/truth_speed.py [--out FILE.json] [--scenario slope-6dof] [--t-end 220]
                                     [--repeat 3] [--cpu N] [--calls 20000]

Pinned to one CPU (``os.sched_setaffinity``); every time is the thread's CPU time
(``time.thread_time``: the machine is shared, CPU time is what a step costs).  Each repeat runs,
side by side:

* **FMUs, after** (issue 26): AUV6DOF, HeadingAutopilot and BottomFollowingController as built (their
  library the project's harness/loader/loader.c) under the fmpy master
  (``harness.engines.cosim.run_cosim``, Gauss-Seidel), the stepping loop alone timed through
  ``step_finished``;
* **FMUs, before**: the same FMUs with pythonfmu's own library (``libpythonfmu-export.so`` from the
  installed pythonfmu) as their binary, the native layer before issue 26;
* **slaves**: the plain loop of the same three slave classes driven in this process as the master
  drives the FMUs (``harness.engines.sampled.run_sampled``: set_real, do_step, get_real), timed
  through its ``probe``; both FMU runs must give its results bit for bit;
* **components**: each pure component timed alone on the inputs recorded from the run, as the loop
  calls it: the plant's step (``fmu_6dof.vehicle.Vehicle.step``: the RK4 substeps of the 6-DOF
  equations, the actuators, the current, the sensors), the heading autopilot
  (``fmu_heading.discrete.DiscreteHeading``: advance and evaluate) and the bottom follower
  (``fmu_controller.discrete.DiscreteController``: advance and evaluate).

The breakdown adds up by construction: components + slave glue (the slave loop less the components:
pythonfmu's Python variables and the project's checks in auvcore/fmi.py) + FMI layer (the FMU loop
less the slave loop: the master's Python, ctypes and the FMUs' native layer) = the FMU macro step.
The real-time factor is h over the cost of one macro step.
"""
import pathlib
import shutil
import sys
import time
import zipfile

import numpy as np

from _common import base_parser, build_fmus, machine, pin_one_core, table, write_json

CLOCK = time.thread_time


def _replay(columns, sc, h):
    """Seconds per step of each pure component, replayed on the run's recorded inputs."""
    from fmu_6dof import ports as plant_ports
    from fmu_6dof.vehicle import Vehicle
    from fmu_controller import ports as ctrl_ports
    from fmu_controller.discrete import DiscreteController
    from fmu_heading import ports as hdg_ports
    from fmu_heading.discrete import DiscreteHeading

    n = len(columns["time"]) - 1
    col = {name: np.asarray(columns[name]).tolist() for name in columns}
    p_in = [col[name] for name in plant_ports.INPUTS]
    h_in = [col[name] for name in hdg_ports.INPUTS]
    c_in = [col[name] for name in ctrl_ports.INPUTS]
    p_rows = [tuple(c[k] for c in p_in) for k in range(n + 1)]
    h_rows = [tuple(c[k] for c in h_in) for k in range(n + 1)]
    c_rows = [tuple(c[k] for c in c_in) for k in range(n + 1)]
    clock = CLOCK
    out = {}

    vehicle = Vehicle(sc.plant)
    step = vehicle.step
    t0 = clock()
    for k in range(n):
        y = step(p_rows[k], h)
    out["plant"] = (clock() - t0) / n
    _same("plant", plant_ports.OUTPUTS, y, col, n)

    for role, obj, rows, names in (("heading", DiscreteHeading(sc.params("heading")), h_rows, hdg_ports.OUTPUTS),
                                   ("controller", DiscreteController(sc.controller), c_rows, ctrl_ports.OUTPUTS)):
        out[role] = _time_discrete(obj, rows, h, n)
        _same(role, names, obj.outputs(), col, n)
    return out


def _time_discrete(obj, rows, h, n):
    """Seconds per step of a controller's sampled form (advance over the hold, then evaluate the new inputs)."""
    obj.evaluate(rows[0])
    adv, ev = obj.advance, obj.evaluate
    t0 = CLOCK()
    for k in range(1, n + 1):
        adv(h)
        ev(rows[k])
    return (CLOCK() - t0) / n


def _same(what, names, values, col, k):
    """The replayed component's outputs at step k are the recorded ones (the timing is of the real work)."""
    for name, v in zip(names, values):
        if name in col and not (v == col[name][k] or (v != v and col[name][k] != col[name][k])):
            raise RuntimeError(f"{what}: replayed {name} = {v!r} at step {k}, recorded {col[name][k]!r}")


def _timed_cosim(sc, h, fmu_dir, t_end):
    """run_cosim with the stepping loop alone timed (thread CPU) through ``step_finished``."""
    from harness.engines.cosim import run_cosim
    stamps = [0.0, 0.0]

    def step_finished(n, t):
        if n == 1:
            stamps[0] = CLOCK()
        stamps[1] = CLOCK()

    r = run_cosim(sc, h, "gauss-seidel", fmu_dir=fmu_dir, t_end=t_end, step_finished=step_finished)
    return r, (stamps[1] - stamps[0]) / (r.steps - 1)


def _timed_slaves(sc, h, t_end):
    """The plain loop of the slave classes (run_sampled through the system's slaves), timed through ``probe``."""
    from harness.engines.sampled import run_sampled
    stamps = [0.0, 0.0, 0]

    def probe(done):
        if done == 1:
            stamps[0] = CLOCK()
        stamps[1], stamps[2] = CLOCK(), done

    r = run_sampled(sc, h, "gauss-seidel", t_end=t_end, probe=probe)
    return r, (stamps[1] - stamps[0]) / (stamps[2] - 1)


def _before(fmu_dir, folder):
    """Copies of the FMUs whose Linux binary is pythonfmu's own library (the native layer before issue 26)."""
    import pythonfmu
    from fmpy import read_model_description
    lib = (pathlib.Path(pythonfmu.__file__).parent / "resources" / "binaries" / "linux64"
           / "libpythonfmu-export.so").read_bytes()
    folder.mkdir(parents=True, exist_ok=True)
    for f in sorted(fmu_dir.glob("*.fmu")):
        ident = read_model_description(str(f)).coSimulation.modelIdentifier
        with zipfile.ZipFile(f) as z, zipfile.ZipFile(folder / f.name, "w", zipfile.ZIP_DEFLATED) as out:
            for info in z.infolist():
                if info.filename.startswith("sources/"):
                    continue
                data = lib if info.filename == f"binaries/linux64/{ident}.so" else z.read(info.filename)
                out.writestr(info, data)
    return folder


def main(argv=None):
    ap = base_parser(__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="slope-6dof")
    ap.add_argument("--t-end", type=float, default=None)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    cpu = pin_one_core(args.cpu)
    import tempfile
    from harness.scenario import load_scenario
    sc = load_scenario(args.scenario)
    h = sc.step_s
    t_end = sc.t_end if args.t_end is None else args.t_end
    fmu_dir = build_fmus()
    old_dir = _before(fmu_dir, pathlib.Path(tempfile.mkdtemp(prefix="auvbf_before_")))
    runs = {"after": [], "before": [], "slaves": []}
    parts = []
    for _ in range(args.repeat):
        r_plain, t_plain = _timed_slaves(sc, h, t_end)
        runs["slaves"].append(t_plain)
        for label, folder in (("after", fmu_dir), ("before", old_dir)):
            r_fmu, per_step = _timed_cosim(sc, h, folder, t_end)
            runs[label].append(per_step)
            for name in r_fmu.columns:
                a, b = np.asarray(r_fmu.columns[name]), np.asarray(r_plain.columns[name])
                if not np.array_equal(a, b, equal_nan=True):
                    raise RuntimeError(f"the FMU run ({label}) and the plain loop differ in column {name}")
        parts.append(_replay(r_plain.columns, sc, h))
    best = {k: min(p[k] for p in parts) for k in parts[0]}
    t_comp = sum(best.values())
    t_slaves = min(runs["slaves"])
    result = {}
    for label in ("before", "after"):
        t_fmu = min(runs[label])
        rows = [("plant (6-DOF step: RK4, actuators, current, sensors)", best["plant"]),
                ("heading autopilot", best["heading"]), ("bottom follower (sampled design)", best["controller"]),
                ("slave glue (the slave loop less the components)", t_slaves - t_comp),
                ("FMI layer (the FMU loop less the slave loop)", t_fmu - t_slaves),
                ("whole macro step, FMUs", t_fmu)]
        print(table(f"{args.scenario}, {label} (native layer: "
                    f"{'the project' + chr(39) + 's loader.c' if label == 'after' else 'pythonfmu' + chr(39) + 's library'}"
                    f"): one macro step of h = {h:g} s, best of {args.repeat} (one core, thread CPU time)",
                    ["part", "us / step", "share of the FMU step"],
                    [(name, f"{v * 1e6:.1f}", f"{v / t_fmu:.1%}") for name, v in rows],
                    note=f"real-time factor through the FMUs {h / t_fmu:.0f}; the slave loop {h / t_slaves:.0f}; "
                         f"the three components alone {h / t_comp:.0f}") or "")
        result[label] = {"fmu_s_per_step": runs[label], "rtf_fmu": h / t_fmu, "fmi_layer_s": t_fmu - t_slaves}
    write_json(args.out, {"machine": machine(cpu), "scenario": args.scenario, "h": h, "t_end": t_end,
                          "repeat": args.repeat, "clock": "thread_time", "slaves_s_per_step": runs["slaves"],
                          "parts_s_per_step": parts, "rtf_slaves": h / t_slaves, "rtf_components": h / t_comp,
                          **result})
    shutil.rmtree(old_dir, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
