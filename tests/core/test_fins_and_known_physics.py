"""The controllers' fin allocation, the one pitch-torque function and the known restoring moment
(docs/EQUATIONS.md section 19)."""
import dataclasses
import math
import random

import pytest

from auvcore import propulsion as p
from auvcore.allocation import CONTROLLER_ACTUATORS, allocate_fins
from auvcore.spec import ParameterError, check
from fmu_baseline.discrete import DiscreteBaseline
from fmu_baseline.params import BaselineParams
from fmu_controller import law
from fmu_controller.discrete import DiscreteController
from fmu_controller.params import ControllerParams
from fmu_controller.ports import OUTPUTS
from fmu_controller.sampled_design import _model_rates
from fmu_plant.params import PlantParams
from harness.engines.monolithic import controller_path
from harness.scenario import load_scenario

CP = ControllerParams(actuators="fins")
K = -CP.M_uuds                                  # nose-down moment per u|u| and radian: +6.15 kg/rad


# --- the allocation (EQUATIONS 19.3) -------------------------------------------------------------

def test_fins_allocation_meets_an_attainable_demand_exactly():
    delta, n, X_a, M_a = allocate_fins(2.5, 3.0, 1.5, CP)
    assert (X_a, M_a) == (2.5, 3.0)
    assert delta == pytest.approx(3.0 / (6.15 * 2.25), rel=1e-15)            # hand: M / (-M_uuds u^2)
    # the rate through the propeller's inverse at the advance speed, for the thrust before deduction
    ua = (1.0 - 0.056) * 1.5
    assert 0.9 * p.propeller_thrust(n, ua, 1030.0, 0.14, p.REMUS100_KT0, p.REMUS100_KT1) == pytest.approx(2.5, rel=1e-12)
    # Prestero's cruise: 3.86 N on the hull at 1.5 m/s is 1500 rpm
    assert 60.0 * allocate_fins(3.86, 0.0, 1.5, CP)[1] == pytest.approx(1500.0, rel=1e-12)


def test_fins_allocation_clips_and_reports_what_it_gives():
    dmax = CP.delta_s_max
    delta, n, X_a, M_a = allocate_fins(500.0, 40.0, 1.0, CP)
    assert delta == dmax and n == CP.n_max
    assert M_a == pytest.approx(6.15 * 1.0 * dmax, rel=1e-15)                 # the authority at the limit
    assert X_a == pytest.approx(0.9 * p.propeller_thrust(CP.n_max, 0.944, 1030.0, 0.14, p.REMUS100_KT0,
                                                          p.REMUS100_KT1), rel=1e-15)
    assert X_a < 500.0
    d2, n2, X2, M2 = allocate_fins(-500.0, -40.0, 1.0, CP)
    assert d2 == -dmax and n2 == -CP.n_max and M2 == -M_a and X2 < 0.0


def test_fins_at_low_speed_give_almost_nothing_and_the_command_stays_bounded():
    """Below fin_u_min the angle is taken at fin_u_min's authority; the moment given is that at u."""
    for u in (0.0, 0.1, 0.3):
        delta, _, _, M_a = allocate_fins(0.5, 0.2, u, CP)
        assert delta == pytest.approx(0.2 / (6.15 * 0.25), rel=1e-15)        # bounded, not 0.2 / (K u^2)
        assert M_a == pytest.approx(6.15 * u * u * delta, rel=1e-15, abs=0.0)
        assert abs(M_a) < 0.2 * (u / 0.5) ** 2 + 1e-15                        # the demand is not met


def test_actuators_values_and_the_plant_refusal():
    assert CONTROLLER_ACTUATORS == ("force", "thrusters", "fins")
    check(CP)
    check(BaselineParams(actuators="fins"))
    with pytest.raises(ParameterError, match="actuators") as exc:
        check(PlantParams(actuators="fins"))
    assert "6-DOF" in str(exc.value) and "('force', 'thrusters')" in str(exc.value)
    with pytest.raises(ParameterError, match="M_uuds"):
        check(dataclasses.replace(CP, M_uuds=6.15))                           # Prestero's sign: negative


@pytest.mark.parametrize("design", ["paper", "sampled"])
def test_adaptive_controller_outputs_the_fin_commands(design):
    sc = load_scenario("slope-real")
    cp = dataclasses.replace(sc.controller, design=design, actuators="fins", M_uuds=-40.0)
    c = DiscreteController(cp)
    meas = (5.0, 38.0, 0.2, 0.9, 0.02, 0.01, 3.0, 1.0)
    o = c.evaluate(meas)
    delta, n, X_a, M_a = allocate_fins(o.X, o.M, meas[3], cp)
    out = dict(zip(OUTPUTS, c.outputs()))
    assert (out["delta_s"], out["n_prop"]) == (delta, n) == (o.delta_s, o.n_prop)
    assert (out["T1"], out["T2"]) == (0.0, 0.0)
    assert delta != 0.0 and n != 0.0
    if design == "sampled":
        assert (o.X_a, o.M_a) == (X_a, M_a)


def test_paper_design_gates_the_pitch_adaptation_while_the_fins_fall_short():
    cp = dataclasses.replace(load_scenario("slope").controller, actuators="fins")
    c = DiscreteController(cp)
    o = c.evaluate((5.0, 38.0, 0.2, 0.9, 0.02, 0.01, 0.0, 0.0))
    assert abs(o.delta_s) == cp.delta_s_max                         # the paper's torques are far beyond the fins
    assert c.gated[1] and o.theta_hat_dot[1] == 0.0                 # m_q not adapted while the fins are short
    free = DiscreteController(dataclasses.replace(cp, actuators="force"))
    assert free.evaluate((5.0, 38.0, 0.2, 0.9, 0.02, 0.01, 0.0, 0.0)).theta_hat_dot[1] != 0.0


def test_baseline_outputs_the_fin_commands_and_holds_its_pitch_integral_while_short():
    bp = BaselineParams(actuators="fins", n_max=1525.0 / 60.0)     # the rate limit before issue 25 (now 2500 rpm)
    c = DiscreteBaseline(bp)
    c.evaluate((1.0, 36.0, 0.3, 0.2, 0.0, 0.0))                      # slow: the fins are short
    o = c.last
    delta, n, _, M_a = allocate_fins(o.X, o.M, 0.2, bp)
    assert c.outputs()[-4:] == (0.0, 0.0, delta, n)
    assert abs(M_a) < abs(o.M)
    before = list(c.integrals)
    c.advance(0.05)
    # conditional integration (14.6): the pitch integral (the fins are short) and the surge integral (the
    # propeller is at n_max: 165 N asked at 0.2 m/s) are held
    assert c.integrals[1] == before[1] and c.integrals[2] == before[2]
    assert abs(n) == bp.n_max


# --- the pitch torque, once (issue 19, item 6) and the known restoring moment (19.4) -------------

def test_pitch_torque_is_the_printed_expression_bit_for_bit():
    rnd = random.Random(19)
    for _ in range(1000):
        a = [rnd.uniform(-300.0, 300.0) for _ in range(8)]
        m_q, q0, d_q, k1, sig, ev, k5, z2 = a
        assert law.pitch_torque(m_q, q0, d_q, k1, sig, ev, k5, z2) == m_q * q0 - d_q - k1 * sig * ev - k5 * z2
        assert law.pitch_torque(m_q, q0, d_q, k1, sig, ev, k5, z2, 0.0, 0.7) == m_q * q0 - d_q - k1 * sig * ev - k5 * z2


def test_restoring_moment_sign_brings_a_bottom_heavy_vehicle_back_to_level():
    # nose-down pitch (theta > 0) of a bottom-heavy vehicle: a nose-up (negative) moment, and back
    assert law.restoring_moment(0.3, 53.5) == pytest.approx(-53.5 * math.sin(0.3), rel=1e-15)
    assert law.restoring_moment(0.3, 53.5) < 0.0
    assert law.restoring_moment(-0.3, 53.5) > 0.0
    # the hold moment on the slope's 26.6 deg climb: 23.9 N.m
    assert abs(law.restoring_moment(math.radians(-26.6), 53.5)) == pytest.approx(23.96, abs=0.01)


@pytest.mark.parametrize("design", ["paper", "sampled"])
def test_known_restoring_moment_adds_exactly_W_zG_sin_theta_and_nothing_else(design):
    """At the first evaluation (no prediction yet) the torque differs by W_zG sin(theta); every other
    output is bit for bit the same (the feed-forward does not enter q_d, the errors or the adaptation)."""
    sc = load_scenario("slope-real")
    cp0 = dataclasses.replace(sc.controller, design=design)
    cpw = dataclasses.replace(cp0, W_zG_known=53.5)
    for meas in ((5.0, 38.0, 0.2, 0.9, 0.02, 0.01, 3.0, 1.0), (20.0, 30.0, -0.45, 1.1, -0.05, 0.1, 0.0, 0.0)):
        a, b = DiscreteController(cp0).evaluate(meas), DiscreteController(cpw).evaluate(meas)
        assert b.M - a.M == pytest.approx(53.5 * math.sin(meas[2]), rel=1e-12)
        skip = {"M", "T1", "T2", "X_a", "M_a", "aux"}         # the allocation of M (pitch first) moves X_a
        for f in a._fields:
            if f not in skip:
                assert getattr(a, f) == getattr(b, f), f


def test_prediction_model_carries_the_known_restoring_moment():
    cp = dataclasses.replace(ControllerParams(), W_zG_known=53.5)
    th = ControllerParams().theta_hat0()
    y = (1.0, 30.0, 0.35, 1.0, 0.05, 0.02)
    r0 = _model_rates(y, 10.0, 5.0, th, ControllerParams(), 0.1, 0.7)
    r1 = _model_rates(y, 10.0, 5.0, th, cp, 0.1, 0.7)
    assert r0[:5] == r1[:5]
    assert r1[5] - r0[5] == pytest.approx(-53.5 * math.sin(0.35) / th[1], rel=1e-12)


def test_known_restoring_moment_off_is_the_paper_law_bit_for_bit():
    """W_zG_known = 0 (default) computes no extra term: evaluate equals the inline printed M."""
    sc = load_scenario("slope")
    cp, path = sc.controller, controller_path(sc.controller)
    meas = (3.0, 36.0, 0.4, 0.8, 0.05, -0.2)
    o = law.evaluate(meas, cp.s0, cp.theta_hat0(), cp, path)
    assert o.delta_s == 0.0 and o.n_prop == 0.0
    rebuilt = DiscreteController(cp).evaluate(meas + (0.0, 0.0))
    assert rebuilt.M == o.M


def test_known_restoring_moment_cancels_the_plants_exactly():
    """The feed-forward of W_zG_known = W z_G is the negative of the 3-DOF plant's restoring moment
    (fmu_plant.dynamics.restoring_terms, z_G of EQUATIONS 3/19.4) at every pitch angle."""
    from auvcore.model import GRAVITY
    from fmu_plant.dynamics import restoring_terms
    from fmu_plant.params import MASS
    pp = PlantParams(z_G=0.0341)
    W_zG = MASS * GRAVITY * pp.z_G
    for theta in (-1.2, -0.464, -0.1, 0.0, 0.3, 1.0471975511965976):
        plant_moment = restoring_terms(theta, pp)[2]
        assert law.restoring_moment(theta, W_zG) == pytest.approx(plant_moment, rel=1e-15, abs=1e-15)
        M0 = law.pitch_torque(132.0, 0.1, -3.0, 50.0, 0.9, 0.05, 250.0, 0.02)
        M = law.pitch_torque(132.0, 0.1, -3.0, 50.0, 0.9, 0.05, 250.0, 0.02, W_zG, theta)
        assert M + plant_moment == pytest.approx(M0, rel=1e-14, abs=1e-12)


@pytest.mark.parametrize("design", ["paper", "sampled"])
def test_known_buoyancy_cancels_the_surge_force_and_enters_the_heave_model(design):
    """B_minus_W_known: X gains (B - W) sin(theta) at the first evaluation (before any prediction); the
    heave model gains -(B - W) cos(theta) / m_w, which moves q_d (the kinematic design), not only X."""
    sc = load_scenario("slope-real")
    cp0 = dataclasses.replace(sc.controller, design=design)
    cpb = dataclasses.replace(cp0, B_minus_W_known=17.5)
    meas = (5.0, 38.0, 0.2, 0.9, 0.02, 0.01, 3.0, 1.0)
    a, b = DiscreteController(cp0).evaluate(meas), DiscreteController(cpb).evaluate(meas)
    raw = (lambda o: o.aux[0]) if design == "sampled" else (lambda o: o.q_d)    # q_d0 before the filter
    assert raw(b) != raw(a)                                # the known heave drift enters the design
    cpx = dataclasses.replace(cpb, m_w=1.0e12)             # heave term negligible: only the surge feed-forward
    c = DiscreteController(dataclasses.replace(cp0, m_w=1.0e12)).evaluate(meas)
    d = DiscreteController(cpx).evaluate(meas)
    assert d.X - c.X == pytest.approx(17.5 * math.sin(meas[2]), rel=1e-9)


def test_prediction_model_carries_the_known_buoyancy():
    cp = dataclasses.replace(ControllerParams(), B_minus_W_known=17.5)
    th = ControllerParams().theta_hat0()
    y = (1.0, 30.0, 0.35, 1.0, 0.05, 0.02)
    r0 = _model_rates(y, 10.0, 5.0, th, ControllerParams(), 0.1, 0.7)
    r1 = _model_rates(y, 10.0, 5.0, th, cp, 0.1, 0.7)
    assert r0[:3] == r1[:3] and r0[5] == r1[5]
    assert r1[3] - r0[3] == pytest.approx(-17.5 * math.sin(0.35) / th[0], rel=1e-12)     # surge, m_u_hat
    assert r1[4] - r0[4] == pytest.approx(-17.5 * math.cos(0.35) / cp.m_w, rel=1e-12)    # heave, known m_w
