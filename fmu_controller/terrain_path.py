"""The desired path built online from the vehicle's own bottom sensors (``path = "measured"``).

docs/EQUATIONS.md section 16.  Standard library only (bundled into the controller FMU).

The controller is not given the bottom.  From its inputs (position x, z, pitch
theta, the altimeter's altitude and the forward echo sounder's range, each with
its valid flag) it keeps a **terrain estimate**: one cell per knot (spacing
``path_knot``), each the running mean of the last ``TERRAIN_AVERAGE`` bottom
points that fell in it.  Every step's valid reading is a point, placed with the
pose of that step: without ``fresh_samples`` the controller does not tell a fresh
sample from a held one (the sensors hold between samples, docs/EQUATIONS.md 15.1),
and a held reading is misplaced by at most the distance flown over the hold (0.2 m
at 5 Hz and 1 m/s).

The path is a **uniform quartic B-spline** z_p(x) = sum_i P_i N_i(x) over the
knots x_k = x_0 + k dx (16.1): segment j = [x_j, x_j+1] is the quartic
sum_{m=0..4} P_{j-2+m} B_m(u), u = (x - x_j)/dx.  It is C3 everywhere, so the
curvature c_c and its derivative g_c (what the law needs, eq 4) are continuous,
and by the B-spline's derivative and convex-hull properties

* |z_p'| <= max |P_i+1 - P_i| / dx, |z_p''| <= max |P_i+1 - 2 P_i + P_i-1| / dx^2,
  so |c_c| <= |z_p''| <= path_curvature_max when every second difference is
  within path_curvature_max dx^2 (16.2);
* z_p(x) on segment j lies between the least and the largest of P_j-2..P_j+2,
  so z_p <= (estimated bottom) - min_altitude on the segment when each of those
  control points is at most its **cap** U_i, the shallowest estimated bottom over
  the support [x_i-2, x_i+3] of N_i less min_altitude (16.3).

**Updates without jumps (16.4).**  At each step the control points that shape
the segment holding the virtual target, and LOCK_MARGIN knots beyond it, are
frozen; only those ahead are recomputed, by a pass that starts from the frozen
ones: a target T_i = (bottom estimate at the B-spline's Greville point
x_i + dx/2) - altitude, clipped to the cap; a climb envelope
E_i = min_{j >= i} (T_j + S dx (j - i)) that starts the climb before a rise
steeper than the climb slope S = climb_slope_max; then a second-order tracker
with increments limited to S dx and second differences to path_curvature_max
dx^2, critically damped over ``path_filter_length``, that follows the
envelope with its slope fed forward (exact on a ramp).  Where the tracker would still pass below a cap, the
cap wins: the minimum altitude first, the curvature bound second, and
``path_mode`` says so.  The arc length s is tabulated per segment (5-point
Gauss-Legendre) from the first recomputed segment on, so s, the frame at the
target and the commands are unchanged by an update.

**Dropouts (16.5).**  Past the last cell with data the estimate continues the
trend of its last ``TREND`` knots (within the climb slope); with no new data
the path ahead is the one built (it holds).  With no valid sample from either
sensor for ``sensor_timeout`` s, every recomputed control point targets the
shallowest bottom seen within ``SAFE_LOOKBACK`` m behind the target less
``safe_altitude`` (a climb to a safe altitude), until a return comes back.

**Made to fly what the vehicle can fly (16.8-16.12; each off by default but the trimming, which is bit for
bit).**  ``fresh_samples``: a reading is taken only when the plant's sample counter (inputs
``altitude_count``, ``range_forward_count``) has moved, so a held sample counts once, at its own pose.
``terrain_filter = "median"``: each cell is the median of its last ``terrain_window`` readings.
``dive_slope_max``: the tracker's increments lie in [-climb_slope_max dx, dive_slope_max dx] (the envelope
and the trend past the data keep the climb slope).  ``early_climb``: past the last cell the estimate
follows the slope up to the newest forward hit (up to 45 deg), so a face seen rising lifts the path from the
lock at once.  Cells and knots more than KEEP_BEHIND behind the target are dropped (the arrays carry the
knot index ``off`` of their first entry), so the state, its per-step snapshot and the saved FMU state stay
bounded with distance.

``path_mode`` (at the virtual target): 0 following at the altitude; 1 lifted
above it by the climb limit or the minimum altitude (the bottom ahead rises
faster than the vehicle can climb); 2 no forward return (the path ahead holds
the last estimate); 3 climbing to the safe altitude after the timeout.
"""
import bisect
import math

from auvcore.paths import Path, graph_frame
from fmu_controller.mission import ASCEND, FOLLOW, mission_slope, surface_target

__all__ = ["TerrainPath", "MODES", "TERRAIN_AVERAGE", "LOCK_MARGIN", "KEEP_BEHIND"]

#: path_mode values (docs/EQUATIONS.md 16.6).
MODES = {0: "following", 1: "lifted (climb limit or minimum altitude)", 2: "no forward return (holding)",
         3: "safe climb after the sensor timeout"}
#: Readings averaged per terrain cell: 28 steps at 20 Hz are the 1.4 s over which DUNE averages the forward
#: range (7 samples at 5 Hz, REALISM.md).
TERRAIN_AVERAGE = 28
#: Knots frozen beyond those that shape the target's segment (covers the hold's prediction and a step of s).
LOCK_MARGIN = 2
#: Knots over which the trend of the estimate is taken past the last cell with data (16.5).
TREND = 5
#: Metres of path kept ahead of the last cell with data (the path levels off there).
AHEAD = 20.0
#: Metres of knots before the first measured position.
BEHIND = 20.0
#: Metres behind the target over which the shallowest bottom seen sets the safe climb (16.5).
SAFE_LOOKBACK = 100.0
#: A control point lifted more than this above its altitude target sets path_mode 1 (m).
LIFT_TOL = 0.25
#: early_climb (16.11): knots behind the newest forward hit the trend past the data is taken from, and the largest
#: rise of that trend per metre (45 deg: a face seen rising, not a climb the vehicle flies).
EARLY_BACK = 3
EARLY_TREND_MAX = 1.0
#: Metres of terrain cells and path knots kept behind the virtual target (16.12): more than SAFE_LOOKBACK, and
#: the locked segments are ahead of the target.  Older ones are trimmed, so the state stays bounded.
KEEP_BEHIND = SAFE_LOOKBACK + 28.0
#: Knots trimmed at a time (the trimming is amortized: a list's front is deleted once every TRIM_CHUNK knots).
TRIM_CHUNK = 64

def _median(vals):
    """The median of a short list (the mean of the middle two for an even count)."""
    v = sorted(vals)
    n = len(v)
    return v[n // 2] if n % 2 else 0.5 * (v[n // 2 - 1] + v[n // 2])


# 5-point Gauss-Legendre nodes and weights on [0, 1] (as auvcore.paths).
_GL = ((0.046910077030668, 0.118463442528095), (0.230765344947158, 0.239314335249683), (0.5, 0.284444444444444),
       (0.769234655052842, 0.239314335249683), (0.953089922969332, 0.118463442528095))


def _coefficients(p0, p1, p2, p3, p4):
    """Power-basis coefficients (a0..a4) in u of the uniform quartic B-spline segment on P_j-2..P_j+2 (16.1).

    B0 = (1-u)^4/24, B1 = (-4u^4+12u^3-6u^2-12u+11)/24, B2 = (6u^4-12u^3-6u^2+12u+11)/24,
    B3 = (-4u^4+4u^3+6u^2+4u+1)/24, B4 = u^4/24.
    """
    a0 = (p0 + 11.0 * p1 + 11.0 * p2 + p3) / 24.0
    a1 = (-4.0 * p0 - 12.0 * p1 + 12.0 * p2 + 4.0 * p3) / 24.0
    a2 = (6.0 * p0 - 6.0 * p1 - 6.0 * p2 + 6.0 * p3) / 24.0
    a3 = (-4.0 * p0 + 12.0 * p1 - 12.0 * p2 + 4.0 * p3) / 24.0
    a4 = (p0 - 4.0 * p1 + 6.0 * p2 - 4.0 * p3 + p4) / 24.0
    return a0, a1, a2, a3, a4


class TerrainPath(Path):
    """The path built from the sensors (docs/EQUATIONS.md 16): a :class:`auvcore.paths.Path` that grows.

    Call :meth:`start` with the first measurement (again until the first :meth:`update`), then
    :meth:`update` once per step with the measurement of the last evaluation.
    """

    name = "measured"
    length = math.inf              # never complete: the path goes on as long as data arrive

    def __init__(self, cp):
        self.cp = cp
        self.dx = cp.path_knot
        self.started = False
        self.updated = False
        self.keep_behind = KEEP_BEHIND                    # math.inf: never trim (benchmarks/terrain_cost.py)
        self.window = int(round(cp.terrain_window))       # readings per cell (16.9; 28 = TERRAIN_AVERAGE)
        self.median = cp.terrain_filter == "median"
        self.fresh = bool(cp.fresh_samples)               # only readings whose sample counter moved (16.8)
        dive = cp.dive_slope_max if cp.dive_slope_max > 0.0 else cp.climb_slope_max
        self.lim_climb = cp.climb_slope_max * self.dx     # largest rise of the estimate / path per knot (16.10)
        self.lim_dive = dive * self.dx                    # largest descent per knot (16.10)
        self.early = bool(cp.early_climb)                 # the trend past the data from the newest hit (16.11)
        self.mission = bool(cp.mission)                   # the phases of a mission (docs/EQUATIONS.md 23)
        #: The mission's phase (set by the controller before each update; 23.1).
        self.phase = 0
        if self.mission:                                  # descend and ascend within the dive limit (23.2)
            self.lim_mission = mission_slope(cp) * self.dx

    # ------------------------------------------------------------------ start
    def start(self, meas):
        """Build the initial path from the first measurement: level at the altitude above the bottom below."""
        cp, dx = self.cp, self.dx
        x, z = meas[0], meas[1]
        self.x0 = x - BEHIND
        self.k_start = int(round(BEHIND / dx))           # the knot at the first measured x (s = 0 there)
        self.cells = {}                                   # knot index -> [filtered depth, samples(, last readings)]
        self._known = []                                  # sorted knot indices of the cells with data
        self.off = 0                                      # knot index of P[0], flags[0], coef[0], S[0] (16.12)
        self.counts = (-1.0, -1.0)                        # the sample counters of the last readings taken (16.8)
        self.hit = None                                   # early_climb: the newest forward hit (knot, depth) (16.11)
        self.t = 0.0
        self.t_valid = 0.0                                # time of the last valid sample of either sensor
        self.fwd_ok = False
        self._ingest(meas)
        # a mission starts its path at the vehicle (23.2): the descent begins from where the vehicle is
        level = self._estimate(self.k_start) - cp.altitude_d if self.cells and not self.mission else z
        n = self.k_start + int(math.ceil(AHEAD / dx)) + 5
        self.P = [level] * n
        self.flags = [0] * n
        self.coef = [None] * n
        self.S = [0.0] * n
        self._rebuild_from(2)
        self.started = True

    # ------------------------------------------------------------ the terrain
    def _bottom_points(self, meas):
        """(x, depth) bottom points of the valid readings in ``meas``, whether any, whether the sounder returned, and
        its point (None without a return)."""
        cp = self.cp
        x, z, theta = meas[0], meas[1], meas[2]
        alt, alt_ok, rng, rng_ok = meas[8], meas[9], meas[10], meas[11]
        pts = []
        if alt_ok > 0.5:
            if cp.altimeter_axis == "body":             # along the body's down axis (-sin theta, cos theta)
                pts.append((x - alt * math.sin(theta), z + alt * math.cos(theta)))
            else:
                pts.append((x, z + alt))
        if rng_ok > 0.5:                                 # along the body x axis turned down by sounder_angle
            a = theta + cp.sounder_angle
            pts.append((x + rng * math.cos(a), z + rng * math.sin(a)))
        return pts, alt_ok > 0.5 or rng_ok > 0.5, rng_ok > 0.5, pts[-1] if rng_ok > 0.5 else None

    def _bottom_points_fresh(self, meas):
        """As :meth:`_bottom_points`, keeping only the readings whose sample counter moved since the last one
        taken (16.8): a held sample is never counted twice, and the pose is the sampling pose."""
        pts, any_ok, fwd_ok, fwd_pt = self._bottom_points(meas)
        if len(meas) < 14:                                # no counters among the inputs: every valid reading
            return pts, any_ok, fwd_ok, fwd_pt
        n_alt, n_fwd = meas[12], meas[13]
        # a counter that reads 0 is not wired (a plant's is 1 from its first sample on): every valid reading
        fresh_alt = n_alt != self.counts[0] or n_alt == 0.0
        fresh_fwd = n_fwd != self.counts[1] or n_fwd == 0.0
        self.counts = (n_alt, n_fwd)
        alt_ok = meas[9] > 0.5
        keep = []
        if alt_ok and fresh_alt:
            keep.append(pts[0])
        if fwd_ok and fresh_fwd:
            keep.append(pts[-1])
        return keep, any_ok, fwd_ok, fwd_pt if fresh_fwd else None

    def _ingest(self, meas):
        pts, any_ok, fwd_ok, fwd_pt = self._bottom_points_fresh(meas) if self.fresh else self._bottom_points(meas)
        if any_ok:
            self.t_valid = self.t
        self.fwd_ok = fwd_ok
        dx, cells = self.dx, self.cells
        window, median = self.window, self.median
        for xb, zb in pts:
            k = int(round((xb - self.x0) / dx))
            c = cells.get(k)
            if median:                                    # the median of the cell's last `window` readings (16.9)
                if c is None:
                    cells[k] = [zb, 1, [zb]]
                    bisect.insort(self._known, k)
                else:
                    vals = c[2]
                    vals.append(zb)
                    if len(vals) > window:
                        del vals[0]
                    c[0] = _median(vals)
                    c[1] = len(vals)
            elif c is None:
                cells[k] = [zb, 1]
                bisect.insort(self._known, k)
            else:                                         # the running mean of up to `window` readings (16.1)
                n = min(c[1] + 1, window)
                c[0] += (zb - c[0]) / n
                c[1] = n
        if self.early and fwd_pt is not None:            # the newest forward hit, as read (16.11)
            self.hit = (int(round((fwd_pt[0] - self.x0) / dx)), fwd_pt[1])

    def _estimate(self, k):
        """Estimated bottom depth at knot k: the cell's value, linear between known cells, level before the first,
        the trend of the last TREND knots past the last (within +-climb_slope_max whatever the dive limit, 16.10),
        or with early_climb the slope up to the newest forward hit (16.11)."""
        known = self._known
        i = bisect.bisect_left(known, k)
        if i < len(known) and known[i] == k:
            return self.cells[k][0]
        if i == 0:
            return self.cells[known[0]][0]
        if i == len(known):                              # past the data: the trend of the last TREND knots
            k1 = known[-1]
            z1 = self.cells[k1][0]
            hit = self.hit
            if hit is not None and hit[0] >= k1 - 1:     # early_climb (16.11): from the newest forward hit
                kh, zh = hit
                kb = kh - EARLY_BACK
                zb = self._estimate(kb) if kb < k1 else z1
                slope = max(-EARLY_TREND_MAX * self.dx, min(self.lim_climb, (zh - zb) / EARLY_BACK))
                return min(zh, z1) + slope * (k - k1)
            k0 = known[bisect.bisect_left(known, k1 - TREND)]
            if k0 == k1:
                return z1
            slope = max(-self.lim_climb, min(self.lim_climb, (z1 - self.cells[k0][0]) / (k1 - k0)))
            return z1 + slope * (k - k1)
        k0, k1 = known[i - 1], known[i]
        z0, z1 = self.cells[k0][0], self.cells[k1][0]
        return z0 + (z1 - z0) * (k - k0) / (k1 - k0)

    def bottom_estimate(self, x):
        """Estimated bottom depth at x (m), linear between knots; NaN before any return."""
        if not self.cells:
            return math.nan
        f = (x - self.x0) / self.dx
        k = int(math.floor(f))
        e0 = self._estimate(k)
        return e0 + (self._estimate(k + 1) - e0) * (f - k)

    # ------------------------------------------------------------------ update
    def update(self, meas, s, h):
        """Take in the samples of ``meas`` (the last evaluation's inputs), then rebuild the path ahead of the lock.

        ``s``: the virtual target's arc length now; ``h``: the step just taken (s).
        """
        self.t += h
        self.updated = True
        self._ingest(meas)
        cp, dx, off = self.cp, self.dx, self.off
        x_t = self._x_of_s(s)
        j_t = self._segment(x_t)
        i0 = j_t + 3 + LOCK_MARGIN                        # first control point that may change
        k_data = self._known[-1] if self.cells else i0
        i_end = max(k_data, i0) + int(math.ceil(AHEAD / dx))   # AHEAD past the last data and the lock
        P, flags = self.P, self.flags
        n_old = off + len(P)                              # knot indices: P[i - off] is P_i
        while off + len(P) <= i_end + 2:                  # room for the segments that use P up to i_end + 2
            P.append(P[-1])
            flags.append(flags[-1])
            self.coef.append(None)
            self.S.append(0.0)
        n = off + len(P)
        if i0 >= n - 2:
            self._rebuild_from(n_old - 3)                 # only the segments the growth added
            self._trim(x_t)
            return
        timed_out = self.t - self.t_valid > cp.sensor_timeout
        b = i0 - 1                                        # T[i - b], U[i - b], ... for knots i >= i0 - 1
        m = n - b
        mission = self.mission
        ascend = mission and self.phase >= ASCEND
        Vc, Vd = self.lim_climb, self.lim_dive             # largest rise and descent of P per knot (16.2, 16.10)
        if mission and self.phase != FOLLOW:               # descend to the altitude within the dive limit (23.2)
            Vd = min(Vd, self.lim_mission)
        if ascend:                                         # the climb to the surface within the dive limit (23.4)
            Vc = min(Vc, self.lim_mission)
            timed_out = False
        if mission and not self.cells:                     # no return yet: descend to descent_depth_max (23.2)
            T = [surface_target(cp) if ascend else cp.descent_depth_max] * m
            U = [math.inf] * m
            H = T
            timed_out = False                              # no bottom yet is the descent, not a dropout
        elif not self.cells:                               # never a return: hold the depth
            T = [P[i0 - 1 - off]] * m
            U = [math.inf] * m
            H = T
        else:
            base = i0 - 3
            est = [self._estimate(k) for k in range(base, n + 3)]        # est[k - base]
            U = [0.0] * m                                     # caps (16.3)
            H = [0.0] * m                                     # the path at the altitude (16.4)
            T = [0.0] * m                                     # targets: H within the caps
            for i in range(i0 - 1, n):                    # from the last frozen point (the tracker's goal there)
                lo, hi = i - 2 - base, i + 3 - base
                u = min(est[lo:hi + 1]) - cp.min_altitude
                hh = 0.5 * (est[i - base] + est[i + 1 - base]) - cp.altitude_d
                U[i - b] = u
                H[i - b] = hh
                T[i - b] = min(hh, u)
            if timed_out:
                k_lo = int(math.floor((x_t - SAFE_LOOKBACK - self.x0) / dx))
                seen = [self.cells[k][0] for k in self._known[bisect.bisect_left(self._known, k_lo):]] or [
                    self.cells[self._known[-1]][0]]
                z_safe = min(seen) - cp.safe_altitude
                for i in range(m):
                    T[i] = min(T[i], z_safe)
            if mission:                                    # the ascent's target; the descent's depth limit (23.2)
                z_m = surface_target(cp) if ascend else cp.descent_depth_max
                T = [min(t, z_m) for t in T]
                H = [min(hh, z_m) for hh in H]
        A = cp.path_curvature_max * dx * dx                # largest second difference (curvature bound, 16.2)
        E = [0.0] * m                                      # climb envelope: the least of T_j + Vc (j - i), j >= i
        run = math.inf
        for i in range(m - 1, -1, -1):
            run = min(run + Vc, T[i])
            E[i] = run
        wd = dx / cp.path_filter_length                   # the tracker's natural frequency per knot
        kp, kd = wd * wd, 2.0 * wd                         # critically damped, with the goal's slope fed forward
        v = P[i0 - 1 - off] - P[i0 - 2 - off]
        p_prev = P[i0 - 1 - off]
        for i in range(i0 - b, m):
            g = E[i - 1]                                  # exact on a ramp: P_i-1 = E_i-1 and v = E_i - E_i-1
            a = kp * (g - p_prev) + kd * (E[i] - g - v)
            v_new = v + max(-A, min(A, a))
            v_new = max(-Vc, min(Vd, v_new))
            p = p_prev + v_new
            if p > U[i]:                                  # the minimum altitude first, the curvature bound second
                p = U[i]
            if mission:                                   # lifted: by the caps or the climb envelope, not the dive limit
                flags[i + b - off] = 3 if timed_out else (1 if p >= U[i] or E[i] < H[i] - LIFT_TOL else 0)
            else:
                flags[i + b - off] = 3 if timed_out else (1 if p < H[i] - LIFT_TOL else 0)
            v = p - p_prev
            P[i + b - off] = p
            p_prev = p
        self._rebuild_from(min(i0 - 2, n_old - 3))        # the rewritten segments and those the growth added
        self._trim(x_t)

    def _trim(self, x_t):
        """Drop the cells and knots more than keep_behind behind the target x_t (16.12), TRIM_CHUNK at a time.

        Kept: every cell from k_keep on and the last one before it (the linear estimate between them is the same),
        the knots from k_keep - 3 on (the segments there, their coefficients and arc length).  Nothing that is
        read again is dropped, so the path, the estimate and the commands are the untrimmed ones bit for bit."""
        if self.keep_behind == math.inf:
            return
        k_keep = int(math.floor((x_t - self.keep_behind - self.x0) / self.dx))
        drop = k_keep - 3 - self.off
        if drop >= TRIM_CHUNK and k_keep - 3 > self.k_start:
            del self.P[:drop], self.flags[:drop], self.coef[:drop], self.S[:drop]
            self.off += drop
            self.j_first = self.off + 2
            known = self._known
            i = bisect.bisect_left(known, k_keep) - 1    # the anchor: the last cell before k_keep
            if i > 0:
                cells = self.cells
                for k in known[:i]:
                    del cells[k]
                del known[:i]

    def _rebuild_from(self, j0):
        """Recompute the segments j >= j0 (their coefficients and the arc length at their knots)."""
        P, coef, S, off = self.P, self.coef, self.S, self.off
        n = off + len(P)
        j0 = max(j0, 2, off + 2)
        for j in range(j0, n - 2):
            coef[j - off] = _coefficients(P[j - 2 - off], P[j - 1 - off], P[j - off], P[j + 1 - off], P[j + 2 - off])
        if j0 <= self.k_start:                            # the arc length origin: s = 0 at the first x
            S[self.k_start - off] = 0.0
            for j in range(self.k_start - 1, 1, -1):
                S[j - off] = S[j + 1 - off] - self._seg_length(j, 1.0)
            j0 = self.k_start
        for j in range(j0, n - 2):
            S[j + 1 - off] = S[j - off] + self._seg_length(j, 1.0)
        self.j_last = n - 3                               # last segment with coefficients
        self.j_first = max(2, off + 2)                    # first segment kept with its coefficients

    # ------------------------------------------------------------ geometry
    def _slope(self, j, u):
        a0, a1, a2, a3, a4 = self.coef[j - self.off]
        return (a1 + u * (2.0 * a2 + u * (3.0 * a3 + u * 4.0 * a4))) / self.dx

    def _seg_length(self, j, u_end):
        """Arc length over segment j from u = 0 to u_end (5-point Gauss-Legendre)."""
        acc = 0.0
        for t, w in _GL:
            sl = self._slope(j, t * u_end)
            acc += w * math.sqrt(1.0 + sl * sl)
        return acc * u_end * self.dx

    def _segment(self, x):
        j = int(math.floor((x - self.x0) / self.dx))
        return min(max(j, self.j_first), self.j_last)

    def _x_of_s(self, s):
        S, off = self.S, self.off
        j = bisect.bisect_right(S, s, self.j_first - off, self.j_last + 1 - off) - 1 + off
        j = min(max(j, self.j_first), self.j_last)
        s0, s1 = S[j - off], S[j + 1 - off]
        ds = s - s0
        if ds < 0.0 or ds > s1 - s0:                     # outside the built segments: along the end tangent
            u = 0.0 if ds < 0.0 else 1.0
            sl = self._slope(j, u)
            return self.x0 + (j + u) * self.dx + (ds - (0.0 if ds < 0.0 else s1 - s0)) / math.sqrt(1.0 + sl * sl)
        u = ds / (s1 - s0)
        for _ in range(8):                                # Newton on the arc length within the segment
            sl = self._slope(j, u)
            f = self._seg_length(j, u) - ds
            du = f / (math.sqrt(1.0 + sl * sl) * self.dx)
            u -= du
            if abs(du) < 1e-13:
                break
        return self.x0 + (j + u) * self.dx

    def zfun(self, x):
        """(z, z', z'', z''') of the path at x; along the end tangent outside the built segments."""
        dx = self.dx
        f = (x - self.x0) / dx
        j = int(math.floor(f))
        if j < self.j_first or j > self.j_last:
            j = self.j_first if j < self.j_first else self.j_last
            u_end = 0.0 if f < self.j_first else 1.0
            a0, a1, a2, a3, a4 = self.coef[j - self.off]
            z_end = a0 + u_end * (a1 + u_end * (a2 + u_end * (a3 + u_end * a4)))
            t = self._slope(j, u_end)
            return z_end + t * (x - (self.x0 + (j + u_end) * dx)), t, 0.0, 0.0
        u = f - j
        a0, a1, a2, a3, a4 = self.coef[j - self.off]
        z = a0 + u * (a1 + u * (a2 + u * (a3 + u * a4)))
        z1 = (a1 + u * (2.0 * a2 + u * (3.0 * a3 + u * 4.0 * a4))) / dx
        z2 = (2.0 * a2 + u * (6.0 * a3 + u * 12.0 * a4)) / (dx * dx)
        z3 = (6.0 * a3 + u * 24.0 * a4) / (dx * dx * dx)
        return z, z1, z2, z3

    def frame(self, s):
        x = self._x_of_s(s)
        return graph_frame(x, *self.zfun(x))

    def mode(self, s):
        """path_mode at the target s (docs/EQUATIONS.md 16.6)."""
        j = self._segment(self._x_of_s(s))
        m = max(self.flags[max(j - 2 - self.off, 0):j + 3 - self.off])
        if m == 3:
            return 3
        if not self.fwd_ok:
            return max(m, 2)
        return m

    # ------------------------------------------------------------ saved state
    def state(self):
        """The saved state: bounded, the trimmed window (16.12).  P and flags from P_off on, the arc length at
        the first segment kept, the median's readings per cell, the counters of the last readings taken."""
        if not self.started:
            return {"started": False}
        d = {"started": True, "updated": self.updated, "x0": self.x0, "k_start": self.k_start,
             "cells": [[k] + v[:2] + ([list(v[2])] if len(v) > 2 else []) for k, v in sorted(self.cells.items())],
             "t": self.t, "t_valid": self.t_valid, "fwd_ok": self.fwd_ok,
             "P": list(self.P), "flags": list(self.flags)}
        if self.off:
            d.update(off=self.off, S_first=self.S[self.j_first - self.off])
        if self.fresh:
            d["counts"] = list(self.counts)
        if self.hit is not None:
            d["hit"] = list(self.hit)
        return d

    def restore(self, d):
        self.started = bool(d["started"])
        if not self.started:
            self.updated = False
            return
        self.updated = bool(d["updated"])
        self.x0, self.k_start = float(d["x0"]), int(d["k_start"])
        self.cells = {int(c[0]): [float(c[1]), int(c[2])] + ([[float(v) for v in c[3]]] if len(c) > 3 else [])
                      for c in d["cells"]}
        self._known = sorted(self.cells)
        self.t, self.t_valid, self.fwd_ok = float(d["t"]), float(d["t_valid"]), bool(d["fwd_ok"])
        self.P = [float(p) for p in d["P"]]
        self.flags = [int(f) for f in d["flags"]]
        self.off = off = int(d.get("off", 0))
        self.counts = tuple(float(c) for c in d.get("counts", (-1.0, -1.0)))
        self.hit = (int(d["hit"][0]), float(d["hit"][1])) if d.get("hit") is not None else None
        n = len(self.P)
        self.coef = [None] * n
        self.S = [0.0] * n
        if off:                                           # the arc length chained on from the first segment kept
            self.j_first = j0 = off + 2
            for j in range(j0, off + n - 2):
                self.coef[j - off] = _coefficients(*self.P[j - 2 - off:j + 3 - off])
            S = self.S
            S[j0 - off] = float(d["S_first"])
            for j in range(j0, off + n - 2):
                S[j + 1 - off] = S[j - off] + self._seg_length(j, 1.0)
            self.j_last = off + n - 3
        else:
            self._rebuild_from(2)
