"""Reliability of the pure functions (no FMU, no master): docs/RELIABILITY.md (R).

1. parameters: the scenario loader refuses every bad value of ``PARAM_CASES`` (tests/helpers.py)
   with the parameter, its value and its bound, and a zero or negative step or end time;
2. singular and edge cases of the law (docs/EQUATIONS.md 5.3, 4): surge speed through zero,
   e = chi - delta = 0, the sigma floor, path_complete at the end of the path.

Every broken profile file of ``PROFILE_CASES`` is a ProfileError naming file and line in
tests/core/test_paths.py (test_profile_errors_name_file_and_line).

The same cases through the FMUs are in tests/fmus/test_reliability_fmus.py, through the master
and the CLI in tests/harness/test_reliability_harness.py; the property-based tests of the pure
functions are in tests/fmus/test_fuzz.py.
"""
import dataclasses
import math

import pytest

from auvcore.paths import EXTENSION, make_path
from auvcore.spec import ParameterError
from fmu_controller import law
from fmu_controller.params import ControllerParams
from harness.scenario import load_scenario
from tests.helpers import PARAM_CASES, PARAM_IDS, scenario_file


# =============================================================================================
# 1. Parameters
# =============================================================================================


@pytest.mark.parametrize("role,name,value,fragment", PARAM_CASES, ids=PARAM_IDS)
def test_scenario_loader_refuses_the_same_values(tmp_path, role, name, value, fragment):
    f = scenario_file(tmp_path, **{role: {name: value}})
    with pytest.raises(ParameterError) as info:
        load_scenario(f)
    assert fragment in str(info.value) and str(f) in str(info.value)


def test_scenario_step_and_end_time_must_be_positive(tmp_path):
    for key, value in (("step_s", 0.0), ("step_s", -1.0), ("t_end", 0.0)):
        f = scenario_file(tmp_path, scenario={key: value})
        with pytest.raises(ParameterError, match=f"{key} = {value!r} violates bound > 0"):
            load_scenario(f)


# =============================================================================================
# 2. Singular and edge cases of the law (docs/EQUATIONS.md 5.3, 4)
# =============================================================================================


def _all_finite(out):
    vals = [v for v in out if isinstance(v, float)] + list(out.theta_hat_dot)
    return all(math.isfinite(v) for v in vals)


@pytest.mark.parametrize("path_name", ["slope", "sine", "straight"])
@pytest.mark.parametrize("u", [0.0, -0.0, 1e-300, -1e-300, -0.001, -0.3, -1.0, -5.0])
def test_surge_speed_through_zero_or_negative_gives_finite_commands(path_name, u):
    """The law uses u_d in the kinematics: beta = atan(w/u) and V_t never appear (E8)."""
    cp = ControllerParams(path=path_name)
    path = make_path(path_name)
    for meas in ((0.5, 39.0, 0.9, u, 0.02, -0.3), (10.0, 36.0, -0.2, u, 0.0, 0.0),
                 (50.0, 20.0, 1.5, u, -0.3, 2.0)):
        out = law.evaluate(meas, 0.0, cp.theta_hat0(), cp, path)
        assert _all_finite(out), out
        assert out.z1 == u - cp.u_d


def _on_straight_path(theta, cp, w=0.0):
    """Vehicle on the straight path z = 0 at x = 100 m with the target there: z_F = x_F = 0."""
    return law.evaluate((100.0, 0.0, theta, cp.u_d, w, 0.0), 100.0, cp.theta_hat0(), cp, make_path("straight"))


def test_theta_minus_delta_exactly_zero_gives_finite_q_d():
    """e = chi - delta = 0 exactly: the divided difference (sin chi - sin delta)/(chi - delta) is finite."""
    cp = ControllerParams(path="straight", V_c=0.0)
    out = _on_straight_path(0.0, cp)
    assert out.theta_err == 0.0 and out.delta == 0.0 and out.chi == 0.0
    assert math.isfinite(out.q_d) and math.isfinite(out.q_d_dot) and _all_finite(out)


@pytest.mark.parametrize("e", [1e-300, 1e-12, 1e-6, 2e-3])
def test_q_d_is_continuous_through_e_equals_zero(e):
    """With V_c = 0 on the straight path chi = theta, delta = 0, so e = theta; q_d is smooth in e.

    |q_d(e) - q_d(-e)| and |q_d(e) - q_d(0)| are bounded by a Lipschitz constant of 10 (1/s per
    rad), including across |e|/2 = 1e-3, where sinc switches to its Taylor series.
    """
    cp = ControllerParams(path="straight", V_c=0.0)
    q0 = _on_straight_path(0.0, cp)
    for sign in (1.0, -1.0):
        out = _on_straight_path(sign * e, cp)
        assert out.theta_err == pytest.approx(sign * e, rel=1e-12, abs=0.0)
        assert abs(out.q_d - q0.q_d) <= 10.0 * e and abs(out.q_d_dot - q0.q_d_dot) <= 10.0 * e
    switch = [_on_straight_path(2e-3 * (1.0 + d), cp) for d in (-1e-9, 1e-9)]
    assert abs(switch[0].q_d - switch[1].q_d) <= 1e-9 and abs(switch[0].q_d_dot - switch[1].q_d_dot) <= 1e-9


def test_sigma_floor_keeps_q_d_finite_and_is_the_documented_division():
    """sigma = 0 (m_uq = m_w, no current, w = 0) and sigma < 0: q_d = num / sigma_min (EQUATIONS 5.3)."""
    base = ControllerParams(path="straight", V_c=0.0, m_uq=411.6, m_w=411.6)
    a = _on_straight_path(0.05, base)
    b = _on_straight_path(0.05, dataclasses.replace(base, sigma_min=0.1))
    assert abs(a.sigma) < 1e-12 and math.isfinite(a.q_d) and a.q_d != 0.0
    assert a.q_d / b.q_d == pytest.approx(2.0, rel=1e-12)
    neg = _on_straight_path(0.05, dataclasses.replace(base, m_uq=800.0))
    assert neg.sigma < 0.0 and _all_finite(neg)
    # sigma above the floor is used as it is.
    ok = _on_straight_path(0.05, ControllerParams(path="straight", V_c=0.0))
    assert ok.sigma == pytest.approx(1.0 - 132.5984 / 411.6, rel=1e-9) and ok.sigma > 0.05


def test_path_complete_is_one_exactly_past_the_length():
    cp = ControllerParams(path="slope")
    path = make_path("slope")
    for s, flag in ((0.0, 0.0), (path.length - 1e-6, 0.0), (path.length, 1.0), (path.length + EXTENSION + 50.0, 1.0)):
        xp, zp, *_ = path.frame(s)
        out = law.evaluate((xp, zp + 1.0, 0.1, 1.0, 0.0, 0.0), s, cp.theta_hat0(), cp, path)
        assert out.path_complete == flag and _all_finite(out)

