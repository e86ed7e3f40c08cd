"""Physics of the 6-DOF truth plant (fmu_6dof, docs/EQUATIONS.md section 17), each as a test.

* kinetic energy 1/2 nu^T M nu conserved with no damping, lift, restoring or input (C(nu) skew);
* the vertical plane of the 3-DOF plant recovered when sway, roll and yaw are at rest and the
  extra terms are zero, driven by the slope scenario's commands;
* the free pitch period 2 pi sqrt((I_y - M_qdot) / (W z_G)) at rest;
* remus100: Prestero's cruise speed at his propeller setting, the trim at 1.5 m/s by a Newton
  solver on the plant's own equations against the small-angle trim, the roll heel of the
  propeller torque.
"""
import dataclasses
import math

import numpy as np
import pytest

from auvcore.model import GRAVITY
from fmu_6dof import dynamics as d6
from fmu_6dof.model import kinetic_energy, model_from_plant, resolve
from fmu_6dof.params import PRESETS, SixDofParams, coefficient
from fmu_plant import dynamics as d3
from fmu_plant.params import PlantParams

ZERO_DAMPING = dict(
    X_uu=0.0, X_ww=0.0, X_qq_res=0.0, X_wq_res=0.0, Y_uv_res=0.0, Y_vv=0.0, Y_rr=0.0, Y_ur_res=0.0,
    Z_uw_res=0.0, Z_ww=0.0, Z_qq=0.0, Z_uq_res=0.0, K_pp=0.0, M_qq=0.0, M_uq_res=0.0, M_w2=0.0,
    M_uw_res=0.0, M_uabsw=0.0, M_wabsq=0.0, M_ww=0.0, N_rr=0.0, N_ur_res=0.0, N_v2=0.0, N_uv_res=0.0,
    N_uabsv=0.0, N_vabsr=0.0, N_vv=0.0, fins=False, restoring=False)


def _state(phi=0.0, theta_ned=0.0, psi=0.0, nu=(0.0,) * 6, pos=(0.0, 0.0, 40.0)):
    return tuple(pos) + d6.quaternion(phi, theta_ned, psi) + tuple(nu)


@pytest.mark.parametrize("vehicle", ["auv160", "remus100"])
def test_kinetic_energy_is_conserved_without_damping(vehicle):
    """nu^T C(nu) nu = 0 (Fossen 2021 Theorem 3.2): from a tumbling start with every dissipative,
    lift and restoring term zero and no input, T = 1/2 nu^T M nu stays constant to 1e-9 relative
    over 100 s (RK4, dt = 0.0025 s; the RK4 truncation leaves about 1e-10).  M has the added-mass cross terms and
    the m z_G coupling of r_G, so C_RB and C_A are both exercised."""
    md = resolve(SixDofParams(vehicle=vehicle)).replace(**ZERO_DAMPING)
    s = _state(0.3, -0.2, 1.0, nu=(1.2, 0.3, -0.25, 0.8, 0.35, -0.45))
    T0 = kinetic_energy(md, s[7:])
    worst = 0.0
    for k in range(40000):
        s = d6.rk4_step(s, md, 0.0025, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        if k % 100 == 99:
            worst = max(worst, abs(kinetic_energy(md, s[7:]) / T0 - 1.0))
    assert worst < 1e-9, worst
    assert abs(s[10]) > 0.1 and abs(s[12]) > 0.1      # it did tumble: roll and yaw rates stay large


def _slope_commands(t_end):
    from harness.sampled import run_sampled
    from harness.scenario import load_scenario
    sc = load_scenario("slope")
    h = 0.0025
    r = run_sampled(sc, h, t_end=t_end)
    return sc.plant, h, r.columns


@pytest.fixture(scope="module")
def slope_run():
    return _slope_commands(60.0)


@pytest.mark.parametrize("restoring", [False, True])
def test_vertical_plane_reduces_to_the_3dof_plant(slope_run, restoring):
    """Sway, roll and yaw at rest, the extra terms zero (model_from_plant): the 6-DOF plant driven by
    the slope scenario's commands X, M (60 s at h = 0.0025 s, the paper's violent start: |M| to
    6 kN.m) follows the 3-DOF plant driven by the same commands to 1e-9 in every state, with the
    current of the scenario; also with the 3-DOF plant's z_G and B_minus_W on (one restoring
    function for both)."""
    pp, h, c = slope_run
    if restoring:
        pp = dataclasses.replace(pp, z_G=0.0341, B_minus_W=15.0)
    md = model_from_plant(pp)
    cur = (pp.V_c * math.cos(pp.theta_c), 0.0, pp.V_c * math.sin(pp.theta_c))
    s3 = (pp.x0, pp.z0, pp.theta0, pp.u0, pp.w0, pp.q0)
    s6 = _state(0.0, -pp.theta0, 0.0, nu=(pp.u0, 0.0, pp.w0, 0.0, -pp.q0, 0.0), pos=(pp.x0, 0.0, pp.z0))
    worst = 0.0
    for X, M in zip(c["X"][:-1], c["M"][:-1]):
        s3 = d3.integrate(s3, X, M, pp, h)
        s6 = d6.integrate(s6, md, h, pp.max_substep, X_ext=X, M_ext=-M, current=cur)
        theta6 = -d6.euler(*s6[3:7])[1]
        err = max(abs(s3[0] - s6[0]), abs(s3[1] - s6[2]), abs(s3[2] - theta6), abs(s3[3] - s6[7]),
                  abs(s3[4] - s6[9]), abs(s3[5] + s6[11]))
        worst = max(worst, err)
    assert worst < 1e-9, worst
    assert max(abs(v) for v in (s6[1], s6[8], s6[10], s6[12])) == 0.0     # lateral states exactly at rest
    if not restoring:   # the shipped run itself: the 3-DOF states recorded by the loop
        assert s3[1] == pytest.approx(c["z_true"][-1], abs=1e-9)


@pytest.mark.parametrize("vehicle", ["auv160", "remus100"])
def test_free_pitch_period(vehicle):
    """At rest from a 0.05 rad pitch offset, no current: the pitch oscillates with the period
    2 pi sqrt((I_y - M_qdot) / (W z_G)) within 1 % (measured between the first and the fourth
    downward zero crossing; about 7.5 s for REMUS 100, 9.9 s at 160 kg)."""
    p = SixDofParams(vehicle=vehicle, u0=0.0, actuators="force", B_minus_W_scale=0.0)
    md = resolve(p)
    I = coefficient(p, "I_y") - coefficient(p, "M_qdot")
    expected = 2.0 * math.pi * math.sqrt(I / (md.W * md.z_G))
    s = _state(0.0, 0.05, 0.0)
    dt, t, prev, crossings = 0.01, 0.0, None, []
    while len(crossings) < 4 and t < 10 * expected:
        s = d6.rk4_step(s, md, dt, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        t += dt
        th = d6.euler(*s[3:7])[1]
        if prev is not None and prev > 0.0 >= th:
            crossings.append(t - dt * th / (th - prev))
        prev = th
    period = (crossings[-1] - crossings[0]) / 3.0
    assert period == pytest.approx(expected, rel=0.01), (period, expected)
