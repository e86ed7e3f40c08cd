"""What a campaign draws for each run, and the scenario a run's draws make (harness/campaigns/sweep.py).

Run ``i`` of a campaign with ``seed`` draws from ``numpy.random.Generator(PCG64(SeedSequence(seed,
spawn_key=(i,))))``, one uniform value per drawn column in the order of :data:`DRAWN` (the 3-DOF
plant) or :data:`DRAWN_6DOF` (the 6-DOF truth plant, docs/EQUATIONS.md 17 and 20), each in its
:data:`RANGES`; :func:`drawn_scenario` applies them.  The distributions are listed in the
docstring of :mod:`harness.campaigns.sweep`.
"""
import math

import numpy as np

__all__ = ["SPREAD", "PARAMETERS", "DRAWN", "PARAMETERS_6DOF", "B_MINUS_W_SPREAD", "DRAWN_6DOF", "RANGES",
           "draw_run", "is_6dof", "scenario_drawn", "check_drawable", "drawn_scenario"]

#: Relative half-width of the uniform factor on each drawn plant parameter.
SPREAD = 0.30
#: Plant parameters drawn as factor U(1 - SPREAD, 1 + SPREAD) times the scenario's true value.
PARAMETERS = ("m_u", "m_w", "m_q", "m_wq", "m_uq", "X_uu", "X_qq", "Z_uw", "Z_wabsw", "M_qabsq", "M_uq",
              "M_uw", "M_wabsw")

#: Every drawn column: (name, unit, distribution text).  Draw order = this order.
DRAWN = tuple([(f"f_{p}", "1", f"U({1 - SPREAD:g}, {1 + SPREAD:g}); plant {p} = f_{p} x its true value")
               for p in PARAMETERS]
              + [("V_c", "m/s", "U(0, 0.3); true and told current speed"),
                 ("theta_c", "rad", "U(-pi, pi); true and told current direction, from x towards z"),
                 ("dx0", "m", "U(-5, 5); added to the scenario's x0"),
                 ("dz0", "m", "U(-5, 5); added to the scenario's z0"),
                 ("dtheta0", "rad", "U(-0.3, 0.3); added to the scenario's theta0")])

#: The 6-DOF truth plant's coefficients drawn as factors U(1 - SPREAD, 1 + SPREAD) on its ``<name>_scale``
#: (docs/EQUATIONS.md 17.3): the rigid-body mass and inertias, every added mass, every damping and lift
#: coefficient, the fins' lift slope and the height z_G of the weight below the buoyancy.
PARAMETERS_6DOF = ("m", "I_x", "I_y", "I_z", "X_udot", "Y_vdot", "Z_wdot", "K_pdot", "M_qdot", "N_rdot", "Y_rdot",
                   "Z_qdot", "M_wdot", "N_vdot", "X_uu", "Y_vv", "Z_ww", "K_pp", "M_qq", "N_rr", "Y_rr", "Z_qq",
                   "M_ww", "N_vv", "Y_uv", "Y_ur", "Z_uw", "Z_uq", "M_uw", "M_uq", "N_uv", "N_ur", "C_L_alpha", "z_G")
#: Half-width of the drawn net buoyancy B - W (N): 1.1 % of the 160 kg vehicle's weight, REMUS 100's own
#: +3.34 N of its 299 N (Prestero 2001, TRUTH-MODEL.md), either way.
B_MINUS_W_SPREAD = round(0.0112 * 160.0 * 9.81, 1)
#: The 6-DOF campaign's drawn columns, in draw order.
DRAWN_6DOF = tuple([(f"f_{p}", "1", f"U({1 - SPREAD:g}, {1 + SPREAD:g}); plant {p} = f_{p} x the scenario's")
                    for p in PARAMETERS_6DOF]
                   + [("B_minus_W", "N", f"U(-{B_MINUS_W_SPREAD:g}, {B_MINUS_W_SPREAD:g}); added to the scenario's "
                       "net buoyancy (B_minus_W_offset); the controller is not told"),
                      ("current_speed", "m/s", "U(0, 0.3); speed of the 3-D current"),
                      ("current_azimuth", "rad", "U(-pi, pi); its horizontal direction, clockwise from north"),
                      ("current_elevation", "rad", "U(-pi/4, pi/4); its angle below the horizontal (down positive)"),
                      ("dx0", "m", "U(-5, 5); added to the scenario's x0"),
                      ("dz0", "m", "U(-5, 5); added to the scenario's z0"),
                      ("dtheta0", "rad", "U(-0.3, 0.3); added to the scenario's theta0")])

#: The uniform range of every drawn column (the draws, and the failures figure's axes).
RANGES = {**{f"f_{q}": (1 - SPREAD, 1 + SPREAD) for q in PARAMETERS + PARAMETERS_6DOF},
          "V_c": (0.0, 0.3), "theta_c": (-math.pi, math.pi), "dx0": (-5.0, 5.0), "dz0": (-5.0, 5.0),
          "dtheta0": (-0.3, 0.3), "B_minus_W": (-B_MINUS_W_SPREAD, B_MINUS_W_SPREAD), "current_speed": (0.0, 0.3),
          "current_azimuth": (-math.pi, math.pi), "current_elevation": (-math.pi / 4, math.pi / 4)}


def draw_run(seed, index, drawn=DRAWN):
    """The drawn values of run ``index`` of a campaign with ``seed`` (a dict in the order of ``drawn``:
    :data:`DRAWN` for the 3-DOF plant, :data:`DRAWN_6DOF` for the 6-DOF plant); each uniform in its
    :data:`RANGES`."""
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence(int(seed), spawn_key=(int(index),))))
    return {name: float(rng.uniform(*RANGES[name])) for name, _, _ in drawn}


def is_6dof(scenario):
    """True when the scenario's plant is the 6-DOF truth plant (its draws are :data:`DRAWN_6DOF`)."""
    return hasattr(scenario.plant, "B_minus_W_offset")


def scenario_drawn(scenario):
    """The drawn columns of a campaign on ``scenario``: :data:`DRAWN_6DOF` on the 6-DOF plant, else :data:`DRAWN`."""
    return DRAWN_6DOF if is_6dof(scenario) else DRAWN


def check_drawable(scenario):
    """Refuse a scenario whose plant or controller lacks a field the draws set (e.g. a plant of another kind).

    Raises ScenarioError (a ValueError) naming the role, its parameter class and the missing fields.
    """
    from harness.scenario import ScenarioError
    plant_fields = ((tuple(f"{p}_scale" for p in PARAMETERS_6DOF)
                     + ("B_minus_W_offset", "V_c", "theta_c", "V_c_east", "x0", "z0", "theta0")) if is_6dof(scenario)
                    else PARAMETERS + ("V_c", "theta_c", "x0", "z0", "theta0"))
    for role, names in (("plant", plant_fields), ("controller", ("V_c", "theta_c"))):
        p = getattr(scenario, role)
        missing = [n for n in names if not hasattr(p, n)]
        if missing:
            raise ScenarioError(f"{scenario.source}: the sweep draws the plant's parameters and the current; "
                                f"the {role} of this scenario ({type(p).__name__}) has no {', '.join(missing)}")


def drawn_scenario(scenario, draws):
    """The scenario with one run's draws applied (bounds checked by ``Scenario.replace``).

    3-DOF plant: its PARAMETERS times their factors, the current (true and told), the initial offsets.
    6-DOF plant: each ``<name>_scale`` of PARAMETERS_6DOF times its factor, the net buoyancy offset, the 3-D
    current split into the plant's north-down part (V_c, theta_c, which the controller is told, the paper's
    known-current assumption) and its east part V_c_east (told to nobody), the initial offsets.
    """
    pp = scenario.plant
    if is_6dof(scenario):
        plant = {f"{p}_scale": getattr(pp, f"{p}_scale") * draws[f"f_{p}"] for p in PARAMETERS_6DOF}
        speed, az, el = draws["current_speed"], draws["current_azimuth"], draws["current_elevation"]
        north, east, down = speed * math.cos(el) * math.cos(az), speed * math.cos(el) * math.sin(az), speed * math.sin(el)
        V_c, theta_c = math.hypot(north, down), math.atan2(down, north)
        plant.update(B_minus_W_offset=pp.B_minus_W_offset + draws["B_minus_W"], V_c=V_c, theta_c=theta_c,
                     V_c_east=east, x0=pp.x0 + draws["dx0"], z0=pp.z0 + draws["dz0"],
                     theta0=pp.theta0 + draws["dtheta0"])
        return scenario.replace(plant=plant, controller={"V_c": V_c, "theta_c": theta_c})
    plant = {p: getattr(pp, p) * draws[f"f_{p}"] for p in PARAMETERS}
    plant.update(V_c=draws["V_c"], theta_c=draws["theta_c"], x0=pp.x0 + draws["dx0"], z0=pp.z0 + draws["dz0"],
                 theta0=pp.theta0 + draws["dtheta0"])
    return scenario.replace(plant=plant, controller={"V_c": draws["V_c"], "theta_c": draws["theta_c"]})
