"""The sampled design of the law (design = "sampled", docs/EQUATIONS.md 14), as pure functions."""
import dataclasses
import math

import numpy as np
import pytest

from fmu_controller.discrete import DiscreteController
from fmu_controller.params import THETA_NAMES, ControllerParams
from fmu_controller.sampled_design import command_filter_rates, predict
from fmu_plant import dynamics
from fmu_plant.params import PlantParams
from fmu_plant.vehicle import Vehicle
from harness.scenario import load_scenario
from auvcore.spec import ParameterError, check


def _true_model(pp):
    """Controller parameters whose known heave model and current are the plant's; the true estimates."""
    cp = ControllerParams(m_w=pp.m_w, m_uq=pp.m_uq, Z_uw=pp.Z_uw, Z_wabsw=pp.Z_wabsw, V_c=pp.V_c,
                          theta_c=pp.theta_c)
    return cp, tuple(getattr(pp, n) for n in THETA_NAMES)


def test_prediction_with_the_true_model_is_the_plant_to_third_order():
    """One midpoint step of the controller's model against the plant's RK4 over the same tau."""
    pp = PlantParams()
    cp, theta = _true_model(pp)
    y = (3.0, 36.0, 0.4, 0.8, 0.05, -0.2)
    errs = []
    for tau in (0.05, 0.025):
        exact = dynamics.integrate(y, 20.0, -5.0, pp, tau)
        got = predict(y, tau, 20.0, -5.0, theta, cp, pp.V_c, pp.theta_c)
        errs.append(max(abs(a - b) for a, b in zip(got, exact)))
    assert errs[0] < 1e-4
    assert errs[0] / errs[1] == pytest.approx(8.0, rel=0.25)      # local error O(tau^3)
    assert predict(y, 0.0, 20.0, -5.0, theta, cp, pp.V_c, pp.theta_c) == y


def _filter(cp, q_cmd, t_end, dt=1e-3):
    q, r, qs, rs = 0.0, 0.0, [], []
    for _ in range(int(round(t_end / dt))):
        k1 = command_filter_rates(q, r, q_cmd, cp)
        k2 = command_filter_rates(q + 0.5 * dt * k1[0], r + 0.5 * dt * k1[1], q_cmd, cp)
        k3 = command_filter_rates(q + 0.5 * dt * k2[0], r + 0.5 * dt * k2[1], q_cmd, cp)
        k4 = command_filter_rates(q + dt * k3[0], r + dt * k3[1], q_cmd, cp)
        q += dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        r += dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        qs.append(q)
        rs.append(r)
    return np.array(qs), np.array(rs)


def test_command_filter_bounds_the_command_and_its_rate():
    cp = ControllerParams(q_max=0.15, q_dot_max=0.08)   # a rate limit that binds for most of the rise
    q, r = _filter(cp, 5.0, 10.0)                  # a raw command far beyond q_max
    assert np.max(np.abs(r)) <= cp.q_dot_max * (1 + 1e-9)
    assert np.max(q) <= cp.q_max * 1.002            # zeta = 0.9: overshoot exp(-pi zeta/sqrt(1-zeta^2)) = 0.15 %
    assert q[-1] == pytest.approx(cp.q_max, rel=1e-3)
    # it takes about q_max / q_dot_max = 1.9 s to get there: the rate limit binds
    assert np.argmax(q > 0.95 * cp.q_max) * 1e-3 == pytest.approx(0.95 * cp.q_max / cp.q_dot_max + 0.5, abs=0.4)


def test_command_filter_is_the_linear_second_order_filter_for_small_commands():
    cp = ControllerParams()
    w, z, a = cp.filter_omega, cp.filter_zeta, 0.01      # 0.01 rad/s: neither limit binds
    q, _ = _filter(cp, a, 5.0)
    t = np.arange(1, len(q) + 1) * 1e-3
    wd = w * math.sqrt(1 - z * z)
    step = a * (1 - np.exp(-z * w * t) * (np.cos(wd * t) + z * w / wd * np.sin(wd * t)))
    np.testing.assert_allclose(q, step, atol=1e-9)


def _run(sc, h, n):
    v, c = Vehicle(sc.plant), DiscreteController(sc.controller)
    y = v.outputs
    c.evaluate(y[:8])
    xi = []
    for _ in range(n):
        o = c.last
        y = v.step(o.X, o.M, h, *c.thrusts)
        c.advance(h)
        c.evaluate(y[:8])
        xi.append(list(c.design.f))
    return c, np.array(xi)


def test_compensators_stay_zero_without_limits_and_move_when_the_thrusters_clip():
    """xi_1, xi_2 are driven only by X_a - X, M_a - M (EQUATIONS 14.4)."""
    sc = load_scenario("slope-real")
    free = sc.replace(plant={"actuators": "force"}, controller={"actuators": "force"})
    _, xi = _run(free, 0.05, 100)
    assert not np.any(xi[:, 3:])                           # exactly zero: nothing was clipped
    assert np.max(np.abs(xi[:, 2])) > 1e-3                  # xi_e: the filter's lag (q_max binds at the start)
    c, xi = _run(sc, 0.05, 100)                            # the thrusters clip M in the first seconds
    assert np.max(np.abs(xi[:, 4])) > 1e-3 and np.max(np.abs(xi[:, 3])) > 1e-3
    assert c.last.T1 + c.last.T2 == pytest.approx(c.last.X_a, abs=1e-12)


def test_outputs_are_the_demand_its_allocation_and_the_filtered_command():
    sc = load_scenario("slope-real")
    c, _ = _run(sc, 0.05, 40)
    o = c.last
    out = dict(zip(("X", "M", "s"), c.outputs()[:3]))
    assert out["X"] == o.X and out["M"] == o.M and out["s"] == c.s
    assert c.outputs()[-13:-11] == (o.T1, o.T2) and c.outputs()[-7:-5] == (0.0, 0.0)   # thrusters: no fins
    assert c.outputs()[-5] == 0.0                                                        # no mission: phase 0
    d = sc.controller.thruster_d
    assert -40.0 <= o.T1 <= 50.0 and -40.0 <= o.T2 <= 50.0
    assert d * (o.T1 - o.T2) == pytest.approx(o.M_a, abs=1e-12)
    assert o.q_d == pytest.approx(c.design.f[0] + 0.5 * 0.05 * c.design.f[1], abs=1e-15)   # q_c at the midpoint


def test_snapshot_and_rollback_restore_the_sampled_state_exactly():
    sc = load_scenario("slope-real")
    c, _ = _run(sc, 0.05, 30)
    meas = (5.0, 38.0, 0.2, 0.9, 0.02, 0.01, 3.0, 1.0)
    before = c.evaluate(meas)
    snap = c.snapshot()
    c.advance(0.05)
    c.evaluate(meas)
    c.rollback(snap)
    assert c.evaluate(meas) == before


def test_design_and_actuators_are_checked_naming_the_value():
    with pytest.raises(ParameterError, match="design") as exc:
        check(dataclasses.replace(ControllerParams(), design="fast"))
    assert "'fast'" in str(exc.value) and "sampled" in str(exc.value)
    with pytest.raises(ParameterError, match="actuators"):
        check(dataclasses.replace(ControllerParams(), actuators="planes"))


def test_kinematic_duals_direction_b_alone_is_bit_for_bit():
    """law.kinematic_duals(rate=False), the sampled design's call on DualB numbers, gives the two-direction
    run's floats, values and the b parts of e, chi, delta bit for bit (slope-6dof's controller, 2000 random states
    near its path)."""
    import math
    import random
    from harness.scenario import load_scenario
    from fmu_controller import law
    from fmu_controller.discrete import DiscreteController
    cp = load_scenario("slope-6dof").controller
    path = DiscreteController(cp).path
    rnd = random.Random(26)
    for k in range(2000):
        s = rnd.uniform(-5.0, path.length + 5.0)
        xp, zp = path.point(s)
        meas = (xp + rnd.gauss(0.0, 2.0), zp + rnd.gauss(0.0, 2.0), rnd.uniform(-1.2, 1.2), rnd.uniform(0.0, 2.0),
                rnd.gauss(0.0, 0.3), rnd.gauss(0.0, 0.3))
        B = None if k % 3 == 0 else rnd.uniform(-40.0, 40.0)
        z_clip = None if k % 2 else 2.0
        full = law.kinematic_duals(meas, s, cp, path, None, z_clip, B)
        half = law.kinematic_duals(meas, s, cp, path, None, z_clip, B, False)
        for i, (f, h) in enumerate(zip(full, half)):
            if i in (10, 13, 14):                          # e, chi, delta: values and b
                assert (f.v, f.b) == (h.v, h.b)
            elif hasattr(f, "b"):                          # q_d, sigma, U: floats, the values
                assert isinstance(h, float) and f.v == h
            else:
                assert f == h or (math.isnan(f) and math.isnan(h))
    assert law.buoyancy_heave(0.3, 12.5) == law.buoyancy_force(0.3, 12.5)[1]


def test_adaptation_rates_follow_the_parameter_set_of_each_call():
    """adaptation_rates keeps the gains of the last parameter set it saw: calls alternating between two sets (other
    gains) each get their own set's rates, H_i Gamma_i, bit for bit."""
    import dataclasses
    from fmu_controller import law
    cp_a = load_scenario("slope-6dof").controller
    cp_b = dataclasses.replace(cp_a, H_m_u=7.0, H_M_uq=3.5, H_X_qq=0.25)
    th = list(cp_a.theta_hat0())
    args = (1.1, 0.07, -0.03, 0.02, -0.01, 0.005)
    for cp in (cp_a, cp_b, cp_a, cp_b, cp_b, cp_a):
        u, w, q, z1, z2, r = args
        reg = (-cp.u_d_dot * z1, -r * z2, w * q * z1, u * w * z2, u * abs(w) * z2, w * w * z2, w * abs(w) * z2,
               u * q * z2, w * abs(q) * z2, q * abs(q) * z2, u * abs(u) * z1, w * w * z1, q * q * z1)
        want = tuple(hg * g for hg, g in zip(cp.gains_H(), reg))
        assert law.adaptation_rates(th, cp, u, w, q, z1, z2, r) == want
