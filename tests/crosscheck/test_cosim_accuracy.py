"""The co-simulation through the real FMUs against the monolithic reference (issue 3)."""
import numpy as np
import pytest

from harness.engines.cosim import run_cosim
from harness.outputs.metrics import summarize
from harness.engines.monolithic import simulate_monolithic
from harness.scenario import DEFAULT_STEP_S, load_scenario

DT_OUT = 0.05  # monolithic output grid (s); a multiple of every step tried


@pytest.fixture(scope="module")
def mono():
    out = {}
    for name in ("slope", "sine"):
        sc = load_scenario(name)
        out[name] = simulate_monolithic(sc.plant, sc.controller, sc.t_end, dt_out=DT_OUT, rtol=1e-10, atol=1e-11)
    return out


def _max_dz(cols, ref):
    k = int(round(DT_OUT / (cols["time"][1] - cols["time"][0])))
    z = cols["z_F"][::k]
    n = min(len(z), len(ref.columns["z_F"]))
    np.testing.assert_allclose(cols["time"][::k][:n], ref.columns["time"][:n], rtol=0, atol=1e-9)
    return float(np.max(np.abs(z[:n] - ref.columns["z_F"][:n])))


@pytest.mark.parametrize("name", ["slope", "sine"])
def test_default_step_meets_the_convergence_numbers(name, fmu_dir, mono):
    """At DEFAULT_STEP_S both scenarios converge and settle within 10 % of the monolithic engine."""
    sc = load_scenario(name)
    r = run_cosim(sc, DEFAULT_STEP_S, "gauss-seidel", fmu_dir=fmu_dir)
    assert r.status == "ok", r.reason
    s = summarize(r.columns, sc.controller.u_d)
    m = summarize(mono[name].columns, sc.controller.u_d)
    assert s["settle_time_s"] is not None and m["settle_time_s"] is not None
    assert s["settle_time_s"] <= 1.10 * m["settle_time_s"]
    assert s["last_quarter_max_abs_x_F"] < 0.05 and s["last_quarter_max_abs_z_F"] < 0.05
    assert abs(s["final"]["u_err"]) < 0.01
    assert s["mean_abs_M_last_20s"] < 0.05 * s["max_abs_M"]


def test_first_order_convergence_to_the_monolithic_run(fmu_dir, mono):
    """Halving h halves the largest z_F difference (first order), for both masters (sine, 60 s)."""
    sc = load_scenario("sine")
    for master in ("gauss-seidel", "jacobi"):
        d = [_max_dz(run_cosim(sc, h, master, fmu_dir=fmu_dir, t_end=60.0).columns, mono["sine"])
             for h in (0.01, 0.005, 0.0025)]
        orders = np.log2(np.array(d[:-1]) / np.array(d[1:]))
        # first order: observed order within 0.8..1.2 (the transient is nonlinear, not asymptotic)
        assert np.all((orders > 0.8) & (orders < 1.2)), (master, d, orders)


def test_coarse_step_is_worse_and_says_so(fmu_dir, mono):
    """h = 0.01 s: the sampled-data loop settles later than the continuous one (the table shows it)."""
    sc = load_scenario("slope")
    r = run_cosim(sc, 0.01, "gauss-seidel", fmu_dir=fmu_dir)
    s = summarize(r.columns, 1.0)
    m = summarize(mono["slope"].columns, 1.0)
    assert r.status == "ok"
    assert s["settle_time_s"] > 1.2 * m["settle_time_s"]
