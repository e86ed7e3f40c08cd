"""Controller parameters: gains, approach angle, adaptation, what it is told.

Defaults are the slope scenario's values (scenarios/slope.toml): the printed
gains of section 4.1 except k5 (ERRATA E17, docs/EQUATIONS.md section 8).
Standard library only (bundled into the controller FMU).
"""
from dataclasses import dataclass

from auvcore import allocation
from auvcore.allocation import T_fwd_param, T_rev_param, check_actuators, fin_param, thruster_d_param
from auvcore.paths import check_profile_options, columns_param, positive_param
from auvcore.spec import ParameterError, param

__all__ = ["ControllerParams", "THETA_NAMES", "ESTIMATE_UNITS", "DESIGNS", "ACTUATORS"]

#: Values of the ``design`` parameter (docs/EQUATIONS.md section 14).
DESIGNS = ("paper", "sampled")
#: Values of the ``actuators`` parameter (docs/EQUATIONS.md sections 14.1, 19.3).
ACTUATORS = allocation.CONTROLLER_ACTUATORS

#: The 13 adapted parameters Xi (section 3.3 order, first 13 entries, ERRATA E11).
THETA_NAMES = ("m_u", "m_q", "m_wq", "M_uw", "M_uabsw", "M_ww", "M_wabsw", "M_uq", "M_wabsq",
               "M_qabsq", "X_uu", "X_ww", "X_qq")

_H_SLOPE = (500.0, 500.0, 500.0, 300.0, 100.0, 1000.0, 500.0, 1000.0, 100.0, 200.0, 200.0, 200.0, 200.0)
_TABLE2 = (190.64, 100.0, -216.35, -2.3, -3.47, 7.51, -53.71, -21.4, -12.87, -54.21, 100.0, 120.0, 100.0)
ESTIMATE_UNITS = ("kg", "kg.m2", "kg", "kg", "kg", "kg", "kg", "kg.m", "kg.m", "kg.m2", "kg/m", "kg/m", "kg.m")


def _est(i, what):
    name = THETA_NAMES[i]
    if what == "hat0":
        return param(_TABLE2[i], ESTIMATE_UNITS[i], f"Initial estimate of {name} (Table 2).", "Table 2, E13")
    return param(_H_SLOPE[i], "1", f"Adaptation gain r for {name} (diagonal of H, first 13 of 17 printed).",
                 "eq 15, E11", min=0.0, min_exclusive=True)


@dataclass(frozen=True)
class ControllerParams:
    """Parameters of the adaptive bottom-following controller (eqs 8-15)."""

    # --- approach angle (eq 8, E4) --------------------------------------------
    k0: float = param(50.0, "1", "Approach-angle gain k0 of delta = atan(-k0 z_F/(z_F^2 + eps)).", "eq 8, E4",
                      min=0.0, min_exclusive=True)
    eps: float = param(100.0, "m2", "Approach-angle constant epsilon.", "eq 8, E4", min=0.0, min_exclusive=True)
    # --- kinematic and dynamic gains (eqs 9, 11) -----------------------------
    k1: float = param(10.0, "m2", "Weight k1 of the angle error in V1.", "eq 9", min=0.0, min_exclusive=True)
    k2: float = param(30.0, "1/s", "Virtual-target gain k2 in s_dot.", "eq 9", min=0.0, min_exclusive=True)
    k3: float = param(1.0, "1/s", "Angle-error gain k3 in q_d.", "eq 9, 12", min=0.0, min_exclusive=True)
    k4: float = param(10.0, "kg/s", "Surge-error gain k4 in X.", "eq 11", min=0.0, min_exclusive=True)
    k5: float = param(300.0, "kg.m2/s", "Pitch-rate-error gain k5 in M (paper: 1, E17).", "eq 11, E17",
                      min=0.0, min_exclusive=True)
    u_d: float = param(1.0, "m/s", "Desired surge speed.", "section 4", min=0.0, min_exclusive=True)
    u_d_dot: float = param(0.0, "m/s2", "Time derivative of the desired surge speed (constant profile).",
                           "eq 11")
    u_min: float = param(0.1, "m/s", "Lower bound u_min that u_d must exceed (problem statement).",
                         "section 2.2", min=0.0, min_exclusive=True)
    # --- what the controller is told about the current (eq 7) ----------------
    V_c: float = param(0.1, "m/s", "Current speed the controller is told.", "eq 7, section 4", min=0.0, max=5.0)
    theta_c: float = param(0.7853981633974483, "rad", "Current direction the controller is told (x towards z).",
                           "eq 7, section 4")
    # --- beyond the paper (docs/EQUATIONS.md section 13) ----------------------
    estimate_current: bool = param(False, "", "Estimate the current with an observer instead of reading V_c, theta_c.",
                                   "EQUATIONS 13.2", kind="boolean")
    L1: float = param(0.4, "1/s", "Current observer gain on the position error (poles of s^2 + L1 s + L2).",
                      "EQUATIONS 13.2", min=0.0, min_exclusive=True)
    L2: float = param(0.04, "1/s2", "Current observer gain of the current estimate.", "EQUATIONS 13.2",
                      min=0.0, min_exclusive=True)
    X_max: float = param(1.0e6, "N", "Surge force limit the controller is told (adaptation gating).",
                         "EQUATIONS 13.1", min=0.0, min_exclusive=True)
    M_max: float = param(1.0e7, "N.m", "Pitch moment limit the controller is told (adaptation gating).",
                         "EQUATIONS 13.1", min=0.0, min_exclusive=True)
    # --- actuators and the sampled design (docs/EQUATIONS.md section 14) ------
    design: str = param("paper", "", "Law: 'paper' (eqs 8-15 made consistent, continuous design evaluated once a "
                        "step) or 'sampled' (command-filtered, predicted over the hold, for real actuators and "
                        "autopilot rates).", "EQUATIONS 14", kind="string")
    actuators: str = param("force", "", "Actuators the controller drives: 'force' (X, M; T1, T2 are their exact "
                           "split), 'thrusters' (T1, T2 allocated within the thruster limits, pitch first) or 'fins' "
                           "(stern-plane angle delta_s from M, propeller rate n_prop from X; T1 = T2 = 0).",
                           "EQUATIONS 14.1, 19.3", kind="string")
    thruster_d: float = thruster_d_param(", as the controller is told")
    T_fwd_max: float = T_fwd_param(", as the controller is told")
    T_rev_max: float = T_rev_param(", as the controller is told")
    q_max: float = param(0.3, "rad/s", "Sampled design: magnitude limit of the filtered pitch-rate command q_c.",
                         "EQUATIONS 14.3", min=0.0, min_exclusive=True, max=10.0)
    q_dot_max: float = param(0.3, "rad/s2", "Sampled design: rate limit of the filtered pitch-rate command.",
                             "EQUATIONS 14.3", min=0.0, min_exclusive=True, max=100.0)
    filter_omega: float = param(2.0, "rad/s", "Sampled design: natural frequency of the command filter.",
                                "EQUATIONS 14.3", min=0.0, min_exclusive=True, max=1000.0)
    filter_zeta: float = param(0.9, "1", "Sampled design: damping ratio of the command filter.", "EQUATIONS 14.3",
                               min=0.1, max=10.0)
    predict: bool = param(True, "", "Sampled design: evaluate the law at the state predicted to the middle of the "
                          "hold (false: at the measured state).", "EQUATIONS 14.2", kind="boolean")
    measurement_delay: float = param(0.0, "s", "Sampled design: age of the inputs when they are read (a Jacobi "
                                     "master: one step), added to the prediction horizon.", "EQUATIONS 14.2",
                                     min=0.0, max=10.0)
    # --- heave model, treated as known (E8, E11) -----------------------------
    m_w: float = param(411.6, "kg", "Heave mass m - Z_wdot known to the controller (Table 1).", "Table 1, E8",
                       min=0.0, min_exclusive=True)
    m_uq: float = param(132.5984, "kg", "Heave u*q coefficient known to the controller.", "E8, E11",
                        min=0.0, min_exclusive=True)
    Z_uw: float = param(-86.3845, "kg/m", "Heave lift coefficient known to the controller.", "E8, E12")
    Z_wabsw: float = param(-395.6775, "kg/m", "Heave drag coefficient of w|w| known to the controller.",
                           "E8, E12", max=0.0)
    sigma_min: float = param(0.05, "1", "Floor on the pitch-rate gain sigma of q in d(chi)/dt.",
                             "docs/EQUATIONS.md section 5.3", min=0.0, min_exclusive=True, max=1.0)
    # --- path ----------------------------------------------------------------
    path: str = param("slope", "", "Desired path: 'slope', 'sine', 'straight', a bottom-profile CSV file name, or "
                      "'measured' (built online from the altimeter and forward echo sounder inputs).",
                      "section 4, docs/EQUATIONS.md sections 4, 16", kind="string")
    path_columns: str = columns_param("path")
    path_positive: str = positive_param("path")
    altitude_d: float = param(0.0, "m", "Altitude h of the path above the bottom (a profile file's, or the measured "
                            "one with path = 'measured').", "section 4, EQUATIONS 16", min=0.0)
    # --- path = "measured": the path built from the sensors (docs/EQUATIONS.md section 16) ---
    min_altitude: float = param(1.5, "m", "Measured path: least altitude above the estimated bottom, kept before "
                                "tracking and before the curvature bound (DUNE: 0.8 m on a 2 m LAUV, REALISM.md; "
                                "x 1.74 for this vehicle's length).", "EQUATIONS 16.3", min=0.0, min_exclusive=True)
    climb_slope_max: float = param(0.364, "1", "Measured path: largest climb slope -dz/dx, and the dive slope too "
                                   "unless dive_slope_max is set (tan 20 deg: DUNE's safe pitch, REALISM.md).",
                                   "EQUATIONS 16.4, 16.10", min=0.0, min_exclusive=True,
                                   max=5.0)
    path_curvature_max: float = param(0.05, "1/m", "Measured path: curvature bound of the path built (radius 20 m: "
                                      "|q| = u_d c <= 0.05 rad/s at 1 m/s).", "EQUATIONS 16.2",
                                      min=0.0, min_exclusive=True, max=10.0)
    path_filter_length: float = param(6.0, "m", "Measured path: length scale of the critically damped tracker "
                                      "that shapes the path (its natural frequency is 1/length per metre).",
                                      "EQUATIONS 16.4", min=0.1, max=1000.0)
    path_knot: float = param(1.0, "m", "Measured path: knot spacing of the B-spline and cell size of the terrain "
                             "estimate.", "EQUATIONS 16.1", min=0.05, max=50.0)
    sensor_timeout: float = param(5.0, "s", "Measured path: time without any valid return after which the path "
                                  "climbs to safe_altitude (DUNE: 5 s, REALISM.md).", "EQUATIONS 16.5", min=0.0,
                                  min_exclusive=True)
    safe_altitude: float = param(15.0, "m", "Measured path: altitude above the shallowest bottom seen in the last "
                                 "100 m that the path climbs to after the sensor timeout.", "EQUATIONS 16.5",
                                 min=0.0, min_exclusive=True)
    altimeter_axis: str = param("vertical", "", "Measured path: the altimeter's ray as the controller is told "
                                "('vertical' or 'body').", "EQUATIONS 15.1, 16", kind="string")
    sounder_angle: float = param(0.5236, "rad", "Measured path: down-look angle of the forward echo sounder below "
                                 "the body x axis, as the controller is told.", "EQUATIONS 15.1, 16",
                                 min=-1.5707963267948966, max=1.5707963267948966)
    path_smoothing: float = param(2.0, "m", "Softplus fillet width w_s at polyline corners.", "E15",
                                  min=0.0, min_exclusive=True, max=50.0)
    sine_end: float = param(300.0, "m", "x at which the sine path ends (E16).", "E16", min=1.0)
    s0: float = param(0.0, "m", "Initial arc length of the virtual target.", "E16")
    # --- adaptation (eqs 14-15, E10, E11, E13) ------------------------------
    adapt: bool = param(True, "", "Adapt the 13 parameters (false: hold the initial estimates).", "eq 15",
                        kind="boolean")
    m_min: float = param(1.0, "kg", "Projection floor for the estimates of m_u and m_q (E13).", "E13",
                         min=0.0, min_exclusive=True)
    m_u_hat0: float = _est(0, "hat0")
    m_q_hat0: float = _est(1, "hat0")
    m_wq_hat0: float = _est(2, "hat0")
    M_uw_hat0: float = _est(3, "hat0")
    M_uabsw_hat0: float = _est(4, "hat0")
    M_ww_hat0: float = _est(5, "hat0")
    M_wabsw_hat0: float = _est(6, "hat0")
    M_uq_hat0: float = _est(7, "hat0")
    M_wabsq_hat0: float = _est(8, "hat0")
    M_qabsq_hat0: float = _est(9, "hat0")
    X_uu_hat0: float = _est(10, "hat0")
    X_ww_hat0: float = _est(11, "hat0")
    X_qq_hat0: float = _est(12, "hat0")
    H_m_u: float = _est(0, "H")
    H_m_q: float = _est(1, "H")
    H_m_wq: float = _est(2, "H")
    H_M_uw: float = _est(3, "H")
    H_M_uabsw: float = _est(4, "H")
    H_M_ww: float = _est(5, "H")
    H_M_wabsw: float = _est(6, "H")
    H_M_uq: float = _est(7, "H")
    H_M_wabsq: float = _est(8, "H")
    H_M_qabsq: float = _est(9, "H")
    H_X_uu: float = _est(10, "H")
    H_X_ww: float = _est(11, "H")
    H_X_qq: float = _est(12, "H")
    # --- known physics and the fin allocation (docs/EQUATIONS.md section 19) -----------
    W_zG_known: float = param(0.0, "N.m", "Known restoring-moment coefficient W z_G (weight times the height of "
                              "the centre of buoyancy above the centre of gravity, N.m per unit sin theta): the law "
                              "adds W_zG_known sin(theta) to M to cancel the plant's -W z_G sin(theta) (0: off, the "
                              "paper's law).", "EQUATIONS 19.4")
    B_minus_W_known: float = param(0.0, "N", "Known net buoyancy B - W (> 0: positively buoyant): the law adds the "
                                   "heave force -(B - W) cos(theta) to its known heave model (E8) and cancels the surge "
                                   "force -(B - W) sin(theta) by feed-forward in X (0: off, the paper's law).",
                                   "EQUATIONS 19.4")
    M_uuds: float = fin_param("M_uuds", ", as the controller is told")
    delta_s_max: float = fin_param("delta_s_max")
    fin_u_min: float = fin_param("fin_u_min")
    n_max: float = fin_param("n_max", ", as the controller is told")
    rho: float = fin_param("rho", ", as the controller is told")
    prop_D: float = fin_param("prop_D", ", as the controller is told")
    prop_KT0: float = fin_param("prop_KT0", ", as the controller is told")
    prop_KT1: float = fin_param("prop_KT1", ", as the controller is told")
    wake_fraction: float = fin_param("wake_fraction", ", as the controller is told")
    thrust_deduction: float = fin_param("thrust_deduction", ", as the controller is told")
    # --- the measured path made to fly what the vehicle can fly (docs/EQUATIONS.md 16.8-16.12; all off by default) ---
    fresh_samples: bool = param(False, "", "Measured path: take a sensor reading into the terrain estimate only when "
                                "its sample counter (inputs altitude_count, range_forward_count) has changed since the "
                                "last one taken, so a held sample counts once, placed with the pose it was taken at "
                                "(false: every step's valid reading, as before).", "EQUATIONS 16.8", kind="boolean")
    terrain_filter: str = param("mean", "", "Measured path: per-cell filter of the terrain estimate: 'mean' (the "
                                "running mean of up to terrain_window readings, as before) or 'median' (the median of "
                                "the cell's last terrain_window readings; DUNE: a 7-sample median, REALISM.md).",
                                "EQUATIONS 16.9", kind="string")
    terrain_window: float = param(28.0, "1", "Measured path: readings per terrain cell the filter uses (an integer; "
                                  "28 = 1.4 s at 20 Hz with held samples; with fresh_samples, 7 is DUNE's 7 samples).",
                                  "EQUATIONS 16.9", min=1.0, max=1000.0)
    dive_slope_max: float = param(0.0, "1", "Measured path: largest descent slope dz/dx of the path and of the "
                                  "estimate's trend (0: the same as climb_slope_max, as before; sized to what the "
                                  "vehicle holds in a steady descent, EQUATIONS 16.10).", "EQUATIONS 16.10", min=0.0,
                                  max=5.0)
    early_climb: bool = param(False, "", "Measured path: past the last cell with data, continue the bottom along the "
                              "slope from the estimate 3 knots behind the newest forward-sounder hit to that hit (up "
                              "to 45 deg, from the shallower of the hit and the last cell) instead of the trend of "
                              "the last 5 cells within the climb slope, so a face seen rising starts the climb at "
                              "once (false: as before).", "EQUATIONS 16.11", kind="boolean")

    # --- the phases of a mission (docs/EQUATIONS.md 23; all off by default: mission = false) ---------------
    mission: bool = param(False, "", "Fly the phases of a mission (path = 'measured'): descend from the start at "
                          "the dive limit until the bottom is found, acquire the altitude, follow, and at the end "
                          "(mission_length, mission_time) or on the abort input climb to the surface; output "
                          "phase (false: the path starts at the altitude above the bottom seen, as before).",
                          "EQUATIONS 23", kind="boolean")
    dive_angle: float = param(0.2618, "rad", "Mission: largest flight-path angle of the descent to the bottom and "
                              "of the ascent to the surface (15 deg; DUNE's safe pitch is 20 deg, REALISM.md).",
                              "EQUATIONS 23.2", min=0.0, min_exclusive=True, max=1.0)
    depth_rate_max: float = param(0.5, "m/s", "Mission: largest depth rate of the descent and the ascent at u_d "
                                  "(DUNE OperationalLimits' vertical-rate bound, REALISM.md); the path's slope is "
                                  "the lesser of tan(dive_angle) and this rate's.", "EQUATIONS 23.2", min=0.0,
                                  min_exclusive=True, max=10.0)
    descent_depth_max: float = param(1000.0, "m", "Mission: depth at which a descent that has found no bottom "
                                     "levels off (MBARI LRAUV AltitudeServo's initial depth for bottom lock).",
                                     "EQUATIONS 23.2", min=0.0, min_exclusive=True)
    acquire_band: float = param(1.0, "m", "Mission: the bottom is acquired (phase 1 -> 2) when the valid altimeter "
                                "reading is within this of altitude_d.", "EQUATIONS 23.3", min=0.0,
                                min_exclusive=True)
    mission_length: float = param(0.0, "m", "Mission: along-track distance of the virtual target from the start "
                                  "(x_p - x at the start) at which the ascent begins (0: no end by distance).",
                                  "EQUATIONS 23.4", min=0.0)
    mission_time: float = param(0.0, "s", "Mission: time from the start at which the ascent begins (0: no end by "
                                "time).", "EQUATIONS 23.4", min=0.0)
    surface_depth: float = param(1.0, "m", "Mission: depth at or above which the ascent is done (phase 4: "
                                 "propeller stopped, fins and thrusters at zero); the ascent path levels off at "
                                 "half of it.", "EQUATIONS 23.4", min=0.0, min_exclusive=True)
    mission_angle_error_max: float = param(0.15, "rad", "Mission, sampled design: outside following (phases 0, 1, "
                                           "3) the angle error in M's cross term -k1 sigma e is bounded by this (k1 x "
                                           "0.15 = 3 N.m at k1 = 20, about REMUS 100's fins at 1.5 m/s), and z_F in "
                                           "q_d's cross term by this x k1 k3 / u_d (the course at most this beyond "
                                           "the approach angle), so that a start pitched, turning or from rest asks "
                                           "no more than the fins give.",
                                           "EQUATIONS 23.5", min=0.0, min_exclusive=True, max=3.2)
    # --- the extended law: what the vehicle hides, adapted (docs/EQUATIONS.md 26; all off by default) ----------
    adapt_restoring: bool = param(False, "", "Sampled design: adapt the weight's restoring moment W z_G sin(theta) "
                                  "(estimate W_zG_hat, fed forward as M += W_zG_hat sin(theta)) instead of being told "
                                  "it (W_zG_known must be 0; false: the paper's law).", "EQUATIONS 26", kind="boolean")
    W_zG_hat0: float = param(0.0, "N.m", "Initial estimate of W z_G (0: nothing told).", "EQUATIONS 26.3")
    W_zG_min: float = param(0.0, "N.m", "Projection floor of the W z_G estimate (0: the vehicle is not top-heavy).",
                            "EQUATIONS 26.3")
    W_zG_max: float = param(1.0e6, "N.m", "Projection ceiling of the W z_G estimate (the weight times the hull "
                            "radius bounds it: the centre of gravity lies inside the hull).", "EQUATIONS 26.3")
    H_W_zG: float = param(100.0, "1", "Adaptation gain of the W z_G estimate.", "EQUATIONS 26.3", min=0.0,
                          min_exclusive=True)
    adapt_buoyancy: bool = param(False, "", "Sampled design: adapt the net buoyancy B - W (estimate "
                                 "B_minus_W_hat: its heave force in the known heave model, its surge force and its "
                                 "moment through buoyancy_arm cancelled) instead of being told it (B_minus_W_known "
                                 "must be 0; false: the paper's law).", "EQUATIONS 26", kind="boolean")
    B_minus_W_hat0: float = param(0.0, "N", "Initial estimate of B - W (0: nothing told).", "EQUATIONS 26.3")
    B_minus_W_max: float = param(1.0e6, "N", "Projection bound of the B - W estimate, |(B - W)^| <= it (a few per "
                                 "cent of the weight: how far a trimmed vehicle can be off).", "EQUATIONS 26.3",
                                 min=0.0, min_exclusive=True)
    H_B_minus_W: float = param(100.0, "1", "Adaptation gain of the B - W estimate.", "EQUATIONS 26.3", min=0.0,
                               min_exclusive=True)
    buoyancy_arm: float = param(0.0, "m", "x of the centres of gravity and buoyancy ahead of the body origin (both "
                                "there: the moment of B - W is -buoyancy_arm (B - W) cos(theta), nose-down; 0: none, "
                                "the 6-DOF presets).", "EQUATIONS 26.1")
    adapt_trim: bool = param(False, "", "Sampled design: adapt the trim moment of the centres' longitudinal offsets, "
                             "(x_G W - x_B B) cos(theta) (estimate M_trim_hat, cancelled in M; false: the paper's "
                             "law).", "EQUATIONS 26", kind="boolean")
    M_trim_hat0: float = param(0.0, "N.m", "Initial estimate of the trim moment x_G W - x_B B (0: nothing told).",
                               "EQUATIONS 26.3")
    M_trim_max: float = param(1.0e6, "N.m", "Projection bound of the trim-moment estimate, |M_trim_hat| <= it (the "
                              "weight times the largest offset of the centres the vehicle's trim allows).",
                              "EQUATIONS 26.3", min=0.0, min_exclusive=True)
    H_M_trim: float = param(100.0, "1", "Adaptation gain of the trim-moment estimate.", "EQUATIONS 26.3", min=0.0,
                            min_exclusive=True)
    actuator_budget: bool = param(False, "", "Sampled design: keep the virtual control feasible: the command "
                                  "filter's rate limit is the lesser of q_dot_max and budget_fraction times the "
                                  "available pitch moment (thrusters d (T_fwd + T_rev), fins -M_uuds u^2 delta_s_max) "
                                  "over m_q_hat (false: q_dot_max alone).", "EQUATIONS 26.5", kind="boolean")
    budget_fraction: float = param(0.5, "1", "Part of the available pitch moment the command filter's rate limit "
                                   "may ask for as m_q_hat r_c (the rest is for the damping, the restoring moment and "
                                   "the feedback).", "EQUATIONS 26.5", min=0.0, min_exclusive=True, max=1.0)
    pitch_budget: float = param(0.8, "1", "With actuator_budget: part of the available pitch moment the weight's "
                                "restoring moment W z_G sin(theta) may take; the pitch-rate command is kept within "
                                "the pitch limit theta_lim = asin(pitch_budget M_avail / W z_G) where that is < 1 "
                                "(the estimate or the told value of W z_G).", "EQUATIONS 26.5", min=0.0,
                                min_exclusive=True, max=1.0)
    pitch_gain: float = param(1.0, "1/s", "With actuator_budget: rate at which the pitch-rate command returns the "
                              "pitch inside +-theta_lim (q <= pitch_gain (theta_lim - theta)).", "EQUATIONS 26.5",
                              min=0.0, min_exclusive=True, max=100.0)
    angle_error_max: float = param(0.0, "rad", "Sampled design: the compensated angle error e_bar in M's cross term "
                                   "-k1 sigma e_bar is bounded by this over the whole run (0: unbounded, as before; a "
                                   "mission outside following bounds it by mission_angle_error_max), so a start far "
                                   "off the course asks no more than the actuators give.", "EQUATIONS 26.8", min=0.0,
                                   max=3.2)
    hidden_band: float = param(0.0, "m", "Extended law: the net buoyancy estimate B_minus_W_hat adapts only while the "
                               "vehicle is within this distance of the path (|x_F| and |z_F|; conditional integration: "
                               "the approach does not wind it up; 0: always, as before).", "EQUATIONS 26.8", min=0.0)
    hidden_e_sat: float = param(0.0, "rad", "Extended law: the compensated angle error in the net buoyancy's "
                                "adaptation law is saturated at +-this (the integral action in heave runs at a bounded "
                                "rate while the course turns, at its full rate near the course; 0: unsaturated, as "
                                "before).", "EQUATIONS 26.8", min=0.0)

    hidden_z1_sat: float = param(0.0, "m/s", "Extended law: the compensated surge error z1_bar in the net buoyancy's "
                                 "adaptation law is saturated at +-this (a start far below u_d does not drive it; 0: "
                                 "unsaturated, as before).", "EQUATIONS 26.8", min=0.0)

    hidden_e_course: bool = param(False, "", "Extended law: the net buoyancy's adaptation law reads the angle "
                                  "error less the part the approach's cross term asks for, e_bar + z_F U dd / (k1 k3) "
                                  "(false: e_bar, as before).", "EQUATIONS 26.8", kind="boolean")

    hidden_z2_sat: float = param(0.0, "rad/s", "Extended law: the compensated pitch-rate error z2_bar in the three "
                                 "estimates' adaptation laws is saturated at +-this (0: unsaturated, as before).",
                                 "EQUATIONS 26.8", min=0.0)
    mission_follow_bounds: bool = param(False, "", "Mission, sampled design: keep the bounds of the phases outside "
                                        "following (xi_e held at 0, the angle error of M's cross term within "
                                        "mission_angle_error_max, z_F of q_d's cross term within mission_angle_error_max"
                                        " k1 k3 / u_d) while following (phase 2) too, so that a vehicle left metres off "
                                        "the path by a turn it could not fly is brought back at the fins' authority "
                                        "(false: the law of sections 14-16 in phase 2).", "EQUATIONS 23.8",
                                        kind="boolean")
    spinup_n: float = param(0.0, "1/s", "Mission, fins: outside following (phases 0, 1) and below spinup_u the "
                            "propeller is asked at least this rate, rev/s (REMUS 100 cruise: 25 rev/s, 1500 rpm), so a "
                            "start near rest gathers the speed its stern planes need (lift goes as u^2) before the "
                            "surge loop's own, smaller demand would give it (0: off, the law's rate alone).",
                            "EQUATIONS 23.9", min=0.0, max=100.0)
    spinup_u: float = param(0.0, "m/s", "Mission, fins: the speed below which spinup_n applies (measured u).",
                            "EQUATIONS 23.9", min=0.0)

    def check_relations(self, owner=None):
        owner = owner or type(self).__name__
        if self.design not in DESIGNS:
            raise ParameterError("design", self.design, f"one of {DESIGNS}", owner)
        check_actuators(self.actuators, owner, ACTUATORS)
        check_profile_options("path_columns", self.path_columns, "path_positive", self.path_positive, owner)
        if self.altimeter_axis not in ("vertical", "body"):
            raise ParameterError("altimeter_axis", self.altimeter_axis, "one of ('vertical', 'body')", owner)
        if self.terrain_filter not in ("mean", "median"):
            raise ParameterError("terrain_filter", self.terrain_filter, "one of ('mean', 'median')", owner)
        if self.terrain_window != int(self.terrain_window):
            raise ParameterError("terrain_window", self.terrain_window, "a whole number of readings", owner)
        if self.path == "measured":
            if not self.altitude_d > self.min_altitude:
                raise ParameterError("altitude_d", self.altitude_d, f"> min_altitude = {self.min_altitude!r} "
                                     "(path = 'measured')", owner)
            if not self.path_filter_length >= 2.0 * self.path_knot:
                raise ParameterError("path_filter_length", self.path_filter_length,
                                     f">= 2 path_knot = {2.0 * self.path_knot!r} m (the tracker steps once a knot)",
                                     owner)
            if self.design == "sampled" and not self.path_curvature_max * self.u_d <= self.q_max:
                raise ParameterError("path_curvature_max", self.path_curvature_max,
                                     f"<= q_max / u_d = {self.q_max / self.u_d!r} 1/m (the pitch rate the "
                                     "command filter allows at u_d)", owner)
        if self.mission and self.path != "measured":
            raise ParameterError("mission", self.mission, "path = 'measured' (the phases build the path from the "
                                 f"sensors; path = {self.path!r})", owner)
        if self.spinup_n > 0.0:
            if not self.mission or self.actuators != "fins":
                raise ParameterError("spinup_n", self.spinup_n, "0 unless mission = true and actuators = 'fins' (the "
                                     f"start-up floor of the propeller, EQUATIONS 23.9; mission = {self.mission!r}, "
                                     f"actuators = {self.actuators!r})", owner)
            if not self.spinup_n <= self.n_max:
                raise ParameterError("spinup_n", self.spinup_n, f"<= n_max = {self.n_max!r} rev/s (the follower's own "
                                     "rate limit)", owner)
        if not self.u_d > self.u_min:
            raise ParameterError("u_d", self.u_d, f"> u_min = {self.u_min!r}", owner)
        if not self.u_d > self.V_c:
            raise ParameterError("u_d", self.u_d, f"> V_c = {self.V_c!r} (ground speed must stay positive)",
                                 owner)
        for flag, known in (("adapt_restoring", "W_zG_known"), ("adapt_buoyancy", "B_minus_W_known"),
                            ("adapt_trim", None), ("actuator_budget", None)):
            if getattr(self, flag) and self.design != "sampled":
                raise ParameterError(flag, getattr(self, flag), f"design = 'sampled' (the extended law, EQUATIONS "
                                     f"26; design = {self.design!r})", owner)
            if known is not None and getattr(self, flag) and getattr(self, known) != 0.0:
                raise ParameterError(known, getattr(self, known), f"0 with {flag} = true (adapted, not told)", owner)
        if not self.W_zG_min <= self.W_zG_hat0 <= self.W_zG_max:
            raise ParameterError("W_zG_hat0", self.W_zG_hat0, f"within [W_zG_min, W_zG_max] = [{self.W_zG_min!r}, "
                                 f"{self.W_zG_max!r}]", owner)
        if not abs(self.M_trim_hat0) <= self.M_trim_max:
            raise ParameterError("M_trim_hat0", self.M_trim_hat0, f"within +-M_trim_max = {self.M_trim_max!r}", owner)
        if not abs(self.B_minus_W_hat0) <= self.B_minus_W_max:
            raise ParameterError("B_minus_W_hat0", self.B_minus_W_hat0, f"within +-B_minus_W_max = "
                                 f"{self.B_minus_W_max!r}", owner)
        for name in ("m_u_hat0", "m_q_hat0"):
            if getattr(self, name) < self.m_min:
                raise ParameterError(name, getattr(self, name), f">= m_min = {self.m_min!r}", owner)

    def theta_hat0(self):
        """Initial estimates as a tuple in THETA_NAMES order."""
        return tuple(getattr(self, n + "_hat0") for n in THETA_NAMES)

    def gains_H(self):
        """Adaptation gains (diagonal of H) in THETA_NAMES order."""
        return tuple(getattr(self, "H_" + n) for n in THETA_NAMES)
