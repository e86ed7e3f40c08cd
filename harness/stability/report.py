"""Linearised stability of the bottom-following loop, continuous and sampled.

What this module builds (the ``auvbf stability`` command runs all of it):

1. **python-control systems from the same equations.**  :func:`plant_system`
   and :func:`controller_system` are ``control.nlsys`` systems whose update and
   output functions call the pure modules the FMUs call
   (:func:`fmu_plant.dynamics.derivatives`, :func:`fmu_controller.law.evaluate`);
   :func:`closed_loop` connects them with ``interconnect`` by signal name, with
   the FMUs' ports (``x z theta u w q`` and ``X M``).

2. **Error coordinates.**  Along a straight line, or an arc of frozen
   curvature, the loop is invariant to a translation along the path: the
   target's abscissa s grows (s_dot = U, about 1 m/s) and is not an equilibrium
   state, and neither is x.  The analysis therefore replaces the pair (x, s) by
   the along-path offset x_F of the vehicle from the target, and uses the state
   ``xi = (x_F, z_F, theta_rel, u, w, q)`` with theta_rel = theta + theta_F the
   pitch relative to the path (:data:`ERROR_STATES`).  The target's motion
   becomes an input ``s_dot`` of the plant seen from the moving frame
   (:func:`frame_plant_system`, eqs 6-7), and with the adaptation frozen the
   controller seen from that frame is static (:func:`frame_controller_system`:
   xi -> X, M, s_dot).  Both call the inertial systems of item 1 at the
   inertial state rebuilt from xi with the target at a fixed reference
   abscissa ``s_ref``; no equation of the plant or the law is written twice.
   In the inertial closed loop the dropped coordinate appears as one zero
   eigenvalue (translation of x and s together); the tests check that the
   other eigenvalues are those of the error system.

3. **Frozen curvature.**  A point of a curved path is analysed on the circular
   arc through it with the same tangent angle theta_F and curvature c_c
   (:class:`FrozenArcPath`, g_c = 0).  The arc is invariant to sliding along
   it except for the told and true current, whose direction relative to the
   path (theta_CF = theta_c + theta_F) turns with theta_F: holding s = s_ref
   in the error system freezes theta_CF at the point's value.  That is the
   frozen-coefficient approximation, exact on straight segments; at the slope
   path's fillets the curvature lasts about 4 w_s = 8 m (8 s), comparable to
   the loop's slowest time constants, so the results there are indicative.

4. **Adaptation frozen** at stated values (:func:`frozen_controller`): the
   true plant values (``"true"``) or Table 2's initial estimates
   (``"initial"``), as ``adapt = false`` controller parameters, so that the
   same parameters drive the FMU co-simulation used for the checks.

5. **Linearisation you can trust.**  ``control.linearize`` (one-sided
   differences) with the stated step :data:`LINEARIZE_EPS`, cross-checked
   against difference quotients of the same functions with step
   :data:`CD_STEP` (relative to max(1, |value|)), taken on each side and
   Richardson-extrapolated (:func:`_one_sided_linearize`): their mean is a
   second-order central difference that is also exact at the C1-but-not-C2
   terms w|w| and q|q| at 0, where a plain quotient with step d is off by
   |coefficient| * d (python-control's default eps = 1e-6 is off by 1.4e-5
   there; eps = 1e-7 by ~1e-6).  The disagreement is reported row-normalised
   (the largest |difference| in a row of [A B; C D] divided by the largest
   |entry| of that row), so that rows in N, N.m, m/s2 and rad/s2 are
   comparable.  Where the two sides differ (a kink: with Table 2's estimates,
   M_uabsw_hat u|w| at w = 0) there is no derivative: those columns are taken
   from the extrapolated right derivative, and the eigenvalues of every
   one-sided branch are reported.  Straight-segment points are analysed with
   c_c = 0 exactly, so that w = q = 0 sit on the kinks rather than within a
   difference step of them.

6. **Sampled data** (docs/EQUATIONS.md section 7, :mod:`harness.sampled`):
   macro step n, t_n = n h.  Gauss-Seidel: u_n = g(y_n, xi_n),
   y_{n+1} = Phi_h(y_n, u_n), s_{n+1} = s_n + h f(y_n, s_n).  Jacobi:
   u_n = g(y_{n-1}, s_n), s_{n+1} = s_n + h f(y_{n-1}, s_n).  The explicit
   Euler step of s is exactly a zero-order hold of s_dot (s moves linearly
   over the step), so in error coordinates the Gauss-Seidel loop is the exact
   ZOH discretisation of the frame plant (matrix exponential of the augmented
   matrix, :func:`expm`; inputs X, M, s_dot held) closed by the static controller:
   xi_{n+1} = (Ad + Bd K) xi_n.  Under Jacobi the controller sees
   zeta_n = E(y_{n-1}, s_n), the old vehicle state measured from the new
   target, so the state is (xi_n, zeta_n) with
   xi_{n+1} = Ad xi_n + Bd K zeta_n and
   zeta_{n+1} = S_xi xi_n + h S_s K_s zeta_n, where S is the target shift by
   h s_dot with the vehicle held (identity and -1 on x_F on a straight line).
   The maps are built from the continuous linearisation at the continuous
   operating point, which is the Gauss-Seidel fixed point exactly and, on a
   straight line, the Jacobi fixed point up to a shift of h s_dot in x_F
   that the translation-invariant plant does not see.

7. **Checks against the nonlinear co-simulation** (``runner``: the FMU
   co-simulation :func:`harness.cosim.run_cosim` by default, or its
   plain-Python twin :func:`harness.sampled.run_sampled`), on the horizontal
   straight path with the adaptation frozen at the true values: (a) the
   response of z_F to an offset of :data:`Z_OFFSET_M` from the trim, the
   linear sampled model's prediction against the co-simulation's; (b) runs at
   :data:`STEP_FACTORS` times the predicted largest stable step of each master
   order, which must stay bounded below and grow above.
"""
import dataclasses
import functools
import itertools
import math
import pathlib

import control as ct
import numpy as np

from fmu_controller import law
from fmu_controller.params import THETA_NAMES, ControllerParams
from fmu_controller.ports import COMMANDS as CONTROLLER_OUTPUTS
from fmu_controller.ports import ESTIMATES as ESTIMATE_OUTPUTS
from fmu_controller.ports import INPUTS as CONTROLLER_INPUTS
from fmu_controller.ports import MEASURED as CONTROLLER_MEASURED
from auvcore.paths import FrozenArcPath, make_path
from fmu_plant import dynamics
from fmu_plant.params import PlantParams
from fmu_plant.ports import INPUTS as PLANT_INPUTS
from fmu_plant.ports import STATES as PLANT_OUTPUTS
from fmu_plant.ports import STATES as PLANT_STATES
from auvcore.frame import errors_in_frame, frame_rates, frame_to_inertial
from auvcore.spec import as_dict, check

__all__ = ["plant_system", "controller_system", "closed_loop", "frame_plant_system",
           "frame_controller_system", "error_closed_loop", "FrozenArcPath", "frozen_controller",
           "true_estimates", "TrimPoint", "LinearModel", "trim", "linearize_point", "central_jacobian",
           "row_rel_diff", "loop_transfer", "loop_margins", "modal_table", "discrete_loop",
           "spectral_radius", "max_stable_step", "predict_offset_response", "analysis_points",
           "offset_scenario", "run_stability", "add_cli", "cli_main", "StabilityError",
           "expm", "gain_interval", "continuous_offset_response",
           "ERROR_STATES", "FRAME_INPUTS", "LINEARIZE_EPS", "CD_STEP", "JACOBIAN_RTOL", "RESIDUAL_TOL",
           "KINK_RTOL", "ABS_ZERO", "Z_OFFSET_M", "STEP_FACTORS", "MASTERS", "FIGURES"]

#: State of the error-coordinate loop: along-path and normal offsets from the target (m), pitch
#: relative to the path theta + theta_F (rad), surge, heave (m/s) and pitch rate (rad/s).
ERROR_STATES = ("x_F", "z_F", "theta_rel", "u", "w", "q")
#: Inputs of the plant seen from the moving frame: surge force (N), pitch moment (N.m), target rate (m/s).
FRAME_INPUTS = ("X", "M", "s_dot")
#: Master orders of the co-simulation.
from harness.cosim import MASTERS  # noqa: E402  (one definition of the master orders)
#: Step of control.linearize's one-sided differences (absolute, every state and input).
LINEARIZE_EPS = 1e-7
#: Step of the cross-checking difference quotients, relative to max(1, |value|).
CD_STEP = 1e-5
#: Largest accepted row-normalised disagreement between the two Jacobians.
JACOBIAN_RTOL = 1e-5
#: |u|, |w|, |q| below which a value counts as sitting on the |.| kink at 0 (SI units).
ABS_ZERO = 1e-9
#: Row-normalised jump between forward and backward quotients above which a column is a kink.
KINK_RTOL = 1e-4
#: Largest accepted |f(xi*)| (max norm, SI units) at an operating point.
RESIDUAL_TOL = 1e-8
#: Offset in z_F (m) of the linear-versus-co-simulation check (item 5a of the issue).
Z_OFFSET_M = 0.2
#: Factors of the predicted largest stable step for the co-simulation runs (below, above).
STEP_FACTORS = (0.8, 1.25)
#: Largest communication step searched for the stability limit (s).
STEP_SEARCH_MAX_S = 5.0
#: Frequency grid of the margins and Bode plots (rad/s).
OMEGA = np.logspace(-5, 4, 1500)
#: Figures written by :func:`run_stability`.
FIGURES = ("poles.png", "loops_bode.png", "loops_nyquist.png", "spectral_radius.png",
           "offset_response.png", "step_limit.png")
#: |c_c| (1/m) below which a sample of the scenario path counts as straight.
STRAIGHT_CURVATURE = 1e-4
#: |theta_F| (rad) below which a straight run is the horizontal reference line.
LEVEL_TOL = 1e-3


class StabilityError(RuntimeError):
    """The analysis could not be carried out (no operating point, unusable parameters)."""


# ---------------------------------------------------------------------------------------------
# 1. Inertial python-control systems: the FMUs' ports, the pure modules' equations.
# ---------------------------------------------------------------------------------------------

def _params_obj(cls, params):
    """Rebuild a frozen parameter dataclass from a python-control ``params`` dict."""
    names = cls.__dataclass_fields__
    return cls(**{k: v for k, v in params.items() if k in names})


def plant_system(pp, name="plant"):
    """The AUV plant as a ``control.nlsys`` with the plant FMU's ports.

    Parameters
    ----------
    pp : PlantParams
        True plant parameters; ``as_dict(pp)`` becomes the system's ``params``.
    name : str
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        States and outputs ``x z theta u w q`` (m, m, rad, m/s, m/s, rad/s),
        inputs ``X M`` (N, N.m).  The update function is
        :func:`fmu_plant.dynamics.derivatives` (eqs 1 and 3).
    """
    def updfcn(t, x, u, params):
        return dynamics.derivatives(tuple(x), u[0], u[1], _params_obj(PlantParams, params))

    def outfcn(t, x, u, params):
        return x

    return ct.nlsys(updfcn, outfcn, inputs=PLANT_INPUTS, outputs=PLANT_OUTPUTS, states=PLANT_STATES,
                    params=as_dict(pp), name=name)


def controller_system(cp, path, name="controller"):
    """The bottom-following controller as a ``control.nlsys`` with the controller FMU's ports.

    Parameters
    ----------
    cp : ControllerParams
        Controller parameters; ``as_dict(cp)`` becomes the system's ``params``.
        With ``cp.adapt`` false (adaptation frozen, :func:`frozen_controller`)
        the only state is the target abscissa ``s`` and the estimates are the
        ``*_hat0`` parameters; with ``cp.adapt`` true the 13 estimates are
        states too, with the rates of eq 15.
    path : auvcore.paths.Path
        Path object handed to :func:`fmu_controller.law.evaluate`.
    name : str
        System name.

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``x z theta u w q``, outputs ``X M``; the update and output
        functions are one :func:`fmu_controller.law.evaluate` each.
    """
    adapt = bool(cp.adapt)
    states = ("s",) + (ESTIMATE_OUTPUTS if adapt else ())

    def _eval(x, u, params):
        c = _params_obj(ControllerParams, params)
        theta_hat = tuple(x[1:]) if adapt else c.theta_hat0()
        return law.evaluate(tuple(u), x[0], theta_hat, c, path)

    def updfcn(t, x, u, params):
        out = _eval(x, u, params)
        return (out.s_dot,) + (tuple(out.theta_hat_dot) if adapt else ())

    def outfcn(t, x, u, params):
        out = _eval(x, u, params)
        return (out.X, out.M)

    return ct.nlsys(updfcn, outfcn, inputs=CONTROLLER_MEASURED, outputs=CONTROLLER_OUTPUTS, states=states,
                    params=as_dict(cp), name=name)


def closed_loop(pp, cp, path, name="closed_loop"):
    """Plant and controller connected by signal name, as the co-simulation connects the FMUs.

    Parameters
    ----------
    pp : PlantParams
    cp : ControllerParams
    path : auvcore.paths.Path
    name : str

    Returns
    -------
    control.InterconnectedSystem
        No inputs; states ``plant_x ... plant_q, controller_s`` (plus the
        estimates when ``cp.adapt``); outputs ``x z theta u w q X M``.

    Notes
    -----
    ``interconnect`` is given ``params={}``: by default it merges the
    subsystems' parameter dicts and hands the merged dict to every subsystem,
    and the plant's true current (``V_c``, ``theta_c``) and the controller's
    told current share their names.  With an empty global dict each subsystem
    keeps its own values.
    """
    plant = plant_system(pp)
    ctrl = controller_system(cp, path)
    return ct.interconnect([plant, ctrl], inputs=[], outputs=list(PLANT_OUTPUTS) + list(CONTROLLER_OUTPUTS),
                           params={}, name=name)


# ---------------------------------------------------------------------------------------------
# 2-3. Frozen-curvature path and the error-coordinate systems.
# ---------------------------------------------------------------------------------------------

def _to_inertial(xi, path, s_ref):
    """Inertial plant state from error coordinates with the target at s_ref (inverse of eq 5)."""
    x_F, z_F, th_rel, u, w, q = xi
    xp, zp, th_f, _, _ = path.frame(s_ref)
    x, z = frame_to_inertial(x_F, z_F, xp, zp, th_f)
    return (x, z, th_rel - th_f, u, w, q)


def _frame_rates(y_dot, xi, s_dot, th_f, c_c):
    """Eqs (6)-(7): rates of (x_F, z_F, theta_rel) from the inertial rates and the target's motion."""
    xd, zd, thd, ud, wd, qd = y_dot
    return frame_rates(xd, zd, thd, xi[0], xi[1], s_dot, th_f, c_c) + (ud, wd, qd)


def _shift(xi, ds, path, s_ref):
    """Error coordinates of the same vehicle state measured from the target moved by ds."""
    y = _to_inertial(xi, path, s_ref)
    xp, zp, th_f, _, _ = path.frame(s_ref + ds)
    x_F, z_F = errors_in_frame(y[0], y[1], xp, zp, th_f)
    return (x_F, z_F, y[2] + th_f, y[3], y[4], y[5])


def frame_plant_system(pp, path, s_ref=0.0, name="frame_plant"):
    """The plant seen from the moving Serret-Frenet frame of the target.

    Parameters
    ----------
    pp : PlantParams
    path : auvcore.paths.Path
        Usually a :class:`FrozenArcPath`.
    s_ref : float
        Abscissa at which the frame's angle and curvature are taken (m).
    name : str

    Returns
    -------
    control.NonlinearIOSystem
        States and outputs :data:`ERROR_STATES`, inputs :data:`FRAME_INPUTS`.
        The update calls :func:`plant_system`'s update at the rebuilt inertial
        state and applies eqs (6)-(7) with the target rate ``s_dot``.
    """
    plant = plant_system(pp)
    _, _, th_f, c_c, _ = path.frame(s_ref)

    def updfcn(t, x, u, params):
        y = _to_inertial(tuple(x), path, s_ref)
        y_dot = plant.dynamics(t, y, u[:2], params)
        return _frame_rates(y_dot, x, u[2], th_f, c_c)

    def outfcn(t, x, u, params):
        return x

    return ct.nlsys(updfcn, outfcn, inputs=FRAME_INPUTS, outputs=ERROR_STATES, states=ERROR_STATES,
                    params=as_dict(pp), name=name)


def frame_controller_system(cp, path, s_ref=0.0, name="frame_controller"):
    """The controller seen from the target's frame: static, xi -> (X, M, s_dot).

    Parameters
    ----------
    cp : ControllerParams
        Must have the adaptation frozen (``cp.adapt`` false): the target's
        abscissa is absorbed into x_F, so no state remains.
    path : auvcore.paths.Path
    s_ref : float
        Abscissa of the target (m).
    name : str

    Returns
    -------
    control.NonlinearIOSystem
        Inputs :data:`ERROR_STATES`, outputs :data:`FRAME_INPUTS`; calls
        :func:`controller_system`'s output (X, M) and update (s_dot).
    """
    if cp.adapt:
        raise StabilityError("frame_controller_system needs the adaptation frozen (adapt = false); "
                             "use frozen_controller(cp, theta_hat)")
    ctrl = controller_system(cp, path)
    s0 = np.array([s_ref])

    def outfcn(t, x, u, params):
        y = _to_inertial(tuple(u), path, s_ref)
        X, M = ctrl.output(t, s0, y, params)
        (s_dot,) = ctrl.dynamics(t, s0, y, params)
        return (X, M, s_dot)

    return ct.nlsys(None, outfcn, inputs=ERROR_STATES, outputs=FRAME_INPUTS, params=as_dict(cp),
                    name=name)


def error_closed_loop(pp, cp, path, s_ref=0.0, name="error_loop"):
    """Frame plant and frame controller connected by signal name (6 states, no input).

    Parameters
    ----------
    pp : PlantParams
    cp : ControllerParams
        With the adaptation frozen.
    path : auvcore.paths.Path
    s_ref : float
        Abscissa of the target (m).
    name : str

    Returns
    -------
    control.InterconnectedSystem
        States :data:`ERROR_STATES`; outputs :data:`ERROR_STATES` followed by
        ``X M s_dot``.  ``params={}`` for the reason given in
        :func:`closed_loop`.
    """
    fp = frame_plant_system(pp, path, s_ref)
    fc = frame_controller_system(cp, path, s_ref)
    return ct.interconnect([fp, fc], inputs=[], outputs=list(ERROR_STATES) + list(FRAME_INPUTS), params={},
                           name=name)


# ---------------------------------------------------------------------------------------------
# 4. Frozen adaptation.
# ---------------------------------------------------------------------------------------------

def true_estimates(pp):
    """The plant's true values of the 13 adapted parameters (THETA_NAMES order).

    Parameters
    ----------
    pp : PlantParams

    Returns
    -------
    tuple of 13 floats
    """
    return tuple(getattr(pp, n) for n in THETA_NAMES)


def frozen_controller(cp, theta_hat):
    """Controller parameters with the adaptation frozen at ``theta_hat``.

    Parameters
    ----------
    cp : ControllerParams
    theta_hat : sequence of 13 floats
        Estimates in THETA_NAMES order; they become the ``*_hat0`` fields.

    Returns
    -------
    ControllerParams
        ``adapt = false``, checked against the parameter bounds (the mass
        estimates must stay >= m_min).
    """
    changes = {n + "_hat0": float(v) for n, v in zip(THETA_NAMES, theta_hat)}
    return check(dataclasses.replace(cp, adapt=False, **changes))


# ---------------------------------------------------------------------------------------------
# Operating point and linearisation.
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

    point: TrimPoint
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
# Modes and margins.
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


def loop_transfer(lin, channel):
    """Loop transfer function with the loop broken at plant input ``channel``.

    Parameters
    ----------
    lin : LinearModel
    channel : {"X", "M"}

    Returns
    -------
    control.StateSpace

    Notes
    -----
    The other plant input and the target rate stay closed.  The loop is the
    positive interconnection u_plant = u_controller; in the negative-feedback
    convention of ``control.stability_margins`` (closed loop L / (1 + L)) the
    loop transfer function is L = -G, G from the plant input to the
    controller's command.
    """
    i = FRAME_INPUTS.index(channel)
    others = [j for j in range(len(FRAME_INPUTS)) if j != i]
    A = lin.A_f + lin.B_f[:, others] @ lin.K[others, :]
    return ct.ss(A, lin.B_f[:, [i]], -lin.K[[i], :], 0.0, inputs=[channel + "_in"],
                 outputs=[channel + "_cmd"], name="L_" + channel)


def _finite(v):
    v = float(v)
    return v if math.isfinite(v) else None


def gain_interval(lin, channel, k_lo=1e-4, k_hi=1e4, n_grid=161, rtol=1e-8):
    """Interval of gains k on the command ``channel`` for which the linear loop is stable.

    The loop is A_f + B_f diag(k, 1, 1) K (k on the broken channel); a log grid
    from ``k_lo`` to ``k_hi`` plus k = 0 locates the stable run containing
    k = 1, bisection refines its ends.  This is the eigenvalue-based
    counterpart of the gain margins: ``(lower, upper)``, lower 0.0 when the
    loop stays stable down to k = 0 (the open loop is stable) and upper None
    when it stays stable up to ``k_hi``.

    Parameters
    ----------
    lin : LinearModel
    channel : {"X", "M"}
    k_lo, k_hi : float
        Range of the log grid of gains.
    n_grid : int
        Points of the grid.
    rtol : float
        Relative width of the bisection brackets.

    Returns
    -------
    (float, float or None)
        ``(None, None)`` when the loop is unstable at k = 1.
    """
    i = FRAME_INPUTS.index(channel)

    def stable(k):
        Kk = lin.K.copy()
        Kk[i] *= k
        return bool(np.all(np.linalg.eigvals(lin.A_f + lin.B_f @ Kk).real < 0.0))

    if not stable(1.0):
        return None, None

    def edge(a, b):                            # stable at a, unstable at b
        while abs(b - a) > rtol * max(abs(a), abs(b)):
            m = math.sqrt(a * b) if a > 0 and b > 0 else 0.5 * (a + b)
            a, b = (m, b) if stable(m) else (a, m)
        return a

    ks = np.geomspace(k_lo, k_hi, n_grid)
    up = ks[ks > 1.0]
    upper = next((edge(prev, k) for prev, k in zip(np.concatenate([[1.0], up[:-1]]), up) if not stable(k)),
                 None)
    down = ks[ks < 1.0][::-1]
    lower = next((edge(prev, k) for prev, k in zip(np.concatenate([[1.0], down[:-1]]), down) if not stable(k)),
                 None)
    if lower is None:
        lower = 0.0 if stable(0.0) else edge(float(down[-1]), 0.0)
    return lower, upper


def loop_margins(L, lin=None, channel=None, omega=OMEGA):
    """Gain, phase, stability and disk margins of a SISO loop transfer function.

    Parameters
    ----------
    L : control.StateSpace
        Loop transfer function (:func:`loop_transfer`).
    lin : LinearModel, optional
        With ``channel``: also the eigenvalue-based stable gain interval
        (:func:`gain_interval`), the cross-check of the gain margins.
    channel : str, optional
    omega : array
        Frequency grid (rad/s) of the stability and disk margins.

    Returns
    -------
    dict
        From every crossover that ``control.stability_margins(returnall=True)``
        finds: ``gain_margin_upper`` (smallest gain factor > 1 at a phase
        crossover; None = infinite) and ``gain_margin_lower`` (largest factor
        < 1; None = no lower limit), in ratio and dB, with their phase
        crossover frequencies; ``phase_margin_deg`` (smallest over the gain
        crossovers; None = no crossover) with ``w_gc_rad_s``;
        ``stability_margin`` min |1 + L(jw)| on ``omega`` (``w_sm_rad_s`` at
        the grid's last frequency: approached as w -> inf); the balanced disk
        margin ``disk_alpha`` (``control.disk_margins``) with its gain (dB) and
        phase (deg) margins; ``open_loop_rhp_poles`` and
        ``open_loop_origin_poles`` of L (|Re| <= 1e-9 counts as the origin;
        with RHP poles the Nyquist criterion needs that many
        counter-clockwise encirclements, and a lower gain margin exists).
    """
    gm, pm, sm, wpc, wgc, wms = (np.atleast_1d(np.asarray(v, dtype=float))
                                 for v in ct.stability_margins(L, returnall=True))
    up = [(g, w) for g, w in zip(gm, wpc) if g > 1.0]
    lo = [(g, w) for g, w in zip(gm, wpc) if 0.0 < g < 1.0]
    g_up, w_up = min(up) if up else (math.inf, math.nan)
    g_lo, w_lo = max(lo) if lo else (0.0, math.nan)
    k = int(np.argmin(np.abs(pm))) if pm.size else None
    resp = np.squeeze(ct.frequency_response(L, omega).complex)
    dm, dgm, dpm = ct.disk_margins(L, omega)
    ol = np.linalg.eigvals(np.asarray(L.A)) if L.nstates else np.zeros(0)
    out = {"gain_margin_upper": _finite(g_up), "gain_margin_upper_db": _finite(20.0 * math.log10(g_up)),
           "w_pc_upper_rad_s": _finite(w_up),
           "gain_margin_lower": _finite(g_lo) if g_lo > 0 else None,
           "gain_margin_lower_db": _finite(20.0 * math.log10(g_lo)) if g_lo > 0 else None,
           "w_pc_lower_rad_s": _finite(w_lo),
           "phase_margin_deg": _finite(pm[k]) if k is not None else None,
           "w_gc_rad_s": _finite(wgc[k]) if k is not None else None,
           "stability_margin": float(np.min(np.abs(1.0 + resp))),
           "w_sm_rad_s": float(omega[int(np.argmin(np.abs(1.0 + resp)))]),
           "disk_alpha": _finite(dm), "disk_gain_margin_db": _finite(dgm), "disk_phase_margin_deg": _finite(dpm),
           "open_loop_rhp_poles": int(np.sum(ol.real > 1e-9)),
           "open_loop_origin_poles": int(np.sum(np.abs(ol.real) <= 1e-9))}
    if lin is not None and channel is not None:
        k_lo, k_hi = gain_interval(lin, channel)
        out["stable_gain_interval"] = [k_lo, k_hi]
    return out


# ---------------------------------------------------------------------------------------------
# 6. Sampled data.
# ---------------------------------------------------------------------------------------------

_PADE13 = (64764752532480000.0, 32382376266240000.0, 7771770303897600.0, 1187353796428800.0,
           129060195264000.0, 10559470521600.0, 670442572800.0, 33522128640.0, 1323241920.0, 40840800.0,
           960960.0, 16380.0, 182.0, 1.0)


def expm(M):
    """Matrix exponential: Higham's scaling and squaring with the [13/13] Pade approximant.

    The algorithm of ``scipy.linalg.expm`` (Higham 2005, theta_13 = 5.37) in
    plain numpy, because scipy's compiled kernel is slow here for these small
    matrices (about 12 ms instead of 20 us when OpenBLAS threads compete for
    the cores); the tests check it against ``scipy.linalg.expm``.

    Parameters
    ----------
    M : array
        Square matrix.

    Returns
    -------
    ndarray
    """
    M = np.asarray(M, dtype=float)
    n = M.shape[0]
    norm = float(np.max(np.sum(np.abs(M), axis=0))) if n else 0.0
    s = max(0, int(math.ceil(math.log2(norm / 5.371920351148152)))) if norm > 0 else 0
    A = M / (2.0 ** s)
    b = _PADE13
    I = np.eye(n)
    A2 = A @ A
    A4 = A2 @ A2
    A6 = A4 @ A2
    U = A @ (A6 @ (b[13] * A6 + b[11] * A4 + b[9] * A2) + b[7] * A6 + b[5] * A4 + b[3] * A2 + b[1] * I)
    V = A6 @ (b[12] * A6 + b[10] * A4 + b[8] * A2) + b[6] * A6 + b[4] * A4 + b[2] * A2 + b[0] * I
    R = np.linalg.solve(V - U, V + U)
    for _ in range(s):
        R = R @ R
    return R


def _zoh(A, B, h):
    """Exact zero-order-hold discretisation: expm of the augmented matrix [[A, B], [0, 0]] h."""
    n, m = B.shape
    aug = np.zeros((n + m, n + m))
    aug[:n, :n] = A
    aug[:n, n:] = B
    E = expm(aug * h)
    return E[:n, :n], E[:n, n:]


def discrete_loop(lin, h, master):
    """Linear map of one macro step of the co-simulation at communication step ``h``.

    Gauss-Seidel: xi_{n+1} = (Ad + Bd K) xi_n (6x6).  Jacobi: state
    (xi_n, zeta_n), zeta_n = E(y_{n-1}, s_n) the error the controller sees,
    xi_{n+1} = Ad xi_n + Bd K zeta_n, zeta_{n+1} = S_xi xi_n + h S_s K_s zeta_n
    (12x12); see the module docstring.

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
    """Continuous linear prediction xi* + expm(A_cl t) offset at the times ``t``.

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
    return np.array([lin.point.xi + expm(lin.A_cl * tk) @ d for tk in t])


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
        path = make_path(cp.path, cp.altitude, cp.path_smoothing, cp.sine_end)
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


def offset_scenario(scenario, point, offset, t_end):
    """Scenario for the co-simulation checks: horizontal straight path, frozen adaptation, offset start.

    The plant starts at the trim of ``point`` (a horizontal straight-line
    point) plus ``offset`` in error coordinates, the target at s = 0.

    Parameters
    ----------
    scenario : harness.scenario.Scenario
    point : TrimPoint
        On the horizontal straight line (theta_F = c_c = 0).
    offset : sequence of 6 floats
        Initial deviation (ERROR_STATES).
    t_end : float
        End time (s).

    Returns
    -------
    harness.scenario.Scenario
        Controller on ``path = "straight"``, ``adapt = false`` with the point's
        frozen estimates, ``s0 = 0``.
    """
    if point.theta_F != 0.0 or point.c_c != 0.0:
        raise StabilityError("offset_scenario needs the horizontal straight-line point")
    y0 = _to_inertial(tuple(point.xi + np.asarray(offset, dtype=float)), make_path("straight"), 0.0)
    plant = dict(zip(("x0", "z0", "theta0", "u0", "w0", "q0"), (float(v) for v in y0)))
    ctrl = {"path": "straight", "s0": 0.0, "adapt": False}
    ctrl.update({n + "_hat0": float(getattr(point.cp, n + "_hat0")) for n in THETA_NAMES})
    return scenario.replace(plant=plant, controller=ctrl, t_end=float(t_end))


# ---------------------------------------------------------------------------------------------
# 7. Co-simulation runner.
# ---------------------------------------------------------------------------------------------

def _default_runner():
    try:
        from harness.cosim import run_cosim
    except ImportError:
        from harness.sampled import run_sampled
        return run_sampled
    return run_cosim


def _runner_name(runner):
    f = runner.func if isinstance(runner, functools.partial) else runner
    return f"{getattr(f, '__module__', '?')}.{getattr(f, '__name__', repr(f))}"


def _run(runner, scenario, h, master, t_end):
    """Run the co-simulation; arithmetic failures of a diverging run become status 'failed'."""
    try:
        res = runner(scenario, h, master=master, t_end=t_end)
    except (ArithmeticError, ValueError) as exc:
        return None, "failed", f"{type(exc).__name__}: {exc}"
    return res.columns, getattr(res, "status", "ok"), getattr(res, "reason", "")


def _deviation(columns, point):
    """max(|x_F - x_F*|, |z_F - z_F*|) per recorded step (inf where not finite)."""
    d = np.maximum(np.abs(columns["x_F"] - point.xi[0]), np.abs(columns["z_F"] - point.xi[1]))
    d[~np.isfinite(d)] = np.inf
    return d


def _step_limit_check(runner, scenario, lin, master, h_max, offset, t_end):
    """Co-simulate at STEP_FACTORS x h_max; classify bounded (below) and growing (above)."""
    out = {"h_max_s": h_max}
    d0 = float(np.max(np.abs(offset[:2])))
    for tag, factor in zip(("below", "above"), STEP_FACTORS):
        h = factor * h_max
        scn = offset_scenario(scenario, lin.point, offset, t_end)
        cols, status, reason = _run(runner, scn, h, master, t_end)
        dev = _deviation(cols, lin.point) if cols is not None and len(cols["time"]) else np.array([np.inf])
        n = len(dev)
        tail = dev[-max(1, n // 5):]
        max_dev = float(np.max(dev))
        final_dev = float(np.max(tail))
        grew = status != "ok" or not math.isfinite(max_dev) or max_dev > 10.0 * d0
        bounded = status == "ok" and math.isfinite(max_dev) and max_dev <= 5.0 * d0 and final_dev < d0
        out[tag] = {"factor": factor, "step_s": h, "status": status, "reason": reason,
                    "rho": spectral_radius(lin, h, master), "initial_deviation_m": d0,
                    "max_deviation_m": _finite(max_dev), "final_deviation_m": _finite(final_dev),
                    "bounded": bool(bounded), "grew": bool(grew),
                    "time": cols["time"].tolist() if cols is not None else [],
                    "deviation_m": [v if math.isfinite(v) else None for v in dev.tolist()]
                    if cols is not None else []}
    out["confirmed"] = bool(out["below"]["bounded"] and out["above"]["grew"])
    return out


# ---------------------------------------------------------------------------------------------
# Report.
# ---------------------------------------------------------------------------------------------

def _point_report(lin, step_s):
    pt = lin.point
    ev = lin.eigenvalues
    margins = {ch: loop_margins(loop_transfer(lin, ch), lin, ch) for ch in ("X", "M")}
    h_max = {m: max_stable_step(lin, m) for m in MASTERS}
    return {
        "label": pt.label, "kind": pt.kind, "adaptation": pt.adaptation,
        "s_path_m": pt.s_path, "x_path_m": pt.x_path, "theta_F_rad": pt.theta_F, "c_c_1_per_m": pt.c_c,
        "state": dict(zip(ERROR_STATES, (float(v) for v in pt.xi))),
        "inputs": dict(zip(FRAME_INPUTS, (float(v) for v in pt.inputs))),
        "inertial_state_at_target": dict(zip(PLANT_STATES, (float(v) for v in pt.inertial_state()))),
        "residual": pt.residual,
        "eigenvalues": [[float(v.real), float(v.imag)] for v in ev],
        "modes": modal_table(ev),
        "stable": lin.stable,
        "kinks": lin.kinks,
        "branch_eigenvalues": {k: [[float(v.real), float(v.imag)] for v in e]
                               for k, e in lin.branch_eigenvalues.items()},
        "margins": margins,
        "max_stable_step_s": {m: (None if v is None else (v if math.isfinite(v) else None))
                              for m, v in h_max.items()},
        "step_limit_status": {m: ("unstable at every step" if v is None else
                                  f"stable up to {STEP_SEARCH_MAX_S:g} s" if not math.isfinite(v) else "found")
                              for m, v in h_max.items()},
        "spectral_radius_at_scenario_step": {m: spectral_radius(lin, step_s, m) for m in MASTERS},
        "jacobian_rel_diff": lin.jacobian_rel_diff,
        "jacobian_max_rel_diff": float(max(lin.jacobian_rel_diff.values())),
        "kink_rel_diff": lin.kink_rel_diff,
    }


def _method_notes(scenario):
    return {
        "error_coordinates": "State (x_F, z_F, theta_rel, u, w, q): the along-path offset x_F of the vehicle "
                             "from the virtual target replaces x and s, which both grow at s_dot (no "
                             "equilibrium). The target's motion is the input s_dot of the plant seen from the "
                             "frame (eqs 6-7); with the adaptation frozen the controller seen from the frame "
                             "is static. In inertial coordinates the dropped direction is one zero eigenvalue "
                             "(x and s translating together).",
        "frozen_curvature": "Each point is analysed on the circular arc (FrozenArcPath) with the point's "
                            "tangent angle and curvature, g_c = 0; the current's direction relative to the "
                            "path is frozen at the point (exact on straight segments).",
        "adaptation": "Estimates frozen (adapt = false) at the true plant values ('true') or at Table 2's "
                      "initial estimates ('initial').",
        "linearize": f"control.linearize one-sided differences with eps = {LINEARIZE_EPS:g}, cross-checked "
                     f"against central differences with step {CD_STEP:g} x max(1, |value|); "
                     "disagreement row-normalised.",
        "sampled_data": "ZOH of the frame plant (expm of the augmented matrix; the explicit Euler step of s "
                        "is a ZOH of s_dot) closed by the sampled static controller; Gauss-Seidel "
                        "u_n = g(y_n, s_n); Jacobi u_n = g(y_{n-1}, s_n), state (xi_n, zeta_n).",
        "step_limit": "max_stable_step_s is the first h where the spectral radius reaches 1 (bisection to "
                      "1e-7 relative). euler_step_limit_2_over_k2_s is the limit of the explicit Euler step of the "
                      "target alone (s_dot = ... + k2 x_F, eigenvalue 1 - k2 h = -1); the master order does not "
                      "move it, since Jacobi delays the plant outputs, not s.",
        "jacobian_default_eps": "jacobian_max_rel_diff_default_eps: the same cross-check of the reference point "
                                "with python-control's default eps = 1e-6.",
        "margins": "Loop broken at X (M and s_dot closed) and at M (X and s_dot closed); L = -G in the "
                   "negative-feedback convention; None = infinite (no crossover).",
        "checks": f"Co-simulation on the horizontal straight path from z_F offset {Z_OFFSET_M} m, adaptation "
                  f"frozen at the true values; step-limit runs at {STEP_FACTORS[0]} and {STEP_FACTORS[1]} x "
                  "the predicted largest stable step; bounded: max deviation <= 5 x initial and last fifth "
                  "< initial; grew: failed, non-finite or max deviation > 10 x initial.",
        "scenario_step_s": scenario.step_s,
    }


def run_stability(scenario, out_dir, runner=None, plots=True):
    """Run the whole analysis for one scenario; write ``stability.json`` and the figures.

    Parameters
    ----------
    scenario : harness.scenario.Scenario
    out_dir : path
        Output folder (created).
    runner : callable, optional
        ``runner(scenario, step_s, master=..., t_end=...)`` returning an
        object with ``.columns`` (harness.sampled.RESULT_COLUMNS) and
        ``.status``.  Default: :func:`harness.cosim.run_cosim` (FMUs from
        ``dist``) when importable at call time, else
        :func:`harness.sampled.run_sampled`.
    plots : bool
        Write the figures (:data:`FIGURES`).

    Returns
    -------
    dict
        The contents of ``stability.json``.  Top-level ``eigenvalues``,
        ``stable``, ``margins``, ``max_stable_step_s`` are those of the
        horizontal straight-line point with the true parameters;
        ``operating_points`` holds every point; ``jacobian_max_rel_diff`` is
        the largest over all points; ``linear_vs_cosim_max_abs_diff_m`` is the
        largest |z_F| difference of check 5a.
    """
    runner = _default_runner() if runner is None else runner
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    pp, cp0 = scenario.plant, scenario.controller
    freezes = (("true", true_estimates(pp)), ("initial", cp0.theta_hat0()))
    lins, reports, failures = [], [], []
    for ap in analysis_points(cp0):
        label = ap["label"]
        path = FrozenArcPath(ap["theta_F"], ap["c_c"], name=label)
        guess = None
        for adaptation, theta_hat in freezes:
            cp = frozen_controller(cp0, theta_hat)
            try:
                pt = trim(pp, cp, path, label, ap["kind"], adaptation, ap["s"], ap["x"], guess=guess)
            except StabilityError as exc:
                failures.append({"label": label, "adaptation": adaptation, "reason": str(exc)})
                continue
            guess = pt.xi if adaptation == "true" else guess
            lin = linearize_point(pt)
            lins.append(lin)
            rep = _point_report(lin, scenario.step_s)
            rep["c_c_path_1_per_m"] = ap["c_c_path"]
            rep["also_at_x_m"] = ap["also_at_x"]
            reports.append(rep)
    primary = next((lin for lin in lins if lin.point.label == "straight" and lin.point.adaptation == "true"), None)
    if primary is None:
        raise StabilityError(f"{scenario.name}: no operating point on the straight line with the true parameters")
    prim = reports[lins.index(primary)]

    # Check 5a: linear versus co-simulated z_F from an offset.
    offset = np.zeros(6)
    offset[1] = Z_OFFSET_M
    taus = [m["time_constant_s"] for m in prim["modes"] if m["time_constant_s"]]
    t_a = float(min(60.0, max(20.0, 5.0 * max(taus)))) if taus else 30.0
    h = scenario.step_s
    n_a = int(round(t_a / h))
    scn = offset_scenario(scenario, primary.point, offset, t_a)
    cols, status, reason = _run(runner, scn, h, "gauss-seidel", t_a)
    lin_pred = predict_offset_response(primary, h, n_a, offset)
    t_lin = np.arange(n_a + 1) * h
    cont_pred = continuous_offset_response(primary, t_lin[:: max(1, n_a // 400)], offset)
    if cols is not None and status == "ok" and len(cols["time"]) == n_a + 1:
        diff = np.abs(cols["z_F"] - lin_pred[:, 1])
        lin_vs_cosim = float(np.max(diff))
        cont_t = t_lin[:: max(1, n_a // 400)]
        cont_vs_cosim = float(np.max(np.abs(np.interp(cont_t, cols["time"], cols["z_F"]) - cont_pred[:, 1])))
    else:
        lin_vs_cosim = cont_vs_cosim = None
    k = max(1, int(math.ceil((n_a + 1) / 1500)))           # JSON and figure keep <= 1500 samples
    check_a = {"master": "gauss-seidel", "step_s": h, "t_end_s": t_a, "offset_z_F_m": Z_OFFSET_M,
               "status": status, "reason": reason, "max_abs_diff_m": lin_vs_cosim,
               "continuous_linear_max_abs_diff_m": cont_vs_cosim, "samples_every": k,
               "time": t_lin[::k].tolist(), "z_F_linear": lin_pred[::k, 1].tolist(),
               "z_F_cosim": cols["z_F"][::k].tolist() if cols is not None else [],
               "time_continuous": t_lin[:: max(1, n_a // 400)].tolist(),
               "z_F_continuous_linear": cont_pred[:, 1].tolist()}

    # Check 5b: co-simulations just below and above the predicted step limit.
    check_b = {}
    for m in MASTERS:
        hm = prim["max_stable_step_s"][m]
        if hm is None:
            check_b[m] = {"h_max_s": None, "confirmed": False, "reason": "no finite stability limit"}
            continue
        t_b = float(max(20.0, 400 * STEP_FACTORS[1] * hm))
        check_b[m] = _step_limit_check(runner, scenario, primary, m, hm, offset, t_b)

    report = {
        "scenario": scenario.name, "description": scenario.description, "runner": _runner_name(runner),
        "method": _method_notes(scenario),
        "primary_point": {"label": "straight", "adaptation": "true"},
        "eigenvalues": prim["eigenvalues"], "modes": prim["modes"], "stable": prim["stable"],
        "operating_point": {"state": prim["state"], "inputs": prim["inputs"], "residual": prim["residual"]},
        "margins": prim["margins"], "max_stable_step_s": prim["max_stable_step_s"],
        "euler_step_limit_2_over_k2_s": 2.0 / cp0.k2,
        "spectral_radius_at_scenario_step": prim["spectral_radius_at_scenario_step"],
        "jacobian_max_rel_diff_default_eps": float(max(linearize_point(primary.point, eps=1e-6)
                                                       .jacobian_rel_diff.values())),
        "jacobian_max_rel_diff": float(max(r["jacobian_max_rel_diff"] for r in reports)),
        "jacobian_tolerance": JACOBIAN_RTOL,
        "linear_vs_cosim_max_abs_diff_m": lin_vs_cosim,
        "operating_points": reports, "failed_points": failures,
        "cosim_checks": {"offset_response": check_a, "step_limit": check_b},
        "figures": list(FIGURES) if plots else [],
    }
    if plots:
        _plot_all(report, lins, primary, out_dir)
    from harness.results import write_json
    write_json(out_dir / "stability.json", report)
    return report


# ---------------------------------------------------------------------------------------------
# Figures.
# ---------------------------------------------------------------------------------------------

def _plot_all(report, lins, primary, out_dir):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    title = report["scenario"]
    _fig_poles(plt, report, out_dir / "poles.png", title)
    _fig_bode(plt, primary, lins, out_dir / "loops_bode.png", title)
    _fig_nyquist(plt, primary, out_dir / "loops_nyquist.png", title)
    _fig_rho(plt, report, lins, out_dir / "spectral_radius.png", title)
    _fig_offset(plt, report, out_dir / "offset_response.png", title)
    _fig_step_limit(plt, report, out_dir / "step_limit.png", title)


def _save(plt, fig, path):
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _fig_poles(plt, report, path, title):
    fig, axes = plt.subplots(1, 2, figsize=(12, 5.2), sharey=False)
    for ax, adaptation in zip(axes, ("true", "initial")):
        pts = [r for r in report["operating_points"] if r["adaptation"] == adaptation]
        cmap = plt.get_cmap("tab10")
        for k, r in enumerate(pts):
            ev = np.array(r["eigenvalues"])
            marker = "x" if r["kind"] == "straight" else "o"
            ax.scatter(ev[:, 0], ev[:, 1], marker=marker, s=40, color=cmap(k % 10),
                       facecolors="none" if marker == "o" else None,
                       label=f"{r['label']}{'' if r['stable'] else ' (UNSTABLE)'}")
        ax.axvline(0.0, color="k", lw=0.8)
        ax.axhline(0.0, color="k", lw=0.4)
        ax.set_xscale("symlog", linthresh=0.1)
        re_min = min((min(e[0] for e in r["eigenvalues"]) for r in pts), default=-1.0)
        ax.set_xlim(2.0 * min(re_min, -1.0), 1.0)
        ax.set_xlabel("Re(lambda) (1/s, symlog, linear for |Re| < 0.1)")
        ax.set_ylabel("Im(lambda) (rad/s)")
        ax.set_title(f"estimates frozen at {'true values' if adaptation == 'true' else 'Table 2 initial'}")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    fig.suptitle(f"{title}: closed-loop eigenvalues in error coordinates (x: straight, o: curved)")
    fig.tight_layout()
    _save(plt, fig, path)


def _wrapped_phase(r):
    """Unwrapped phase (deg), shifted by a multiple of 360 so that it ends in (-270, 90]."""
    ph = np.unwrap(np.angle(r)) * 180.0 / math.pi
    return ph - 360.0 * math.ceil((ph[-1] - 90.0) / 360.0)


def _fig_bode(plt, primary, lins, path, title):
    fig, axes = plt.subplots(2, 2, figsize=(12, 7.5), sharex=True)
    w = np.logspace(-3, 3, 1200)
    for col, ch in enumerate(("X", "M")):
        L = loop_transfer(primary, ch)
        resp = ct.frequency_response(L, w)
        mag = np.abs(np.squeeze(resp.complex))
        ph = _wrapped_phase(np.squeeze(resp.complex))
        mg = loop_margins(L)
        axes[0, col].loglog(w, mag, color="C0", label="straight, true parameters")
        axes[1, col].semilogx(w, ph, color="C0")
        for lin in lins:
            if lin is primary or lin.point.adaptation != "true" or lin.point.kind != "curved":
                continue
            r = np.squeeze(ct.frequency_response(loop_transfer(lin, ch), w).complex)
            axes[0, col].loglog(w, np.abs(r), color="C1", lw=0.7, alpha=0.6)
            axes[1, col].semilogx(w, _wrapped_phase(r), color="C1", lw=0.7, alpha=0.6)
        axes[0, col].plot([], [], color="C1", lw=0.7, label="curved points, true parameters")
        axes[0, col].axhline(1.0, color="k", lw=0.6)
        axes[1, col].axhline(-180.0, color="k", lw=0.6)
        if mg["w_gc_rad_s"]:
            axes[0, col].axvline(mg["w_gc_rad_s"], color="C2", ls="--", lw=0.8)
            axes[1, col].axvline(mg["w_gc_rad_s"], color="C2", ls="--", lw=0.8)
        up = "inf" if mg["gain_margin_upper_db"] is None else f"{mg['gain_margin_upper_db']:.1f} dB"
        lo = "none" if mg["gain_margin_lower_db"] is None else f"{mg['gain_margin_lower_db']:.1f} dB"
        pm = "inf" if mg["phase_margin_deg"] is None else f"{mg['phase_margin_deg']:.1f} deg"
        dm = "inf" if mg["disk_alpha"] is None else f"{mg['disk_alpha']:.2f}"
        axes[0, col].set_title(f"loop broken at {ch} (straight line, true parameters)\n"
                               f"GM lower {lo}, upper {up}; PM {pm}; disk alpha {dm}", fontsize=10)
        axes[0, col].set_ylabel("|L(jw)|")
        axes[1, col].set_ylabel("phase L(jw) (deg)")
        axes[1, col].set_xlabel("w (rad/s)")
        axes[0, col].grid(True, which="both", alpha=0.3)
        axes[1, col].grid(True, which="both", alpha=0.3)
        axes[0, col].legend(fontsize=8)
    fig.suptitle(f"{title}: Bode plots of the broken loops (L = -G; dashed: gain crossover)")
    fig.tight_layout()
    _save(plt, fig, path)


def _fig_nyquist(plt, primary, path, title):
    fig, axes = plt.subplots(1, 2, figsize=(12, 5.5))
    w = np.logspace(-4, 4, 4000)
    for ax, ch in zip(axes, ("X", "M")):
        L = loop_transfer(primary, ch)
        r = np.squeeze(ct.frequency_response(L, w).complex)
        ax.plot(r.real, r.imag, color="C0", label="w > 0")
        ax.plot(r.real, -r.imag, color="C0", ls=":", label="w < 0")
        ax.plot([-1.0], [0.0], "r+", ms=12, mew=2, label="-1")
        mg = loop_margins(L)
        if mg["disk_alpha"]:
            a = mg["disk_alpha"]   # balanced disk: centre -(1 + a^2/4)/(1 - a^2/4), radius a/(1 - a^2/4)
            if a < 2.0:
                c0 = -(1 + a * a / 4) / (1 - a * a / 4)
                rad = a / (1 - a * a / 4)
                th = np.linspace(0, 2 * math.pi, 200)
                ax.fill(c0 + rad * np.cos(th), rad * np.sin(th), color="r", alpha=0.12,
                        label=f"excluded disk (alpha = {a:.2f})")
        lim = max(2.5, min(10.0, 1.2 * float(np.max(np.abs(r)))))
        ax.text(0.02, 0.98, f"max |L| = {float(np.max(np.abs(r))):.3g}", transform=ax.transAxes, va="top",
                fontsize=8)
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_aspect("equal")
        ax.axhline(0, color="k", lw=0.4)
        ax.axvline(0, color="k", lw=0.4)
        ax.grid(True, alpha=0.3)
        ax.set_xlabel("Re L(jw)")
        ax.set_ylabel("Im L(jw)")
        ax.set_title(f"loop broken at {ch} (straight, true parameters)")
        ax.legend(fontsize=8, loc="lower right")
    fig.suptitle(f"{title}: Nyquist plots of the broken loops")
    fig.tight_layout()
    _save(plt, fig, path)


def _fig_rho(plt, report, lins, path, title):
    fig, axes = plt.subplots(1, 2, figsize=(12, 5), sharey=True)
    hm = [v for r in report["operating_points"] if r["adaptation"] == "true"
          for v in r["max_stable_step_s"].values() if v]
    h_top = 2.0 * max(hm) if hm else 1.0
    hs = np.linspace(h_top / 400.0, h_top, 400)
    cmap = plt.get_cmap("tab10")
    primary = next(lin for lin in lins if lin.point.label == "straight" and lin.point.adaptation == "true")
    for ax, m in zip(axes, MASTERS):
        mods = np.array([np.sort(np.abs(np.linalg.eigvals(discrete_loop(primary, h, m)))) for h in hs])
        for j in range(mods.shape[1]):
            ax.plot(hs * 1e3, mods[:, j], color="0.75", lw=0.6, label="|eigenvalues|, straight" if j == 0 else None)
        k = 0
        for lin in lins:
            if lin.point.adaptation != "true":
                continue
            rho = [spectral_radius(lin, h, m) for h in hs]
            lw = 2.2 if lin is primary else 0.9
            ax.plot(hs * 1e3, rho, color=cmap(k % 10), lw=lw, label=f"rho, {lin.point.label}")
            k += 1
        ax.axhline(1.0, color="k", lw=0.8)
        prim = report["max_stable_step_s"][m]
        if prim:
            ax.axvline(prim * 1e3, color="k", ls="--", lw=0.8)
            ax.text(prim * 1e3, 0.02, f" h_max = {prim * 1e3:.2f} ms", rotation=90, va="bottom", fontsize=8,
                    transform=ax.get_xaxis_transform())
        ax.axvline(report["method"]["scenario_step_s"] * 1e3, color="grey", ls=":", lw=0.8)
        ax.set_xlabel("communication step h (ms)  (dotted: scenario step)")
        ax.set_title(f"{m}")
        ax.grid(True, alpha=0.3)
        ax.set_xlim(0.0, h_top * 1e3)
        ax.set_ylim(0.0, 2.0)
        ax.legend(fontsize=7, loc="upper left")
    axes[0].set_ylabel("spectral radius rho of the sampled loop")
    fig.suptitle(f"{title}: spectral radius against the communication step (estimates at true values)")
    fig.tight_layout()
    _save(plt, fig, path)


def _fig_offset(plt, report, path, title):
    c = report["cosim_checks"]["offset_response"]
    fig, axes = plt.subplots(2, 1, figsize=(10, 7), sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    t = np.array(c["time"])
    zl = np.array(c["z_F_linear"])
    axes[0].plot(t, zl, color="C0", lw=2.0, label=f"linear sampled model (h = {c['step_s']:g} s)")
    axes[0].plot(c["time_continuous"], c["z_F_continuous_linear"], color="C2", ls=":", lw=1.5,
                 label="linear continuous model")
    if len(c["z_F_cosim"]) == len(t):
        zc = np.array(c["z_F_cosim"])
        axes[0].plot(t, zc, color="C1", ls="--", lw=1.2, label=f"co-simulation ({report['runner']})")
        axes[1].plot(t, (zc - zl) * 1e3, color="C3")
        axes[1].set_title(f"co-simulation - linear: max |diff| = {c['max_abs_diff_m'] * 1e3:.3g} mm", fontsize=9)
    axes[0].set_ylabel("z_F (m)")
    axes[0].set_title(f"response to z_F offset {c['offset_z_F_m']} m on a straight line, {c['master']}")
    axes[0].legend()
    axes[0].grid(True, alpha=0.3)
    axes[1].set_ylabel("difference (mm)")
    axes[1].set_xlabel("t (s)")
    axes[1].grid(True, alpha=0.3)
    fig.suptitle(f"{title}: linear model against the nonlinear co-simulation")
    fig.tight_layout()
    _save(plt, fig, path)


def _fig_step_limit(plt, report, path, title):
    checks = report["cosim_checks"]["step_limit"]
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8), sharey=True)
    for ax, m in zip(axes, MASTERS):
        c = checks.get(m, {})
        for tag, color in (("below", "C0"), ("above", "C3")):
            r = c.get(tag)
            if not r or not r["time"]:
                continue
            d = np.array([np.nan if v is None else v for v in r["deviation_m"]])
            ax.semilogy(r["time"], np.maximum(d, 1e-12), color=color,
                        label=f"{r['factor']} x h_max = {r['step_s'] * 1e3:.2f} ms (rho = {r['rho']:.3f}, "
                              f"{r['status']})")
        ax.axhline(Z_OFFSET_M, color="k", lw=0.6, ls=":")
        hmax = c.get("h_max_s")
        ax.set_title(f"{m}: predicted h_max = {hmax * 1e3:.2f} ms" if hmax else f"{m}: no limit")
        ax.set_xlabel("t (s)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_ylabel("max(|x_F - x_F*|, |z_F - z_F*|) (m)")
    fig.suptitle(f"{title}: co-simulation just below and above the predicted largest stable step")
    fig.tight_layout()
    _save(plt, fig, path)


# ---------------------------------------------------------------------------------------------
# Command line (wired into ``auvbf`` by harness/cli.py).
# ---------------------------------------------------------------------------------------------

def add_cli(subparsers):
    """Add the ``stability`` subcommand to an argparse ``subparsers`` object.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        From ``ArgumentParser.add_subparsers``; the new parser's ``func`` is
        :func:`cli_main`.

    Returns
    -------
    argparse.ArgumentParser
    """
    p = subparsers.add_parser("stability", help="linearised and sampled-data stability of a scenario")
    p.add_argument("scenario", metavar="SCENARIO", help="slope, sine, ... or a scenario .toml file")
    p.add_argument("--out", metavar="DIR", default=None, help="output folder (default: out/stability-SCENARIO)")
    p.add_argument("--engine", choices=("fmu", "sampled"), default="fmu",
                   help="co-simulation for the checks: the FMUs (default) or the plain-Python loop")
    p.add_argument("--fmu-dir", default="dist", help="folder with the FMUs (built if missing; default: dist)")
    p.add_argument("--no-plots", action="store_true", help="do not draw figures")
    p.set_defaults(func=cli_main)
    return p


def _fmt(v, missing):
    return missing if v is None else f"{v:.4g}"


def cli_main(args):
    """Run ``auvbf stability``; print a summary.

    Parameters
    ----------
    args : argparse.Namespace
        ``scenario``, ``out``, ``engine``, ``fmu_dir``, ``no_plots``.

    Returns
    -------
    int
        0 when the reference point is stable and the co-simulation confirms
        the step limit of both master orders, else 1.
    """
    from harness.scenario import load_scenario
    scenario = load_scenario(args.scenario)
    out = args.out or f"out/stability-{scenario.name}"
    if getattr(args, "engine", "fmu") == "sampled":
        from harness.sampled import run_sampled
        runner = run_sampled
    else:
        from harness.cosim import fmu_paths, run_cosim
        fmu_dir = getattr(args, "fmu_dir", "dist")
        if not all(p.exists() for p in fmu_paths(fmu_dir)):
            from harness.fmubuild import build_all
            build_all(fmu_dir)
        runner = functools.partial(run_cosim, fmu_dir=fmu_dir)
    rep = run_stability(scenario, out, runner=runner, plots=not getattr(args, "no_plots", False))
    ev = ", ".join(f"{re:.4g}{im:+.4g}j" for re, im in rep["eigenvalues"])
    print(f"{scenario.name}: straight line, true parameters: {'stable' if rep['stable'] else 'UNSTABLE'}")
    print(f"  eigenvalues: {ev}")
    for ch, m in rep["margins"].items():
        print(f"  loop at {ch}: gain margin lower {_fmt(m['gain_margin_lower_db'], 'none')} dB, upper "
              f"{_fmt(m['gain_margin_upper_db'], 'inf')} dB; phase margin {_fmt(m['phase_margin_deg'], 'inf')} deg; "
              f"disk alpha {_fmt(m['disk_alpha'], 'inf')}")
    for m, h in rep["max_stable_step_s"].items():
        conf = rep["cosim_checks"]["step_limit"].get(m, {}).get("confirmed")
        print(f"  largest stable step ({m}): {_fmt(h, 'none')} s "
              f"(co-simulation at {STEP_FACTORS[0]}x / {STEP_FACTORS[1]}x: {'confirms' if conf else 'does NOT confirm'})")
    print(f"  Jacobian cross-check: max rel diff {rep['jacobian_max_rel_diff']:.3g}")
    print(f"  linear vs co-simulation z_F from a {Z_OFFSET_M} m offset: max |diff| "
          f"{_fmt(rep['linear_vs_cosim_max_abs_diff_m'], 'n/a')} m")
    print(f"  wrote {pathlib.Path(out) / 'stability.json'}")
    ok = rep["stable"] and all(c.get("confirmed") for c in rep["cosim_checks"]["step_limit"].values())
    return 0 if ok else 1
