"""The heading autopilot FMU (HeadingAutopilot.fmu, kind "heading"; docs/EQUATIONS.md section 18).

Built once for this module by the project's build code (harness.fmubuild.build), FMI 2.0 and 3.0:

* both pass fmpy's validation; the variables are the parameter dataclass's fields and the port table, with
  units, bounds and descriptions; the declared output dependencies are the true direct feedthrough;
* driven by inputs recorded from a closed loop (the sway-yaw model of tests/core/test_heading.py, a polyline
  track, a 5 m start at 0.5 m/s: the rudder saturates, the yaw-rate limit and a corner are passed), each FMU's outputs
  equal the pure law (fmu_heading.discrete.DiscreteHeading) stepped in Python, bit for bit;
* a saved state (get/set and serialized) restores bit for bit, the active segment and the integrators with it;
* a bad parameter ends initialization with a message naming it.
"""
import json
import math
import subprocess
import sys
import pathlib

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from auvcore.spec import describe
from fmu_heading import ports
from fmu_heading.discrete import DiscreteHeading
from fmu_heading.params import HeadingParams
from harness.fmubuild import HEADING_FMU, build
from tests.core.test_heading import closed_loop
from tests.helpers import Raw, check_feedthrough_by_perturbation, forget_fmu_modules

H = 0.05
#: A polyline track: north 60 m, then north-east; the recorded run passes its corner.
WAYPOINTS = "0, 0; 60, 0; 120, 60"
HP = HeadingParams(waypoints=WAYPOINTS)


@pytest.fixture(scope="module")
def heading_fmus(tmp_path_factory):
    d = tmp_path_factory.mktemp("heading")
    fmus = {2: build("heading", d / "fmi2"), 3: build("heading", d / "fmi3", fmi=3)}
    yield fmus
    forget_fmu_modules(d)


@pytest.fixture(scope="module")
def recorded():
    """Inputs (x, y, psi, r, u) of a closed-loop run on the polyline from 5 m right of it at 0.5 m/s (the rudder
    saturates), 200 s at 20 Hz."""
    run = closed_loop(HP, 200.0, y0=5.0, u=0.5)
    assert run["saturated"].any() and run["rate_limited"].any() and run["x_track"][-1] > 80.0
    # the attitude inputs (issue 25) at 0: level flight, as the sway-yaw model flies
    return np.column_stack([run[k] if k in run else np.zeros_like(run["x"]) for k in ports.INPUTS])


def _python_outputs(inputs, hp=HP, h=H):
    """DiscreteHeading stepped as the FMU is: evaluated at the initial inputs, then advance + evaluate each step."""
    c = DiscreteHeading(hp)
    c.evaluate(tuple(inputs[0]))
    rows = [c.outputs()]
    for meas in inputs[1:]:
        c.advance(h)
        c.evaluate(tuple(meas))
        rows.append(c.outputs())
    return np.array(rows), c


class _Instance:
    """One FMU instance of either standard through fmpy (the calls the two tests below need)."""

    def __init__(self, fmu, unzip, fmi, parameters):
        md = read_model_description(str(fmu))
        self.fmi, self.vr = fmi, {v.name: v.valueReference for v in md.modelVariables}
        cls = FMU2Slave if fmi == 2 else FMU3Slave
        self.f = cls(guid=md.guid, unzipDirectory=extract(str(fmu), unzipdir=str(unzip)),
                     modelIdentifier=md.coSimulation.modelIdentifier, instanceName=f"hdg{fmi}")
        self.f.instantiate()
        if fmi == 2:
            self.f.setupExperiment(startTime=0.0)
            self.f.enterInitializationMode()
        else:
            self.f.enterInitializationMode(startTime=0.0)
        for name, value in parameters.items():
            if isinstance(value, str):
                self.f.setString([self.vr[name]], [value])
            else:
                self.set([name], [value])
        self.inputs = [self.vr[n] for n in ports.INPUTS]
        self.outputs = [self.vr[n] for n in ports.OUTPUTS]

    def set(self, vrs_or_names, values):
        vrs = [self.vr.get(v, v) for v in vrs_or_names]
        (self.f.setReal if self.fmi == 2 else self.f.setFloat64)(vrs, [float(v) for v in values])

    def get(self):
        return (self.f.getReal if self.fmi == 2 else self.f.getFloat64)(self.outputs)

    def start(self, meas):
        self.set(self.inputs, meas)
        self.f.exitInitializationMode()
        return self.get()

    def run(self, inputs, n0):
        rows = []
        for n, meas in enumerate(inputs):
            self.set(self.inputs, meas)
            self.f.doStep((n0 + n) * H, H)
            rows.append(self.get())
        return np.array(rows)

    def close(self):
        self.f.terminate()
        self.f.freeInstance()


# ----------------------------------------------------------------------------- the model description

@pytest.mark.parametrize("fmi", [2, 3])
def test_heading_fmu_passes_fmpy_validation(heading_fmus, fmi):
    f = heading_fmus[fmi]
    assert f.name == HEADING_FMU
    assert validate_fmu(str(f)) == []
    r = subprocess.run([str(pathlib.Path(sys.executable).with_name("fmpy")), "validate", str(f)],
                       capture_output=True, text=True)
    assert "No problems found." in r.stdout


@pytest.mark.parametrize("fmi", [2, 3])
def test_variables_units_bounds_and_descriptions(heading_fmus, fmi):
    md = read_model_description(str(heading_fmus[fmi]))
    assert md.coSimulation.modelIdentifier == "HeadingAutopilot"
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    byc = {c: [v.name for v in md.modelVariables if v.causality == c] for c in ("parameter", "input", "output")}
    assert byc["parameter"] == [n for n, _, _ in describe(HeadingParams)]
    assert byc["input"] == list(ports.INPUTS) == ["x", "y", "psi", "r", "u", "theta", "phi"]
    assert byc["output"] == list(ports.OUTPUTS) == ["delta_r", "N_d", "psi_d", "y_track", "x_track", "x_along"]
    units = {u.name for u in md.unitDefinitions}
    byname = {v.name: v for v in md.modelVariables}
    for v in md.modelVariables:
        if v.name == "time":
            continue
        assert v.description, v.name
        if v.type in ("Real", "Float64"):
            assert v.unit in units, v.name
    assert [byname[n].unit for n in ports.OUTPUTS] == ["rad", "N.m", "rad", "m", "m", "m"]
    assert byname["lookahead"].min == "0.0" and byname["N_uudr"].max == "0.0" and byname["Kd_psi"].unit == "N.m.s"
    assert byname["anti_windup"].type == "Boolean" and byname["waypoints"].type == "String"
    assert float(byname["N_uudr"].start) == HeadingParams().N_uudr


def test_declared_output_dependencies_match_perturbation(heading_fmus, tmp_path):
    """Perturb each input (by 1e-3) of an initialised FMU on an oblique track; see which outputs move.

    Inside every limit N_d does not read u (the yaw-rate limit max(|u|, u_min)/R_min does not bind); with the
    yaw-rate command at its limit it reads u and r only, and psi_d, y_track, x_track read x and y throughout.
    """
    chi = 0.5
    c, s = math.cos(chi), math.sin(chi)

    def point(along, cross, dpsi, r):
        # pitched 0.4 rad (the rate command scales with cos theta) and rolled 0.9 rad (inside the roll fade,
        # EQUATIONS 18.8): the moment reads both
        return dict(x=along * c - cross * s, y=along * s + cross * c, psi=chi + dpsi, r=r, u=1.0, theta=0.4,
                    phi=0.9)
    track = {"psi_d": {"x", "y"}, "y_track": {"x", "y"}, "x_track": {"x", "y"}, "x_along": {"x", "y"}}
    check_feedthrough_by_perturbation(heading_fmus[2], ports, point(10.0, 0.2, -0.02, 0.003), tmp_path / "a",
                                      parameters={"track_chi": chi},
                                      expected={"delta_r": {"x", "y", "psi", "r", "u", "theta", "phi"},
                                                "N_d": {"x", "y", "psi", "r", "theta", "phi"}, **track})
    check_feedthrough_by_perturbation(heading_fmus[2], ports, point(10.0, 7.0, 0.0, -0.03), tmp_path / "b",
                                      parameters={"track_chi": chi},
                                      expected={"delta_r": {"r", "u", "theta", "phi"},
                                                "N_d": {"r", "u", "theta", "phi"}, **track})


# ----------------------------------------------------------------------------- the FMU equals the pure law

@pytest.mark.parametrize("fmi", [2, 3])
def test_fmu_driven_by_recorded_inputs_equals_the_pure_law_bit_for_bit(heading_fmus, recorded, tmp_path, fmi):
    expected, c = _python_outputs(recorded)
    assert c.segment == 1                                   # the run passed the corner
    inst = _Instance(heading_fmus[fmi], tmp_path / "u", fmi, {"waypoints": WAYPOINTS})
    try:
        first = np.array([inst.start(recorded[0])])
        got = np.vstack([first, inst.run(recorded[1:], 0)])
    finally:
        inst.close()
    assert got.shape == expected.shape
    assert got.tobytes() == expected.tobytes()
    assert np.max(np.abs(got[:, 0])) == HP.delta_max         # the recorded run saturates the rudder


def test_saved_state_restores_and_serializes_bit_for_bit(heading_fmus, recorded, tmp_path):
    """Saved before the corner (segment 0) and restored after the run passed it (segment 1), with the integrators."""
    inst = _Instance(heading_fmus[2], tmp_path / "u", 2, {"waypoints": WAYPOINTS})
    try:
        inst.start(recorded[0])
        inst.run(recorded[1:700], 0)
        saved = inst.f.getFMUstate()
        blob = bytes(inst.f.serializeFMUstate(saved))
        state = json.loads(blob)
        assert {"_segment", "_integrals", "_along", "_meas_eval", "_dirty", *ports.INPUTS} <= set(state)
        assert state["_segment"] == 0
        first = inst.run(recorded[700:], 699)
        after = json.loads(bytes(inst.f.serializeFMUstate(inst.f.getFMUstate())))
        assert after["_segment"] == 1 and all(a != b for a, b in zip(after["_integrals"], state["_integrals"]))
        inst.f.setFMUstate(saved)
        assert inst.run(recorded[700:], 699).tobytes() == first.tobytes()
        inst.f.setFMUstate(inst.f.deSerializeFMUstate(blob))
        assert inst.run(recorded[700:], 699).tobytes() == first.tobytes()
        inst.f.freeFMUstate(saved)
    finally:
        inst.close()
    expected, _ = _python_outputs(recorded)
    assert first.tobytes() == expected[700:].tobytes()


@pytest.mark.parametrize("name, value, bound", [("lookahead", -1.0, "> 0.0"), ("delta_max", 0.0, "> 0.0"),
                                                ("waypoints", "0, 0; 0, 0", "'x0, y0; x1, y1; ...'")])
def test_a_bad_parameter_ends_initialization_naming_it(heading_fmus, tmp_path, name, value, bound):
    f = heading_fmus[2]
    inst = Raw(f, extract(str(f), unzipdir=str(tmp_path / "u")), "hdg", params={name: value},
               inputs=dict(x=0.0, y=0.0, psi=0.0, r=0.0, u=1.0))
    try:
        with pytest.raises(Exception) as e:
            inst.init()
        assert getattr(e.value, "status", None) in (3, 4)     # pythonfmu 0.7 reports the raise as fmi2Fatal
        msgs = [m for _, status, m in inst.log if status == 3]   # logged at error level by the glue
        assert any(f"parameter hdg.{name} = {value!r} violates bound {bound}" in m for m in msgs), msgs
    finally:
        inst.close()


def test_slave_refuses_bad_inputs_and_keeps_its_state():
    """The shared glue on the heading slave object itself: a NaN or out-of-limit input refuses the step
    (fmi2Discard), the integrators, the segment and the outputs stay as they were."""
    from fmu_heading.slave import HeadingAutopilot
    sl = HeadingAutopilot(instance_name="hdg")
    vr = {v.name: k for k, v in sl.vars.items()}
    outs = [vr[n] for n in ports.OUTPUTS]
    sl.set_real([vr[n] for n in ports.INPUTS], [1.0, 0.3, -0.02, 0.0, 1.0, 0.0, 0.0])
    sl.exit_initialization_mode()
    assert sl.do_step(0.0, H) and sl.do_step(H, H)
    before = (sl._ctrl.segment, list(sl._ctrl.integrals), sl.get_real(outs))
    assert before[1] != [0.0, 0.0]
    for name, bad, text in (("psi", math.nan, "input psi = nan is not finite"),
                            ("u", 60.0, "input u = 60.0 exceeds the limit |u| <= 50")):
        sl.set_real([vr[name]], [bad])
        assert sl.do_step(2 * H, H) is False
        assert f"{text} at t = {2 * H!r} s; step refused, state kept" in sl._get_log_queue()[-1].msg
        sl.set_real([vr["psi"], vr["u"]], [-0.02, 1.0])
        assert (sl._ctrl.segment, list(sl._ctrl.integrals), sl.get_real(outs)) == before
    assert sl.do_step(2 * H, H)
