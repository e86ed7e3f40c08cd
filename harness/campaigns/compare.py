"""The adaptive controller against the baseline controller, on one scenario.

    auvbf compare SCENARIO [--out DIR] [--step H] [--master gauss-seidel|jacobi] [--fmu-dir DIR]
                           [--against baseline|known]

With ``--against known`` (the default for a scenario whose controller path is
'measured'), the measured-bottom run is compared with the same scenario with the
bottom given to the controller in advance (path = the plant's profile file), both
with the adaptive controller: ``compare.json`` carries the altitude metrics
(min_altitude_m, rms_altitude_error_m, max_abs_altitude_error_m) and
``compare.png`` the bottom, the estimate, both tracks and both altitudes.

Runs the same plant twice through the fmpy master: with the adaptive
``BottomFollowingController.fmu`` (the scenario's system,
``harness/systems/closed_loop.toml`` by default, and its ``[controller]``
parameters) and with ``BaselineController.fmu`` in the controller's role (the
same system otherwise, e.g. ``closed_loop_baseline.toml`` for the default, or
the 6-DOF loop with its heading autopilot: the same ports and connections; parameters
:meth:`harness.scenario.Scenario.baseline_params`, i.e. the scenario's path and
u_d, the baseline's default gains and the optional ``[baseline]`` table).
Writes to DIR (default ``out/compare-SCENARIO``):

* ``compare.json``: the scenario, the step, the master and, per controller, the
  run's status and the metrics of :func:`harness.outputs.metrics.summarize`:
  ``settle_time_s`` (last entry into the 0.1 m tube for good, None if never),
  ``rms_z_F_settled``, ``max_abs_z_F_settled``, ``max_abs_M``, ``int_abs_M``
  and ``int_abs_X`` (the integrals of |M| and |X| over the run, N.m.s and
  N.s), and a few more; plus the baseline's parameters;
* ``compare.png``: both tracks over the desired path, both z_F(t) and both
  pitch torques M(t) (:func:`harness.outputs.plots.plot_comparison`).

Exit code 0 when both runs completed, 1 when one did not (its rows up to the
fault are still compared), 2 for an error in the input.
"""
import dataclasses
import pathlib
import sys
import time

__all__ = ["compare", "known_bottom", "controller_systems", "add_cli", "METRIC_KEYS", "CONTROLLER_KEYS", "AGAINST", "ALTITUDE_KEYS"]

#: The metrics compare.json carries for every controller (from harness.outputs.metrics.summarize).
METRIC_KEYS = ("settle_time_s", "rms_z_F_settled", "max_abs_z_F_settled", "max_abs_M", "int_abs_M", "int_abs_X",
               "max_abs_X", "last_quarter_max_abs_z_F", "last_quarter_max_abs_x_F", "mean_abs_M_last_20s")
#: Controllers in the order they are run and drawn.
CONTROLLER_KEYS = ("adaptive", "baseline")


#: What a run is compared against: the baseline controller, or (path = 'measured') the same bottom known in advance.
AGAINST = ("baseline", "known")
#: The altitude metrics compare.json adds for a measured-bottom comparison (harness.outputs.metrics).
ALTITUDE_KEYS = ("min_altitude_m", "rms_altitude_error_m", "max_abs_altitude_error_m")


def controller_systems(scenario):
    """``(adaptive, baseline)``: the scenario's system description, and the same with the baseline controller's
    FMU in the role ``controller`` (the adaptive/baseline swap; any number of other FMUs stay as they are).

    Raises ValueError when the scenario's controller role is not the adaptive controller's FMU.
    """
    from harness.engines.cosim import scenario_system
    from harness.fmubuild import BASELINE_FMU, CONTROLLER_FMU
    desc = scenario_system(scenario)
    if desc.fmus["controller"] != CONTROLLER_FMU:
        raise ValueError(f"{scenario.source}: the adaptive/baseline comparison swaps the controller role's FMU; "
                         f"this scenario's system {pathlib.Path(desc.source).name} has "
                         f"{desc.fmus['controller']} there, not {CONTROLLER_FMU}")
    return desc, desc.with_fmu("controller", BASELINE_FMU)


def known_bottom(scenario):
    """``scenario`` with the controller given the plant's bottom in advance (path = the bottom's profile file)."""
    bottom = getattr(scenario.plant, "bottom", "")
    if scenario.controller.path != "measured" or bottom in ("", "slope", "sine", "straight"):
        raise ValueError(f"--against known needs a scenario whose controller path is 'measured' over a profile "
                         f"file bottom (path = {scenario.controller.path!r}, bottom = {bottom!r})")
    return scenario.replace(controller={"path": bottom})


def compare(scenario, out_dir, step_s=None, fmu_dir="dist", master="gauss-seidel", t_end=None, progress=False,
            against="baseline"):
    """Run ``scenario`` with both controllers; write compare.json and compare.png to ``out_dir``.

    Parameters
    ----------
    scenario : harness.scenario.Scenario or str
        A scenario, or a name / .toml file for :func:`harness.scenario.load_scenario`.
    out_dir : path
        Output folder (created).
    step_s : float, optional
        Communication step h (s); default the scenario's.
    fmu_dir : path
        Folder with the three FMUs (built there if one is missing).
    master : {"gauss-seidel", "jacobi"}
    t_end : float, optional
        End time (s); default the scenario's.

    Returns
    -------
    dict
        The content of compare.json: ``scenario``, ``step_s``, ``master``,
        ``t_end``, ``controllers`` (``{"adaptive": {...}, "baseline": {...}}``
        with ``status``, ``reason``, ``steps``, ``wall_s`` and
        :data:`METRIC_KEYS`), ``baseline_params`` and ``figure`` (the PNG's
        file name, or ``plot_error``).

    Raises
    ------
    ParameterError, ProfileError, ScenarioError
        Before anything is run or written.
    """
    from auvcore.paths import make_path
    from harness.cli import _ensure_fmus, check_inputs
    from harness.engines.cosim import run_cosim
    from harness.outputs.metrics import summarize
    from harness.outputs.results import write_json
    from harness.scenario import load_scenario
    if isinstance(scenario, (str, pathlib.Path)):
        scenario = load_scenario(scenario)
    if against not in AGAINST:
        raise ValueError(f"against = {against!r} is not one of {AGAINST}")
    if against == "known":
        return _compare_known(scenario, pathlib.Path(out_dir), step_s, fmu_dir, master, t_end, progress)
    h = check_inputs(scenario, step_s, "baseline")
    bp = scenario.baseline_params()
    adaptive, baseline = controller_systems(scenario)
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    for system in (adaptive, baseline):
        _ensure_fmus(fmu_dir, system=system)
    setups = {"adaptive": (adaptive, None, scenario.controller.u_d),
              "baseline": (baseline, bp, bp.u_d)}
    runs, report = {}, {}
    for key in CONTROLLER_KEYS:
        system, params, u_d = setups[key]
        t0 = time.perf_counter()
        r = run_cosim(scenario, h, master, fmu_dir=fmu_dir, t_end=t_end, system=system, controller_params=params,
                      progress=progress)
        m = summarize(r.columns, u_d)
        runs[key] = r.columns
        report[key] = {"status": r.status, "reason": r.reason, "steps": r.steps, "interrupted": r.interrupted,
                       "wall_s": time.perf_counter() - t0, **{k: m.get(k) for k in METRIC_KEYS}}
        if r.interrupted:                          # Ctrl-C: what ran is compared, the other run is not started
            break
    result = {"scenario": scenario.name, "step_s": h, "master": master,
              "t_end": scenario.t_end if t_end is None else float(t_end),
              "controllers": report, "baseline_params": dataclasses.asdict(bp)}
    write_json(out / "compare.json", result)            # the numbers are safe before the figure
    try:
        from harness.outputs.plots import plot_comparison
        cp = scenario.controller
        path = make_path(cp.path, cp.altitude_d, cp.path_smoothing, cp.sine_end, cp.path_columns, cp.path_positive)
        drawn = {k: c for k, c in runs.items() if len(c["time"]) > 1}
        if drawn:
            plot_comparison(drawn, path, out / "compare.png",
                            title=f"{scenario.name}: adaptive vs baseline controller ({master}, h = {h:g} s)")
            result["figure"] = "compare.png"
    except Exception as exc:  # a figure must not cost the comparison: compare.json is written
        result["plot_error"] = " ".join(f"{type(exc).__name__}: {exc}".split())
    write_json(out / "compare.json", result)
    return result


def _compare_known(scenario, out, step_s, fmu_dir, master, t_end, progress):
    """The measured-bottom run against the same bottom known in advance (both adaptive, through the FMUs)."""
    from harness.cli import _ensure_fmus, check_inputs, plant_bottom, target_altitude
    from harness.engines.cosim import run_cosim
    from harness.outputs.metrics import summarize
    from harness.outputs.results import write_json
    known = known_bottom(scenario)
    h = check_inputs(scenario, step_s)
    check_inputs(known, step_s)
    out.mkdir(parents=True, exist_ok=True)
    from harness.engines.cosim import scenario_system
    _ensure_fmus(fmu_dir, system=scenario_system(scenario))
    runs, report = {}, {}
    for key, sc in (("measured", scenario), ("known", known)):
        t0 = time.perf_counter()
        r = run_cosim(sc, h, master, fmu_dir=fmu_dir, t_end=t_end, progress=progress)
        m = summarize(r.columns, sc.controller.u_d, target_altitude(sc))
        runs[key] = r.columns
        report[key] = {"status": r.status, "reason": r.reason, "steps": r.steps, "interrupted": r.interrupted,
                       "wall_s": time.perf_counter() - t0, **{k: m.get(k) for k in METRIC_KEYS + ALTITUDE_KEYS}}
        if r.interrupted:                          # Ctrl-C: what ran is written, the other run is not started
            break
    result = {"scenario": scenario.name, "step_s": h, "master": master, "against": "known",
              "t_end": scenario.t_end if t_end is None else float(t_end), "controllers": report,
              "known_path": known.controller.path}
    write_json(out / "compare.json", result)
    try:
        from harness.outputs.plots import plot_measured
        if len(runs["measured"]["time"]) > 1:
            cp = scenario.controller
            plot_measured(runs["measured"], plant_bottom(scenario.plant), out / "compare.png",
                          f"{scenario.name}: bottom measured vs known in advance ({master}, h = {h:g} s)",
                          cp.altitude_d, cp.min_altitude,
                          known=runs["known"] if "known" in runs and len(runs["known"]["time"]) > 1 else None)
            result["figure"] = "compare.png"
    except Exception as exc:  # a figure must not cost the comparison: compare.json is written
        result["plot_error"] = " ".join(f"{type(exc).__name__}: {exc}".split())
    write_json(out / "compare.json", result)
    return result


def _fmt(v, spec):
    return "-" if v is None else format(v, spec)


def _cmd_compare(args):
    from harness.scenario import load_scenario
    sc = load_scenario(args.scenario)
    out = args.out or f"out/compare-{sc.name}"
    against = args.against or ("known" if sc.controller.path == "measured" else "baseline")
    try:
        res = compare(sc, out, args.step, args.fmu_dir, args.master, progress=sys.stderr.isatty(), against=against)
    except ValueError as exc:
        print(f"auvbf: error: {exc}", file=sys.stderr)
        return 2
    if against == "known":
        rows = [("", "min alt m", "rms alt err m", "max alt err m", "settle s", "max |M|")]
        for key, c in res["controllers"].items():
            rows.append((key, _fmt(c["min_altitude_m"], ".2f"), _fmt(c["rms_altitude_error_m"], ".3f"),
                         _fmt(c["max_abs_altitude_error_m"], ".2f"), _fmt(c["settle_time_s"], ".2f"),
                         _fmt(c["max_abs_M"], ".1f")))
    else:
        rows = [("", "settle s", "rms z_F", "max z_F", "max |M|", "int |M|", "int |X|")]
        for key, c in res["controllers"].items():
            rows.append((key, _fmt(c["settle_time_s"], ".2f"), _fmt(c["rms_z_F_settled"], ".4f"),
                         _fmt(c["max_abs_z_F_settled"], ".4f"), _fmt(c["max_abs_M"], ".1f"),
                         _fmt(c["int_abs_M"], ".1f"), _fmt(c["int_abs_X"], ".1f")))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    what = "bottom measured vs known in advance" if against == "known" else "adaptive vs baseline"
    print(f"{sc.name}: {what}, h = {res['step_s']:g} s; results in {out}/")
    for r in rows:
        print("  " + "  ".join(x.rjust(w) for x, w in zip(r, widths)))
    if res.get("plot_error"):
        print(f"auvbf: warning: figure not drawn: {res['plot_error']}", file=sys.stderr)
    failed = [k for k, c in res["controllers"].items() if c["status"] != "ok"]
    for k in failed:
        print(f"auvbf: {sc.name} with the {k} controller failed: {' '.join(str(res['controllers'][k]['reason']).split())}",
              file=sys.stderr)
    if any(c.get("interrupted") for c in res["controllers"].values()):
        return 130                                  # Ctrl-C: 128 + SIGINT; what ran is in compare.json
    return 1 if failed else 0


def add_cli(subparsers):
    """Register ``auvbf compare``."""
    p = subparsers.add_parser("compare", help="run a scenario with the adaptive and the baseline controller",
                              description=__doc__.split("\n\n")[2].strip())
    p.add_argument("scenario", help="slope, sine, ... or a scenario .toml file")
    p.add_argument("--out", default=None, help="output folder (default: out/compare-SCENARIO)")
    p.add_argument("--step", type=float, default=None, help="communication step h in s (default: the scenario's)")
    p.add_argument("--master", choices=("gauss-seidel", "jacobi"), default="gauss-seidel")
    p.add_argument("--fmu-dir", default="dist", help="folder with the FMUs (built if missing; default: dist)")
    p.add_argument("--against", choices=AGAINST, default=None,
                   help="compare with the baseline controller, or (path = 'measured') with the same bottom known in "
                        "advance (default: known for a measured path, else baseline)")
    p.set_defaults(func=_cmd_compare)
    return p
