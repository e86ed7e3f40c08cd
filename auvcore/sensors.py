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

Over a seabed grid z_b(x, y) (a ``.asc`` or ``.xyz`` file, :mod:`auvcore.grid`, EQUATIONS 21) the rays are
cast in 3-D by :func:`grid_ray_range`: a march whose steps the grid's slope bound makes safe, then the
same bisection (EQUATIONS 21.6).  The profile ray :func:`ray_range` is unchanged.
"""
import math
import random

from auvcore.grid import GridError, is_grid_file, read_grid
from auvcore.paths import make_path
from auvcore.spec import ParameterError

__all__ = ["ray_range", "grid_ray_range", "SampledSensor", "Bottom", "RAY_STEP_M", "RAY_TOL_M", "GRID_STEP_MIN_M",
           "ALTIMETER_BLANKING_M", "altimeter_blanking_param"]

#: Default blanking distance of the altimeter (m): the shortest altitude the bottom-tracking DVL of REMUS 100's
#: class reports, 0.5 m (Teledyne RD Instruments' 1200 kHz Workhorse Navigator DVL, the DVL REMUS 100 carries:
#: minimum altitude 0.5 m in TRDI's specification; not confirmed here against a stored copy, EQUATIONS 15.1).
ALTIMETER_BLANKING_M = 0.5


def altimeter_blanking_param():
    """The ``altimeter_blanking`` parameter field of both plants (docs/EQUATIONS.md 15.1)."""
    from auvcore.spec import param
    return param(ALTIMETER_BLANKING_M, "m", "Blanking distance of the altimeter: a range below it is no return "
                 "(altitude_valid = 0, the last reading held; never a negative reading). 0.5 m: the minimum altitude "
                 "of the 1200 kHz DVL class REMUS 100 carries (TRDI Workhorse Navigator).", "EQUATIONS 15.1",
                 min=0.0, max=1.0e3)


#: Step of the march along a ray before the bisection (m), and the bisection's tolerance (m).
RAY_STEP_M = 0.5
RAY_TOL_M = 1e-6
#: Margin of the march's skip (m): far above the rounding of g (about 1e-14 m at depths of 1e3 m), far below
#: RAY_TOL_M; a march point is skipped only when its bound on g is below -RAY_SKIP_M.
RAY_SKIP_M = 1e-8
#: Floor of a step of the march over a grid (m): a bottom feature thinner than this along the ray can be
#: stepped over (EQUATIONS 21.6).
GRID_STEP_MIN_M = 1e-3


def ray_range(bottom_z, x, z, dx, dz, r_max, slope_max=None):
    """Distance along the unit ray (dx, dz) from (x, z) to the bottom z_b(x) (z down), or None beyond r_max.

    (dx, dz) are the horizontal (along x) and the vertical components of the ray's unit direction; a
    ray of the 6-DOF plant passes its north and down components (its east one does not change z_b).

    The first crossing of z + r dz = z_b(x + r dx): a march in RAY_STEP_M steps,
    then bisection to RAY_TOL_M.  A vehicle at or below the bottom reads 0.

    ``slope_max`` (optional): a bound L on |z_b'| (:meth:`auvcore.paths.GraphPath.slope_bound`).  With it,
    g(r) = z + r dz - z_b(x + r dx) grows at most at the rate dz + L |dx|, so a march point where the last
    g computed plus that growth stays below -RAY_SKIP_M cannot be at or below the bottom: it is not
    evaluated.  The march points, the first one found at or below the bottom and the bisection are those of
    the plain march, so the range is the same bit for bit (tests/core/test_sensors.py checks it).
    """
    def below(r):
        return z + r * dz - bottom_z(x + r * dx)

    g = below(0.0)
    if g >= 0.0:
        return 0.0
    # the largest rate of g along the ray, a little enlarged (None: every march point is evaluated)
    rate = None if slope_max is None else (dz + slope_max * abs(dx)) * (1.0 + 1e-9) + 1e-12
    r_known = 0.0                 # the last point evaluated and its g
    lo = 0.0
    step, skip = RAY_STEP_M, -RAY_SKIP_M
    while lo < r_max:
        hi = lo + step            # min(lo + step, r_max)
        if hi > r_max:
            hi = r_max
        if rate is not None and g + (hi - r_known) * rate < skip:
            lo = hi               # g(hi) < 0 for certain: the plain march would go on past it
            continue
        g_hi = below(hi)
        if g_hi >= 0.0:
            while hi - lo > RAY_TOL_M:
                mid = 0.5 * (lo + hi)
                if below(mid) >= 0.0:
                    hi = mid
                else:
                    lo = mid
            return 0.5 * (lo + hi)
        lo, r_known, g = hi, hi, g_hi
    return None


def grid_ray_range(grid, x, y, z, dx, dy, dz, r_max):
    """Distance along the unit ray (dx, dy, dz) (NED) from (x, y, z) to the grid bottom, or None beyond r_max.

    EQUATIONS 21.6.  With g(r) = z + r dz - z_b(x + r dx, y + r dy) (< 0 above the bottom) and L =
    ``grid.slope_max``, g grows at most at the rate dz + L |(dx, dy)|: from a point where g = -gap no
    crossing lies within gap / (dz + L |(dx, dy)|), the step of the march (at least GRID_STEP_MIN_M,
    at most to r_max).  A ray along which g cannot grow (dz + L |(dx, dy)| <= 0) has no return, nor one
    past the bound ``grid.z_high`` on the bottom's depth (going down: the crossing is before) or above
    ``grid.z_low`` (going up).  The first step whose end is at or below the bottom is bisected to
    RAY_TOL_M.  At or below the bottom: 0.
    """
    zb = grid.z
    g = z - zb(x, y)
    if g >= 0.0:
        return 0.0
    rate = dz + grid.slope_max * math.sqrt(dx * dx + dy * dy)
    if rate <= 0.0:
        return None
    # the bottom lies between z_low and z_high everywhere: a crossing is at most where the ray passes
    # z_high (going down), none once it is above z_low (going up)
    r_end = r_max
    if dz > 0.0:
        r_end = min(r_end, (grid.z_high - z) / dz * (1.0 + 1e-12) + 1e-9)
    elif dz < 0.0:
        r_end = min(r_end, (z - grid.z_low) / -dz)
    elif z <= grid.z_low:
        return None
    lo = 0.0
    while lo < r_end:
        step = -g / rate
        hi = lo + (step if step > GRID_STEP_MIN_M else GRID_STEP_MIN_M)
        if hi > r_end:
            hi = r_end
        g_hi = z + hi * dz - zb(x + hi * dx, y + hi * dy)
        if g_hi >= 0.0:
            while hi - lo > RAY_TOL_M:
                mid = 0.5 * (lo + hi)
                if z + mid * dz - zb(x + mid * dx, y + mid * dy) >= 0.0:
                    hi = mid
                else:
                    lo = mid
            return 0.5 * (lo + hi)
        lo, g = hi, g_hi
    return None


class SampledSensor:
    """Sample-and-hold of a range measurement with noise and dropouts.

    A sample shorter than ``blanking`` (m), or negative (a vehicle at or under the bottom), is no return: an
    acoustic range sensor cannot hear an echo that comes back while it is still ringing from its own ping
    (its blanking distance, docs/EQUATIONS.md 15.1), and no sensor reads a negative range.  ``value`` is
    never negative (noise included).

    ``value`` is the last valid sample (0.0 before the first: a port must carry a finite number, and FMI
    masters, ours included, refuse NaN on an input; the flag says it is no return), ``valid`` 1.0
    when the last sample found the bottom, 0.0 after a dropout; ``count`` the samples taken so far, valid or not
    (the plants' ``*_count`` outputs: a controller tells a fresh sample from a held one by its change,
    docs/EQUATIONS.md 16.8).
    """

    def __init__(self, rate, sigma, seed, blanking=0.0):
        self.period = 1.0 / rate if rate > 0.0 else 0.0
        self.blanking = blanking        # shortest range it reports (m); a shorter one, or a negative, is no return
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
            if r is None or r < self.blanking or r < 0.0:
                self.valid = 0.0        # no return, or inside the blanking distance: the last sample is held
            else:
                v = r + (self.rng.gauss(0.0, self.sigma) if self.sigma > 0.0 else 0.0)
                self.value = v if v >= 0.0 else 0.0      # a range is never negative, noise or not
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
    """The bottom a plant's sensors see: a built-in path lowered by ``offset``, a profile file's own bottom, or a grid.

    docs/EQUATIONS.md 13.3, 15.1 and 21: ``name`` is a built-in path ('slope', 'sine', 'straight'), a
    grid file (``.asc`` ESRI ASCII or ``.xyz`` XYZ text, :func:`auvcore.grid.read_grid`; ``positive``
    its vertical convention) or a profile file (any other name, :func:`auvcore.paths.make_path`;
    ``columns``, ``positive`` choose its columns and vertical convention).  A file is the bottom
    itself (``offset`` does not apply to it).  An empty ``name``: no bottom (the altitude is NaN and
    no ray returns).  On a path or profile y and the east component of a ray are ignored (the
    numbers are those of the vertical-plane bottom bit for bit); over a grid x is north, y east.
    """

    def __init__(self, name, columns="", positive="auto", offset=0.0):
        self.grid = None
        if name and is_grid_file(name):
            if columns:
                raise GridError(name, 0, f"columns = {columns!r} applies to a profile file; a grid's columns are "
                                "its format's (.xyz: by header name, else the first three)")
            self.grid = read_grid(name, positive)
            self.path = self.grid           # "has a bottom"; its name starts with 'grid:'
            self.offset = 0.0
            return
        self.path = make_path(name, columns=columns, positive=positive) if name else None
        self.offset = 0.0 if self.path is None or self.path.name.startswith("profile:") else offset

    def z(self, x, y=0.0):
        """Depth of the bottom at north x (and east y over a grid) (m, z down)."""
        if self.grid is not None:
            return self.grid.z(x, y)
        return self.path.z_at(x) + self.offset

    def altitude(self, x, y, z):
        """Vertical distance from (x, y, z) down to the bottom (m); NaN without a bottom."""
        if self.path is None:
            return math.nan
        if self.grid is not None:
            return self.grid.z(x, y) - z
        return self.path.z_at(x) + self.offset - z

    def off_grid(self, x, y):
        """1.0 when (x, y) is outside the grid (or x outside a profile file's x range), else 0.0 (EQUATIONS 15.1, 21.5).

        The bottom there is the edge value continued (the physics goes on), but the plants output this flag
        (``off_grid``) so that a vehicle that leaves the known seabed is an event, never a silent flat
        seabed.  A built-in path is defined everywhere (0.0); without a bottom, 0.0.
        """
        path = self.path
        if path is None:
            return 0.0
        if self.grid is not None:
            return 0.0 if self.grid.contains(x, y) else 1.0
        if path is not self._named or self._profile is None:        # the path's kind, looked up once
            self._named, self._profile = path, path.name.startswith("profile:")
        if self._profile:
            return 0.0 if path.x_start <= x <= path.x_end else 1.0
        return 0.0

    #: The path whose kind ``_profile`` (a profile file's: True) was looked up for (:meth:`off_grid`).
    _named = _profile = None

    def check_start(self, x, y, z, owner):
        """Refuse a start at or below a real seabed: a :class:`~auvcore.spec.ParameterError` naming z0 (EQUATIONS 15.3).

        The message gives z0, the bottom's depth at (x0, y0) and the limit (z0 < that depth).  A real seabed is a
        grid or a profile file.  A built-in path lowered by ``bottom_offset`` is the paper scenarios' synthetic
        sensor bottom (their laws follow a fixed path and never read it): the shipped campaigns draw starts up
        to 7 m under it (the slope's region of attraction, dz0 up to +10 m, 3 m above it), which must run as
        they always did, so it is not checked.
        """
        if self.path is None or not (self.grid is not None or self.path.name.startswith("profile:")):
            return
        zb = self.z(x, y)
        if not z < zb:
            raise ParameterError("z0", z, f"< {zb!r}, the depth of the bottom at (x0, y0) = ({x!r}, {y!r}): "
                                 f"the start is at or below the seabed (altitude {zb - z!r} m <= 0)", owner)

    def range(self, x, y, z, dx, dy, dz, r_max):
        """Range along the unit ray (dx, dy, dz) from (x, y, z) (None without a bottom or no return).

        A path or profile: :func:`ray_range` in the north-down plane (y, dy ignored); a grid:
        :func:`grid_ray_range`.
        """
        if self.path is None:
            return None
        if self.grid is not None:
            return grid_ray_range(self.grid, x, y, z, dx, dy, dz, r_max)
        return ray_range(self._z_profile, x, z, dx, dz, r_max, self.path.slope_bound())

    def _z_profile(self, x):
        return self.path.z_at(x) + self.offset
