"""Seabed grids z_b(x, y): reading ESRI ASCII and XYZ files, the C1 interpolant, its slope bound (standard library only).

docs/EQUATIONS.md section 21 ("Seabed grids").  Plant coordinates: x north, y east, z down (NED, m).

* **Files** (:func:`read_grid`, chosen by the extension): ``.asc`` an ESRI ASCII grid, ``.xyz`` XYZ
  text (easting, northing, depth or elevation per line).  A file's x (easting) is the plant's y
  (east), its y (northing) the plant's x (north), in metres (EQUATIONS 21.1).
* **Vertical convention** ``positive``: ``"down"`` (values are depths), ``"up"`` (elevations,
  depth = -value) or ``"auto"``: for XYZ by the header name as for profiles (elevation/elev/height:
  up, else down; no header: down); for ESRI ASCII, which names nothing, **up**: GIS rasters
  (GEBCO, SRTM, the converters of harness/grids.py) hold elevations (EQUATIONS 21.2).
* **Interpolant** (EQUATIONS 21.3): bicubic cubic convolution with Keys' a = -1/2 (Catmull-Rom) on
  the node spacing: it interpolates (exact at the nodes), uses the 4 x 4 nodes around a cell, and is
  C1 (value and gradient continuous).  Bilinear (C0) puts kinks in the sounder range and in the
  path the controller builds from it; a C2 cubic B-spline needs a global prefilter (a solve over
  the whole grid) and does not pass through the nodes.  At the edges the missing outer nodes are
  mirrored (f_-1 = f_1): the slope across the edge is 0 there, so with the outside rule the surface
  is C1 everywhere.  Outside the grid the bottom is the edge value continued horizontally (the point
  is clamped into the grid), so z_b is defined, C1 and bounded everywhere.
* **Slope bound** :attr:`Grid.slope_max` (EQUATIONS 21.4): in each cell |grad z_b| <= sqrt(Bx^2 + By^2)
  with Bx = 15/8 max|f_{i+1,j} - f_{i,j}| / dx over the cell's 4 x 4 stencil (15/8 = 3/2 * 5/4: the
  largest sum of |weights| of the derivative kernel written on differences, times that of the value
  kernel), and likewise By; ``slope_max`` is the largest over the cells.
"""
import math
import os
import re

from auvcore.paths import DEPTH_NAMES, ELEVATION_NAMES, POSITIVE, ProfileError, table_rows, text_lines
from auvcore.spec import param

__all__ = ["Grid", "GridError", "read_grid", "read_esri_ascii", "read_xyz", "is_grid_file", "GRID_EXTENSIONS",
           "EAST_NAMES", "NORTH_NAMES", "SLOPE_CONSTANT", "bottom_positive_param"]

#: File extensions read as grids, and the reader of each.
GRID_EXTENSIONS = (".asc", ".xyz")
#: Header names of an XYZ file's easting and northing columns (lower case, without the unit).
EAST_NAMES = ("x", "easting", "east", "e")
NORTH_NAMES = ("y", "northing", "north", "n")
#: max_t sum|derivative weights on differences| (3/2, at t = 1/2) times max_u sum|value weights| (5/4).
SLOPE_CONSTANT = 1.5 * 1.25
#: Relative tolerance on a node coordinate's distance from the regular spacing (XYZ): real exports round their
#: coordinates (to 1 mm, 1 um, ...), so a coordinate within this fraction of the spacing from a node of the regular
#: grid is that node, snapped onto it; farther off it is refused as irregular (EQUATIONS 21.1).
SPACING_RTOL = 0.01


class GridError(ProfileError):
    """A seabed grid file that cannot be read: names the file, the line or cell, and what is wrong.

    A :class:`auvcore.paths.ProfileError` (so a ValueError), so every place that reports a broken bottom
    file reports a broken grid the same way.
    """

    def __init__(self, path, where, reason):
        self.path = path
        self.line = where
        self.reason = reason
        loc = f"{path}:{where}" if where else f"{path}"
        ValueError.__init__(self, f"grid {loc}: {reason}")


def is_grid_file(name):
    """True when ``name`` ends in a grid extension (:data:`GRID_EXTENSIONS`, any case)."""
    return isinstance(name, str) and os.path.splitext(name)[1].lower() in GRID_EXTENSIONS


def _uniform(coords, what):
    """(first, spacing) of strictly increasing, evenly spaced coordinates (checked by the readers)."""
    n = len(coords)
    if n < 2:
        raise ValueError(f"grid: needs at least 2 {what} nodes, got {n}")
    d = (coords[-1] - coords[0]) / (n - 1)
    if not d > 0.0:
        raise ValueError(f"grid: {what} coordinates must increase")
    for k, c in enumerate(coords):
        if abs(c - (coords[0] + k * d)) > 1e-6 * d:
            raise ValueError(f"grid: {what} coordinate {c!r} (node {k}) is off the regular spacing {d!r}")
    return coords[0], d


def _window_max(a, rows, cols):
    """m[i][j] = max of a[i..i+rows-1][j..j+cols-1] (a separable running maximum)."""
    wide = [[max(r[j:j + cols]) for j in range(len(r) - cols + 1)] for r in a]
    return [[max(wide[i + k][j] for k in range(rows)) for j in range(len(wide[0]))]
            for i in range(len(wide) - rows + 1)]


def _slope_bounds(pad, dn, de):
    """(bound on |dz/dx|, on |dz/dy|, on |grad z|) of the interpolant over the padded nodes (EQUATIONS 21.4).

    In cell (i, j) dz/dt = sum_k c_k(t) sum_l D_kl w_l(u) with D_kl the differences along t of its 4 x 4
    stencil (three rows of four), sum_k |c_k| <= 3/2 and sum_l |w_l| <= 5/4; so |dz/dx| <= 15/8 max|D| / dx
    in the cell, and likewise along y with the stencil's four rows of three differences.  The bound on
    |grad z| is the largest over the cells of the hypotenuse of the cell's two bounds.
    """
    diff_n = [[abs(b - a) for a, b in zip(r0, r1)] for r0, r1 in zip(pad, pad[1:])]
    diff_e = [[abs(r[k + 1] - r[k]) for k in range(len(r) - 1)] for r in pad]
    bn = _window_max(diff_n, 3, 4)             # cell (i, j): stencil rows i..i+3, columns j..j+3 of pad
    be = _window_max(diff_e, 4, 3)
    kn, ke = SLOPE_CONSTANT / dn, SLOPE_CONSTANT / de
    worst = max(math.hypot(kn * a, ke * b) for ra, rb in zip(bn, be) for a, b in zip(ra, rb))
    return kn * max(map(max, bn)), ke * max(map(max, be)), worst


# Catmull-Rom (Keys a = -1/2) basis: weights of f_-1, f_0, f_1, f_2 are sum_k M[k][p] t^k (k = power).
_M = ((0.0, 1.0, 0.0, 0.0), (-0.5, 0.0, 0.5, 0.0), (1.0, -2.5, 2.0, -0.5), (-0.5, 1.5, -1.5, 0.5))


class Grid:
    """A regular seabed grid with its C1 interpolant (EQUATIONS 21).

    Parameters
    ----------
    north, east : sequence of float
        Node coordinates (m), strictly increasing and evenly spaced, at least 2 each.
    rows : sequence of sequences of float
        ``rows[i][j]``: depth (m, positive down) at (north[i], east[j]); finite.
    name : str
        What to call it in messages (the file name).

    Attributes: ``north``, ``east``, ``rows`` (tuples), ``dn``, ``de`` (spacings, m), ``slope_max``
    (a bound on |grad z| everywhere, inside and outside), ``depth_min``, ``depth_max`` (of the nodes),
    ``z_low``, ``z_high`` (bounds of the interpolant everywhere), ``name`` (``"grid:<file>"``).
    """

    def __init__(self, north, east, rows, name="grid"):
        self.north = tuple(float(v) for v in north)
        self.east = tuple(float(v) for v in east)
        self.rows = tuple(tuple(float(v) for v in r) for r in rows)
        self.name = f"grid:{name}"
        nn, ne = len(self.north), len(self.east)
        self.n0, self.dn = _uniform(self.north, "north")
        self.e0, self.de = _uniform(self.east, "east")
        if len(self.rows) != nn or any(len(r) != ne for r in self.rows):
            raise ValueError(f"grid {name}: rows must be {nn} x {ne} (north x east)")
        if not all(math.isfinite(v) for r in self.rows for v in r):
            raise ValueError(f"grid {name}: every depth must be finite")
        # padded nodes: one mirrored ring (f_-1 = f_1), rows then columns (EQUATIONS 21.3)
        pr = [list(r) for r in self.rows]
        pr = [pr[1]] + pr + [pr[-2]]
        pad = [[r[1]] + r + [r[-2]] for r in pr]
        self._w = ne + 2                       # padded row width
        self._flat = [v for r in pad for v in r]
        self.slope_north, self.slope_east, self.slope_max = _slope_bounds(pad, self.dn, self.de)
        self.depth_min = min(min(r) for r in self.rows)
        self.depth_max = max(max(r) for r in self.rows)
        # bounds of the interpolant itself (it overshoots the nodes): z - m = sum w_p w_q (f - m) with m the
        # nodes' mid-range and sum |w_p| |w_q| <= (5/4)^2, so z lies within (25/16) (max - min) / 2 of m
        half = 0.78125 * (self.depth_max - self.depth_min)
        mid = 0.5 * (self.depth_max + self.depth_min)
        self.z_low, self.z_high = mid - half, mid + half
        self._cells = [None] * ((nn - 1) * (ne - 1))
        self.z = self._make_z()

    # --- cell coefficients ------------------------------------------------------------------------------
    def _coef(self, i, j):
        """The 16 coefficients a[k][l] (t^k u^l, t along north, u along east) of cell (i, j), computed once."""
        c = self._cells[i * (len(self.east) - 1) + j]
        if c is None:
            w, fl = self._w, self._flat
            # stencil F[p][q] = padded node (i + p, j + q), p, q = 0..3 (nodes i-1..i+2, j-1..j+2)
            F = [fl[(i + p) * w + j:(i + p) * w + j + 4] for p in range(4)]
            G = [[sum(_M[k][p] * F[p][q] for p in range(4)) for q in range(4)] for k in range(4)]   # M F
            c = tuple(sum(G[k][q] * _M[l][q] for q in range(4)) for k in range(4) for l in range(4))  # (M F) M^T
            # a[0][0] is F[1][1] exactly (row 0 of M is (0, 1, 0, 0)): the interpolant is exact at the nodes
            self._cells[i * (len(self.east) - 1) + j] = c
        return c

    def _locate(self, x, y):
        """(i, j, t, u): the cell and the local coordinates in [0, 1] of (x, y) clamped into the grid."""
        nn, ne = len(self.north), len(self.east)
        s = (x - self.n0) / self.dn
        if s <= 0.0:
            i, t = 0, 0.0
        elif s >= nn - 1:
            i, t = nn - 2, 1.0
        else:
            i = int(s)
            if i > nn - 2:
                i = nn - 2
            t = s - i
        s = (y - self.e0) / self.de
        if s <= 0.0:
            j, u = 0, 0.0
        elif s >= ne - 1:
            j, u = ne - 2, 1.0
        else:
            j = int(s)
            if j > ne - 2:
                j = ne - 2
            u = s - j
        return i, j, t, u

    def _make_z(self):
        """z(x, y) as a closure (locals instead of attribute look-ups: it is called in every ray step)."""
        n0, dn, e0, de = self.n0, self.dn, self.e0, self.de
        last_i, last_j = len(self.north) - 2, len(self.east) - 2
        top_s, top_u = float(len(self.north) - 1), float(len(self.east) - 1)
        cells, width, coef = self._cells, len(self.east) - 1, self._coef

        def z(x, y=0.0):
            """Depth of the bottom (m, down) at north x, east y (EQUATIONS 21.3; outside: the edge, 21.5)."""
            s = (x - n0) / dn
            if s <= 0.0:
                i, t = 0, 0.0
            elif s >= top_s:
                i, t = last_i, 1.0
            else:
                i = int(s)
                if i > last_i:
                    i = last_i
                t = s - i
            s = (y - e0) / de
            if s <= 0.0:
                j, u = 0, 0.0
            elif s >= top_u:
                j, u = last_j, 1.0
            else:
                j = int(s)
                if j > last_j:
                    j = last_j
                u = s - j
            c = cells[i * width + j]
            if c is None:
                c = coef(i, j)
            (a00, a01, a02, a03, a10, a11, a12, a13, a20, a21, a22, a23, a30, a31, a32, a33) = c
            return ((a00 + u * (a01 + u * (a02 + u * a03)))
                    + t * ((a10 + u * (a11 + u * (a12 + u * a13)))
                           + t * ((a20 + u * (a21 + u * (a22 + u * a23)))
                                  + t * (a30 + u * (a31 + u * (a32 + u * a33))))))
        return z

    def gradient(self, x, y):
        """(dz/dx, dz/dy) of the interpolant (1; x north, y east); outside the grid the clamped direction's is 0."""
        nn, ne = len(self.north), len(self.east)
        i, j, t, u = self._locate(x, y)
        a = self._coef(i, j)
        sn = (x - self.n0) / self.dn
        se = (y - self.e0) / self.de
        inside_n = 0.0 < sn < nn - 1
        inside_e = 0.0 < se < ne - 1
        ck = [a[4 * k] + u * (a[4 * k + 1] + u * (a[4 * k + 2] + u * a[4 * k + 3])) for k in range(4)]
        dk = [a[4 * k + 1] + u * (2.0 * a[4 * k + 2] + 3.0 * u * a[4 * k + 3]) for k in range(4)]
        gt = ck[1] + t * (2.0 * ck[2] + 3.0 * t * ck[3])
        gu = dk[0] + t * (dk[1] + t * (dk[2] + t * dk[3]))
        return (gt / self.dn if inside_n else 0.0), (gu / self.de if inside_e else 0.0)

    def contains(self, x, y):
        """True when (x, y) lies within the grid's node rectangle."""
        return self.north[0] <= x <= self.north[-1] and self.east[0] <= y <= self.east[-1]


# --- readers -------------------------------------------------------------------------------------------
def _lines(filename):
    return text_lines(filename, GridError)


def _sign(positive, up_when_auto, filename):
    if positive not in POSITIVE:
        raise GridError(filename, 0, f"positive = {positive!r} is not one of {POSITIVE}")
    return -1.0 if (positive == "up" or (positive == "auto" and up_when_auto)) else 1.0


_ESRI_KEYS = ("ncols", "nrows", "xllcorner", "xllcenter", "yllcorner", "yllcenter", "cellsize", "dx", "dy",
              "nodata_value")


def read_esri_ascii(filename, positive="auto"):
    """Read an ESRI ASCII grid (``.asc``) as a :class:`Grid` (EQUATIONS 21.1).

    Header lines ``key value`` (any case, any order): ``ncols``, ``nrows``, ``xllcorner`` or
    ``xllcenter``, ``yllcorner`` or ``yllcenter``, ``cellsize`` (or ``dx`` and ``dy``), and optionally
    ``NODATA_value``.  Then ``nrows`` lines of ``ncols`` numbers separated by spaces (or tabs,
    commas), the first row the northernmost.  Node (cell centre) coordinates: ``xllcenter + j dx``, or
    ``xllcorner + (j + 1/2) dx``.  ``positive``: ``"auto"`` reads the values as elevations (``"up"``,
    depth = -value, the GIS convention), ``"down"`` as depths.  A NODATA cell is refused (the grid
    must be complete: fill or crop it first), naming the first one and the count.
    """
    sign = _sign(positive, True, filename)
    lines = _lines(filename)
    head = {}
    k = 0
    while k < len(lines):
        parts = lines[k].split()
        if not parts:
            k += 1
            continue
        key = parts[0].lower()
        if key[0] in "+-.0123456789":
            break
        if key not in _ESRI_KEYS:
            raise GridError(filename, k + 1, f"unknown ESRI ASCII header key {parts[0]!r}; expected "
                            "ncols, nrows, xllcorner|xllcenter, yllcorner|yllcenter, cellsize (or dx, dy), "
                            "NODATA_value")
        if len(parts) != 2:
            raise GridError(filename, k + 1, f"header line {lines[k].strip()!r} must be 'key value'")
        if key in head:
            raise GridError(filename, k + 1, f"header key {parts[0]!r} given twice")
        try:
            v = float(parts[1])
        except ValueError:
            raise GridError(filename, k + 1, f"header {parts[0]} value {parts[1]!r} is not a number") from None
        if not math.isfinite(v):
            raise GridError(filename, k + 1, f"header {parts[0]} value {parts[1]!r} is not finite")
        head[key] = (v, k + 1)
        k += 1
    for need in ("ncols", "nrows"):
        if need not in head:
            raise GridError(filename, 0, f"header has no {need}")
    dims = {}
    for key in ("ncols", "nrows"):
        v, ln = head[key]
        if v != int(v) or v < 2:
            raise GridError(filename, ln, f"{key} = {v:g} must be an integer >= 2")
        dims[key] = int(v)
    if "cellsize" in head:
        if "dx" in head or "dy" in head:
            raise GridError(filename, head["cellsize"][1], "give cellsize or dx and dy, not both")
        dx = dy = head["cellsize"][0]
        ln_d = head["cellsize"][1]
    elif "dx" in head and "dy" in head:
        dx, dy = head["dx"][0], head["dy"][0]
        ln_d = head["dx"][1]
    else:
        raise GridError(filename, 0, "header has no cellsize (or dx and dy)")
    if not (dx > 0.0 and dy > 0.0):
        raise GridError(filename, ln_d, f"cell size ({dx:g}, {dy:g}) must be > 0")
    origin = []
    for axis, d in (("x", dx), ("y", dy)):
        corner, center = head.get(f"{axis}llcorner"), head.get(f"{axis}llcenter")
        if (corner is None) == (center is None):
            raise GridError(filename, 0, f"header must give exactly one of {axis}llcorner, {axis}llcenter")
        origin.append(corner[0] + 0.5 * d if center is None else center[0])
    ncols, nrows = dims["ncols"], dims["nrows"]
    nodata = head.get("nodata_value", (None, 0))[0]
    data = []                                   # (line number, values) north first
    bad_count, first_bad = 0, None
    for ln in range(k, len(lines)):
        text = lines[ln].strip()
        if not text:
            continue
        cells = [c for c in re.split(r"[\s,;]+", text) if c]
        r = len(data)
        if r >= nrows:
            raise GridError(filename, ln + 1, f"more data rows than nrows = {nrows}")
        if len(cells) != ncols:
            raise GridError(filename, ln + 1, f"data row {r + 1} has {len(cells)} values; ncols = {ncols}")
        vals = []
        for c_i, c in enumerate(cells):
            try:
                v = float(c)
            except ValueError:
                raise GridError(filename, ln + 1, f"row {r + 1}, column {c_i + 1}: {c!r} is not a number") from None
            if nodata is not None and v == nodata:
                bad_count += 1
                if first_bad is None:
                    first_bad = (ln + 1, r + 1, c_i + 1)
            elif not math.isfinite(v):
                raise GridError(filename, ln + 1, f"row {r + 1}, column {c_i + 1}: {c!r} is not finite")
            vals.append(sign * v)
        data.append(vals)
    if len(data) != nrows:
        raise GridError(filename, 0, f"holds {len(data)} data rows; nrows = {nrows}")
    if bad_count:
        ln, r, c = first_bad
        raise GridError(filename, ln, f"row {r}, column {c} is NODATA ({nodata:g}); {bad_count} NODATA cell(s) "
                        "in all: the grid must be complete (fill or crop it)")
    # file x (easting) -> plant y (east); file y (northing) -> plant x (north); rows north to south
    east = [origin[0] + j * dx for j in range(ncols)]
    north = [origin[1] + i * dy for i in range(nrows)]
    return Grid(north, east, data[::-1], name=filename)


def _split(line):
    """Cells of an XYZ line: split at commas, semicolons or tabs where there are any, else at spaces."""
    if any(s in line for s in ",;\t"):
        return [c.strip() for c in re.split(r"[,;\t]", line)]
    return line.split()


def _xyz_spacing(cs):
    """The node spacing of sorted distinct coordinates ``cs`` that may be rounded (EQUATIONS 21.1).

    First estimate: the most common difference of neighbouring coordinates, differences within
    :data:`SPACING_RTOL` of each other counted as one (the smallest of a tie), so that a gap a whole number
    of spacings wide is missing nodes, not the spacing.  Then the spacing over the whole axis: the span
    divided by the whole number of estimated spacings it holds, so that the rounding of one difference is not
    multiplied along the axis.
    """
    diffs = sorted(b - a for a, b in zip(cs, cs[1:]))
    best, best_n, k = diffs[0], 0, 0
    while k < len(diffs):
        j = k
        while j + 1 < len(diffs) and diffs[j + 1] - diffs[k] <= SPACING_RTOL * diffs[k]:
            j += 1
        if j - k + 1 > best_n:
            best, best_n = sum(diffs[k:j + 1]) / (j - k + 1), j - k + 1
        k = j + 1
    steps = round((cs[-1] - cs[0]) / best)
    return (cs[-1] - cs[0]) / steps


def read_xyz(filename, positive="auto"):
    """Read XYZ text (``.xyz``) of a complete regular grid as a :class:`Grid` (EQUATIONS 21.1).

    One node a line: easting, northing (m) and depth or elevation, separated by commas, semicolons,
    tabs or spaces, in any order of the nodes.  ``#`` lines and blank lines are ignored.  The first
    other line may be a header: names with or without a metre unit as for profiles (``x_m``,
    ``northing (m)``, ``depth [m]``), easting one of :data:`EAST_NAMES`, northing one of
    :data:`NORTH_NAMES`, the value a depth (depth, z) or an elevation (elevation, elev, height); other
    columns are ignored.  Without a header the first three columns.  ``positive``: ``"auto"`` is up for
    a column named as an elevation, else down.  The nodes must fill a regular grid (even spacing in
    each direction, every node once): an off-spacing coordinate, a repeated node or a missing one is
    refused, naming the line or the missing node.  Rounded coordinates are accepted: a coordinate within
    :data:`SPACING_RTOL` (1 %) of the spacing from a node of the regular grid is that node (snapped onto it),
    the spacing being the span of the axis over the whole number of spacings it holds (:func:`_xyz_spacing`).
    """
    lines = _lines(filename)
    ie, inn, iv = 0, 1, 2
    up = False
    pts = []                                  # (easting, northing, value, line number)
    for lineno, cells, first, parsed in table_rows(lines, _split):
        if first:
            if parsed is not None:
                names = [n for n, _ in parsed]
                ie = next((i for i, n in enumerate(names) if n in EAST_NAMES), None)
                inn = next((i for i, n in enumerate(names) if n in NORTH_NAMES), None)
                iv = next((i for i, n in enumerate(names) if n in DEPTH_NAMES + ELEVATION_NAMES), None)
                if ie is None or inn is None or iv is None:
                    raise GridError(filename, lineno,
                                    f"header {cells!r} must name an easting ({', '.join(EAST_NAMES)}), a northing "
                                    f"({', '.join(NORTH_NAMES)}) and a depth ({', '.join(DEPTH_NAMES)}) or "
                                    f"elevation ({', '.join(ELEVATION_NAMES)}) column")
                for i in (ie, inn, iv):
                    if parsed[i][1] not in ("", "m"):
                        raise GridError(filename, lineno, f"column {cells[i]!r} is in {parsed[i][1]!r}; easting, "
                                        "northing and depth must be in metres (m) (convert degrees with "
                                        "auvbf grid)")
                up = names[iv] in ELEVATION_NAMES
                continue
        need = max(ie, inn, iv) + 1
        if len(cells) < need:
            raise GridError(filename, lineno, f"expected at least {need} columns, got {len(cells)}")
        vals = []
        for col, label in ((ie, "easting"), (inn, "northing"), (iv, "depth")):
            try:
                v = float(cells[col])
            except ValueError:
                raise GridError(filename, lineno, f"{label} cell {cells[col]!r} is not a number") from None
            if not math.isfinite(v):
                raise GridError(filename, lineno, f"{label} cell {cells[col]!r} is not finite")
            vals.append(v)
        pts.append((vals[0], vals[1], vals[2], lineno))
    sign = _sign(positive, up, filename)
    if len(pts) < 4:
        raise GridError(filename, 0, f"holds {len(pts)} node(s); a grid needs at least 2 x 2")
    axes = []
    for k, what in ((0, "easting"), (1, "northing")):
        first_line = {}
        for p in pts:
            first_line.setdefault(p[k], p[3])
        cs = sorted(first_line)
        if len(cs) < 2:
            raise GridError(filename, 0, f"all nodes have the same {what} {cs[0]!r}; a grid needs 2 or more")
        d = _xyz_spacing(cs)
        index = {}
        for c in cs:
            m = (c - cs[0]) / d
            if abs(m - round(m)) > SPACING_RTOL:
                raise GridError(filename, first_line[c], f"{what} {c!r} is not on the regular spacing {d:.9g} m "
                                f"from {cs[0]!r}: {abs(m - round(m)) * d:.3g} m off a node, more than "
                                f"{SPACING_RTOL:.0%} of the spacing (an irregular grid: resample it to a regular one)")
            index[c] = int(round(m))           # snapped onto the node (a rounded coordinate)
        count = index[cs[-1]] + 1
        axes.append((cs[0], d, count, index))
    (e0, de, ne, ei), (n0, dn, nn, ni) = axes
    seen = {}
    for e, n, v, ln in pts:
        key = (ni[n], ei[e])
        if key in seen:
            raise GridError(filename, ln, f"node (easting {e!r}, northing {n!r}) given again (first on line "
                            f"{seen[key][1]})")
        seen[key] = (sign * v, ln)
    if len(seen) != ne * nn:
        missing = [(i, j) for i in range(nn) for j in range(ne) if (i, j) not in seen]
        i, j = missing[0]
        raise GridError(filename, 0, f"incomplete grid: node (easting {e0 + j * de:g}, northing {n0 + i * dn:g}) "
                        f"is missing, {len(missing)} of the {ne} x {nn} nodes in all")
    rows = [[seen[(i, j)][0] for j in range(ne)] for i in range(nn)]
    return Grid([n0 + i * dn for i in range(nn)], [e0 + j * de for j in range(ne)], rows, name=filename)


#: Grids already read, keyed by file, convention and the file's size and modification time.
_CACHE = {}


def read_grid(filename, positive="auto"):
    """The :class:`Grid` of a ``.asc`` (ESRI ASCII) or ``.xyz`` (XYZ text) file (EQUATIONS 21.1, 21.2).

    Read once per (file, size, modification time, ``positive``); raises :class:`GridError` naming the
    file (and the line or cell) for an unknown extension, a missing or broken file.
    """
    ext = os.path.splitext(str(filename))[1].lower()
    if ext not in GRID_EXTENSIONS:
        raise GridError(filename, 0, f"unknown grid extension {ext!r}: a grid file is .asc (ESRI ASCII grid) "
                        "or .xyz (easting, northing, depth text)")
    if positive not in POSITIVE:
        raise GridError(filename, 0, f"positive = {positive!r} is not one of {POSITIVE}")
    try:
        st = os.stat(filename)
        stamp = (st.st_size, st.st_mtime_ns)
    except OSError:
        stamp = None
    key = (str(filename), positive, stamp)
    g = _CACHE.get(key) if stamp is not None else None
    if g is None:
        reader = read_esri_ascii if ext == ".asc" else read_xyz
        try:
            g = reader(filename, positive)
        except GridError:
            raise
        except ValueError as exc:                 # the Grid's own checks (spacing, size)
            raise GridError(filename, 0, str(exc).split(": ", 1)[-1]) from None
        if len(_CACHE) > 16:
            _CACHE.clear()
        _CACHE[key] = g
    return g


def bottom_positive_param():
    """The plants' ``bottom_positive`` field: the vertical convention of a profile or a grid file (EQUATIONS 15.2, 21.2)."""
    return param("auto", "", "Vertical convention of the bottom file: 'down' (depth), 'up' (elevation, depth = "
                 "-value) or 'auto' (a profile or an .xyz grid: up for a column named elevation/elev/height, else "
                 "down; an .asc ESRI ASCII grid, which names nothing: up, the GIS convention).",
                 "EQUATIONS 15.2, 21.2", kind="string")
