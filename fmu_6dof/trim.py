"""Trim of the 6-DOF plant: steady straight level flight by Newton-Raphson on its own equations.

docs/EQUATIONS.md section 17.9.  The method of Hall and Anstee (2011, *Trim calculation methods for
a dynamical model of the REMUS 100 autonomous underwater vehicle*, DSTO-TR-2576): the equations
of motion :func:`fmu_6dof.dynamics.derivatives` with p = q = r = 0 and the depth rate set to zero,

    nu_r_dot(theta, w, phi, v, controls) = 0   (6 equations),   z_dot = 0   (level flight),

solved for seven unknowns by Newton's method with a central-difference Jacobian: the pitch theta,
heave w, roll phi and sway v relative to the water, the rudder angle, and either the stern-plane
angle and the propeller rate at a given speed u (``fins``), or the surge force and pitch moment
(``force``, what the thrusters must give), or the speed at a given propeller rate (``cruise``).
No current (the trim relative to the water).  Standard library only.
"""
from . import dynamics
from .model import mat_inverse, resolve

__all__ = ["trim", "TrimError"]


class TrimError(ValueError):
    """Newton's method did not converge; the message gives the last residual."""


def _residual(md, z, mode, u, n):
    theta, w, phi, v, c1, c2, dr = z
    if mode == "cruise":
        u, ds, X, M = c1, c2, 0.0, 0.0
    elif mode == "fins":
        ds, n, X, M = c1, c2, 0.0, 0.0
    else:
        ds, X, M, n = 0.0, c1, c2, 0.0
    s = (0.0, 0.0, 1.0e3) + dynamics.quaternion(phi, theta, 0.0) + (u, v, w, 0.0, 0.0, 0.0)   # deep: no surface
    d = dynamics.derivatives(s, md, X, M, ds, dr, n, 0.0, 0.0, 0.0)
    return (d[2],) + d[7:]


def _solve(a, b):
    inv = mat_inverse(tuple(a[i][j] for i in range(7) for j in range(7)), 7)
    return [sum(inv[i * 7 + j] * b[j] for j in range(7)) for i in range(7)]


def trim(p, u=1.5, n=None, mode=None, tol=1e-10, max_iter=50):
    """Trim for straight level flight (docs/EQUATIONS.md 17.9).

    Parameters
    ----------
    p : SixDofParams
    u : float
        Speed through the water (m/s); the first guess with ``mode = "cruise"``.
    n : float, optional
        Propeller rate (rev/s) of ``mode = "cruise"``; the first guess with ``"fins"``.
    mode : {"fins", "force", "cruise"}, optional
        Default: "fins" for the fins actuators, "force" otherwise; "cruise" when ``n`` is given
        with fins.

    Returns
    -------
    dict
        ``theta`` (NED pitch, rad), ``w``, ``phi``, ``v``, ``u``, ``delta_s``, ``delta_r``, ``n``,
        ``X``, ``M`` (NED), ``iterations`` and ``residual`` (the largest |equation|).
    """
    md = resolve(p)
    if mode is None:
        fins = p.active_actuators() == "fins"
        mode = ("cruise" if n is not None else "fins") if fins else "force"
    if mode == "cruise":
        z = [0.0, 0.0, 0.0, 0.0, u, 0.0, 0.0]
    elif mode == "fins":
        z = [0.0, 0.0, 0.0, 0.0, 0.0, n if n is not None else md.n_max * 0.8, 0.0]
    else:
        z = [0.0, 0.0, 0.0, 0.0, -md.X_uu * u * abs(u), 0.0, 0.0]
    res = _residual(md, z, mode, u, n)
    for it in range(1, max_iter + 1):
        jac = [[0.0] * 7 for _ in range(7)]
        for j in range(7):
            h = 1e-6 * max(1.0, abs(z[j]))
            zp, zm = list(z), list(z)
            zp[j] += h
            zm[j] -= h
            rp, rm = _residual(md, zp, mode, u, n), _residual(md, zm, mode, u, n)
            for i in range(7):
                jac[i][j] = (rp[i] - rm[i]) / (2.0 * h)
        dz = _solve(jac, [-r for r in res])
        z = [a + b for a, b in zip(z, dz)]
        res = _residual(md, z, mode, u, n)
        if max(abs(r) for r in res) < tol:
            break
    else:
        raise TrimError(f"trim did not converge in {max_iter} iterations: residual {max(abs(r) for r in res)!r}")
    theta, w, phi, v, c1, c2, dr = z
    out = dict(theta=theta, w=w, phi=phi, v=v, u=u, delta_s=0.0, delta_r=dr, n=0.0 if n is None else n,
               X=0.0, M=0.0, iterations=it, residual=max(abs(r) for r in res))
    if mode == "cruise":
        out.update(u=c1, delta_s=c2)
    elif mode == "fins":
        out.update(delta_s=c1, n=c2)
    else:
        out.update(X=c1, M=c2)
    return out
