"""FMI 2.0 co-simulation slave of the AUV plant (pythonfmu).

Built into ``dist/AUVPlant.fmu`` by ``build.py``, which bundles :mod:`fmu_plant`
and :mod:`auvcore` under package names unique to the build and rewrites the
imports below to them (docs/EQUATIONS.md section 7; README "Other tools").
Only the standard library, pythonfmu and the bundled modules are imported.

Ports: :data:`fmu_plant.ports.PORTS` (inputs X, M; outputs the measured state,
the applied force and torque, the altimeter and the true position and
current); one parameter per field of :class:`fmu_plant.params.PlantParams`.
The step itself is :class:`fmu_plant.vehicle.Vehicle`, shared with the
plain-Python twin; the FMI glue is :class:`auvcore.fmi.PortSlave`.
"""
import math

from auvcore import fmi, spec
from fmu_plant.params import PlantParams
from fmu_plant.ports import PORTS, STATES
from fmu_plant.vehicle import Vehicle

#: Most RK4 substeps one communication step may take (h / max_substep); a longer
#: step is refused instead of running for hours.
MAX_SUBSTEPS = 1_000_000


class AUVPlant(fmi.PortSlave):
    """Vertical-plane AUV with ocean current: eqs (1) and (3), docs/EQUATIONS.md sections 2-3."""

    author = "AUV bottom-following co-simulation developers"
    description = ("Underactuated AUV in the vertical plane with a constant ocean current "
                   "(Yang, eqs 1-3, made consistent: docs/EQUATIONS.md).")

    PARAMS = PlantParams
    PORTS = PORTS

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._pp = PlantParams()
        self._vehicle = None

    def get_real(self, vrs):
        # Before initialization ends the outputs already are the initial state the
        # model description declares them to depend on (InitialUnknowns: x0 ... q0).
        if self._vehicle is None:
            for name in STATES:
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
        X, M, T1, T2 = inputs
        vehicle = self._vehicle
        try:
            proposal = vehicle.propose(X, M, step_size, T1, T2)
        except (ArithmeticError, ValueError) as exc:   # e.g. cos(inf) once the state has overflowed
            return (f"the dynamics are undefined in the step from t = {current_time!r} s "
                    f"(h = {step_size!r} s, {type(exc).__name__}: {exc})")
        if not all(math.isfinite(v) for v in proposal[0]):
            return f"state became non-finite in the step from t = {current_time!r} s (h = {step_size!r} s)"
        return vehicle.commit(proposal, step_size)

    # -- saved state (canGetAndSetFMUstate, canSerializeFMUstate) -------------
    def _set_fmu_state(self, state):
        """Restore the registered variables, then the checked parameter record built from them.

        pythonfmu's saved state holds every registered variable (the parameters,
        the inputs, the outputs); the vehicle's own state (true state, applied
        commands, current drift and noise generators) is saved beside it.
        ``self._pp`` is derived from the parameters at initialization: it is
        rebuilt, so that a state restored into another instance runs with the
        saved parameters, not with that instance's.
        """
        state = dict(state)
        saved = state.pop("_vehicle", None)
        super()._set_fmu_state(state)
        try:
            self._pp = self._params()
        except spec.ParameterError:
            self._vehicle = None
            return  # a state saved before initialization; exit_initialization_mode checks the values
        if saved is not None:
            if self._vehicle is None or self._vehicle.pp != self._pp:
                self._vehicle = Vehicle(self._pp)
            self._vehicle.restore(saved)
        else:
            self._vehicle = None

    def _get_fmu_state(self):
        state = super()._get_fmu_state()
        state["_vehicle"] = self._vehicle.save() if self._vehicle is not None else None
        return state
