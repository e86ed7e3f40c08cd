"""True plant parameters of the vertical-plane AUV (standard library only).

Convention (docs/EQUATIONS.md, section 1): x forward-horizontal, z down, pitch
theta, pitch rate q and pitch moment M positive nose-down (every angle measured
from x towards z).  Coefficients are given in this convention; the NED values
they come from and the sign flips are tabulated in docs/EQUATIONS.md, section 3.

Source of the true values (ERRATA E14, docs/EQUATIONS.md section 3): the REMUS 100
coefficients of Prestero (2001, MIT/WHOI thesis), scaled by geometric
similarity from 30.48 kg to 160 kg with length factor
lambda = (160/30.48)**(1/3) = 1.7383, and Table 1 of the paper kept exactly
(m = 160 kg, Z_wdot = -251.6 kg, m_w = 411.6 kg).
"""
from dataclasses import dataclass

from auvcore import allocation
from auvcore.allocation import T_fwd_param, T_rev_param, check_actuators, thruster_d_param
from auvcore.model import LAMBDA, scaled
from auvcore.grid import bottom_positive_param
from auvcore.paths import check_profile_options, columns_param
from auvcore.sensors import altimeter_blanking_param
from auvcore.spec import ParameterError, param

__all__ = ["PlantParams", "LAMBDA", "ACTUATORS", "MASS"]

#: Values of the ``actuators`` parameter (docs/EQUATIONS.md section 14.1).
ACTUATORS = allocation.ACTUATORS

#: Mass of the paper's vehicle (kg, Table 1): the weight W = m g of the restoring terms (z_G, B_minus_W).
MASS = 160.0

#: Prestero value scaled by lambda**power (geometric similarity; :func:`auvcore.model.scaled`,
#: LAMBDA = (160/30.48)^(1/3) from the same module).
_s = scaled


@dataclass(frozen=True)
class PlantParams:
    """True physical constants of the 160 kg AUV, ocean current and initial state."""

    # --- inertia (eq 3) -------------------------------------------------------
    m_u: float = param(round(160.0 + 0.93 * LAMBDA ** 3, 4), "kg",
                       "Surge mass m - X_udot (rigid body plus added mass).", "eq 3", min=0.0, min_exclusive=True)
    m_w: float = param(411.6, "kg", "Heave mass m - Z_wdot (Table 1, known exactly).", "eq 3, Table 1",
                       min=0.0, min_exclusive=True)
    m_q: float = param(_s(3.45 + 4.88, 5), "kg.m2",
                       "Pitch inertia I_y - M_qdot (rigid body plus added inertia).", "eq 3",
                       min=0.0, min_exclusive=True)
    m_wq: float = param(411.6, "kg",
                        "Surge coefficient of w*q, nose-down convention (m - X_wq_NED with X_wq_NED = Z_wdot).",
                        "eq 3, E3", min=0.0, min_exclusive=True)
    m_uq: float = param(round(160.0 - 5.22 * LAMBDA ** 3, 4), "kg",
                        "Heave coefficient of u*q, m + Z_uq (nose-down heave equation of eq 3).",
                        "eq 3, E8", min=0.0, min_exclusive=True)
    # --- surge damping d_u (eq 3, E3) ---------------------------------------
    X_uu: float = param(_s(-1.62, 2), "kg/m", "Surge drag coefficient of u*|u|.", "eq 3, E3", max=0.0)
    X_ww: float = param(0.0, "kg/m", "Surge coefficient of w^2.", "eq 3")
    X_qq: float = param(_s(-1.93, 4), "kg.m", "Surge coefficient of q^2.", "eq 3")
    # --- heave damping d_w (eq 3, E12) ---------------------------------------
    Z_uw: float = param(_s(-28.6, 2), "kg/m", "Heave lift coefficient of u*w.", "eq 3, E12")
    Z_wabsw: float = param(_s(-131.0, 2), "kg/m", "Heave cross-flow drag coefficient of w*|w|.",
                           "eq 3, E12", max=0.0)
    # --- pitch damping d_q (eq 3, E3: even-in-q terms flipped from NED) ------
    M_qabsq: float = param(_s(-9.40, 5), "kg.m2", "Pitch damping coefficient of q*|q|.", "eq 3", max=0.0)
    M_uq: float = param(_s(-2.0, 4), "kg.m", "Pitch coefficient of u*q.", "eq 3")
    M_ww: float = param(0.0, "kg", "Pitch coefficient of w^2 (zero on a symmetric hull, E13).", "eq 3")
    M_uw: float = param(_s(-24.0, 3), "kg", "Pitch coefficient of u*w (Munk moment, body and fin lift).", "eq 3")
    M_uabsw: float = param(0.0, "kg", "Pitch coefficient of u*|w| (zero on a symmetric hull, E13).", "eq 3")
    M_wabsq: float = param(0.0, "kg.m", "Pitch coefficient of w*|q|.", "eq 3")
    M_wabsw: float = param(_s(-3.18, 3), "kg", "Pitch coefficient of w*|w|.", "eq 3")
    # --- true ocean current (eq 1) ------------------------------------------
    V_c: float = param(0.1, "m/s", "True ocean current speed in the inertial frame.", "eq 1, section 4",
                       min=0.0, max=5.0)
    theta_c: float = param(0.7853981633974483, "rad",
                           "True current direction, from x towards z (pi/4: forward and down).", "eq 1, section 4")
    # --- initial state (section 4.1) ----------------------------------------
    x0: float = param(0.0, "m", "Initial horizontal position.", "section 4.1")
    z0: float = param(40.0, "m", "Initial depth (z down).", "section 4.1")
    theta0: float = param(1.0471975511965976, "rad", "Initial pitch, nose-down positive (pi/3, E16).",
                          "section 4.1, E16", min=-3.141592653589793, max=3.141592653589793)
    u0: float = param(0.3, "m/s", "Initial surge speed relative to the water.", "section 4.1")
    w0: float = param(0.0, "m/s", "Initial heave speed relative to the water.", "section 4.1")
    q0: float = param(0.0, "rad/s", "Initial pitch rate, nose-down positive.", "section 4.1")
    # --- beyond the paper: actuators (docs/EQUATIONS.md section 13.1) ---------
    X_max: float = param(1.0e6, "N", "Saturation of the applied surge force (default: no limit).",
                         "EQUATIONS 13.1", min=0.0, min_exclusive=True)
    M_max: float = param(1.0e7, "N.m", "Saturation of the applied pitch moment (default: no limit).",
                         "EQUATIONS 13.1", min=0.0, min_exclusive=True)
    X_rate_max: float = param(1.0e12, "N/s", "Rate limit of the applied surge force (default: no limit).",
                              "EQUATIONS 13.1", min=0.0, min_exclusive=True)
    M_rate_max: float = param(1.0e12, "N.m/s", "Rate limit of the applied pitch moment (default: no limit).",
                              "EQUATIONS 13.1", min=0.0, min_exclusive=True)
    # --- beyond the paper: two stern thrusters (docs/EQUATIONS.md section 14.1) ----
    actuators: str = param("force", "", "Actuators: 'force' applies the X, M inputs (the paper's, with the limits "
                           "above); 'thrusters' applies the T1, T2 inputs through two stern thrusters at +-d.",
                           "EQUATIONS 14.1", kind="string")
    thruster_d: float = thruster_d_param()
    T_fwd_max: float = T_fwd_param()
    T_rev_max: float = T_rev_param()
    thruster_tau: float = param(0.1, "s", "Time constant of the first-order spin-up lag of each thruster.",
                                "EQUATIONS 14.1", min=1e-4, max=10.0)
    # --- beyond the paper: drifting current (section 13.2) -----------------
    current_sigma: float = param(0.0, "m/s", "Standard deviation of each Gauss-Markov current component (0: constant).",
                                 "EQUATIONS 13.2", min=0.0, max=5.0)
    current_tau: float = param(300.0, "s", "Correlation time of the Gauss-Markov current.", "EQUATIONS 13.2",
                               min=0.0, min_exclusive=True)
    current_seed: float = param(1.0, "1", "Seed of the current's random drift (an integer value).",
                                "EQUATIONS 13.2", min=0.0)
    # --- beyond the paper: sensing (section 13.3) --------------------------
    sigma_x: float = param(0.0, "m", "Standard deviation of the noise on the x output.", "EQUATIONS 13.3", min=0.0)
    sigma_z: float = param(0.0, "m", "Standard deviation of the noise on the z output.", "EQUATIONS 13.3", min=0.0)
    sigma_theta: float = param(0.0, "rad", "Standard deviation of the noise on the theta output.", "EQUATIONS 13.3",
                               min=0.0)
    sigma_u: float = param(0.0, "m/s", "Standard deviation of the noise on the u output.", "EQUATIONS 13.3", min=0.0)
    sigma_w: float = param(0.0, "m/s", "Standard deviation of the noise on the w output.", "EQUATIONS 13.3", min=0.0)
    sigma_q: float = param(0.0, "rad/s", "Standard deviation of the noise on the q output.", "EQUATIONS 13.3", min=0.0)
    sigma_altitude: float = param(0.0, "m", "Standard deviation of the altimeter noise.", "EQUATIONS 13.3", min=0.0)
    noise_seed: float = param(2.0, "1", "Seed of the measurement noise (an integer value).", "EQUATIONS 13.3",
                              min=0.0)
    bottom: str = param("slope", "", "Bottom for the altimeter: 'slope', 'sine', 'straight', a profile CSV file or a "
                        "seabed grid file (.asc ESRI ASCII, .xyz XYZ text; the plant's vertical plane is y = 0).",
                        "EQUATIONS 13.3", kind="string")
    bottom_columns: str = columns_param("bottom")
    bottom_positive: str = bottom_positive_param()
    bottom_offset: float = param(8.0, "m", "Depth of the bottom below a built-in path (slope, sine, straight); a "
                                 "profile file is the bottom itself and is not moved.", "EQUATIONS 13.3, 15.1")
    # --- beyond the paper: bottom sensors (docs/EQUATIONS.md section 15.1) ---
    altimeter_axis: str = param("vertical", "", "Altimeter ray: 'vertical' or 'body' (along the body's down axis).",
                                "EQUATIONS 15.1", kind="string")
    altimeter_rate: float = param(0.0, "Hz", "Altimeter sample rate, held between samples (0: every step; a DVL: "
                                  "5 Hz, REALISM.md).", "EQUATIONS 15.1", min=0.0, max=1000.0)
    altimeter_max_range: float = param(1.0e6, "m", "Altimeter range beyond which it has no return (a dropout).",
                                       "EQUATIONS 15.1", min=0.0, min_exclusive=True)
    sounder_angle: float = param(0.5236, "rad", "Down-look angle of the forward echo sounder below the body x axis.",
                                 "EQUATIONS 15.1", min=-1.5707963267948966, max=1.5707963267948966)
    sounder_rate: float = param(5.0, "Hz", "Forward echo sounder sample rate, held between samples (Imagenex 852: "
                                "5 Hz, REALISM.md; 0: every step).", "EQUATIONS 15.1", min=0.0, max=1000.0)
    sounder_max_range: float = param(50.0, "m", "Forward echo sounder range beyond which it has no return.",
                                     "EQUATIONS 15.1", min=0.0, min_exclusive=True)
    sigma_sounder: float = param(0.0, "m", "Standard deviation of the forward echo sounder's noise.",
                                 "EQUATIONS 15.1", min=0.0)
    # --- integration ---------------------------------------------------------
    max_substep: float = param(0.005, "s", "Largest internal RK4 step inside one communication step.",
                               "docs/EQUATIONS.md section 7", min=1e-6, max=1.0)
    # --- beyond the paper: restoring terms (docs/EQUATIONS.md sections 3 and 17) ---
    z_G: float = param(0.0, "m", "Centre of gravity below the centre of buoyancy (0: the paper's vehicle; "
                       "Prestero's REMUS 100 scaled to 160 kg: 0.0341 m, W z_G = 53.5 N.m/rad).",
                       "EQUATIONS 3, 17; Fossen 2021 section 4.1", min=-1.0, max=1.0)
    B_minus_W: float = param(0.0, "N", "Buoyancy minus weight (0: neutral, as the paper; > 0: positively "
                             "buoyant).", "EQUATIONS 3, 17; Fossen 2021 section 4.1", min=-1.0e4, max=1.0e4)
    # --- issue 25: the altimeter's blanking distance (docs/EQUATIONS.md 15.1) ---
    altimeter_blanking: float = altimeter_blanking_param()

    def check_relations(self, owner=None):
        check_actuators(self.actuators, owner or type(self).__name__)
        check_profile_options("bottom_columns", self.bottom_columns, "bottom_positive", self.bottom_positive,
                              owner or type(self).__name__)
        if self.altimeter_axis not in ("vertical", "body"):
            raise ParameterError("altimeter_axis", self.altimeter_axis, "one of ('vertical', 'body')",
                                 owner or type(self).__name__)
