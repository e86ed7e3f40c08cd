#!/usr/bin/env python3
"""The numbers of docs/EQUATIONS.md 19.3 and 19.4 (issue 19): the known restoring moment measured both
ways, and the fin allocation at low speed.

    python docs/fins_results.py

1. **Known restoring terms** (19.4): slope-real and sine-real on the 3-DOF plant with the weight
   (``z_G`` such that W z_G = 53.5 N.m/rad at 160 kg) and/or the net buoyancy (``B_minus_W`` = 17.5 N),
   the controller's ``W_zG_known`` = 0 (off), 53.5 (exact) and 40 (25 % low), ``B_minus_W_known`` = 0 or
   exact, and the plant as shipped; the plain-Python sampled engine at the
   scenarios' 20 Hz, Gauss-Seidel (bit for bit the FMUs, tests/fmus/test_fmus.py).
2. **Fins at low speed** (19.3): the same scenarios with ``actuators = "fins"`` on the controller and
   the fins and propeller emulated on the 3-DOF plant by the controller's own laws
   (:func:`fins_emulated`: no servo lag, no stall, no local flow), with and without the weight.

Prints two markdown tables.
"""
import numpy as np

from auvcore import propulsion as P
from auvcore.model import GRAVITY, LAMBDA
from fmu_controller.discrete import DiscreteController
from fmu_plant.params import MASS
from fmu_plant.vehicle import Vehicle
from harness.outputs.metrics import settle_time, summarize
from harness.engines.sampled import run_sampled
from harness.scenario import load_scenario

#: W z_G = 53.5 N.m/rad at 160 kg (Prestero's z_G = 1.96 cm scaled by lambda; TRUTH-MODEL).
Z_G = 53.5 / (MASS * GRAVITY)
#: B - W = 0.75 lbf at 30.48 kg (Prestero) scaled by lambda^3: 17.5 N positively buoyant at 160 kg.
B_W = 0.75 * 4.44822162 * LAMBDA ** 3
#: The controller's fin and propeller coefficients scaled from REMUS 100 to 160 kg (lambda = 1.7379):
#: moment ~ lambda^3, diameter ~ lambda, rate ~ 1/lambda (equal advance ratio at equal speed).
FINS_160 = dict(actuators="fins", M_uuds=P.REMUS100_M_UUDS * LAMBDA ** 3, prop_D=P.REMUS100_PROP_D * LAMBDA,
                n_max=P.REMUS100_N_MAX / LAMBDA)


def restoring_table():
    rows = ["| scenario | plant | W_zG_known | B_minus_W_known | settle (s) | last-quarter max \\|z_F\\| (m) | "
            "max \\|M\\| commanded (N.m) | max \\|M_applied\\| (N.m) |", "|---|---|---|---|---|---|---|---|"]
    weight, both = {"z_G": Z_G}, {"z_G": Z_G, "B_minus_W": B_W}
    for name in ("slope-real", "sine-real"):
        sc = load_scenario(name)
        for label, plant, ctrl in (("as shipped", {}, {}), ("with the weight", weight, {}),
                                   ("with the weight", weight, {"W_zG_known": 53.5}),
                                   ("with the weight", weight, {"W_zG_known": 40.0}),
                                   ("buoyant", {"B_minus_W": B_W}, {}),
                                   ("buoyant", {"B_minus_W": B_W}, {"B_minus_W_known": B_W}),
                                   ("weight and buoyant", both, {}),
                                   ("weight and buoyant", both, {"W_zG_known": 53.5}),
                                   ("weight and buoyant", both, {"W_zG_known": 53.5, "B_minus_W_known": B_W})):
            s = sc.replace(plant=plant, controller=ctrl) if plant or ctrl else sc
            r = run_sampled(s, sc.step_s, "gauss-seidel")
            m = summarize(r.columns, s.controller.u_d)
            rows.append(f"| {name} | {label} | {s.controller.W_zG_known:g} | {s.controller.B_minus_W_known:.3g} | "
                        f"{m['settle_time_s']} | "
                        f"{m['last_quarter_max_abs_z_F']:.4f} | {m['max_abs_M']:.1f} | "
                        f"{np.max(np.abs(r.columns['M_applied'])):.2f} |")
    return "\n".join(rows)


def fins_emulated(name, controller=None, plant=None):
    """Run ``name`` with the controller's fin allocation and the fins and propeller emulated on the 3-DOF
    plant (``actuators = "force"``): each step the plant is driven by X = (1 - t) T(n_prop, (1 - w) u) and
    M = -M_uuds u|u| delta_s at that step's u.  Returns the columns (time, u, theta, z_F, x_F, M demanded,
    M given by the fins, delta_s, n_prop) as a dict of arrays."""
    sc = load_scenario(name)
    sc = sc.replace(plant=dict({"actuators": "force"}, **(plant or {})), controller=dict(FINS_160, **(controller or {})))
    cp, h = sc.controller, sc.step_s
    v, c = Vehicle(sc.plant), DiscreteController(cp)
    y = v.outputs
    c.evaluate(y[:8])
    rows = []
    for k in range(int(round(sc.t_end / h))):
        o, u = c.last, y[3]
        X = (1.0 - cp.thrust_deduction) * P.propeller_thrust(o.n_prop, (1.0 - cp.wake_fraction) * u, cp.rho,
                                                             cp.prop_D, cp.prop_KT0, cp.prop_KT1)
        M = -cp.M_uuds * u * abs(u) * o.delta_s
        rows.append((k * h, u, y[2], o.z_F, o.x_F, o.M, M, o.delta_s, o.n_prop))
        y = v.step(X, M, h, 0.0, 0.0)
        c.advance(h)
        c.evaluate(y[:8])
    a = np.array(rows)
    return dict(zip(("time", "u", "theta", "z_F", "x_F", "M", "M_fin", "delta_s", "n_prop"), a.T))


def fins_table():
    rows = ["| scenario | plant | W_zG_known | u >= fin_u_min at (s) | below it: max \\|M\\| asked / given (N.m) | "
            "max \\|M\\| given (N.m) | max \\|theta\\| (deg) | settle (s) | last-quarter max \\|z_F\\| (m) |",
            "|---|---|---|---|---|---|---|---|---|"]
    for name in ("slope-real", "sine-real"):
        for label, plant, ctrl in (("no weight", {}, {}), ("with the weight", {"z_G": Z_G}, {}),
                                   ("with the weight", {"z_G": Z_G}, {"W_zG_known": 53.5})):
            c = fins_emulated(name, ctrl, plant)
            t, u = c["time"], c["u"]
            k = int(np.argmax(u >= P.FIN_U_MIN))
            q = t >= 0.75 * t[-1]
            rows.append(f"| {name} | {label} | {ctrl.get('W_zG_known', 0.0):g} | {t[k]:.2f} | "
                        f"{np.max(np.abs(c['M'][:k + 1])):.1f} / {np.max(np.abs(c['M_fin'][:k + 1])):.2f} | "
                        f"{np.max(np.abs(c['M_fin'])):.2f} | {np.degrees(np.max(np.abs(c['theta']))):.0f} | "
                        f"{settle_time(t, c['x_F'], c['z_F'])} | {np.max(np.abs(c['z_F'][q])):.2f} |")
    return "\n".join(rows)


if __name__ == "__main__":
    print(restoring_table())
    print()
    print(fins_table())
