"""Cost of one macro step: both FMUs under the fmpy master vs the same pure functions without FMI.

    python benchmarks/macro_step.py [--out FILE.json] [--scenario slope] [--t-end 40]
                                    [--steps 0.01,0.0025] [--repeat 5] [--cpu N]

Pinned to one CPU (``os.sched_setaffinity``).  For each communication step h
it runs, alternately and ``--repeat`` times, the same Gauss-Seidel loop three
ways and times only the stepping loop:

* **FMUs**: the two real FMUs under the fmpy master (``harness.engines.cosim.run_cosim``;
  timed from the end of the first macro step to the end of the last through
  ``step_finished``, so instantiation and initialization are excluded);
* **slaves in Python**: the FMUs' own slave classes (``AUVPlant``,
  ``BottomFollowingController``) called directly, with the master's batched
  get/set of the same value references: everything the FMUs run except the
  FMI C API (pythonfmu's C++ wrapper, ctypes, fmpy);
* **plain loop**: ``harness.engines.sampled.run_sampled``, the same pure functions
  (``dynamics.integrate``, ``DiscreteController``) without any FMI layer.

All three record every column per step into a preallocated array and
must agree bit for bit (checked).  It prints the best of the repetitions
(the least disturbed; the medians are in the JSON), their ratio and the FMI
overhead ``(t_FMU - t_plain) / t_FMU``.

Where the time goes: each pure component is timed alone on the recorded
states of the run (plant integration, path frame, the law, the update of its
states, recording).  The law is timed whole (``law.evaluate``, which runs its
kinematic design on dual numbers for the exact q_d-dot) and its kinematic
design alone on floats (``law._kinematic``, the same function without
tangents): the difference is what the exact derivative costs.  (A
signal-driven sampling profile was tried first and rejected: CPython handles
signals only at calls and loop back-edges, so straight-line arithmetic is
charged to the next call site.)  The FMI glue is the difference of the three
loops, and the pythonfmu get/set part of it is timed alone.
"""
import sys
import time

import numpy as np

from _common import (base_parser, build_fmus, machine, median, pin_one_core,
                     table, timed_cosim, write_json)


# --------------------------------------------------------------------------- slaves called directly
def _param_values(obj):
    from auvcore.spec import describe
    return {name: getattr(obj, name) for name, _, _ in describe(type(obj))}


def _setup_slave(slave, params):
    by_name = {v.name: vr for vr, v in slave.vars.items()}
    from pythonfmu.variables import Boolean, String
    reals, strs, bools = [], [], []
    for name, value in params.items():
        vr = by_name[name]
        var = slave.vars[vr]
        (strs if isinstance(var, String) else bools if isinstance(var, Boolean) else reals).append((vr, value))
    if reals:
        slave.set_real([vr for vr, _ in reals], [float(v) for _, v in reals])
    if strs:
        slave.set_string([vr for vr, _ in strs], [str(v) for _, v in strs])
    if bools:
        slave.set_boolean([vr for vr, _ in bools], [bool(v) for _, v in bools])
    slave.setup_experiment(0.0, None, None)
    slave.enter_initialization_mode()
    return by_name


def run_slaves_direct(scenario, h, t_end):
    """The master's Gauss-Seidel loop over the two slave objects in this interpreter (no FMI C API).

    Wired by port name as in ``harness/systems/closed_loop.toml`` (every input reads
    the other slave's output of the same name); every output of both is read and
    recorded each step, as the master does.  Returns ``(columns, seconds per macro
    step after the first, slaves)``.
    """
    from fmu_controller.slave import BottomFollowingController
    from fmu_plant.slave import AUVPlant
    from harness.engines.sampled import RESULT_COLUMNS
    plant, ctrl = AUVPlant(instance_name="plant"), BottomFollowingController(instance_name="controller")
    pv = _setup_slave(plant, _param_values(scenario.plant))
    cv = _setup_slave(ctrl, _param_values(scenario.controller))
    p_names = [v.name for vr, v in plant.vars.items() if v.causality.name == "output"]
    c_names = [v.name for vr, v in ctrl.vars.items() if v.causality.name == "output"]
    p_out, c_out = [pv[n] for n in p_names], [cv[n] for n in c_names]
    c_in_names = [v.name for vr, v in ctrl.vars.items() if v.causality.name == "input"]
    p_in_names = [v.name for vr, v in plant.vars.items() if v.causality.name == "input"]
    c_in, p_in = [cv[n] for n in c_in_names], [pv[n] for n in p_in_names]
    from_p = [p_names.index(n) for n in c_in_names]          # controller input k <- plant output from_p[k]
    from_c = [c_names.index(n) for n in p_in_names]
    p_cols = [RESULT_COLUMNS.index(n) for n in p_names]
    c_cols = [RESULT_COLUMNS.index(n) for n in c_names]
    n_steps = int(round(t_end / h))
    rows = np.empty((n_steps + 1, len(RESULT_COLUMNS)))
    plant.exit_initialization_mode()
    y = plant.get_real(p_out)
    ctrl.set_real(c_in, [y[i] for i in from_p])
    ctrl.exit_initialization_mode()
    u = ctrl.get_real(c_out)
    rows[0, 0] = 0.0
    rows[0, p_cols] = y
    rows[0, c_cols] = u
    t_first = None
    clock = time.perf_counter
    for n in range(n_steps):
        t = n * h
        plant.set_real(p_in, [u[i] for i in from_c])
        if not plant.do_step(t, h):
            raise RuntimeError(f"plant refused the step at t = {t}")
        y = plant.get_real(p_out)
        ctrl.set_real(c_in, [y[i] for i in from_p])
        if not ctrl.do_step(t, h):
            raise RuntimeError(f"controller refused the step at t = {t}")
        u = ctrl.get_real(c_out)
        row = rows[n + 1]
        row[0] = (n + 1) * h
        row[p_cols] = y
        row[c_cols] = u
        if n == 0:
            t_first = clock()
    per_step = (clock() - t_first) / (n_steps - 1)
    cols = {name: rows[:, i] for i, name in enumerate(RESULT_COLUMNS)}
    return cols, per_step, (plant, ctrl, p_out, c_out, c_in, p_in)


# --------------------------------------------------------------------------- components
def _best(fn, reps=5):
    best = float("inf")
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def components(scenario, h, cols, slaves):
    """Per-macro-step cost (s) of each piece, timed alone on the states of a recorded run."""
    from fmu_controller import law
    from fmu_controller.discrete import DiscreteController
    from fmu_controller.params import THETA_NAMES
    from fmu_plant import dynamics
    pp, cp = scenario.plant, scenario.controller
    n = len(cols["time"]) - 1
    meas = [tuple(float(cols[k][i]) for k in ("x", "z", "theta", "u", "w", "q")) for i in range(n)]
    ss = [float(v) for v in cols["s"][:n]]
    ths = [tuple(float(cols[t + "_hat"][i]) for t in THETA_NAMES) for i in range(n)]
    XM = [(float(a), float(b)) for a, b in zip(cols["X"][:n], cols["M"][:n])]
    ctrl = DiscreteController(cp)
    path = ctrl.path
    rec = np.empty((n + 1, len(cols)))
    outs = []
    for m, s, th in zip(meas, ss, ths):
        ctrl.s, ctrl.theta_hat = s, list(th)
        outs.append(ctrl.evaluate(m))
    frames = [path.frame(s) for s in ss]

    def plant():
        for m, (X, M) in zip(meas, XM):
            dynamics.integrate(m, X, M, pp, h)

    veh = None
    try:
        from fmu_plant.vehicle import Vehicle
        veh = Vehicle(pp)
    except ImportError:
        pass

    def vehicle():
        for m, (X, M) in zip(meas, XM):
            veh.state = m
            veh.step(X, M, h)

    def frame():
        for s in ss:
            path.frame(s)

    def law_whole():
        for m, s, th in zip(meas, ss, ths):
            law.evaluate(m, s, th, cp, path)

    def kinematic_floats():
        """The same kinematic design on floats (no tangents), from the recorded frame errors."""
        for m, o, f in zip(meas, outs, frames):
            law._kinematic(o.x_F, o.z_F, o.theta_rel, m[4], f[2], f[3], cp)

    def advance():
        for o in outs:
            ctrl.last = o
            ctrl.advance(h)

    n_plant = len(cols) - 1 - len(ctrl.outputs())
    ys = [tuple(m) + (0.0,) * (n_plant - len(m)) for m in meas]

    def record():
        for i, (y, o) in enumerate(zip(ys, outs)):
            ctrl.last = o
            rec[i + 1] = ((i + 1) * h, *y, *ctrl.outputs())

    t = {k: _best(f) / n for k, f in (("plant", plant), ("frame", frame), ("law", law_whole),
                                        ("kinematic_floats", kinematic_floats), ("advance", advance),
                                        ("record", record))}
    t["vehicle"] = _best(vehicle) / n if veh is not None else t["plant"]
    # pythonfmu's get/set of the master's batches, called on the slave objects themselves
    p_sl, c_sl, p_out, c_out, c_in, p_in = slaves
    y = p_sl.get_real(p_out)[:len(c_in)]
    xm = [1.0, 2.0][:len(p_in)]

    def getset():
        for _ in range(n):
            p_sl.set_real(p_in, xm)
            p_sl.get_real(p_out)
            c_sl.set_real(c_in, y)
            c_sl._dirty = False            # measure the transfer alone, not a law evaluation
            c_sl.get_real(c_out)

    t["getset"] = _best(getset) / n
    return t


def main(argv=None):
    ap = base_parser(__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="slope")
    ap.add_argument("--t-end", type=float, default=40.0, help="simulated time per run (s)")
    ap.add_argument("--steps", default="0.01,0.0025", help="communication steps h (s), comma-separated")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    cpu = pin_one_core(args.cpu)
    print(f"pinned to CPU {cpu} (os.sched_setaffinity); scenario {args.scenario}, {args.t_end:g} s per run, "
          f"{args.repeat} alternating repetitions")

    from harness.engines.sampled import RESULT_COLUMNS, run_sampled
    from harness.scenario import load_scenario
    sc = load_scenario(args.scenario)
    steps = [float(x) for x in args.steps.split(",")]

    fmu_dir = build_fmus()
    results = {"machine": machine(cpu), "scenario": sc.name, "t_end_s": args.t_end, "repeat": args.repeat,
               "steps": {}}
    rows, prow = [], []
    for h in steps:
        t_fmu, t_dir, t_plain = [], [], []
        equal = None
        for rep in range(args.repeat):
            r, per_step = timed_cosim(sc, h, "gauss-seidel", fmu_dir, args.t_end)
            if r.status != "ok":
                raise SystemExit(f"FMU run failed: {r.reason}")
            dcols, per_dir, slaves = run_slaves_direct(sc, h, args.t_end)
            s = run_sampled(sc, h, "gauss-seidel", t_end=args.t_end)
            t_fmu.append(per_step)
            t_dir.append(per_dir)
            t_plain.append(s.wall_s / s.steps)
            if equal is None:
                equal = all(np.array_equal(r.columns[k], s.columns[k]) and np.array_equal(dcols[k], s.columns[k])
                            for k in RESULT_COLUMNS)
        f, d, p = min(t_fmu), min(t_dir), min(t_plain)         # best of N: the least disturbed run
        comp = components(sc, h, s.columns, slaves)
        rec = {"us_per_step_fmu": [x * 1e6 for x in t_fmu], "us_per_step_slaves_direct": [x * 1e6 for x in t_dir],
               "us_per_step_plain": [x * 1e6 for x in t_plain],
               "best_us_fmu": f * 1e6, "best_us_slaves_direct": d * 1e6, "best_us_plain": p * 1e6,
               "median_us_fmu": median(t_fmu) * 1e6, "median_us_slaves_direct": median(t_dir) * 1e6,
               "median_us_plain": median(t_plain) * 1e6,
               "ratio_fmu_over_plain": f / p, "fmi_overhead_share": (f - p) / f, "fmi_overhead_us": (f - p) * 1e6,
               "all_three_bit_identical": equal, "substeps": int(np.ceil(h / sc.plant.max_substep - 1e-9)),
               "components_us": {k: v * 1e6 for k, v in comp.items()}}
        results["steps"][repr(h)] = rec
        rows.append([f"{h:g}", rec["substeps"], f"{f * 1e6:.1f}", f"{d * 1e6:.1f}", f"{p * 1e6:.1f}",
                     f"{f / p:.2f}", f"{(f - p) * 1e6:.1f}", f"{100 * (f - p) / f:.0f} %", "yes" if equal else "NO"])
        c = {k: v * 1e6 for k, v in comp.items()}
        law_rest = c["law"] - c["frame"]
        pure = c["vehicle"] + c["law"] + c["advance"] + c["record"]
        loop = p * 1e6 - pure
        glue_py = (d - p) * 1e6
        glue_c = (f - d) * 1e6
        items = [("plant integration (RK4, X and M held)", c["plant"]),
                 ("plant outputs (current, noise, altimeter, applied X, M)", c["vehicle"] - c["plant"]),
                 ("path frame (arc-length inversion by Newton, eq 4)", c["frame"]),
                 ("law: errors, kinematic design on dual numbers (q_d and its exact q_d-dot, E9), "
                  "X, M, V, regressor rates", law_rest),
                 (f"  (of which the kinematic design on floats alone, no tangents: {c['kinematic_floats']:.1f})",
                  0.0),
                 ("adaptation: Euler update of s and the 13 estimates", c["advance"]),
                 (f"recording one {len(RESULT_COLUMNS)}-column row", c["record"]),
                 ("plain loop: calls and bookkeeping (remainder)", loop),
                 (f"FMI, Python side: pythonfmu get/set ({c['getset']:.1f} us timed alone) + slave checks/publish",
                  glue_py),
                 ("FMI, C side: pythonfmu C++ wrapper, ctypes, fmpy master loop", glue_c)]
        for name, us in items:
            prow.append([f"{h:g}", name, f"{us:.1f}", f"{100 * us / (f * 1e6):.0f} %"])
        prow.append([f"{h:g}", "total (FMUs + fmpy master)", f"{f * 1e6:.1f}", "100 %"])
        rec["breakdown_us"] = {name: us for name, us in items}
    table(f"Cost of one macro step, {sc.name}, Gauss-Seidel, best of {args.repeat} (us per step, one core)",
          ["h (s)", "RK4 substeps", "FMUs + fmpy master", "slaves called in Python", "plain Python loop",
           "ratio FMU/plain", "FMI overhead (us)", "FMI overhead share", "bit-identical"], rows,
          "FMI overhead share = (t_FMU - t_plain) / t_FMU (issue target: < 20 %).")
    table("Where a macro step goes (each pure piece timed alone on the recorded states; "
          "the law whole and its kinematic design on floats; FMI glue by difference of the three loops)",
          ["h (s)", "component", "us per step", "share of the FMU step"], prow)
    write_json(args.out, results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
