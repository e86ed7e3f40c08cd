"""FMI co-simulation slave of the 6-DOF truth plant (pythonfmu; FMI 3.0 through the same glue).

Built into ``AUV6DOF.fmu`` (kind ``"plant6dof"`` of :mod:`harness.fmubuild`), which bundles
:mod:`fmu_6dof` and :mod:`auvcore` under names unique to the build.  Only the standard library,
pythonfmu and the bundled modules are imported.

Ports: :data:`fmu_6dof.ports.PORTS`; one parameter per field of
:class:`fmu_6dof.params.SixDofParams`.  The step is :class:`fmu_6dof.vehicle.Vehicle`; the FMI
glue is :class:`auvcore.fmi.PortSlave` (docs/EQUATIONS.md sections 7 and 17).
"""
import math

from auvcore import fmi, spec
from fmu_6dof.params import SixDofParams
from fmu_6dof.ports import PORTS
from fmu_6dof.vehicle import Vehicle

#: Most RK4 substeps one communication step may take (h / max_substep).
MAX_SUBSTEPS = 1_000_000

#: Outputs that equal a parameter of the same name + "0" before initialization ends (InitialUnknowns).
_INITIAL = ("x", "z", "theta", "u", "w", "q", "y", "psi", "phi", "v", "p", "r")


class AUV6DOF(fmi.PortSlave):
    """6-DOF AUV truth plant: Fossen's vector form with Prestero's REMUS 100 coefficients (EQUATIONS 17)."""

    author = "AUV bottom-following co-simulation developers"
    description = ("6-DOF AUV truth plant (Fossen 2021 vector form, Prestero 2001 REMUS 100 coefficients; presets "
                   "remus100 and auv160; thrusters, propeller, fins; 3-D current): docs/EQUATIONS.md section 17.")

    PARAMS = SixDofParams
    PORTS = PORTS

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._pp = SixDofParams()
        self._vehicle = None

    def get_real(self, vrs):
        if self._vehicle is None:
            for name in _INITIAL:
                setattr(self, name, getattr(self, name + "0"))
            self.x_true, self.z_true = self.x0, self.z0
            self.V_c_true, self.theta_c_true = self.V_c, self.theta_c
        return super().get_real(vrs)

    def _initialize(self, params):
        self._pp = params
        self._vehicle = Vehicle(params)
        return self._vehicle.outputs

    def _step_size_problem(self, current_time, step_size):
        problem = super()._step_size_problem(current_time, step_size)
        if problem is None and step_size / self._pp.max_substep > MAX_SUBSTEPS:
            problem = (f"communication step {step_size!r} s at t = {current_time!r} s needs more than "
                       f"{MAX_SUBSTEPS} substeps of max_substep = {self._pp.max_substep!r} s")
        return problem

    def _step(self, current_time, step_size, inputs):
        vehicle = self._vehicle
        try:
            proposal = vehicle.propose(inputs, step_size)
        except (ArithmeticError, ValueError) as exc:
            return (f"the dynamics are undefined in the step from t = {current_time!r} s "
                    f"(h = {step_size!r} s, {type(exc).__name__}: {exc})")
        if not all(math.isfinite(v) for v in proposal[0]):
            return f"state became non-finite in the step from t = {current_time!r} s (h = {step_size!r} s)"
        return vehicle.commit(proposal, step_size)

    # -- saved state (canGetAndSetFMUstate, canSerializeFMUstate) -------------
    def _set_fmu_state(self, state):
        """Restore the registered variables, then the parameter record and the vehicle's own state."""
        state = dict(state)
        saved = state.pop("_vehicle", None)
        super()._set_fmu_state(state)
        try:
            self._pp = self._params()
        except spec.ParameterError:
            self._vehicle = None
            return
        if saved is not None:
            if self._vehicle is None or self._vehicle.p != self._pp:
                self._vehicle = Vehicle(self._pp)
            self._vehicle.restore(saved)
        else:
            self._vehicle = None

    def _get_fmu_state(self):
        state = super()._get_fmu_state()
        state["_vehicle"] = self._vehicle.save() if self._vehicle is not None else None
        return state
