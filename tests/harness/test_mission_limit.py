"""The mission step limit (harness/stability/mission.py): the whole scenario, bisected on the step.

The bisection logic runs on :func:`harness.engines.sampled.run_sampled` (the FMU
co-simulation's plain-Python twin, bit for bit; cheaper), its decisions are
cross-checked by direct runs through the real FMUs (``fmu_dir`` fixture), and
one search runs through the FMUs end to end.  Every run is a whole shipped
scenario with its own start, path and t_end: the criterion is not weakened by
shortening the run.

Measured (gauss-seidel, whole scenarios, run_sampled and FMUs alike):

* slope (t_end 200 s): converges at 0.0025 ... 0.0202 s, fails at 0.0209 s
  (final |u - u_d| = 0.02 m/s), and every tried step above; the linear limit
  max_stable_step_s is 2/k2 = 0.0667 s, 3.3 x larger.  With rel_tol = 0.1 the
  search ends at 0.0195 / 0.02088 s in 8 runs.
* sine (t_end 280 s): converges at 0.0095, 0.0100, fails at 0.0105 ... 0.0120,
  converges at 0.0125, fails at 0.0130 s (all on the final |u - u_d| alone):
  not a single threshold, which the check runs below the limit detect.

Speed is never asserted (the machine is shared); the wall times are recorded.
"""
import functools

import pytest

from harness.engines.cosim import run_cosim
from harness.engines.sampled import run_sampled
from harness.scenario import load_scenario
from harness.stability import FrozenArcPath, frozen_controller, linearize_point, max_stable_step, trim, true_estimates
from harness.stability.mission import CRITERION, mission_step_limit
from harness.campaigns.sweep import convergence

RUN_KEYS = {"step_s", "purpose", "converged", "status", "reason", "settle_time_s", "last_quarter_max_abs_x_F",
            "last_quarter_max_abs_z_F", "final_u_err", "t_reached_s", "wall_s"}
#: Coarse bracket for the tests: 8 runs from 0.0025 to 0.2 s instead of 9-10.
REL_TOL = 0.1


@pytest.fixture(scope="module")
def slope():
    return load_scenario("slope")


@pytest.fixture(scope="module")
def slope_limit(slope):
    """The slope search on the plain-Python twin, rel_tol 0.1, one check run at 0.8 x the limit."""
    return mission_step_limit(slope, run_sampled, rel_tol=REL_TOL, check_factors=(0.8,))


def _linear_limit(sc, master="gauss-seidel"):
    cp = frozen_controller(sc.controller, true_estimates(sc.plant))
    pt = trim(sc.plant, cp, FrozenArcPath(0.0, 0.0), adaptation="true", kind="straight")
    return max_stable_step(linearize_point(pt), master)


def _converges(sc, h, runner):
    r = runner(sc, h, master="gauss-seidel", t_end=sc.t_end)
    return r.status == "ok" and convergence(r.columns, sc.controller.u_d)["converged"], r


def test_slope_mission_limit_lies_between_the_scenario_step_and_the_linear_limit(slope, slope_limit):
    """Measured: 0.0025 < 0.0195 (limit) < 0.02088 (first failing) < 0.0667 s (linear, 2/k2)."""
    r = slope_limit
    linear = _linear_limit(slope)
    assert linear == pytest.approx(2.0 / slope.controller.k2, rel=1e-6)
    assert r["status"] == "found" and r["reason"] == ""
    assert slope.step_s < r["limit_s"] < r["first_failing_s"] < linear
    assert r["limit_s"] < 0.5 * linear             # the linear limit is no promise for the mission
    print("slope mission limit", r["limit_s"], "first failing", r["first_failing_s"], "linear", linear,
          "runs", [(x["step_s"], x["converged"], round(x["wall_s"], 2)) for x in r["runs"]], "wall", r["wall_s"])


def test_bracket_and_record(slope, slope_limit):
    r = slope_limit
    assert r["first_failing_s"] / r["limit_s"] - 1.0 <= REL_TOL
    assert r["bracket_rel_width"] == pytest.approx(r["first_failing_s"] / r["limit_s"] - 1.0)
    assert r["tolerance_met"] is True and r["rel_tol"] == REL_TOL
    assert r["h_lo_s"] == slope.step_s and r["h_hi_s"] == 0.2 and r["t_end_s"] == slope.t_end
    assert r["master"] == "gauss-seidel" and r["runner"] == "harness.engines.sampled.run_sampled"
    assert r["criterion"] == CRITERION
    runs = r["runs"]
    assert all(set(x) == RUN_KEYS for x in runs)
    assert [x["purpose"] for x in runs[:2]] == ["h_lo", "h_hi"] and runs[0]["step_s"] == slope.step_s
    search = [x for x in runs if x["purpose"] != "check"]
    assert len(search) <= r["max_runs"] and len(search) >= 6          # log2(ln(80)/ln(1.1)) = 5.5 bisections
    assert [x["step_s"] for x in runs if x["purpose"] == "check"] == r["checks"] == [pytest.approx(0.8 * r["limit_s"],
                                                                                                   rel=1e-3)]
    # the tried steps are a single threshold: every converged one <= limit_s < first_failing_s <= every failed one
    assert all(x["step_s"] <= r["limit_s"] for x in runs if x["converged"])
    assert all(x["step_s"] >= r["first_failing_s"] for x in runs if not x["converged"])
    assert r["limit_s"] in [x["step_s"] for x in runs if x["converged"]]
    assert r["first_failing_s"] in [x["step_s"] for x in runs if not x["converged"]]
    assert r["failed_below_limit"] == [] and r["monotonic_in_tried_steps"] is True
    assert r["bisection_limit_s"] == r["limit_s"] and r["bisection_first_failing_s"] == r["first_failing_s"]
    assert "single threshold" in r["promise"] and "single threshold" in r["monotonicity_note"]
    for x in runs:
        assert x["wall_s"] > 0 and x["status"] in ("ok", "failed")
        assert (x["reason"] == "") == x["converged"]                   # every failure says why
        if x["converged"]:
            assert x["settle_time_s"] is not None and x["last_quarter_max_abs_z_F"] < 0.05
            assert abs(x["final_u_err"]) < 0.01
    assert r["wall_s"] >= sum(x["wall_s"] for x in runs)


def test_fmus_confirm_the_decisions_at_the_bracket(slope, slope_limit, fmu_dir):
    """Independent of the search: direct FMU runs converge at limit_s and not at first_failing_s,
    with the plain-Python twin's settle times to the last bit."""
    runner = functools.partial(run_cosim, fmu_dir=fmu_dir)
    by_step = {x["step_s"]: x for x in slope_limit["runs"]}
    for h, expected in ((slope_limit["limit_s"], True), (slope_limit["first_failing_s"], False)):
        ok, res = _converges(slope, h, runner)
        assert ok is expected, h
        assert res.status == "ok"
        assert convergence(res.columns, slope.controller.u_d)["settle_time_s"] == by_step[h]["settle_time_s"]


def test_scenario_that_fails_at_its_own_step_has_no_limit(slope, fmu_dir):
    """Through the FMUs: the slope scenario at h = 0.04 s (linearly stable: 0.6 x 2/k2) never converges."""
    sc = slope.replace(step_s=0.04)
    r = mission_step_limit(sc, functools.partial(run_cosim, fmu_dir=fmu_dir))
    assert r["limit_s"] is None and r["first_failing_s"] == 0.04
    assert r["status"] == "fails at the scenario step"
    assert r["reason"].startswith("the scenario does not converge at h_lo = 0.04 s: ")
    assert r["reason"].endswith(r["runs"][0]["reason"]) and r["runs"][0]["reason"]     # the run's own reason
    assert r["promise"].startswith("none:")
    assert len(r["runs"]) == 1 and r["runs"][0]["converged"] is False and r["checks"] == []
    assert r["runner"] == "harness.engines.cosim.run_cosim"


def test_limit_at_the_top_of_the_search(slope):
    """Both ends converge: the limit is reported as >= h_hi, no failing step."""
    r = mission_step_limit(slope, run_sampled, h_lo=0.01, h_hi=0.015, check_factors=())
    assert r["status"] == "at least h_hi" and r["limit_s"] == 0.015 and r["first_failing_s"] is None
    assert r["tolerance_met"] is True and r["bracket_rel_width"] is None
    assert [x["step_s"] for x in r["runs"]] == [0.01, 0.015]
    assert ">= 0.015 s" in r["promise"]


def test_a_check_run_below_the_limit_exposes_a_second_threshold():
    """The sine mission is not monotone in h near its limit (converges at 0.0095 and 0.0125 s, not at
    0.0105-0.012 s: the final |u - u_d| samples an oscillation that grows with h).  A search whose ends
    both converge reports >= h_hi by bisection; the check at 0.9 x h_hi falls in the gap, fails, and
    lowers limit_s to the largest tried step below it."""
    sc = load_scenario("sine")
    r = mission_step_limit(sc, run_sampled, h_lo=0.0095, h_hi=0.0125, check_factors=(0.9,))
    assert r["bisection_limit_s"] == 0.0125 and r["bisection_first_failing_s"] is None
    assert r["checks"] == [0.01125]
    assert r["failed_below_limit"] == [0.01125] and r["monotonic_in_tried_steps"] is False
    assert r["status"] == "found, not a single threshold"
    assert r["limit_s"] == 0.0095 and r["first_failing_s"] == 0.01125
    assert "FAILED" in r["promise"] and "failed at 0.01125 s" in r["monotonicity_note"]
    assert "final |u - u_d|" in r["runs"][-1]["reason"]


@pytest.mark.parametrize("kw", [{"h_lo": 0.2}, {"h_hi": 0.001}, {"rel_tol": 0.0}, {"max_runs": 1},
                                {"check_factors": (1.0,)}, {"master": "newton"}])
def test_arguments_are_checked_before_any_run(slope, kw):
    def runner(*a, **k):
        raise AssertionError("ran")
    with pytest.raises(ValueError):
        mission_step_limit(slope, runner, **kw)

