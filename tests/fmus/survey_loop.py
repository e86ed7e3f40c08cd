"""The heading autopilot on the 6-DOF plant's own equations, flying a survey (plain loop; EQUATIONS 22).

As tests/core/test_heading.py's 6-DOF run: fmu_6dof.vehicle (auv160, thrusters and rudders with their servo, roll and
pitch free), depth held by the baseline controller on a straight level path, the heading autopilot
(fmu_heading.discrete) on the survey's waypoints, 20 Hz, Gauss-Seidel order plant, heading, depth.  Also
:func:`turn_radius_flown`: the radius the plant flies when the autopilot turns at its rate limit.

    python -m tests.fmus.survey_loop        # prints the measured figures of EQUATIONS 22.1, 22.4
"""
import dataclasses
import math

import numpy as np

from fmu_6dof.params import SixDofParams
from fmu_6dof.ports import OUTPUTS
from fmu_6dof.vehicle import Vehicle
from fmu_baseline.discrete import DiscreteBaseline
from fmu_baseline.params import BaselineParams
from fmu_heading.discrete import DiscreteHeading
from fmu_heading.params import HeadingParams

H = 0.05
V_C = 0.2
_AT = [OUTPUTS.index(n) for n in ("x", "y", "psi", "r", "u")]


def fly(hp, t_end, x0=0.0, y0=0.0, psi0=0.0, v_c_east=V_C, h=H):
    """Columns (dict of arrays: time, x, y, psi, r, u, the heading outputs, rate_limited) of the plain loop."""
    # 10 m down, clear of the sea surface the plant has since issue 25; the depth loop holds the straight path at
    # z = 0 of its measurement shifted by those 10 m
    plant = Vehicle(SixDofParams(V_c_east=v_c_east, z0=10.0, x0=x0, y0=y0, psi0=psi0, bottom="straight",
                                 bottom_offset=18.0))
    depth = DiscreteBaseline(BaselineParams(path="straight", actuators="thrusters"))
    hdg = DiscreteHeading(hp)
    y = plant.outputs
    hdg.evaluate(tuple(y[i] for i in _AT))

    def shifted(y):
        return (y[0], y[1] - 10.0) + tuple(y[2:6])

    o = depth.evaluate(shifted(y))
    rows = [(0.0, *(y[i] for i in _AT), *hdg.outputs(), hdg.last.rate_limited)]
    for n in range(int(round(t_end / h))):
        T1, T2 = depth.thrusts
        y = plant.step((o.X, o.M, T1, T2, 0.0, 0.0, hdg.last.delta_r), h)
        hdg.advance(h)
        depth.advance(h)
        hdg.evaluate(tuple(y[i] for i in _AT))
        o = depth.evaluate(shifted(y))
        rows.append(((n + 1) * h, *(y[i] for i in _AT), *hdg.outputs(), hdg.last.rate_limited))
    a = np.array(rows)
    names = ("time", "x", "y", "psi", "r", "u", "delta_r", "N_d", "psi_d", "y_track", "x_track", "x_along",
             "rate_limited")
    return {k: a[:, i] for i, k in enumerate(names)}


def turn_radius_flown(hp=HeadingParams(), v_c_east=0.0, t_end=120.0):
    """Radius (m) of the circle the plant flies while the autopilot turns at its rate limit: heading north on a
    south-going track through the origin, so e_psi = pi and the yaw-rate command is r_max = u / turn_radius_min.

    Returns (radius from u / |r| in the water, median over the rate-limited part after its first 10 s; the
    largest |r| (rad/s); the east extent of the turn / 2 (m), the ground track's).
    """
    c = fly(dataclasses.replace(hp, track_chi=math.pi - 1e-9), t_end, v_c_east=v_c_east)
    lim = c["rate_limited"] > 0
    t = c["time"]
    steady = lim & (t > t[np.argmax(lim)] + 10.0)
    r_water = float(np.median(np.abs(c["u"][steady] / c["r"][steady])))
    return r_water, float(np.max(np.abs(c["r"]))), float(0.5 * (c["y"].max() - c["y"].min()))




def margin_scan(ratios=(0.5, 0.65, 0.8, 1.0, 1.2, 1.5), cases=((0.0, "right", 0.2), (0.0, "left", 0.2),
                                                                  (90.0, "right", 0.2), (0.0, "right", 0.4),
                                                                  (0.0, "left", 0.4))):
    """Rows (ratio, spacing, heading_deg, turn, current, max |y_track| after line 1, max |r|, largest per-line max
    |cross-track|, coverage) of 4-line, 150 m lawnmowers with turns of radius ratio x turn_radius_min (EQUATIONS 22.1)."""
    from harness.outputs.survey_metrics import survey_metrics
    from harness.survey import lawnmower
    hp0 = HeadingParams()
    rows = []
    for ratio in ratios:
        for hd, turn, vc in cases:
            S = 2.0 * ratio * hp0.turn_radius_min
            sv = lawnmower(150.0, S, lines=4, run_in=50.0, heading_deg=hd, turn=turn)
            n0, e0, psi0 = sv.start
            c = fly(dataclasses.replace(hp0, waypoints=sv.inline(6)), (650.0 + 1.5 * math.pi * S) / (1.0 - vc) + 60.0,
                    x0=n0, y0=e0, psi0=psi0, v_c_east=vc)
            m = survey_metrics(c, sv)["survey"]
            late = c["x_along"] > c["x_along"][0] + 200.0
            rows.append((ratio, S, hd, turn, vc, float(np.max(np.abs(c["y_track"][late]))),
                         float(np.max(np.abs(c["r"]))),
                         max(d["max_abs_cross_track_m"] for d in m["lines"]), m["coverage"]))
    return rows


def remus_turn_radius_flown(v_c_east=V_C, t_end=60.0):
    """The same turn for bottom-measured-6dof's REMUS 100 (fins, 1.5 m/s, its heading autopilot: turn_radius_min
    14.4 m, r_max 0.104 rad/s) on the shipped scenario's plain loop (harness.engines.sampled, the bottom follower
    holding the altitude), the track turned to south: (radius u / |r| in the water, median over the turn from 20
    to 170 deg after 8 s (m); the largest |r| (rad/s)).
    """
    from harness.engines.sampled import run_sampled
    from harness.scenario import load_scenario
    sc = load_scenario("bottom-measured-6dof")
    sc = sc.replace(tables={"heading": {"track_chi": math.pi - 1e-9}, "plant": {"V_c_east": v_c_east}})
    c = run_sampled(sc, sc.step_s, "gauss-seidel", t_end=t_end).columns
    turned = np.abs(np.unwrap(c["psi"]) - c["psi"][0])
    turn = (c["time"] > 8.0) & (turned > math.radians(20.0)) & (turned < math.radians(170.0))
    return float(np.median(c["u"][turn] / np.abs(c["r"][turn]))), float(np.max(np.abs(c["r"])))


if __name__ == "__main__":
    for vc in (0.0, 0.2):
        r, rmax, half = turn_radius_flown(v_c_east=vc)
        print(f"turn at the rate limit (turn_radius_min 25 m, r_max 0.04 rad/s), cross current {vc} m/s: radius "
              f"u/|r| {r:.2f} m, largest |r| {rmax:.4f} rad/s, east extent / 2 {half:.2f} m")
        r, rmax = remus_turn_radius_flown(vc)
        print(f"bottom-measured-6dof's REMUS 100 (turn_radius_min 14.4 m, r_max 0.104 rad/s), cross current {vc} m/s: "
              f"radius u/|r| {r:.2f} m, largest |r| {rmax:.4f} rad/s")
    print("| S/2 / R_min | spacing (m) | heading (deg) | turn | current (m/s) | max |y_track| after line 1 (m) | "
          "max |r| (rad/s) | largest per-line max |cross-track| (m) | coverage |")
    print("|---|---|---|---|---|---|---|---|---|")
    for row in margin_scan():
        print("| " + " | ".join(f"{v:.3g}" if isinstance(v, float) else str(v) for v in row) + " |")
