"""The extended law of docs/EQUATIONS.md 26 (issue 27): the adapted restoring moment, net buoyancy and trim moment,
their projection, the actuator budget and the commanded/available moment output M_ratio."""
import math

import numpy as np
import pytest

from auvcore.spec import ParameterError, check
from fmu_controller import law
from fmu_controller.discrete import DiscreteController
from fmu_controller.params import ControllerParams
from fmu_controller.ports import HIDDEN_OUTPUTS, OUTPUTS
from harness.scenario import load_scenario

EXT_OFF = {"adapt_restoring": False, "adapt_buoyancy": False, "adapt_trim": False, "actuator_budget": False}
MEAS = (1.0, 41.0, 0.4, 0.8, 0.05, -0.02)


@pytest.fixture(scope="module")
def slope6():
    return load_scenario("slope-6dof")


def _steps(cp, n=40, h=0.05):
    """n steps of the controller alone at a fixed measurement: every output of every step."""
    c = DiscreteController(cp)
    rows = []
    for _ in range(n):
        c.evaluate(MEAS)
        rows.append(c.outputs())
        c.advance(h)
    return rows


def test_with_the_terms_off_the_extended_parameters_change_nothing(slope6):
    # off: the sampled design computes none of the new terms, whatever their gains and bounds say
    off = slope6.params("controller").__class__(**{**slope6.params("controller").__dict__, **EXT_OFF,
                                                   "W_zG_known": 53.4663})
    other = off.__class__(**{**off.__dict__, "H_W_zG": 7.0, "W_zG_max": 99.0, "H_B_minus_W": 3.0,
                             "B_minus_W_max": 5.0, "buoyancy_arm": 0.2, "H_M_trim": 9.0, "M_trim_max": 1.0,
                             "budget_fraction": 0.1, "pitch_budget": 0.2})
    a, b = _steps(off), _steps(other)
    assert a == b                                               # bit for bit
    k = OUTPUTS.index("W_zG_hat")
    assert all(r[k:k + 3] == (0.0, 0.0, 0.0) for r in a)        # the estimates hold their initial values


def test_the_extended_law_refuses_the_paper_design_and_a_told_value_beside_its_estimate():
    with pytest.raises(ParameterError, match="adapt_restoring.*design = 'sampled'"):
        check(ControllerParams(adapt_restoring=True))
    with pytest.raises(ParameterError, match="W_zG_known.*0 with adapt_restoring"):
        check(ControllerParams(design="sampled", adapt_restoring=True, W_zG_known=53.0))
    with pytest.raises(ParameterError, match="B_minus_W_known.*0 with adapt_buoyancy"):
        check(ControllerParams(design="sampled", adapt_buoyancy=True, B_minus_W_known=3.0))
    with pytest.raises(ParameterError, match="W_zG_hat0"):
        check(ControllerParams(design="sampled", W_zG_hat0=-1.0))
    with pytest.raises(ParameterError, match="B_minus_W_hat0"):
        check(ControllerParams(design="sampled", B_minus_W_max=5.0, B_minus_W_hat0=6.0))
    check(ControllerParams(design="sampled", adapt_restoring=True, adapt_buoyancy=True, adapt_trim=True,
                           actuator_budget=True))                    # the extended law itself is accepted


def test_the_projection_holds_each_estimate_inside_its_bounds(slope6):
    cp = slope6.params("controller")
    assert (cp.W_zG_min, cp.W_zG_max, cp.B_minus_W_max, cp.M_trim_max) == (0.0, 260.0, 47.0, 36.0)
    # at a bound, a rate pointing out of it is zero; one pointing in is kept (EQUATIONS 26.3)
    z1, z2, e, chi_w, th = 0.1, 0.2, 0.3, 1.0, 0.5
    inside = law.hidden_rates(cp, (50.0, 0.0, 0.0), th, z1, z2, e, chi_w)
    assert inside[0] < 0.0 and inside[1] < 0.0 and inside[2] > 0.0       # the signs of 26.3 for these errors
    assert inside[0] == pytest.approx(-cp.H_W_zG * z2 * math.sin(th), rel=1e-15)
    assert inside[1] == pytest.approx(-cp.H_B_minus_W * (z1 * math.sin(th) + cp.k1 * e * chi_w * math.cos(th)
                                                         / cp.m_w), rel=1e-15)
    assert inside[2] == pytest.approx(cp.H_M_trim * z2 * math.cos(th), rel=1e-15)
    assert law.hidden_rates(cp, (0.0, -47.0, 36.0), th, z1, z2, e, chi_w) == (0.0, 0.0, 0.0)   # each points out
    assert law.hidden_rates(cp, (260.0, 47.0, -36.0), th, z1, z2, e, chi_w) == inside           # each points in
    assert law.hidden_rates(cp, (260.0, 47.0, -36.0), th, -z1, -z2, -e, chi_w) == (0.0, 0.0, 0.0)
    # the integration clips: a huge step lands on the bound, never beyond it
    c = DiscreteController(cp)
    out = c.evaluate(MEAS)
    c.design.advance_hidden(out._replace(hidden_dot=(1e9, -1e9, 1e9)), 1.0)
    assert c.design.hidden == [260.0, -47.0, 36.0]
    c.design.advance_hidden(out._replace(hidden_dot=(-1e9, 1e9, -1e9)), 1.0)
    assert c.design.hidden == [0.0, 47.0, -36.0]


def test_on_the_truth_plant_the_weights_moment_estimate_moves_from_0_toward_the_truth(slope6):
    from harness.engines.sampled import run_sampled
    r = run_sampled(slope6, slope6.step_s, "gauss-seidel", t_end=30.0)
    assert r.status == "ok"
    W = np.asarray(r.columns["W_zG_hat"])
    true = 160.0 * 9.81 * 0.0196 * (160.0 / 30.48) ** (1.0 / 3.0)      # auv160's W z_G, 53.47 N.m
    t = np.asarray(r.columns["time"])
    late = W[t >= 10.0]                                              # as shipped (round 4): 31-37 N.m from 5 to 30 s
    assert W[0] == 0.0 and np.all(late > 0.5 * true) and np.all(late < 1.2 * true)
    for k, lim in (("B_minus_W_hat", 47.0), ("M_trim_hat", 36.0)):
        assert np.max(np.abs(r.columns[k])) <= lim                    # bounded by the projection


def test_M_ratio_is_the_commanded_over_the_available_moment(slope6):
    assert OUTPUTS[-len(HIDDEN_OUTPUTS):] == HIDDEN_OUTPUTS and HIDDEN_OUTPUTS[-1] == "M_ratio"
    cp = slope6.params("controller")                                  # thrusters: d (T_fwd + T_rev) = 22.5 N.m
    c = DiscreteController(cp)
    o = c.evaluate(MEAS)
    assert law.available_moment(cp, 0.8) == 22.5
    assert c.outputs()[OUTPUTS.index("M_ratio")] == pytest.approx(abs(o.M) / 22.5, rel=1e-15)
    fins = load_scenario("bottom-measured-6dof").params("controller")   # fins: 6.15 u^2 x 15 deg
    assert law.available_moment(fins, 1.5) == pytest.approx(6.15 * 1.5 ** 2 * math.radians(15.0), rel=1e-12)
    assert law.available_moment(fins, 0.75) == pytest.approx(law.available_moment(fins, 1.5) / 4.0, rel=1e-12)
    paper = ControllerParams()                                        # force: the told M_max
    c = DiscreteController(paper)
    o = c.evaluate((0.0, 0.0, 0.0, 1.0, 0.0, 0.0))
    assert c.outputs()[OUTPUTS.index("M_ratio")] == abs(o.M) / paper.M_max


def test_the_budget_keeps_the_pitch_command_inside_the_pitch_the_weight_leaves_feasible(slope6):
    cp = slope6.params("controller")
    cp = cp.__class__(**{**cp.__dict__, "actuator_budget": True, "W_zG_hat0": 53.47})
    c = DiscreteController(cp)
    out = c.evaluate((1.0, 41.0, 0.6, 1.0, 0.0, 0.0))               # pitched 34 deg nose-down
    th_lim = math.asin(cp.pitch_budget * 22.5 / 53.47)             # 23.6 deg
    q_f = out.aux[-1]
    assert q_f <= cp.pitch_gain * (th_lim - 0.6) + 1e-12 < 0.0     # it may only pitch back up
    assert out.aux[-2] == min(cp.q_dot_max, cp.budget_fraction * 22.5 / c.theta_hat[1])


def _with(cp, **kw):
    return cp.__class__(**{**cp.__dict__, **kw})


def test_the_round3_keys_bound_the_errors_only_where_they_say(slope6):
    # EQUATIONS 26.8: angle_error_max bounds e_bar in the cross terms; hidden_z1_sat bounds z1_bar in the buoyancy's law
    cp = _with(slope6.params("controller"), angle_error_max=0.0, hidden_z1_sat=0.0)
    start = (0.0, 40.0, math.pi / 3, 0.3, 0.0, 0.0)                    # the paper's start: e = 1.44 rad, z1 = -0.7 m/s
    free = DiscreteController(cp).evaluate(start)
    for lim in (0.6, 0.3):
        o = DiscreteController(_with(cp, angle_error_max=lim)).evaluate(start)
        assert free.theta_err > lim
        # M = ... - k1 sigma e_bar: bounded, the difference is k1 sigma (e - lim) and nothing else
        assert o.M - free.M == pytest.approx(cp.k1 * free.sigma * (free.theta_err - lim), rel=1e-9)
        assert abs(o.M) < abs(free.M) and o.theta_err == free.theta_err
    on = (1.0, 35.05, -0.03, 1.0, 0.0, 0.0)                             # 5 cm below the path, nearly on its course
    near = DiscreteController(_with(cp, angle_error_max=0.6)).evaluate(on)
    assert abs(near.theta_err) < 0.6 and near == DiscreteController(cp).evaluate(on)   # bit for bit
    th = free.theta_rel - free.theta_F                                 # the pitch the design used
    sat = DiscreteController(_with(cp, hidden_z1_sat=0.01)).evaluate(start)
    assert sat.z1 == pytest.approx(-0.7, abs=1e-12)
    assert sat.hidden_dot[0] == free.hidden_dot[0] and sat.hidden_dot[2] == free.hidden_dot[2]
    assert sat.hidden_dot[1] - free.hidden_dot[1] == pytest.approx(
        -cp.H_B_minus_W * (-0.01 - free.z1) * math.sin(th), rel=1e-9)
    assert sat.X == free.X and sat.M == free.M                         # the commands are not touched


def test_as_shipped_the_start_asks_less_than_the_available_moment_at_t0(slope6):
    from fmu_controller.ports import OUTPUTS as OUT
    for name in ("slope-6dof", "sine-6dof"):
        sc = slope6 if name == "slope-6dof" else load_scenario(name)
        cp = sc.params("controller")
        assert (cp.angle_error_max, cp.hidden_z1_sat, cp.k0) == (0.6, 0.005, 6.0)   # round 4 (EQUATIONS 26.8)
        p = sc.plant
        c = DiscreteController(cp)
        c.evaluate((p.x0, p.z0, p.theta0, p.u0, 0.0, 0.0))
        ratio = c.outputs()[OUT.index("M_ratio")]
        free = DiscreteController(_with(cp, angle_error_max=0.0))
        free.evaluate((p.x0, p.z0, p.theta0, p.u0, 0.0, 0.0))
        assert ratio < 1.0                                               # 0.82 and 0.65 (2.20, 0.65 unbounded; round 4)
        assert ratio <= free.outputs()[OUT.index("M_ratio")]
    for k in ("hidden_band", "hidden_e_sat", "hidden_e_course", "hidden_z2_sat", "hidden_z1_sat", "angle_error_max"):
        assert getattr(ControllerParams(), k) in (0.0, False)          # every round-3 key is off by default
