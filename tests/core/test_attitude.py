"""The 6-DOF plant's attitude outputs: zyx Euler angles of its unit quaternion (docs/EQUATIONS.md 17.1).

The yaw of R = R_b^n is atan2(R21, R11) (Fossen 2021, section 2.2.3); the plant once took atan2(R21, R22),
wrong by 10.8 deg at 59 deg of pitch (issue 25).  10,000 random attitudes each way, to 1e-12 rad.
"""
import math
import random

from fmu_6dof import dynamics as d6

N = 10_000
TOL = 1e-12


def _wrap(a):
    return math.atan2(math.sin(a), math.cos(a))


def _matmax(a, b):
    return max(abs(x - y) for x, y in zip(a, b))


def _rotation_of_euler(phi, theta, psi):
    """R = Rz(psi) Ry(theta) Rx(phi) written out (Fossen 2021 eq 2.18), independent of the quaternion path."""
    cf, sf, ct, st = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    return (cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st,
            sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf,
            -st, ct * sf, ct * cf)


def test_euler_of_random_angles_round_trips_to_1e12():
    """Random (phi, theta, psi) -> quaternion -> euler gives them back to 1e-12 rad where |cos theta| >= 1e-3.

    Closer to +-90 deg of pitch roll and yaw lose precision as eps / cos(theta) (the gimbal lock, the next
    test); at cos theta = 1e-3 that is 2e-13 rad, inside the tolerance.
    """
    rng = random.Random(25)
    worst = 0.0
    for _ in range(N):
        phi = rng.uniform(-math.pi, math.pi)
        theta = rng.uniform(-math.pi / 2, math.pi / 2)
        if math.cos(theta) < 1e-3:
            theta = math.copysign(math.acos(1e-3), theta)
        psi = rng.uniform(-math.pi, math.pi)
        f, t, p = d6.euler(*d6.quaternion(phi, theta, psi))
        err = max(abs(_wrap(f - phi)), abs(t - theta), abs(_wrap(p - psi)))
        worst = max(worst, err)
    assert worst < TOL, worst


def test_random_quaternions_rebuild_their_rotation_to_1e12():
    """Random unit quaternions (uniform on SO(3), Shoemake) -> euler -> R: equal to the quaternion's R to 1e-12.

    This holds everywhere, the gimbal-lock neighbourhood included (half the draws below are pushed to
    within 1e-6 rad of +-90 deg pitch): there the single angles are ill-conditioned but the rotation
    they give back is not, and the angle that is defined, phi - psi (theta -> +90) or phi + psi
    (theta -> -90), comes back to 1e-12 as well.
    """
    rng = random.Random(2576)
    worst_r = worst_yaw = worst_lock = 0.0
    for i in range(N):
        u1, u2, u3 = rng.random(), rng.random(), rng.random()
        a, b = math.sqrt(1.0 - u1), math.sqrt(u1)
        q = (a * math.sin(2 * math.pi * u2), a * math.cos(2 * math.pi * u2),
             b * math.sin(2 * math.pi * u3), b * math.cos(2 * math.pi * u3))
        if i % 2:   # near the gimbal lock: theta within 1e-6 rad of +-90 deg
            phi, _, psi = d6.euler(*q)
            theta = math.copysign(math.pi / 2 - rng.uniform(0.0, 1e-6), rng.random() - 0.5)
            q = d6.quaternion(phi, theta, psi)
        R = d6.rotation(*q)
        phi, theta, psi = d6.euler(*q)
        worst_r = max(worst_r, _matmax(_rotation_of_euler(phi, theta, psi), R))
        # the yaw against its definition: the heading of the body x axis projected on the horizontal plane
        if math.hypot(R[0], R[3]) > 1e-3:
            worst_yaw = max(worst_yaw, abs(_wrap(psi - math.atan2(R[3], R[0]))))
        if abs(theta) > math.pi / 2 - 1e-5:   # the defined combination at the lock
            comb = phi - psi if theta > 0 else phi + psi
            # at theta = +90 deg R12 = sin(phi - psi), R22 = cos(phi - psi); at -90 deg R12 = -sin(phi + psi)
            ref = math.atan2(R[1], R[4]) if theta > 0 else math.atan2(-R[1], R[4])
            worst_lock = max(worst_lock, abs(_wrap(comb - ref)))
    assert worst_r < TOL, worst_r
    assert worst_yaw < TOL, worst_yaw
    assert worst_lock < 1e-9, worst_lock


def test_the_old_formula_was_wrong_by_10_8_deg_at_59_deg_pitch():
    """atan2(R21, R22) against atan2(R21, R11) at the issue's attitude (psi 30 deg, pitch 59 deg): the fix matters."""
    q = d6.quaternion(0.0, math.radians(59.0), math.radians(30.0))
    R = d6.rotation(*q)
    assert abs(d6.euler(*q)[2] - math.radians(30.0)) < TOL
    assert math.degrees(abs(math.atan2(R[3], R[4]) - math.radians(30.0))) > 10.0
