"""Reliability: bad input, faults mid-run, determinism and no lost results.

Every case here is a row of the table in docs/RELIABILITY.md.  Layers:

1. parameters: refused by the FMUs at initialization, by the scenario loader
   and by the harness, with the parameter, its value and its bound;
2. inputs: refused by do_step (fmi2Discard) with port, value and time, state kept;
3. singular and edge cases of the law;
4. profile files;
5. faults mid-run: deliberately faulty FMUs built into temp folders, an error
   status, Ctrl-C (hook and a real SIGINT), atomic result files;
6. determinism, two instances in one process, 500 short runs.

The property-based and fuzz tests are in tests/test_fuzz.py.
"""
import dataclasses
import gc
import hashlib
import json
import math
import os
import pathlib
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import textwrap
import threading

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from fmu_controller import law
from fmu_controller.params import ControllerParams
from fmu_controller.ports import INPUTS as CONTROLLER_INPUTS
from auvcore.paths import EXTENSION, ProfileError, make_path, read_profile
from auvcore.ports import limits
from fmu_controller.ports import PORTS as _PORTS_fmu_controller
CONTROLLER_LIMITS = limits(_PORTS_fmu_controller)
from fmu_plant.params import PlantParams
from fmu_plant.ports import OUTPUTS as PLANT_ALL_OUTPUTS
from fmu_plant.ports import INPUTS as PLANT_INPUTS
from fmu_plant.ports import STATES as PLANT_OUTPUTS
from auvcore.ports import limits
from fmu_plant.ports import PORTS as _PORTS_fmu_plant
PLANT_LIMITS = limits(_PORTS_fmu_plant)
from auvcore.spec import ParameterError, describe
from harness import cosim
from harness.cli import main, simulate
from harness.cosim import DIVERGENCE_LIMIT_M, _callbacks, run_cosim
from harness.fmubuild import CONTROLLER_FMU, PLANT_FMU
from harness.results import FILE_MODE, atomic_write_bytes, read_csv, write_json
from harness.sampled import RESULT_COLUMNS
from harness.scenario import SCENARIO_DIR, load_scenario

H = 0.01          # s, communication step of the short runs here
T_FAULT = 0.1     # s, time from which the faulty plants misbehave (the step from t = 0.1 fails)


# =============================================================================================
# Helpers
# =============================================================================================

def _toml(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    return repr(float(v))


def scenario_file(tmp_path, t_end=None, fname="case.toml", **tables):
    """slope.toml with ``t_end`` and per-table overrides (``plant={...}``, ``controller={...}``)."""
    if t_end is not None:
        tables.setdefault("scenario", {})["t_end"] = t_end
    out, table = [], None
    for line in (SCENARIO_DIR / "slope.toml").read_text(encoding="utf-8").splitlines():
        m = re.match(r"\[(\w+)\]\s*$", line)
        if m:
            table = m.group(1)
            out.append(line)
            out.extend(f"{k} = {_toml(v)}" for k, v in tables.get(table, {}).items())
            continue
        key = line.split("=", 1)[0].strip() if "=" in line and not line.lstrip().startswith("#") else None
        if key is not None and key in tables.get(table, {}):
            continue
        out.append(line)
    p = tmp_path / fname
    p.write_text("\n".join(out) + "\n", encoding="utf-8")
    return p


def one_line(text):
    # warnings (e.g. an FMU folder built from other sources) are not part of the error
    lines = [ln for ln in text.strip().splitlines() if not ln.startswith("auvbf: warning:")]
    assert len(lines) == 1, f"expected one line, got {lines!r}"
    assert "Traceback" not in text
    return lines[0]


class Raw:
    """One FMU instance through fmpy with its log captured; ``step`` returns the raw fmi2Status.

    ``close`` follows the FMI 2.0 state machine as harness.cosim does: nothing after
    fmi2Fatal (pythonfmu 0.7.0 crashes the process later if such an instance is freed),
    fmi2FreeInstance only after fmi2Error or before initialization.
    """

    def __init__(self, fmu_file, unzip, name, params=None, inputs=None):
        self.md = read_model_description(str(fmu_file))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.outputs = [v.name for v in self.md.modelVariables if v.causality == "output"]
        self.log = []
        self.worst = 0
        self.initialized = False
        self.f = FMU2Slave(guid=self.md.guid, unzipDirectory=unzip,
                           modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.f.instantiate(callbacks=_callbacks(self.log), loggingOn=True)
        self.f.setupExperiment(startTime=0.0)
        for k, v in (params or {}).items():
            if isinstance(v, str):
                self.f.setString([self.vr[k]], [v])
            else:
                self.f.setReal([self.vr[k]], [float(v)])
        if inputs:
            self.set(inputs)
        self.f.enterInitializationMode()

    def init(self):
        try:
            self.f.exitInitializationMode()
        except Exception as exc:
            self.worst = max(self.worst, getattr(exc, "status", 3))
            raise
        self.initialized = True
        return self

    def set(self, values):
        self.f.setReal([self.vr[k] for k in values], [float(v) for v in values.values()])

    def get(self, names=None):
        names = names or self.outputs
        return dict(zip(names, self.f.getReal([self.vr[k] for k in names])))

    def step(self, t, h):
        status = self.f._functions["fmi2DoStep"](self.f.component, t, h, 1)
        self.worst = max(self.worst, status)
        return status

    def close(self):
        if self.worst >= 4:
            return
        if self.initialized and self.worst < 3:
            self.f.terminate()
        self.f.freeInstance()


def forget_fmu_modules(root):
    """Drop the modules an FMU imported from under ``root`` and its folders on sys.path.

    FMUs import their bundled packages into this process (FMI-FACTS.md); without this a
    later test would run the copy imported from this module's unzip folder.
    """
    root = str(root)
    for name in [n for n, m in sys.modules.items() if str(getattr(m, "__file__", "") or "").startswith(root)]:
        del sys.modules[name]
    sys.path[:] = [p for p in sys.path if not str(p).startswith(root)]


@pytest.fixture(scope="module")
def unzipped(plant_fmu, controller_fmu, tmp_path_factory):
    d = tmp_path_factory.mktemp("unzipped")
    yield {"plant": (plant_fmu, extract(str(plant_fmu), unzipdir=str(d / "plant"))),
           "controller": (controller_fmu, extract(str(controller_fmu), unzipdir=str(d / "controller")))}
    forget_fmu_modules(d)


def raw(unzipped, role, name=None, **kw):
    fmu, unzip = unzipped[role]
    return Raw(fmu, unzip, name or role, **kw)


# A plausible controller input (the slope start, 2 s in) and two others.
GOOD_Y = {"x": 0.6, "z": 39.0, "theta": 0.9, "u": 0.5, "w": 0.02, "q": -0.3, "X_applied": 20.0, "M_applied": -5.0}
GOOD_Y2 = {"x": 0.65, "z": 38.9, "theta": 0.88, "u": 0.52, "w": 0.025, "q": -0.31, "X_applied": 21.0,
            "M_applied": -4.5}
GOOD_U = {"X": 20.0, "M": -5.0}
GOOD_U2 = {"X": 25.0, "M": -4.0}


# ---------------------------------------------------------------------------------------------
# Faulty plant FMUs: the plant's ports and parameters, misbehaving from T_FAULT on.
# ---------------------------------------------------------------------------------------------

FAULT_MODES = ("raise", "discard", "nan", "drift", "init")

_FAULTY_TEMPLATE = '''
from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Real, String
from pythonfmu.enums import Fmi2Status

MODE = {mode!r}
T_FAULT = {t_fault!r}
PARAMS = {params!r}
INPUTS = {inputs!r}
OUTPUTS = {outputs!r}


class {cls}(Fmi2Slave):
    """Plant look-alike that fails on purpose (tests/test_reliability.py)."""

    author = "tests"
    description = "Faulty plant for the reliability tests"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for name, value in PARAMS.items():
            setattr(self, name, value)
            kind = String if isinstance(value, str) else Boolean if isinstance(value, bool) else Real
            self.register_variable(kind(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.fixed))
        for name in INPUTS:
            setattr(self, name, 0.0)
            self.register_variable(Real(name, causality=Fmi2Causality.input))
        for name in OUTPUTS:
            setattr(self, name, 0.0)
            self.register_variable(Real(name, causality=Fmi2Causality.output))

    def exit_initialization_mode(self):
        if MODE == "init":
            raise RuntimeError("injected fault at initialization")
        self.x, self.z, self.theta = self.x0, self.z0, self.theta0
        self.u, self.w, self.q = self.u0, self.w0, self.q0

    def do_step(self, current_time, step_size):
        if current_time >= T_FAULT - 1e-9:
            if MODE == "raise":
                raise RuntimeError(f"injected fault at t = {{current_time!r}} s")
            if MODE == "discard":
                self.log(f"{{self.instance_name}}: injected refusal at t = {{current_time!r}} s",
                         Fmi2Status.discard)
                return False
            if MODE == "nan":
                self.z = float("nan")
                return True
            if MODE == "drift":
                self.z += 2000.0 * step_size
                return True
        self.x += self.u * step_size
        return True
'''


def build_faulty_plant(folder, mode, controller_fmu, t_fault=T_FAULT):
    """``folder`` with a faulty ``AUVPlant.fmu`` (mode: see FAULT_MODES) and the real controller FMU.

    ``raise``: RuntimeError in do_step (pythonfmu: fmi2Fatal); ``discard``: do_step returns
    False with a message (fmi2Discard); ``nan``: outputs z = NaN (the controller refuses);
    ``drift``: sinks at 2000 m/s so |z_F| passes the divergence limit; ``init``: RuntimeError
    in exit_initialization_mode.  Before t_fault it moves forward at u0.  Each mode has its
    own module and class name (FMUs in one process share sys.modules, FMI-FACTS.md).
    """
    from pythonfmu.builder import FmuBuilder
    folder = pathlib.Path(folder)
    src = folder / "src"
    src.mkdir(parents=True, exist_ok=True)
    module = f"faultyplant_{mode}"
    params = {name: (value if meta["kind"] in ("string", "boolean") else float(value))
              for name, value, meta in describe(PlantParams)}
    script = src / f"{module}.py"
    script.write_text(textwrap.dedent(_FAULTY_TEMPLATE).format(
        mode=mode, t_fault=float(t_fault), params=params, inputs=PLANT_INPUTS, outputs=PLANT_ALL_OUTPUTS,
        cls=f"FaultyPlant{mode.capitalize()}"), encoding="utf-8")
    try:
        built = pathlib.Path(FmuBuilder.build_FMU(script, dest=src, needsExecutionTool=True,
                                                  canHandleVariableCommunicationStepSize=True))
    finally:  # the builder imported the script: let the FMU import its own copy
        sys.modules.pop(module, None)
        while str(src) in sys.path:
            sys.path.remove(str(src))
    shutil.move(str(built), folder / PLANT_FMU)
    shutil.copy(controller_fmu, folder / CONTROLLER_FMU)
    return folder


@pytest.fixture(scope="module")
def faulty(controller_fmu, tmp_path_factory):
    """{mode: fmu_dir} for every fault mode."""
    root = tmp_path_factory.mktemp("faulty")
    yield {m: build_faulty_plant(root / m, m, controller_fmu) for m in FAULT_MODES}
    forget_fmu_modules(root)


@pytest.fixture
def lifecycle(monkeypatch, tmp_path):
    """Record terminate/freeInstance calls and send run_cosim's unzip folders to a private tempdir."""
    calls = []
    orig_term, orig_free = FMU2Slave.terminate, FMU2Slave.freeInstance

    def term(self):
        calls.append(("terminate", self.instanceName))
        return orig_term(self)

    def free(self):
        calls.append(("freeInstance", self.instanceName))
        return orig_free(self)

    monkeypatch.setattr(FMU2Slave, "terminate", term)
    monkeypatch.setattr(FMU2Slave, "freeInstance", free)
    tmp = tmp_path / "tmpdir"
    tmp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(tmp))
    return {"calls": calls, "tmp": tmp}


def assert_freed(lc, terminated=("plant", "controller"), freed_only=(), abandoned=()):
    """Each instance ended as the FMI 2.0 state machine allows after its worst status."""
    calls = lc["calls"]
    for role in terminated:
        assert calls.count(("terminate", role)) == 1 and calls.count(("freeInstance", role)) == 1, calls
    for role in freed_only:                   # after fmi2Error, or never initialized
        assert ("terminate", role) not in calls and calls.count(("freeInstance", role)) == 1, calls
    for role in abandoned:                    # after fmi2Fatal: no call at all
        assert not [c for c in calls if c[1] == role], calls
    assert list(lc["tmp"].iterdir()) == [], "run_cosim left its unzip folder behind"
    assert not [p for p in sys.path if str(lc["tmp"]) in str(p)], "resources folders left on sys.path"


@pytest.fixture(scope="module")
def reference_run(fmu_dir):
    """A short good run with the real FMUs, to compare the runs after a fault with."""
    r = run_cosim(load_scenario("slope"), H, fmu_dir=fmu_dir, t_end=0.3)
    assert r.status == "ok"
    return r


def assert_same_columns(a, b):
    assert list(a) == list(b)
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)


# =============================================================================================
# 1. Parameters
# =============================================================================================

#: (FMU, parameter, bad value, the message fragment: name, value and bound).
PARAM_CASES = [
    ("plant", "m_u", -1.0, "m_u = -1.0 violates bound > 0.0"),
    ("plant", "m_w", 0.0, "m_w = 0.0 violates bound > 0.0"),
    ("plant", "m_q", -5.0, "m_q = -5.0 violates bound > 0.0"),
    ("plant", "m_uq", -132.6, "m_uq = -132.6 violates bound > 0.0"),
    ("plant", "X_uu", 4.9, "X_uu = 4.9 violates bound <= 0.0"),
    ("plant", "M_qabsq", 149.0, "M_qabsq = 149.0 violates bound <= 0.0"),
    ("plant", "max_substep", 0.0, "max_substep = 0.0 violates bound >= 1e-06 and <= 1.0"),
    ("plant", "V_c", math.nan, "V_c = nan violates bound finite"),
    ("plant", "theta0", math.inf, "theta0 = inf violates bound finite"),
    ("controller", "eps", 0.0, "eps = 0.0 violates bound > 0.0"),
    ("controller", "eps", -1.0, "eps = -1.0 violates bound > 0.0"),
    ("controller", "k0", 0.0, "k0 = 0.0 violates bound > 0.0"),
    ("controller", "k2", -30.0, "k2 = -30.0 violates bound > 0.0"),
    ("controller", "k5", 0.0, "k5 = 0.0 violates bound > 0.0"),
    ("controller", "H_m_q", 0.0, "H_m_q = 0.0 violates bound > 0.0"),
    ("controller", "H_X_uu", -200.0, "H_X_uu = -200.0 violates bound > 0.0"),
    ("controller", "m_w", -411.6, "m_w = -411.6 violates bound > 0.0"),
    ("controller", "m_uq", 0.0, "m_uq = 0.0 violates bound > 0.0"),
    ("controller", "u_d", 0.05, "u_d = 0.05 violates bound > u_min = 0.1"),
    ("controller", "u_d", 0.1, "u_d = 0.1 violates bound > u_min = 0.1"),
    ("controller", "V_c", 1.5, "u_d = 1.0 violates bound > V_c = 1.5"),
    ("controller", "sigma_min", 0.0, "sigma_min = 0.0 violates bound > 0.0 and <= 1.0"),
    ("controller", "m_q_hat0", 0.5, "m_q_hat0 = 0.5 violates bound >= m_min = 1.0"),
]
PARAM_IDS = [f"{r}.{n}={v!r}" for r, n, v, _ in PARAM_CASES]


@pytest.mark.parametrize("role,name,value,fragment", PARAM_CASES, ids=PARAM_IDS)
def test_fmu_ends_initialization_with_fmi_error_naming_parameter_value_bound(unzipped, role, name, value,
                                                                            fragment):
    """fmpy gets a non-OK status from exitInitializationMode and the log names parameter/value/bound.

    pythonfmu 0.7.0 turns every exception of a slave into fmi2Fatal (4); the slave's own
    message is logged just before with status fmi2Error (3).
    """
    from fmpy.fmi1 import FMICallException
    inst = raw(unzipped, role, params={name: value}, inputs=GOOD_Y if role == "controller" else None)
    try:
        with pytest.raises(FMICallException) as info:
            inst.init()
        assert info.value.status == 4
        errors = [m for (_, st, m) in inst.log if st == 3]
        assert any(f"parameter {role}.{fragment}" in m for m in errors), inst.log
    finally:
        inst.close()


@pytest.mark.parametrize("role,name,value,fragment", PARAM_CASES, ids=PARAM_IDS)
def test_scenario_loader_refuses_the_same_values(tmp_path, role, name, value, fragment):
    f = scenario_file(tmp_path, **{role: {name: value}})
    with pytest.raises(ParameterError) as info:
        load_scenario(f)
    assert fragment in str(info.value) and str(f) in str(info.value)


@pytest.mark.parametrize("role,name,value,fragment", PARAM_CASES, ids=PARAM_IDS)
def test_cli_bad_parameter_is_one_line_and_exit_2(tmp_path, capsys, role, name, value, fragment):
    f = scenario_file(tmp_path, fname="bad.toml", **{role: {name: value}})
    out = tmp_path / "out"
    assert main(["simulate", str(f), "--no-plots", "--out", str(out)]) == 2
    err = one_line(capsys.readouterr().err)
    assert err.startswith("auvbf: error: ") and fragment in err and "bad.toml" in err
    assert not out.exists(), "nothing is written for a user-input error"


@pytest.mark.parametrize("role,name,value,fragment", [PARAM_CASES[2], PARAM_CASES[10], PARAM_CASES[18]],
                         ids=[PARAM_IDS[2], PARAM_IDS[10], PARAM_IDS[18]])
def test_harness_turns_fmu_initialization_error_into_one_line_failed_result(fmu_dir, lifecycle, role, name,
                                                                             value, fragment):
    """A scenario built in code bypasses the loader: the FMU itself refuses; run_cosim reports it."""
    sc = load_scenario("slope")
    sc = dataclasses.replace(sc, **{role: dataclasses.replace(getattr(sc, role), **{name: value})})
    r = run_cosim(sc, H, fmu_dir=fmu_dir, t_end=0.1)
    assert r.status == "failed" and r.phase == "initialization" and r.steps == 0
    assert len(r.columns["time"]) == 0
    assert "\n" not in r.reason
    assert r.reason.startswith(f"{role}: fmi2ExitInitializationMode returned fatal at t = 0 s: ")
    assert f"parameter {role}.{fragment}" in r.reason
    if role == "plant":      # the plant fails first; the controller never left initialization mode
        assert_freed(lifecycle, terminated=(), freed_only=("controller",), abandoned=("plant",))
    else:
        assert_freed(lifecycle, terminated=("plant",), abandoned=("controller",))


def test_simulate_checks_a_scenario_built_in_code_before_running(tmp_path, fmu_dir):
    sc = load_scenario("slope")
    sc = dataclasses.replace(sc, controller=dataclasses.replace(sc.controller, eps=-1.0))
    with pytest.raises(ParameterError, match=r"eps = -1.0 violates bound > 0.0"):
        simulate(sc, out_dir=tmp_path / "o", plots=False, fmu_dir=fmu_dir)
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("step", ["0", "-0.01", "nan", "inf", "-inf", "0.0"])
def test_cli_bad_communication_step_is_one_line_and_exit_2(tmp_path, capsys, fmu_dir, step):
    f = scenario_file(tmp_path, t_end=1.0)
    out = tmp_path / "out"
    rc = main(["simulate", str(f), f"--step={step}", "--no-plots", "--out", str(out), "--fmu-dir", str(fmu_dir)])
    err = one_line(capsys.readouterr().err)
    assert rc == 2
    assert f"step_s = {float(step)!r} violates bound > 0 and finite" in err
    assert not out.exists()


def test_cli_unwritable_output_folder_is_one_line_and_exit_2(tmp_path, capsys, fmu_dir):
    (tmp_path / "a_file").write_text("x")
    f = scenario_file(tmp_path, t_end=0.1)
    rc = main(["simulate", str(f), "--no-plots", "--out", str(tmp_path / "a_file" / "run"),
               "--fmu-dir", str(fmu_dir)])
    err = one_line(capsys.readouterr().err)
    assert rc == 2 and err.startswith("auvbf: error: ") and "a_file" in err


@pytest.mark.parametrize("step", [0.0, -0.01, math.nan, math.inf, "0.01", True])
def test_run_cosim_refuses_bad_step_before_instantiating(fmu_dir, lifecycle, step):
    with pytest.raises(ParameterError, match="step_s"):
        run_cosim(load_scenario("slope"), step, fmu_dir=fmu_dir, t_end=0.1)
    assert lifecycle["calls"] == []


@pytest.mark.parametrize("t_end", [-1.0, math.nan, math.inf])
def test_run_cosim_refuses_bad_end_time(fmu_dir, t_end):
    with pytest.raises(ParameterError, match="t_end"):
        run_cosim(load_scenario("slope"), H, fmu_dir=fmu_dir, t_end=t_end)


def test_scenario_step_and_end_time_must_be_positive(tmp_path):
    for key, value in (("step_s", 0.0), ("step_s", -1.0), ("t_end", 0.0)):
        f = scenario_file(tmp_path, scenario={key: value})
        with pytest.raises(ParameterError, match=f"{key} = {value!r} violates bound > 0"):
            load_scenario(f)


# =============================================================================================
# 2. Inputs checked every step
# =============================================================================================

def _bad_values(limit):
    return [math.nan, math.inf, -math.inf, 1e300, limit * (1 + 1e-9), -limit * 1.5]


INPUT_CASES = ([("plant", p, v) for p in PLANT_INPUTS for v in _bad_values(PLANT_LIMITS[p])]
               + [("controller", p, v) for p in CONTROLLER_INPUTS for v in _bad_values(CONTROLLER_LIMITS[p])])


def _pair(unzipped, role):
    good, good2 = (GOOD_U, GOOD_U2) if role == "plant" else (GOOD_Y, GOOD_Y2)
    init_inputs = None if role == "plant" else GOOD_Y
    subject = raw(unzipped, role, "subject", inputs=init_inputs).init()
    reference = raw(unzipped, role, "reference", inputs=init_inputs).init()
    return subject, reference, good, good2


@pytest.mark.parametrize("role,port,value", INPUT_CASES, ids=[f"{r}.{p}={v!r}" for r, p, v in INPUT_CASES])
def test_bad_input_is_refused_with_port_value_time_and_state_kept(unzipped, role, port, value):
    subject, reference, good, good2 = _pair(unzipped, role)
    try:
        for inst in (subject, reference):
            inst.set(good)
            assert inst.step(0.0, H) == 0
        before = subject.get()
        subject.set({**good, port: value})
        assert subject.get() == before                       # no evaluation at a bad input
        assert subject.step(H, H) == 2                       # fmi2Discard, not a crash, not fatal
        msg = subject.log[-1]
        assert msg[1] == 2
        assert f"input {port} = {value!r}" in msg[2] and f"at t = {H!r} s" in msg[2], msg
        assert "step refused, state kept" in msg[2]
        after = subject.get()
        assert {k: repr(v) for k, v in after.items()} == {k: repr(v) for k, v in before.items()}
        # The refused step left no trace: the next good step equals a run that never saw it.
        for inst in (subject, reference):
            inst.set(good2)
            assert inst.step(H, H) == 0
        assert {k: repr(v) for k, v in subject.get().items()} == {k: repr(v) for k, v in reference.get().items()}
    finally:
        subject.close()
        reference.close()


@pytest.mark.parametrize("role", ["plant", "controller"])
def test_inputs_exactly_at_the_limits_are_accepted(unzipped, role):
    limits = PLANT_LIMITS if role == "plant" else CONTROLLER_LIMITS
    inst = raw(unzipped, role, inputs=None if role == "plant" else GOOD_Y).init()
    try:
        for sign in (1.0, -1.0):
            inst.set({k: sign * v for k, v in limits.items()})
            assert inst.step(0.0, H) == 0, inst.log
    finally:
        inst.close()


@pytest.mark.parametrize("role", ["plant", "controller"])
@pytest.mark.parametrize("h", [0.0, -0.01, math.nan, math.inf])
def test_bad_communication_step_is_refused_by_both_fmus(unzipped, role, h):
    inst = raw(unzipped, role, inputs=None if role == "plant" else GOOD_Y).init()
    try:
        before = inst.get()
        assert inst.step(0.0, h) == 2
        assert "communication step" in inst.log[-1][2] and repr(h) in inst.log[-1][2]
        assert inst.get() == before
    finally:
        inst.close()


def test_plant_refuses_a_step_needing_more_than_a_million_substeps(unzipped):
    inst = raw(unzipped, "plant").init()
    try:
        before = inst.get()
        assert inst.step(0.0, 1.0e4) == 2             # 2e6 substeps of 5 ms: refused, not hours of RK4
        assert "substeps" in inst.log[-1][2]
        assert inst.get() == before
    finally:
        inst.close()


@pytest.mark.parametrize("fault", ["raise", "nan"])
def test_controller_law_failure_in_a_step_is_refused_and_state_kept(unzipped, monkeypatch, fault):
    """Inject a failing law into the controller FMU's own bundled copy (it runs in this process):
    an exception or a NaN command at z = 12345 m makes do_step refuse, with s, the estimates,
    the rates and the outputs as before; getReal at that input keeps the last valid outputs."""
    subject, reference, good, good2 = _pair(unzipped, "controller")
    bundled = [m for n, m in sys.modules.items() if n.startswith("bfctrl_") and n.endswith(".law")]
    assert bundled
    for m in bundled:
        real = m.evaluate

        def evaluate(meas, *a, _real=real):
            out = _real(meas, *a)
            if meas[1] == 12345.0:
                if fault == "raise":
                    raise ValueError("injected")
                return out._replace(M=math.nan)
            return out

        monkeypatch.setattr(m, "evaluate", evaluate)
    try:
        for inst in (subject, reference):
            inst.set(good)
            assert inst.step(0.0, H) == 0
        before = {k: repr(v) for k, v in subject.get().items()}
        subject.set({**good, "z": 12345.0})
        assert {k: repr(v) for k, v in subject.get().items()} == before       # getReal: outputs kept
        assert subject.step(H, H) == 2
        msg = subject.log[-1][2]
        expected = "the law is undefined (ValueError: injected)" if fault == "raise" else "non-finite M"
        assert expected in msg and f"after the step from t = {H!r} s" in msg and "state kept" in msg, msg
        assert {k: repr(v) for k, v in subject.get().items()} == before
        for inst in (subject, reference):
            inst.set(good2)
            assert inst.step(H, H) == 0
        assert {k: repr(v) for k, v in subject.get().items()} == {k: repr(v) for k, v in reference.get().items()}
    finally:
        subject.close()
        reference.close()


def test_controller_refuses_initialization_at_non_finite_inputs(unzipped):
    from fmpy.fmi1 import FMICallException
    inst = raw(unzipped, "controller", inputs={**GOOD_Y, "w": math.nan})
    try:
        with pytest.raises(FMICallException) as info:
            inst.init()
        assert info.value.status == 4
        assert any(st == 3 and "input w = nan is not finite at initialization" in m for _, st, m in inst.log)
    finally:
        inst.close()


# =============================================================================================
# 3. Singular and edge cases of the law (docs/EQUATIONS.md 5.3, 4)
# =============================================================================================

def _all_finite(out):
    vals = [v for v in out if isinstance(v, float)] + list(out.theta_hat_dot)
    return all(math.isfinite(v) for v in vals)


@pytest.mark.parametrize("path_name", ["slope", "sine", "straight"])
@pytest.mark.parametrize("u", [0.0, -0.0, 1e-300, -1e-300, -0.001, -0.3, -1.0, -5.0])
def test_surge_speed_through_zero_or_negative_gives_finite_commands(path_name, u):
    """The law uses u_d in the kinematics: beta = atan(w/u) and V_t never appear (E8)."""
    cp = ControllerParams(path=path_name)
    path = make_path(path_name)
    for meas in ((0.5, 39.0, 0.9, u, 0.02, -0.3), (10.0, 36.0, -0.2, u, 0.0, 0.0),
                 (50.0, 20.0, 1.5, u, -0.3, 2.0)):
        out = law.evaluate(meas, 0.0, cp.theta_hat0(), cp, path)
        assert _all_finite(out), out
        assert out.z1 == u - cp.u_d


def test_controller_fmu_accepts_zero_and_negative_surge(unzipped):
    inst = raw(unzipped, "controller", inputs=GOOD_Y).init()
    try:
        for k, u in enumerate((0.0, -0.2, 0.0)):
            inst.set({**GOOD_Y, "u": u})
            assert inst.step(k * H, H) == 0
            assert all(math.isfinite(v) for v in inst.get().values())
    finally:
        inst.close()


def _on_straight_path(theta, cp, w=0.0):
    """Vehicle on the straight path z = 0 at x = 100 m with the target there: z_F = x_F = 0."""
    return law.evaluate((100.0, 0.0, theta, cp.u_d, w, 0.0), 100.0, cp.theta_hat0(), cp, make_path("straight"))


def test_theta_minus_delta_exactly_zero_gives_finite_q_d():
    """e = chi - delta = 0 exactly: the divided difference (sin chi - sin delta)/(chi - delta) is finite."""
    cp = ControllerParams(path="straight", V_c=0.0)
    out = _on_straight_path(0.0, cp)
    assert out.theta_err == 0.0 and out.delta == 0.0 and out.chi == 0.0
    assert math.isfinite(out.q_d) and math.isfinite(out.q_d_dot) and _all_finite(out)


@pytest.mark.parametrize("e", [1e-300, 1e-12, 1e-6, 2e-3])
def test_q_d_is_continuous_through_e_equals_zero(e):
    """With V_c = 0 on the straight path chi = theta, delta = 0, so e = theta; q_d is smooth in e.

    |q_d(e) - q_d(-e)| and |q_d(e) - q_d(0)| are bounded by a Lipschitz constant of 10 (1/s per
    rad), including across |e|/2 = 1e-3, where sinc switches to its Taylor series.
    """
    cp = ControllerParams(path="straight", V_c=0.0)
    q0 = _on_straight_path(0.0, cp)
    for sign in (1.0, -1.0):
        out = _on_straight_path(sign * e, cp)
        assert out.theta_err == pytest.approx(sign * e, rel=1e-12, abs=0.0)
        assert abs(out.q_d - q0.q_d) <= 10.0 * e and abs(out.q_d_dot - q0.q_d_dot) <= 10.0 * e
    switch = [_on_straight_path(2e-3 * (1.0 + d), cp) for d in (-1e-9, 1e-9)]
    assert abs(switch[0].q_d - switch[1].q_d) <= 1e-9 and abs(switch[0].q_d_dot - switch[1].q_d_dot) <= 1e-9


def test_sigma_floor_keeps_q_d_finite_and_is_the_documented_division():
    """sigma = 0 (m_uq = m_w, no current, w = 0) and sigma < 0: q_d = num / sigma_min (EQUATIONS 5.3)."""
    base = ControllerParams(path="straight", V_c=0.0, m_uq=411.6, m_w=411.6)
    a = _on_straight_path(0.05, base)
    b = _on_straight_path(0.05, dataclasses.replace(base, sigma_min=0.1))
    assert abs(a.sigma) < 1e-12 and math.isfinite(a.q_d) and a.q_d != 0.0
    assert a.q_d / b.q_d == pytest.approx(2.0, rel=1e-12)
    neg = _on_straight_path(0.05, dataclasses.replace(base, m_uq=800.0))
    assert neg.sigma < 0.0 and _all_finite(neg)
    # sigma above the floor is used as it is.
    ok = _on_straight_path(0.05, ControllerParams(path="straight", V_c=0.0))
    assert ok.sigma == pytest.approx(1.0 - 132.5984 / 411.6, rel=1e-9) and ok.sigma > 0.05


def test_path_complete_is_one_exactly_past_the_length():
    cp = ControllerParams(path="slope")
    path = make_path("slope")
    for s, flag in ((0.0, 0.0), (path.length - 1e-6, 0.0), (path.length, 1.0), (path.length + EXTENSION + 50.0, 1.0)):
        xp, zp, *_ = path.frame(s)
        out = law.evaluate((xp, zp + 1.0, 0.1, 1.0, 0.0, 0.0), s, cp.theta_hat0(), cp, path)
        assert out.path_complete == flag and _all_finite(out)


def test_end_of_path_sets_path_complete_and_the_run_continues_on_the_extension(tmp_path, fmu_dir):
    """A 20 m profile: path_complete turns 1, tracking continues along the formula extension
    (60 m) and then along the end tangent, with |z_F| < 0.1 m over the last 20 s."""
    prof = tmp_path / "short.csv"
    prof.write_text("x,depth\n0,35\n12,35\n20,33\n", encoding="utf-8")
    sc = load_scenario("slope").replace(controller={"path": str(prof)})
    length = make_path(str(prof)).length
    r = run_cosim(sc, 0.02, fmu_dir=fmu_dir, t_end=150.0)
    c = r.columns
    assert r.status == "ok", r.reason
    assert all(np.isfinite(v).all() for v in c.values())
    pc = c["path_complete"]
    assert pc[0] == 0.0 and pc[-1] == 1.0 and np.all(np.diff(pc) >= 0.0)
    first = int(np.argmax(pc > 0.5))
    assert c["s"][first] >= length > c["s"][first - 1]
    assert c["s"][-1] > length + EXTENSION                     # past the formula extension too
    assert np.max(np.abs(c["z_F"][c["time"] > 130.0])) < 0.1


# =============================================================================================
# 4. Profile files
# =============================================================================================

#: (case, file bytes or None for a missing file, expected line (0: the file as a whole), fragment).
PROFILE_CASES = [
    ("missing", None, 0, "cannot be read (No such file or directory)"),
    ("empty", b"", 0, "holds no data rows"),
    ("header-only", b"x,depth\n# nothing else\n", 0, "holds no data rows"),
    ("wrong-header", b"a,b\n0,1\n5,2\n", 1, "must name columns 'x' and 'depth'"),
    ("too-few-columns", b"x,depth\n0,30\n5\n", 3, "expected at least 2 columns, got 1"),
    ("non-numeric", b"x,depth\n0,30\n5,deep\n", 3, "depth cell 'deep' is not a number"),
    ("non-numeric-x", b"0,30\nfive,31\n", 2, "x cell 'five' is not a number"),
    ("nan", b"0,30\n5,nan\n", 2, "depth cell 'nan' is not finite"),
    ("inf", b"0,30\ninf,31\n", 2, "x cell 'inf' is not finite"),
    ("overflow", b"0,30\n5,1e999\n", 2, "depth cell '1e999' is not finite"),
    ("folds-back", b"0,30\n10,31\n5,32\n", 3, "x = 5.0 does not increase (previous x = 10.0)"),
    ("repeats-x", b"0,30\n0,31\n", 2, "x = 0.0 does not increase"),
    ("one-point", b"x,depth\n0,30\n", 0, "holds 1 point; the smoothing needs at least 2"),
    ("not-utf8", b"\xff\xfe0,30\n", 0, "is not UTF-8 text"),
    ("directory", "dir", 0, "cannot be read"),
]


def _profile(tmp_path, case, data):
    f = tmp_path / f"{case}.csv"
    if data == "dir":
        f.mkdir()
    elif data is not None:
        f.write_bytes(data)
    return f


@pytest.mark.parametrize("case,data,line,fragment", PROFILE_CASES, ids=[c[0] for c in PROFILE_CASES])
def test_profile_error_names_file_and_line(tmp_path, case, data, line, fragment):
    f = _profile(tmp_path, case, data)
    with pytest.raises(ProfileError) as info:
        read_profile(str(f))
    e = info.value
    assert e.path == str(f) and e.line == line and fragment in e.reason
    assert str(e).startswith(f"profile {f}:{line}: " if line else f"profile {f}: ")


@pytest.mark.parametrize("case,data,line,fragment", PROFILE_CASES, ids=[c[0] for c in PROFILE_CASES])
def test_cli_broken_profile_is_one_line_naming_file_and_line(tmp_path, capsys, fmu_dir, case, data, line,
                                                             fragment):
    f = _profile(tmp_path, case, data)
    sc = scenario_file(tmp_path, t_end=1.0, controller={"path": str(f)})
    out = tmp_path / "out"
    rc = main(["simulate", str(sc), "--no-plots", "--out", str(out), "--fmu-dir", str(fmu_dir)])
    err = one_line(capsys.readouterr().err)
    assert rc == 2
    assert err.startswith(f"auvbf: error: profile {f}" + (f":{line}: " if line else ": ")) and fragment in err
    assert not out.exists()


@pytest.mark.parametrize("case", ["folds-back", "nan", "missing"])
def test_controller_fmu_refuses_broken_profile_with_file_and_line(tmp_path, fmu_dir, lifecycle, case):
    """What a caller of run_cosim (no CLI pre-check) sees: a failed run naming file and line."""
    _, data, line, fragment = next(c for c in PROFILE_CASES if c[0] == case)
    f = _profile(tmp_path, case, data)
    sc = dataclasses.replace(load_scenario("slope"),
                             controller=dataclasses.replace(ControllerParams(), path=str(f)))
    r = run_cosim(sc, H, fmu_dir=fmu_dir, t_end=0.1)
    assert r.status == "failed" and r.phase == "initialization" and len(r.columns["time"]) == 0
    assert r.reason.startswith("controller: fmi2ExitInitializationMode returned fatal at t = 0 s: profile ")
    assert (f"{f}:{line}: " if line else f"{f}: ") in r.reason and fragment in r.reason
    assert_freed(lifecycle, terminated=("plant",), abandoned=("controller",))


# =============================================================================================
# 5. Faults mid-run
# =============================================================================================

#: mode -> (phase, rows kept, fragments of the reason, how the instances end for assert_freed).
BOTH = {"terminated": ("plant", "controller")}
FAULT_EXPECT = {
    "raise": ("stepping", 11, ["plant: fmi2DoStep returned fatal at t = 0.1 s",
                               "exception in the slave: RuntimeError('injected fault at t = 0.1 s')"],
              {"terminated": ("controller",), "abandoned": ("plant",)}),
    "discard": ("stepping", 11, ["plant: fmi2DoStep returned discard at t = 0.1 s",
                                 "injected refusal at t = 0.1 s"], BOTH),
    "nan": ("stepping", 11, ["controller: fmi2DoStep returned discard at t = 0.1 s",
                             "input z = nan is not finite at t = 0.1 s; step refused, state kept"], BOTH),
    "drift": ("stepping", 16, [f"exceeds the divergence limit {DIVERGENCE_LIMIT_M:g} m at t = 0.15 s"], BOTH),
    "init": ("initialization", 0, ["plant: fmi2ExitInitializationMode returned fatal at t = 0 s",
                                   "exception in the slave: RuntimeError('injected fault at initialization')"],
             {"terminated": (), "freed_only": ("controller",), "abandoned": ("plant",)}),
}


@pytest.mark.parametrize("mode", FAULT_MODES)
def test_fault_mid_run_keeps_rows_frees_instances_and_next_run_works(faulty, fmu_dir, reference_run, lifecycle,
                                                                     mode):
    phase, rows, fragments, ending = FAULT_EXPECT[mode]
    r = run_cosim(load_scenario("slope"), H, fmu_dir=faulty[mode], t_end=1.0)
    assert r.status == "failed" and r.phase == phase, r.reason
    assert "\n" not in r.reason and all(f in r.reason for f in fragments), r.reason
    t = r.columns["time"]
    assert len(t) == rows and r.steps == max(rows - 1, 0)
    np.testing.assert_array_equal(t, np.arange(rows) * H)
    for k in RESULT_COLUMNS:
        assert np.isfinite(r.columns[k]).all(), k
    if mode == "drift":
        zf = np.abs(r.columns["z_F"])
        assert zf[-1] > DIVERGENCE_LIMIT_M >= zf[-2]
    assert_freed(lifecycle, **ending)
    after = run_cosim(load_scenario("slope"), H, fmu_dir=fmu_dir, t_end=0.3)
    assert after.status == "ok"
    assert_same_columns(after.columns, reference_run.columns)


@pytest.mark.parametrize("garbage", [b"", b"not a zip file", b"PK\x03\x04truncated"])
def test_corrupt_fmu_file_is_a_failed_instantiation(tmp_path, capsys, controller_fmu, lifecycle, garbage):
    d = tmp_path / "fmus"
    d.mkdir()
    (d / PLANT_FMU).write_bytes(garbage)
    shutil.copy(controller_fmu, d / CONTROLLER_FMU)
    r = run_cosim(load_scenario("slope"), H, fmu_dir=d, t_end=0.1)
    assert r.status == "failed" and r.phase == "instantiation" and len(r.columns["time"]) == 0
    assert r.reason.startswith(f"plant: fmi2Instantiate returned error at t = 0 s: {d / PLANT_FMU}: ")
    assert "\n" not in r.reason
    assert list(lifecycle["tmp"].iterdir()) == []
    out = tmp_path / "run"
    f = scenario_file(tmp_path, t_end=0.1)
    assert main(["simulate", str(f), "--no-plots", "--out", str(out), "--fmu-dir", str(d)]) == 1
    err = one_line(capsys.readouterr().err)
    assert "fmi2Instantiate returned error" in err and f"no results; summary in {out}/" in err
    assert json.loads((out / "summary.json").read_text())["failed_phase"] == "instantiation"


def test_fmi2_error_status_mid_run(fmu_dir, lifecycle, monkeypatch):
    """A plant whose fmi2DoStep returns fmi2Error (3) at t = 0.1 s (pythonfmu cannot produce it:
    the status is injected at the master's status check)."""
    orig = cosim._Instance.step

    def step(self, t, h):
        if self.name == "plant" and t >= T_FAULT - 1e-9:
            self.t = t
            self.mark = len(self.log)
            self.log.append(("plant", 3, "plant: injected error status"))
            return self.check("fmi2DoStep", 3)
        return orig(self, t, h)

    monkeypatch.setattr(cosim._Instance, "step", step)
    r = run_cosim(load_scenario("slope"), H, fmu_dir=fmu_dir, t_end=1.0)
    assert r.status == "failed" and r.phase == "stepping"
    assert r.reason == "plant: fmi2DoStep returned error at t = 0.1 s: injected error status"
    assert len(r.columns["time"]) == 11
    assert_freed(lifecycle, terminated=("controller",), freed_only=("plant",))


@pytest.fixture
def default_sigint():
    """SIGINT at Python's default handler for the test (a CI runner may start us with it ignored)."""
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, old)


def test_keyboard_interrupt_in_the_loop_keeps_rows(fmu_dir, lifecycle, reference_run, default_sigint):
    def hook(n, t):
        if n == 7:
            raise KeyboardInterrupt

    r = run_cosim(load_scenario("slope"), H, fmu_dir=fmu_dir, t_end=1.0, step_finished=hook)
    assert r.status == "failed" and r.reason == "interrupted by the user (Ctrl-C) at t = 0.07 s"
    assert len(r.columns["time"]) == 8
    for k in RESULT_COLUMNS:        # the kept rows are those of an uninterrupted run
        np.testing.assert_array_equal(r.columns[k], reference_run.columns[k][:8], err_msg=k)
    assert_freed(lifecycle)
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_sigint_during_a_run_stops_between_steps(fmu_dir, lifecycle, default_sigint):
    """A real SIGINT while the loop runs (in this process): the run stops cleanly, handler restored."""
    def hook(n, t):
        if n == 5:
            os.kill(os.getpid(), signal.SIGINT)
            for _ in range(100):      # give the interpreter bytecode boundaries to run the handler at
                pass

    r = run_cosim(load_scenario("slope"), H, fmu_dir=fmu_dir, t_end=1.0, step_finished=hook)
    assert r.status == "failed" and r.reason == "interrupted by the user (Ctrl-C) at t = 0.05 s"
    assert len(r.columns["time"]) == 6
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    assert_freed(lifecycle)


_CHILD = """
import sys
import harness.cosim as cosim
run = cosim.run_cosim
def announced(*a, **k):
    k["step_finished"] = lambda n, t: n == 200 and print("RUNNING", flush=True)
    return run(*a, **k)
cosim.run_cosim = announced
from harness.cli import main
sys.exit(main(sys.argv[1:]))
"""


def test_ctrl_c_on_the_cli_writes_results_and_summary_and_exits_1(tmp_path, fmu_dir):
    out = tmp_path / "run"
    child = subprocess.Popen([sys.executable, "-c", _CHILD, "simulate", "slope", "--step", "0.01", "--no-plots",
                              "--fmu-dir", str(fmu_dir), "--out", str(out)],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "RUNNING"
        child.send_signal(signal.SIGINT)
        _, err = child.communicate(timeout=60)
    finally:
        if child.poll() is None:
            child.kill()
    assert child.returncode == 1
    line = one_line(err)
    assert line.startswith("auvbf: slope failed: interrupted by the user (Ctrl-C) at t = ")
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "failed" and s["reason"].startswith("interrupted by the user (Ctrl-C) at t = ")
    t_stop = s["failed_at_s"]
    assert 2.0 <= t_stop < 200.0 and s["reason"].endswith(f"at t = {t_stop:.6g} s")
    cols = read_csv(out / "results.csv")
    assert len(cols["time"]) == s["rows_kept"] == round(t_stop / 0.01) + 1
    assert cols["time"][-1] == t_stop
    assert not list(out.glob(".*.tmp"))


@pytest.mark.parametrize("mode", FAULT_MODES)
def test_cli_fault_writes_kept_rows_and_failed_summary_and_exits_1(tmp_path, capsys, faulty, mode):
    phase, rows, fragments, _ = FAULT_EXPECT[mode]
    f = scenario_file(tmp_path, t_end=1.0)
    out = tmp_path / "run"
    rc = main(["simulate", str(f), "--step", str(H), "--no-plots", "--out", str(out),
               "--fmu-dir", str(faulty[mode])])
    err = one_line(capsys.readouterr().err)
    assert rc == 1
    assert err.startswith("auvbf: slope failed: ") and all(x in err for x in fragments)
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "failed" and s["failed_phase"] == phase and s["rows_kept"] == rows
    assert all(x in s["reason"] for x in fragments)
    cols = read_csv(out / "results.csv")
    assert list(cols) == list(RESULT_COLUMNS) and len(cols["time"]) == rows
    if rows:
        assert s["failed_at_s"] == cols["time"][-1] == pytest.approx((rows - 1) * H, abs=1e-12)
        assert f"results up to t = {s['failed_at_s']:.6g} s in {out}/" in err
    else:
        assert s["failed_at_s"] == 0.0 and f"no results; summary in {out}/" in err
    assert not list(out.glob(".*.tmp"))


def test_a_failing_figure_does_not_lose_results(tmp_path, capsys, fmu_dir, monkeypatch):
    import harness.plots

    def broken(*a, **k):
        raise RuntimeError("no display")

    monkeypatch.setattr(harness.plots, "plot_run", broken)
    f = scenario_file(tmp_path, t_end=0.5)
    out = tmp_path / "run"
    assert main(["simulate", str(f), "--step", str(H), "--out", str(out), "--fmu-dir", str(fmu_dir)]) == 0
    err = capsys.readouterr().err
    assert "auvbf: warning: figures not drawn: RuntimeError: no display" in err
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "ok" and s["plot_error"] == "RuntimeError: no display"
    assert len(read_csv(out / "results.csv")["time"]) == 51


def test_atomic_write_failure_keeps_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    target = tmp_path / "summary.json"
    write_json(target, {"status": "ok", "n": 1})
    old = target.read_bytes()

    def fail(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(OSError):
        write_json(target, {"status": "failed", "n": 2})
    monkeypatch.undo()
    assert target.read_bytes() == old
    assert [p.name for p in tmp_path.iterdir()] == ["summary.json"]


def test_atomic_write_interrupted_mid_write_keeps_the_old_file(tmp_path, monkeypatch):
    target = tmp_path / "results.csv"
    atomic_write_bytes(target, b"old\n")
    real_fsync = os.fsync

    def interrupted(fd):
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "fsync", interrupted)
    with pytest.raises(KeyboardInterrupt):
        atomic_write_bytes(target, b"new\n" * 1000)
    monkeypatch.setattr(os, "fsync", real_fsync)
    assert target.read_bytes() == b"old\n" and len(list(tmp_path.iterdir())) == 1


def test_a_reader_never_sees_a_half_written_file(tmp_path):
    """A reader thread polling while the file is rewritten 200 times sees only complete versions."""
    target = tmp_path / "results.csv"
    versions = [bytes([65 + i]) * 500_000 for i in range(4)]
    atomic_write_bytes(target, versions[0])
    seen, stop = [], threading.Event()

    def reader():
        while not stop.is_set():
            seen.append(hashlib.sha256(target.read_bytes()).digest())

    th = threading.Thread(target=reader)
    th.start()
    try:
        for i in range(200):
            atomic_write_bytes(target, versions[i % 4])
    finally:
        stop.set()
        th.join()
    allowed = {hashlib.sha256(v).digest() for v in versions}
    assert len(seen) > 10 and set(seen) <= allowed


def test_result_files_get_ordinary_permissions(tmp_path):
    p = write_json(tmp_path / "summary.json", {})
    assert (p.stat().st_mode & 0o777) == FILE_MODE
    assert FILE_MODE & 0o600 == 0o600


# =============================================================================================
# 6. Determinism and isolation
# =============================================================================================

def _sha(p):
    return hashlib.sha256(pathlib.Path(p).read_bytes()).hexdigest()


@pytest.mark.parametrize("case", ["ok-jacobi-profile", "failed-drift", "failed-raise"])
def test_results_are_byte_identical_across_runs_and_processes(tmp_path, fmu_dir, faulty, case):
    """Also: the processes exit with the documented code (a fatal instance left alone at exit is harmless)."""
    if case == "ok-jacobi-profile":
        prof = tmp_path / "bottom.csv"
        prof.write_text("x,depth\n0,45\n30,40\n70,50\n100,47\n", encoding="utf-8")
        f = scenario_file(tmp_path, t_end=5.0, controller={"path": str(prof), "altitude": 10.0})
        args = ["--master", "jacobi", "--fmu-dir", str(fmu_dir)]
        rc = 0
    else:
        f = scenario_file(tmp_path, t_end=1.0)
        args = ["--fmu-dir", str(faulty[case.split("-")[1]])]
        rc = 1
    args = ["simulate", str(f), "--step", str(H), "--no-plots", *args]
    assert main(args + ["--out", str(tmp_path / "a")]) == rc
    assert main(args + ["--out", str(tmp_path / "b")]) == rc
    env = dict(os.environ, PYTHONHASHSEED="987")
    p = subprocess.run([sys.executable, "-m", "harness.cli", *args, "--out", str(tmp_path / "c")], env=env,
                       capture_output=True, text=True)
    assert p.returncode == rc, p.stderr
    assert len({_sha(tmp_path / d / "results.csv") for d in "abc"}) == 1
    summaries = [json.loads((tmp_path / d / "summary.json").read_text()) for d in "abc"]
    for s in summaries:
        s.pop("wall_s")
    assert summaries[0] == summaries[1] == summaries[2]


def _drive(inst, inputs_seq, t0=0.0):
    out = []
    for k, u in enumerate(inputs_seq):
        inst.set(u)
        assert inst.step(t0 + k * H, H) == 0, inst.log
        out.append(inst.get())
    return out


@pytest.mark.parametrize("role", ["plant", "controller"])
def test_two_instances_of_one_fmu_in_one_process_stay_independent(unzipped, role):
    """A and B (different parameters and inputs) stepped interleaved equal each run alone, bit for bit."""
    if role == "plant":
        pa, pb = {"m_q": 150.0, "z0": 40.0}, {"m_q": 90.0, "z0": 10.0}
        seq_a = [{"X": 20.0 + k, "M": -5.0 + 0.1 * k} for k in range(20)]
        seq_b = [{"X": -10.0 + 2 * k, "M": 3.0 - 0.2 * k} for k in range(20)]
        ia, ib = None, None
    else:
        pa, pb = {"path": "slope", "k5": 300.0}, {"path": "sine", "k5": 50.0}
        seq_a = [{**GOOD_Y, "x": 0.6 + 0.01 * k} for k in range(20)]
        seq_b = [{**GOOD_Y2, "z": 5.0 - 0.02 * k} for k in range(20)]
        ia, ib = GOOD_Y, GOOD_Y2
    a = raw(unzipped, role, "A", params=pa, inputs=ia).init()
    b = raw(unzipped, role, "B", params=pb, inputs=ib).init()
    try:
        inter_a, inter_b = [], []
        for k in range(20):
            inter_a += _drive(a, [seq_a[k]], k * H)
            inter_b += _drive(b, [seq_b[k]], k * H)
    finally:
        a.close()
        b.close()
    alone_a = raw(unzipped, role, "A", params=pa, inputs=ia).init()
    try:
        solo_a = _drive(alone_a, seq_a)
    finally:
        alone_a.close()
    alone_b = raw(unzipped, role, "B", params=pb, inputs=ib).init()
    try:
        solo_b = _drive(alone_b, seq_b)
    finally:
        alone_b.close()
    assert inter_a == solo_a and inter_b == solo_b
    assert inter_a != inter_b


def _rss_kib():
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    raise RuntimeError("no VmRSS")


def test_500_short_runs_in_one_process_do_not_crash_or_grow_without_bound(fmu_dir, lifecycle, capsys):
    """500 runs of 5 steps (t_end = 0.05 s) after 20 warm-up runs.

    Bounds: RSS growth < 64 MiB (measured about 25 MiB: pythonfmu 0.7.0 keeps a fresh copy of
    the slave class per instantiation, about 25 KiB per FMU instance, docs/RELIABILITY.md);
    sys.path, open file descriptors and mapped regions do not grow; no temp folder is left.
    """
    sc = load_scenario("slope")
    for _ in range(20):
        assert run_cosim(sc, H, fmu_dir=fmu_dir, t_end=0.05).status == "ok"
    gc.collect()
    rss0, path0 = _rss_kib(), list(sys.path)
    fds0 = len(os.listdir("/proc/self/fd"))
    maps0 = sum(1 for _ in open("/proc/self/maps"))
    first = None
    for i in range(500):
        r = run_cosim(sc, H, fmu_dir=fmu_dir, t_end=0.05)
        assert r.status == "ok" and r.steps == 5, r.reason
        if first is None:
            first = r.columns
        elif i % 100 == 0:
            assert_same_columns(r.columns, first)
    gc.collect()
    growth_mib = (_rss_kib() - rss0) / 1024.0
    maps1 = sum(1 for _ in open("/proc/self/maps"))
    with capsys.disabled():
        print(f"\n500 short runs: RSS growth {growth_mib:.1f} MiB ({growth_mib * 1024 / 500:.1f} KiB/run), "
              f"mapped regions {maps0} -> {maps1}")
    assert growth_mib < 64.0
    assert sys.path == path0
    assert len(os.listdir("/proc/self/fd")) <= fds0
    assert maps1 <= maps0 + 8
    assert list(lifecycle["tmp"].iterdir()) == []
