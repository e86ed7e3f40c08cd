"""Forward-mode AD with two directions (auvcore.dual) against central differences.

Every derivative carried by a Dual is compared with a central finite difference
of an independent float implementation (``math``/``numpy``), in both tangent
directions at once: the inputs are seeded with two unrelated direction vectors,
so ``result.a`` and ``result.b`` are two different directional derivatives.

Tolerances: central difference with step H = 1e-5 has truncation error
~H^2 |f'''| / 6 ~ 2e-11 |f'''| and rounding error ~1e-16 |f| / H ~ 1e-11 |f| for
the O(1) functions and points used here, so FD_TOL (rtol 1e-8, atol 1e-9) has a
margin of about 100 and still catches any wrong derivative formula.
"""
import math

import numpy as np
import pytest

from auvcore import dual
from auvcore.dual import Dual

H = 1e-5
FD_TOL = dict(rtol=1e-8, atol=1e-9)

# Two tangent directions for the two inputs x and y of a binary operation.
SEED_X = (1.0, 0.3)    # (a, b) seed of x
SEED_Y = (-0.7, 2.0)   # (a, b) seed of y


def central(f, x):
    return (f(x + H) - f(x - H)) / (2.0 * H)


def directional_fd(f, x, y):
    """(d f)_a and (d f)_b by central differences, with the seeds SEED_X and SEED_Y."""
    fx = central(lambda t: f(t, y), x)
    fy = central(lambda t: f(x, t), y)
    return (fx * SEED_X[0] + fy * SEED_Y[0], fx * SEED_X[1] + fy * SEED_Y[1])


def seeded(x, y):
    return Dual(x, *SEED_X), Dual(y, *SEED_Y)


def sinc_ref(x):
    """Independent sin(x)/x: numpy's normalised sinc, sin(pi t)/(pi t) at t = x/pi (1 at 0)."""
    return float(np.sinc(x / np.pi))


# --------------------------------------------------------------------------- arithmetic
BINARY = {
    "add": lambda x, y: x + y,
    "sub": lambda x, y: x - y,
    "mul": lambda x, y: x * y,
    "div": lambda x, y: x / y,
    "rdiv_expr": lambda x, y: y / x,
    "poly": lambda x, y: 3.0 * x * x * y - 2.0 * y + 1.5,
    "neg": lambda x, y: -(x * y),
}


@pytest.mark.parametrize("op", sorted(BINARY))
@pytest.mark.parametrize("x, y", [(1.3, -0.4), (-2.0, 0.7), (0.25, 5.0)])
def test_binary_ops_dual_dual(op, x, y):
    f = BINARY[op]
    X, Y = seeded(x, y)
    r = f(X, Y)
    assert r.v == pytest.approx(f(x, y), rel=1e-15, abs=1e-15)   # value part is plain float arithmetic
    np.testing.assert_allclose((r.a, r.b), directional_fd(f, x, y), **FD_TOL)


MIXED = {
    # Dual op float and float op Dual: the float is a constant, only x is seeded.
    "dual+c": (lambda x: x + 2.5, lambda x: 1.0),
    "c+dual": (lambda x: 2.5 + x, lambda x: 1.0),
    "dual-c": (lambda x: x - 2.5, lambda x: 1.0),
    "c-dual": (lambda x: 2.5 - x, lambda x: -1.0),
    "dual*c": (lambda x: x * 2.5, lambda x: 2.5),
    "c*dual": (lambda x: 2.5 * x, lambda x: 2.5),
    "dual/c": (lambda x: x / 2.5, lambda x: 0.4),
    "c/dual": (lambda x: 2.5 / x, lambda x: -2.5 / (x * x)),   # division the other way
}


@pytest.mark.parametrize("op", sorted(MIXED))
@pytest.mark.parametrize("x", [-1.7, 0.4, 3.0])
def test_mixed_ops_with_float_constants(op, x):
    f, exact_derivative = MIXED[op]
    r = f(Dual(x, *SEED_X))
    assert isinstance(r, Dual)
    d = central(f, x)
    np.testing.assert_allclose((r.a, r.b), (d * SEED_X[0], d * SEED_X[1]), **FD_TOL)
    # the hand derivative too (exact up to rounding)
    np.testing.assert_allclose((r.a, r.b), (exact_derivative(x) * SEED_X[0], exact_derivative(x) * SEED_X[1]),
                               rtol=1e-14, atol=0.0)


def test_division_both_ways_value_and_derivatives():
    # x = 2 (seed a=1, b=0.3), y = 4 (seed a=-0.7, b=2):
    # x/y = 0.5 ; d(x/y) = dx/y - x dy/y^2 : a = 1/4 + 2*0.7/16 = 0.3375 ; b = 0.3/4 - 2*2/16 = -0.175
    r = Dual(2.0, *SEED_X) / Dual(4.0, *SEED_Y)
    np.testing.assert_allclose((r.v, r.a, r.b), (0.5, 0.3375, -0.175), rtol=1e-15, atol=1e-16)
    # y/x = 2 ; d(y/x) = dy/x - y dx/x^2 : a = -0.7/2 - 4/4 = -1.35 ; b = 2/2 - 4*0.3/4 = 0.7
    r = Dual(4.0, *SEED_Y) / Dual(2.0, *SEED_X)
    np.testing.assert_allclose((r.v, r.a, r.b), (2.0, -1.35, 0.7), rtol=1e-15, atol=1e-16)
    # 1/x at x = 2: value 0.5, derivative -1/4 times the seed
    r = 1.0 / Dual(2.0, *SEED_X)
    np.testing.assert_allclose((r.v, r.a, r.b), (0.5, -0.25, -0.075), rtol=1e-15, atol=1e-16)


# --------------------------------------------------------------------------- functions
UNARY = [
    # (name, dual function, independent float reference, points)
    ("sin", dual.sin, math.sin, [-2.0, 0.0, 0.3, 5.0]),
    ("cos", dual.cos, math.cos, [-2.0, 0.0, 0.3, 5.0]),
    ("atan", dual.atan, math.atan, [-3.0, 0.0, 0.5, 40.0]),
    ("sqrt", dual.sqrt, math.sqrt, [0.1, 0.5, 2.0, 100.0]),   # (at 0.1 |f'''| = 119: FD error 2e-9)
    ("abs", abs, abs, [-1.5, -1e-3, 2e-3, 2.0]),
    # sinc near 0 (Taylor branch, |x| < 1e-3), at and beyond the switch, and far from 0
    ("sinc", dual.sinc, sinc_ref, [0.0, 1e-4, -5e-4, 9.99e-4, 1e-3, -1e-3, 1.001e-3, 0.1, 2.0, -7.0, 30.0]),
]
UNARY_CASES = [(name, f, ref, x) for name, f, ref, xs in UNARY for x in xs]


@pytest.mark.parametrize("name, f, ref, x", UNARY_CASES, ids=[f"{c[0]}({c[3]})" for c in UNARY_CASES])
def test_unary_functions_against_central_differences(name, f, ref, x):
    r = f(Dual(x, *SEED_X))
    # values agree with the independent implementation to rounding (sinc's series branch is
    # exact to x^6/5040 < 2e-22 there)
    np.testing.assert_allclose(r.v, ref(x), rtol=1e-15, atol=1e-16)
    d = central(ref, x)
    np.testing.assert_allclose((r.a, r.b), (d * SEED_X[0], d * SEED_X[1]), **FD_TOL)


@pytest.mark.parametrize("f, ref, x", [(dual.sin, math.sin, 0.7), (dual.cos, math.cos, 0.7),
                                       (dual.atan, math.atan, 0.7), (dual.sqrt, math.sqrt, 0.7),
                                       (dual.sinc, sinc_ref, 0.7), (dual.sinc, sinc_ref, 0.0)])
def test_functions_pass_floats_through(f, ref, x):
    r = f(x)
    assert isinstance(r, float)
    assert r == pytest.approx(ref(x), rel=1e-15)


def test_sinc_series_branch_has_the_taylor_derivative():
    # d/dx sin(x)/x = -x/3 + x^3/30 - ... ; at x = 5e-4: -1.6666666667e-4 + 4.2e-12
    x = 5e-4
    r = dual.sinc(Dual(x, 1.0, 0.0))
    np.testing.assert_allclose(r.a, -x / 3.0 + x ** 3 / 30.0, rtol=1e-14, atol=0.0)
    # at 0 exactly: value 1, derivative 0
    r = dual.sinc(Dual(0.0, 1.0, -2.0))
    assert (r.v, r.a, r.b) == (1.0, 0.0, 0.0)


@pytest.mark.parametrize("x0", [1e-3, -1e-3])
def test_sinc_is_continuous_across_the_series_switch(x0):
    inside = math.nextafter(x0, 0.0)   # the largest |x| that still takes the Taylor branch
    a = dual.sinc(Dual(inside, 1.0, 0.5))
    b = dual.sinc(Dual(x0, 1.0, 0.5))
    # value: series error x^6/5040 = 2e-22 and sin(x)/x rounding 1e-16: equal to an ulp
    assert abs(a.v - b.v) <= 2.3e-16
    # derivative: the sin(x)/x side computes (cos x - sin(x)/x)/x, which cancels to ~2 eps / x
    # = 2e-13 absolute (measured 3.8e-14) on a derivative of -x/3 = -3.3e-4; 1e-12 is a 3e-9
    # relative jump, far below any real discontinuity of the branch switch.
    np.testing.assert_allclose((a.a, a.b), (b.a, b.b), rtol=0.0, atol=1e-12)


def test_divided_difference_identity_used_by_the_law():
    # (sin a - sin b)/(a - b) = cos((a+b)/2) sinc((a-b)/2)  (ERRATA E6), far from and near a == b
    for a, b in [(1.2, -0.3), (0.5, 0.5 + 1e-9), (-2.0, 1.0)]:
        lhs = (math.sin(a) - math.sin(b)) / (a - b)
        rhs = math.cos(0.5 * (a + b)) * dual.sinc(0.5 * (a - b))
        # near a == b the left side itself loses ~1e-16/1e-9 = 1e-7 to cancellation
        np.testing.assert_allclose(rhs, lhs, rtol=1e-6 if abs(a - b) < 1e-6 else 1e-14)
    # and at a == b exactly the right side is cos(a): no 0/0
    assert dual.sinc(0.0) * math.cos(0.5) == math.cos(0.5)


# --------------------------------------------------------------------------- atan2
@pytest.mark.parametrize("y, x", [(1.0, 2.0), (1.0, -2.0), (-1.0, -2.0), (-1.0, 2.0),
                                  (0.5, 0.0), (-0.5, 0.0), (3.0, 1e-3), (0.0, 1.0)])
def test_atan2_both_arguments_all_quadrants(y, x):
    Y, X = seeded(y, x)      # y carries SEED_X, x carries SEED_Y
    r = dual.atan2(Y, X)
    assert r.v == math.atan2(y, x)
    np.testing.assert_allclose((r.a, r.b), directional_fd(math.atan2, y, x), **FD_TOL)


@pytest.mark.parametrize("y, x", [(1.0, 2.0), (-1.0, -2.0), (0.4, 0.0)])
def test_atan2_with_one_float_argument(y, x):
    r = dual.atan2(Dual(y, *SEED_X), x)            # only y varies
    d = central(lambda t: math.atan2(t, x), y)
    np.testing.assert_allclose((r.a, r.b), (d * SEED_X[0], d * SEED_X[1]), **FD_TOL)
    r = dual.atan2(y, Dual(x, *SEED_X))            # only x varies
    d = central(lambda t: math.atan2(y, t), x)
    np.testing.assert_allclose((r.a, r.b), (d * SEED_X[0], d * SEED_X[1]), **FD_TOL)
    assert dual.atan2(y, x) == math.atan2(y, x)


# --------------------------------------------------------------------------- abs, comparisons
def test_abs_at_zero_uses_zero_derivative_exact_for_x_abs_x():
    r = abs(Dual(0.0, 1.0, -3.0))
    assert (r.v, r.a, r.b) == (0.0, 0.0, 0.0)
    # x|x| is C1 with derivative 2|x| = 0 at 0: the Dual gives exactly that.  The central
    # difference is (H^2 - (-H^2))/(2H) = H: O(H), not O(H^2), because x|x| is not C2 at 0.
    r = (lambda t: t * abs(t))(Dual(0.0, 1.0, 1.0))
    fd = central(lambda t: t * abs(t), 0.0)
    assert (r.a, r.b) == (0.0, 0.0)
    np.testing.assert_allclose(fd, H, rtol=1e-10)


@pytest.mark.parametrize("x", [-2.0, -1e-12, 1e-12, 3.0])
def test_abs_derivative_is_sign(x):
    r = abs(Dual(x, 1.0, 0.5))
    assert (r.v, r.a, r.b) == (abs(x), math.copysign(1.0, x), math.copysign(0.5, x))


def test_comparisons_and_value():
    assert Dual(1.0, 5.0) < 2.0 and Dual(1.0) < Dual(2.0, -9.0)
    assert Dual(3.0) > 2.0 and Dual(3.0) > Dual(-1.0, 100.0)
    assert not (Dual(2.0) < 2.0) and not (Dual(2.0) > 2.0)
    assert dual.value(Dual(1.25, 3.0, 4.0)) == 1.25
    assert dual.value(1.25) == 1.25


def test_composite_chain_rule():
    """A chain of the operations the law uses, against central differences of a float twin."""
    def f(x, y, m):
        return m.atan2(m.sin(x) * y, m.sqrt(x * x + y * y)) / (1.0 + abs(y)) + m.atan(x - y) * m.cos(y) \
            + m.sinc(0.5 * (x - 1.0))

    class F:           # float twin built only from math/numpy
        sin, cos, atan, sqrt, atan2 = math.sin, math.cos, math.atan, math.sqrt, math.atan2
        sinc = staticmethod(sinc_ref)

    for x, y in [(0.8, -1.3), (1.0005, 0.2), (-2.5, 4.0)]:
        X, Y = seeded(x, y)
        r = f(X, Y, dual)
        np.testing.assert_allclose(r.v, f(x, y, F), rtol=1e-14, atol=1e-15)
        np.testing.assert_allclose((r.a, r.b), directional_fd(lambda s, t: f(s, t, F), x, y), **FD_TOL)


# --------------------------------------------------------------------------- DualB: a Dual without direction a
def _random_program(rng, n_ops):
    """A random expression program over the operations the law uses: list of (op, i, j, const)."""
    ops = ["add", "sub", "mul", "div", "radd", "rsub", "rmul", "rdiv", "neg", "abs", "sin", "cos", "atan",
           "sqrt", "sinc", "atan2", "atan2f"]
    return [(ops[rng.integers(len(ops))], int(rng.integers(k + 2)), int(rng.integers(k + 2)),
             float(rng.uniform(-3.0, 3.0))) for k in range(n_ops)]


def _run(prog, xs):
    vals = list(xs)
    for op, i, j, c in prog:
        x, y = vals[i], vals[j]
        try:
            r = _op(op, x, y, c)
        except (ZeroDivisionError, ValueError, OverflowError) as exc:   # the same in both runs (checked)
            r = type(exc).__name__
            vals.append(r)
            continue
        if abs(dual.value(r)) > 1e6:             # keep the program's values bounded
            r = r * 1e-6
        vals.append(r)
    return vals


def _op(op, x, y, c):
    """One operation of a program; an operand that is an error's name (an earlier step raised) is skipped."""
    if isinstance(x, str) or isinstance(y, str):
        return y if isinstance(x, str) and not isinstance(y, str) else x if not isinstance(x, str) else 1.0
    binary = {"add": lambda: x + y, "sub": lambda: x - y, "mul": lambda: x * y, "div": lambda: x / y,
              "radd": lambda: c + x, "rsub": lambda: c - x, "rmul": lambda: c * x, "rdiv": lambda: c / x,
              "neg": lambda: -x, "abs": lambda: abs(x), "sqrt": lambda: dual.sqrt(abs(x) + 0.5),
              "atan2": lambda: dual.atan2(x, y), "atan2f": lambda: dual.atan2(c, x)}
    if op in binary:
        return binary[op]()
    return getattr(dual, op)(x)


def test_dualb_is_dual_without_a_bit_for_bit():
    """DualB's v and b are a Dual's v and b to the last bit, on 300 random programs of 40 operations (every
    operation and function the law uses, numbers on either side): the sampled design runs on DualB."""
    rng = np.random.default_rng(26)
    for _ in range(300):
        prog = _random_program(rng, 40)
        xs = rng.uniform(-2.0, 2.0, size=(2, 3))
        full = _run(prog, [Dual(*map(float, x)) for x in xs])
        half = _run(prog, [dual.DualB(float(x[0]), float(x[2])) for x in xs])
        for f, b in zip(full, half):
            if isinstance(f, str) or isinstance(b, str):
                assert f == b                    # the same error in both runs
                continue
            assert isinstance(b, dual.DualB) or not isinstance(f, Dual)
            if isinstance(f, Dual):
                assert (f.v, f.b) == (b.v, b.b) or (f.v != f.v and b.v != b.v)
            else:
                assert f == b


def test_div_on_floats_is_the_dual_divisions_value():
    """dual.div on two floats gives the value a Dual's division gives (x * (1 / y)), bit for bit, on 20000 random
    pairs over many magnitudes; on duals it is their division."""
    rng = np.random.default_rng(27)
    xs = rng.standard_normal(20000) * 10.0 ** rng.integers(-8, 9, 20000)
    ys = rng.standard_normal(20000) * 10.0 ** rng.integers(-8, 9, 20000)
    for x, y in zip(xs.tolist(), ys.tolist()):
        d = dual.div(x, y)
        assert d == (Dual(x) / Dual(y)).v == (dual.DualB(x) / y).v == (x / Dual(y, 1.0)).v
    for x in (xs[:2000] * 1e-5).tolist() + xs[:2000].tolist():     # sinc with div: a dual's value, both branches
        assert dual.sinc(x, dual.div) == dual.sinc(Dual(x, 1.0, 0.0)).v == dual.sinc(dual.DualB(x), dual.div).v
    r = dual.div(Dual(1.5, 1.0, 2.0), Dual(0.5, -1.0, 0.25))
    q = Dual(1.5, 1.0, 2.0) / Dual(0.5, -1.0, 0.25)
    assert (r.v, r.a, r.b) == (q.v, q.a, q.b)
