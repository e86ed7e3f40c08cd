"""FMI co-simulation slave of the 6-DOF truth plant (pythonfmu; FMI 3.0 through the same glue).

Built into ``AUV6DOF.fmu`` (kind ``"plant6dof"`` of :mod:`harness.fmubuild`), which bundles
:mod:`fmu_6dof` and :mod:`auvcore` under names unique to the build.  Only the standard library,
pythonfmu and the bundled modules are imported.

Ports: :data:`fmu_6dof.ports.PORTS`; one parameter per field of
:class:`fmu_6dof.params.SixDofParams`.  The step is :class:`fmu_6dof.vehicle.Vehicle`; the FMI
glue is :class:`auvcore.fmi.PlantSlave`, shared with the 3-DOF plant (docs/EQUATIONS.md 7, 17).
"""
from auvcore import fmi
from fmu_6dof.params import SixDofParams
from fmu_6dof.ports import PORTS
from fmu_6dof.vehicle import Vehicle


class AUV6DOF(fmi.PlantSlave):
    """6-DOF AUV truth plant: Fossen's vector form with Prestero's REMUS 100 coefficients (EQUATIONS 17)."""

    author = "AUV bottom-following co-simulation developers"
    description = ("6-DOF AUV truth plant (Fossen 2021 vector form, Prestero 2001 REMUS 100 coefficients; presets "
                   "remus100 and auv160; thrusters, propeller, fins; 3-D current): docs/EQUATIONS.md section 17.")

    PARAMS = SixDofParams
    PORTS = PORTS
    INITIAL_STATES = ("x", "z", "theta", "u", "w", "q", "y", "psi", "phi", "v", "p", "r")

    def _make_vehicle(self, params):
        return Vehicle(params)
