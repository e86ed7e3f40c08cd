"""The two stern thrusters (docs/EQUATIONS.md 14.1): allocation, plant lag, sign convention."""
import math

import numpy as np
import pytest

from auvcore.allocation import allocate, split
from fmu_plant import dynamics
from fmu_plant.environment import integrate_thrusters
from fmu_plant.params import PlantParams
from fmu_plant.ports import OUTPUTS
from fmu_plant.vehicle import Vehicle
from auvcore.spec import ParameterError, check

D, FWD, REV = 0.25, 50.0, 40.0


def test_split_is_the_exact_inverse_of_the_geometry():
    for X, M in ((10.0, 3.0), (-7.0, 22.0), (1e5, -4e6)):
        T1, T2 = split(X, M, D)
        assert T1 + T2 == pytest.approx(X, rel=1e-15, abs=1e-12)
        assert D * (T1 - T2) == pytest.approx(M, rel=1e-15, abs=1e-12)


def test_allocation_meets_an_attainable_demand_exactly():
    rng = np.random.default_rng(1)
    for _ in range(500):
        T1, T2 = rng.uniform(-REV, FWD, 2)
        X, M = T1 + T2, D * (T1 - T2)
        a1, a2, Xa, Ma = allocate(X, M, D, FWD, REV)
        assert (Xa, Ma) == (X, M)
        assert a1 == pytest.approx(T1, abs=1e-12) and a2 == pytest.approx(T2, abs=1e-12)


def test_allocation_gives_pitch_first_and_stays_in_the_limits():
    rng = np.random.default_rng(2)
    m_lim = D * (FWD + REV)                                   # 22.5 N.m
    for _ in range(2000):
        X, M = rng.uniform(-300, 300), rng.uniform(-80, 80)
        T1, T2, Xa, Ma = allocate(X, M, D, FWD, REV)
        assert -REV <= T1 <= FWD and -REV <= T2 <= FWD
        assert T1 + T2 == pytest.approx(Xa, abs=1e-12) and D * (T1 - T2) == pytest.approx(Ma, abs=1e-12)
        assert Ma == (M if abs(M) <= m_lim else math.copysign(m_lim, M))   # the moment is met whenever it can be
        if abs(M) <= m_lim and abs(Xa - X) > 0.0:                # X clipped only to the edge left for that moment
            r = M / D
            assert Xa in (pytest.approx(2 * max(-REV, -REV - r) + r), pytest.approx(2 * min(FWD, FWD - r) + r))
    # at the full moment only X = FWD - REV = 10 N is left; with no moment, X spans [-80, 100] N
    assert allocate(0.0, 100.0, D, FWD, REV)[2:] == (10.0, m_lim)
    assert allocate(500.0, 0.0, D, FWD, REV)[2:] == (100.0, 0.0)
    assert allocate(-500.0, 0.0, D, FWD, REV)[2:] == (-80.0, 0.0)


def test_upper_thruster_forward_pitches_the_nose_down():
    """M = d (T1 - T2) is positive nose-down: T1 alone turns q positive (docs/EQUATIONS.md 1, 14.1)."""
    pp = PlantParams(actuators="thrusters", theta0=0.0, u0=1.0, V_c=0.0)
    v = Vehicle(pp)
    for _ in range(20):
        y = v.step(0.0, 0.0, 0.05, 30.0, 0.0)
    assert y[5] > 0.0 and y[2] > 0.0                          # q and theta nose-down
    assert y[7] > 0.0 and y[6] > 0.0                          # M_applied, X_applied


def test_thruster_lag_is_the_exact_first_order_response_and_clamps_the_command():
    """Thrust after t of a step command: T_g (1 - exp(-t/tau)), T_g the clamped command, for any substep."""
    state = (0.0, 40.0, 0.0, 1.0, 0.0, 0.0)
    for substep in (0.005, 0.025):
        p = PlantParams(actuators="thrusters", thruster_tau=0.1, max_substep=substep)
        _, _, (T1, T2) = integrate_thrusters(state, (80.0, -100.0), (0.0, 0.0), p, 0.2)
        assert T1 == pytest.approx(FWD * (1 - math.exp(-2.0)), rel=1e-12)      # 80 N clamped to 50 N
        assert T2 == pytest.approx(-REV * (1 - math.exp(-2.0)), rel=1e-12)     # -100 N clamped to -40 N
    # the mean thrust over a substep drives it: the same state as the exactly integrated impulse
    one = PlantParams(actuators="thrusters", thruster_tau=0.1, max_substep=0.025)       # one substep
    _, (Xa, Ma), _ = integrate_thrusters(state, (50.0, 50.0), (0.0, 0.0), one, 0.025)
    a = 0.025 / 0.1
    assert Xa == pytest.approx(100.0 * (1 - (1 - math.exp(-a)) / a), rel=1e-12) and Ma == pytest.approx(0.0, abs=1e-12)


def test_force_actuators_ignore_the_thrust_inputs_and_thrusters_ignore_x_m():
    pp = PlantParams()
    a, b = Vehicle(pp), Vehicle(pp)
    ya, yb = a.step(20.0, -5.0, 0.05), b.step(20.0, -5.0, 0.05, 999.0, -999.0)
    assert repr(ya) == repr(yb)                               # (repr: a sensor without a return reads NaN)
    assert (ya[OUTPUTS.index("T1_applied")], ya[OUTPUTS.index("T2_applied")]) == (0.0, 0.0)
    pt = PlantParams(actuators="thrusters")
    a, b = Vehicle(pt), Vehicle(pt)
    assert repr(a.step(0.0, 0.0, 0.05, 10.0, 5.0)) == repr(b.step(1e5, -1e5, 0.05, 10.0, 5.0))
    # force actuators without limits are exactly the plain RK4 integration with X, M held
    c = Vehicle(pp)
    assert c.step(20.0, -5.0, 0.05, 3.0, 4.0)[:6] == dynamics.integrate(a_state(pp), 20.0, -5.0, pp, 0.05)


def a_state(pp):
    return (pp.x0, pp.z0, pp.theta0, pp.u0, pp.w0, pp.q0)


def test_unknown_actuator_kind_is_refused_naming_it():
    with pytest.raises(ParameterError, match="actuators") as exc:
        check(PlantParams(actuators="fins"))
    assert "'fins'" in str(exc.value) and "thrusters" in str(exc.value)
