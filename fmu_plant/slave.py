"""FMI 2.0 co-simulation slave of the AUV plant (pythonfmu).

Built into ``dist/AUVPlant.fmu`` by ``build.py``, which bundles :mod:`fmu_plant`
and :mod:`auvcore` under package names unique to the build and rewrites the
imports below to them (docs/EQUATIONS.md section 7; README "Other tools").
Only the standard library, pythonfmu and the bundled modules are imported.

Ports: :data:`fmu_plant.ports.PORTS` (inputs X, M; outputs the measured state,
the applied force and torque, the altimeter and the true position and
current); one parameter per field of :class:`fmu_plant.params.PlantParams`.
The step itself is :class:`fmu_plant.vehicle.Vehicle`, shared with the
plain-Python twin; the FMI glue is :class:`auvcore.fmi.PlantSlave` (shared with
the 6-DOF plant).
"""
from auvcore import fmi
from fmu_plant.params import PlantParams
from fmu_plant.ports import PORTS, STATES
from fmu_plant.vehicle import Vehicle

#: Most RK4 substeps one communication step may take (h / max_substep); a longer
#: step is refused instead of running for hours.
MAX_SUBSTEPS = fmi.PlantSlave.MAX_SUBSTEPS


class AUVPlant(fmi.PlantSlave):
    """Vertical-plane AUV with ocean current: eqs (1) and (3), docs/EQUATIONS.md sections 2-3."""

    author = "AUV bottom-following co-simulation developers"
    description = ("Underactuated AUV in the vertical plane with a constant ocean current "
                   "(Yang, eqs 1-3, made consistent: docs/EQUATIONS.md).")

    PARAMS = PlantParams
    PORTS = PORTS
    INITIAL_STATES = STATES

    def _make_vehicle(self, params):
        return Vehicle(params)

    def _propose(self, inputs, h):
        X, M, T1, T2 = inputs
        return self._vehicle.propose(X, M, h, T1, T2)
