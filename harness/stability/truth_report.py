"""``auvbf stability`` of a scenario whose system flies the 6-DOF truth plant (docs/EQUATIONS.md 25).

:func:`run_truth_stability` analyses every straight operating point of
:func:`harness.stability.truth_modes.truth_points` (the level track, the scenario path's steepest descent
and climb), writes ``stability.json`` (every figure with its unit in its key or in ``units``) and
the figures, and returns the report.  The top-level ``eigenvalues``, ``stable``, ``margins`` are
those of the level track, as in the paper loop's report.
"""
import pathlib
import time

from harness.stability.systems import StabilityError
from harness.stability.truth import (DIFF_STEP, NEWTON_TOL, TRIM_RUN_S, Z_REF_M, jacobi_guess, linearize_check,
                                     loop_linearize, loop_system, loop_trim)
from harness.stability.truth_modes import (channel_margins, check_modes, decay_check, loop_step_limit,
                                           step_limit_check, name_modes, truth_points)

__all__ = ["run_truth_stability", "TRUTH_FIGURES", "UNITS"]

#: Figures written (file names).
TRUTH_FIGURES = ("truth_eigenvalues.png", "truth_decay.png")
#: The units of the report's figures.
UNITS = {"lambda": "[1/s, rad/s] (continuous equivalent log(z)/h: real part decay rate, imaginary part frequency)",
         "z": "[1, 1] (discrete eigenvalue of the one-step map)", "wn_rad_s": "rad/s", "time_constant_s": "s",
         "period_s": "s", "damping": "1", "theta_F_rad": "rad", "gain_margin_db": "dB", "phase_margin_deg": "deg",
         "crossover": "rad/s", "step": "s", "states": "m, rad, m/s, rad/s; thrusts N; delta rad; n 1/s; y_int s; "
         "psi_int rad.s; X_held N; M_held N.m; s_rate m/s; q_c rad/s; r_c rad/s2"}


def _point(scenario, label, theta_F, guess=None):
    t0 = time.perf_counter()
    lp = loop_system(scenario, theta_F=theta_F, label=label)
    tr = loop_trim(lp, guess=guess)
    lin = loop_linearize(lp, tr["x"])
    modes = name_modes(lin)
    rep = {"label": label, "theta_F_rad": theta_F, "step_s": lp.h,
           "state": dict(zip(lp.names, (float(v) for v in tr["x"]))),
           "commands": dict(zip((f"c_{c}" for c in lp.channel_names), (float(v) for v in lp.commands(tr["x"])))),
           "residual": tr["residual"], "trim_run_residual": tr["run_residual"],
           "newton_iterations": tr["newton_iterations"],
           "spectral_radius": lin.rho, "stable": lin.stable, "spectral_radius_decaying": lin.rho_decaying,
           "neutral_modes": [{"state": st, "abs_z_minus_1": d} for st, d in lin.neutral_states()],
           "eigenvalues": [m["lambda"] for m in modes if m["lambda"] is not None],
           "modes": modes, "kinks": lin.kinks, "branch_eigenvalues": lin.branch_eigenvalues,
           "stable_every_branch": bool(lin.stable and all(b["spectral_radius"] < 1.0
                                                               for b in lin.branch_eigenvalues.values())),
           "margins": channel_margins(lin), "jacobian_check": linearize_check(lin),
           "wall_s": time.perf_counter() - t0}
    return lin, tr, rep


def run_truth_stability(scenario, out_dir, plots=True, decay=True, step_limit=True):
    """The truth-loop analysis of ``scenario``; writes ``out_dir/stability.json`` and the figures; returns the report.

    Parameters
    ----------
    scenario : harness.scenario.Scenario
    out_dir : path
    plots : bool
        Write :data:`TRUTH_FIGURES`.
    decay : bool
        Run the predicted-against-simulated checks (``decay_checks``).
    step_limit : bool
        Search the step limit and check it on the nonlinear loop (``step_limit``).
    """
    t_all = time.perf_counter()
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    loop_system(scenario)                 # a system the analysis cannot take is refused here, once
    points, failed, lins = [], [], {}
    timing = {}
    for label, th in truth_points(scenario):
        try:
            lin, tr, rep = _point(scenario, label, th)
        except (StabilityError, ArithmeticError, ValueError) as exc:
            failed.append({"label": label, "theta_F_rad": th, "reason": str(exc)})
            continue
        points.append(rep)
        lins[label] = (lin, tr)
        timing[f"point {label}"] = rep["wall_s"]
    if "level" not in lins:
        raise StabilityError(f"{scenario.name}: no trim on the level track ({failed})")
    lin, tr = lins["level"]
    prim = points[0]
    report = {
        "scenario": scenario.name, "description": scenario.description, "system": scenario.system,
        "analysis": "truth loop (harness/stability/truth.py): the system file's FMUs as python-control systems "
                    "from the slaves' own code, interconnected by signal name, Gauss-Seidel one-step map",
        "units": UNITS, "primary_point": "level",
        "eigenvalues": prim["eigenvalues"], "eigenvalues_unit": "[1/s, rad/s]",
        "modes": prim["modes"], "stable": prim["stable"], "spectral_radius": prim["spectral_radius"],
        "spectral_radius_decaying": prim["spectral_radius_decaying"], "neutral_modes": prim["neutral_modes"],
        "margins": prim["margins"], "operating_points": points, "failed_points": failed,
        "method": {
            "systems": "one control.nlsys per FMU (dt = h): plant update = fmu_6dof.dynamics.step over h with the "
                       "inputs held, outputs = Vehicle.measure; controllers: evaluate at the inputs, advance(h)",
            "interconnect": "control.interconnect by the system file's connections (signal names); a static mixer "
                            "adds a disturbance at each actuator channel of the plant",
            "error_coordinates": "the bottom follower's s dropped (put back at 0 each step), the plant's x, z measured "
                                 "along the path from the target; Euler angles for the attitude",
            "trim": f"{TRIM_RUN_S:g} s run from the path at u_d, then Newton to max |F(x) - x| < {NEWTON_TOL:g}; "
                    f"the path is the straight line of angle theta_F through (0, {Z_REF_M:g} m); no seabed, "
                    "noise and current drift off; the mean and cross currents kept",
            "adaptation": ("the paper law's 13 estimates frozen at the controller's initial values (adapt = false); "
                           "the extended law's estimates (EQUATIONS 26: W_zG_hat, B_minus_W_hat, M_trim_hat), its "
                           "integral action, stay states when the scenario adapts them"
                           if lin.loop.kinds[lin.loop.ctrl_role] == "controller" else
                           "none (the baseline bottom follower: s and its three integrators are its states)"),
            "master": "gauss-seidel (the system file's order); step_limit_jacobi: the same scan under the Jacobi "
                      "master (every FMU on the values of t_n: the controllers' commands held one step, 25.7)",
            "linearisation": f"central differences, step {DIFF_STEP:g} x max(1, |x_j|); cross-checked against "
                             "control.linearize of the interconnection (one-sided, eps 1e-7) in the reduced "
                             "coordinates (jacobian_check, row-normalised, outside the kink columns)",
            "modes": "continuous equivalents lambda = log(z)/h; named by participation factors |v_i w_i| summed "
                     "over state groups (heave-pitch, surge, sway-yaw, roll, actuator, adaptation); a neutral mode "
                     "(| |z| - 1 | < 1e-6 on an estimate: the trim is one of a set of equilibria, EQUATIONS 25.9) "
                     "neither decays nor grows and is left out of 'stable' (spectral_radius_decaying < 1), listed "
                     "in neutral_modes",
            "margins": "each channel's loop broken at the plant input, the other channels closed; L = -(u -> c), "
                       "discrete (dt = h); gain and phase margins and min |1 + L| on a 40000-point log grid "
                       "(1e-5 rad/s to pi/h) of L's modal sum; gain_interval from the eigenvalues of A - B C + k B C",
        },
    }
    if step_limit:
        t0 = time.perf_counter()
        sl = loop_step_limit(scenario, 0.0, tr["x"], scenario.step_s)
        if sl["limit_s"]:
            try:
                sl["nonlinear_check"] = step_limit_check(scenario, 0.0, tr["x"], sl["limit_s"])
                sl["nonlinear_check_note"] = ("the nonlinear loop (the same one-step map, not linearised) at 0.8 and "
                                              "1.25 x the limit, from its trim + 1e-3 along the dominant mode, "
                                              "200 steps: decays = the last fifth's deviation below the start's")
            except (StabilityError, ArithmeticError, ValueError) as exc:
                sl["nonlinear_check"] = {"failed": str(exc)}
        report["step_limit"] = sl
        timing["step limit scan"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        try:
            lj = loop_system(scenario, master="jacobi")
            trj = loop_trim(lj, guess=jacobi_guess(lj, lin.loop, tr["x"]))
            report["step_limit_jacobi"] = loop_step_limit(scenario, 0.0, trj["x"], scenario.step_s, master="jacobi")
        except (StabilityError, ArithmeticError, ValueError) as exc:
            report["step_limit_jacobi"] = {"master": "jacobi", "failed": str(exc)}
        timing["step limit scan (jacobi)"] = time.perf_counter() - t0
    if decay:
        t0 = time.perf_counter()
        # the adapting loop beside the frozen one (the adaptive law only: the baseline has no estimates)
        la = loop_system(scenario, adapt=True) if lin.loop.kinds[lin.loop.ctrl_role] == "controller" else None
        checks = []
        for m in check_modes(lin):
            try:
                checks.append(decay_check(lin, m, adapt_loop=la))
            except (ArithmeticError, ValueError) as exc:
                checks.append({"mode": m["name"], "failed": str(exc)})
        roll = [m for m in check_modes(lin) if m["name"] == "roll"]
        if roll:
            r = decay_check(lin, roll[0], amplitude=0.02)
            r["note"] = "the roll's damping is quadratic (K_pp p|p|): at a larger amplitude it decays faster"
            checks.append(r)
        report["decay_checks"] = checks
        timing["decay checks"] = time.perf_counter() - t0
    report["figures"] = []
    if plots:
        t0 = time.perf_counter()
        report["figures"] = _plots(report, out_dir)
        timing["figures"] = time.perf_counter() - t0
    timing["total"] = time.perf_counter() - t_all
    report["wall_s"] = timing
    from harness.outputs.results import write_json
    write_json(out_dir / "stability.json", report)
    return report


def _plots(report, out_dir):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    files = []
    fig, ax = plt.subplots(figsize=(7, 5))
    colors = {"heave-pitch": "C0", "surge": "C1", "sway-yaw": "C2", "roll": "C3", "actuator": "C7", "adaptation": "C4",
              "other": "k"}
    for pt in report["operating_points"]:
        mk = {"level": "o", "descent": "v", "climb": "^"}.get(pt["label"], "s")
        for m in pt["modes"]:
            if m["lambda"] is None or m["lambda"][0] < -20:
                continue
            ax.plot(m["lambda"][0], m["lambda"][1], mk, color=colors.get(m["name"], "k"), mfc="none")
            ax.plot(m["lambda"][0], -m["lambda"][1], mk, color=colors.get(m["name"], "k"), mfc="none")
    for g, c in colors.items():
        ax.plot([], [], "o", color=c, mfc="none", label=g)
    ax.axvline(0.0, color="k", lw=0.5)
    ax.set_xlabel("decay rate Re(lambda) (1/s)")
    ax.set_ylabel("frequency Im(lambda) (rad/s)")
    ax.set_title(f"{report['scenario']}: modes of the truth loop (o level, v descent, ^ climb)")
    ax.legend(fontsize=8)
    f = out_dir / TRUTH_FIGURES[0]
    fig.savefig(f, dpi=110)
    plt.close(fig)
    files.append(str(f))
    if report.get("decay_checks"):
        fig, ax = plt.subplots(figsize=(7, 5))
        for c in report["decay_checks"]:
            if "failed" in c:
                continue
            ax.plot(c["predicted_sigma_1_s"], c["predicted_omega_rad_s"], "o", mfc="none", color="C0")
            ax.plot(c["simulated_sigma_1_s"], c["simulated_omega_rad_s"], "x", color="C3")
            ax.annotate(f"{c['mode']} ({c['signal']})", (c["predicted_sigma_1_s"], c["predicted_omega_rad_s"]),
                        fontsize=7)
        ax.plot([], [], "o", mfc="none", color="C0", label="predicted (linearisation)")
        ax.plot([], [], "x", color="C3", label="simulated (nonlinear loop, fitted)")
        ax.set_xlabel("decay rate (1/s)")
        ax.set_ylabel("frequency (rad/s)")
        ax.legend(fontsize=8)
        ax.set_title(f"{report['scenario']}: predicted against simulated")
        f = out_dir / TRUTH_FIGURES[1]
        fig.savefig(f, dpi=110)
        plt.close(fig)
        files.append(str(f))
    return files
