"""Closed-loop runs of the monolithic reference engine (harness.engines.monolithic) on the shipped scenarios.

Each scenario is integrated once (DOP853, rtol 1e-8, atol 1e-9, samples every
0.05 s; 4-8 s of compute each) and shared by every test of this module.

* 'slope' and 'sine' (k5 = 300, ERRATA E17) must converge: tube entry and stay,
  final errors, surge speed, torque, Lyapunov function, bounded estimates.
* 'slope-paper' and 'sine-paper' (the printed k5 = 1) need V3 non-increasing
  and bounded estimates, and reach the figures of docs/paper_results.md (slow
  convergence, E17: 'slope-paper' settles only at ~120 s); the figures are also
  printed (``pytest -rP``) and attached as user properties (``--junitxml`` with
  ``junit_family=legacy``).
"""
import math

import numpy as np
import pytest

from fmu_controller.params import THETA_NAMES
from harness.outputs.metrics import summarize
from harness.engines.monolithic import simulate_monolithic
from harness.scenario import load_scenario

CONVERGING = ["slope", "sine"]
PAPER = ["slope-paper", "sine-paper"]
TUBE = 0.1          # m, the tube of the issue: |x_F| < 0.1 and |z_F| < 0.1
# V3 may rise between samples only by integration error: the local error of DOP853 at rtol 1e-8
# on V3 ~ 1e3 is ~1e-5 absolute in the worst case, but measured rises are none at all (every
# sample-to-sample change is < -3e-9); 1e-6 is the tolerance the issue asks for.
V3_TOL = 1e-6


@pytest.fixture(scope="module")
def runs():
    """Lazy cache: each scenario is simulated at most once per module, whatever the test order."""
    cache = {}

    def get(name):
        if name not in cache:
            sc = load_scenario(name)
            res = simulate_monolithic(sc.plant, sc.controller, sc.t_end)
            assert res.status == "ok", res.reason
            cache[name] = (sc, res.columns)
        return cache[name]
    return get


def in_tube(c):
    return (np.abs(c["x_F"]) < TUBE) & (np.abs(c["z_F"]) < TUBE)


@pytest.mark.parametrize("name", CONVERGING)
def test_enters_tube_and_stays(runs, name):
    _, c = runs(name)
    inside = in_tube(c)
    assert inside.any(), "never entered the 0.1 m tube"
    first = int(np.argmax(inside))
    # E17 reports entry at ~19 s (slope) and ~25 s (sine); it must not happen at t = 0 by accident
    assert 5.0 < c["time"][first] < 60.0
    outside = np.flatnonzero(~inside[first:])
    assert outside.size == 0, f"left the tube at t = {c['time'][first + outside[0]]:.2f} s"


@pytest.mark.parametrize("name", CONVERGING)
def test_final_errors(runs, name):
    sc, c = runs(name)
    n = len(c["time"])
    last_quarter = slice(3 * n // 4, n)
    assert np.max(np.abs(c["x_F"][last_quarter])) < 0.05
    assert np.max(np.abs(c["z_F"][last_quarter])) < 0.05
    assert abs(c["u"][-1] - sc.controller.u_d) < 0.01


@pytest.mark.parametrize("name", CONVERGING)
def test_torque_settles(runs, name):
    _, c = runs(name)
    t, M = c["time"], c["M"]
    last20 = t >= t[-1] - 20.0
    assert np.mean(np.abs(M[last20])) < 0.05 * np.max(np.abs(M))


@pytest.mark.parametrize("name", CONVERGING + PAPER)
def test_V3_non_increasing(runs, name):
    _, c = runs(name)
    V3 = c["V3"]
    assert np.all(np.isfinite(V3))
    rises = np.diff(V3)
    worst = int(np.argmax(rises))
    assert rises[worst] <= V3_TOL, f"V3 rose by {rises[worst]:.3g} at t = {c['time'][worst + 1]:.2f} s"
    assert V3[-1] < V3[0]       # and it does decrease overall


@pytest.mark.parametrize("name", CONVERGING + PAPER)
def test_estimates_bounded(runs, name):
    _, c = runs(name)
    for n in THETA_NAMES:
        v = c[n + "_hat"]
        assert np.all(np.isfinite(v)), n
        assert np.max(np.abs(v)) < 1e4, n


@pytest.mark.parametrize("name", CONVERGING + PAPER)
def test_mass_estimates_stay_above_floor(runs, name):
    sc, c = runs(name)
    m_min = sc.controller.m_min
    # The projection of E13 is a switch in the right-hand side (rate set to 0 at the floor); the
    # integrator steps across it, so the estimate can end a step slightly below m_min before the
    # rate is cut (measured: m_q_hat = 0.99999942 in 'slope').  1e-5 kg.m2 bounds that overshoot;
    # without the projection m_q_hat goes negative (ERRATA E13: about -2300).
    for n in ("m_u_hat", "m_q_hat"):
        assert np.min(c[n]) >= m_min - 1e-5, f"{n} min {np.min(c[n])!r} < m_min = {m_min}"


#: docs/paper_results.md, monolithic rows: settle time (s), last-quarter max |z_F| (m), final |u - u_d|
#: (m/s), peak |M| (N.m), mean |M| over the last 20 s (N.m), each to the table's last printed digit.
PAPER_FIGURES = {"slope-paper": (119.85, 0.0514, 0.0030, 885.0, 0.008),
                 "sine-paper": (30.10, 0.0425, 0.0017, 252.0, 0.661)}


@pytest.mark.parametrize("name", PAPER)
def test_paper_gains_reach_the_figures_of_paper_results(runs, name, request):
    """Convergence figures with the printed gains (k5 = 1): those of docs/paper_results.md, within
    one unit of the table's last printed digit (the settle time is on the 0.05 s sample grid)."""
    sc, c = runs(name)
    t = c["time"]
    inside = in_tube(c)
    first = float(t[int(np.argmax(inside))]) if inside.any() else math.nan
    stays = bool(inside.any() and inside[int(np.argmax(inside)):].all())
    n = len(t)
    figures = {
        "first_tube_entry_s": first,
        "stays_in_tube": stays,
        "last_quarter_max_abs_x_F": float(np.max(np.abs(c["x_F"][3 * n // 4:]))),
        "last_quarter_max_abs_z_F": float(np.max(np.abs(c["z_F"][3 * n // 4:]))),
        "final_abs_z_F": float(abs(c["z_F"][-1])),
        "final_abs_u_minus_u_d": float(abs(c["u"][-1] - sc.controller.u_d)),
        "max_abs_M": float(np.max(np.abs(c["M"]))),
        "mean_abs_M_last_20s": float(np.mean(np.abs(c["M"][t >= t[-1] - 20.0]))),
    }
    for k, v in figures.items():
        request.node.user_properties.append((f"{name}:{k}", v))
    print(f"{name}: " + ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
                                  for k, v in figures.items()))
    assert sc.controller.k5 == 1.0          # these really are the printed gains
    settle, lq_z, u_err, peak_M, mean_M = PAPER_FIGURES[name]
    s = summarize(c, sc.controller.u_d)
    assert s["settle_time_s"] == pytest.approx(settle, abs=1e-6)
    assert figures["last_quarter_max_abs_z_F"] == pytest.approx(lq_z, abs=1e-4)
    assert figures["final_abs_u_minus_u_d"] == pytest.approx(u_err, abs=1e-4)
    assert figures["max_abs_M"] == pytest.approx(peak_M, abs=1.0)
    assert figures["mean_abs_M_last_20s"] == pytest.approx(mean_M, abs=1e-3)
    # both end inside the 0.1 m tube; the slope run enters it at ~15.6 s and leaves it again (it
    # settles for good only at ~120 s), the sine run enters it at its settle time and stays
    assert figures["last_quarter_max_abs_x_F"] < TUBE and figures["last_quarter_max_abs_z_F"] < TUBE
    assert figures["stays_in_tube"] is (name == "sine-paper")
    assert figures["first_tube_entry_s"] == pytest.approx(15.55 if name == "slope-paper" else settle, abs=1e-6)
