"""Linearisation of the error loop at an operating point, cross-checked, and its modes.

This module holds the difference quotients (:func:`central_jacobian`, from
:mod:`harness.stability.numerics`; the Richardson-extrapolated one-sided quotients ``_one_sided_linearize`` and the

kink detection ``_kink_columns``), the row-normalised comparison
:func:`row_rel_diff`, :class:`LinearModel` and :func:`linearize_point`, which
linearises the frame plant, the frame controller and their loop with
``control.linearize`` and checks it against those quotients, and
:func:`modal_table` (natural frequency, damping and time constant of each
eigenvalue), with the steps and tolerances they use.
"""
import dataclasses
import itertools

import control as ct
import numpy as np

from harness.stability.numerics import CD_STEP, central_jacobian
from harness.stability.systems import (ERROR_STATES, FRAME_INPUTS, _shift, error_closed_loop,
                                       frame_controller_system, frame_plant_system)

__all__ = ["central_jacobian", "row_rel_diff", "LinearModel", "linearize_point", "modal_table",
           "LINEARIZE_EPS", "CD_STEP", "ABS_ZERO", "KINK_RTOL"]

#: Step of control.linearize's one-sided differences (absolute, every state and input).
LINEARIZE_EPS = 1e-7
#: |u|, |w|, |q| below which a value counts as sitting on the |.| kink at 0 (SI units).
ABS_ZERO = 1e-9
#: Row-normalised jump between forward and backward quotients above which a column is a kink.
KINK_RTOL = 1e-4


def _one_sided_linearize(sysd, x0, u0, abs_args=(), step=CD_STEP):
    """Right and left derivatives of [f; g] of a nlsys in (x, u), Richardson-extrapolated.

    For variable j with d = step * max(1, |value_j|): the forward quotients
    D+(d) and D+(d/2) give the right derivative 2 D+(d/2) - D+(d), error
    O(d^2); likewise on the left.  Their mean is the reference Jacobian where
    the derivative exists.  The extrapolation also removes the O(d) error that
    every difference quotient has at the C1-but-not-C2 terms c w|w|, c q|q| at 0
    (there D(d) = c d exactly).  For the variables ``abs_args`` (indices of
    u, w, q: the arguments of the model's |.| terms) whose value lies within
    d of 0 but beyond ABS_ZERO, the step is cut to half the value so that the
    stencil does not straddle the kink.

    Returns
    -------
    (J_right, J_left) : tuple of ndarray
    """
    nx = sysd.nstates
    z0 = np.concatenate([np.asarray(x0, dtype=float), np.asarray(u0, dtype=float)])

    def fz(z):
        x, u = z[:nx], z[nx:]
        dx = sysd.dynamics(0.0, x, u) if nx else np.zeros(0)
        return np.concatenate([dx, sysd.output(0.0, x, u)])

    f0 = fz(z0)
    Jr = np.zeros((f0.size, z0.size))
    Jl = np.zeros_like(Jr)
    for j in range(z0.size):
        d = step * max(1.0, abs(z0[j]))
        if j in abs_args and ABS_ZERO < abs(z0[j]) < d:
            d = 0.5 * abs(z0[j])               # keep the stencil on one side of the |.| kink at 0
        q = {}
        for sgn in (1.0, -1.0):
            for k in (1.0, 0.5):
                z = z0.copy()
                z[j] += sgn * k * d
                q[sgn, k] = (fz(z) - f0) / (sgn * k * d)
        Jr[:, j] = 2.0 * q[1.0, 0.5] - q[1.0, 1.0]
        Jl[:, j] = 2.0 * q[-1.0, 0.5] - q[-1.0, 1.0]
    return Jr, Jl


def _row_scale(J):
    scale = np.max(np.abs(J), axis=1) if J.size else np.zeros(0)
    scale[scale == 0.0] = 1.0
    return scale


def _kink_columns(Jf, Jb, tol=KINK_RTOL):
    """Columns whose one-sided quotients differ by more than ``tol`` (row-normalised): no derivative."""
    if Jf.size == 0:
        return [], np.zeros(0)
    jump = np.max(np.abs(Jf - Jb) / _row_scale(0.5 * (Jf + Jb))[:, None], axis=0)
    return [j for j in range(Jf.shape[1]) if jump[j] > tol], jump


def row_rel_diff(J1, J2):
    """Largest |J1 - J2| in each row divided by that row's largest |J2| entry, maximised over rows.

    Parameters
    ----------
    J1, J2 : array
        Same shape; J2 is the reference.  Rows of J2 that are identically zero
        are compared in absolute terms.

    Returns
    -------
    float
    """
    J1, J2 = np.atleast_2d(J1), np.atleast_2d(J2)
    if J2.size == 0:
        return 0.0
    scale = np.max(np.abs(J2), axis=1)
    scale[scale == 0.0] = 1.0
    return float(np.max(np.max(np.abs(J1 - J2), axis=1) / scale))


def _block(lin):
    """[A B; C D] of a StateSpace as one array."""
    A, B, C, D = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (lin.A, lin.B, lin.C, lin.D))
    n, m, p = lin.nstates, lin.ninputs, lin.noutputs
    out = np.zeros((n + p, n + m))
    if n:
        out[:n, :n] = A.reshape(n, n)
        if m:
            out[:n, n:] = B.reshape(n, m)
        out[n:, :n] = C.reshape(p, n)
    if m:
        out[n:, n:] = D.reshape(p, m)
    return out


@dataclasses.dataclass
class LinearModel:
    """Linearisation of the error loop at a :class:`TrimPoint`.

    Attributes
    ----------
    point : TrimPoint
    A_f, B_f : ndarray
        Frame plant, 6x6 and 6x3 (inputs X, M, s_dot), from ``control.linearize``.
    K : ndarray
        Frame controller, 3x6 (outputs X, M, s_dot), from ``control.linearize``.
    A_cl : ndarray
        Closed loop, ``control.linearize`` of :func:`error_closed_loop`.
    jacobian_rel_diff : dict
        Row-normalised disagreement between ``control.linearize``
        (eps = LINEARIZE_EPS) and the Richardson-extrapolated difference
        quotients (step CD_STEP) in the columns where the derivative exists,
        per system; ``loop_vs_parts`` compares A_cl with A_f + B_f K.
    kink_rel_diff : dict
        The same disagreement in the kink columns, against the right
        derivative (not a check: there ``control.linearize`` has no
        derivative to find).
    kinks : list of dict
        Variables in which a system is not differentiable at the point (a
        |w| or |q| term with a nonzero estimate, e.g. M_uabsw u|w| at w = 0):
        ``{"system", "variable", "jump_rel"}``.
    branch_eigenvalues : dict
        Closed-loop eigenvalues of every one-sided branch at the kinks
        (``{"w+": ..., "w-": ...}``); empty where the loop is differentiable.
        The other results use the right (``+``) branch there.
    """

    point: "TrimPoint"
    A_f: np.ndarray
    B_f: np.ndarray
    K: np.ndarray
    A_cl: np.ndarray
    jacobian_rel_diff: dict
    kink_rel_diff: dict
    kinks: list
    branch_eigenvalues: dict

    @property
    def eigenvalues(self):
        """Closed-loop eigenvalues, sorted by real part (fastest first)."""
        return _sorted_eig(self.A_cl)

    @property
    def stable(self):
        """All eigenvalues, of every one-sided branch at kinks, in the open left half-plane."""
        evs = [self.eigenvalues] + [np.asarray(v) for v in self.branch_eigenvalues.values()]
        return bool(all(np.all(e.real < 0.0) for e in evs))

    def shift_jacobian(self, ds):
        """(S_xi 6x6, S_s 6x1): linearised target shift by ds with the vehicle held.

        Taken at the vehicle state that the shift maps onto the trim (the
        plant ds ahead of it, as at the Jacobi fixed point, where the
        controller sees the trim); on a straight line the shift is affine and
        the base does not matter.
        """
        pt = self.point
        base = _shift(tuple(pt.xi), -ds, pt.path, 0.0)
        z0 = np.concatenate([base, [ds]])
        J = central_jacobian(lambda z: np.array(_shift(tuple(z[:6]), z[6], pt.path, 0.0)), z0)
        return J[:, :6], J[:, 6:]


def _sorted_eig(A):
    ev = np.linalg.eigvals(A)
    return ev[np.lexsort((ev.imag, ev.real))]


def _split_block(P, n, m):
    """(A, B, C, D) of an [A B; C D] array with n states and m inputs."""
    return P[:n, :n], P[:n, n:n + m], P[n:, :n], P[n:, n:n + m]


def linearize_point(point, eps=LINEARIZE_EPS):
    """Linearise the frame plant, the frame controller and their loop at ``point``.

    Each system is linearised with ``control.linearize(..., eps=eps)`` and
    with the Richardson-extrapolated one-sided quotients of
    :func:`_one_sided_linearize`.  Where the right and left derivatives agree
    (the model is differentiable at the point) the two are compared and
    ``control.linearize``'s matrix is used.  Where they differ (a kink: a
    |w| or |q| term with nonzero coefficient at w = 0 or q = 0, e.g. the
    estimate of M_uabsw u|w|), no derivative exists and a one-sided difference
    with a fixed step is not a linearisation (with the point within eps of the
    kink it mixes the two slopes): those columns are taken from the
    extrapolated right derivative (branch ``+``), the left branch is reported
    through the loop's branch eigenvalues, and ``control.linearize``'s
    disagreement there is reported apart (``kink_rel_diff``).

    Parameters
    ----------
    point : TrimPoint
    eps : float
        Step of ``control.linearize`` (default :data:`LINEARIZE_EPS`).

    Returns
    -------
    LinearModel
    """
    fp = frame_plant_system(point.pp, point.path)
    fc = frame_controller_system(point.cp, point.path)
    loop = error_closed_loop(point.pp, point.cp, point.path)
    xi, u = point.xi, point.inputs
    diffs, kink_diffs, kinks, used = {}, {}, [], {}
    for key, sysd, x0, u0, names in (("frame_plant", fp, xi, u, ERROR_STATES + FRAME_INPUTS),
                                     ("frame_controller", fc, [], xi, ERROR_STATES),
                                     ("error_loop", loop, xi, [], ERROR_STATES)):
        P = _block(ct.linearize(sysd, x0, u0, eps=eps))
        abs_args = [j for j, nm in enumerate(names) if nm in ("u", "w", "q")]
        Jr, Jl = _one_sided_linearize(sysd, x0, u0, abs_args)
        cols, jump = _kink_columns(Jr, Jl)
        smooth = [j for j in range(P.shape[1]) if j not in cols]
        ref = 0.5 * (Jr + Jl)
        scale = _row_scale(ref)[:, None]
        diffs[key] = float(np.max(np.abs(P - ref)[:, smooth] / scale)) if smooth else 0.0
        if cols:
            kink_diffs[key] = float(np.max(np.abs(P - Jr)[:, cols] / scale))
            P[:, cols] = Jr[:, cols]
        kinks += [{"system": key, "variable": names[j], "jump_rel": float(jump[j])} for j in cols]
        used[key] = (P, Jr, Jl, cols)
    n = len(ERROR_STATES)
    A_f, B_f, _, _ = _split_block(used["frame_plant"][0], n, len(FRAME_INPUTS))
    K = used["frame_controller"][0][:, :n]
    P, Jr, Jl, cols = used["error_loop"]
    A_cl = P[:n, :n].copy()
    diffs["loop_vs_parts"] = row_rel_diff(A_f + B_f @ K, A_cl)
    branches = {}
    for signs in (itertools.product("+-", repeat=len(cols)) if cols else ()):
        A = A_cl.copy()
        for j, sgn in zip(cols, signs):
            A[:, j] = (Jr if sgn == "+" else Jl)[:n, j]
        branches[",".join(f"{ERROR_STATES[j]}{sgn}" for j, sgn in zip(cols, signs))] = _sorted_eig(A)
    return LinearModel(point, A_f.copy(), B_f.copy(), K.copy(), A_cl, diffs, kink_diffs, kinks, branches)


# ---------------------------------------------------------------------------------------------
# Modes.
# ---------------------------------------------------------------------------------------------

def modal_table(eigenvalues):
    """Eigenvalues with natural frequency, damping ratio and time constant.

    Parameters
    ----------
    eigenvalues : sequence of complex

    Returns
    -------
    list of dict
        ``{"re", "im", "wn_rad_s", "damping", "time_constant_s"}`` with
        wn = |lambda|, zeta = -Re / |lambda| and tau = -1 / Re (None where
        Re >= 0).
    """
    rows = []
    for lam in eigenvalues:
        wn = abs(lam)
        rows.append({"re": float(lam.real), "im": float(lam.imag), "wn_rad_s": float(wn),
                     "damping": float(-lam.real / wn) if wn > 0 else None,
                     "time_constant_s": float(-1.0 / lam.real) if lam.real < 0 else None})
    return rows
