"""FMI 2.0 co-simulation slave of the AUV plant (pythonfmu).

Built into ``dist/AUVPlant.fmu`` by ``build.py``, which bundles the pure
modules of :mod:`fmu_plant` under a package name unique to the build and
rewrites the imports below to it (docs/EQUATIONS.md section 7; README "Other
tools").  Only the standard library, pythonfmu and the bundled modules are
imported.

Ports: inputs X (N), M (N.m); outputs the measured state x, z, theta, u, w, q,
then X_applied, M_applied, altitude, x_true, z_true, V_c_true, theta_c_true
(docs/EQUATIONS.md section 13); one parameter per field of
:class:`fmu_plant.params.PlantParams`.  The step itself is
:class:`fmu_plant.vehicle.Vehicle`, shared with the plain-Python twin.
"""
import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real, String
from pythonfmu.enums import Fmi2Status

from fmu_controller.paths import ProfileError
from fmu_plant import spec
from fmu_plant.params import PLANT_ALL_OUTPUTS, PLANT_INPUTS, PLANT_STATES, PlantParams
from fmu_plant.vehicle import Vehicle

#: Largest |input| accepted per port (N, N.m); beyond it do_step refuses the step
#: (docs/EQUATIONS.md section 7, docs/RELIABILITY.md).  Both are about 1000 times
#: anything the law commands in the shipped scenarios.
INPUT_LIMITS = {"X": 1.0e6, "M": 1.0e7}
#: Most RK4 substeps one communication step may take (h / max_substep); a longer
#: step is refused instead of running for hours.
MAX_SUBSTEPS = 1_000_000


input_problem = spec.input_problem   # one definition for every FMU (fmu_plant/spec.py)

OUTPUT_DESCRIPTIONS = {
    "x": "Horizontal position of the vehicle (inertial frame).",
    "z": "Depth of the vehicle, positive down (inertial frame).",
    "theta": "Pitch angle, positive nose-down.",
    "u": "Surge speed relative to the water (body frame).",
    "w": "Heave speed relative to the water (body frame, positive down).",
    "q": "Pitch rate, positive nose-down.",
    "X_applied": "Surge force actually applied after saturation and rate limit.",
    "M_applied": "Pitch moment actually applied after saturation and rate limit, positive nose-down.",
    "altitude": "Altimeter: vertical distance from the vehicle down to the bottom.",
    "x_true": "True horizontal position (without measurement noise).",
    "z_true": "True depth (without measurement noise).",
    "V_c_true": "True current speed (drifts when current_sigma > 0).",
    "theta_c_true": "True current direction, from x towards z.",
}
OUTPUT_UNITS = {"x": "m", "z": "m", "theta": "rad", "u": "m/s", "w": "m/s", "q": "rad/s", "X_applied": "N",
                "M_applied": "N.m", "altitude": "m", "x_true": "m", "z_true": "m", "V_c_true": "m/s",
                "theta_c_true": "rad"}
INPUT_DESCRIPTIONS = {"X": "Surge force of the thrusters (read from the controller output X).",
                      "M": "Pitch moment of the thrusters, positive nose-down (read from the controller output M)."}
INPUT_UNITS = {"X": "N", "M": "N.m"}


class AUVPlant(Fmi2Slave):
    """Vertical-plane AUV with ocean current: eqs (1) and (3), docs/EQUATIONS.md sections 2-3."""

    author = "AUV bottom-following co-simulation developers"
    description = ("Underactuated AUV in the vertical plane with a constant ocean current "
                   "(Yang, eqs 1-3, made consistent: docs/EQUATIONS.md).")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._pp = PlantParams()
        self._vehicle = None
        makers = {"real": Real, "string": String}
        for name, default, meta in spec.describe(PlantParams):
            setattr(self, name, default)
            self.register_variable(makers[meta["kind"]](name, causality=Fmi2Causality.parameter,
                                                        variability=Fmi2Variability.fixed,
                                                        description=meta["desc"]))
        for name in PLANT_INPUTS:
            setattr(self, name, 0.0)
            self.register_variable(Real(name, causality=Fmi2Causality.input,
                                        variability=Fmi2Variability.continuous,
                                        description=INPUT_DESCRIPTIONS[name]))
        for name in PLANT_ALL_OUTPUTS:
            setattr(self, name, 0.0)
            self.register_variable(Real(name, causality=Fmi2Causality.output,
                                        variability=Fmi2Variability.continuous,
                                        description=OUTPUT_DESCRIPTIONS[name]))

    # -- initialization -------------------------------------------------------
    def _params(self):
        values = {name: getattr(self, name) for name, _, _ in spec.describe(PlantParams)}
        return spec.check(PlantParams(**values), owner=self.instance_name)

    def _publish(self, outputs):
        for name, v in zip(PLANT_ALL_OUTPUTS, outputs):
            setattr(self, name, v)

    def get_real(self, vrs):
        # Before initialization ends the outputs already are the initial state the
        # model description declares them to depend on (InitialUnknowns: x0 ... q0).
        if self._vehicle is None:
            for name in PLANT_STATES:
                setattr(self, name, getattr(self, name + "0"))
            self.x_true, self.z_true = self.x0, self.z0
            self.V_c_true, self.theta_c_true = self.V_c, self.theta_c
        return super().get_real(vrs)

    def exit_initialization_mode(self):
        try:
            self._pp = self._params()
            self._vehicle = Vehicle(self._pp)
        except (spec.ParameterError, ProfileError, ValueError) as exc:
            self.log(f"{self.instance_name}: {exc}", Fmi2Status.error)
            raise
        self._publish(self._vehicle.outputs)

    # -- stepping -------------------------------------------------------------
    def do_step(self, current_time, step_size):
        # Every refusal returns False (fmi2Discard) with a message naming the port or
        # the step, the value and the time, before any state is touched.
        if not (step_size > 0.0 and math.isfinite(step_size)):
            self.log(f"{self.instance_name}: communication step {step_size!r} at t = {current_time!r} s "
                     "must be finite and > 0; step refused, state kept", Fmi2Status.error)
            return False
        if step_size / self._pp.max_substep > MAX_SUBSTEPS:
            self.log(f"{self.instance_name}: communication step {step_size!r} s at t = {current_time!r} s "
                     f"needs more than {MAX_SUBSTEPS} substeps of max_substep = {self._pp.max_substep!r} s; "
                     "step refused, state kept", Fmi2Status.error)
            return False
        X, M = self.X, self.M
        for name, value in (("X", X), ("M", M)):
            problem = input_problem(name, value, INPUT_LIMITS[name])
            if problem is not None:
                self.log(f"{self.instance_name}: {problem} at t = {current_time!r} s; step refused, state kept",
                         Fmi2Status.discard)
                return False
        vehicle = self._vehicle
        try:
            proposal = vehicle.propose(X, M, step_size)
            new = proposal[0]
        except (ArithmeticError, ValueError) as exc:   # e.g. cos(inf) once the state has overflowed
            self.log(f"{self.instance_name}: the dynamics are undefined in the step from t = {current_time!r} s "
                     f"(h = {step_size!r} s, {type(exc).__name__}: {exc}); step refused, state kept",
                     Fmi2Status.discard)
            return False
        if not all(math.isfinite(v) for v in new):
            self.log(f"{self.instance_name}: state became non-finite in the step from t = {current_time!r} s "
                     f"(h = {step_size!r} s); step refused, state kept", Fmi2Status.discard)
            return False
        self._publish(vehicle.commit(proposal, step_size))
        return True

    # -- saved state (canGetAndSetFMUstate, canSerializeFMUstate) -------------
    def _set_fmu_state(self, state):
        """Restore the registered variables, then the checked parameter record built from them.

        The saved state (pythonfmu's dict of every registered variable) holds the
        parameters, the inputs X, M and the six states, which are the whole state
        of the plant.  ``self._pp`` is derived from the parameters at
        initialization: rebuild it, so that a state restored into another
        instance runs with the saved parameters, not with that instance's.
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
