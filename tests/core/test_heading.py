"""The heading autopilot's law (fmu_heading; docs/EQUATIONS.md section 18).

* the guidance geometry by hand: track errors on north-, east- and oblique tracks, the LOS
  heading, a polyline's segments and its switching;
* wrapping across +-pi (the heading error, the desired heading, an unwrapped input heading);
* the integral: Borhaug's rate by hand, the clamps, conditional integration (anti-windup) on
  the rudder limit and on the yaw-rate limit;
* the rudder through the shared u^2 authority (Prestero's sign, the limit, the speed floor);
* the defaults' sizing (section 18.6) and a bad parameter refused naming it;
* the closed loop on a sway-yaw model of the 160 kg vehicle (Prestero's coefficients scaled as
  the auv160 preset, with the 3-DOF plant's cross-flow drag) in a 0.2 m/s cross current at
  20 Hz: the linear model's open-loop pole and the closed-loop poles; the cross-track error to 0
  with the integral and to Delta tan(asin(V_c/u)) without it; the rudder limit held; recovery
  from a 60 m offset, shorter with anti-windup.
"""
import dataclasses
import math

import numpy as np
import pytest

from auvcore.model import LAMBDA
from auvcore.propulsion import (REMUS100_ALPHA_STALL, REMUS100_CL_ALPHA, REMUS100_DELTA_MAX, REMUS100_N_UUDR,
                                REMUS100_RHO, REMUS100_X_FIN, fin_effective_angle, fin_lift)
from auvcore.spec import ParameterError, check
from fmu_heading import law
from fmu_heading.discrete import DiscreteHeading, track_segments
from fmu_heading.params import YAW_INERTIA, HeadingParams, waypoint_list

HP = HeadingParams()
H = 0.05                      # the 20 Hz autopilot
U = 1.0
V_C = 0.2                     # cross current, towards east (m/s)

# ----------------------------------------------------------------------------- a sway-yaw model of the vehicle
# Prestero 2001 (REMUS 100, NED) scaled to 160 kg as the 6-DOF plant's auv160 preset: a coefficient in
# kg.m^k by LAMBDA^(3+k).  The sway-yaw values are the vertical-plane ones of the 3-DOF plant through the
# body's symmetry (Y_uv = Z_uw, Y_ur = -Z_uq, N_uv = -M_uw, N_ur = M_uq, Y_vv = Z_ww, N_rr = M_qq,
# N_vv = -M_ww, Y_rr = -Z_qq), except the lateral cross-flow drag, Prestero's own lateral values as the plant has
# them since issue 25 (Y_vv = -1310 kg/m, N_rr = -94 kg.m^2, EQUATIONS 17.11), and
# the auv160 preset's sway added mass Y_vdot = Z_wdot = -(411.6 - 160) kg (the paper's Table 1 m_w, by symmetry).
M_RB = 160.0
Y_VDOT, Y_RDOT = -(411.6 - M_RB), 1.93 * LAMBDA ** 4
N_VDOT, N_RDOT, I_Z = 1.93 * LAMBDA ** 4, -4.88 * LAMBDA ** 5, 3.45 * LAMBDA ** 5
Y_UV, Y_UR, N_UV, N_UR = -28.6 * LAMBDA ** 2, 5.22 * LAMBDA ** 3, -24.0 * LAMBDA ** 3, -2.0 * LAMBDA ** 4
Y_VV, Y_RR, N_VV, N_RR = -1310.0 * LAMBDA ** 2, 0.632 * LAMBDA ** 4, -3.18 * LAMBDA ** 3, -94.0 * LAMBDA ** 5
Y_UUDR, N_UUDR = 9.64 * LAMBDA ** 2, REMUS100_N_UUDR * LAMBDA ** 3
# The rudder pair as the 6-DOF plant has it (EQUATIONS 17.5, 19): the lift of the shared fin functions at the
# effective angle delta_r - atan2(v + x_fin r, u), with stall; its small-angle part, K = rho C_L_alpha S_fin
# = Y_uudr for the pair, is taken out of the lumped Y_uv, Y_ur, N_uv, N_ur (Prestero's include the fins).
X_FIN = REMUS100_X_FIN * LAMBDA
K_FIN = Y_UUDR
S_FIN = K_FIN / (REMUS100_RHO * REMUS100_CL_ALPHA)            # one fin: 2 x 1/2 rho C_L_alpha S_fin = K for the pair
Y_UV_B, Y_UR_B = Y_UV + K_FIN, Y_UR + K_FIN * X_FIN
N_UV_B, N_UR_B = N_UV + K_FIN * X_FIN, N_UR + K_FIN * X_FIN ** 2
_M = ((M_RB - Y_VDOT, -Y_RDOT), (-N_VDOT, I_Z - N_RDOT))
_DET = _M[0][0] * _M[1][1] - _M[0][1] * _M[1][0]


def rudder_force(delta_r, u, v, r):
    """Sway force of the rudder pair (N) at the local flow of the stern; its yaw moment is X_FIN times it."""
    return 2.0 * fin_lift(fin_effective_angle(delta_r, u, v + X_FIN * r), u, REMUS100_RHO, REMUS100_CL_ALPHA,
                          S_FIN, REMUS100_ALPHA_STALL)


def sway_yaw_rates(s, delta_r, u, v_c):
    """(x, y, psi, v, r) rates of the sway-yaw model at constant surge u (through the water), current v_c east."""
    x, y, psi, v, r = s
    Yf = rudder_force(delta_r, u, v, r)
    Y = Y_UV_B * u * v + (Y_UR_B - M_RB) * u * r + Yf + Y_VV * v * abs(v) + Y_RR * r * abs(r)
    N = N_UV_B * u * v + N_UR_B * u * r + X_FIN * Yf + N_VV * v * abs(v) + N_RR * r * abs(r)
    v_dot = (_M[1][1] * Y - _M[0][1] * N) / _DET
    r_dot = (-_M[1][0] * Y + _M[0][0] * N) / _DET
    return (u * math.cos(psi) - v * math.sin(psi), u * math.sin(psi) + v * math.cos(psi) + v_c, r, v_dot, r_dot)


def _rk4(s, d, u, v_c, h):
    k1 = sway_yaw_rates(s, d, u, v_c)
    k2 = sway_yaw_rates([a + 0.5 * h * b for a, b in zip(s, k1)], d, u, v_c)
    k3 = sway_yaw_rates([a + 0.5 * h * b for a, b in zip(s, k2)], d, u, v_c)
    k4 = sway_yaw_rates([a + h * b for a, b in zip(s, k3)], d, u, v_c)
    return [a + h / 6.0 * (b + 2.0 * c + 2.0 * e + f) for a, b, c, e, f in zip(s, k1, k2, k3, k4)]


def closed_loop(hp, t_end, y0=0.0, psi0=0.0, u=U, v_c=V_C, h=H):
    """The autopilot (DiscreteHeading) on the sway-yaw model, rudder held over each step (RK4 inside).

    Returns a dict of arrays: t, the inputs (x, y, psi, r, u) the autopilot read, its outputs, saturated,
    rate_limited, the sway v, and the integrators after each step.
    """
    c, s = DiscreteHeading(hp), [0.0, y0, psi0, 0.0, 0.0]
    rows = []
    for n in range(int(round(t_end / h))):
        meas = (s[0], s[1], s[2], s[4], u)
        o = c.evaluate(meas)
        rows.append((n * h, *meas, *c.outputs(), o.saturated, o.rate_limited, s[3]))
        s = _rk4(s, o.delta_r, u, v_c, h)
        c.advance(h)
        rows[-1] += tuple(c.integrals)
    a = np.array(rows)
    names = ("t", "x", "y", "psi", "r", "u", "delta_r", "N_d", "psi_d", "y_track", "x_track", "x_along", "saturated",
             "rate_limited", "v", "y_int", "psi_int")
    return {k: a[:, i] for i, k in enumerate(names)}


def _last_quarter(v):
    return v[3 * len(v) // 4:]


# ----------------------------------------------------------------------------- guidance geometry

@pytest.mark.parametrize("chi, point, expected", [
    (0.0, (10.0, 3.0), (10.0, 3.0)),                                   # north-going: y_e = east
    (0.5 * math.pi, (3.0, 10.0), (10.0, -3.0)),                        # east-going: right = south
    (math.pi, (-10.0, -3.0), (10.0, 3.0)),                             # south-going: right = west
    (0.25 * math.pi, (2.0, 0.0), (math.sqrt(2.0), -math.sqrt(2.0))),  # north-east: a point due north is left
])
def test_track_errors_by_hand(chi, point, expected):
    seg = law.Segment(0.0, 0.0, chi, math.inf, 0.0)
    assert law.track_errors(*point, seg) == pytest.approx(expected, abs=1e-12)
    off = law.Segment(5.0, -7.0, chi, math.inf, 0.0)                  # the start point is subtracted first
    assert law.track_errors(point[0] + 5.0, point[1] - 7.0, off) == pytest.approx(expected, abs=1e-12)


def test_los_heading_turns_towards_the_track_and_is_the_track_on_it():
    """psi_d = chi - atan((y_e + kappa y_int)/Delta): right of the track, steer left; far off, head across it."""
    chi, d = 0.3, 8.0
    assert law.ilos(0.0, 0.0, chi, d, 1.0) == (chi, 0.0)
    psi_r, _ = law.ilos(2.0, 0.0, chi, d, 1.0)
    assert psi_r == pytest.approx(chi - math.atan(0.25), abs=1e-15) and psi_r < chi
    assert law.ilos(-2.0, 0.0, chi, d, 1.0)[0] == pytest.approx(chi + math.atan(0.25), abs=1e-15)
    assert law.ilos(1e6, 0.0, chi, d, 1.0)[0] == pytest.approx(chi - 0.5 * math.pi, abs=1e-5)
    out = law.evaluate((10.0, 2.0, 0.0, 0.0, U), track_segments(HP)[0], (0.0, 0.0), HP)
    assert (out.x_track, out.y_track) == (10.0, 2.0)
    assert out.psi_d == pytest.approx(-math.atan(2.0 / HP.lookahead), abs=1e-15)


def test_polyline_segments_switching_and_cumulative_along_track_distance():
    hp = HeadingParams(waypoints="0, 0; 100, 0; 100, 50")
    segs = track_segments(hp)
    assert [(s.x0, s.y0) for s in segs] == [(0.0, 0.0), (100.0, 0.0)]
    assert segs[0].chi == 0.0 and segs[1].chi == pytest.approx(0.5 * math.pi, abs=1e-15)
    assert segs[0].length == 100.0 and segs[1].length == math.inf and segs[1].s0 == 100.0
    c = DiscreteHeading(hp)
    c.evaluate((99.0, 1.0, 0.0, 0.0, U))
    c.advance(H)
    assert c.segment == 0                                   # not yet past the corner
    c.evaluate((100.5, 0.1, 0.0, 0.0, U))
    ints = list(c.integrals)
    c.advance(H)
    assert c.segment == 1                                   # past the end: the next segment, integrals kept
    assert c.last.saturated == 0 and c.integrals == [a + H * b for a, b in zip(ints, c.last.int_dot)]
    o = c.evaluate((99.5, 1.0, 0.0, 0.0, U))                # on the east-going leg: 1 m along, 0.5 m right
    assert (o.x_track, o.y_track) == pytest.approx((101.0, 0.5), abs=1e-12)
    # the default straight track equals its one-segment polyline
    a = law.evaluate((3.0, 4.0, 0.1, 0.01, U), track_segments(HeadingParams(track_chi=0.5))[0], (0.2, 0.1), HP)
    b = law.evaluate((3.0, 4.0, 0.1, 0.01, U), track_segments(HeadingParams(waypoints="0, 0; 0.8775825618903728, "
                                                                             "0.479425538604203"))[0], (0.2, 0.1), HP)
    assert a[:7] == pytest.approx(b[:7], abs=1e-12)


@pytest.mark.parametrize("text", ["0, 0", "0, 0; 0, 0", "0 0; 1 1", "0, 0; a, 1", "0, 0; nan, 1", "0, 0;"])
def test_bad_waypoints_are_refused_naming_the_parameter(text):
    with pytest.raises(ParameterError) as e:
        check(HeadingParams(waypoints=text))
    assert e.value.name == "waypoints" and e.value.value == text.strip() and "HeadingParams.waypoints" in str(e.value)
    assert waypoint_list(" 1, 2 ; 3, 4 ") == ((1.0, 2.0), (3.0, 4.0))


def test_bad_parameters_are_refused_naming_them():
    for name, value, bound in (("lookahead", 0.0, "> 0.0"), ("Kd_psi", 0.0, "> 0.0"), ("N_uudr", 1.0, "< 0.0"),
                               ("delta_max", 2.0, "> 0.0 and <= 1.5707963267948966"), ("kappa", -1.0, ">= 0.0")):
        with pytest.raises(ParameterError, match=rf"HeadingParams\.{name} = {value!r} violates bound {bound}"):
            check(dataclasses.replace(HP, **{name: value}))


# ----------------------------------------------------------------------------- wrapping

def test_heading_error_wraps_across_pi():
    """South-going track: psi = 3.1 and psi_d = -3.1 are 0.083 rad apart (turn to starboard), not 6.2."""
    hp = HeadingParams(track_chi=math.pi)
    seg = track_segments(hp)[0]
    o = law.evaluate((0.0, 0.0, 3.1, 0.0, U), seg, (0.0, 0.0), hp)
    assert o.psi_d == pytest.approx(math.pi, abs=1e-15) and o.e_psi == pytest.approx(math.pi - 3.1, abs=1e-12)
    o2 = law.evaluate((0.0, 0.0, -3.1, 0.0, U), seg, (0.0, 0.0), hp)
    assert o2.e_psi == pytest.approx(3.1 - math.pi, abs=1e-12) and o2.N_d < 0.0 < o.N_d
    # psi_d across the cut: 0.5 m right of the south-going track, psi_d = pi - atan(0.5/8) -> wrapped near +pi
    o3 = law.evaluate((0.0, -0.5, math.pi, 0.0, U), seg, (0.0, 0.0), hp)
    assert o3.y_track == pytest.approx(0.5, abs=1e-12)
    assert o3.psi_d == pytest.approx(math.pi - math.atan(0.5 / 8.0), abs=1e-12)
    o4 = law.evaluate((0.0, 0.5, math.pi, 0.0, U), seg, (0.0, 0.0), hp)
    assert o4.psi_d == pytest.approx(-math.pi + math.atan(0.5 / 8.0), abs=1e-12)   # in (-pi, pi]
    assert o4.e_psi == pytest.approx(math.atan(0.5 / 8.0), abs=1e-12)
    # an unwrapped measured heading (two turns more) gives the same commands
    for k in (-2, 2):
        ok = law.evaluate((0.0, 0.5, math.pi + 2 * k * math.pi, 0.0, U), seg, (0.0, 0.0), hp)
        assert ok.e_psi == pytest.approx(o4.e_psi, abs=1e-12) and ok.delta_r == pytest.approx(o4.delta_r, abs=1e-12)


# ----------------------------------------------------------------------------- PID, rudder, integrals

def test_pid_rate_limit_and_rudder_by_hand():
    seg = track_segments(HP)[0]
    meas = (0.0, 0.2, -0.02, 0.003, U)
    o = law.evaluate(meas, seg, (0.4, 0.1), HP)
    psi_d = -math.atan((0.2 + HP.kappa * 0.4) / HP.lookahead)
    e = psi_d + 0.02
    N_d = HP.Kp_psi * e + HP.Ki_psi * 0.1 - HP.Kd_psi * 0.003          # the PID while |Kp e / Kd| <= r_max
    assert not o.rate_limited and o.saturated == 0
    assert o.N_d == pytest.approx(N_d, rel=1e-12)
    assert HP.N_uudr * U * U * o.delta_r == pytest.approx(o.N_d, rel=1e-12)     # the u^2 authority inverted
    assert o.N_d < 0.0 < o.delta_r                           # Prestero's sign: N_uudr < 0
    assert o.int_dot == pytest.approx((HP.lookahead * 0.2 / (HP.lookahead ** 2 + (0.2 + HP.kappa * 0.4) ** 2), e),
                                      rel=1e-12)
    # large error: the rate command is held at u / R_min and the rudder at its limit
    big = law.evaluate((0.0, 0.0, 1.0, 0.0, 0.8), seg, (0.0, 0.0), HP)
    assert big.rate_limited and big.r_d == pytest.approx(-0.8 / HP.turn_radius_min, rel=1e-15)
    assert big.N_d == pytest.approx(HP.Kd_psi * big.r_d, rel=1e-15)
    assert big.delta_r == HP.delta_max and big.saturated == -1
    # below the speed floor the authority is taken at u_min (and the rate limit too)
    slow = law.evaluate((0.0, 0.01, 0.0, 0.0, 0.1), seg, (0.0, 0.0), HP)
    assert HP.N_uudr * HP.u_min ** 2 * slow.delta_r == pytest.approx(slow.N_d, rel=1e-12)


def test_integrators_euler_clamps_and_conditional_integration():
    seg_hp = HeadingParams(y_int_max=0.3, psi_int_max=0.2)
    c = DiscreteHeading(seg_hp)
    o = c.evaluate((0.0, 0.2, -0.02, 0.0, U))                # inside every limit
    c.advance(H)
    assert c.integrals == [H * o.int_dot[0], H * o.int_dot[1]]
    c = DiscreteHeading(dataclasses.replace(seg_hp, anti_windup=False))
    for _ in range(400):                                     # clamped at the bounds
        c.evaluate((0.0, 3.0, -0.6, 0.0, U))
        c.advance(1.0)
    assert c.integrals == [0.3, 0.2]
    # rudder saturated (N_d < 0: sat = -1): psi_int held while e_psi < 0, y_int held while its rate > 0
    c = DiscreteHeading(HP)
    o = c.evaluate((0.0, 0.5, 0.0, 0.2, U))                  # turning right fast, right of the track
    assert o.saturated == -1 and not o.rate_limited and o.int_dot[0] > 0.0 and o.e_psi < 0.0
    c.advance(H)
    assert c.integrals == [0.0, 0.0]
    # the same without anti-windup integrates
    c = DiscreteHeading(dataclasses.replace(HP, anti_windup=False))
    c.evaluate((0.0, 0.5, 0.0, 0.2, U))
    c.advance(H)
    assert c.integrals == [H * o.int_dot[0], H * o.e_psi]
    # saturated the other way by the rate term (turning left fast): both integrate (they pull back)
    c = DiscreteHeading(HP)
    o = c.evaluate((0.0, 0.5, 0.0, -0.5, U))
    assert o.saturated == 1 and o.e_psi < 0.0
    c.advance(H)
    assert c.integrals == [H * o.int_dot[0], H * o.e_psi]
    # yaw-rate command at its limit: both held (the loop flies a turn), unless anti-windup is off
    c = DiscreteHeading(HP)
    o = c.evaluate((0.0, 7.0, 0.0, -0.03, U))
    assert o.rate_limited and o.saturated == 0
    c.advance(H)
    assert c.integrals == [0.0, 0.0]
    c = DiscreteHeading(dataclasses.replace(HP, anti_windup=False))
    c.evaluate((0.0, 7.0, 0.0, -0.03, U))
    c.advance(H)
    assert c.integrals == [H * o.int_dot[0], H * o.e_psi]
    # farther from the track than y_int_band: both held, whatever the rest
    c = DiscreteHeading(dataclasses.replace(HP, anti_windup=False))
    c.evaluate((0.0, HP.y_int_band + 0.01, 0.0, -0.03, U))
    c.advance(H)
    assert c.integrals == [0.0, 0.0]


def test_defaults_are_the_sized_ones():
    """EQUATIONS 18.6: J = (I_z - N_rdot) lambda^5, omega_n = 0.8 rad/s, zeta = 0.9; REMUS rudder scaled by lambda^3."""
    assert LAMBDA == pytest.approx(1.7379, abs=1e-4)
    assert YAW_INERTIA == pytest.approx(132.07, abs=0.01) == I_Z - N_RDOT
    assert HP.Kp_psi == pytest.approx(YAW_INERTIA * 0.64, abs=0.05)
    assert HP.Kd_psi == pytest.approx(2 * 0.9 * 0.8 * YAW_INERTIA, abs=0.05)
    assert HP.Ki_psi == pytest.approx(0.08 * HP.Kp_psi, abs=0.05)
    assert HP.N_uudr == pytest.approx(-6.15 * LAMBDA ** 3, abs=1e-4) == pytest.approx(-32.28, abs=0.01)
    assert HP.delta_max == REMUS100_DELTA_MAX == pytest.approx(math.radians(15.0), abs=1e-15)
    assert -HP.N_uudr * HP.delta_max == pytest.approx(8.45, abs=0.01)          # N.m at 1 m/s


# ----------------------------------------------------------------------------- the closed loop

def _linear_closed_loop(hp, u=U):
    """A of the linearised loop, states (v, r, psi, psi_int, y, y_int), at v = r = 0 on the track."""
    m = np.array(_M)
    a = np.zeros((6, 6))
    # N_d = Kp (psi_d - psi) + Ki psi_int - Kd r,  psi_d = -(y + kappa y_int) / Delta
    c = np.array([0.0, -hp.Kd_psi, -hp.Kp_psi, hp.Ki_psi, -hp.Kp_psi / hp.lookahead,
                  -hp.Kp_psi * hp.kappa / hp.lookahead])
    f = np.zeros((2, 6))
    f[0, :2], f[1, :2] = (Y_UV * u, (Y_UR - M_RB) * u), (N_UV * u, N_UR * u)
    f[0] += Y_UUDR / N_UUDR * c                    # delta_r = N_d / (N_uudr u^2): its sway force too
    f[1] += c
    a[:2] = np.linalg.solve(m, f)
    a[2, 1] = 1.0
    a[3] = (0.0, 0.0, -1.0, 0.0, -1.0 / hp.lookahead, -hp.kappa / hp.lookahead)
    a[4, 0], a[4, 2] = 1.0, u
    a[5, 4] = 1.0 / hp.lookahead                   # Borhaug's rate at the track
    return a


def test_open_loop_pole_and_closed_loop_poles_of_the_linear_model():
    """The sway-yaw model is unstable (the Munk moment); the sized loop has every pole left of -0.07 1/s."""
    m = np.array(_M)
    open_loop = np.linalg.eigvals(np.linalg.solve(m, [[Y_UV * U, (Y_UR - M_RB) * U], [N_UV * U, N_UR * U]]))
    assert max(open_loop.real) == pytest.approx(0.3548, abs=1e-3)
    poles = np.linalg.eigvals(_linear_closed_loop(HP))
    assert max(poles.real) == pytest.approx(-0.0762, abs=1e-3)      # the ILOS pair, -0.076 +- 0.056i
    assert sorted(poles.real)[0] == pytest.approx(-1.229, abs=1e-3)
    assert min(abs(poles)) > 0.09


def test_in_a_steady_turn_the_rudder_holds_it_far_from_stall():
    """The steady turn (EQUATIONS 18.6) with Prestero's lateral cross-flow drag (issue 25): at 0.04 rad/s (the default
    limit at 1 m/s) 0.43 deg of rudder hold it, 4.49 deg of effective angle; at 0.08 rad/s the drag alone more than
    holds it and the rudder pulls into the turn (-8.00 deg, effective -0.05 deg).  With the vertical plane's drag
    (before issue 25) the same turns needed a counter-rudder of 4.8 and 8.6 deg, 9.0 and 16.9 deg effective, and
    near 0.1 rad/s the stall: the rate limit R_min = 25 m is kept, now with a wide margin."""
    from scipy.optimize import fsolve

    def steady(r):
        (v, d), _, ier, _ = fsolve(lambda z: sway_yaw_rates((0.0, 0.0, 0.0, z[0], r), z[1], U, 0.0)[3:],
                                   (-0.7 * r, 0.5 * r), xtol=1e-13, full_output=True)
        assert ier == 1 and np.allclose(sway_yaw_rates((0.0, 0.0, 0.0, v, r), d, U, 0.0)[3:], 0.0, atol=1e-10)
        return math.degrees(d), math.degrees(fin_effective_angle(d, U, v + X_FIN * r))
    assert steady(0.04) == pytest.approx((0.43, 4.49), abs=0.01)
    assert steady(0.08) == pytest.approx((-8.00, -0.05), abs=0.01)
    assert U / HP.turn_radius_min == 0.04


def test_cross_current_integral_removes_the_offset_and_proportional_los_keeps_it():
    crab = math.asin(V_C / U)                                         # heading into the current, v_r -> 0
    ilos = closed_loop(HP, 300.0)
    assert np.max(np.abs(_last_quarter(ilos["y"]))) < 1e-6
    assert ilos["psi"][-1] == pytest.approx(-crab, abs=1e-6)
    assert HP.kappa * ilos["y_int"][-1] == pytest.approx(HP.lookahead * math.tan(crab), abs=1e-5)
    assert np.max(np.abs(ilos["delta_r"])) <= HP.delta_max
    los = closed_loop(dataclasses.replace(HP, kappa=0.0), 300.0)
    offset = HP.lookahead * math.tan(crab)                            # psi_d = -atan(y/Delta) = -crab
    assert offset == pytest.approx(1.633, abs=1e-3)
    assert np.max(np.abs(_last_quarter(los["y"]) - offset)) < 1e-6
    assert los["psi"][-1] == pytest.approx(-crab, abs=1e-6)


@pytest.mark.parametrize("y0, overshoot, settle", [(5.0, 0.382, 74.05), (20.0, 0.752, 102.45), (60.0, 0.752, 155.45),
                                                    (-60.0, 7.060, 156.5)])
def test_from_an_offset_the_turn_stays_short_of_stall_and_the_track_is_reached(y0, overshoot, settle):
    """Overshoot beyond the track and the time after which |y_e| stays within 0.1 m; the vehicle starts heading
    north, the current sets it east (towards the track from -60 m, where it must then turn 90 deg into it).
    The yaw rate stays within 0.07 rad/s and the rudder's effective angle within 18 deg (13.5 deg measured), short of
    its 20 deg stall.  Figures with Prestero's lateral cross-flow drag (issue 25; before: 0.42, 0.79, 0.79, 2.21 m
    and 71.8, 97.5, 149.9, 102.1 s): from 60 m left the vehicle, set onto the track by the current, turns 90 deg
    into it at the rate limit and overshoots 7.06 m."""
    run = closed_loop(HP, 300.0, y0=y0)
    assert run["rate_limited"].any() and np.max(np.abs(run["delta_r"])) <= HP.delta_max
    assert np.max(np.abs(run["r"])) < 0.07
    alpha = [fin_effective_angle(d, u, v + X_FIN * r) for d, u, v, r in zip(run["delta_r"], run["u"], run["v"],
                                                                               run["r"])]
    assert np.max(np.abs(alpha)) < math.radians(18.0) < REMUS100_ALPHA_STALL      # 17.7 deg at most, stopping a turn
    assert np.max(np.abs(_last_quarter(run["y"]))) < 1e-3
    assert -np.min(run["y"] * math.copysign(1.0, y0)) == pytest.approx(overshoot, abs=0.005)
    assert run["t"][np.nonzero(np.abs(run["y"]) > 0.1)[0][-1]] == pytest.approx(settle, abs=0.5)


def test_anti_windup_shortens_the_recovery_from_saturation():
    """At the speed floor, 0.5 m/s in the 0.2 m/s current, 5 m right of the track, the rudder saturates: with
    conditional integration it leaves its limit for good after 0.55 s and the track is held; without it the heading
    integral winds up to its bound while the rudder is hard over and the rudder leaves its limit only after 1.95 s.
    (With the vertical plane's cross-flow drag, before issue 25, the wound-up loop never recovered: a limit cycle.)"""
    # the bound of before issue 25 (7.5 s; the default now derives it from cross_current_max, EQUATIONS 18.8)
    runs = {aw: closed_loop(dataclasses.replace(HP, anti_windup=aw, y_int_max=7.5), 400.0, y0=5.0, u=0.5)
            for aw in (True, False)}
    last = {aw: r["t"][np.nonzero(r["saturated"])[0][-1]] for aw, r in runs.items()}
    assert last[True] == pytest.approx(0.55, abs=0.1)
    assert np.max(np.abs(_last_quarter(runs[True]["y"]))) < 3e-3
    assert last[False] == pytest.approx(1.95, abs=0.1) and last[False] > last[True]
    assert np.max(np.abs(runs[False]["psi_int"])) == HP.psi_int_max > np.max(np.abs(runs[True]["psi_int"]))


def test_on_the_6dof_truth_plant_it_reaches_the_track_as_on_the_sway_yaw_model():
    """The same autopilot on the 6-DOF plant's own equations (fmu_6dof.vehicle, auv160 with thrusters and rudders,
    servo lag and rate limit, roll and pitch free, depth held by the baseline controller on a straight level path),
    20 m right of the track in the 0.2 m/s cross current, 20 Hz, Gauss-Seidel order plant, heading, depth: it
    settles within 0.1 m when the sway-yaw model does, to 0.5 s, and holds the track."""
    from fmu_6dof.params import SixDofParams
    from fmu_6dof.ports import OUTPUTS
    from fmu_6dof.vehicle import Vehicle
    from fmu_baseline.discrete import DiscreteBaseline
    from fmu_baseline.params import BaselineParams
    at = [OUTPUTS.index(n) for n in ("x", "y", "psi", "r", "u")]
    # 10 m down (the depth loop holds the straight path at z = 0 of its shifted measurement): clear of the sea
    # surface, which the plant has since issue 25
    plant = Vehicle(SixDofParams(V_c_east=V_C, z0=10.0, y0=20.0, bottom="straight", bottom_offset=18.0))
    depth = DiscreteBaseline(BaselineParams(path="straight", actuators="thrusters"))
    hdg = DiscreteHeading(HP)
    y = plant.outputs
    hdg.evaluate(tuple(y[i] for i in at))

    def shifted(y):
        return (y[0], y[1] - 10.0) + tuple(y[2:6])

    o = depth.evaluate(shifted(y))
    rows = []
    for n in range(int(round(250.0 / H))):
        T1, T2 = depth.thrusts
        y = plant.step((o.X, o.M, T1, T2, 0.0, 0.0, hdg.last.delta_r), H)
        hdg.advance(H)
        depth.advance(H)
        hdg.evaluate(tuple(y[i] for i in at))
        o = depth.evaluate(shifted(y))
        rows.append(((n + 1) * H, y[at[1]], y[at[3]], y[OUTPUTS.index("z")] - 10.0))
    t, ye, r, z = np.array(rows).T
    model = closed_loop(HP, 250.0, y0=20.0)
    assert t[np.nonzero(np.abs(ye) > 0.1)[0][-1]] == pytest.approx(
        model["t"][np.nonzero(np.abs(model["y"]) > 0.1)[0][-1]], abs=0.5)
    assert np.max(np.abs(_last_quarter(ye))) < 1e-3 and np.max(np.abs(r)) < 0.07
    assert np.max(np.abs(z)) < 0.1                                  # the depth loop kept its level
