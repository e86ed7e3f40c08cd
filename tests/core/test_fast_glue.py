"""The fast paths of the slave glue (auvcore/fmi.py, issue 26 item 3) against pythonfmu's and the exact paths.

Each fast path must give what the path it short-cuts gives, value for value and error for error:
get_real/set_real against pythonfmu's ``Fmi2Slave`` methods, the one-pass input check against the per-port
check (``spec.input_problem``), the one-sum finiteness tests against the field-by-field ones.  In-process
slave classes (no FMU build); the FMUs' own behaviour tests (tests/fmus/) run the same code inside the FMUs.
"""
import math
import random
from collections import namedtuple

import pytest
from pythonfmu import Fmi2Slave

from auvcore import fmi, spec
from harness.engines.system import slave_class

KINDS = ("plant6dof", "heading", "controller", "plant", "baseline")


def _slave(kind):
    return slave_class(kind)(instance_name=f"fast-{kind}")


def _vrs(s, causality, kind=None):
    """The value references of ``causality`` (of the variable class ``kind``: "Real", "Integer", "Boolean")."""
    return [vr for vr, v in s.vars.items() if v.causality.name == causality and kind in (None, type(v).__name__)]


@pytest.mark.parametrize("kind", KINDS)
def test_get_and_set_real_as_pythonfmu(kind):
    """Any list of Real value references (in order, shuffled, repeated, one) reads and writes as pythonfmu's."""
    s = _slave(kind)
    rng = random.Random(7)
    ins, outs = _vrs(s, "input", "Real"), _vrs(s, "output", "Real")
    reals = [vr for vr, v in s.vars.items() if type(v).__name__ == "Real"]
    lists = [ins, outs, outs[::-1], [outs[0]], ins + ins[:2], rng.sample(reals, min(9, len(reals)))]
    for vrs in lists * 2:                          # the second time through the cached plans
        values = [rng.uniform(-3.0, 3.0) for _ in vrs]
        s.set_real(vrs, values)
        assert s.get_real(vrs) == Fmi2Slave.get_real(s, vrs)
        Fmi2Slave.set_real(s, vrs, [v + 1.0 for v in values])
        got = s.get_real(vrs)
        assert got == Fmi2Slave.get_real(s, vrs) and all(type(v) is float for v in got)
    # a value is stored as given (pythonfmu's setter), and read back through float()
    s.set_real([ins[0]], [2])
    assert getattr(s, s.vars[ins[0]].name) == 2 and type(getattr(s, s.vars[ins[0]].name)) is int
    assert s.get_real([ins[0]]) == [2.0]
    # fewer values than references: pythonfmu's path (zip: the first ones set)
    s.set_real(ins[:2], [0.5])
    assert s.get_real(ins[:2])[0] == 0.5


@pytest.mark.parametrize("kind", KINDS + ("envelope",))
def test_integer_and_boolean_ports_read_and_write_as_pythonfmu(kind):
    """The Integer and Boolean ports (EQUATIONS 7.1): a value set is kept as a float (what the equations read), and
    read back as pythonfmu's get_integer/get_boolean read it (int(), bool()); a Real or a parameter in the list
    takes pythonfmu's path with its error."""
    s = _slave(kind)
    rng = random.Random(11)
    for cls, get, put, make in (("Integer", "get_integer", "set_integer", lambda: rng.randrange(0, 10 ** 6)),
                                ("Boolean", "get_boolean", "set_boolean", lambda: rng.random() < 0.5)):
        vrs = _vrs(s, "input", cls) + _vrs(s, "output", cls)
        for lst in ([vrs, vrs[::-1], vrs[:1]] if vrs else []) * 2:    # the second time through the cached plans
            values = [make() for _ in lst]
            getattr(s, put)(lst, values)
            assert [getattr(s, s.vars[vr].name) for vr in lst] == [float(v) for v in values]
            assert all(type(getattr(s, s.vars[vr].name)) is float for vr in lst)
            got = getattr(s, get)(lst)
            assert got == getattr(Fmi2Slave, get)(s, lst) == list(values)
            assert all(type(v) is (int if cls == "Integer" else bool) for v in got)
        reals = _vrs(s, "output", "Real")
        with pytest.raises(TypeError, match=f"valueReference={reals[0]} is not of type {cls}"):
            getattr(s, get)(vrs[:1] + reals[:1])
        with pytest.raises(TypeError, match=f"valueReference={reals[0]} is not of type {cls}"):
            getattr(s, put)(reals[:1], [make()])
    assert s.get_integer([]) == [] and s.get_boolean([]) == []
    flags = [vr for vr, v in s.vars.items() if type(v).__name__ == "Boolean" and v.causality.name == "parameter"]
    if flags:                                      # a Boolean parameter: pythonfmu's path, the value kept as given
        s.set_boolean(flags[:1], [True])
        assert getattr(s, s.vars[flags[0]].name) is True and s.get_boolean(flags[:1]) == [True]


@pytest.mark.parametrize("kind", ("plant6dof", "controller"))
def test_errors_of_get_and_set_real_as_pythonfmu(kind):
    s = _slave(kind)
    missing = max(s.vars) + 10
    with pytest.raises(KeyError):
        s.get_real([missing])
    with pytest.raises(KeyError):
        s.set_real([missing], [1.0])
    strings = [vr for vr, v in s.vars.items() if type(v).__name__ != "Real"]
    if strings:
        with pytest.raises(TypeError, match=f"valueReference={strings[0]} is not of type Real"):
            s.get_real([_vrs(s, "output")[0], strings[0]])
        with pytest.raises(TypeError, match=f"valueReference={strings[0]} is not of type Real"):
            s.set_real([strings[0]], [1.0])
    assert s.get_real([]) == [] and s.set_real([], []) is None


def _exact_inputs_problem(s, t, values):
    saved, s._limits_fast = s._limits_fast, None
    try:
        return s._inputs_problem(t, values)
    finally:
        s._limits_fast = saved


@pytest.mark.parametrize("kind", KINDS)
def test_one_pass_input_check_gives_the_per_port_verdict(kind):
    """Accepted exactly when every input is a finite float within its limit; else the per-port message."""
    s = _slave(kind)
    assert s._limits_fast is not None
    rng = random.Random(3)
    odd = [math.nan, math.inf, -math.inf, 1, True, None, "1.0", 1e300, -0.0, 5e-324]
    for trial in range(400):
        values = [rng.uniform(-1.2, 1.2) * lim for lim in s._limits]
        if trial % 2:
            values[rng.randrange(len(values))] = rng.choice(odd)
        if trial % 7 == 0:
            k = rng.randrange(len(values))
            values[k] = s._limits[k] * rng.choice((1.0, -1.0))           # exactly at the limit: accepted
        exact = _exact_inputs_problem(s, 1.5, tuple(values))
        assert s._inputs_problem(1.5, tuple(values)) == exact
        ok = all(spec.input_problem(n, v, lim) is None for n, v, lim in zip(s._input_names, values, s._limits))
        assert (exact is None) == ok


def test_one_sum_finiteness_tests_agree_with_the_exact_ones():
    Out = namedtuple("Out", "a b rates n flag aux")
    rng = random.Random(5)
    specials = [math.nan, math.inf, -math.inf, 1e308, -1e308, 0.0]
    for trial in range(600):
        a, b = (rng.choice(specials) if rng.random() < 0.2 else rng.uniform(-1e3, 1e3) for _ in range(2))
        rates = tuple(rng.choice(specials) if rng.random() < 0.1 else rng.uniform(-1, 1) for _ in range(4))
        aux = [rng.choice(specials) if rng.random() < 0.1 else rng.uniform(-1, 1) for _ in range(2)]
        out = Out(a, b, rates, 3, rng.random() < 0.5, aux)
        exact = ([n for n, v in zip(out._fields, out) if isinstance(v, float) and not math.isfinite(v)]
                 + [n for n, v in zip(out._fields, out)
                    if isinstance(v, (tuple, list)) and not all(math.isfinite(r) for r in v)])
        assert fmi._non_finite(out) == exact
        state = (a, b) + rates
        assert fmi._all_finite_values(state) == all(math.isfinite(v) for v in state)
    # sums that overflow are left to the exact tests: all finite, the answer is still "finite"
    big = Out(1e308, 1e308, (1e308, 1e308), 0, False, [])
    assert fmi._non_finite(big) == [] and fmi._all_finite_values((1e308, 1e308)) is True


def test_a_refused_input_keeps_its_message_and_the_state():
    """An input beyond its limit set through the fast set_real is refused by do_step, naming it."""
    s = _slave("heading")
    s.setup_experiment(0.0, 10.0, None)
    s.enter_initialization_mode()
    s.set_real(_vrs(s, "input"), [0.0, 0.0, 0.0, 0.0, 1.5])
    s.exit_initialization_mode()
    outs = _vrs(s, "output")
    before = s.get_real(outs)
    name, limit = s._input_names[0], s._limits[0]
    s.set_real([_vrs(s, "input")[0]], [2.0 * limit])
    assert s.do_step(0.0, 0.05) is False
    msg = s.log_queue[-1].msg
    assert f"input {name} = {2.0 * limit!r} exceeds the limit" in msg and "step refused, state kept" in msg
    s.set_real([_vrs(s, "input")[0]], [0.0])
    assert s.get_real(outs) == before


@pytest.mark.parametrize("kind", KINDS)
def test_the_same_tuple_object_reads_and_writes_as_pythonfmu(kind):
    """get_real/set_real keep the plan of the last value-reference tuple (the FMUs' library passes one tuple object
    per batch at every call): the same tuple again, another tuple, a list of the same references and the first
    tuple once more all read and write as pythonfmu's."""
    s = _slave(kind)
    rng = random.Random(5)
    ins, outs = tuple(_vrs(s, "input", "Real")), tuple(_vrs(s, "output", "Real"))
    for vrs in (ins, ins, outs, list(ins), ins, outs[::-1], outs[::-1], ins):
        values = tuple(rng.uniform(-3.0, 3.0) for _ in vrs)
        s.set_real(vrs, values)
        assert s.get_real(vrs) == Fmi2Slave.get_real(s, list(vrs))
        assert s.get_real(outs) == Fmi2Slave.get_real(s, list(outs))


def test_a_controller_whose_law_hook_is_overridden_keeps_its_override():
    """The controllers' do_step forms _step/_law/_evaluated inline; a subclass overriding one of them gets
    PortSlave's do_step, so its override is what refuses the step."""
    class Refusing(slave_class("heading")):
        def _law(self, meas):
            return "an override refuses" if self._ctrl.last is not None else super()._law(meas)

    for cls, refused in ((slave_class("heading"), False), (Refusing, True)):
        s = cls(instance_name="override")
        s.setup_experiment(0.0, 10.0, None)
        s.enter_initialization_mode()
        s.set_real(_vrs(s, "input"), [0.0, 0.0, 0.0, 0.0, 1.5])
        s.exit_initialization_mode()
        assert s._inline_step is not refused
        assert s.do_step(0.0, 0.05) is not refused
        if refused:
            assert "an override refuses after the step from t = 0.0 s" in s.log_queue[-1].msg
