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
    plant = Vehicle(SixDofParams(V_c_east=v_c_east, z0=0.0, x0=x0, y0=y0, psi0=psi0, bottom="straight"))
    depth = DiscreteBaseline(BaselineParams(path="straight", actuators="thrusters"))
    hdg = DiscreteHeading(hp)
    y = plant.outputs
    hdg.evaluate(tuple(y[i] for i in _AT))
    o = depth.evaluate(y[:6])
    rows = [(0.0, *(y[i] for i in _AT), *hdg.outputs(), hdg.last.rate_limited)]
    for n in range(int(round(t_end / h))):
        T1, T2 = depth.thrusts
        y = plant.step((o.X, o.M, T1, T2, 0.0, 0.0, hdg.last.delta_r), h)
        hdg.advance(h)
        depth.advance(h)
        hdg.evaluate(tuple(y[i] for i in _AT))
        o = depth.evaluate(y[:6])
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


if __name__ == "__main__":
    for vc in (0.0, 0.2):
        print(f"turn at the rate limit, cross current {vc} m/s: radius u/|r| {turn_radius_flown(v_c_east=vc)}")
