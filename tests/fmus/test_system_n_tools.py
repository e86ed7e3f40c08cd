"""Three FMUs in the other FMI tools and in FMI 3.0, against the project's master.

Two 3-FMU graphs of the shipped FMUs:

* ``observer`` (the slope scenario, every String parameter at its default, so
  fmpy.ssp can run it too): the plant and the adaptive controller as in
  closed_loop.toml, and the baseline controller as a third FMU reading the
  plant's outputs, its own outputs connected nowhere;
* ``pilot`` (tests/harness/test_system_n.py: slope-real, the plant flown by the
  baseline's thrusts, the adaptive law beside it): the plant fed by two FMUs
  after it in the order.

Exports: libcosim (OSP folder and SSP archive) and fmpy.ssp step every FMU on
the values of t_n (the project's Jacobi order); the container runs both
schedules.  Each run is compared with the master's, column by column, under the
master's column names (``observer.X``).
"""
import numpy as np
import pytest
from fmpy import simulate_fmu

from harness.engines.cosim import DEFAULT_SYSTEM, read_system, run_cosim
from harness.export import build_container, export_osp, export_ssp, run_libcosim, run_ssp_fmpy
from harness.scenario import SCENARIO_DIR, load_scenario
from tests.harness.test_system_n import _pilot_scenario

H = 0.01          # communication step (s), as tests/fmus/test_other_tools.py
T_END = 20.0      # s
N = int(round(T_END / H))


def _observer_scenario(tmp_path):
    text = "[fmus]\n" + "".join(f'{r} = "{f}"\n' for r, f in (("plant", "AUVPlant.fmu"),
                                                               ("controller", "BottomFollowingController.fmu"),
                                                               ("observer", "BaselineController.fmu")))
    for (s, sp), (d, dp) in read_system(DEFAULT_SYSTEM).connections:
        text += f'[[connections]]\nfrom = "{s}.{sp}"\nto = "{d}.{dp}"\n'
        if s == "plant":
            text += f'[[connections]]\nfrom = "{s}.{sp}"\nto = "observer.{dp}"\n'
    (tmp_path / "observer.toml").write_text(text)
    sc = (SCENARIO_DIR / "slope.toml").read_text().replace("[scenario]\n", '[scenario]\nsystem = "observer.toml"\n', 1)
    p = tmp_path / "slope-observer.toml"
    p.write_text(sc)
    return load_scenario(p)


@pytest.fixture(scope="module")
def observer(tmp_path_factory):
    return _observer_scenario(tmp_path_factory.mktemp("observer"))


@pytest.fixture(scope="module")
def master(observer, fmu_dir):
    return {m: run_cosim(observer, H, m, fmu_dir=fmu_dir, t_end=T_END).columns for m in ("jacobi", "gauss-seidel")}


def _max_diff(got, ref, k, after=None):
    """max |got - ref| of column k over the rows of ``got`` (``ref`` has a row at t = 0 more)."""
    d = np.abs(got[k] - ref[k][1:len(got[k]) + 1])
    if after is not None:
        d = d[got["time"] > after]
    return float(d.max())


def test_the_observer_scenario_records_all_three_fmus(observer, master):
    cols = master["gauss-seidel"]
    assert observer.roles == ("plant", "controller", "observer")
    assert "observer.X" in cols and "observer.z_F" in cols and "X" in cols
    assert not np.isnan(cols["observer.X"]).any()


def test_libcosim_runs_a_three_fmu_osp_and_ssp_export(observer, fmu_dir, master, tmp_path):
    """libcosim = the master's Jacobi run but for its nanosecond step sizes; its SSP run = its OSP run, bit for bit."""
    osp = run_libcosim(export_osp(observer, tmp_path / "osp", fmu_dir, H), T_END)
    ssp = run_libcosim(export_ssp(observer, tmp_path / "o.ssp", fmu_dir, H), T_END)
    ref = master["jacobi"]
    assert set(osp) == set(ref) and len(osp["time"]) == N
    for k in osp:
        np.testing.assert_array_equal(ssp[k], osp[k], err_msg=k)
    np.testing.assert_allclose(osp["time"], ref["time"][1:], rtol=0, atol=1e-12)
    for k, tol in (("z_F", 1e-9), ("observer.z_F", 1e-9), ("X", 1e-6), ("M", 1e-6), ("observer.M", 1e-6)):
        assert _max_diff(osp, ref, k) < tol, k


def test_fmpy_ssp_runs_a_three_fmu_ssp_export(observer, fmu_dir, master, tmp_path):
    """fmpy.ssp starts from zero exchanged values (tests/fmus/test_other_tools.py); after the transient it is
    the master's Jacobi run within the figures of the two-FMU export."""
    got = run_ssp_fmpy(export_ssp(observer, tmp_path / "o.ssp", fmu_dir, H), T_END, H)
    ref = master["jacobi"]
    assert set(got) == set(ref) and len(got["time"]) == N
    assert _max_diff(got, ref, "z_F", after=2.0) < 0.012
    assert _max_diff(got, ref, "observer.z_F", after=2.0) < 0.012
    assert _max_diff(got, ref, "M", after=2.0) < 8.0


@pytest.mark.parametrize("order", ["jacobi", "gauss-seidel"])
def test_container_of_three_fmus_equals_the_master_bit_for_bit(order, observer, fmu_dir, master, tmp_path):
    fmu = build_container(observer, tmp_path / "loop.fmu", fmu_dir, H, order)
    res = simulate_fmu(str(fmu), stop_time=T_END, output_interval=H)
    assert len(res) == N + 1
    names = [k for k in res.dtype.names if k != "time"]
    assert set(names) == set(master[order]) - {"time"}
    for k in names:
        np.testing.assert_array_equal(res[k], master[order][k], err_msg=k)


def test_container_of_the_pilot_graph_equals_the_master_bit_for_bit(fmu_dir, tmp_path):
    """Two FMUs after the plant feed it (X, M; T1, T2); the toolbox's sequential schedule is the file's order."""
    sc = load_scenario(_pilot_scenario(tmp_path))
    ref = run_cosim(sc, 0.05, "gauss-seidel", fmu_dir=fmu_dir, t_end=10.0).columns
    res = simulate_fmu(str(build_container(sc, tmp_path / "pilot.fmu", fmu_dir, 0.05, "gauss-seidel")),
                       stop_time=10.0, output_interval=0.05)
    names = [k for k in res.dtype.names if k != "time"]
    assert set(names) == set(ref) - {"time"} and "pilot.T1" in names
    for k in names:
        np.testing.assert_array_equal(res[k], ref[k], err_msg=k)


def test_fmi3_three_fmus_equal_fmi2_bit_for_bit(fmu_dir, tmp_path_factory):
    from harness.fmubuild import build_all
    fmi3 = tmp_path_factory.mktemp("fmi3-n")
    build_all(fmi3, fmi=3)
    sc = load_scenario(_pilot_scenario(tmp_path_factory.mktemp("pilot3")))
    for m in ("gauss-seidel", "jacobi"):
        a = run_cosim(sc, 0.05, m, fmu_dir=fmu_dir, t_end=10.0).columns
        b = run_cosim(sc, 0.05, m, fmu_dir=fmi3, t_end=10.0).columns
        assert list(a) == list(b)
        for k in a:
            np.testing.assert_array_equal(b[k], a[k], err_msg=k)


def test_the_6dof_loop_exports_to_libcosim_and_the_container(fmu_dir, tmp_path):
    """closed_loop_6dof.toml (plant, heading autopilot, bottom follower): libcosim = the master's Jacobi run but
    for its nanosecond step sizes, its SSP run = its OSP run, the container = the master bit for bit."""
    from tests.harness.test_system_n import _six_dof_scenario
    sc = load_scenario(_six_dof_scenario(tmp_path, t_end=5.0))
    h, n = 0.05, 100
    ref = {m: run_cosim(sc, h, m, fmu_dir=fmu_dir).columns for m in ("jacobi", "gauss-seidel")}
    osp = run_libcosim(export_osp(sc, tmp_path / "osp", fmu_dir), sc.t_end)
    ssp = run_libcosim(export_ssp(sc, tmp_path / "six.ssp", fmu_dir), sc.t_end)
    assert set(osp) == set(ref["jacobi"]) and len(osp["time"]) == n
    for k in osp:
        np.testing.assert_array_equal(ssp[k], osp[k], err_msg=k)
    for k, tol in (("z_F", 1e-9), ("psi", 1e-9), ("y_track", 1e-9), ("delta_r", 1e-6), ("M", 1e-6)):
        assert _max_diff(osp, ref["jacobi"], k) < tol, k
    res = simulate_fmu(str(build_container(sc, tmp_path / "six.fmu", fmu_dir, None, "gauss-seidel")),
                       stop_time=sc.t_end, output_interval=h)
    names = [k for k in res.dtype.names if k != "time"]
    assert set(names) == set(ref["gauss-seidel"]) - {"time"}
    for k in names:
        np.testing.assert_array_equal(res[k], ref["gauss-seidel"][k], err_msg=k)
