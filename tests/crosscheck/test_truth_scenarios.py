"""The shipped scenarios on the 6-DOF truth plant (issue 19; docs/EQUATIONS.md 17-19) on the plain-Python loop.

``harness.engines.sampled.run_sampled`` drives the FMUs' own slave classes (plant, heading autopilot,
controller of harness/systems/closed_loop_6dof.toml) as the master drives the FMUs, bit for bit
(tests/harness/test_system_n.py); so these runs are the FMU runs without the FMI cost.

* ``bottom-measured-6dof`` (REMUS 100 with fins at 1.5 m/s over the real transect, path built from
  the sensors): over its first minute the true altitude stays far above min_altitude, the rms
  altitude error after the first entry into the 1 m band is bounded, the heading autopilot holds
  the track in the 0.2 m/s cross current, and fins and propeller stay within their limits; and what
  the controller and the autopilot are told of the vehicle is the plant preset's, derived there
  independently (fmu_6dof.params, fmu_6dof.model).
* ``slope-6dof``, ``sine-6dof``: they load onto the 3-FMU system and their first 20 s run.
"""
import math

import numpy as np
import pytest

from harness.outputs.metrics import summarize
from harness.engines.sampled import run_sampled
from harness.scenario import load_scenario


@pytest.fixture(scope="module")
def first_minute():
    sc = load_scenario("bottom-measured-6dof")
    return sc, run_sampled(sc, sc.step_s, "gauss-seidel", t_end=60.0)


def test_bottom_measured_6dof_first_minute(first_minute):
    sc, r = first_minute
    assert r.status == "ok", r.reason
    assert r.steps == 1200
    c = r.columns
    cp, pp = sc.controller, sc.params("plant")
    m = summarize(c, cp.u_d, target_altitude=cp.altitude_d)
    # measured (plain loop, 20 Hz, Gauss-Seidel): least altitude 7.82 m, rms error 0.195 m after the first entry
    # into the band at 5.6 s (the 2 m descent from the start), largest 0.99 m (that entry)
    assert m["min_altitude_m"] > cp.min_altitude
    assert m["min_altitude_m"] >= 7.3
    assert m["rms_altitude_error_m"] <= 0.30
    t = c["time"]
    late = t >= 20.0
    err = c["altitude_true"][late] - cp.altitude_d
    assert np.sqrt(np.mean(err ** 2)) <= 0.30                  # measured 0.175 m from 20 s on
    assert np.max(np.abs(err)) <= 1.0                          # measured 0.63 m
    # the heading autopilot on the northbound track in the 0.2 m/s cross current: measured 0.53 m at most (the
    # start), 0.015 m from 30 s on
    assert np.max(np.abs(c["y_track"][t >= 30.0])) <= 0.1
    np.testing.assert_array_equal(c["y_track"], c["y"])        # the track is x = north through the origin
    # the fins and the propeller within their limits: commanded (the controllers clip) and applied (the plant's servos)
    tol = 1e-12
    assert np.max(np.abs(c["delta_s"])) <= cp.delta_s_max + tol    # measured 0.217 rad
    assert np.max(np.abs(c["delta_r"])) <= sc.params("heading").delta_max + tol
    for k in ("delta_s_applied", "delta_r_applied"):
        assert np.max(np.abs(c[k])) <= pp.fin_delta_max + tol, k     # measured 0.21, 0.11 rad
    assert np.all(c["n_prop"] <= cp.n_max + tol) and np.all(c["n_prop"] >= -cp.n_max - tol)
    assert np.max(np.abs(c["n_applied"])) <= cp.n_max + tol
    # never near the 3.8 deg of angle of attack past which the fins cannot hold the hull (the scenario's comments)
    assert np.max(np.abs(c["theta"])) <= 0.45                  # measured 0.33 rad (the 20 deg path)
    assert np.max(np.abs(c["phi"])) <= 0.25                    # measured 0.17 rad (the propeller torque)
    assert np.min(c["u"]) >= 0.95 and np.abs(c["u"][-1] - cp.u_d) <= 0.02   # measured 0.990 (the spin-up), 1.5


def test_bottom_measured_6dof_is_told_the_plant_preset():
    from auvcore.model import GRAVITY
    from fmu_6dof.params import coefficient
    sc = load_scenario("bottom-measured-6dof")
    cp, pp, hp = sc.controller, sc.params("plant"), sc.params("heading")
    assert pp.vehicle == "remus100" and pp.active_actuators() == "fins" == cp.actuators
    # the pair of fins' small-angle moment derivative K x_fin, K = rho C_L_alpha S_fin (EQUATIONS 17.5): Prestero's
    # M_uuds = N_uudr = -6.15 kg/rad, to the table's three digits (x_fin is rounded to -0.638 m there)
    k = coefficient(pp, "rho") * coefficient(pp, "C_L_alpha") * coefficient(pp, "S_fin")
    assert k * coefficient(pp, "x_fin") == pytest.approx(cp.M_uuds, rel=1e-4)
    assert k * coefficient(pp, "x_fin") == pytest.approx(hp.N_uudr, rel=1e-4)
    assert cp.delta_s_max == pp.fin_delta_max == hp.delta_max
    for told, plant in (("n_max", "n_max"), ("rho", "rho"), ("prop_D", "prop_D"), ("prop_KT0", "K_T0"),
                        ("prop_KT1", "K_T1")):
        assert getattr(cp, told) == coefficient(pp, plant), told
    assert (cp.wake_fraction, cp.thrust_deduction) == (pp.wake_fraction, pp.thrust_deduction)
    # nothing told of the restoring moment (issue 27, EQUATIONS 26): adapted from 0 within W x the hull radius, which
    # holds the plant's W z_G; the heave model and the estimates are Prestero's, unscaled
    assert cp.W_zG_known == 0.0 and cp.adapt_restoring and cp.W_zG_hat0 == 0.0
    assert coefficient(pp, "m") * GRAVITY * coefficient(pp, "z_G") < cp.W_zG_max
    assert cp.adapt_buoyancy and cp.B_minus_W_known == 0.0 and abs(coefficient(pp, "B_minus_W")) < cp.B_minus_W_max
    m = coefficient(pp, "m")
    assert cp.m_w == pytest.approx(m - coefficient(pp, "Z_wdot"), abs=1e-9)
    assert cp.m_uq == pytest.approx(m + coefficient(pp, "Z_uq"), abs=1e-9)
    assert (cp.Z_uw, cp.Z_wabsw) == (coefficient(pp, "Z_uw"), coefficient(pp, "Z_ww"))
    assert cp.m_u_hat0 == pytest.approx(m - coefficient(pp, "X_udot"), abs=1e-9)
    assert cp.m_q_hat0 == pytest.approx(coefficient(pp, "I_y") - coefficient(pp, "M_qdot"), abs=1e-9)
    assert cp.M_uw_hat0 == -coefficient(pp, "M_uw")            # even in q: the sign flips (EQUATIONS 3)
    assert hp.Kp_psi == pytest.approx((coefficient(pp, "I_z") - coefficient(pp, "N_rdot")) * (0.8 * 1.5 *
                                      (160.0 / 30.48) ** (1.0 / 3.0)) ** 2, rel=1e-3)


@pytest.mark.parametrize("name", ["slope-6dof", "sine-6dof"])
def test_6dof_scenarios_load_and_run(name):
    sc = load_scenario(name)
    assert sc.roles == ("plant", "heading", "controller")
    r = run_sampled(sc, sc.step_s, "gauss-seidel", t_end=20.0)
    assert r.status == "ok", r.reason
    assert r.steps == 400
    c = r.columns
    pp = sc.params("plant")
    for k in ("z", "theta", "y", "psi", "M", "X", "delta_r", "s"):
        assert np.all(np.isfinite(c[k])), k
    for k in ("T1_applied", "T2_applied"):
        assert np.all(c[k] <= pp.T_fwd_max + 1e-12) and np.all(c[k] >= -pp.T_rev_max - 1e-12), k
    assert np.max(np.abs(c["delta_r_applied"])) <= pp.fin_delta_max + 1e-12
    assert np.max(np.abs(c["theta"])) < math.pi / 2               # from the paper's 60 deg nose-down start


# issue 25 (Prestero's lateral drag, the psi fix, the heading autopilot's attitude fade): 94.50, 61.85 s before;
# 94.10, 61.55 s with W z_G told; issue 27 (the extended law, nothing told: docs/adaptive_truth.md): 127.70, 57.40 s;
# issue 27 round 3 (the law tuned by docs/law_tuning.py, EQUATIONS 26.8): 95.05, 58.00 s; round 4 (retuned with the
# stability margin in the objective, docs/law_tuning.md section 3): 93.70, 59.25 s
@pytest.mark.parametrize("name, settle_s", [("slope-6dof", 93.70), ("sine-6dof", 59.25)])
def test_the_6dof_scenarios_meet_the_issue_numbers_over_the_whole_mission(name, settle_s):
    """Issue 19's figures for the shipped 6-DOF scenarios, the whole mission at 20 Hz: converged
    (harness.campaigns.sweep.convergence), last-quarter |z_F| <= 0.05 m, last-quarter cross-track
    <= 0.5 m, the thrusters' moment and force never beyond their limits; the settle time as
    docs/truth_results.md records it (to the step)."""
    from harness.campaigns.sweep import convergence
    sc = load_scenario(name)
    r = run_sampled(sc, sc.step_s, "gauss-seidel")
    assert r.status == "ok", r.reason
    c = r.columns
    conv = convergence(c, sc.controller.u_d)
    m = summarize(c, sc.controller.u_d)
    assert conv["converged"], conv
    assert conv["settle_time_s"] == pytest.approx(settle_s, abs=0.5 * sc.step_s)
    assert m["last_quarter_max_abs_z_F"] <= 0.05
    assert m["last_quarter_max_abs_cross_track_m"] <= 0.5
    pp = sc.params("plant")
    M_lim = pp.thruster_d * (pp.T_fwd_max + pp.T_rev_max)
    assert np.nanmax(np.abs(c["M_applied"])) <= M_lim * (1 + 1e-12)
    T = np.concatenate([c["T1_applied"], c["T2_applied"]])
    assert np.nanmax(T) <= pp.T_fwd_max * (1 + 1e-12) and np.nanmin(T) >= -pp.T_rev_max * (1 + 1e-12)
    assert np.nanmax(np.abs(c["delta_r_applied"])) <= pp.fin_delta_max * (1 + 1e-12)
