"""The remus100 preset's manoeuvres: turning circles, the 10/10 zig-zag, top speed (docs/EQUATIONS.md 17.12).

fmu_6dof.manoeuvres on the plant's own equations (Vehicle at 20 Hz, depth held by a stern-plane PD,
started in its Newton trim at 1500 rpm); docs/manoeuvres.py writes the same figures beside the sources
(docs/manoeuvres.md).  Published figures: the rated top speed 2.5 m/s (about 5 kt) and Prestero's cruise
point (1500 rpm, about 1.5 m/s); no measured REMUS 100 turning circle or zig-zag was found in the sources
searched (EQUATIONS 17.12), so those are pinned to this plant's measured values with the tolerance given
and checked for what any steerable torpedo hull shows: less rudder, a wider circle; a zig-zag overshoot
below its check angle; no departure into a spin.
"""
import pytest

from fmu_6dof import manoeuvres as m


@pytest.fixture(scope="module")
def circles():
    return {d: m.turning_circle(d) for d in (15.0, -15.0, 5.0)}


def test_turning_circle_at_15_deg_and_5_deg(circles):
    c15, c15s, c5 = circles[15.0], circles[-15.0], circles[5.0]
    # measured 11.59 m (port, 15 deg), 11.67 m (starboard), 16.34 m (5 deg): tolerance 5 %
    assert c15["diameter_m"] == pytest.approx(11.59, rel=0.05)
    assert c15s["diameter_m"] == pytest.approx(11.67, rel=0.05)
    assert c5["diameter_m"] == pytest.approx(16.34, rel=0.05)
    assert c5["diameter_m"] > 1.3 * c15["diameter_m"]               # less rudder, wider
    assert c15["direction"] == "port" and c15s["direction"] == "starboard"   # Prestero's rudder sign
    # the steady-turn figure 2 U / r equals the track's own extent over the last turn within 2 %
    for c in (c15, c15s, c5):
        assert c["track_diameter_m"] == pytest.approx(c["diameter_m"], rel=0.02)
        assert not c["spin"] and abs(c["drift_deg"]) < 5.0 and c["u"] > 1.45 and c["z_range_m"] < 0.2


def test_the_vertical_planes_drag_reused_laterally_spins_whatever_the_rudder():
    """With Y_vv, N_rr at the vertical plane's -131, -9.40 (the preset before issue 25) the hull spins on
    about 1.7 m at 15 deg and 5 deg alike: the reason for Prestero's lateral values (EQUATIONS 17.11)."""
    old = dict(Y_vv_scale=0.1, N_rr_scale=0.1)
    a, b = m.turning_circle(15.0, t_end=80.0, **old), m.turning_circle(5.0, t_end=80.0, **old)
    assert a["spin"] and b["spin"]
    assert a["diameter_m"] < 2.0 and b["diameter_m"] < 2.0


def test_zigzag_10_10_overshoots():
    z = m.zigzag(10.0, 10.0, t_end=45.0)
    ov = z["overshoots_deg"]
    assert len(ov) >= 8
    # measured 7.1-8.2 deg, the first 7.30 and the second 7.47 deg; the half period 3.9 s
    assert ov[0] == pytest.approx(7.30, abs=0.5) and ov[1] == pytest.approx(7.47, abs=0.5)
    assert all(6.5 < o < 9.0 for o in ov)                 # below the check angle: the rudder stops the turn
    revs = z["reversals_s"]
    assert (revs[-1] - revs[0]) / (len(revs) - 1) == pytest.approx(3.9, abs=0.3)


def test_top_speed_and_cruise_point():
    top = m.top_speed(t_end=60.0)
    assert top["rpm"] == pytest.approx(2500.0)
    assert top["u"] == pytest.approx(2.5, rel=0.01)       # rated 2.5 m/s (about 5 kt)
    cruise = m.top_speed(n=25.0, t_end=60.0)
    assert cruise["u"] == pytest.approx(1.5, rel=0.01)    # Prestero: 1500 rpm at about 1.5 m/s
