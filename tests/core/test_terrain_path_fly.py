"""The measured path made to fly what the vehicle can fly (docs/EQUATIONS.md 16.8-16.12): sample counters, the
median, the dive limit, the early climb, the trimming of old cells.

As tests/core/test_terrain_path.py: the measurements come from the plant's own ray geometry
(auvcore.sensors.ray_range) over a known bottom, for a vehicle moving level at 1 m/s; here the sensors are
sampled at 5 Hz and held, with the counters the plants output (auvcore.sensors.SampledSensor).
"""
import dataclasses
import math

import pytest

from auvcore.sensors import SampledSensor, ray_range
from fmu_controller.params import ControllerParams
from fmu_controller.terrain_path import KEEP_BEHIND, TRIM_CHUNK, TerrainPath

CP = ControllerParams(path="measured", altitude_d=8.0, design="sampled")
H = 0.05                      # s, the step of the updates (20 Hz)


def step_bottom(x):
    """Level at 40 m, then a 6 m rise over 2 m at x = 60 m (slope 3: far steeper than the climb slope)."""
    return 40.0 if x < 60.0 else (34.0 if x > 62.0 else 40.0 - 3.0 * (x - 60.0))


def descent_bottom(x):
    """Level at 40 m, a 30 deg descent of 17.3 m from x = 40 m, level."""
    return 40.0 + math.tan(math.radians(30.0)) * min(30.0, max(0.0, x - 40.0))


def sine_bottom(x):
    return 40.0 + 3.0 * math.sin(2.0 * math.pi * x / 150.0)


class Sensors:
    """Altimeter and sounder sampled at 5 Hz and held, with their counters (the plants' SampledSensor)."""

    def __init__(self, bottom, cp, noise=0.0, seed=1):
        self.bottom, self.cp = bottom, cp
        self.alt = SampledSensor(5.0, noise, seed)
        self.fwd = SampledSensor(5.0, noise, seed + 1)

    def meas(self, t, x, z, theta=0.0):
        a = theta + self.cp.sounder_angle
        alt, alt_ok = self.alt.update(t, lambda: self.bottom(x) - z)
        r, r_ok = self.fwd.update(t, lambda: ray_range(self.bottom, x, z, math.cos(a), math.sin(a), 50.0))
        return (x, z, theta, 1.0, 0.0, 0.0, 0.0, 0.0, alt, alt_ok, r, r_ok, float(self.alt.count),
                float(self.fwd.count))


def fly(bottom, t_end, cp=CP, z=32.0, h=H, sensors=None, keep_behind=None, every=None):
    """Move a vehicle level at 1 m/s (or along z(x), pitched along it, if z is callable), the target at its x;
    return the path."""
    sensors = sensors or Sensors(bottom, cp)
    zf = z if callable(z) else (lambda x: z)
    tp = TerrainPath(cp)
    if keep_behind is not None:
        tp.keep_behind = keep_behind
    tp.start(sensors.meas(0.0, 0.0, zf(0.0)))
    s = 0.0
    for k in range(int(round(t_end / h))):
        x = k * h
        theta = math.atan(zf(x + 0.5) - zf(x - 0.5))        # nose-down positive, along the flight path
        tp.update(sensors.meas(k * h, x, zf(x), theta), s, h)
        s += h
        if every is not None:
            every(tp, s)
    return tp, s


def test_with_fresh_samples_a_held_sample_is_counted_once():
    cp = dataclasses.replace(CP, fresh_samples=True, terrain_window=1000.0)
    held, _ = fly(sine_bottom, 30.0, cp=dataclasses.replace(CP, terrain_window=1000.0))
    fresh, _ = fly(sine_bottom, 30.0, cp=cp)
    n_held = sum(c[1] for c in held.cells.values())
    n_fresh = sum(c[1] for c in fresh.cells.values())
    # 30 s at 20 Hz, two sensors: every step's reading counts when held; at 5 Hz a sample is held 4 steps
    assert n_held == pytest.approx(2 * 601, abs=2)
    assert n_fresh == pytest.approx(2 * 151, abs=2)
    # the samples are taken at the sampling pose: on a level flight over a sine the fresh cells are the bottom
    for k, (v, _) in ((k, c[:2]) for k, c in fresh.cells.items() if 5 <= fresh.x0 + k <= 20):
        assert v == pytest.approx(sine_bottom(fresh.x0 + k), abs=0.05)


def test_the_median_ignores_an_outlier_the_mean_takes():
    for filt, off in (("mean", True), ("median", False)):
        cp = dataclasses.replace(CP, terrain_filter=filt, terrain_window=7.0, fresh_samples=True)
        tp = TerrainPath(cp)
        base = (10.0, 32.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 8.0, 1.0, 0.0, 0.0, 1.0, 0.0)
        tp.start(base)
        for i, a in enumerate((8.0, 8.0, 14.0, 8.0)):              # one reading 6 m off (a fish, a bubble)
            tp.update(base[:8] + (a, 1.0, 0.0, 0.0, 2.0 + i, 0.0), 0.0, H)
        k = int(round((10.0 - tp.x0) / tp.dx))
        assert (abs(tp.cells[k][0] - 40.0) > 1.0) is off, filt
    with pytest.raises(ValueError, match="terrain_filter"):
        from auvcore.spec import check
        check(dataclasses.replace(CP, terrain_filter="mode"))


def test_the_dive_limit_bounds_the_descent_and_keeps_the_climb_and_curvature_bounds():
    for dive in (0.0, 0.577):
        cp = dataclasses.replace(CP, dive_slope_max=dive, path_curvature_max=0.1)
        tp, _ = fly(descent_bottom, 75.0, cp=cp, z=lambda x: descent_bottom(x) - 8.0)
        xs = [tp.x0 + 2 * tp.dx + 0.05 * i for i in range(int((100.0 - tp.x0) / 0.05))]
        d = [tp.zfun(x) for x in xs]
        worst_c = max(abs(z2) / (1 + z1 ** 2) ** 1.5 for _, z1, z2, _ in d)
        assert worst_c <= cp.path_curvature_max * (1 + 1e-9)                # 16.2
        assert max(z1 for _, z1, _, _ in d) <= (dive or cp.climb_slope_max) * (1 + 1e-9)   # 16.10
        assert min(z1 for _, z1, _, _ in d) >= -cp.climb_slope_max * (1 + 1e-9)
        clear = min(tp.bottom_estimate(x) - z for x, (z, _, _, _) in zip(xs, d) if x < 70.0)
        assert clear >= cp.min_altitude - 1e-9                            # 16.3
        alt = [descent_bottom(x) - tp.zfun(x)[0] for x in (55.0, 60.0, 66.0, 70.0)]
        if dive:                       # 30 deg down: the path descends with the bottom (measured: 11.41 m all along)
            assert max(alt) - min(alt) < 0.05 and max(alt) < 12.0
        else:                          # 20 deg (the old symmetric bound): it falls behind, 13.0 -> 16.2 m
            assert alt[-1] - alt[0] > 3.0


def test_early_climb_starts_the_climb_when_the_face_is_seen():
    late, _ = fly(step_bottom, 80.0)
    early, _ = fly(step_bottom, 80.0, cp=dataclasses.replace(CP, early_climb=True))
    # 16.11: the climb starts about 2 m earlier (measured: 0.1 m up at x = 54 m against x = 57 m) and is 0.95 m
    # higher at the face (30.42 m against 31.37 m at x = 60 m; 29.69 against 30.77 at 62 m)
    first = [min(x for x in range(40, 70) if tp.zfun(float(x))[0] < 31.95) for tp in (late, early)]
    assert first[1] <= first[0] - 2
    assert early.zfun(60.0)[0] < late.zfun(60.0)[0] - 0.9
    assert early.zfun(62.0)[0] < late.zfun(62.0)[0] - 1.0


def test_trimming_keeps_the_state_bounded_and_the_path_bit_for_bit():
    sizes = {}

    def every(tp, s):
        if abs(s / 500.0 - round(s / 500.0)) < 1e-6 and s >= 999.0:
            sizes[round(s)] = (len(tp.cells), len(tp.P), len(repr(tp.state())))
    cp = dataclasses.replace(CP, fresh_samples=True, terrain_filter="median", terrain_window=7.0, early_climb=True)
    tp, s = fly(sine_bottom, 6000.0, cp=cp, z=lambda x: sine_bottom(x) - 8.0, h=0.2, every=every)
    assert sorted(sizes) == list(range(1000, 6001, 500))
    # cells and knots: KEEP_BEHIND behind the target, up to TRIM_CHUNK of slack, the path ahead (at most 222
    # cells and 246 knots at every 500 m from 1 km to 6 km); the saved state within 1.5 times its smallest size
    # (untrimmed, it grows by one cell and one knot a metre: six times from 1 km to 6 km)
    assert max(c for c, _, _ in sizes.values()) <= KEEP_BEHIND + TRIM_CHUNK + 30
    assert max(k for _, k, _ in sizes.values()) <= KEEP_BEHIND + TRIM_CHUNK + 60
    assert max(n for _, _, n in sizes.values()) < 1.5 * min(n for _, _, n in sizes.values())   # 6 times untrimmed
    assert tp.off > 5700                                             # the knots behind were dropped
    # bit for bit with the untrimmed path over 600 m (several trims), and through a saved state
    a, sa = fly(sine_bottom, 600.0, cp=cp, z=lambda x: sine_bottom(x) - 8.0, h=0.2)
    b, sb = fly(sine_bottom, 600.0, cp=cp, z=lambda x: sine_bottom(x) - 8.0, h=0.2, keep_behind=math.inf)
    assert a.off > 0 and b.off == 0
    for q in (sa - 20.0, sa, sa + 10.0):
        assert a.frame(q) == b.frame(q)
    assert a.P == b.P[a.off:]
    other = TerrainPath(cp)
    other.restore(a.state())
    for q in (sa - 20.0, sa, sa + 10.0):
        assert other.frame(q) == a.frame(q)
    assert other.off == a.off and other.P == a.P
