"""The measured path on bottoms with descents steeper than 20 deg that the vehicle can fly (issue 21): the rms
altitude error after first lock within 2 m and the least true altitude at least half the 8 m target.

Bottoms (harness/profiles/README.md): jacksboro_descent.csv (real terrain, a 35 deg descent), topobathy_slope.csv
(real bathymetry, the continental slope, x3 vertical: 26 deg), descent30.csv (synthetic, 30 deg).  The settings
recommended in docs/survey_path_results.py (EQUATIONS 16.8-16.11): the 3-DOF vehicle of bottom-measured and
REMUS 100 on its fins at 1.5 m/s (bottom-measured-6dof), both through the plain loop (run_sampled, the FMUs'
computation bit for bit).  The figures are those of docs/survey_path_results.md (python
docs/survey_path_results.py), to 0.02 m; the shipped settings leave descent30 at 2.10 m rms on the 3-DOF
vehicle (and 2.09 m on REMUS 100), past the 2 m.
"""
import pathlib
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "docs"))

import survey_path_results as spr  # noqa: E402

#: (least altitude, rms error) measured by docs/survey_path_results.py with the new settings.
THREE_DOF = {"jacksboro_descent": (6.62, 0.457), "topobathy_slope": (7.54, 0.131), "descent30": (7.41, 0.187)}
#: issue 27 (bottom-measured-6dof's law adapts W z_G, B - W and the trim, nothing told): (6.47, 0.946) on issue 25's
#: plant with W z_G told; (6.59, 0.660) before issue 25 (Prestero's lateral drag, n_max 2500 rpm, the psi fix);
#: (5.81, 0.801) with the table's k0 = 2, k5 = 60, before issue 27's fins campaign set k0 = 1, k5 = 100 (EQUATIONS
#: 26.7; measured by spr.run6 as below); (6.98, 0.773) with the propeller at rest at the start (n0 = 0, before the
#: scenario started it at its trim rate, 24.97 rev/s: EQUATIONS 26.7)
REMUS = {"jacksboro_descent": (6.68, 0.631)}


@pytest.mark.parametrize("bottom", sorted(THREE_DOF))
def test_3dof_flies_the_steep_descents_within_2_m_rms_and_above_4_m(bottom):
    m = spr.run3(bottom, spr.NEW_3DOF)
    assert m["status"] == "ok"
    assert m["rms_altitude_error_m"] <= 2.0 and m["min_altitude_m"] >= 4.0
    assert m["min_altitude_m"] == pytest.approx(THREE_DOF[bottom][0], abs=0.02)
    assert m["rms_altitude_error_m"] == pytest.approx(THREE_DOF[bottom][1], abs=0.02)


def test_the_shipped_settings_fall_behind_on_the_30_deg_descent():
    m = spr.run3("descent30")
    assert m["rms_altitude_error_m"] == pytest.approx(2.097, abs=0.02)       # past the 2 m: the 20 deg dive limit


@pytest.mark.parametrize("bottom", sorted(REMUS))
def test_remus100_on_fins_flies_the_real_35_deg_descent(bottom):
    m = spr.run6(bottom, spr.NEW_REMUS)
    assert m["status"] == "ok"
    assert m["rms_altitude_error_m"] <= 2.0 and m["min_altitude_m"] >= 4.0
    assert m["min_altitude_m"] == pytest.approx(REMUS[bottom][0], abs=0.02)
    assert m["rms_altitude_error_m"] == pytest.approx(REMUS[bottom][1], abs=0.02)


def test_fmu_pair_with_the_new_settings_equals_the_plain_loop_and_reads_the_counters(fmu_dir):
    """The counters go through the FMUs (closed_loop.toml's connections): the FMU pair equals the plain loop bit
    for bit with fresh_samples, the median, the early climb and the dive limit on (EQUATIONS 16.8-16.11)."""
    import numpy as np
    from harness.engines.cosim import run_cosim
    from harness.engines.sampled import run_sampled
    from harness.scenario import load_scenario
    sc = load_scenario("bottom-measured").replace(controller=spr.NEW_3DOF)
    a = run_cosim(sc, sc.step_s, "gauss-seidel", fmu_dir=fmu_dir, t_end=40.0)
    b = run_sampled(sc, sc.step_s, t_end=40.0)
    assert a.status == b.status == "ok"
    for col in ("z", "theta", "s", "z_p", "bottom_hat", "path_mode", "T1", "altitude_count", "range_forward_count"):
        np.testing.assert_array_equal(a.columns[col], b.columns[col], err_msg=col)
    # 5 Hz sensors at 20 Hz: a new sample every 4th step, 201 samples in 40 s (the first at t = 0)
    assert a.columns["altitude_count"][-1] == a.columns["range_forward_count"][-1] == 201.0
    # and the path differs from the shipped settings' (the counters are read)
    c = run_sampled(load_scenario("bottom-measured"), sc.step_s, t_end=40.0)
    assert not np.array_equal(c.columns["z_p"], b.columns["z_p"])
