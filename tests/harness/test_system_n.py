"""N FMUs and any connection graph: system files, the master's orders, scenarios, the plain loop, the CLI.

The 3-FMU test graph (``_PILOT``, from the shipped FMUs): the 3-DOF plant with
thrusters, the adaptive controller (role ``controller``: X, M to the plant,
unused by a thruster plant, and its adaptation reading the applied force and
torque) and the baseline controller as a third FMU (role ``pilot``) whose
thrust commands T1, T2 fly the plant; both controllers read every plant
output they have an input for.  So the plant is fed by two FMUs after it in
the order, and two FMUs read one.  Checked:

* the master's data flow, bit for bit, against a loop of the pure classes
  (Vehicle, DiscreteController, DiscreteBaseline) written out here in the order
  docs/EQUATIONS.md section 7 states: Gauss-Seidel in the file's order (each
  FMU on the newest outputs of those before it, the previous step's of those
  after it), for two orders, and Jacobi;
* the FMU run = the plain-Python loop of harness/engines/sampled.py (the slave classes
  without FMI) bit for bit, every column, both orders;
* a third FMU that only reads changes nothing: the plant and the pilot equal
  the two-FMU baseline run bit for bit;
* the column rule (a name already recorded is prefixed with the role), the
  default systems' columns = RESULT_COLUMNS;
* every refusal names the file, the connection, the role and the port.
"""
import json
import pathlib

import numpy as np
import pytest

from fmu_baseline.discrete import DiscreteBaseline
from fmu_baseline import ports as baseline_ports
from fmu_controller import ports as controller_ports
from fmu_controller.discrete import DiscreteController
from fmu_plant import ports as plant_ports
from fmu_plant.vehicle import Vehicle
from harness.cli import main
from harness.engines.cosim import (BASELINE_SYSTEM, DEFAULT_SYSTEM, SystemError_, column_names, load_system, read_system,
                           result_columns, run_cosim)
from harness.outputs.results import read_csv
from harness.engines.run import RESULT_COLUMNS
from harness.engines.sampled import run_sampled
from harness.scenario import SCENARIO_DIR, ScenarioError, load_scenario
from harness.engines.system import SYSTEM_DIR, system_file

H = 0.05            # s: slope-real's 20 Hz
T_END = 10.0        # s: 200 steps through the approach (thrusters saturating, the adaptation gated)
N = int(round(T_END / H))
SYSTEM_6DOF = SYSTEM_DIR / "closed_loop_6dof.toml"


# -- the 3-FMU test graph --------------------------------------------------------------------------------
def _pilot_system(order=("plant", "controller", "pilot")):
    """System file text: the plant flown by the baseline's thrusts (role pilot), the adaptive law beside it."""
    files = {"plant": "AUVPlant.fmu", "controller": "BottomFollowingController.fmu", "pilot": "BaselineController.fmu"}
    text = "[fmus]\n" + "".join(f'{r} = "{files[r]}"\n' for r in order)
    for (s, sp), (d, dp) in read_system(DEFAULT_SYSTEM).connections:
        if s == "plant":
            pairs = [(f"plant.{sp}", f"controller.{dp}"), (f"plant.{sp}", f"pilot.{dp}")]
        elif sp in ("X", "M"):
            pairs = [(f"controller.{sp}", f"plant.{dp}")]
        else:                                       # T1, T2: the pilot's thrusts fly the plant
            pairs = [(f"pilot.{sp}", f"plant.{dp}")]
        text += "".join(f'[[connections]]\nfrom = "{a}"\nto = "{b}"\n' for a, b in pairs)
    return text


#: The pilot's parameters: the baseline's slope-real gains ([baseline]) and the thrusters, the path of [controller].
_PILOT_TABLE = ('[pilot]\nactuators = "thrusters"\nthruster_d = 0.25\nT_fwd_max = 50.0\nT_rev_max = 40.0\n'
                'path_smoothing = 8.0\n')


def _pilot_scenario(tmp_path, order=("plant", "controller", "pilot"), name="pilot"):
    """slope-real with ``system = "<name>.toml"`` beside it and the [baseline] gains as the [pilot] table."""
    (tmp_path / f"{name}.toml").write_text(_pilot_system(order))
    text = (SCENARIO_DIR / "slope-real.toml").read_text()
    text = text.replace("[scenario]\n", f'[scenario]\nsystem = "{name}.toml"\n', 1)
    text = text.replace('name = "slope-real"', f'name = "slope-{name}"').replace("[baseline]\n", _PILOT_TABLE)
    p = tmp_path / f"slope-{name}.toml"
    p.write_text(text)
    return p


@pytest.fixture(scope="module")
def pilot(tmp_path_factory):
    return load_scenario(_pilot_scenario(tmp_path_factory.mktemp("pilot")))


def _hand_loop(sc, order, master, n=N, h=H):
    """The loop of the pure classes in the master's order (docs/EQUATIONS.md 7), rows in the rule's columns.

    GS: each FMU in ``order`` steps on the newest outputs of the FMUs before it and the previous step's of
    those after it; Jacobi: every FMU on the values of t_n.  Initialization in the same order: an FMU whose
    source has not initialized yet sees its inputs' start values (0.0).
    """
    pp, cp, bp = sc.plant, sc.controller, sc.params("pilot")
    sel = [plant_ports.OUTPUTS.index(i) for i in controller_ports.INPUTS]
    iX, iM = (controller_ports.OUTPUTS.index(k) for k in ("X", "M"))
    iT1, iT2 = (baseline_ports.OUTPUTS.index(k) for k in ("T1", "T2"))
    plant = Vehicle(pp)
    objs = {"controller": DiscreteController(cp), "pilot": DiscreteBaseline(bp)}
    out = {"plant": plant.outputs}
    ready = set()
    for r in order:                                   # initialization in the file's order
        if r == "plant":
            ready.add(r)
            continue
        objs[r].evaluate(tuple(out["plant"][i] for i in sel) if "plant" in ready else (0.0,) * len(sel))
        out[r] = objs[r].outputs()
        ready.add(r)
    names, cols = column_names([(r, plant_ports.OUTPUTS if r == "plant" else
                                 controller_ports.OUTPUTS if r == "controller" else baseline_ports.OUTPUTS)
                                for r in order])
    col_of = {c: i for i, c in enumerate(names)}
    idx = {r: [col_of[c] for c in cols[r]] for r in order}
    rows = np.full((n + 1, len(names)), np.nan)

    def record(k):
        rows[k, 0] = k * h
        for r in order:
            rows[k, idx[r]] = out[r]
    record(0)
    for k in range(n):
        seen = dict(out)                                 # the values exchanged at t_n (Jacobi)
        for r in order:
            src = out if master == "gauss-seidel" else seen
            if r == "plant":
                c, b = src["controller"], src["pilot"]
                out["plant"] = plant.step(c[iX], c[iM], h, b[iT1], b[iT2])
            else:
                objs[r].advance(h)
                objs[r].evaluate(tuple(src["plant"][i] for i in sel))
                out[r] = objs[r].outputs()
        record(k + 1)
    return {c: rows[:, i] for i, c in enumerate(names)}


def _assert_bit_equal(got, ref):
    for k in ref:
        np.testing.assert_array_equal(got[k], ref[k], err_msg=k)


# -- the system file ------------------------------------------------------------------------------------
def test_default_systems_keep_their_api_and_columns(fmu_dir):
    for f in (DEFAULT_SYSTEM, BASELINE_SYSTEM):
        s = load_system(f, fmu_dir)
        assert s.roles == ("plant", "controller")
        assert s.plant is s.ports("plant") and s.controller is s.ports("controller")
        assert s.to_controller.dst_ports == s.inputs["controller"].ports
        assert s.to_plant.dst_ports == s.inputs["plant"].ports == ("X", "M", "T1", "T2")
        assert s.plant.outputs == plant_ports.OUTPUTS
        assert result_columns(s) == RESULT_COLUMNS      # the baseline's missing estimates stay NaN columns


def test_a_system_names_any_number_of_fmus_in_its_order(fmu_dir, tmp_path):
    f = tmp_path / "pilot.toml"
    f.write_text(_pilot_system(("pilot", "plant", "controller")))
    s = load_system(f, fmu_dir)
    assert s.roles == ("pilot", "plant", "controller")
    ins = s.inputs["plant"]
    assert ins.ports == ("X", "M", "T1", "T2")
    assert [src for src, _ in ins.sources] == ["controller", "controller", "pilot", "pilot"]
    assert [s.ports(src).outputs[j] for src, j in ins.sources] == ["X", "M", "T1", "T2"]
    assert s.link("pilot", "plant").src_ports == ("T1", "T2")
    assert s.link("pilot", "controller").src_ports == ()
    assert s.inputs["pilot"].ports == s.inputs["controller"].ports == controller_ports.INPUTS
    # the column rule: the first FMU in the file's order keeps a name, the later ones are prefixed
    cols = result_columns(s)
    assert cols[:1 + len(baseline_ports.OUTPUTS)] == ("time",) + baseline_ports.OUTPUTS
    assert "controller.X" in cols and "controller.theta_rel" in cols and "X" in cols
    assert "controller.m_u_hat" not in cols and "m_u_hat" in cols   # only the adaptive law has estimates


def _system(tmp_path, extra, fmus=None):
    fmus = fmus or {"plant": "AUVPlant.fmu", "controller": "BottomFollowingController.fmu"}
    f = tmp_path / "s.toml"
    f.write_text("[fmus]\n" + "".join(f'{r} = "{v}"\n' for r, v in fmus.items()) + extra)
    return f


@pytest.mark.parametrize("conn, message", [
    (("plant.x", "autopilot.x"), "connection plant.x -> autopilot.x names an unknown FMU 'autopilot' "
                                 "(FMUs: plant, controller)"),
    (("plant.x", "controller.xx"), "connection plant.x -> controller.xx: controller (BottomFollowingController.fmu) "
                                   "has no variable 'xx'"),
    (("plant.x", "plant.X"), "connection plant.x -> plant.X joins plant to itself"),
    (("controller.x", "plant.X"), "connection controller.x -> plant.X must go from an output to an input "
                                  "(controller.x is input, plant.X is input)"),
])
def test_a_bad_connection_is_refused_naming_file_fmu_and_port(fmu_dir, tmp_path, conn, message):
    f = _system(tmp_path, f'[[connections]]\nfrom = "{conn[0]}"\nto = "{conn[1]}"\n')
    with pytest.raises(SystemError_) as e:
        load_system(f, fmu_dir)
    assert str(e.value).startswith(f"{f}: {message}")


def test_an_input_fed_twice_is_refused_naming_both_sources(fmu_dir, tmp_path):
    f = _system(tmp_path, '[[connections]]\nfrom = "controller.X"\nto = "plant.X"\n'
                          '[[connections]]\nfrom = "pilot.X"\nto = "plant.X"\n',
                {"plant": "AUVPlant.fmu", "controller": "BottomFollowingController.fmu",
                 "pilot": "BaselineController.fmu"})
    with pytest.raises(SystemError_) as e:
        load_system(f, fmu_dir)
    assert str(e.value) == f"{f}: connection pilot.X -> plant.X: plant.X is already connected (from controller.X)"


@pytest.mark.parametrize("text, message", [
    ("[fmus]\n", "[fmus] must name at least one FMU"),
    ('[fmus]\n"a.b" = "AUVPlant.fmu"\n', "[fmus] role 'a.b' must be a name without dots"),
    ('[fmus]\nplant = 3\n', "[fmus] plant = 3 must be an FMU file name"),
    ('[fmus]\nplant = "AUVPlant.fmu"\n[[connections]]\nfrom = "plant"\nto = "x.y"\n',
     "connection {'from': 'plant', 'to': 'x.y'} needs from = 'fmu.port', to = 'fmu.port'"),
    ('[fmus]\nplant = "AUVPlant.fmu"\n[wires]\n', "unknown table(s) ['wires']"),
])
def test_a_bad_system_file_is_refused_naming_it(tmp_path, text, message):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(SystemError_) as e:
        read_system(f)
    assert str(e.value).startswith(f"system description {f}: {message}")


def test_the_6dof_system_file_is_the_port_contract():
    d = read_system(SYSTEM_6DOF)
    assert d.roles == ("plant", "heading", "controller")
    assert d.fmus == {"plant": "AUV6DOF.fmu", "heading": "HeadingAutopilot.fmu",
                      "controller": "BottomFollowingController.fmu"}
    got = {(f"{s}.{sp}", f"{t}.{tp}") for (s, sp), (t, tp) in d.connections}
    want = {(f"plant.{p}", f"heading.{p}") for p in ("x", "y", "psi", "r", "u", "theta", "phi")}   # + issue 25
    want |= {("heading.delta_r", "plant.delta_r")}
    want |= {(f"plant.{p}", f"controller.{p}") for p in controller_ports.INPUTS}
    want |= {(f"controller.{p}", f"plant.{p}") for p in ("X", "M", "T1", "T2", "delta_s", "n_prop")}
    assert got == want and len(d.connections) == len(want)
    # the 3-DOF loop's connections are all there, by the same names
    assert {(s, t) for (s, t) in got if not ("heading" in s or "heading" in t)} - {
        ("controller.delta_s", "plant.delta_s"), ("controller.n_prop", "plant.n_prop")} == {
        (f"{s}.{sp}", f"{t}.{tp}") for (s, sp), (t, tp) in read_system(DEFAULT_SYSTEM).connections}


# -- the master's orders: the exact data flow --------------------------------------------------------------
@pytest.mark.parametrize("order, master", [(("plant", "controller", "pilot"), "gauss-seidel"),
                                           (("pilot", "plant", "controller"), "gauss-seidel"),
                                           (("plant", "controller", "pilot"), "jacobi")])
def test_master_data_flow_is_the_stated_order_bit_for_bit(fmu_dir, tmp_path, order, master):
    sc = load_scenario(_pilot_scenario(tmp_path, order))
    r = run_cosim(sc, H, master, fmu_dir=fmu_dir, t_end=T_END)
    assert r.status == "ok" and r.steps == N
    ref = _hand_loop(sc, order, master)
    assert list(r.columns) == list(ref)
    _assert_bit_equal(r.columns, ref)
    # the plain-Python loop (the slave classes, no FMI) gives the same rows
    _assert_bit_equal(run_sampled(sc, H, master, t_end=T_END).columns, ref)


def test_the_order_is_the_files_and_changes_the_run(fmu_dir, tmp_path):
    """The same graph with the pilot first: another Gauss-Seidel run (the pilot one step behind the plant);
    the column rule follows the order (the first FMU with a name keeps it)."""
    a = run_cosim(load_scenario(_pilot_scenario(tmp_path, name="a")), H, fmu_dir=fmu_dir, t_end=T_END).columns
    b = run_cosim(load_scenario(_pilot_scenario(tmp_path, ("pilot", "plant", "controller"), name="b")), H,
                  fmu_dir=fmu_dir, t_end=T_END).columns
    # first in the order, the pilot initializes before the plant: at its inputs' start values (0.0), so its
    # initial command differs (full reverse at the plant's initial state, full ahead at x = z = 0)
    assert (a["pilot.T1"][0], b["T1"][0]) == (-40.0, 50.0)
    # later, first in the order, the pilot steps on the plant's previous outputs (one step of its own ahead)
    assert a["z"][0] == b["z"][0] and np.max(np.abs(a["pilot.s"] - b["s"])) > 1e-3
    assert "controller.T1" in b and "pilot.T1" not in b


def test_a_third_fmu_that_only_reads_changes_nothing(fmu_dir, pilot):
    """The pilot graph's plant and pilot = the two-FMU baseline run's plant and controller, bit for bit."""
    three = run_cosim(pilot, H, fmu_dir=fmu_dir, t_end=T_END).columns
    base = load_scenario("slope-real")
    two = run_cosim(base, H, fmu_dir=fmu_dir, t_end=T_END, system=BASELINE_SYSTEM,
                    controller_params=base.baseline_params()).columns
    for k in plant_ports.OUTPUTS:
        np.testing.assert_array_equal(three[k], two[k], err_msg=k)
    for k in baseline_ports.OUTPUTS:
        np.testing.assert_array_equal(three[f"pilot.{k}"], two[k], err_msg=k)
    assert np.isnan(two["m_u_hat"]).all() and not np.isnan(three["m_u_hat"]).any()


def test_default_scenarios_run_the_fast_loop_and_the_slave_loop_alike(fmu_dir):
    """For the two-FMU default the plain loop keeps its fast path; the slave path (a SystemDescription) agrees."""
    sc = load_scenario("slope-real")
    fast = run_sampled(sc, H, t_end=T_END).columns
    slaves = run_sampled(sc, H, t_end=T_END, system=read_system(DEFAULT_SYSTEM).with_fmu(
        "controller", "BottomFollowingController.fmu")).columns
    fmu = run_cosim(sc, H, fmu_dir=fmu_dir, t_end=T_END).columns
    assert list(fast) == list(slaves) == list(fmu) == list(RESULT_COLUMNS)
    _assert_bit_equal(slaves, fast)
    _assert_bit_equal(fmu, fast)


def test_every_instance_is_ended_as_the_state_machine_allows(fmu_dir, pilot, lifecycle):
    """A run stopped by a hook: all three terminated and freed.  The pilot refusing its parameter when
    initialization ends (fatal in pythonfmu): the pilot left alone, the plant and the controller, initialized
    before it in the file's order, terminated and freed."""
    import dataclasses

    from tests.helpers import assert_freed
    r = run_cosim(pilot, H, fmu_dir=fmu_dir, t_end=1.0, step_finished=lambda n, t: "stop" if n == 3 else None)
    assert r.status == "failed" and r.reason == "stop" and r.steps == 3 and len(r.columns["time"]) == 4
    assert_freed(lifecycle, terminated=("plant", "controller", "pilot"))
    lifecycle["calls"].clear()
    bad = dataclasses.replace(pilot, others=(("pilot", dataclasses.replace(pilot.params("pilot"), lookahead=-1.0)),))
    r = run_cosim(bad, H, fmu_dir=fmu_dir, t_end=1.0)
    assert r.status == "failed" and r.phase == "initialization" and len(r.columns["time"]) == 0
    assert_freed(lifecycle, terminated=("plant", "controller"), abandoned=("pilot",))


def test_a_failure_names_the_role(fmu_dir, pilot):
    """The pilot's parameter out of bounds in a scenario built in code: the FMU refuses, naming its role."""
    import dataclasses
    bad = dataclasses.replace(pilot, others=(("pilot", dataclasses.replace(pilot.params("pilot"),
                                                                           lookahead=-1.0)),))
    r = run_cosim(bad, H, fmu_dir=fmu_dir, t_end=0.2)
    assert r.status == "failed" and r.phase == "initialization"
    assert r.reason.startswith("pilot: fmi2ExitInitializationMode returned") and "pilot.lookahead = -1.0" in r.reason
    s = run_sampled(bad, H, t_end=0.2)
    assert s.status == "failed" and s.reason.startswith("pilot: exitInitializationMode failed") \
        and "lookahead" in s.reason


# -- scenarios --------------------------------------------------------------------------------------------
def test_a_scenario_names_its_system_and_role_tables(pilot, tmp_path):
    assert pilot.roles == ("plant", "controller", "pilot")
    assert pathlib.Path(pilot.system).name == "pilot.toml" and not pilot.default_system
    bp = pilot.params("pilot")
    assert type(bp).__name__ == "BaselineParams" and bp.actuators == "thrusters" and bp.path_smoothing == 8.0
    assert bp.lookahead == 3.5          # the slope-real baseline gains, from the [pilot] table
    assert load_scenario("slope").default_system and load_scenario("slope").roles == ("plant", "controller")
    # a name in harness/systems/ or beside the scenario; .toml may be left out
    assert system_file("closed_loop_6dof") == SYSTEM_6DOF
    assert system_file("pilot.toml", beside=pilot.source) == pathlib.Path(pilot.system)
    # the overrides of another role are checked like the table
    assert pilot.replace(tables={"pilot": {"Kp_theta": 100.0}}).params("pilot").Kp_theta == 100.0


@pytest.mark.parametrize("edit, message", [
    (("lookahead = 3.5", "lookahead = -2.0"), "[pilot]"),
    (("[pilot]\n", "[pilot]\nlook_ahead = 2.0\n"), "[pilot] has unknown key 'look_ahead'"),
    (("[pilot]\n", "[heading]\nk = 1.0\n[pilot]\n"), "unknown table(s) ['heading']; expected [scenario], [plant], "
                                                      "[controller], [pilot] and optionally [baseline]"),
    (('system = "pilot.toml"', 'system = "nowhere.toml"'), "[scenario] system: system description 'nowhere.toml' "
                                                           "not found"),
])
def test_a_bad_role_table_or_system_is_refused_naming_file_and_key(tmp_path, edit, message):
    from auvcore.spec import ParameterError
    p = _pilot_scenario(tmp_path)
    p.write_text(p.read_text().replace(*edit, 1))
    with pytest.raises((ScenarioError, ParameterError)) as e:
        load_scenario(p)
    assert str(p) in str(e.value) and message in str(e.value)
    if isinstance(e.value, ParameterError):
        assert "lookahead" in str(e.value) and "-2.0" in str(e.value)


def test_a_scenario_system_needs_a_plant_and_a_controller(tmp_path):
    (tmp_path / "two.toml").write_text('[fmus]\nplant = "AUVPlant.fmu"\nautopilot = "BaselineController.fmu"\n')
    (tmp_path / "base.toml").write_text('[fmus]\nplant = "AUVPlant.fmu"\ncontroller = "BottomFollowingController.fmu"\n'
                                        'baseline = "BaselineController.fmu"\n')
    for sys_name, message in (("two.toml", "has no FMU in role(s) ['controller']"),
                              ("base.toml", "has a role 'baseline'")):
        p = tmp_path / f"s-{sys_name}"
        p.write_text(f'[scenario]\nsystem = "{sys_name}"\n')
        with pytest.raises(ScenarioError, match=rf"^{p}: the system .*{sys_name}") as e:
            load_scenario(p)
        assert message in str(e.value)


# -- the command line ---------------------------------------------------------------------------------------
def test_simulate_runs_a_three_fmu_scenario(fmu_dir, tmp_path):
    p = _pilot_scenario(tmp_path)
    p.write_text(p.read_text().replace("t_end = 220.0", "t_end = 10.0"))
    out = tmp_path / "run"
    assert main(["simulate", str(p), "--out", str(out), "--fmu-dir", str(fmu_dir), "--no-plots",
                 "--set", "pilot.Kp_theta=120"]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["mission"]["reached_t_end"] and s["steps"] == N and s["roles"] == ["plant", "controller", "pilot"]
    assert s["system"] == str(tmp_path / "pilot.toml")
    cols = read_csv(out / "results.csv")
    sc = load_scenario(p).replace(tables={"pilot": {"Kp_theta": 120.0}})
    ref = run_sampled(sc, H, t_end=10.0).columns
    assert list(cols) == list(ref)
    for k in ref:                      # results.csv holds 17 significant digits: a lossless round trip
        np.testing.assert_array_equal(cols[k], ref[k], err_msg=k)
    assert s["max_abs_M"] == np.max(np.abs(cols["M"]))


def test_cli_refuses_what_a_three_fmu_scenario_cannot_do(fmu_dir, tmp_path, capsys):
    p = _pilot_scenario(tmp_path)
    assert main(["simulate", str(p), "--engine", "monolithic", "--out", str(tmp_path / "m")]) == 2
    err = capsys.readouterr().err
    assert "monolithic engine integrates the two-FMU loop" in err and "pilot.toml" in err
    assert main(["simulate", str(p), "--set", "heading.k=1", "--out", str(tmp_path / "m")]) == 2
    assert "SECTION one of plant, controller, pilot, baseline" in capsys.readouterr().err
    assert main(["stability", str(p), "--out", str(tmp_path / "st")]) == 2
    assert "linearises the two-FMU loop" in capsys.readouterr().err
    (tmp_path / "pilot.toml").write_text(_pilot_system().replace('to = "pilot.x"', 'to = "pilot.xx"'))
    assert main(["simulate", str(p), "--out", str(tmp_path / "m"), "--fmu-dir", str(fmu_dir)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "connection plant.x -> pilot.xx" in err and "has no variable 'xx'" in err


# -- the 6-DOF loop of the port contract: the plant, the heading autopilot, the bottom follower -------------
#: The [plant] keys of slope-real the 6-DOF plant shares (its start, the current, the two thrusters).
_SHARED_PLANT_KEYS = ("x0", "z0", "theta0", "u0", "w0", "q0", "V_c", "theta_c", "thruster_d", "T_fwd_max",
                      "T_rev_max", "thruster_tau", "max_substep")


def _six_dof_scenario(tmp_path, t_end=10.0):
    """slope-real on closed_loop_6dof.toml: the auv160 plant with slope-real's start, current and thrusters, the
    heading autopilot's defaults, slope-real's controller (a test scenario; the shipped ones are the lead's)."""
    text = (SCENARIO_DIR / "slope-real.toml").read_text()
    head, rest = text.split("[plant]\n", 1)
    plant, ctrl = rest.split("[controller]\n", 1)
    keep = [ln for ln in plant.splitlines() if ln.split("=")[0].strip() in _SHARED_PLANT_KEYS]
    head = head.replace("[scenario]\n", '[scenario]\nsystem = "closed_loop_6dof.toml"\n', 1)
    head = head.replace("t_end = 220.0", f"t_end = {t_end!r}").replace('name = "slope-real"', 'name = "slope-6dof-test"')
    p = tmp_path / "slope-6dof-test.toml"
    p.write_text(head + '[plant]\nvehicle = "auv160"\n' + "\n".join(keep) + "\n\n[heading]\n\n[controller]\n"
                 + ctrl.split("[baseline]")[0])
    return p


@pytest.mark.parametrize("master", ["gauss-seidel", "jacobi"])
def test_the_6dof_loop_runs_through_the_master_as_the_plain_loop_bit_for_bit(fmu_dir, tmp_path, master):
    sc = load_scenario(_six_dof_scenario(tmp_path))
    assert sc.roles == ("plant", "heading", "controller") and sc.system == str(SYSTEM_6DOF)
    assert [type(sc.params(r)).__name__ for r in sc.roles] == ["SixDofParams", "HeadingParams", "ControllerParams"]
    r = run_cosim(sc, H, master, fmu_dir=fmu_dir)
    assert r.status == "ok" and r.steps == N
    cols = result_columns(load_system(SYSTEM_6DOF, fmu_dir))
    assert tuple(r.columns) == cols and not [c for c in cols if "." in c]   # no name repeats in this graph
    s = run_sampled(sc, H, master)
    assert s.status == "ok"
    _assert_bit_equal(s.columns, r.columns)


def test_campaigns_swap_the_controller_role_and_refuse_a_role_they_cannot_swap(fmu_dir, tmp_path):
    from harness.campaigns.compare import controller_systems
    from harness.campaigns.roa import RoaError, run_roa
    sc = load_scenario(_six_dof_scenario(tmp_path))
    adaptive, baseline = controller_systems(sc)
    assert adaptive.fmus == read_system(SYSTEM_6DOF).fmus
    assert baseline.fmus == {**adaptive.fmus, "controller": "BaselineController.fmu"}
    assert baseline.connections == adaptive.connections
    r = run_cosim(sc, H, fmu_dir=fmu_dir, t_end=1.0, system=baseline, controller_params=sc.baseline_params())
    assert r.status == "ok" and np.isnan(r.columns["m_u_hat"]).all() and "psi_d" in r.columns
    # a region-of-attraction cell with each controller in the controller role of the 6-DOF loop
    from harness.campaigns.roa import _point_scenario, run_cell
    start = _point_scenario(sc, 1.0, 0.1, 0.3)
    for c in ("adaptive", "baseline"):
        row = run_cell({"controller": c, "dz0": 1.0, "dtheta0": 0.1, "u0": 0.3, "scenario": start,
                        "fmu_dir": str(fmu_dir), "step_s": H, "t_end": 1.0})
        assert (row["status"], row["reason"], row["t_reached_s"]) == ("ok", "", 1.0), c
    # a scenario whose controller role is already the baseline has nothing to swap
    base = tmp_path / "base.toml"
    base.write_text('[scenario]\nsystem = "closed_loop_baseline.toml"\n')
    with pytest.raises(RoaError, match="swaps the controller role's FMU; .* has BaselineController.fmu there"):
        run_roa(load_scenario(base), out_dir=tmp_path / "roa", fmu_dir=fmu_dir)


def test_compare_puts_the_baseline_in_the_controller_role_of_the_6dof_loop(fmu_dir, tmp_path):
    p = _six_dof_scenario(tmp_path, t_end=2.0)
    out = tmp_path / "cmp"
    assert main(["compare", str(p), "--fmu-dir", str(fmu_dir), "--out", str(out)]) == 0
    res = json.loads((out / "compare.json").read_text())
    assert [c["status"] for c in res["controllers"].values()] == ["ok", "ok"]
    sc = load_scenario(p)
    ref = run_cosim(sc, H, fmu_dir=fmu_dir, t_end=2.0).columns          # the adaptive run, as compare ran it
    assert res["controllers"]["adaptive"]["max_abs_M"] == float(np.max(np.abs(ref["M"])))
