"""Desired paths parameterised by arc length s (standard library only).

A path gives, at curvilinear abscissa s (m), the point (x_p, z_p), the angle
theta_F of the Serret-Frenet frame {F} (paper's R matrix: theta_F > 0 where the
path rises, i.e. where z decreases), the curvature c_c = d theta_F / ds and its
derivative g_c = d c_c / ds (eq 4).  docs/EQUATIONS.md section 4.

All paths here are graphs z = f(x) reparameterised by arc length with a
Gauss-Legendre table and Newton inversion.  Past the ends the path continues
with its own formula for ``EXTENSION`` metres, then along the end tangent; the
controller reports ``path_complete`` once s exceeds :attr:`Path.length`.
"""
import bisect
import math
import os

from auvcore.dual import sinc
from auvcore.spec import ParameterError, param

__all__ = ["Path", "graph_frame", "GraphPath", "SmoothedPolyline", "SinePath", "ProfileError",
           "FrozenArcPath", "slope_path", "sine_path", "straight_path", "profile_path", "read_profile", "parse_columns", "make_path", "columns_param", "positive_param",
           "check_profile_options",
           "SLOPE_POINTS"]

#: Slope path of section 4.1 with the last segment at z = 30 m (E15, one-typo reading).
SLOPE_POINTS = ((0.0, 35.0), (20.0, 35.0), (60.0, 15.0), (100.0, 15.0), (150.0, 30.0), (200.0, 30.0))

# 5-point Gauss-Legendre nodes and weights on [0, 1].
_GL_T = (0.046910077030668, 0.230765344947158, 0.5, 0.769234655052842, 0.953089922969332)
_GL_W = (0.118463442528095, 0.239314335249683, 0.284444444444444, 0.239314335249683,
         0.118463442528095)
_T0, _T1, _T2, _T3, _T4 = _GL_T
_W0, _W1, _W2, _W3, _W4 = _GL_W
_GL_NODES = tuple(zip(_GL_T, _GL_W))
_sqrt = math.sqrt
_exp = math.exp
_log1p = math.log1p
_tanh = math.tanh
_bisect_left = bisect.bisect_left
_bisect_right = bisect.bisect_right

#: Metres past each end over which the path formula itself is continued.
EXTENSION = 60.0


class ProfileError(ValueError):
    """A bottom-profile file that cannot be read; names the file and the line."""

    def __init__(self, path, line, reason):
        self.path = path
        self.line = line
        self.reason = reason
        where = f"{path}:{line}" if line else f"{path}"
        super().__init__(f"profile {where}: {reason}")


class Path:
    """Arc-length parameterised planar path (interface)."""

    name = "path"
    length = 0.0

    def frame(self, s):
        """Return ``(x_p, z_p, theta_F, c_c, g_c)`` at arc length s (eq 4)."""
        raise NotImplementedError  # interface; every concrete path overrides it

    def point(self, s):
        x, z, _, _, _ = self.frame(s)
        return x, z


def graph_frame(x, z, t, z2, z3):
    """The frame ``(x, z, theta_F, c_c, g_c)`` of a graph z = f(x) at x, from z and its derivatives (eq 4).

    With t = z', z2 = z'', z3 = z''': theta_F = -atan(t), c_c = -z2 / (1 + t^2)^(3/2) and
    g_c = d c_c / ds = -(z3 (1 + t^2) - 3 t z2^2) / (1 + t^2)^3 (docs/EQUATIONS.md section 4).
    """
    g = 1.0 + t * t
    return (x, z, -math.atan(t), -z2 / (g * math.sqrt(g)),
            -(z3 * g - 3.0 * t * z2 * z2) / (g * g * g))


class GraphPath(Path):
    """Path z = f(x) for x in [x_start, x_end], reparameterised by arc length.

    Subclasses implement :meth:`zfun` returning ``(z, z', z'', z''')``.  With
    t = z' the frame angle is theta_F = -atan(t), the curvature
    c_c = -z'' / (1 + t^2)^(3/2) and g_c = -(z''' (1 + t^2) - 3 t z''^2) / (1 + t^2)^3.
    """

    cell = 0.25  # m, arc-length table spacing in x

    def __init__(self, x_start, x_end, name):
        if not x_end > x_start:
            raise ValueError(f"path {name}: x_end = {x_end!r} must exceed x_start = {x_start!r}")
        self.name = name
        self.x_start = float(x_start)
        self.x_end = float(x_end)
        lo, hi = self.x_start - EXTENSION, self.x_end + EXTENSION
        n = int(math.ceil((hi - lo) / self.cell))
        dx = (hi - lo) / n
        xs = [lo + i * dx for i in range(n + 1)]
        ss = [0.0]
        for i in range(n):
            ss.append(ss[-1] + self._integral(xs[i], xs[i + 1]))
        i0 = round((self.x_start - lo) / dx)
        s0 = ss[i0] + self._integral(xs[i0], self.x_start)
        self._xs = xs
        self._ss = [v - s0 for v in ss]
        self.length = self.arc_length(self.x_end)

    def zfun(self, x):
        raise NotImplementedError  # interface; every concrete graph overrides it

    def dzdx(self, x):
        """z'(x) alone, equal to ``zfun(x)[1]`` (subclasses skip the other derivatives)."""
        return self.zfun(x)[1]

    def _speed(self, x):
        t = self.dzdx(x)
        return _sqrt(1.0 + t * t)

    def _slope_on(self, lo, hi):
        """A function giving z'(x) on [lo, hi] (subclasses return one with their lookups done once)."""
        return self.dzdx

    def _integral(self, a, b):
        """5-point Gauss-Legendre integral of sqrt(1 + z'^2) over [a, b].

        Written out term by term in the order ``sum`` adds them, so the value is
        the same as ``h * sum(w_i * speed(a + t_i h))`` bit for bit.
        """
        h = b - a
        sl = self._slope_on(a + _T0 * h, a + _T4 * h) if h >= 0.0 else self._slope_on(a + _T4 * h, a + _T0 * h)
        t = sl(a + _T0 * h)
        acc = _W0 * _sqrt(1.0 + t * t)
        t = sl(a + _T1 * h)
        acc += _W1 * _sqrt(1.0 + t * t)
        t = sl(a + _T2 * h)
        acc += _W2 * _sqrt(1.0 + t * t)
        t = sl(a + _T3 * h)
        acc += _W3 * _sqrt(1.0 + t * t)
        t = sl(a + _T4 * h)
        acc += _W4 * _sqrt(1.0 + t * t)
        return h * acc

    def arc_length(self, x):
        """Arc length from x_start to x (negative before x_start)."""
        xs = self._xs
        if x <= xs[0]:
            return self._ss[0] - (xs[0] - x) * self._speed(xs[0])
        if x >= xs[-1]:
            return self._ss[-1] + (x - xs[-1]) * self._speed(xs[-1])
        k = min(bisect.bisect_right(xs, x) - 1, len(xs) - 2)
        return self._ss[k] + self._integral(xs[k], x)

    def x_of_s(self, s):
        """Invert the arc length: the x at which the arc length equals s."""
        ss, xs = self._ss, self._xs
        if s <= ss[0] or s >= ss[-1]:
            end = 0 if s <= ss[0] else -1
            t = self.zfun(xs[end])[1]
            return xs[end] + (s - ss[end]) / math.sqrt(1.0 + t * t)
        k = min(bisect.bisect_right(ss, s) - 1, len(ss) - 2)
        xk, sk = xs[k], ss[k]
        x = xk + (s - sk) / (ss[k + 1] - sk) * (xs[k + 1] - xk)
        integral, dzdx = self._integral, self.dzdx
        for _ in range(8):
            f = sk + integral(xk, x) - s
            t = dzdx(x)
            x_new = x - f / _sqrt(1.0 + t * t)
            if abs(x_new - x) < 1e-13:
                return x_new
            x = x_new
        return x

    def z_at(self, x):
        """z(x) alone, equal to ``zfun(x)[0]`` (subclasses skip the derivatives)."""
        return self.zfun(x)[0]

    def slope_bound(self):
        """A bound on |z'(x)| over every x (None: none known)."""
        return None

    def point(self, s):
        """``frame(s)[:2]`` (the same values), without the frame's angle and curvatures."""
        x = self.x_of_s(s)
        if x < self._xs[0] or x > self._xs[-1]:
            end = self._xs[0] if x < self._xs[0] else self._xs[-1]
            z, t, _, _ = self.zfun(end)
            return x, z + t * (x - end)
        return x, self.z_at(x)

    def frame(self, s):
        x = self.x_of_s(s)
        if x < self._xs[0] or x > self._xs[-1]:
            end = self._xs[0] if x < self._xs[0] else self._xs[-1]
            z, t, _, _ = self.zfun(end)
            return x, z + t * (x - end), -math.atan(t), 0.0, 0.0
        z, t, z2, z3 = self.zfun(x)
        return graph_frame(x, z, t, z2, z3)


class SmoothedPolyline(GraphPath):
    """Polyline through (x_i, z_i) with every corner rounded by a softplus fillet.

    z(x) = z_0 + a_0 (x - x_0) + sum_i da_i w softplus((x - x_i)/w), with a_j the
    segment slopes and da_i the slope change at interior vertex i (ERRATA E15).
    Infinitely smooth; where corners are more than ~10 w apart it departs from
    the polyline by at most |da_i| w ln 2, at the corner itself.
    """

    WINDOW = 40.0  # corners farther than WINDOW*w contribute below 1e-17 relative

    def __init__(self, points, w, name="polyline"):
        pts = [(float(x), float(z)) for x, z in points]
        if len(pts) < 2:
            raise ValueError(f"path {name}: needs at least 2 points, got {len(pts)}")
        for (x1, _), (x2, _) in zip(pts, pts[1:]):
            if not x2 > x1:
                raise ValueError(f"path {name}: x must increase, got {x1!r} then {x2!r}")
        if not (w > 0.0 and math.isfinite(w)):
            raise ValueError(f"path {name}: smoothing width w = {w!r} must be > 0")
        self.points = tuple(pts)
        self.w = float(w)
        self._px = [p[0] for p in pts]
        self._pz = [p[1] for p in pts]
        self._a = [(z2 - z1) / (x2 - x1) for (x1, z1), (x2, z2) in zip(pts, pts[1:])]
        self._cx = self._px[1:-1]
        self._da = [a2 - a1 for a1, a2 in zip(self._a, self._a[1:])]
        self._last = len(self._a) - 1
        self._ww = self.WINDOW * self.w                 # the reach of a corner (m)
        self._slope_max = max(abs(a) for a in self._a)
        self._ww2 = self.w * self.w
        # per corner (x_i, da_i, da_i w, -da_i): the factors zfun forms first, computed once (the same products)
        self._corner = [(c, d, d * self.w, -d) for c, d in zip(self._cx, self._da)]
        self._windows = {}                              # (lo, hi) -> the corners lo..hi-1 as a tuple
        self._cells = {}                                # table cell -> its (segment slope, corners) or False
        #: (x_k, x_k+1, cell) of the last cell z_at used (x_k <= x < x_k+1 is the cell bisect finds); none yet
        self._z_cell = (math.inf, -math.inf, None)
        super().__init__(pts[0][0], pts[-1][0], name)

    def slope_bound(self):
        """max |a_j| over the segments: z' = sum_j a_j omega_j(x), the omega_j = sigma((x - x_j) / w) -
        sigma((x - x_{j+1}) / w) >= 0 summing to 1 (the corners in increasing x), so |z'| <= max |a_j|."""
        return self._slope_max

    def max_departure(self):
        """Bound |da_i| w ln 2 on the distance from the printed polyline (isolated corners)."""
        return max((abs(d) * self.w * math.log(2.0) for d in self._da), default=0.0)

    def _window(self, x):
        """(segment slope, first and last corner index) of the corners that reach x."""
        cx, ww = self._cx, self._ww
        j = min(max(_bisect_right(self._px, x) - 1, 0), self._last)
        return self._a[j], _bisect_left(cx, x - ww), _bisect_right(cx, x + ww)

    def _corners(self, lo, hi):
        """The corners lo..hi-1 as a tuple of ``(x_i, da_i, da_i w, -da_i)`` (built once per window)."""
        key = (lo, hi)
        c = self._windows.get(key)
        if c is None:
            c = self._windows[key] = tuple(self._corner[lo:hi])
        return c

    def _slope(self, x, a_j, lo, hi):
        """z'(x) from the segment slope a_j and the corners lo..hi-1, by the operations of :meth:`zfun`."""
        w = self.w
        z1 = a_j
        for c, d, _, _ in self._corners(lo, hi):
            t = (x - c) / w
            e = _exp(-abs(t))
            sig_far = e / (1.0 + e)
            z1 += d * (sig_far if t < 0.0 else -sig_far)
        return z1

    def dzdx(self, x):
        """z'(x) by the operations :meth:`zfun` uses for it (same value), without the others."""
        return self._slope(x, *self._window(x))

    def _integral(self, a, b):
        """:meth:`GraphPath._integral` with the five nodes' slopes formed in one loop (the same value bit for bit).

        When both end nodes share one polyline segment and one window of corners (the usual case: [a, b]
        within one 0.25 m table cell) every node's z' is formed here by the operations of :meth:`_slope`,
        and the weighted terms are summed in the order of the generic integral; otherwise the generic one.
        """
        h = b - a
        x0, x4 = a + _T0 * h, a + _T4 * h
        window = self._window(x0)
        if window != self._window(x4):
            return GraphPath._integral(self, a, b)
        a_j, lo, hi = window
        corners = self._corners(lo, hi)
        w = self.w
        acc = None
        for x, wk in ((x0, _W0), (a + _T1 * h, _W1), (a + _T2 * h, _W2), (a + _T3 * h, _W3), (x4, _W4)):
            t = a_j
            for c, d, _, _ in corners:
                u = (x - c) / w
                e = _exp(-abs(u))
                sig_far = e / (1.0 + e)
                t += d * (sig_far if u < 0.0 else -sig_far)
            if acc is None:
                acc = wk * _sqrt(1.0 + t * t)
            else:
                acc += wk * _sqrt(1.0 + t * t)
        return h * acc

    def _cell_window(self, k):
        """``(segment slope, corners behind, corners ahead, segment, the same with da_i w)`` of every x of cell k, or None.

        None when the segment or the corner window changes inside the cell.  Both are monotone in x, so
        the same at both ends of the cell means the same throughout it, and no vertex lies in
        (x_k, x_k+1]: each corner of the window is behind the whole cell (x_i <= x_k, where zfun's
        t = (x - x_i) / w >= 0) or ahead of it (x_i > x_k+1, t < 0).  Each list holds ``(x_i, da_i)`` in
        the window's order (the corners behind come first), then ``(x_i, da_i w)`` likewise.  Cached per cell.
        """
        c = self._cells.get(k)
        if c is None:
            xk, xk1 = self._xs[k], self._xs[k + 1]
            lo, hi = self._window(xk), self._window(xk1)
            c = False
            if lo == hi:
                corners = self._corners(lo[1], lo[2])
                behind = tuple((ci, d) for ci, d, _, _ in corners if ci <= xk)
                ahead = tuple((ci, d) for ci, d, _, _ in corners if ci > xk1)
                if len(behind) + len(ahead) == len(corners):
                    j = min(max(_bisect_right(self._px, xk) - 1, 0), self._last)
                    c = (lo[0], behind, ahead, j,
                         tuple((ci, dw) for ci, _, dw, _ in corners if ci <= xk),
                         tuple((ci, dw) for ci, _, dw, _ in corners if ci > xk1))
            self._cells[k] = c
        return c or None

    def x_of_s(self, s):
        """:meth:`GraphPath.x_of_s` with the Newton steps' integrals and slopes formed inline (the same value).

        Inside one table cell whose corners and segment do not change (:meth:`_cell_window`), each Newton
        step's integral and slope are formed here by the operations of :meth:`_integral` and :meth:`_slope`
        (the same nodes, the same order; a step whose nodes leave the cell takes those methods).  With the
        sign of each t = (x - x_i) / w known for the cell, :meth:`_slope`'s terms are formed without the
        test: behind, exp(-|t|) = exp((x_i - x) / w) and the term -da_i sig; ahead, exp(t) and +da_i sig
        (negating a difference, a quotient or a product is exact, and adding -y is subtracting y).  The six
        slopes of a Newton step (five nodes and x) are summed side by side, one pass over the corners, each
        sum over the corners in the window's order.
        """
        ss, xs = self._ss, self._xs
        if s <= ss[0] or s >= ss[-1]:
            return GraphPath.x_of_s(self, s)
        k = min(_bisect_right(ss, s) - 1, len(ss) - 2)
        cell = self._cells.get(k)
        if cell is None:
            cell = self._cell_window(k)
        if not cell:
            return GraphPath.x_of_s(self, s)
        a_j, behind, ahead = cell[:3]
        xk, sk, xk1 = xs[k], ss[k], xs[k + 1]
        x = xk + (s - sk) / (ss[k + 1] - sk) * (xk1 - xk)
        w = self.w
        exp, sqrt = _exp, _sqrt
        for _ in range(8):
            h = x - xk
            x0, x4 = xk + _T0 * h, xk + _T4 * h
            if xk <= x0 and x4 <= xk1 and xk <= x <= xk1:
                # the five nodes' slopes and the slope at x: six sums, each over the corners in order
                x1, x2, x3 = xk + _T1 * h, xk + _T2 * h, xk + _T3 * h
                t0 = t1 = t2 = t3 = t4 = t = a_j
                for c, d in behind:
                    e = exp((c - x0) / w)
                    t0 -= d * (e / (1.0 + e))
                    e = exp((c - x1) / w)
                    t1 -= d * (e / (1.0 + e))
                    e = exp((c - x2) / w)
                    t2 -= d * (e / (1.0 + e))
                    e = exp((c - x3) / w)
                    t3 -= d * (e / (1.0 + e))
                    e = exp((c - x4) / w)
                    t4 -= d * (e / (1.0 + e))
                    e = exp((c - x) / w)
                    t -= d * (e / (1.0 + e))
                for c, d in ahead:
                    e = exp((x0 - c) / w)
                    t0 += d * (e / (1.0 + e))
                    e = exp((x1 - c) / w)
                    t1 += d * (e / (1.0 + e))
                    e = exp((x2 - c) / w)
                    t2 += d * (e / (1.0 + e))
                    e = exp((x3 - c) / w)
                    t3 += d * (e / (1.0 + e))
                    e = exp((x4 - c) / w)
                    t4 += d * (e / (1.0 + e))
                    e = exp((x - c) / w)
                    t += d * (e / (1.0 + e))
                acc = _W0 * sqrt(1.0 + t0 * t0)
                acc += _W1 * sqrt(1.0 + t1 * t1)
                acc += _W2 * sqrt(1.0 + t2 * t2)
                acc += _W3 * sqrt(1.0 + t3 * t3)
                acc += _W4 * sqrt(1.0 + t4 * t4)
                f = sk + h * acc - s
            else:
                f = sk + self._integral(xk, x) - s
                t = self.dzdx(x)
            x_new = x - f / sqrt(1.0 + t * t)
            if abs(x_new - x) < 1e-13:
                return x_new
            x = x_new
        return x

    def z_at(self, x):
        """z(x) alone, equal to ``zfun(x)[0]`` bit for bit (the same operations, without the derivatives).

        Inside a table cell of :meth:`_cell_window` the segment and each corner's side are known:
        -|t| = (x_i - x) / w behind, (x - x_i) / w ahead (negation is exact), in the window's order.
        """
        lo, hi, cell = self._z_cell
        if not lo <= x < hi:                       # not the cell of the last call: look it up
            xs = self._xs
            k = _bisect_right(xs, x) - 1
            cell = self._cells.get(k)
            if cell is None:
                cell = self._cell_window(k) if 0 <= k < len(xs) - 1 else None
            if cell:
                self._z_cell = (xs[k], xs[k + 1], cell)
        if cell:
            j = cell[3]
            z = self._pz[j] + self._a[j] * (x - self._px[j])
            w = self.w
            for c, dw in cell[4]:
                z += dw * _log1p(_exp((c - x) / w))
            for c, dw in cell[5]:
                z += dw * _log1p(_exp((x - c) / w))
            return z
        px, w = self._px, self.w
        j = min(max(_bisect_right(px, x) - 1, 0), self._last)
        z = self._pz[j] + self._a[j] * (x - px[j])
        cx, ww = self._cx, self._ww
        for c, _, dw, _ in self._corners(_bisect_left(cx, x - ww), _bisect_right(cx, x + ww)):
            z += dw * _log1p(_exp(-abs((x - c) / w)))
        return z

    def _slope_on(self, lo, hi):
        """z' on [lo, hi] with the segment and the corner window looked up once.

        The usual case: [lo, hi] lies inside one 0.25 m table cell, so both ends
        share one polyline segment and one window of corners; otherwise each
        node looks them up itself (:meth:`dzdx`).  Either way every value is
        formed by the same operations, so the integral is the same bit for bit.
        """
        window = self._window(lo)
        if window != self._window(hi):
            return self.dzdx
        slope = self._slope
        return lambda x: slope(x, *window)

    def zfun(self, x):
        px, w = self._px, self.w
        j = min(max(_bisect_right(px, x) - 1, 0), self._last)
        z = self._pz[j] + self._a[j] * (x - px[j])
        z1 = self._a[j]
        z2 = z3 = 0.0
        cx, ww, w2 = self._cx, self._ww, self._ww2
        for c, d, dw, nd in self._corners(_bisect_left(cx, x - ww), _bisect_right(cx, x + ww)):
            t = (x - c) / w
            e = _exp(-abs(t))
            sig_far = e / (1.0 + e)          # logistic(-|t|)
            z += dw * _log1p(e)              # d w softplus(t) - max(t, 0)
            # polyline slope already contains d for t >= 0 (vertex at x_i belongs right)
            z1 += d * (sig_far if t < 0.0 else -sig_far)
            sp = e / ((1.0 + e) * (1.0 + e))  # logistic'(t)
            z2 += d * sp / w
            z3 += nd * sp * _tanh(0.5 * t) / w2
        return z, z1, z2, z3


class SinePath(GraphPath):
    """z(x) = z_off + A sin(k x), x in [x_start, x_end] (section 4.2)."""

    def __init__(self, A=10.0, k=0.02, z_off=0.0, x_start=0.0, x_end=300.0, name="sine"):
        self.A, self.k, self.z_off = float(A), float(k), float(z_off)
        super().__init__(x_start, x_end, name)

    def dzdx(self, x):
        """z'(x) = A k cos(k x), as in :meth:`zfun`."""
        return self.A * self.k * math.cos(self.k * x)

    def slope_bound(self):
        """|A k| >= |z'(x)| = |A k cos(k x)|."""
        return abs(self.A * self.k)

    def z_at(self, x):
        """z(x) = z_off + A sin(k x), as in :meth:`zfun`."""
        return self.z_off + self.A * math.sin(self.k * x)

    def zfun(self, x):
        A, k = self.A, self.k
        s, c = math.sin(k * x), math.cos(k * x)
        return self.z_off + A * s, A * k * c, -A * k * k * s, -A * k ** 3 * c


class FrozenArcPath(Path):
    """Circular arc (a straight line when c_c = 0) of constant curvature through the origin.

    ``frame(0) = (0, 0, theta_F, c_c, 0)``; theta_F(s) = theta_F + c_c s and
    the point is (x, z) = s * sinc-form of the arc (tangent (cos theta_F,
    -sin theta_F), docs/EQUATIONS.md section 4).  The derivative of the
    curvature g_c is zero: the curvature is frozen.  The length is infinite, so
    the law never reports ``path_complete``.

    Parameters
    ----------
    theta_F : float
        Tangent angle at s = 0 (rad, positive where the path rises).
    c_c : float
        Curvature d theta_F / ds (1/m).
    name : str
    """

    def __init__(self, theta_F=0.0, c_c=0.0, name="frozen-arc"):
        self.theta_F = float(theta_F)
        self.c_c = float(c_c)
        self.name = name
        self.length = math.inf

    def frame(self, s):
        half = 0.5 * self.c_c * s
        mid = self.theta_F + half
        sc = sinc(half)
        return (s * math.cos(mid) * sc, -s * math.sin(mid) * sc, self.theta_F + 2.0 * half,
                self.c_c, 0.0)


def slope_path(w=2.0):
    """Section 4.1 slope path, corners rounded with softplus fillets of width w (E15)."""
    return SmoothedPolyline(SLOPE_POINTS, w, name="slope")


def sine_path(x_end=300.0):
    """Section 4.2 sine path z = 10 sin(0.02 x), 0 <= x <= x_end (E16)."""
    return SinePath(10.0, 0.02, 0.0, 0.0, x_end, name="sine")


def straight_path(z=0.0, length=1000.0):
    """Horizontal straight path z = const (linearisation and step-response studies)."""
    return SmoothedPolyline(((0.0, z), (length, z)), 1.0, name="straight")


def _header_cell(cell):
    """A header cell as (name, unit): ``x``, ``x_m``, ``x (m)``, ``x [m]``, ``Depth_m`` -> ('x', ''), ('x', 'm'), ...

    The unit is what follows the name after ``_``, a space, or inside ``()`` / ``[]``; names are compared
    in lower case.
    """
    c = cell.strip().lower()
    for opening, closing in (("(", ")"), ("[", "]")):
        if c.endswith(closing) and opening in c:
            i = c.rindex(opening)
            return c[:i].strip().rstrip("_").strip(), c[i + 1:-1].strip()
    for sep in ("_", " "):
        if sep in c:
            name, unit = c.rsplit(sep, 1)
            return name.strip(), unit.strip()
    return c, ""


#: Header names of the along-track column, of a depth (positive down) and of an elevation (positive up).
X_NAMES = ("x", "distance", "dist")
DEPTH_NAMES = ("depth", "z")
ELEVATION_NAMES = ("elevation", "elev", "height")
#: Values of the ``positive`` convention of a profile's vertical column.
POSITIVE = ("auto", "down", "up")


def _pick(names, cells, wanted, what, filename, lineno):
    """Index of the column ``wanted`` (a header name, with or without its unit, or a 1-based number)."""
    w = wanted.strip().lower()
    if w.isdigit():
        i = int(w) - 1
        if not 0 <= i < len(cells):
            raise ProfileError(filename, lineno, f"{what} column {wanted!r} is not one of the {len(cells)} columns")
        return i
    for i, (c, n) in enumerate(zip(cells, names)):
        if w in (c.strip().lower(), n):
            return i
    raise ProfileError(filename, lineno, f"{what} column {wanted!r} is not in the header {cells!r}")


def parse_columns(columns):
    """``"x_col,depth_col"`` (names or 1-based numbers; empty: automatic) as a pair of strings or None."""
    if not columns:
        return None
    parts = [p.strip() for p in str(columns).split(",")]
    if len(parts) != 2 or not all(parts):
        raise ValueError(f"profile columns = {columns!r} must name two columns, 'x,depth' (names or numbers)")
    return parts[0], parts[1]


def text_lines(filename, error):
    """The lines of a UTF-8 text file; ``error(filename, 0, reason)`` (a ProfileError class) when it cannot be read."""
    try:
        with open(filename, "r", encoding="utf-8") as fh:
            return fh.read().splitlines()
    except OSError as exc:
        raise error(filename, 0, f"cannot be read ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise error(filename, 0, "is not UTF-8 text") from None


def table_rows(lines, split=None):
    """``(lineno, cells, first, header)`` for each line of a text table that is neither blank nor a ``#`` comment.

    The table readers' one loop (profiles, waypoint files, XYZ grids).  ``cells``: the line split by ``split``
    (default: at ``,`` or ``;``, each cell stripped); ``first``: True for the first such line; ``header``: for a
    first line whose first cell is not a number, its cells as ``(name, unit)`` pairs (:func:`_header_cell`),
    else None.
    """
    first = True
    for lineno, raw in enumerate(lines, start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        cells = split(line) if split is not None else [c.strip() for c in line.replace(";", ",").split(",")]
        header = None
        if first:
            try:
                float(cells[0])
            except ValueError:
                header = [_header_cell(c) for c in cells]
        yield lineno, cells, first, header
        first = False


def read_profile(filename, columns="", positive="auto"):
    """Read a bottom profile CSV of (x, depth) pairs, depth positive down, in m.

    Lines starting with ``#`` and blank lines are ignored.  The first other
    line may be a header naming the columns, with or without a unit suffix in
    metres (``x_m``, ``depth (m)``, ``Depth [m]``; another unit is refused,
    naming it); other columns are ignored.  Which columns: ``columns``
    (``"x_col,depth_col"``, header names with or without the unit, or 1-based
    numbers), else the first header name in :data:`X_NAMES` and the first in
    :data:`DEPTH_NAMES` or :data:`ELEVATION_NAMES`; without a header the first
    two columns.  The vertical convention ``positive``: ``"down"`` (a depth),
    ``"up"`` (an elevation: depth = -value), or ``"auto"`` (up for a column
    named as an elevation, else down).  Raises :class:`ProfileError` naming the
    file and line for a missing or empty file, wrong columns, non-numeric or
    non-finite cells, x not strictly increasing, or fewer than 2 points.
    """
    if positive not in POSITIVE:
        raise ValueError(f"profile positive = {positive!r} is not one of {POSITIVE}")
    chosen = parse_columns(columns)
    lines = text_lines(filename, ProfileError)
    ix, iz = 0, 1
    up = positive == "up"
    pts = []
    for lineno, cells, first, parsed in table_rows(lines):
        if first:
            if parsed is not None:
                names = [n for n, _ in parsed]
                if chosen is not None:
                    ix = _pick(names, cells, chosen[0], "x", filename, lineno)
                    iz = _pick(names, cells, chosen[1], "depth", filename, lineno)
                else:
                    ix = next((i for i, n in enumerate(names) if n in X_NAMES), None)
                    iz = next((i for i, n in enumerate(names) if n in DEPTH_NAMES + ELEVATION_NAMES), None)
                    if ix is None or iz is None:
                        raise ProfileError(filename, lineno,
                                           f"header {cells!r} must name an x column ({', '.join(X_NAMES)}) and a "
                                           f"depth ({', '.join(DEPTH_NAMES)}) or elevation "
                                           f"({', '.join(ELEVATION_NAMES)}) column, or give columns = 'x,depth'")
                for i in (ix, iz):
                    unit = parsed[i][1]
                    if unit not in ("", "m"):
                        raise ProfileError(filename, lineno, f"column {cells[i]!r} is in {unit!r}; x and depth "
                                           "must be in metres (m)")
                if positive == "auto":
                    up = names[iz] in ELEVATION_NAMES
                continue
            if chosen is not None:
                ix, iz = (_pick([], cells, c, w, filename, lineno) if c.isdigit() else None
                          for c, w in zip(chosen, ("x", "depth")))
                if ix is None or iz is None:
                    raise ProfileError(filename, lineno, f"columns {columns!r} name header columns, but the file "
                                       "has no header; give their numbers")
        need = max(ix, iz) + 1
        if len(cells) < need:
            raise ProfileError(filename, lineno, f"expected at least {need} columns, got {len(cells)}")
        vals = []
        for col, label in ((ix, "x"), (iz, "depth")):
            try:
                v = float(cells[col])
            except ValueError:
                raise ProfileError(filename, lineno, f"{label} cell {cells[col]!r} is not a number") from None
            if not math.isfinite(v):
                raise ProfileError(filename, lineno, f"{label} cell {cells[col]!r} is not finite")
            vals.append(v)
        if pts and not vals[0] > pts[-1][0]:
            raise ProfileError(filename, lineno,
                               f"x = {vals[0]!r} does not increase (previous x = {pts[-1][0]!r}); "
                               "the profile folds back or repeats a point")
        pts.append((vals[0], -vals[1] if up else vals[1]))
    if not pts:
        raise ProfileError(filename, 0, "holds no data rows")
    if len(pts) < 2:
        raise ProfileError(filename, 0, f"holds {len(pts)} point; the smoothing needs at least 2")
    return pts


def profile_path(filename, altitude, w=2.0, columns="", positive="auto"):
    """Desired path at constant altitude h above a sampled bottom (vertical offset).

    z_path(x) = depth(x) - h, the polyline through the samples with softplus
    fillets of width w (docs/EQUATIONS.md section 4.3); ``columns`` and
    ``positive`` as :func:`read_profile`.
    """
    pts = read_profile(filename, columns, positive)
    if not (altitude >= 0.0 and math.isfinite(altitude)):
        raise ValueError(f"altitude = {altitude!r} must be >= 0")
    return SmoothedPolyline([(x, d - altitude) for x, d in pts], w, name=f"profile:{filename}")


#: Paths already built, keyed by their parameters (and a profile file's size and modification time, so
#: that an edited file is read again); building a path tabulates its arc length.
_CACHE = {}


def _file_stamp(spec):
    if spec in ("slope", "sine", "straight"):
        return None
    try:
        st = os.stat(spec)
    except OSError:
        return None                 # profile_path reports the missing file
    return st.st_size, st.st_mtime_ns


def make_path(spec, altitude=0.0, w=2.0, sine_end=300.0, columns="", positive="auto"):
    """Path from a controller parameter string: ``slope``, ``sine``, ``straight`` or a CSV file name.

    ``measured`` is not a fixed path: the controller builds it online from its sensor inputs
    (:mod:`fmu_controller.terrain_path`), so it is refused here.
    """
    if spec == "measured":
        raise ValueError("path = 'measured' is built online by the controller from its sensor inputs; "
                         "it has no fixed geometry")
    key = (spec, float(altitude), float(w), float(sine_end), columns, positive, _file_stamp(spec))
    path = _CACHE.get(key)
    if path is None:
        if spec == "slope":
            path = slope_path(w)
        elif spec == "sine":
            path = sine_path(sine_end)
        elif spec == "straight":
            path = straight_path()
        else:
            path = profile_path(spec, altitude, w, columns, positive)
        if len(_CACHE) > 32:
            _CACHE.clear()
        _CACHE[key] = path
    return path


def columns_param(what):
    """The parameter field choosing a profile file's columns (``what``: the file it is for)."""
    return param("", "", f"Columns of the {what} profile file, 'x_col,depth_col' (header names with or without the "
                 "unit, or 1-based numbers); empty: x/distance and depth/z/elevation by name.",
                 "EQUATIONS 15.2", kind="string")


def positive_param(what):
    """The parameter field choosing a profile file's vertical convention."""
    return param("auto", "", f"Vertical convention of the {what} profile file: 'down' (depth), 'up' (elevation, "
                 "depth = -value) or 'auto' (up for a column named elevation/elev/height).", "EQUATIONS 15.2",
                 kind="string")


def check_profile_options(columns_name, columns, positive_name, positive, owner):
    """Refuse a column choice or a convention :func:`read_profile` cannot use, naming the parameter."""
    try:
        parse_columns(columns)
    except ValueError:
        raise ParameterError(columns_name, columns, "two columns 'x,depth' (names or 1-based numbers) or empty",
                             owner) from None
    if positive not in POSITIVE:
        raise ParameterError(positive_name, positive, f"one of {POSITIVE}", owner)
