"""Speed of the 6-DOF closed loop: slope-6dof at 20 Hz through the three FMUs, and where the time goes.

    python benchmarks/truth_speed.py [--out FILE.json] [--scenario slope-6dof] [--t-end 220]
                                     [--repeat 3] [--cpu N]

Pinned to one CPU (``os.sched_setaffinity``).  It runs, alternately and ``--repeat`` times:

* **FMUs**: AUV6DOF, HeadingAutopilot and BottomFollowingController under the fmpy master
  (``harness.engines.cosim.run_cosim``, Gauss-Seidel), the stepping loop alone timed through
  ``step_finished`` (instantiation and initialization excluded);
and checks that the plain loop (``harness.engines.sampled.run_sampled``, the three FMUs' slave
classes driven in this process) gives the same results bit for bit.  Then each pure component is timed alone
on the inputs recorded from that run, as the loop calls it: the plant's step
(``fmu_6dof.vehicle.Vehicle.step``: the RK4 substeps of the 6-DOF equations, the actuators, the
current, the sensors), the heading autopilot (``fmu_heading.discrete.DiscreteHeading``: advance
and evaluate) and the bottom follower (``fmu_controller.discrete.DiscreteController``: advance
and evaluate).  What is left of the FMU step is the FMI layer: pythonfmu's C wrapper and slave
glue, ctypes, fmpy and the master's batched get/set.  The real-time factor is h over the cost of
one macro step.
"""
import sys
import time

import numpy as np

from _common import base_parser, build_fmus, machine, pin_one_core, table, timed_cosim, write_json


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
    clock = time.perf_counter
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
    t0 = time.perf_counter()
    for k in range(1, n + 1):
        adv(h)
        ev(rows[k])
    return (time.perf_counter() - t0) / n


def _same(what, names, values, col, k):
    """The replayed component's outputs at step k are the recorded ones (the timing is of the real work)."""
    for name, v in zip(names, values):
        if name in col and not (v == col[name][k] or (v != v and col[name][k] != col[name][k])):
            raise RuntimeError(f"{what}: replayed {name} = {v!r} at step {k}, recorded {col[name][k]!r}")


def main(argv=None):
    ap = base_parser(__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="slope-6dof")
    ap.add_argument("--t-end", type=float, default=None)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    cpu = pin_one_core(args.cpu)
    from harness.engines.sampled import run_sampled
    from harness.scenario import load_scenario
    sc = load_scenario(args.scenario)
    h = sc.step_s
    t_end = sc.t_end if args.t_end is None else args.t_end
    fmu_dir = build_fmus()
    fmu, parts = [], []
    r_plain = run_sampled(sc, h, "gauss-seidel", t_end=t_end)
    for _ in range(args.repeat):
        r_fmu, per_step = timed_cosim(sc, h, "gauss-seidel", fmu_dir, t_end)
        fmu.append(per_step)
        for name in r_fmu.columns:
            a, b = np.asarray(r_fmu.columns[name]), np.asarray(r_plain.columns[name])
            if not np.array_equal(a, b, equal_nan=True):
                raise RuntimeError(f"the FMU run and the plain loop differ in column {name}")
        parts.append(_replay(r_fmu.columns, sc, h))
    best = {k: min(p[k] for p in parts) for k in parts[0]}
    t_fmu = min(fmu)
    t_comp = sum(best.values())
    rows = [("plant (6-DOF step: RK4, actuators, current, sensors)", best["plant"]),
            ("heading autopilot", best["heading"]), ("bottom follower (sampled design)", best["controller"]),
            ("FMI layer (the FMU step less the three components)", t_fmu - t_comp),
            ("whole macro step, FMUs", t_fmu)]
    print(table(f"{args.scenario}: one macro step of h = {h:g} s, best of {args.repeat} (one core)",
                ["part", "us / step", "share of the FMU step"],
                [(name, f"{v * 1e6:.0f}", f"{v / t_fmu:.1%}") for name, v in rows],
                note=f"real-time factor through the FMUs {h / t_fmu:.0f}; the three components alone "
                     f"{h / t_comp:.0f}"))
    write_json(args.out, {"machine": machine(cpu), "scenario": args.scenario, "h": h, "t_end": t_end,
                          "repeat": args.repeat, "fmu_s_per_step": fmu, "parts_s_per_step": parts,
                          "rtf_fmu": h / t_fmu, "rtf_components": h / t_comp})


if __name__ == "__main__":
    sys.exit(main())
