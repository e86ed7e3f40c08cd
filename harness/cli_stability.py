"""``auvbf stability SCENARIO``: the command and its text (:mod:`harness.cli` registers it).

The analysis is :func:`harness.stability.run_stability` (the paper's 3-DOF loop, docs/EQUATIONS.md 10.1) or
:func:`harness.stability.truth_report.run_truth_stability` (a system file with the 6-DOF plant, section 25);
this module prints what they found.  Kept apart from :mod:`harness.cli` so that the command line's module stays
short; nothing here is imported until the command runs.
"""
import pathlib

__all__ = ["eigenvalue_text", "margin_text"]


def _fmt(v, missing):
    return missing if v is None else f"{v:.4g}"


def eigenvalue_text(eigenvalues):
    """The eigenvalues [[re, im], ...] of the continuous-time linearisation as text: a real one as "-0.5", a complex
    pair once as "-0.5 +- 1.2j" (1/s; the imaginary part in rad/s)."""
    out, seen = [], set()
    for re_, im in eigenvalues:
        if im < 0 and (re_, -im) in seen:
            continue
        seen.add((re_, im))
        out.append(f"{re_:.4g}" if im == 0 else f"{re_:.4g} +- {abs(im):.4g}j")
    return ", ".join(out)


def margin_text(channel, m):
    """One loop's margins (harness.stability.margins) as a sentence: a missing lower gain margin is "none (stable
    down to zero gain)", a missing upper one "infinite", a missing phase margin "infinite (no gain crossover)"."""
    lo, up = m.get("gain_margin_lower_db"), m.get("gain_margin_upper_db")
    lower = "none (stable down to zero gain)" if lo is None else f"{lo:.4g} dB (x{10 ** (lo / 20):.3g})"
    upper = "infinite" if up is None else f"+{up:.4g} dB (x{10 ** (up / 20):.3g})"
    pm = m.get("phase_margin_deg")
    phase = "infinite (no gain crossover)" if pm is None else f"{pm:.4g} deg"
    da = m.get("disk_alpha")
    return (f"loop broken at {channel}: gain margin lower {lower}, upper {upper}; phase margin {phase}; "
            f"disk margin alpha {'infinite' if da is None else f'{da:.4g}'}")


def _cmd_stability(args):
    """Run ``auvbf stability`` (:func:`harness.stability.run_stability`); print a summary.

    Parameters
    ----------
    args : argparse.Namespace
        ``scenario``, ``out``, ``engine``, ``fmu_dir``, ``no_plots``, ``no_mission``.

    Returns
    -------
    int
        0 when the reference point is stable (with design = "sampled": the design's one-step map at the
        scenario's step) and the co-simulation confirms
        the step limit of both master orders, else 1.  The mission step limit
        is information: a mission limit below the linear one does not make
        the command fail.
    """
    import functools
    from harness.scenario import load_scenario
    scenario = load_scenario(args.scenario)
    out = args.out or f"out/stability-{scenario.name}"
    from harness.outputs.results import check_output_dir
    check_output_dir(out)                     # refused before the linearisation and the runs
    if not scenario.default_system:
        from harness.stability.truth import is_truth_system
        if not is_truth_system(scenario):
            from harness.scenario import ScenarioError
            raise ScenarioError(f"{scenario.source}: 'auvbf stability' linearises the two-FMU loop of closed_loop.toml, "
                                f"the 6-DOF truth loop (a system with AUV6DOF.fmu) and any system file of one plant, "
                                f"one bottom follower and FMUs of the kinds in harness.stability.kinds.SUPPORTED_KINDS; "
                                f"this scenario runs {pathlib.Path(scenario.system).name} ({', '.join(scenario.roles)})")
        # --- the truth loop (docs/EQUATIONS.md 25): the system file's FMUs as python-control systems ---
        from harness.stability.truth_report import run_truth_stability
        from harness.stability.systems import StabilityError
        try:
            rep = run_truth_stability(scenario, out, plots=not getattr(args, "no_plots", False))
        except StabilityError as exc:
            from harness.scenario import ScenarioError
            raise ScenarioError(f"{scenario.source}: 'auvbf stability': {exc}") from None
        adaptation = ("adaptation frozen" if "frozen" in rep["method"]["adaptation"] else "no adaptation (baseline)")

        def neutral(pt):
            nm = pt.get("neutral_modes") or []
            return ("" if not nm else f"; over the modes that decay {pt['spectral_radius_decaying']:.6f}, "
                    f"{len(nm)} neutral (an estimate along which the trim is one of a set of equilibria, "
                    "EQUATIONS 25.9: " + ", ".join(f"{m['state']}, |z| - 1 = {m['abs_z_minus_1']:.2g}" for m in nm)
                    + ")")
        print(f"{scenario.name}: truth loop ({pathlib.Path(scenario.system).name}: {', '.join(scenario.roles)}), "
              f"level track, {adaptation}, h = {scenario.step_s:g} s: "
              f"{'stable' if rep['stable'] else 'NOT stable'} (spectral radius {rep['spectral_radius']:.6f}"
              f"{neutral(rep)})")
        for pt in rep["operating_points"]:
            print(f"  {pt['label']} (theta_F = {pt['theta_F_rad']:+.4f} rad): spectral radius "
                  f"{pt['spectral_radius']:.6f}{neutral(pt)}, {'stable' if pt['stable'] else 'NOT stable'}; slowest modes "
                  "(decay 1/s, frequency rad/s):")
            for m in [m for m in pt["modes"] if m["lambda"] is not None][:6]:
                print(f"    {m['name']:<11} {m['lambda'][0]:+.4g} 1/s {m['lambda'][1]:+.4g} rad/s  "
                      f"(damping {_fmt(m['damping'], 'n/a')}, time constant {_fmt(m['time_constant_s'], 'inf')} s)")
            jc = pt["jacobian_check"]
            print(f"    Jacobian: control.linearize against central differences, max rel diff {jc['max_rel_diff']:.3g} "
                  f"(kink columns {', '.join(k['state'] for k in pt['kinks']) or 'none'}: "
                  f"{_fmt(jc['max_rel_diff_kink_columns'], 'n/a')}); every one-sided branch "
                  f"{'stable' if pt['stable_every_branch'] else 'NOT stable'}")
        for pt in rep["failed_points"]:
            print(f"  {pt['label']} (theta_F = {pt['theta_F_rad']:+.4f} rad): no trim ({pt['reason']})")
        for ch, m in rep["margins"].items():
            gm_db, pm_deg = m["gain_margin_db"], m["phase_margin_deg"]
            gm = ("inf (no phase crossover)" if gm_db is None else
                  f"{gm_db:.4g} dB at {_fmt(m['phase_crossover_rad_s'], 'n/a')} rad/s")
            pm = ("inf (no gain crossover)" if pm_deg is None else
                  f"{pm_deg:.4g} deg at {_fmt(m['gain_crossover_rad_s'], 'n/a')} rad/s")
            print(f"  loop broken at {ch} ({m['unit']}): gain margin {gm}, phase margin {pm}, "
                  f"min |1 + L| {_fmt(m['stability_margin'], 'n/a')} (1); stable for command gains "
                  f"{_fmt(m['gain_interval'][0], '< 0.001')} to {_fmt(m['gain_interval'][1], '> 1000')} (1)")
        sl = rep.get("step_limit")
        if sl:
            print(f"  largest stable step (Gauss-Seidel, linearised at each step's own trim): "
                  f"{_fmt(sl['limit_s'], 'none')} s ({sl['status']}; first failing {_fmt(sl['first_unstable_s'], 'n/a')} s"
                  f"{': ' + sl['first_failing_reason'] if sl.get('first_failing_reason') else ''})")
            nc = sl.get("nonlinear_check") or {}
            if nc and "failed" not in nc:
                print("    nonlinear loop from its trim + 1e-3 along the dominant mode, 200 steps: " + ", ".join(
                    f"{k} the limit ({v['step_s']:.4g} s) {'decays' if v['decays'] else 'does NOT decay'}"
                    for k, v in nc.items()))
        sj = rep.get("step_limit_jacobi")
        if sj:
            print("  largest stable step (Jacobi: the commands held one step more): "
                  + (f"failed ({sj['failed']})" if "failed" in sj else
                     f"{_fmt(sj['limit_s'], 'none')} s ({sj['status']}; first failing "
                     f"{_fmt(sj['first_unstable_s'], 'n/a')} s"
                     f"{': ' + sj['first_failing_reason'] if sj.get('first_failing_reason') else ''})"))
        for c in rep.get("decay_checks", []):
            if "failed" in c:
                print(f"  decay check {c['mode']}: failed ({c['failed']})")
                continue
            print(f"  decay {c['mode']:<11} predicted {c['predicted_sigma_1_s']:+.4g} 1/s {c['predicted_omega_rad_s']:.4g} "
                  f"rad/s, simulated {c['simulated_sigma_1_s']:+.4g} 1/s {c['simulated_omega_rad_s']:.4g} rad/s "
                  f"({c['signal']}, {c['amplitude']:g}; rel err {_fmt(c['sigma_rel_err'], 'n/a')}, "
                  f"{_fmt(c['omega_rel_err'], 'n/a')})"
                  + (f"; the adapting loop differs by {_fmt(c['adapting_sigma_rel_diff'], 'n/a')}, "
                     f"{_fmt(c.get('adapting_omega_rel_diff'), 'n/a')} (rel)" if "adapting_sigma_1_s" in c else ""))
        print("  wall: " + ", ".join(f"{k} {v:.1f} s" for k, v in rep["wall_s"].items()))
        print(f"  wrote {pathlib.Path(out) / 'stability.json'}")
        for f in rep["figures"]:
            print(f"  wrote {f}")
        return 0 if rep["stable"] else 1
    from harness.stability import STEP_FACTORS, Z_OFFSET_M, run_stability
    if getattr(args, "engine", "fmu") == "sampled":
        from harness.engines.sampled import run_sampled
        runner = run_sampled
    else:
        from harness.engines.cosim import fmu_paths, run_cosim
        fmu_dir = getattr(args, "fmu_dir", "dist")
        if not all(p.exists() for p in fmu_paths(fmu_dir)):
            from harness.fmubuild import build_all
            build_all(fmu_dir)
        runner = functools.partial(run_cosim, fmu_dir=fmu_dir)
    rep = run_stability(scenario, out, runner=runner, plots=not getattr(args, "no_plots", False),
                        mission=not getattr(args, "no_mission", False))
    ev = eigenvalue_text(rep["eigenvalues"])
    # --- summary labels: with design = "sampled" the paper-law lines are labelled, the linear limit is the map's ---
    sdl = rep.get("sampled_design_linear")
    paper_tag = " [paper law with these gains, not this scenario's design]" if sdl else ""
    stable = rep.get("paper_law_stable", rep["stable"])
    print(f"{scenario.name}: straight line, true parameters: {'stable' if stable else 'UNSTABLE'}{paper_tag}")
    print(f"  eigenvalues of the linearised loop (1/s, real +- imaginary rad/s): {ev}")
    for ch, m in rep["margins"].items():
        print("  " + margin_text(ch, m))
    def confirms(m):
        conf = rep["cosim_checks"]["step_limit"].get(m, {}).get("confirmed")
        return (f"co-simulation at {STEP_FACTORS[0]}x / {STEP_FACTORS[1]}x: "
                + ("not computed" if conf is None else "confirms" if conf else "does NOT confirm"))
    for m, h in rep["max_stable_step_s"].items():
        print(f"  largest stable step ({m}){' of the paper law' if sdl else ''}: {_fmt(h, 'none')} s"
              + ("" if sdl else f" ({confirms(m)})"))
    sl = rep["step_limits"]
    if sdl:
        print(f"  linear step limit ({sdl['master']}): {_fmt(sl['by_master'][sdl['master']]['linear_s'], 'none')} s "
              f"[sampled design's own one-step map, linearised around its straight-line trim, adaptation frozen; "
              f"{sdl['status']}; rho {_fmt(sdl['rho_at_scenario_step'], 'n/a')} at the scenario's "
              f"{scenario.step_s:g} s; {'one crossing' if sdl['single_crossing'] else 'SEVERAL crossings'} of "
              f"rho = 1 on the {len(sdl['scan'])}-step scan; {sdl['wall_s']:.1f} s wall] ({confirms(sdl['master'])})")
    else:
        print(f"  linear step limit ({sl['master']}): {_fmt(sl['linear_s'], 'none')} s "
              f"[paper law: ZOH of its linearisation around the straight line, adaptation frozen]")
    for m, r in rep.get("mission_step_limit", {}).items():
        lim = (f">= {r['limit_s']:.4g} s" if r["status"] == "at least h_hi" else
               f"{r['limit_s']:.4g} s (fails at {r['first_failing_s']:.4g} s)" if r["limit_s"] is not None else
               f"none ({r['reason']})")
        print(f"  mission step limit ({m}, whole scenario converges): {lim} beside the linear "
              f"{_fmt(sl['by_master'][m]['linear_s'], 'none')} s; {len(r['runs'])} runs, {r['wall_s']:.0f} s wall")
    law = " (paper law's)" if sdl else ""
    print(f"  Jacobian cross-check{law}: max rel diff {rep['jacobian_max_rel_diff']:.3g}")
    print(f"  linear{law} vs co-simulation z_F from a {Z_OFFSET_M} m offset: max |diff| "
          f"{_fmt(rep['linear_vs_cosim_max_abs_diff_m'], 'n/a')} m")
    # --- end summary labels ---
    print(f"  wrote {pathlib.Path(out) / 'stability.json'}")
    for f in rep.get("figures", []):
        print(f"  wrote {pathlib.Path(out) / f}")
    ok = rep["stable"] and all(c.get("confirmed") is not False for c in rep["cosim_checks"]["step_limit"].values())
    return 0 if ok else 1
