"""bottom-measured-6dof's [controller] gains for REMUS 100 on fins (issue 27, docs/EQUATIONS.md 26.7).

One draw of the realistic campaign (``auvbf sweep bottom-measured-6dof --runs 100 --seed 1 --draws realistic``,
run 14: the start 2.2 m above the scenario's, 11.9 m above the bottom, B - W = 2.96 N), its first 30 s on the plain
loop (harness.engines.sampled.run_sampled, bit for bit the FMUs').  With the table of commit 4b42186 (k0 = 2,
k5 = 60) the descent pitches the vehicle 0.51 rad nose-down and, at q_max = 0.1 rad/s, takes it 2.3 m below the
8 m altitude (least true altitude 5.72 m at 20.3 s); with the committed table (k0 = 1, k5 = 100) the approach is
gentler and the least altitude is 7.2 m (7.0 m with the propeller started at its trim rate, as shipped since).
The propeller at rest at the start (n0 = 0, the scenario before) lets the speed fall from 1.5 to 1.03 m/s in the
first 10 s, where the fins' authority (u^2) is half; started at the trim rate (n0 = 24.97 rev/s) it stays at 1.48.
The tests fail if either change is reverted.
"""
import numpy as np

from harness.campaigns.draws import campaign_ranges, draw_run, drawn_scenario, scenario_drawn
from harness.engines.sampled import run_sampled
from harness.scenario import load_scenario

#: The keys of the table at commit 4b42186 that EQUATIONS 26.7 changed (docs/fins_truth.py's BEFORE).
BEFORE = {"k0": 2.0, "k5": 60.0}
#: The propeller at rest at the start, as the scenario was at commit 4b42186 (EQUATIONS 26.7).
AT_REST = {"n0": 0.0}


def _first_30s(controller=None, plant=None):
    sc0 = load_scenario("bottom-measured-6dof")
    d = draw_run(1, 14, scenario_drawn(sc0, "realistic"), campaign_ranges(sc0, "realistic"))
    sc = drawn_scenario(sc0, d)
    if controller:
        sc = sc.replace(controller=controller)
    if plant:
        sc = sc.replace(plant=plant)
    r = run_sampled(sc, sc.step_s, "gauss-seidel", t_end=30.0)
    assert r.status == "ok", r.reason
    t, u = np.asarray(r.columns["time"]), np.asarray(r.columns["u"])
    return sc, np.asarray(r.columns["altitude_true"]), float(u[t <= 10.0].min())


def test_the_committed_table_approaches_without_the_overshoot():
    sc, a, u_min = _first_30s()
    assert (sc.controller.k0, sc.controller.k5) == (1.0, 100.0) and sc.plant.n0 == 24.97
    # measured (docs/fins_truth.json, after, run 14): least true altitude 7.01 m; after_rest 7.20 m
    assert a.min() >= 6.8
    # the propeller at its trim rate holds the cruise through the first 10 s: measured 1.484 m/s
    assert u_min >= 1.45


def test_the_table_before_overshoots():
    sc, a, u_min = _first_30s(BEFORE, AT_REST)
    # measured (docs/fins_truth.json, before, run 14): least true altitude 5.72 m at 20.3 s
    assert a.min() <= 6.0
    # the propeller spun up from rest brakes below its zero-thrust rate: measured 1.024 m/s
    assert u_min <= 1.1
