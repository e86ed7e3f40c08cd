"""slope-real and sine-real through the real FMUs (docs/EQUATIONS.md 14): the issue's convergence numbers.

Two stern thrusters (|M| <= 22.5 N.m), design = "sampled", Gauss-Seidel.  At the
scenarios' own 20 Hz step and at 10 Hz: the vehicle enters the 0.1 m tube and
stays, the last quarter is within 0.05 m, the speed within 0.01 m/s of u_d; the
applied thrusts, force and moment never leave the actuators' limits; the
commanded moment stays within three times what the thrusters can give
(bounded demands, not windup); and the settle time does not depend on the step:
within 10 % of the same design at h = 0.01 s (the plain-Python loop, which the
FMUs equal bit for bit: the last test).
"""
import numpy as np
import pytest

from harness.engines.cosim import run_cosim
from harness.engines.sampled import RESULT_COLUMNS, run_sampled
from harness.scenario import load_scenario
from harness.campaigns.sweep import convergence

NAMES = ("slope-real", "sine-real")


@pytest.fixture(scope="module")
def reference_settle():
    """Settle time of each scenario's design at h = 0.01 s (plain loop)."""
    out = {}
    for name in NAMES:
        sc = load_scenario(name)
        out[name] = convergence(run_sampled(sc, 0.01).columns, sc.controller.u_d)["settle_time_s"]
    return out


@pytest.mark.parametrize("h", [0.05, 0.1])
@pytest.mark.parametrize("name", NAMES)
def test_real_scenario_converges_within_the_actuators(fmu_dir, reference_settle, name, h):
    sc = load_scenario(name)
    r = run_cosim(sc, h, "gauss-seidel", fmu_dir=fmu_dir)
    assert r.status == "ok", r.reason
    c = r.columns
    conv = convergence(c, sc.controller.u_d)
    assert conv["converged"], conv
    pp = sc.plant
    m_lim = pp.thruster_d * (pp.T_fwd_max + pp.T_rev_max)
    for k in ("T1_applied", "T2_applied", "T1", "T2"):
        assert np.all(c[k] <= pp.T_fwd_max) and np.all(c[k] >= -pp.T_rev_max), k
    assert np.max(np.abs(c["M_applied"])) <= m_lim * (1 + 1e-12)
    assert np.max(np.abs(c["X_applied"])) <= 2 * pp.T_fwd_max
    assert np.max(np.abs(c["M"])) <= 3.0 * m_lim                # measured 2.2x on the slope, 0.7x on the sine
    ref = reference_settle[name]
    assert conv["settle_time_s"] == pytest.approx(ref, rel=0.10), (conv["settle_time_s"], ref)


@pytest.mark.parametrize("master", ["gauss-seidel", "jacobi"])
def test_sampled_design_fmus_equal_the_plain_loop_bit_for_bit(fmu_dir, master):
    sc = load_scenario("slope-real")
    r = run_cosim(sc, 0.05, master, fmu_dir=fmu_dir, t_end=30.0)
    ref = run_sampled(sc, 0.05, master, t_end=30.0)
    assert r.status == ref.status == "ok" and r.steps == ref.steps == 600
    for k in RESULT_COLUMNS:
        np.testing.assert_array_equal(r.columns[k], ref.columns[k], err_msg=k)
