"""The adaptive controller FMU with actuators = "fins" (docs/EQUATIONS.md 19.3) and the known restoring
moment (19.4), through fmpy on the FMU built by the project's build code."""
import math

from fmpy import extract

from tests.helpers import Raw, check_feedthrough_by_perturbation

BASE_IN = dict(x=3.0, z=36.0, theta=0.4, u=0.8, w=0.05, q=-0.2, X_applied=5.0, M_applied=-2.0,
               altitude=7.0, altitude_valid=1.0, range_forward=8.5, range_forward_valid=1.0,
               altitude_count=3.0, range_forward_count=3.0)


def test_fin_commands_depend_on_the_measured_state_and_the_thrusts_vanish(controller_fmu, tmp_path):
    """The paper design with fins: delta_s and n_prop move with all six measured inputs (M, X and u),
    T1, T2 are 0; an authority and a propeller large enough that nothing clips at this state."""
    from fmu_controller import ports
    expected = dict(ports.PAPER_FEEDTHROUGH)
    expected.update({"delta_s": ports.MEASURED, "n_prop": ports.MEASURED, "T1": (), "T2": ()})
    check_feedthrough_by_perturbation(controller_fmu, ports, BASE_IN, tmp_path / "c", expected=expected,
                                      parameters={"actuators": "fins", "M_uuds": -1.0e5, "prop_D": 0.3})


def _outputs(controller_fmu, tmp_path, parameters, names):
    """The outputs ``names`` of an initialised controller FMU with ``parameters`` and the inputs BASE_IN."""
    r = Raw(controller_fmu, extract(str(controller_fmu), unzipdir=str(tmp_path)), "fins", params=parameters,
            inputs=BASE_IN).init()
    try:
        return r.get(names)
    finally:
        r.close()


def test_fin_commands_and_known_restoring_moment_through_the_fmu(controller_fmu, tmp_path):
    names = ["X", "M", "T1", "T2", "delta_s", "n_prop", "q_d"]
    off = _outputs(controller_fmu, tmp_path / "a", {"design": "sampled"}, names)
    assert off["delta_s"] == 0.0 and off["n_prop"] == 0.0
    on = _outputs(controller_fmu, tmp_path / "b", {"design": "sampled", "actuators": "fins", "W_zG_known": 53.5},
                  names)
    assert on["T1"] == 0.0 and on["T2"] == 0.0
    # the torque differs by W_zG sin(theta) at the first evaluation (no prediction yet), nothing else
    assert abs(on["M"] - off["M"] - 53.5 * math.sin(BASE_IN["theta"])) <= 1e-12 * abs(on["M"])
    assert on["X"] == off["X"] and on["q_d"] == off["q_d"]
    # and the commands are the allocation's (auvcore.allocation.allocate_fins) of that X, M at u
    from auvcore.allocation import allocate_fins
    from fmu_controller.params import ControllerParams
    delta, n, _, _ = allocate_fins(on["X"], on["M"], BASE_IN["u"], ControllerParams())
    assert (on["delta_s"], on["n_prop"]) == (delta, n)
