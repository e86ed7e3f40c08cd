"""Forward-mode automatic differentiation with two directions (standard library only).

``Dual(v, a, b)`` carries a value ``v`` and its directional derivatives ``a``
and ``b`` along two tangent directions.  The controller uses it to get the
exact time derivative of the desired pitch rate q_d along the known vector
field (direction a) and its sensitivity to the surge error (direction b):
ERRATA E9, docs/EQUATIONS.md section 5.4.  Only the operations the law needs
are defined; each is exact (no finite differences).
"""
import math

__all__ = ["Dual", "sin", "cos", "atan", "atan2", "sqrt", "sinc", "value"]


class Dual:
    __slots__ = ("v", "a", "b")

    def __init__(self, v, a=0.0, b=0.0):
        self.v = v
        self.a = a
        self.b = b

    def __repr__(self):
        return f"Dual({self.v!r}, {self.a!r}, {self.b!r})"

    def __add__(self, o):
        if isinstance(o, Dual):
            return Dual(self.v + o.v, self.a + o.a, self.b + o.b)
        return Dual(self.v + o, self.a, self.b)

    __radd__ = __add__

    def __sub__(self, o):
        if isinstance(o, Dual):
            return Dual(self.v - o.v, self.a - o.a, self.b - o.b)
        return Dual(self.v - o, self.a, self.b)

    def __rsub__(self, o):
        return Dual(o - self.v, -self.a, -self.b)

    def __neg__(self):
        return Dual(-self.v, -self.a, -self.b)

    def __mul__(self, o):
        if isinstance(o, Dual):
            return Dual(self.v * o.v, self.a * o.v + self.v * o.a, self.b * o.v + self.v * o.b)
        return Dual(self.v * o, self.a * o, self.b * o)

    __rmul__ = __mul__

    def __truediv__(self, o):
        if isinstance(o, Dual):
            inv = 1.0 / o.v
            q = self.v * inv
            return Dual(q, (self.a - q * o.a) * inv, (self.b - q * o.b) * inv)
        inv = 1.0 / o
        return Dual(self.v * inv, self.a * inv, self.b * inv)

    def __rtruediv__(self, o):
        inv = 1.0 / self.v
        q = o * inv
        return Dual(q, -q * self.a * inv, -q * self.b * inv)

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


def value(x):
    """The real part of a Dual, or x itself."""
    return x.v if isinstance(x, Dual) else x


def sin(x):
    if isinstance(x, Dual):
        c = math.cos(x.v)
        return Dual(math.sin(x.v), c * x.a, c * x.b)
    return math.sin(x)


def cos(x):
    if isinstance(x, Dual):
        s = -math.sin(x.v)
        return Dual(math.cos(x.v), s * x.a, s * x.b)
    return math.cos(x)


def sqrt(x):
    if isinstance(x, Dual):
        r = math.sqrt(x.v)
        k = 0.5 / r
        return Dual(r, k * x.a, k * x.b)
    return math.sqrt(x)


def atan(x):
    if isinstance(x, Dual):
        k = 1.0 / (1.0 + x.v * x.v)
        return Dual(math.atan(x.v), k * x.a, k * x.b)
    return math.atan(x)


def atan2(y, x):
    """Two-argument arctangent; derivative (x dy - y dx) / (x^2 + y^2)."""
    if isinstance(y, Dual) or isinstance(x, Dual):
        y = y if isinstance(y, Dual) else Dual(y)
        x = x if isinstance(x, Dual) else Dual(x)
        r2 = x.v * x.v + y.v * y.v
        return Dual(math.atan2(y.v, x.v), (x.v * y.a - y.v * x.a) / r2, (x.v * y.b - y.v * x.b) / r2)
    return math.atan2(y, x)


_SINC_SERIES = 1e-3


def sinc(x):
    """sin(x)/x with sinc(0) = 1, smooth through 0 (Taylor series for |x| < 1e-3).

    Used for the divided difference of ERRATA E6: (sin a - sin b)/(a - b)
    = cos((a+b)/2) sinc((a-b)/2), which is finite as a -> b.
    """
    xv = value(x)
    if abs(xv) >= _SINC_SERIES:
        return sin(x) / x
    x2 = x * x
    return 1.0 - x2 * (1.0 / 6.0) + x2 * x2 * (1.0 / 120.0)
