"""The python-control systems of the bottom-following loop, inertial and in error coordinates.

This module holds the ``control.nlsys`` systems whose update and output
functions call the pure modules the FMUs call (:func:`plant_system` wraps
:func:`fmu_plant.dynamics.derivatives`, :func:`controller_system` wraps
:func:`fmu_controller.law.evaluate`, :func:`closed_loop` connects them by
signal name), the same plant and controller seen from the target's moving
frame (:func:`frame_plant_system`, :func:`frame_controller_system`,
:func:`error_closed_loop`; the error-coordinate helpers ``_to_inertial``,
``_frame_rates`` and ``_shift`` call :mod:`auvcore.frame`), the frozen
adaptation (:func:`true_estimates`, :func:`frozen_controller`), the state and
input names of the error loop and :class:`StabilityError`.
"""
import dataclasses

import control as ct
import numpy as np

from auvcore.frame import errors_in_frame, frame_rates, frame_to_inertial
from auvcore.spec import as_dict, check
from fmu_controller import law
from fmu_controller.params import THETA_NAMES, ControllerParams
from fmu_controller.ports import COMMANDS as CONTROLLER_OUTPUTS
from fmu_controller.ports import ESTIMATES as ESTIMATE_OUTPUTS
from fmu_controller.ports import MEASURED as CONTROLLER_MEASURED
from fmu_plant import dynamics
from fmu_plant.params import PlantParams
from fmu_plant.ports import INPUTS as PLANT_INPUTS
from fmu_plant.ports import STATES as PLANT_OUTPUTS
from fmu_plant.ports import STATES as PLANT_STATES

__all__ = ["plant_system", "controller_system", "closed_loop", "frame_plant_system", "frame_controller_system",
           "error_closed_loop", "true_estimates", "frozen_controller", "StabilityError",
           "ERROR_STATES", "FRAME_INPUTS"]

#: State of the error-coordinate loop: along-path and normal offsets from the target (m), pitch
#: relative to the path theta + theta_F (rad), surge, heave (m/s) and pitch rate (rad/s).
ERROR_STATES = ("x_F", "z_F", "theta_rel", "u", "w", "q")
#: Inputs of the plant seen from the moving frame: surge force (N), pitch moment (N.m), target rate (m/s).
FRAME_INPUTS = ("X", "M", "s_dot")
#: The plant's inputs this continuous system has: the force actuators' X, M (the thrust inputs T1, T2
#: are the lagged thrusters of docs/EQUATIONS.md 14.1, which the continuous paper-law analysis leaves out).
PLANT_FORCE_INPUTS = tuple(n for n in PLANT_INPUTS if n in ("X", "M"))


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

    return ct.nlsys(updfcn, outfcn, inputs=PLANT_FORCE_INPUTS, outputs=PLANT_OUTPUTS, states=PLANT_STATES,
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
