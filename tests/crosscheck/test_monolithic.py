"""Closed-loop runs of the monolithic reference engine (harness.monolithic) on the shipped scenarios.

Each scenario is integrated once (DOP853, rtol 1e-8, atol 1e-9, samples every
0.05 s; 4-8 s of compute each) and shared by every test of this module.

* 'slope' and 'sine' (k5 = 300, ERRATA E17) must converge: tube entry and stay,
  final errors, surge speed, torque, Lyapunov function, bounded estimates.
* 'slope-paper' and 'sine-paper' (the printed k5 = 1) only need V3 non-increasing
  and bounded estimates; their convergence figures are printed (``pytest -rP``)
  and attached as user properties (``--junitxml`` with ``junit_family=legacy``),
  not asserted.
"""
import math

import numpy as np
import pytest

from fmu_controller.params import THETA_NAMES
from harness.monolithic import simulate_monolithic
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
            assert res.status == "ok", res.message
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


@pytest.mark.parametrize("name", PAPER)
def test_paper_gains_report(runs, name, request):
    """Convergence figures with the printed gains (k5 = 1): recorded, only sanity-checked."""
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
    assert all(math.isfinite(v) for k, v in figures.items() if k != "first_tube_entry_s")
    # the loop is still stable (V3 falls): the errors end bounded by their initial size
    assert figures["last_quarter_max_abs_z_F"] < abs(c["z_F"][0])
