"""Jacobians straight from the FMUs, against the equation route (docs/EQUATIONS.md 25.5; issue 28 item 5).

For each FMU of a scenario's system, at its initial state (the scenario's start, noise and seabed
off), the one-step Jacobians a co-simulation master can take from any FMU that can save and
restore its state:

* ``dy/du``: the outputs after one macro step h against the inputs held over it (plant), or the
  outputs against the inputs (a controller's direct feedthrough) and after one step
  (``fmi2GetFMUstate`` before each perturbed step, ``fmi2SetFMUstate`` after it: central
  differences, step :data:`FMU_STEP` x max(1, |u_j|));
* ``dy/dx0``: the outputs after one step against the initial state, through the start-value
  parameters of the states (x0, z0, ..., re-initialised by ``fmi2Reset`` for each perturbation),
  where the FMU has them (the plants).

The equation route is the same quantity from :mod:`harness.stability.kinds` (the python-control
system's update and output, the slaves' own code).  The agreement is row-normalised (the largest
|difference| in a row over the row's largest |entry|).

What a third-party FMU needs for this route: ``canGetAndSetFMUstate`` (the input Jacobians); for
the state Jacobian, start values of its states exposed as parameters (or
``providesDirectionalDerivative`` in model exchange); no more: the analysis of the loop is then
built from these input-output Jacobians of each FMU in the system file.
"""
import numpy as np

__all__ = ["fmu_jacobians", "FMU_STEP", "PLANT_STATE_PARAMS"]

#: Relative central-difference step of the FMU route.
FMU_STEP = 1e-6
#: The 6-DOF plant's start-value parameters of its body state, and the outputs compared.
PLANT_STATE_PARAMS = ("x0", "y0", "z0", "phi0", "theta0", "psi0", "u0", "v0", "w0", "p0", "q0", "r0")
_PLANT_OUT = ("x", "z", "theta", "u", "w", "q", "y", "psi", "phi", "v", "p", "r")


class _FMU:
    """A fmpy FMU2Slave with its variables by name and the scenario's parameters."""

    def __init__(self, path, role, params, h):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave
        self.path = path
        self.md = read_model_description(str(path))
        self.dir = extract(str(path))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=role)
        self.params, self.h = params, h
        self.fmu.instantiate()
        self.init()

    def init(self, changes=None):
        from harness.engines.cosim import _param_values
        vals = _param_values(self.params)
        vals.update(changes or {})
        missing = [n for n in vals if n not in self.vars]
        if missing:
            from harness.stability.systems import StabilityError
            raise StabilityError(f"{self.path}: this FMU has no variable {', '.join(repr(n) for n in missing)} that the "
                                 f"{type(self.params).__name__} of this tree sets: it was built from older sources; "
                                 "rebuild it (auvbf build --out DIR)")
        f = self.fmu
        f.setupExperiment(startTime=0.0)
        for name, value in vals.items():
            v = self.vars[name]
            if v.type == "String":
                f.setString([v.valueReference], [str(value)])
            elif v.type == "Boolean":
                f.setBoolean([v.valueReference], [bool(value)])
            else:
                f.setReal([v.valueReference], [float(value)])
        f.enterInitializationMode()
        f.exitInitializationMode()

    def vr(self, names):
        return [self.vars[n].valueReference for n in names]

    def set(self, names, values):
        """Set the inputs ``names`` to ``values``: one call per port type (Real, Integer, Boolean: EQUATIONS 7.1),
        a flag or a counter converted to its type (1.0 -> true, 3.0 -> 3)."""
        from harness.engines.system import port_type
        groups = {"Real": ([], [], float, self.fmu.setReal), "Integer": ([], [], int, self.fmu.setInteger),
                  "Boolean": ([], [], bool, self.fmu.setBoolean)}
        for n, x in zip(names, values):
            vrs, vals, conv, _ = groups[port_type(self.vars[n])]
            vrs.append(self.vars[n].valueReference)
            vals.append(conv(float(x)))
        for vrs, vals, _, setter in groups.values():
            if vrs:
                setter(vrs, vals)

    def close(self):
        import shutil
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def _rel(J1, J2, floor=1e-9):
    """Largest |J1 - J2| of each row over the row's largest |J2| (at least ``floor`` x the largest entry)."""
    scale = np.maximum(np.max(np.abs(J2), axis=1), floor * max(1e-300, float(np.max(np.abs(J2))) if J2.size else 1.0))
    return float(np.max(np.max(np.abs(J1 - J2), axis=1) / scale)) if J1.size else 0.0


def fmu_jacobians(scenario, fmu_dir="dist", h=None):
    """FMU-route and equation-route one-step Jacobians of every FMU of the scenario's system (dict per role).

    Parameters
    ----------
    scenario : harness.scenario.Scenario
    fmu_dir : path
        Folder of the built FMUs.
    h : float, optional
        Macro step (s; default the scenario's).
    """
    import dataclasses
    import pathlib

    from harness.engines.cosim import role_parameters
    from harness.engines.system import fmu_kind, read_system
    from harness.stability.kinds import adapter
    from harness.stability.truth import _quiet
    h = float(scenario.step_s if h is None else h)
    desc = read_system(scenario.system)
    params = role_parameters(scenario, desc)
    kinds = {r: fmu_kind(f) for r, f in desc.fmus.items()}
    plant = next(r for r, k in kinds.items() if k == "plant6dof")
    pp = _quiet(params[plant])
    ad_p = adapter("plant6dof", pp)
    y0 = ad_p.output(ad_p.read())                 # the plant's initial outputs: the controllers' inputs
    out = {}
    for role, f in desc.fmus.items():
        kind = kinds[role]
        p = pp if role == plant else params[role]
        if kind == "controller":
            p = dataclasses.replace(p, estimate_current=False)
        fm = _FMU(pathlib.Path(fmu_dir) / f, role, p, h)
        ad = adapter(kind, p, path=None, h=h)
        try:
            inputs = list(ad.inputs)
            if role == plant:
                ins = [n for n in ("X", "M", "T1", "T2", "delta_s", "n_prop", "delta_r") if n in inputs]
                u0 = np.zeros(len(ad.inputs))
                outs = list(_PLANT_OUT)
            else:
                u0 = np.array([y0[ad_p.outputs.index(n)] if n in ad_p.outputs else 0.0 for n in inputs])
                ins = [dp for (s, sp), (d, dp) in desc.connections if d == role and s == plant
                       and dp in ("x", "y", "z", "theta", "u", "w", "q", "psi", "r")]
                outs = ["delta_r"] if kind == "heading" else ["X", "M", "T1", "T2", "delta_s", "n_prop"]
            in_idx = [inputs.index(n) for n in ins]
            out_idx = [list(ad.outputs).index(n) for n in outs]
            fmu = fm.fmu
            vr_out = fm.vr(outs)
            if role != plant:
                # one warm-up step in both routes, so that the sampled design holds a step length h and an s rate
                fm.set(inputs, u0)
                fmu.getReal(vr_out)
                fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=h)
                ad.obj.evaluate(tuple(u0))
                ad.obj.advance(h)
            x_eq = np.array(ad.read(), dtype=float)

            def fmu_step(u):
                st = fmu.getFMUstate()
                fm.set(inputs, u)
                fmu.getReal(vr_out)           # the controllers evaluate lazily: the step advances with this evaluation
                fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=h)
                y = np.array(fmu.getReal(vr_out))
                fmu.setFMUstate(st)
                fmu.freeFMUstate(st)
                return y

            def eq_step(u):
                x1 = ad.update(x_eq, u, h)
                return np.array(ad.output(x1, u), dtype=float)[out_idx]

            def fmu_feed(u):
                st = fmu.getFMUstate()
                fm.set(inputs, u)
                y = np.array(fmu.getReal(vr_out))
                fmu.setFMUstate(st)
                fmu.freeFMUstate(st)
                return y

            def eq_feed(u):
                return np.array(ad.output(x_eq, u), dtype=float)[out_idx]

            def jac(fun):
                J = np.zeros((len(outs), len(in_idx)))
                for c, i in enumerate(in_idx):
                    d = FMU_STEP * max(1.0, abs(u0[i]))
                    up, um = u0.copy(), u0.copy()
                    up[i] += d
                    um[i] -= d
                    J[:, c] = (fun(up) - fun(um)) / (2 * d)
                return J

            J_fmu, J_eq = jac(fmu_step), jac(eq_step)
            rec = {"kind": kind, "inputs": ins, "outputs": outs, "step_s": h, "fd_step_rel": FMU_STEP,
                   "dy_du_step_fmu": J_fmu.tolist(), "dy_du_step_equations": J_eq.tolist(),
                   "dy_du_step_rel_diff": _rel(J_fmu, J_eq)}
            if role != plant:
                Jf, Je = jac(fmu_feed), jac(eq_feed)
                rec.update({"dy_du_feedthrough_rel_diff": _rel(Jf, Je), "dy_du_feedthrough_fmu": Jf.tolist()})
            else:
                names = PLANT_STATE_PARAMS
                base = {n: float(getattr(pp, n)) for n in names}
                Jf = np.zeros((len(outs), len(names)))
                Je = np.zeros_like(Jf)
                for c, n in enumerate(names):
                    d = FMU_STEP * max(1.0, abs(base[n]))
                    cols = []
                    for sgn in (1, -1):
                        ch = {n: base[n] + sgn * d}
                        fmu.reset()
                        fm.init(ch)
                        fm.set(inputs, u0)
                        fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=h)
                        yf = np.array(fmu.getReal(fm.vr(outs)))
                        ae = adapter("plant6dof", dataclasses.replace(pp, **ch))
                        ye = np.array(ae.output(ae.update(ae.read(), u0, h)), dtype=float)[out_idx]
                        cols.append((yf, ye))
                    Jf[:, c] = (cols[0][0] - cols[1][0]) / (2 * d)
                    Je[:, c] = (cols[0][1] - cols[1][1]) / (2 * d)
                rec.update({"state_params": list(names), "dy_dx0_rel_diff": _rel(Jf, Je),
                            "dy_dx0_fmu": Jf.tolist(), "dy_dx0_equations": Je.tolist()})
            out[role] = rec
        finally:
            fm.close()
    return out
