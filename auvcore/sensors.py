"""Bottom sensors of both plants: the bottom, the range along a ray, sample-and-hold (standard library only).

docs/EQUATIONS.md section 15.1 (the 3-DOF plant) and 17 (the 6-DOF plant, whose rays are cast in 3-D
along its body axes: the bottom is a profile z_b(x) of the north coordinate, so a ray's hit point is
where z + r d_z = z_b(x + r d_x), with d the ray's unit direction in NED).  Both measure a range to the bottom the plant
is given (``bottom``: a built-in path lowered by ``bottom_offset``, or a
profile file's own bottom) along a ray from the vehicle:

* **altimeter**: along the vertical (``altimeter_axis = "vertical"``, the
  default and the altitude of section 13.3) or along the body's down axis
  (``"body"``: direction (-sin theta, cos theta) in {I}, x forward, z down);
* **forward echo sounder**: along the body's x axis turned down by
  ``sounder_angle`` (direction (cos(theta + a), sin(theta + a))).

Each samples at its own rate (``*_rate`` Hz; 0: at every communication step)
and holds the sample between samples; seeded Gaussian noise is added to a
sample; a ray that meets no bottom within the sensor's maximum range is a
dropout: the output keeps its last valid sample and its ``*_valid`` output is
0 (a held number never passes for a fresh one; before the first return the value is 0 with the flag 0).  Sample instants are
``k / rate`` on the plant's time axis; a sample is taken at the first
communication point at or after each instant.
"""
import math
import random

from auvcore.paths import make_path

__all__ = ["ray_range", "SampledSensor", "Bottom", "RAY_STEP_M", "RAY_TOL_M"]

#: Step of the march along a ray before the bisection (m), and the bisection's tolerance (m).
RAY_STEP_M = 0.5
RAY_TOL_M = 1e-6


def ray_range(bottom_z, x, z, dx, dz, r_max):
    """Distance along the unit ray (dx, dz) from (x, z) to the bottom z_b(x) (z down), or None beyond r_max.

    (dx, dz) are the horizontal (along x) and the vertical components of the ray's unit direction; a
    ray of the 6-DOF plant passes its north and down components (its east one does not change z_b).

    The first crossing of z + r dz = z_b(x + r dx): a march in RAY_STEP_M steps,
    then bisection to RAY_TOL_M.  A vehicle at or below the bottom reads 0.
    """
    def below(r):
        return z + r * dz - bottom_z(x + r * dx)

    g = below(0.0)
    if g >= 0.0:
        return 0.0
    lo = 0.0
    while lo < r_max:
        hi = min(lo + RAY_STEP_M, r_max)
        if below(hi) >= 0.0:
            while hi - lo > RAY_TOL_M:
                mid = 0.5 * (lo + hi)
                if below(mid) >= 0.0:
                    hi = mid
                else:
                    lo = mid
            return 0.5 * (lo + hi)
        lo = hi
    return None


class SampledSensor:
    """Sample-and-hold of a range measurement with noise and dropouts.

    ``value`` is the last valid sample (0.0 before the first: a port must carry a finite number, and FMI
    masters, ours included, refuse NaN on an input; the flag says it is no return), ``valid`` 1.0
    when the last sample found the bottom, 0.0 after a dropout; ``count`` the samples taken so far, valid or not
    (the plants' ``*_count`` outputs: a controller tells a fresh sample from a held one by its change,
    docs/EQUATIONS.md 16.8).
    """

    def __init__(self, rate, sigma, seed):
        self.period = 1.0 / rate if rate > 0.0 else 0.0
        self.sigma = sigma
        self.rng = random.Random(seed)
        self.k = 0                      # index of the next sample instant k * period
        self.value = 0.0
        self.valid = 0.0
        self.count = 0                  # samples taken so far (valid or not)

    def update(self, t, measure):
        """At plant time t: take a sample if one is due (``measure()`` -> range or None); return (value, valid)."""
        if self.period == 0.0 or t >= self.k * self.period * (1.0 - 1e-12):
            r = measure()
            self.count += 1
            if r is None:
                self.valid = 0.0
            else:
                self.value = r + (self.rng.gauss(0.0, self.sigma) if self.sigma > 0.0 else 0.0)
                self.valid = 1.0
            if self.period > 0.0:
                self.k = int(math.floor(t / self.period * (1.0 + 1e-12))) + 1
        return self.value, self.valid

    def state(self):
        version, internal, gauss_next = self.rng.getstate()
        return {"k": self.k, "value": self.value, "valid": self.valid, "count": self.count,
                "rng": [version, list(internal), gauss_next]}

    def restore(self, d):
        self.k, self.value, self.valid = int(d["k"]), float(d["value"]), float(d["valid"])
        self.count = int(d.get("count", 0))
        s = d["rng"]
        self.rng.setstate((s[0], tuple(s[1]), s[2]))


class Bottom:
    """The bottom a plant's sensors see: a built-in path lowered by ``offset``, or a profile file's own bottom.

    docs/EQUATIONS.md 13.3 and 15.1: ``name`` is a built-in path ('slope', 'sine', 'straight') or a
    profile file (:func:`auvcore.paths.make_path`; ``columns``, ``positive`` choose its columns and
    vertical convention); a profile file is the bottom itself (``offset`` does not apply to it).
    An empty ``name``: no bottom (the altitude is NaN and no ray returns).
    """

    def __init__(self, name, columns="", positive="auto", offset=0.0):
        self.path = make_path(name, columns=columns, positive=positive) if name else None
        self.offset = 0.0 if self.path is None or self.path.name.startswith("profile:") else offset

    def z(self, x):
        """Depth of the bottom at x (m, z down)."""
        return self.path.zfun(x)[0] + self.offset

    def altitude(self, x, z):
        """Vertical distance from (x, z) down to the bottom (m); NaN without a bottom."""
        if self.path is None:
            return math.nan
        return self.path.zfun(x)[0] + self.offset - z

    def range(self, x, z, dx, dz, r_max):
        """:func:`ray_range` to this bottom (None without a bottom)."""
        if self.path is None:
            return None
        return ray_range(self.z, x, z, dx, dz, r_max)
