"""Parameters of the 6-DOF truth plant: vehicle presets, per-coefficient factors, actuators, current, sensors.

docs/EQUATIONS.md section 17.  Standard library only.  Convention inside the plant: NED (x north,
y east, z down; body x forward, y starboard, z keel; Prestero's and Fossen's signs), except the
parameters named as the 3-DOF plant's (``theta0``, ``q0``, ``V_c``, ``theta_c``), which keep that
plant's meaning (pitch and pitch rate positive nose-down, the current in the north-down plane).

**Presets and factors.**  ``vehicle`` selects a coefficient table, :data:`PRESETS`:

* ``"remus100"``: Prestero (2001, MIT/WHOI thesis: his coefficient table, as transcribed in the
  coefficient file of Hall and Anstee 2011, DSTO-TR-2576) at 30.48 kg, with his
  propeller and four fins (two stern planes, two rudders);
* ``"auv160"``: the same scaled to 160 kg by geometric similarity (docs/EQUATIONS.md section 3,
  lambda = (160/30.48)^(1/3), :func:`auvcore.model.scaled`), with the vertical plane exactly the 3-DOF
  plant's (Table 1's m_w: Z_wdot = -251.6 kg, and by the hull's symmetry Y_vdot = Z_wdot).

Every coefficient of the table has a dimensionless factor ``<name>_scale`` (default 1): the plant
uses ``preset value x factor``.  So the plant works in any FMI host by parameters alone (string
``vehicle``, real factors; no NaN start values), a campaign varies individual coefficients by
their factors, and a factor's bounds are plain numbers.  The buoyancy has an additive
``B_minus_W_offset`` (N) instead (the auv160 preset is neutrally buoyant, a factor could not move
it); z_G has its factor ``z_G_scale``.
"""
import dataclasses
import math

from auvcore import propulsion as prop
from auvcore.allocation import T_fwd_param, T_rev_param, thruster_d_param
from auvcore.model import GRAVITY, LAMBDA, scaled
from auvcore.grid import bottom_positive_param
from auvcore.sensors import altimeter_blanking_param
from auvcore.paths import check_profile_options, columns_param
from auvcore.spec import ParameterError, param

__all__ = ["SixDofParams", "PRESETS", "VEHICLES", "ACTUATORS", "COEFFICIENTS", "coefficient", "preset_actuators"]

#: Values of the ``vehicle`` parameter.
VEHICLES = ("auv160", "remus100")
#: Values of the ``actuators`` parameter: '' = the preset's (auv160: thrusters, remus100: fins).
ACTUATORS = ("", "force", "thrusters", "fins")

_PRESTERO = "Prestero 2001 (as in Hall and Anstee 2011's coefficient file)"
_SYM = "body of revolution: the lateral plane mirrors the vertical one (Prestero 2001)"

# (name, unit, power of lambda from 30.48 kg to 160 kg, REMUS 100 value (NED), source, description).
# auv160 = scaled(value, power) except _AUV160 below.  Sources: docs/EQUATIONS.md section 17.
_TABLE = (
    # --- rigid body and hydrostatics -----------------------------------------------------------
    ("m", "kg", 3, 30.48, _PRESTERO, "vehicle mass (auv160: 160 kg, the paper's Table 1)"),
    ("I_x", "kg.m2", 5, 0.177, _PRESTERO, "roll inertia about the body origin (centre of buoyancy)"),
    ("I_y", "kg.m2", 5, 3.45, _PRESTERO, "pitch inertia about the body origin"),
    ("I_z", "kg.m2", 5, 3.45, _PRESTERO, "yaw inertia about the body origin"),
    ("z_G", "m", 1, 0.0196, _PRESTERO, "centre of gravity below the centre of buoyancy (W z_G = 5.86 N.m/rad "
     "at 30.48 kg, 53.5 N.m/rad at 160 kg)"),
    ("B_minus_W", "N", 3, 0.75 * 4.44822162, _PRESTERO + ": B = W + 0.75 lbf",
     "buoyancy minus weight (auv160: 0, neutral as the paper's vehicle)"),
    ("rho", "kg/m3", 0, prop.REMUS100_RHO, _PRESTERO, "water density"),
    # --- added mass (Prestero's table; the cross terms Y_rdot = N_vdot, Z_qdot = M_wdot) ----------
    ("X_udot", "kg", 3, -0.93, _PRESTERO, "surge added mass (auv160: -(m_u - 160), the 3-DOF plant's m_u)"),
    ("Y_vdot", "kg", 3, -35.5, _PRESTERO, "sway added mass (auv160: = Z_wdot, " + _SYM + ")"),
    ("Z_wdot", "kg", 3, -35.5, _PRESTERO, "heave added mass (auv160: -(411.6 - 160), Table 1's m_w)"),
    ("K_pdot", "kg.m2", 5, -0.0704, _PRESTERO, "roll added inertia"),
    ("M_qdot", "kg.m2", 5, -4.88, _PRESTERO, "pitch added inertia"),
    ("N_rdot", "kg.m2", 5, -4.88, _PRESTERO, "yaw added inertia"),
    ("Y_rdot", "kg.m", 4, 1.93, _PRESTERO, "sway added mass from yaw acceleration"),
    ("Z_qdot", "kg.m", 4, -1.93, _PRESTERO, "heave added mass from pitch acceleration"),
    ("M_wdot", "kg.m", 4, -1.93, _PRESTERO, "pitch added mass from heave acceleration"),
    ("N_vdot", "kg.m", 4, 1.93, _PRESTERO, "yaw added mass from sway acceleration"),
    # --- axial and cross-flow drag ---------------------------------------------------------------
    ("X_uu", "kg/m", 2, -1.62, _PRESTERO, "axial drag coefficient of u|u|"),
    ("Y_vv", "kg/m", 2, -1310.0, "Prestero 2001's lateral value (-1.31e3, as in Hall and Anstee 2011's coefficient "
     "file); not the vertical plane's -131 (docs/EQUATIONS.md 17.11)", "sway cross-flow drag of v|v|"),
    ("Z_ww", "kg/m", 2, -131.0, "docs/EQUATIONS.md 3 (Prestero's Z_w|w|, the -131 of the two public copies)",
     "heave cross-flow drag of w|w|"),
    ("K_pp", "kg.m2", 5, -0.130, _PRESTERO, "roll drag of p|p|"),
    ("M_qq", "kg.m2", 5, -9.40, "docs/EQUATIONS.md 3 (the 3-DOF plant's choice, the -9.40 of the public copies)",
     "pitch cross-flow drag of q|q|"),
    ("N_rr", "kg.m2", 5, -94.0, "Prestero 2001's lateral value (-9.40e1, as in Hall and Anstee 2011's coefficient "
     "file); not the vertical plane's -9.40 (docs/EQUATIONS.md 17.11)", "yaw cross-flow drag of r|r|"),
    ("Y_rr", "kg.m", 4, 0.632, _PRESTERO, "sway cross-flow drag of r|r|"),
    ("Z_qq", "kg.m", 4, -0.632, _PRESTERO, "heave cross-flow drag of q|q|"),
    ("M_ww", "kg", 3, 3.18, _PRESTERO, "pitch cross-flow drag of w|w|"),
    ("N_vv", "kg", 3, -3.18, _PRESTERO, "yaw cross-flow drag of v|v|"),
    # --- Prestero's lumped lift terms (added-mass Coriolis + body lift + fin lift); section 17.4 ----
    ("Y_uv", "kg/m", 2, -28.6, _PRESTERO, "lumped sway coefficient of u v (body and fin lift)"),
    ("Y_ur", "kg", 3, 5.22, _PRESTERO, "lumped sway coefficient of u r (added mass and fin lift)"),
    ("Z_uw", "kg/m", 2, -28.6, _PRESTERO, "lumped heave coefficient of u w (body and fin lift)"),
    ("Z_uq", "kg", 3, -5.22, _PRESTERO, "lumped heave coefficient of u q (added mass and fin lift)"),
    ("M_uw", "kg", 3, 24.0, _PRESTERO, "lumped pitch coefficient of u w (Munk moment, body and fin lift)"),
    ("M_uq", "kg.m", 4, -2.0, _PRESTERO, "lumped pitch coefficient of u q (added mass and fin lift)"),
    ("N_uv", "kg", 3, -24.0, _PRESTERO, "lumped yaw coefficient of u v (Munk moment, body and fin lift)"),
    ("N_ur", "kg.m", 4, -2.0, _PRESTERO, "lumped yaw coefficient of u r (added mass and fin lift)"),
    # --- fins (four: two stern planes, two rudders; auvcore.propulsion) -------------------------
    ("C_L_alpha", "1/rad", 0, prop.REMUS100_CL_ALPHA, "Prestero 2001, fin lift slope", "fin lift-curve slope"),
    ("S_fin", "m2", 2, -prop.REMUS100_Z_UUDS / (prop.REMUS100_RHO * prop.REMUS100_CL_ALPHA),
     "from Prestero's Z_uuds = -9.64 kg/(m rad) = -rho C_L_alpha S_fin for the pair (section 17.5)",
     "area of one fin"),
    ("x_fin", "m", 1, prop.REMUS100_X_FIN, "-M_uuds / Z_uuds of Prestero's table", "fin post position on the body x axis"),
    # --- propeller (auvcore.propulsion: Fossen 2021 section 9.1, calibrated to Prestero's cruise) ---
    ("prop_D", "m", 1, prop.REMUS100_PROP_D, "Allen, Vorus, Prestero 2000 (5.5 in)", "propeller diameter"),
    ("K_T0", "1", 0, prop.REMUS100_KT0, "Wageningen B3 (Fossen's remus100.py)", "bollard thrust coefficient"),
    ("K_T1", "1", 0, prop.REMUS100_KT1, "calibrated to Prestero's 3.86 N at 1500 rpm, 1.5 m/s (EQUATIONS 19)",
     "slope dK_T/dJ"),
    ("K_Q0", "1", 0, prop.REMUS100_KQ0, "Wageningen B3 (Fossen's remus100.py)", "bollard torque coefficient"),
    ("K_Q1", "1", 0, prop.REMUS100_KQ1, "calibrated to Prestero's K_prop = -0.543 N.m at cruise (EQUATIONS 19)",
     "slope dK_Q/dJ"),
    ("n_max", "1/s", -1, prop.REMUS100_N_MAX, "2500 rpm: the rated 2.5 m/s on Prestero's calibrated curve "
     "(EQUATIONS 17.12, 19.1); scaled at equal J and speed",
     "largest propeller rate"),
    # --- hull length, for the sea surface (issue 25, section 17.13) -------------------------------
    ("L_hull", "m", 1, 1.3327, "Hall and Anstee 2011's coefficient file (L = 1.3327 m; Prestero's hull, 1.33 m)",
     "hull length, taken from -L/2 (tail, propeller) to +L/2 (nose) about the body origin"),
)

#: auv160 values that are not the scaled REMUS value (docs/EQUATIONS.md 17.3).
_AUV160 = {
    "m": 160.0,                                   # Table 1
    "X_udot": -(round(160.0 + 0.93 * LAMBDA ** 3, 4) - 160.0),  # the 3-DOF plant's m_u = 164.8819
    "Z_wdot": -(411.6 - 160.0),                   # Table 1's m_w
    "Y_vdot": -(411.6 - 160.0),                   # symmetry of the hull
    "B_minus_W": 0.0,                             # neutral, as the paper's vehicle
}

def _scaled(value, power):
    """The 160 kg value: :func:`auvcore.model.scaled` (rounded to 4 decimals, as the 3-DOF plant's
    coefficients) where it is at least 1 in magnitude, unrounded below (fin area, z_G, ...); a
    dimensionless value (power 0) as it is."""
    if power == 0:
        return value
    exact = value * LAMBDA ** power
    return scaled(value, power) if abs(exact) >= 1.0 else exact


#: Names of the preset coefficients, in table order.
COEFFICIENTS = tuple(row[0] for row in _TABLE)
_UNITS = {row[0]: row[1] for row in _TABLE}

#: ``{vehicle: {coefficient: value}}`` (NED, SI).
PRESETS = {
    "remus100": {row[0]: row[3] for row in _TABLE},
    "auv160": {row[0]: _AUV160.get(row[0], _scaled(row[3], row[2])) for row in _TABLE},
}

_PRESET_ACTUATORS = {"auv160": "thrusters", "remus100": "fins"}


def preset_actuators(vehicle):
    """The actuators a preset flies with: auv160 the paper's two stern thrusters, remus100 propeller and fins."""
    return _PRESET_ACTUATORS[vehicle]


def coefficient(p, name):
    """The value the plant uses: the preset's ``name`` times ``<name>_scale`` (B_minus_W: plus its offset)."""
    v = PRESETS[p.vehicle][name] * getattr(p, name + "_scale")
    if name == "B_minus_W":
        v += p.B_minus_W_offset
    return v



def _scale_fields():
    return [(name + "_scale", float,
             param(1.0, "1", f"Factor on the preset's {name} ({desc}; {_UNITS[name]}; remus100 "
                   f"{PRESETS['remus100'][name]:.6g}, auv160 {PRESETS['auv160'][name]:.6g}; {src}).",
                   "EQUATIONS 17.3", min=0.0, max=100.0))
            for name, _, _, _, src, desc in _TABLE]


def _check_relations(self, owner=None):
    owner = owner or type(self).__name__
    if self.vehicle not in VEHICLES:
        raise ParameterError("vehicle", self.vehicle, f"one of {VEHICLES}", owner)
    if self.actuators not in ACTUATORS:
        raise ParameterError("actuators", self.actuators, f"one of {ACTUATORS}", owner)
    check_profile_options("bottom_columns", self.bottom_columns, "bottom_positive", self.bottom_positive, owner)
    if self.altimeter_axis not in ("vertical", "body"):
        raise ParameterError("altimeter_axis", self.altimeter_axis, "one of ('vertical', 'body')", owner)
    for name in ("m", "I_x", "I_y", "I_z", "rho"):
        if coefficient(self, name) <= 0.0:
            raise ParameterError(name + "_scale", getattr(self, name + "_scale"), "> 0 (the " + name + " must be > 0)",
                                 owner)


def _active_actuators(self):
    """The actuators in use: the parameter, or the preset's when it is ''."""
    return self.actuators or preset_actuators(self.vehicle)


_OWN = [
    ("vehicle", str, param("auv160", "", "Vehicle preset: 'auv160' (the paper's 160 kg vehicle, Prestero's REMUS "
                           "100 scaled; thrusters and rudders) or 'remus100' (Prestero's table at 30.48 kg; propeller "
                           "and four fins).", "EQUATIONS 17.3", kind="string")),
    ("actuators", str, param("", "", "Actuators: '' (the preset's: auv160 'thrusters', remus100 'fins'), 'force' "
                             "(the X, M inputs applied directly), 'thrusters' (inputs T1, T2: two stern thrusters at "
                             "+-thruster_d) or 'fins' (inputs n_prop, delta_s: propeller and stern planes); the rudders "
                             "(input delta_r) always steer.", "EQUATIONS 17.5", kind="string")),
    ("B_minus_W_offset", float, param(0.0, "N", "Added to the preset's buoyancy minus weight (remus100 +3.34 N, "
                                      "auv160 0 N).", "EQUATIONS 17.3", min=-1.0e4, max=1.0e4)),
    # --- current (the 3-DOF plant's V_c, theta_c in the north-down plane, plus an east component) ---
    ("V_c", float, param(0.0, "m/s", "Current speed in the north-down plane (as the 3-DOF plant's V_c).",
                         "EQUATIONS 17.2", min=0.0, max=5.0)),
    ("theta_c", float, param(0.0, "rad", "Current direction in the north-down plane, from north towards down (as "
                             "the 3-DOF plant's theta_c).", "EQUATIONS 17.2")),
    ("V_c_east", float, param(0.0, "m/s", "East component of the current (a cross current on a northbound "
                              "track).", "EQUATIONS 17.2", min=-5.0, max=5.0)),
    ("current_sigma", float, param(0.0, "m/s", "Standard deviation of each Gauss-Markov current component "
                                   "(0: constant).", "EQUATIONS 13.2, 17.2", min=0.0, max=5.0)),
    ("current_tau", float, param(300.0, "s", "Correlation time of the Gauss-Markov current.", "EQUATIONS 13.2",
                                 min=0.0, min_exclusive=True)),
    ("current_seed", float, param(1.0, "1", "Seed of the current's random drift (an integer value).",
                                  "EQUATIONS 13.2", min=0.0)),
    # --- initial state ------------------------------------------------------------------------------
    ("x0", float, param(0.0, "m", "Initial north position (along the straight track).", "EQUATIONS 17.1")),
    ("y0", float, param(0.0, "m", "Initial east position.", "EQUATIONS 17.1")),
    ("z0", float, param(40.0, "m", "Initial depth (z down).", "EQUATIONS 17.1")),
    ("phi0", float, param(0.0, "rad", "Initial roll (NED).", "EQUATIONS 17.1", min=-math.pi, max=math.pi)),
    ("theta0", float, param(0.0, "rad", "Initial pitch, positive nose-down (the 3-DOF plant's convention).",
                            "EQUATIONS 17.1", min=-math.pi, max=math.pi)),
    ("psi0", float, param(0.0, "rad", "Initial heading (NED: clockwise from north).", "EQUATIONS 17.1",
                          min=-2.0 * math.pi, max=2.0 * math.pi)),
    ("u0", float, param(1.0, "m/s", "Initial surge speed relative to the water.", "EQUATIONS 17.1")),
    ("v0", float, param(0.0, "m/s", "Initial sway speed relative to the water.", "EQUATIONS 17.1")),
    ("w0", float, param(0.0, "m/s", "Initial heave speed relative to the water.", "EQUATIONS 17.1")),
    ("p0", float, param(0.0, "rad/s", "Initial roll rate (NED).", "EQUATIONS 17.1")),
    ("q0", float, param(0.0, "rad/s", "Initial pitch rate, positive nose-down (the 3-DOF plant's convention).",
                        "EQUATIONS 17.1")),
    ("r0", float, param(0.0, "rad/s", "Initial yaw rate (NED).", "EQUATIONS 17.1")),
    ("n0", float, param(0.0, "1/s", "Initial propeller rate (rev/s; actuators = 'fins'; e.g. the trim's, "
                        "fmu_6dof.trim).", "EQUATIONS 17.5, 17.9", min=-1.0e4, max=1.0e4)),
    ("delta_s0", float, param(0.0, "rad", "Initial stern-plane angle (actuators = 'fins').", "EQUATIONS 17.5, 17.9",
                              min=-1.5, max=1.5)),
    ("delta_r0", float, param(0.0, "rad", "Initial rudder angle.", "EQUATIONS 17.5, 17.9", min=-1.5, max=1.5)),
    # --- thrusters (the 3-DOF plant's, docs/EQUATIONS.md 14.1) -----------------------------------------
    ("thruster_d", float, thruster_d_param()),
    ("T_fwd_max", float, T_fwd_param()),
    ("T_rev_max", float, T_rev_param()),
    ("thruster_tau", float, param(0.1, "s", "Time constant of the first-order spin-up lag of each thruster.",
                                  "EQUATIONS 14.1", min=1e-4, max=10.0)),
    # --- fins and propeller (docs/EQUATIONS.md 17.5, 19) ------------------------------------------------
    ("fin_delta_max", float, param(prop.REMUS100_DELTA_MAX, "rad", "Deflection limit of every fin (15 deg, "
                                   "PythonVehicleSimulator lib/actuator.py).", "EQUATIONS 17.5", min=0.0,
                                   min_exclusive=True, max=1.5)),
    ("fin_rate_max", float, param(math.radians(60.0), "rad/s", "Rate limit of every fin servo (60 deg/s: this "
                                  "project's choice, the order of a small-AUV fin servo).", "EQUATIONS 17.5",
                                  min=0.0, min_exclusive=True)),
    ("fin_tau", float, param(0.1, "s", "Time constant of the fin servo lag (0.1 s, PythonVehicleSimulator "
                             "lib/actuator.py).", "EQUATIONS 17.5", min=1e-4, max=10.0)),
    ("fin_alpha_stall", float, param(prop.REMUS100_ALPHA_STALL, "rad", "Stall angle of the fins (EQUATIONS 19).",
                                     "EQUATIONS 17.5, 19", min=0.0, min_exclusive=True, max=1.5)),
    ("prop_tau", float, param(1.0, "s", "Time constant of the propeller rate's first-order lag (T_n = 1 s of "
                              "Fossen's remus100.py).", "EQUATIONS 17.5", min=1e-4, max=100.0)),
    ("wake_fraction", float, param(prop.REMUS100_WAKE_FRACTION, "1", "Wake fraction w: advance speed (1 - w) u "
                                   "(Allen et al. 2000).", "EQUATIONS 19", min=0.0, max=0.9)),
    ("thrust_deduction", float, param(prop.REMUS100_THRUST_DEDUCTION, "1", "Thrust deduction t: the hull feels "
                                      "(1 - t) T (Fossen's remus100.py).", "EQUATIONS 19", min=0.0, max=0.9)),
    # --- bottom and its sensors (the 3-DOF plant's, docs/EQUATIONS.md 15.1) ---------------------------
    ("bottom", str, param("slope", "", "Bottom for the sensors: 'slope', 'sine', 'straight', a profile CSV file "
                          "(depth against the north coordinate) or a seabed grid file (.asc ESRI ASCII, .xyz XYZ "
                          "text: depth against north x and east y).", "EQUATIONS 13.3, 17.6, 21", kind="string")),
    ("bottom_columns", str, columns_param("bottom")),
    ("bottom_positive", str, bottom_positive_param()),
    ("bottom_offset", float, param(8.0, "m", "Depth of the bottom below a built-in path; a profile file is the "
                                   "bottom itself.", "EQUATIONS 13.3, 15.1")),
    ("altimeter_axis", str, param("vertical", "", "Altimeter ray: 'vertical' or 'body' (along the body's z axis, "
                                  "roll and pitch included).", "EQUATIONS 15.1, 17.6", kind="string")),
    ("altimeter_rate", float, param(0.0, "Hz", "Altimeter sample rate, held between samples (0: every step).",
                                    "EQUATIONS 15.1", min=0.0, max=1000.0)),
    ("altimeter_max_range", float, param(1.0e6, "m", "Altimeter range beyond which it has no return.",
                                         "EQUATIONS 15.1", min=0.0, min_exclusive=True)),
    ("sounder_angle", float, param(0.5236, "rad", "Down-look angle of the forward echo sounder below the body x "
                                   "axis.", "EQUATIONS 15.1, 17.6", min=-1.5707963267948966, max=1.5707963267948966)),
    ("sounder_rate", float, param(5.0, "Hz", "Forward echo sounder sample rate (Imagenex 852: 5 Hz, REALISM.md).",
                                  "EQUATIONS 15.1", min=0.0, max=1000.0)),
    ("sounder_max_range", float, param(50.0, "m", "Forward echo sounder range beyond which it has no return.",
                                       "EQUATIONS 15.1", min=0.0, min_exclusive=True)),
    ("sigma_altitude", float, param(0.0, "m", "Standard deviation of the altimeter noise.", "EQUATIONS 13.3",
                                    min=0.0)),
] + [
    (f"sigma_{name}", float, param(0.0, unit, f"Standard deviation of the noise on the {name} output (as the 3-DOF "
                                   "plant's).", "EQUATIONS 13.3, 17.6", min=0.0))
    for name, unit in (("x", "m"), ("z", "m"), ("theta", "rad"), ("u", "m/s"), ("w", "m/s"), ("q", "rad/s"))
] + [
    ("sigma_sounder", float, param(0.0, "m", "Standard deviation of the forward echo sounder's noise.",
                                   "EQUATIONS 15.1", min=0.0)),
    ("noise_seed", float, param(2.0, "1", "Seed of the sensor noise (an integer value).", "EQUATIONS 13.3",
                                min=0.0)),
    # --- integration ---------------------------------------------------------------------------------
    ("max_substep", float, param(0.05, "s", "Largest internal RK4 step inside one communication step (one per "
                                 "20 Hz step: the states within 2e-4 of a 0.001 s integration over 60 s, EQUATIONS "
                                 "17.7).", "EQUATIONS 17.7", min=1e-6, max=1.0)),
]
#: Appended after the factors (issue 25).
_APPENDED = [("altimeter_blanking", float, altimeter_blanking_param()),
             ("z_surface", float, param(0.0, "m", "Depth coordinate z of the sea surface (0: z is the depth below it). "
                                        "A scenario whose world lies above z = 0 (the paper's sine path starts at "
                                        "z = -15 m: the paper has no surface) puts the surface above it.",
                                        "EQUATIONS 17.13", min=-1.0e5, max=1.0e5))]

SixDofParams = dataclasses.make_dataclass(
    "SixDofParams", _OWN + _scale_fields() + _APPENDED, frozen=True,
    namespace={"check_relations": _check_relations, "active_actuators": _active_actuators,
               "__doc__": "Parameters of the 6-DOF truth plant (docs/EQUATIONS.md 17): preset, factors, "
                          "actuators, current, initial state, sensors, integration."})
SixDofParams.__module__ = __name__

def weight(p):
    """W = m g (N) of the parameters' vehicle."""
    return coefficient(p, "m") * GRAVITY
