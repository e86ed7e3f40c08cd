"""FMI 2.0 co-simulation slave of the AUV plant (pythonfmu).

Built into ``dist/AUVPlant.fmu`` by ``build.py``, which bundles the pure
modules of :mod:`fmu_plant` under a package name unique to the build and
rewrites the imports below to it (docs/EQUATIONS.md section 7; README "Other
tools").  Only the standard library, pythonfmu and the bundled modules are
imported.

Ports: inputs X (N), M (N.m); outputs the measured state x, z, theta, u, w, q;
one parameter per field of :class:`fmu_plant.params.PlantParams`.
"""
import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.enums import Fmi2Status

from fmu_plant import dynamics, spec
from fmu_plant.params import PLANT_INPUTS, PLANT_OUTPUTS, PlantParams

#: Largest |input| accepted per port; beyond it do_step refuses the step (issue: reliability).
INPUT_LIMITS = {"X": 1.0e6, "M": 1.0e7}

OUTPUT_DESCRIPTIONS = {
    "x": "Horizontal position of the vehicle (inertial frame).",
    "z": "Depth of the vehicle, positive down (inertial frame).",
    "theta": "Pitch angle, positive nose-down.",
    "u": "Surge speed relative to the water (body frame).",
    "w": "Heave speed relative to the water (body frame, positive down).",
    "q": "Pitch rate, positive nose-down.",
}
OUTPUT_UNITS = {"x": "m", "z": "m", "theta": "rad", "u": "m/s", "w": "m/s", "q": "rad/s"}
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
        for name, default, meta in spec.describe(PlantParams):
            setattr(self, name, default)
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.fixed, description=meta["desc"]))
        for name in PLANT_INPUTS:
            setattr(self, name, 0.0)
            self.register_variable(Real(name, causality=Fmi2Causality.input,
                                        variability=Fmi2Variability.continuous,
                                        description=INPUT_DESCRIPTIONS[name]))
        for name in PLANT_OUTPUTS:
            setattr(self, name, 0.0)
            self.register_variable(Real(name, causality=Fmi2Causality.output,
                                        variability=Fmi2Variability.continuous,
                                        description=OUTPUT_DESCRIPTIONS[name]))

    # -- initialization -------------------------------------------------------
    def _params(self):
        values = {name: getattr(self, name) for name, _, _ in spec.describe(PlantParams)}
        return spec.check(PlantParams(**values), owner=self.instance_name)

    def exit_initialization_mode(self):
        try:
            self._pp = self._params()
        except spec.ParameterError as exc:
            self.log(str(exc), Fmi2Status.error)
            raise
        pp = self._pp
        self.x, self.z, self.theta, self.u, self.w, self.q = pp.x0, pp.z0, pp.theta0, pp.u0, pp.w0, pp.q0

    # -- stepping -------------------------------------------------------------
    def do_step(self, current_time, step_size):
        if not (step_size > 0.0 and math.isfinite(step_size)):
            self.log(f"{self.instance_name}: communication step {step_size!r} at t = {current_time!r} s "
                     "must be finite and > 0", Fmi2Status.error)
            return False
        X, M = self.X, self.M
        for name, value in (("X", X), ("M", M)):
            if not (isinstance(value, float) and math.isfinite(value)) or abs(value) > INPUT_LIMITS[name]:
                self.log(f"{self.instance_name}: input {name} = {value!r} at t = {current_time!r} s is not "
                         f"finite or exceeds |{name}| <= {INPUT_LIMITS[name]:g}; step refused, state kept",
                         Fmi2Status.discard)
                return False
        state = (self.x, self.z, self.theta, self.u, self.w, self.q)
        new = dynamics.integrate(state, X, M, self._pp, step_size)
        if not all(math.isfinite(v) for v in new):
            self.log(f"{self.instance_name}: state became non-finite in the step from t = {current_time!r} s "
                     f"(h = {step_size!r} s); step refused, state kept", Fmi2Status.discard)
            return False
        self.x, self.z, self.theta, self.u, self.w, self.q = new
        return True
