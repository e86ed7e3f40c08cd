"""Sampled-data maps of the co-simulation's macro step in error coordinates, and their stability.

This module holds the linear map of one macro step of each master order
(:func:`discrete_loop`: python-control's zero-order-hold discretisation of the
frame plant, ``control.sample_system(..., method="zoh")``, closed by the static
frame controller; under Jacobi with the delayed view of the controller), its
:func:`spectral_radius`, the largest stable communication step
:func:`max_stable_step`, and the linear predictions of the response to an
offset, sampled (:func:`predict_offset_response`) and continuous
(:func:`continuous_offset_response`).
"""
import math

import control as ct
import numpy as np
import scipy.linalg

from harness.engines.cosim import MASTERS

__all__ = ["discrete_loop", "spectral_radius", "max_stable_step", "predict_offset_response",
           "continuous_offset_response", "STEP_SEARCH_MAX_S"]

#: Largest communication step searched for the stability limit (s).
STEP_SEARCH_MAX_S = 5.0


def _zoh(A, B, h):
    """Exact zero-order-hold discretisation (Ad, Bd) of x' = A x + B u at step h.

    ``control.sample_system(..., method="zoh")``, which takes the matrix
    exponential of the augmented matrix [[A, B], [0, 0]] h
    (``scipy.signal.cont2discrete``); the outputs are the states.
    """
    n, m = B.shape
    sysd = ct.sample_system(ct.ss(A, B, np.eye(n), np.zeros((n, m))), h, method="zoh")
    return np.asarray(sysd.A), np.asarray(sysd.B)


def discrete_loop(lin, h, master):
    """Linear map of one macro step of the co-simulation at communication step ``h``.

    Gauss-Seidel: xi_{n+1} = (Ad + Bd K) xi_n (6x6).  Jacobi: state
    (xi_n, zeta_n), zeta_n = E(y_{n-1}, s_n) the error the controller sees,
    xi_{n+1} = Ad xi_n + Bd K zeta_n, zeta_{n+1} = S_xi xi_n + h S_s K_s zeta_n
    (12x12); see :mod:`harness.stability`, item 6.

    Parameters
    ----------
    lin : LinearModel
    h : float
        Communication step (s).
    master : {"gauss-seidel", "jacobi"}

    Returns
    -------
    ndarray
    """
    Ad, Bd = _zoh(lin.A_f, lin.B_f, h)
    if master == "gauss-seidel":
        return Ad + Bd @ lin.K
    if master != "jacobi":
        raise ValueError(f"master = {master!r} is not one of {MASTERS}")
    S_xi, S_s = lin.shift_jacobian(h * lin.point.inputs[2])
    Ks = lin.K[2:3, :]
    return np.block([[Ad, Bd @ lin.K], [S_xi, h * S_s @ Ks]])


def spectral_radius(lin, h, master):
    """Spectral radius of :func:`discrete_loop` (stable below 1).

    Parameters
    ----------
    lin : LinearModel
    h : float
        Communication step (s).
    master : {"gauss-seidel", "jacobi"}

    Returns
    -------
    float
    """
    return float(np.max(np.abs(np.linalg.eigvals(discrete_loop(lin, h, master)))))


def max_stable_step(lin, master, h_hi=STEP_SEARCH_MAX_S, n_grid=120, rtol=1e-7):
    """Largest h below which the sampled loop is stable (first crossing of rho = 1).

    A log grid from 1e-4 s to ``h_hi`` locates the first step with rho >= 1;
    bisection refines it to ``rtol``.  Returns None when the loop is unstable
    at the smallest step (the continuous loop is unstable) and ``inf`` when no
    crossing is found up to ``h_hi``.

    Parameters
    ----------
    lin : LinearModel
    master : {"gauss-seidel", "jacobi"}
    h_hi : float
        Largest step searched (s).
    n_grid : int
        Points of the log grid.
    rtol : float
        Relative width of the final bisection bracket.

    Returns
    -------
    float or None
    """
    grid = np.geomspace(1e-4, h_hi, n_grid)
    rho = [spectral_radius(lin, h, master) for h in grid]
    if rho[0] >= 1.0:
        return None
    k = next((i for i, r in enumerate(rho) if r >= 1.0), None)
    if k is None:
        return math.inf
    lo, hi = grid[k - 1], grid[k]
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        if spectral_radius(lin, mid, master) < 1.0:
            lo = mid
        else:
            hi = mid
    return float(lo)


def predict_offset_response(lin, h, n_steps, offset, master="gauss-seidel"):
    """Linear prediction of xi at t_n = n h, n = 0..n_steps, from xi* + offset.

    Uses the sampled-data map of ``master`` (for Jacobi the controller's
    first view zeta_0 is the initial state itself, as in the co-simulation's
    initialisation).

    Parameters
    ----------
    lin : LinearModel
    h : float
        Communication step (s).
    n_steps : int
    offset : sequence of 6 floats
        Initial deviation from the trim (ERROR_STATES).
    master : {"gauss-seidel", "jacobi"}

    Returns
    -------
    ndarray
        (n_steps + 1) x 6 absolute error states.
    """
    Phi = discrete_loop(lin, h, master)
    d = np.asarray(offset, dtype=float)
    v = d if master == "gauss-seidel" else np.concatenate([d, d])
    out = np.zeros((n_steps + 1, 6))
    for n in range(n_steps + 1):
        out[n] = lin.point.xi + v[:6]
        v = Phi @ v
    return out


def continuous_offset_response(lin, t, offset):
    """Continuous linear prediction xi* + expm(A_cl t) offset at the times ``t`` (``scipy.linalg.expm``).

    Parameters
    ----------
    lin : LinearModel
    t : sequence of float
        Times (s).
    offset : sequence of 6 floats

    Returns
    -------
    ndarray
        len(t) x 6 absolute error states.
    """
    d = np.asarray(offset, dtype=float)
    return np.array([lin.point.xi + scipy.linalg.expm(lin.A_cl * tk) @ d for tk in t])
