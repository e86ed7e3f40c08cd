"""run_sampled(record_every=k): a long mission's rows in bounded memory, the same numbers (harness/engines/sampled.py)."""
import numpy as np
import pytest

from harness.engines.sampled import run_sampled
from harness.scenario import load_scenario


@pytest.mark.parametrize("name, every", [("slope-6dof", 7), ("slope-real", 10)])
def test_kept_rows_equal_every_kth_row_of_the_full_record(name, every):
    sc = load_scenario(name)
    full = run_sampled(sc, 0.05, t_end=12.0, system=None)
    seen = []
    thin = run_sampled(sc, 0.05, t_end=12.0, record_every=every, probe=seen.append)
    n = 240
    assert full.status == thin.status == "ok"
    assert len(thin.columns["time"]) == n // every + 1 + (1 if n % every else 0)
    assert seen == list(range(every, n + 1, every)) + ([n] if n % every else [])
    common = [k for k in full.columns if k in thin.columns]
    assert "time" in common and len(common) >= 20
    for k in common:
        f, t = full.columns[k], thin.columns[k]
        np.testing.assert_array_equal(t[:-1] if n % every else t, f[::every], err_msg=k)
        np.testing.assert_array_equal(t[-1], f[-1], err_msg=k)
    np.testing.assert_array_equal(thin.columns["time"][:3], np.array([0, every, 2 * every]) * 0.05)


@pytest.mark.parametrize("bad", [0, -3, 2.5, "4"])
def test_record_every_refuses_what_is_not_a_positive_integer(bad):
    with pytest.raises(ValueError, match=r"record_every = .* must be an integer >= 1"):
        run_sampled(load_scenario("slope"), 0.05, t_end=1.0, record_every=bad)
