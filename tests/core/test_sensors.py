"""The plant's bottom sensors (docs/EQUATIONS.md 15.1): rate, hold, range limit, noise seed, dropout flag."""
import math

import numpy as np
import pytest

from fmu_plant.params import PlantParams
from fmu_plant.sensors import SampledSensor, ray_range
from fmu_plant.vehicle import Vehicle
from auvcore.spec import ParameterError, check

FLAT = 50.0                       # a flat bottom at z = 50 m


def _flat(x):
    return FLAT


def test_ray_range_on_a_flat_bottom_is_the_geometry():
    for angle in (0.3, 0.7, 1.2, math.pi / 2):
        r = ray_range(_flat, 0.0, 40.0, math.cos(angle), math.sin(angle), 100.0)
        assert r == pytest.approx(10.0 / math.sin(angle), abs=1e-5)
    assert ray_range(_flat, 0.0, 40.0, 1.0, 0.0, 100.0) is None          # looking level: no return
    assert ray_range(_flat, 0.0, 40.0, math.cos(0.1), math.sin(0.1), 30.0) is None   # 100 m away, range 30 m
    assert ray_range(_flat, 0.0, 55.0, 0.0, 1.0, 30.0) == 0.0            # at or below the bottom


def test_ray_range_finds_the_first_crossing_of_a_ridge():
    def ridge(x):                 # a 5 m ridge between x = 10 and 12 m in front of a deep bottom
        return 45.0 if 10.0 <= x <= 12.0 else 80.0
    r = ray_range(ridge, 0.0, 40.0, math.cos(0.4), math.sin(0.4), 150.0)   # the far bottom would be at x = 95 m
    x_hit = r * math.cos(0.4)
    assert 10.0 - 1e-5 <= x_hit <= 12.0                                   # the ridge, not the far bottom


def test_sampled_sensor_samples_at_its_rate_and_holds():
    s = SampledSensor(5.0, 0.0, 1)
    calls, values = [], []
    for n in range(21):                                                    # 1 s at 20 Hz
        t = n * 0.05
        values.append(s.update(t, lambda t=t: calls.append(t) or t)[0])
    assert calls == pytest.approx([0.0, 0.2, 0.4, 0.6, 0.8, 1.0])         # k / rate, at the first step at or after
    assert values[:5] == [0.0] * 4 + [pytest.approx(0.2)] and values[7] == pytest.approx(0.2)


def test_dropout_keeps_the_last_valid_sample_and_flags_it():
    s = SampledSensor(0.0, 0.0, 1)                                         # every step
    assert s.update(0.0, lambda: 3.0) == (3.0, 1.0)
    assert s.update(0.05, lambda: None) == (3.0, 0.0)                       # no return: held, flagged
    assert s.update(0.10, lambda: 4.0) == (4.0, 1.0)
    assert SampledSensor(5.0, 0.0, 1).update(0.0, lambda: None) == (0.0, 0.0)   # nothing valid yet: 0, flagged


def test_noise_is_reproducible_for_a_seed_and_drawn_per_sample():
    def run(seed):
        s = SampledSensor(5.0, 0.1, seed)
        return [s.update(n * 0.05, lambda: 10.0)[0] for n in range(40)]
    a, b, c = run(7), run(7), run(8)
    assert a == b and a != c
    assert len(set(a)) == 10                                                # 10 samples in 2 s, held in between
    assert np.std(np.array(sorted(set(a))) - 10.0) == pytest.approx(0.1, rel=0.6)


def _vehicle(**kw):
    pp = PlantParams(x0=0.0, z0=0.0, theta0=0.0, u0=1.0, V_c=0.0, bottom="straight", bottom_offset=20.0, **kw)
    return pp, Vehicle(pp)


def test_plant_sensors_read_the_bottom_at_their_rates():
    """Level 20 m above a flat bottom (the straight path z = 0 lowered 20 m): altimeter 20 m every step,
    the sounder 20 / sin(a) at first, sampled at 5 Hz and held between samples, valid."""
    pp, v = _vehicle(sounder_angle=0.5, q0=0.2)                           # pitching: each sample differs
    names = ("altitude", "altitude_valid", "range_forward", "range_forward_valid", "altitude_true")
    from fmu_plant.ports import OUTPUTS
    idx = [OUTPUTS.index(n) for n in names]
    rows = [dict(zip(names, (v.outputs[i] for i in idx)))]
    for _ in range(8):
        y = v.step(20.0, 0.0, 0.05)
        rows.append(dict(zip(names, (y[i] for i in idx))))
    assert rows[0]["altitude"] == pytest.approx(20.0) and rows[0]["altitude_valid"] == 1.0
    assert rows[0]["range_forward"] == pytest.approx(20.0 / math.sin(0.5), abs=1e-5)
    assert all(r["altitude"] == r["altitude_true"] for r in rows)        # vertical, every step, no noise
    fwd = [r["range_forward"] for r in rows]
    assert fwd[1:4] == [fwd[0]] * 3 and fwd[4] != fwd[0]                  # held for 0.2 s, then sampled again


def test_altimeter_beyond_its_range_is_a_flagged_dropout():
    pp, v = _vehicle(altimeter_max_range=15.0)
    from fmu_plant.ports import OUTPUTS
    assert v.outputs[OUTPUTS.index("altitude_valid")] == 0.0
    assert v.outputs[OUTPUTS.index("altitude")] == 0.0                    # no valid sample yet: 0, flagged 0
    assert v.outputs[OUTPUTS.index("altitude_true")] == pytest.approx(20.0)


def test_a_profile_file_is_the_bottom_itself(tmp_path):
    """bottom_offset lowers a built-in path only: over a profile file the altimeter reads that file's bottom."""
    f = tmp_path / "bottom.csv"
    f.write_text("x,depth\n0,50\n1000,50\n")
    v = Vehicle(PlantParams(x0=0.0, z0=42.0, theta0=0.0, bottom=str(f)))   # bottom_offset keeps its 8 m default
    from fmu_plant.ports import OUTPUTS
    assert v.outputs[OUTPUTS.index("altitude")] == pytest.approx(8.0)


def test_body_axis_altimeter_reads_the_slant_range():
    pp, v = _vehicle(altimeter_axis="body")
    v2 = Vehicle(PlantParams(x0=0.0, z0=0.0, theta0=0.4, u0=1.0, V_c=0.0, bottom="straight", bottom_offset=20.0,
                             altimeter_axis="body"))
    from fmu_plant.ports import OUTPUTS
    assert v.outputs[OUTPUTS.index("altitude")] == pytest.approx(20.0, abs=1e-5)
    assert v2.outputs[OUTPUTS.index("altitude")] == pytest.approx(20.0 / math.cos(0.4), abs=1e-5)
    with pytest.raises(ParameterError, match="altimeter_axis"):
        check(PlantParams(altimeter_axis="slant"))


def test_altitude_metrics_min_and_rms_after_the_band():
    from harness.outputs.metrics import summarize
    t = np.arange(0.0, 10.0, 0.5)
    alt = np.where(t < 3.0, 10.0 - t, 5.0 + 0.1 * np.sin(t))      # descends to the 5 m target, then +-0.1 m
    cols = {"time": t, "x_F": np.zeros_like(t), "z_F": np.zeros_like(t), "X": np.zeros_like(t),
            "M": np.zeros_like(t), "theta_err": np.zeros_like(t), "u": np.ones_like(t), "altitude_true": alt}
    s = summarize(cols, 1.0, target_altitude=5.0)
    assert s["min_altitude_m"] == pytest.approx(alt.min())
    first = int(np.argmax(np.abs(alt - 5.0) < 1.0))             # first inside the 1 m band at t = 3 s
    assert s["rms_altitude_error_m"] == pytest.approx(np.sqrt(np.mean((alt[first:] - 5.0) ** 2)), rel=1e-12)
    assert "rms_altitude_error_m" not in summarize(cols, 1.0)    # no target: no error
    assert summarize({**cols, "altitude_true": alt + 50.0}, 1.0, 5.0)["rms_altitude_error_m"] is None


@pytest.mark.parametrize("spec", ["slope", "sine", "harness/profiles/rough.csv", "harness/profiles/step.csv",
                                  "harness/profiles/trench.csv"])
def test_ray_march_with_the_slope_bound_gives_the_plain_march_bit_for_bit(spec):
    """The march that skips the points its slope bound proves above the bottom (auvcore.sensors.ray_range with
    slope_max) returns exactly the range of the plain march, on rays from above, at the bottom, level, up and
    down, short and long, over built-in paths and profile files with steps and trenches."""
    import pathlib

    from auvcore.paths import make_path
    root = pathlib.Path(__file__).resolve().parents[2]
    path = make_path(spec if spec in ("slope", "sine") else str(root / spec))
    L = path.slope_bound()
    assert L is not None and L >= max(abs(path.zfun(x)[1]) for x in np.linspace(path.x_start - 50, path.x_end + 50,
                                                                                 2001))
    rng = np.random.default_rng(7)
    zb = path.z_at
    found = 0
    for _ in range(300):
        x = rng.uniform(path.x_start - 20.0, path.x_end + 20.0)
        z = zb(x) - rng.choice([rng.uniform(0.0, 3.0), rng.uniform(3.0, 40.0)])
        a = rng.uniform(-0.6, math.pi + 0.6)                  # level, down, backwards and a little up
        dx, dz = math.cos(a), math.sin(a)
        r_max = float(rng.choice([5.0, 30.0, 120.0]))
        plain = ray_range(zb, x, z, dx, dz, r_max)
        assert ray_range(zb, x, z, dx, dz, r_max, L) == plain
        found += plain is not None
    assert found > 100                                      # most rays met the bottom: the bisection was compared
