"""Physics of the 6-DOF truth plant (fmu_6dof, docs/EQUATIONS.md section 17), each as a test.

* kinetic energy 1/2 nu^T M nu conserved with no damping, lift, restoring or input (C(nu) skew);
* the vertical plane of the 3-DOF plant recovered when sway, roll and yaw are at rest and the
  extra terms are zero, driven by the slope scenario's commands;
* the free pitch period 2 pi sqrt((I_y - M_qdot) / (W z_G)) at rest;
* remus100: Prestero's cruise speed at his propeller setting, the trim at 1.5 m/s by a Newton
  solver on the plant's own equations against the small-angle trim, the roll heel of the
  propeller torque.
"""
import dataclasses
import math

import numpy as np
import pytest

from auvcore.model import GRAVITY
from fmu_6dof import dynamics as d6
from fmu_6dof.model import kinetic_energy, model_from_plant, resolve
from fmu_6dof.params import PRESETS, SixDofParams, coefficient
from fmu_plant import dynamics as d3
from fmu_plant.params import PlantParams

ZERO_DAMPING = dict(
    X_uu=0.0, X_ww=0.0, X_qq_res=0.0, X_wq_res=0.0, Y_uv_res=0.0, Y_vv=0.0, Y_rr=0.0, Y_ur_res=0.0,
    Z_uw_res=0.0, Z_ww=0.0, Z_qq=0.0, Z_uq_res=0.0, K_pp=0.0, M_qq=0.0, M_uq_res=0.0, M_w2=0.0,
    M_uw_res=0.0, M_uabsw=0.0, M_wabsq=0.0, M_ww=0.0, N_rr=0.0, N_ur_res=0.0, N_v2=0.0, N_uv_res=0.0,
    N_uabsv=0.0, N_vabsr=0.0, N_vv=0.0, fins=False, restoring=False)


def _state(phi=0.0, theta_ned=0.0, psi=0.0, nu=(0.0,) * 6, pos=(0.0, 0.0, 40.0)):
    return tuple(pos) + d6.quaternion(phi, theta_ned, psi) + tuple(nu)


@pytest.mark.parametrize("vehicle", ["auv160", "remus100"])
def test_kinetic_energy_is_conserved_without_damping(vehicle):
    """nu^T C(nu) nu = 0 (Fossen 2021 Theorem 3.2): from a tumbling start with every dissipative,
    lift and restoring term zero and no input, T = 1/2 nu^T M nu stays constant to 1e-9 relative
    over 100 s (RK4, dt = 0.0025 s; the RK4 truncation leaves about 1e-10).  M has the added-mass cross terms and
    the m z_G coupling of r_G, so C_RB and C_A are both exercised."""
    md = resolve(SixDofParams(vehicle=vehicle)).replace(**ZERO_DAMPING)
    s = _state(0.3, -0.2, 1.0, nu=(1.2, 0.3, -0.25, 0.8, 0.35, -0.45))
    T0 = kinetic_energy(md, s[7:])
    worst = 0.0
    for k in range(40000):
        s = d6.rk4_step(s, md, 0.0025, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        if k % 100 == 99:
            worst = max(worst, abs(kinetic_energy(md, s[7:]) / T0 - 1.0))
    assert worst < 1e-9, worst
    assert abs(s[10]) > 0.1 and abs(s[12]) > 0.1      # it did tumble: roll and yaw rates stay large


def _slope_commands(t_end):
    from harness.engines.sampled import run_sampled
    from harness.scenario import load_scenario
    sc = load_scenario("slope")
    h = 0.0025
    r = run_sampled(sc, h, t_end=t_end)
    return sc.plant, h, r.columns


@pytest.fixture(scope="module")
def slope_run():
    return _slope_commands(60.0)


@pytest.mark.parametrize("restoring", [False, True])
def test_vertical_plane_reduces_to_the_3dof_plant(slope_run, restoring):
    """Sway, roll and yaw at rest, the extra terms zero (model_from_plant): the 6-DOF plant driven by
    the slope scenario's commands X, M (60 s at h = 0.0025 s, the paper's violent start: |M| to
    6 kN.m) follows the 3-DOF plant driven by the same commands to 1e-9 in every state, with the
    current of the scenario; also with the 3-DOF plant's z_G and B_minus_W on (one restoring
    function for both)."""
    pp, h, c = slope_run
    if restoring:
        pp = dataclasses.replace(pp, z_G=0.0341, B_minus_W=15.0)
    md = model_from_plant(pp)
    cur = (pp.V_c * math.cos(pp.theta_c), 0.0, pp.V_c * math.sin(pp.theta_c))
    s3 = (pp.x0, pp.z0, pp.theta0, pp.u0, pp.w0, pp.q0)
    s6 = _state(0.0, -pp.theta0, 0.0, nu=(pp.u0, 0.0, pp.w0, 0.0, -pp.q0, 0.0), pos=(pp.x0, 0.0, pp.z0))
    worst = 0.0
    for X, M in zip(c["X"][:-1], c["M"][:-1]):
        s3 = d3.integrate(s3, X, M, pp, h)
        s6 = d6.integrate(s6, md, h, pp.max_substep, X_ext=X, M_ext=-M, current=cur)
        theta6 = -d6.euler(*s6[3:7])[1]
        err = max(abs(s3[0] - s6[0]), abs(s3[1] - s6[2]), abs(s3[2] - theta6), abs(s3[3] - s6[7]),
                  abs(s3[4] - s6[9]), abs(s3[5] + s6[11]))
        worst = max(worst, err)
    assert worst < 1e-9, worst
    assert max(abs(v) for v in (s6[1], s6[8], s6[10], s6[12])) == 0.0     # lateral states exactly at rest
    if not restoring:   # the shipped run itself: the 3-DOF states recorded by the loop
        assert s3[1] == pytest.approx(c["z_true"][-1], abs=1e-9)


@pytest.mark.parametrize("vehicle", ["auv160", "remus100"])
def test_free_pitch_period(vehicle):
    """At rest from a 0.05 rad pitch offset, no current: the pitch oscillates with the period
    2 pi sqrt((I_y - M_qdot) / (W z_G)) within 1 % (measured between the first and the fourth
    downward zero crossing; about 7.5 s for REMUS 100, 9.9 s at 160 kg)."""
    p = SixDofParams(vehicle=vehicle, u0=0.0, actuators="force", B_minus_W_scale=0.0)
    md = resolve(p)
    I = coefficient(p, "I_y") - coefficient(p, "M_qdot")
    expected = 2.0 * math.pi * math.sqrt(I / (md.W * md.z_G))
    s = _state(0.0, 0.05, 0.0)
    dt, t, prev, crossings = 0.01, 0.0, None, []
    while len(crossings) < 4 and t < 10 * expected:
        s = d6.rk4_step(s, md, dt, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        t += dt
        th = d6.euler(*s[3:7])[1]
        if prev is not None and prev > 0.0 >= th:
            crossings.append(t - dt * th / (th - prev))
        prev = th
    period = (crossings[-1] - crossings[0]) / 3.0
    assert period == pytest.approx(expected, rel=0.01), (period, expected)


# --------------------------------------------------------------------------- remus100: cruise and trim
REMUS = SixDofParams(vehicle="remus100")


def test_remus100_propeller_at_prestero_cruise_point():
    """The propeller of the preset (auvcore.propulsion, calibrated through Prestero's cruise point)
    gives his X_prop = 3.86 N on the hull and K_prop = -0.543 N.m at 1500 rpm and 1.5 m/s (to 1e-9)."""
    md = resolve(REMUS)
    X, K = d6.propeller_forces(1500.0 / 60.0, 1.5, md)
    assert X == pytest.approx(3.86, abs=1e-9)
    assert K == pytest.approx(-0.543, abs=1e-9)


def test_remus100_cruise_speed_at_1500_rpm():
    """Prestero's cruise: about 1.5 m/s at 1500 rpm.  The trim of the full 6-DOF plant at a held
    1500 rpm (Newton on its own equations: level, straight, trimmed by the stern planes and the
    rudders) flies at 1.502 m/s: within 1 % of 1.5 m/s (Prestero's hull drag X_u|u| u^2 = 3.65 N at
    1.5 m/s is a little below his 3.86 N of thrust)."""
    from fmu_6dof.trim import trim
    t = trim(REMUS, u=1.5, n=25.0)
    assert t["residual"] < 1e-10
    assert t["u"] == pytest.approx(1.5, rel=0.01)


@pytest.fixture(scope="module")
def remus_trim():
    from fmu_6dof.trim import trim
    return trim(REMUS, u=1.5)


def test_remus100_trim_by_newton_against_the_small_angle_trim(remus_trim):
    """Trim at 1.5 m/s (Hall and Anstee 2011's method): Newton on the plant's own equations gives
    theta = -1.30 deg (nose down), delta_s = -4.53 deg, 1498 rpm for the 3.34 N positively buoyant
    vehicle with z_G = 1.96 cm.  The small-angle trim, the heave force and pitch moment balance with
    Prestero's lumped linear coefficients (w = u theta):

        Z_uw u w + Z_uuds u^2 delta_s + (W - B) = 0,   M_uw u w + M_uuds u^2 delta_s - W z_G theta = 0,

    gives -1.37 deg and -4.76 deg: within 6 % (what it leaves out: the cross-flow drag Z_w|w| w|w|,
    0.17 N against the 3.34 N of buoyancy, the fins' atan, the heel).  The rate agrees with the
    surge balance X_u|u| u^2 + X_prop(n) = 0 within 0.5 %."""
    from auvcore import propulsion as pr
    t = remus_trim
    assert t["residual"] < 1e-10
    md = resolve(REMUS)
    u = 1.5
    K = md.rho * md.C_L_alpha * md.S_fin                       # = -Z_uuds = 9.64
    Zuds, Muds = -K, K * md.x_fin                              # Prestero's -9.64, -6.15
    A = np.array([[coefficient(REMUS, "Z_uw") * u * u, Zuds * u * u],
                  [coefficient(REMUS, "M_uw") * u * u - md.W * md.z_G, Muds * u * u]])
    theta, ds = np.linalg.solve(A, [md.B - md.W, 0.0])
    assert t["theta"] == pytest.approx(theta, rel=0.06)
    assert t["delta_s"] == pytest.approx(ds, rel=0.06)
    assert math.degrees(t["theta"]) == pytest.approx(-1.30, abs=0.01)
    assert math.degrees(t["delta_s"]) == pytest.approx(-4.53, abs=0.01)
    T = -md.X_uu * u * u / (1.0 - md.t_ded)
    n = pr.propeller_rate(T, (1.0 - md.wake) * u, md.rho, md.prop_D, md.K_T0, md.K_T1)
    assert t["n"] == pytest.approx(n, rel=0.005)
    assert 60.0 * t["n"] == pytest.approx(1500.0, rel=0.01)


def test_remus100_heel_of_the_propeller_torque(remus_trim):
    """TRUTH-MODEL's roll check: the propeller's torque heels the trimmed vehicle by about
    K_prop / (W z_G): -5.28 deg against asin(K_prop / (W z_G)) = -5.27 deg (K_prop = -0.54 N.m,
    W z_G = 5.86 N.m/rad), within 1 %; BG > 0 keeps it upright."""
    t = remus_trim
    md = resolve(REMUS)
    _, K = d6.propeller_forces(t["n"], t["u"], md)
    assert t["phi"] == pytest.approx(math.asin(K / (md.W * md.z_G)), rel=0.01)
    assert -0.1 < t["phi"] < -0.09


def test_3dof_plant_restoring_terms_hand_values():
    """The 3-DOF plant's z_G and B_minus_W through the shared restoring function (EQUATIONS 17.8):
    at theta = 0.1 rad nose-down, W = 160 * 9.81 = 1569.6 N, z_G = 0.0341 m, B - W = 10 N:
    surge -10 sin(0.1) = -0.998334 N, heave -10 cos(0.1) = -9.950042 N, pitch -W z_G sin(0.1) =
    -5.343420 N.m (nose-up restoring); with both 0 the derivative is the paper's, bit for bit."""
    p = dataclasses.replace(PlantParams(), z_G=0.0341, B_minus_W=10.0)
    fx, fz, m = d3.restoring_terms(0.1, p)
    assert (fx, fz, m) == pytest.approx((-0.998334166, -9.950041653, -5.343419899), abs=1e-8)
    s = (0.0, 40.0, 0.1, 1.0, 0.05, 0.02)
    base = d3.derivatives(s, 5.0, 1.0, PlantParams())
    with_terms = d3.derivatives(s, 5.0, 1.0, p)
    P0 = PlantParams()
    assert with_terms[3] == pytest.approx(base[3] + fx / P0.m_u, abs=1e-15)
    assert with_terms[4] == pytest.approx(base[4] + fz / P0.m_w, abs=1e-15)
    assert with_terms[5] == pytest.approx(base[5] + m / P0.m_q, abs=1e-15)
    assert 160.0 * GRAVITY * 0.0341 == pytest.approx(53.5, abs=0.05)        # TRUTH-MODEL's W z_G at 160 kg


def test_remus100_started_in_its_trim_stays_there(remus_trim):
    """The trim is an equilibrium of the plant as the FMU steps it (Vehicle: servos, propeller lag,
    RK4 at 20 Hz): started there with the trim's commands held, after 5 s the speed, heave, attitude,
    rates and depth are within 1e-12 of it (measured 2e-16; 2e-10 after 20 s), though the hull is
    open-loop unstable (poles +1.0 and 0.40 +- 0.29i 1/s, EQUATIONS 17.9), so the trim residual
    (1e-10 and below) is what the instability grows from."""
    from fmu_6dof.ports import OUTPUTS
    from fmu_6dof.vehicle import Vehicle
    t = remus_trim
    p = SixDofParams(vehicle="remus100", u0=1.5, w0=t["w"], v0=t["v"], theta0=-t["theta"], phi0=t["phi"],
                     n0=t["n"], delta_s0=t["delta_s"], delta_r0=t["delta_r"], bottom="")
    v = Vehicle(p)
    for _ in range(100):
        v.step((0.0, 0.0, 0.0, 0.0, t["delta_s"], t["n"], t["delta_r"]), 0.05)
    o = dict(zip(OUTPUTS, v.outputs))
    expected = dict(u=1.5, w=t["w"], v=t["v"], theta=-t["theta"], phi=t["phi"], psi=0.0, q=0.0, p=0.0, r=0.0)
    assert {k: o[k] for k in expected} == pytest.approx(expected, abs=1e-12)
    assert o["z"] == pytest.approx(40.0, abs=1e-12)                # level flight


@pytest.mark.parametrize("vehicle", ["auv160", "remus100"])
def test_coriolis_does_no_work_at_random_states(vehicle):
    """The identity behind the energy test, without integration: with damping, lift, restoring and
    input zero, dT/dt = nu^T M nu_dot = -nu^T C(nu) nu = 0 at 200 random states (relative to
    |nu| |M nu| |omega|, 1e-13)."""
    rng = np.random.default_rng(19)
    md = resolve(SixDofParams(vehicle=vehicle)).replace(**ZERO_DAMPING)
    M = np.array(md.M).reshape(6, 6)
    for _ in range(200):
        nu = rng.normal(size=6)
        s = _state(*rng.uniform(-3.0, 3.0, size=3), nu=tuple(nu))
        nu_dot = np.array(d6.derivatives(s, md, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)[7:])
        scale = np.linalg.norm(nu) * np.linalg.norm(M @ nu) * np.linalg.norm(nu[3:])
        assert abs(nu @ M @ nu_dot) < 1e-13 * scale


def test_auv160_vertical_plane_is_the_3dof_plant():
    """auv160 is Prestero's table scaled as the 3-DOF plant is (EQUATIONS 3, 17.3): its surge, heave
    and pitch masses and lumped coefficients are the 3-DOF plant's defaults (NED signs, section 1),
    to the 4 decimals the 3-DOF plant rounds to, and W z_G is TRUTH-MODEL's 53.5 N.m/rad."""
    p, pp = SixDofParams(), PlantParams()
    c = lambda name: coefficient(p, name)          # noqa: E731
    m = c("m")
    assert m - c("X_udot") == pytest.approx(pp.m_u, abs=1e-9)
    assert m - c("Z_wdot") == pytest.approx(pp.m_w, abs=1e-9)
    assert c("I_y") - c("M_qdot") == pytest.approx(pp.m_q, abs=2e-4)
    assert m + c("Z_uq") == pytest.approx(pp.m_uq, abs=1e-9)
    assert m - c("Z_wdot") == pytest.approx(pp.m_wq, abs=1e-9)            # X_wq = Z_wdot: m_wq = m_w
    for six, three, sign in (("X_uu", "X_uu", 1), ("Z_uw", "Z_uw", 1), ("Z_ww", "Z_wabsw", 1),
                             ("M_qq", "M_qabsq", 1), ("M_uq", "M_uq", 1), ("M_uw", "M_uw", -1),
                             ("M_ww", "M_wabsw", -1), ("Z_qdot", "X_qq", 1)):
        assert c(six) == pytest.approx(sign * getattr(pp, three), abs=1e-9), six
    assert resolve(p).W * resolve(p).z_G == pytest.approx(53.47, abs=0.01)
    assert c("B_minus_W") == 0.0 and PRESETS["remus100"]["B_minus_W"] == pytest.approx(3.336, abs=1e-3)


def test_parameters_refused_by_name():
    from auvcore.spec import ParameterError, check
    with pytest.raises(ParameterError, match="vehicle"):
        check(SixDofParams(vehicle="remus600"))
    with pytest.raises(ParameterError, match="actuators"):
        check(SixDofParams(actuators="sails"))
    with pytest.raises(ParameterError, match="m_scale"):
        check(SixDofParams(m_scale=0.0))
    with pytest.raises(ParameterError, match="M_uw_scale"):
        check(SixDofParams(M_uw_scale=-1.0))
    p = check(SixDofParams(vehicle="remus100", M_uw_scale=1.3, B_minus_W_offset=2.0))
    assert coefficient(p, "M_uw") == pytest.approx(1.3 * 24.0)
    assert coefficient(p, "B_minus_W") == pytest.approx(0.75 * 4.44822162 + 2.0)
    assert p.active_actuators() == "fins" and SixDofParams().active_actuators() == "thrusters"


def test_sensor_rays_are_cast_in_3d(tmp_path):
    """The bottom is a profile z_b(x) of the north coordinate; the rays are cast along the body axes in
    3-D (EQUATIONS 17.6).  Over z_b = 60 - 0.25 x (rising northward) from (0, 0, 40), level:
    the forward sounder (down-look a = 30 deg) heading north meets it at r = 20 / (sin a + 0.25 cos a),
    heading east at r = 20 / sin a (its ray has no north component); rolled by phi = 0.3 rad
    (starboard down) the body-axis altimeter reads 20 / cos(phi) heading north (its ray tilts east,
    across the slope) but 20 / (cos(phi) + 0.25 sin(phi)) heading east (its ray tilts north, up the
    slope); the vertical altimeter reads 20 in every case."""
    from fmu_6dof.ports import OUTPUTS
    from fmu_6dof.vehicle import Vehicle
    f = tmp_path / "ramp.csv"
    f.write_text("x,depth\n" + "".join(f"{x},{60.0 - 0.25 * x}\n" for x in range(-100, 201, 10)))
    a = 0.5236
    common = dict(bottom=str(f), sounder_rate=0.0, u0=0.0, actuators="force")
    cases = [(0.0, 0.0, "vertical", 20.0 / (math.sin(a) + 0.25 * math.cos(a)), 20.0),
             (math.pi / 2, 0.0, "vertical", 20.0 / math.sin(a), 20.0),
             (0.0, 0.3, "body", None, 20.0 / math.cos(0.3)),
             (math.pi / 2, 0.3, "body", None, 20.0 / (math.cos(0.3) + 0.25 * math.sin(0.3))),
             (math.pi / 2, 0.3, "vertical", None, 20.0)]
    for psi, phi, axis, rng, alt in cases:
        o = dict(zip(OUTPUTS, Vehicle(SixDofParams(psi0=psi, phi0=phi, altimeter_axis=axis, **common)).outputs))
        assert o["altitude"] == pytest.approx(alt, abs=1e-5), (psi, phi, axis)
        assert o["altitude_true"] == pytest.approx(20.0, abs=1e-9)
        if rng is not None:
            assert o["range_forward"] == pytest.approx(rng, abs=1e-5), (psi, phi)


def test_the_sparse_products_are_the_full_sums_bit_for_bit():
    """Model.momentum and Model.accel (fmu_6dof.model.sparse_product: Msym nu and Minv f without the zero entries'
    terms) give the derivative of the full sums bit for bit, signed zeros and infinities included; a NaN is a NaN
    (its sign and payload are not the equations': CPython's own float paths, specialised or not, may add two NaNs
    in either order, and a step with a non-finite state is refused)."""
    import random
    import struct

    from fmu_6dof import dynamics
    from fmu_6dof.vehicle import Vehicle
    from harness.scenario import load_scenario
    md = Vehicle(load_scenario("slope-6dof").plant).md
    assert md.momentum is not None and md.accel is not None
    full = md.replace()
    full.momentum = full.accel = None
    rng = random.Random(3)
    special = [0.0, -0.0, 1.0, -1.0, 1e-300, 1e300, math.inf, -math.inf, math.nan]

    def bits(model, s, args):
        try:
            return [b"nan" if x != x else struct.pack("<d", x) for x in dynamics.derivatives(s, model, *args)]
        except (ArithmeticError, ValueError) as exc:          # e.g. the fin model's remainder(inf)
            return repr(exc)

    for _ in range(20000):
        s = tuple(rng.choice(special) if rng.random() < 0.4 else rng.uniform(-3.0, 3.0) for _ in range(13))
        args = [rng.choice(special) if rng.random() < 0.3 else rng.uniform(-50.0, 50.0) for _ in range(5)]
        args += [rng.uniform(-0.3, 0.3) for _ in range(3)]
        assert bits(md, s, args) == bits(full, s, args)
