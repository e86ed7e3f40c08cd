"""Operating points of the error loop and the points of a scenario's path to analyse.

This module holds :class:`TrimPoint` (an equilibrium of the error-coordinate
loop with everything it was found from), :func:`trim`, which finds it with
``control.find_operating_point`` and polishes it with Newton steps, and
:func:`analysis_points`, which picks the straight-segment and curvature-extremum
points of the controller's path, with the residual and curvature thresholds
they use.
"""
import dataclasses
import math

import control as ct
import numpy as np

from auvcore.paths import FrozenArcPath, make_path
from fmu_controller.params import ControllerParams
from fmu_plant.params import PlantParams
from harness.stability.numerics import central_jacobian
from harness.stability.systems import ERROR_STATES, StabilityError, _to_inertial, error_closed_loop

__all__ = ["TrimPoint", "trim", "analysis_points", "RESIDUAL_TOL", "STRAIGHT_CURVATURE", "LEVEL_TOL"]

#: Largest accepted |f(xi*)| (max norm, SI units) at an operating point.
RESIDUAL_TOL = 1e-8
#: |c_c| (1/m) below which a sample of the scenario path counts as straight.
STRAIGHT_CURVATURE = 1e-4
#: |theta_F| (rad) below which a straight run is the horizontal reference line.
LEVEL_TOL = 1e-3


# ---------------------------------------------------------------------------------------------
# Operating point.
# ---------------------------------------------------------------------------------------------

@dataclasses.dataclass
class TrimPoint:
    """An operating point of the error-coordinate loop.

    Attributes
    ----------
    label : str
        Name of the point (``straight``, ``straight@x=40.0``, ``curved@x=20.0`` ...).
    kind : str
        ``"straight"`` or ``"curved"``.
    adaptation : str
        ``"true"`` or ``"initial"``: the values the estimates are frozen at.
    s_path, x_path : float or None
        Abscissa and x of the point on the scenario's path (None for the
        horizontal reference line).
    theta_F, c_c : float
        Frozen tangent angle (rad) and curvature (1/m).
    pp, cp : PlantParams, ControllerParams
        Plant and frozen-adaptation controller parameters.
    path : FrozenArcPath
    xi : ndarray
        Equilibrium error state (ERROR_STATES).
    inputs : ndarray
        X (N), M (N.m), s_dot (m/s) at the equilibrium.
    residual : float
        max |d xi / dt| at ``xi`` (SI units).
    root_message : str
        What the root finder said.
    """

    label: str
    kind: str
    adaptation: str
    s_path: object
    x_path: object
    theta_F: float
    c_c: float
    pp: PlantParams
    cp: ControllerParams
    path: FrozenArcPath
    xi: np.ndarray
    inputs: np.ndarray
    residual: float
    root_message: str

    def inertial_state(self, s_ref=0.0):
        """Plant state (x, z, theta, u, w, q) with the target at ``s_ref`` of :attr:`path`."""
        return np.array(_to_inertial(tuple(self.xi), self.path, s_ref))


def trim(pp, cp, path, label="point", kind="straight", adaptation="true", s_path=None, x_path=None,
         guess=None):
    """Find the bottom-following equilibrium in error coordinates with ``find_operating_point``.

    The target sits at s_ref = 0 of ``path`` (a :class:`FrozenArcPath`).  The
    initial guess is x_F = z_F = 0, the crab angle that cancels the normal
    component of the current, u = u_d, w = 0, q = -c_c U; the root is then
    polished with Newton steps on the central-difference Jacobian until the
    residual stops decreasing.

    Parameters
    ----------
    pp : PlantParams
    cp : ControllerParams
        With the adaptation frozen (:func:`frozen_controller`).
    path : auvcore.paths.Path
    label, kind, adaptation : str
        Recorded in the result (see :class:`TrimPoint`).
    s_path, x_path : float, optional
        Where the point lies on the scenario's path (recorded).
    guess : array, optional
        Initial guess of the error state (default above).

    Returns
    -------
    TrimPoint

    Raises
    ------
    StabilityError
        If no point with residual below :data:`RESIDUAL_TOL` is found.
    """
    sysd = error_closed_loop(pp, cp, path)
    _, _, th_f, c_c, _ = path.frame(0.0)
    if guess is None:
        th_cf = pp.theta_c + th_f
        ratio = max(-1.0, min(1.0, pp.V_c * math.sin(th_cf) / cp.u_d))
        phi = -math.asin(ratio)
        U = cp.u_d * math.cos(phi) + pp.V_c * math.cos(th_cf)
        guess = np.array([0.0, 0.0, phi, cp.u_d, 0.0, -c_c * U])
    op = ct.find_operating_point(sysd, np.asarray(guess, dtype=float), [], root_method="hybr",
                                 root_kwargs={"tol": 1e-14}, return_result=True)
    xi = np.array(op.states, dtype=float)
    msg = str(op.result.message)

    def f(x):
        return np.asarray(sysd.dynamics(0.0, x, []))

    res = np.max(np.abs(f(xi)))
    for _ in range(8):                      # Newton polish (the hybr tolerance is on the step)
        if res < 1e-13:
            break
        J = central_jacobian(f, xi)
        try:
            xn = xi - np.linalg.solve(J, f(xi))
        except np.linalg.LinAlgError:
            break
        rn = np.max(np.abs(f(xn)))
        if not rn < res:
            break
        xi, res = xn, rn
    if not (np.all(np.isfinite(xi)) and res < RESIDUAL_TOL):
        raise StabilityError(f"{label} ({adaptation}): no operating point found (residual {res:.3g}; "
                             f"root finder: {msg})")
    y = np.asarray(sysd.output(0.0, xi, []))
    return TrimPoint(label, kind, adaptation, s_path, x_path, th_f, c_c, pp, cp, path, xi,
                     y[len(ERROR_STATES):].copy(), float(res), msg)


# ---------------------------------------------------------------------------------------------
# Points of a scenario's path.
# ---------------------------------------------------------------------------------------------

def analysis_points(cp, ds=0.25, max_each=6):
    """Points of the scenario's path to analyse, as dicts.

    Keys: ``label``, ``kind`` ("straight"/"curved"), ``s`` and ``x`` on the
    path (None for the reference line), ``theta_F`` and ``c_c`` (the frozen
    values used), ``c_c_path`` (the path's own curvature there) and
    ``also_at_x`` (level straight runs that are the same point).

    Always first: the horizontal straight line (``"straight"``, theta_F = 0,
    c_c = 0), which the co-simulation checks use.  Then, from samples of the
    controller's path every ``ds`` metres: the middle of every run where
    |c_c| < STRAIGHT_CURVATURE (``straight@x=...``; analysed with c_c = 0
    exactly, the segment's line; level runs, |theta_F| < LEVEL_TOL, are the
    reference line itself and are only listed in its ``also_at_x``) and every local maximum of
    |c_c| above it (``curved@x=...``, c_c frozen at the maximum), at most
    ``max_each`` of each, in path order.

    Parameters
    ----------
    cp : ControllerParams
        Its ``path`` (and altitude, smoothing, sine end) select the path.
    ds : float
        Sampling interval along the path (m).
    max_each : int
        Largest number of straight and of curved points.

    Returns
    -------
    list of dict
    """
    ref = {"label": "straight", "kind": "straight", "s": None, "x": None, "theta_F": 0.0, "c_c": 0.0,
           "c_c_path": 0.0, "also_at_x": []}
    pts = [ref]
    if cp.path == "straight":
        return pts
    try:
        path = make_path(cp.path, cp.altitude_d, cp.path_smoothing, cp.sine_end, cp.path_columns, cp.path_positive)
    except (ValueError, OSError):
        return pts
    n = max(2, int(path.length / ds))
    ss = np.linspace(0.0, path.length, n + 1)
    frames = np.array([path.frame(s) for s in ss])
    ac = np.abs(frames[:, 3])
    flat = ac < STRAIGHT_CURVATURE
    straight, curved = [], []
    i = 0
    while i < len(ss):
        if flat[i]:
            j = i
            while j + 1 < len(ss) and flat[j + 1]:
                j += 1
            straight.append((i + j) // 2)
            i = j + 1
        else:
            i += 1
    for k in range(1, len(ss) - 1):
        if ac[k] >= STRAIGHT_CURVATURE and ac[k] >= ac[k - 1] and ac[k] > ac[k + 1]:
            curved.append(k)
    for kind, idx in (("straight", straight[:max_each]), ("curved", curved[:max_each])):
        for k in idx:
            x, _, th, c, _ = (float(v) for v in frames[k])
            if kind == "straight" and abs(th) < LEVEL_TOL:
                ref["also_at_x"].append(round(x, 3))
                continue
            pts.append({"label": f"{kind}@x={x:.1f}", "kind": kind, "s": float(ss[k]), "x": x, "theta_F": th,
                        "c_c": c if kind == "curved" else 0.0, "c_c_path": c, "also_at_x": []})
    return pts
