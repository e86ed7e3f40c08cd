"""FMI 2.0 co-simulation slave of the adaptive bottom-following controller (pythonfmu).

Built into ``dist/BottomFollowingController.fmu`` by ``build.py``, which
bundles :mod:`fmu_controller` and :mod:`auvcore` under package names unique to
the build and rewrites the imports below to them.

Semantics of a communication step (docs/EQUATIONS.md section 7): the outputs
are a direct-feedthrough function of the inputs and the internal state; they
are recomputed lazily when an input has been set and an output is read, and
at the end of every ``do_step``.  ``do_step`` first advances the internal
state (s and the 13 estimates) by one explicit Euler step with the rates of
the evaluation that produced the latest outputs, then evaluates the law once
at the new state with the inputs present; with ``design = "sampled"`` the
step integration and the evaluation are those of docs/EQUATIONS.md section 14
(:class:`fmu_controller.sampled_design.SampledDesign`).  That glue (ports, lazy
feedthrough, input and parameter checks, refusals, saved state) is
:class:`auvcore.fmi.ControllerSlave`, shared with the baseline controller;
the ports are :data:`fmu_controller.ports.PORTS`.
"""
from auvcore import fmi
from fmu_controller.current_observer import CurrentObserver
from fmu_controller.discrete import DiscreteController
from fmu_controller.params import ControllerParams
from fmu_controller.ports import ESTIMATES, PORTS


class BottomFollowingController(fmi.ControllerSlave):
    """Adaptive bottom-following law of Yang, made consistent (docs/EQUATIONS.md sections 4-6)."""

    author = "AUV bottom-following co-simulation developers"
    description = ("Nonlinear adaptive bottom-following controller (Yang, eqs 8-15, made consistent: "
                   "docs/EQUATIONS.md).")

    PARAMS = ControllerParams
    PORTS = PORTS
    EXTRA_STATE_KEYS = ("_observer", "_design", "_terrain", "_mission")

    def _make_controller(self, params):
        return DiscreteController(params)

    def _extra_state(self):
        obs, des, ter, mis = self._ctrl.observer, self._ctrl.design, self._ctrl.terrain, self._ctrl.mission
        return {"_observer": obs.state() if obs is not None else None,
                "_design": des.state() if des is not None else None,
                "_terrain": ter.state() if ter is not None else None,
                "_mission": mis.state() if mis is not None else None}

    def _restore_internal(self, extra):
        ctrl = self._ctrl
        ctrl.s = self.s
        ctrl.theta_hat = [getattr(self, n) for n in ESTIMATES]
        terrain = extra.get("_terrain")
        if terrain is not None and ctrl.terrain is not None:           # the terrain estimate and the path built
            ctrl.terrain.restore(terrain)
        mission = extra.get("_mission")
        if mission is not None and ctrl.mission is not None:           # the phase, its clock and the abort latch
            ctrl.mission.restore(mission)
            ctrl._apply_phase()
        design = extra.get("_design")
        if design is not None and ctrl.design is not None:             # filter, compensators, hold
            ctrl.design.restore(design)
        observer = extra.get("_observer")
        if observer is not None and self._meas_eval is not None:   # the current observer's saved state
            cp = ctrl.cp
            ctrl.observer = CurrentObserver(cp.L1, cp.L2, *observer["p_hat"], observer["c_hat"])
