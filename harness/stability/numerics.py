"""Difference quotients shared by the stability modules (no module of the package imported here).

:func:`central_jacobian` and its default step :data:`CD_STEP` live here, at the bottom of
:mod:`harness.stability`, so that :mod:`~harness.stability.linearize` and
:mod:`~harness.stability.operating_points` both import them without importing each other
(issue 28 item 6: no import circle).
"""
import numpy as np

__all__ = ["central_jacobian", "CD_STEP"]

#: Step of the cross-checking difference quotients, relative to max(1, |value|).
CD_STEP = 1e-5


def central_jacobian(f, x, step=CD_STEP):
    """Central-difference Jacobian of ``f`` at ``x``.

    Parameters
    ----------
    f : callable
        ``f(x) -> array``.
    x : array
    step : float
        The step of x_j is ``step * max(1, |x_j|)``.

    Returns
    -------
    ndarray
        ``J[i, j] = d f_i / d x_j``.
    """
    x = np.asarray(x, dtype=float)
    f0 = np.asarray(f(x), dtype=float)
    J = np.zeros((f0.size, x.size))
    for j in range(x.size):
        d = step * max(1.0, abs(x[j]))
        xp, xm = x.copy(), x.copy()
        xp[j] += d
        xm[j] -= d
        J[:, j] = (np.asarray(f(xp)) - np.asarray(f(xm))) / (2.0 * d)
    return J
