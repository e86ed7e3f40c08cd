"""Forward-mode automatic differentiation with two directions (standard library only).

``Dual(v, a, b)`` carries a value ``v`` and its directional derivatives ``a``
and ``b`` along two tangent directions.  The controller uses it to get the
exact time derivative of the desired pitch rate q_d along the known vector
field (direction a) and its sensitivity to the surge error (direction b):
ERRATA E9, docs/EQUATIONS.md section 5.4.  Only the operations the law needs
are defined; each is exact (no finite differences).

``DualB(v, b)`` is a Dual without its direction ``a``: the same operations on ``v`` and ``b``, in the same
order, so its ``v`` and ``b`` are a Dual's bit for bit (no field of a Dual's result depends on another
direction's field).  The sampled design (docs/EQUATIONS.md 14) needs no time derivative of q_d, only the
values and the sensitivity to u: it runs the same kinematic design on DualB numbers, one direction less.
"""
import math

__all__ = ["Dual", "DualB", "sin", "cos", "atan", "atan2", "sqrt", "sinc", "value", "div"]


_new = object.__new__
_sin, _cos, _sqrt, _atan = math.sin, math.cos, math.sqrt, math.atan


class Dual:
    """``Dual(v, a, b)``: a value and its derivatives along two directions.

    The operations build their results with ``object.__new__`` and the three slots set in place (no call of
    ``__init__``), the operands' fields read once each: the same floating-point operations in the same order
    as the plain formulas in each method's comment, so the same values bit for bit.
    """

    __slots__ = ("v", "a", "b")

    def __init__(self, v, a=0.0, b=0.0):
        self.v = v
        self.a = a
        self.b = b

    def __repr__(self):
        return f"Dual({self.v!r}, {self.a!r}, {self.b!r})"

    def __add__(self, o):
        # Dual(v + o.v, a + o.a, b + o.b); with a number Dual(v + o, a, b)
        r = _new(Dual)
        if isinstance(o, Dual):
            r.v = self.v + o.v
            r.a = self.a + o.a
            r.b = self.b + o.b
        else:
            r.v = self.v + o
            r.a = self.a
            r.b = self.b
        return r

    def __radd__(self, o):
        # o + Dual, o a number (a Dual on the left calls __add__): Dual(v + o, a, b) as in __add__ (addition
        # commutes exactly)
        r = _new(Dual)
        r.v = self.v + o
        r.a = self.a
        r.b = self.b
        return r

    def __sub__(self, o):
        # Dual(v - o.v, a - o.a, b - o.b); with a number Dual(v - o, a, b)
        r = _new(Dual)
        if isinstance(o, Dual):
            r.v = self.v - o.v
            r.a = self.a - o.a
            r.b = self.b - o.b
        else:
            r.v = self.v - o
            r.a = self.a
            r.b = self.b
        return r

    def __rsub__(self, o):
        # Dual(o - v, -a, -b)
        r = _new(Dual)
        r.v = o - self.v
        r.a = -self.a
        r.b = -self.b
        return r

    def __neg__(self):
        r = _new(Dual)
        r.v = -self.v
        r.a = -self.a
        r.b = -self.b
        return r

    def __mul__(self, o):
        # Dual(v o.v, a o.v + v o.a, b o.v + v o.b); with a number Dual(v o, a o, b o)
        r = _new(Dual)
        if isinstance(o, Dual):
            v, ov = self.v, o.v
            r.v = v * ov
            r.a = self.a * ov + v * o.a
            r.b = self.b * ov + v * o.b
        else:
            r.v = self.v * o
            r.a = self.a * o
            r.b = self.b * o
        return r

    def __rmul__(self, o):
        # o Dual, o a number (a Dual on the left calls __mul__): Dual(v o, a o, b o) as in __mul__ (multiplication
        # commutes exactly)
        r = _new(Dual)
        r.v = self.v * o
        r.a = self.a * o
        r.b = self.b * o
        return r

    def __truediv__(self, o):
        # inv = 1 / o.v, q = v inv: Dual(q, (a - q o.a) inv, (b - q o.b) inv); with a number inv = 1 / o,
        # Dual(v inv, a inv, b inv)
        r = _new(Dual)
        if isinstance(o, Dual):
            inv = 1.0 / o.v
            q = self.v * inv
            r.v = q
            r.a = (self.a - q * o.a) * inv
            r.b = (self.b - q * o.b) * inv
        else:
            inv = 1.0 / o
            r.v = self.v * inv
            r.a = self.a * inv
            r.b = self.b * inv
        return r

    def __rtruediv__(self, o):
        # inv = 1 / v, q = o inv: Dual(q, -q a inv, -q b inv)
        inv = 1.0 / self.v
        q = o * inv
        r = _new(Dual)
        r.v = q
        r.a = -q * self.a * inv
        r.b = -q * self.b * inv
        return r

    def __abs__(self):
        # d|x| = sign(x) dx; at x == 0 the one-sided derivative 0 is used, which is
        # exact for every product x*|x| the model contains (C1 there).
        if self.v > 0.0:
            return Dual(self.v, self.a, self.b)
        if self.v < 0.0:
            return Dual(-self.v, -self.a, -self.b)
        return Dual(0.0, 0.0, 0.0)

    def __lt__(self, o):
        return self.v < (o.v if isinstance(o, Dual) else o)

    def __gt__(self, o):
        return self.v > (o.v if isinstance(o, Dual) else o)


class DualB:
    """``DualB(v, b)``: a value and its derivative along direction b alone (a :class:`Dual` without ``a``).

    Each operation is :class:`Dual`'s with the ``a`` lines left out: ``v`` and ``b`` formed by the same
    floating-point operations in the same order, so they are the same bits as a Dual's.
    """

    __slots__ = ("v", "b")

    def __init__(self, v, b=0.0):
        self.v = v
        self.b = b

    def __repr__(self):
        return f"DualB({self.v!r}, {self.b!r})"

    def __add__(self, o):
        r = _new(DualB)
        if isinstance(o, DualB):
            r.v = self.v + o.v
            r.b = self.b + o.b
        else:
            r.v = self.v + o
            r.b = self.b
        return r

    def __radd__(self, o):
        r = _new(DualB)
        r.v = self.v + o
        r.b = self.b
        return r

    def __sub__(self, o):
        r = _new(DualB)
        if isinstance(o, DualB):
            r.v = self.v - o.v
            r.b = self.b - o.b
        else:
            r.v = self.v - o
            r.b = self.b
        return r

    def __rsub__(self, o):
        r = _new(DualB)
        r.v = o - self.v
        r.b = -self.b
        return r

    def __neg__(self):
        r = _new(DualB)
        r.v = -self.v
        r.b = -self.b
        return r

    def __mul__(self, o):
        r = _new(DualB)
        if isinstance(o, DualB):
            v, ov = self.v, o.v
            r.v = v * ov
            r.b = self.b * ov + v * o.b
        else:
            r.v = self.v * o
            r.b = self.b * o
        return r

    def __rmul__(self, o):
        r = _new(DualB)
        r.v = self.v * o
        r.b = self.b * o
        return r

    def __truediv__(self, o):
        r = _new(DualB)
        if isinstance(o, DualB):
            inv = 1.0 / o.v
            q = self.v * inv
            r.v = q
            r.b = (self.b - q * o.b) * inv
        else:
            inv = 1.0 / o
            r.v = self.v * inv
            r.b = self.b * inv
        return r

    def __rtruediv__(self, o):
        inv = 1.0 / self.v
        q = o * inv
        r = _new(DualB)
        r.v = q
        r.b = -q * self.b * inv
        return r

    def __abs__(self):
        if self.v > 0.0:
            return DualB(self.v, self.b)
        if self.v < 0.0:
            return DualB(-self.v, -self.b)
        return DualB(0.0, 0.0)

    def __lt__(self, o):
        return self.v < (o.v if isinstance(o, DualB) else o)

    def __gt__(self, o):
        return self.v > (o.v if isinstance(o, DualB) else o)


def value(x):
    """The real part of a Dual or a DualB, or x itself."""
    return x.v if isinstance(x, (Dual, DualB)) else x


def div(x, y):
    """x / y as a Dual divides: on two floats x * (1 / y), the value a Dual's division forms (Dual and DualB
    divide by their reciprocal), so a formula written with div gives the same value bit for bit on floats as
    on duals; with a dual on either side, the dual's own division."""
    if isinstance(x, float) and isinstance(y, float):
        return x * (1.0 / y)
    return x / y


def sin(x):
    if isinstance(x, float):
        return _sin(x)
    if isinstance(x, DualB):
        v = x.v
        c = _cos(v)
        r = _new(DualB)
        r.v = _sin(v)
        r.b = c * x.b
        return r
    if isinstance(x, Dual):
        v = x.v
        c = _cos(v)
        r = _new(Dual)
        r.v = _sin(v)
        r.a = c * x.a
        r.b = c * x.b
        return r
    return _sin(x)


def cos(x):
    if isinstance(x, float):
        return _cos(x)
    if isinstance(x, DualB):
        v = x.v
        s = -_sin(v)
        r = _new(DualB)
        r.v = _cos(v)
        r.b = s * x.b
        return r
    if isinstance(x, Dual):
        v = x.v
        s = -_sin(v)
        r = _new(Dual)
        r.v = _cos(v)
        r.a = s * x.a
        r.b = s * x.b
        return r
    return _cos(x)


def sqrt(x):
    if isinstance(x, float):
        return _sqrt(x)
    if isinstance(x, DualB):
        rv = _sqrt(x.v)
        k = 0.5 / rv
        r = _new(DualB)
        r.v = rv
        r.b = k * x.b
        return r
    if isinstance(x, Dual):
        rv = _sqrt(x.v)
        k = 0.5 / rv
        r = _new(Dual)
        r.v = rv
        r.a = k * x.a
        r.b = k * x.b
        return r
    return _sqrt(x)


def atan(x):
    if isinstance(x, float):
        return _atan(x)
    if isinstance(x, DualB):
        v = x.v
        k = 1.0 / (1.0 + v * v)
        r = _new(DualB)
        r.v = _atan(v)
        r.b = k * x.b
        return r
    if isinstance(x, Dual):
        v = x.v
        k = 1.0 / (1.0 + v * v)
        r = _new(Dual)
        r.v = _atan(v)
        r.a = k * x.a
        r.b = k * x.b
        return r
    return _atan(x)


def atan2(y, x):
    """Two-argument arctangent; derivative (x dy - y dx) / (x^2 + y^2)."""
    if isinstance(y, Dual) or isinstance(x, Dual):
        y = y if isinstance(y, Dual) else Dual(y)
        x = x if isinstance(x, Dual) else Dual(x)
        r2 = x.v * x.v + y.v * y.v
        return Dual(math.atan2(y.v, x.v), (x.v * y.a - y.v * x.a) / r2, (x.v * y.b - y.v * x.b) / r2)
    if isinstance(y, DualB) or isinstance(x, DualB):
        y = y if isinstance(y, DualB) else DualB(y)
        x = x if isinstance(x, DualB) else DualB(x)
        r2 = x.v * x.v + y.v * y.v
        return DualB(math.atan2(y.v, x.v), (x.v * y.b - y.v * x.b) / r2)
    return math.atan2(y, x)


_SINC_SERIES = 1e-3


def sinc(x, divide=None):
    """sin(x)/x with sinc(0) = 1, smooth through 0 (Taylor series for |x| < 1e-3).

    Used for the divided difference of ERRATA E6: (sin a - sin b)/(a - b)
    = cos((a+b)/2) sinc((a-b)/2), which is finite as a -> b.  ``divide`` (None: ``/``) forms sin(x)/x: with
    :func:`div` a float gives the value a dual gives.
    """
    xv = value(x)
    if abs(xv) >= _SINC_SERIES:
        return sin(x) / x if divide is None else divide(sin(x), x)
    x2 = x * x
    return 1.0 - x2 * (1.0 / 6.0) + x2 * x2 * (1.0 / 120.0)
