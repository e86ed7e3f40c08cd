"""The 6-DOF plant as a sampled system: the exact computation of the ``AUV6DOF`` FMU's step.

docs/EQUATIONS.md section 17.  One communication step advances the state and the actuators
(:func:`fmu_6dof.dynamics.step`), then the drifting current, and forms the outputs in the order of
:data:`fmu_6dof.ports.OUTPUTS`: the 3-DOF plant's (nose-down pitch, the bottom sensors on a
profile bottom z_b(x) of the north coordinate, rays cast along the body axes in 3-D) and the other
degrees of freedom.  :meth:`Vehicle.save` / :meth:`Vehicle.restore` carry everything the step
depends on (getFMUstate).
"""
import math

from auvcore.sensors import Bottom, SampledSensor
from auvcore.stochastic import GaussMarkov, Noise

from . import dynamics
from .model import resolve

__all__ = ["Vehicle"]


class Vehicle:
    """State of the 6-DOF plant and its step."""

    def __init__(self, p):
        self.pp = p
        self.md = resolve(p)
        self.mode = p.active_actuators()
        # parameters named as the 3-DOF plant's keep its nose-down theta0, q0 (EQUATIONS 17.1)
        self.state = ((p.x0, p.y0, p.z0) + dynamics.quaternion(p.phi0, -p.theta0, p.psi0)
                      + (p.u0, p.v0, p.w0, p.p0, -p.q0, p.r0))
        fins = self.mode == "fins"
        self.act = (0.0, 0.0, p.n0 if fins else 0.0, p.delta_s0 if fins else 0.0, p.delta_r0)   # T1, T2, n, ds, dr
        self.applied = (0.0, 0.0, 0.0, 0.0, 0.0)          # X, M (NED), delta_s, delta_r, n: last substep means
        self.current = GaussMarkov((p.V_c * math.cos(p.theta_c), p.V_c_east, p.V_c * math.sin(p.theta_c)),
                                   p.current_sigma, p.current_tau, int(p.current_seed))
        self.seabed = Bottom(p.bottom, p.bottom_columns, p.bottom_positive, p.bottom_offset)
        self.seabed.check_start(p.x0, p.y0, p.z0, type(p).__name__)     # not at or under the seabed (15.1)
        self.altimeter = SampledSensor(p.altimeter_rate, p.sigma_altitude, int(p.noise_seed) + 101,
                                       p.altimeter_blanking)
        self.sounder = SampledSensor(p.sounder_rate, p.sigma_sounder, int(p.noise_seed) + 202)
        # measurement noise on the six outputs the 3-DOF plant has it on (its stream, EQUATIONS 13.3)
        self.noise = Noise((p.sigma_x, p.sigma_z, p.sigma_theta, p.sigma_u, p.sigma_w, p.sigma_q), int(p.noise_seed))
        self.t = 0.0
        self.outputs = None
        self.measure()

    def propose(self, inputs, h):
        """``(state, act, applied)`` after one step of h with the inputs held (nothing changed yet).

        ``inputs`` in port order: X, M, T1, T2, delta_s, n_prop, delta_r.
        """
        return dynamics.step(self.state, self.act, inputs, self.md, self.pp, self.mode, h, tuple(self.current.c))

    def commit(self, proposal, h):
        """Accept a proposal: move the state, drift the current; return the outputs."""
        self.state, self.act, self.applied = proposal
        self.current.advance(h)
        self.t += h
        return self.measure()

    def step(self, inputs, h):
        """Advance over one communication step with the inputs held; return the outputs."""
        return self.commit(self.propose(inputs, h), h)

    def _applied_force_moment(self):
        """X_applied (N) and M_applied (N.m, nose-down) of the actuators (EQUATIONS 17.5)."""
        if self.mode != "fins":
            return self.applied[0], -self.applied[1]
        md = self.md
        _, _, z, e0, e1, e2, e3, u, v, w, _, q, r = self.state
        n, ds = self.act[2], self.act[3]
        X = dynamics.propeller_forces(n, u, md)[0] if n != 0.0 else 0.0
        d, r31 = z - md.z_surface, 2.0 * (e1 * e3 - e2 * e0)
        if md.surface and d < md.hull_half:          # out of the water nothing acts (17.13)
            if d - r31 * md.hull_half < 0.0:
                X = 0.0
            if d + r31 * md.x_fin < 0.0:
                return X, 0.0
        if not md.fins:
            return X, 0.0
        # the stern planes' moment from their deflection: the fin moment at delta_s less that at 0
        M = dynamics.fin_forces(u, v, w, q, r, ds, 0.0, md)[2] - dynamics.fin_forces(u, v, w, q, r, 0.0, 0.0, md)[2]
        return X, -M

    def measure(self):
        """The outputs in port order (fmu_6dof.ports.OUTPUTS)."""
        p = self.pp
        x, y, z, e0, e1, e2, e3, u, v, w, pr, q, r = self.state
        R = dynamics.rotation(e0, e1, e2, e3)
        phi, theta, psi = dynamics.euler_of(R)
        seabed = self.seabed
        alt_true = seabed.altitude(x, y, z)

        def altimeter():
            if seabed.path is None:
                return None
            if p.altimeter_axis == "vertical":
                return alt_true if alt_true <= p.altimeter_max_range else None
            return seabed.range(x, y, z, R[2], R[5], R[8], p.altimeter_max_range)   # body z axis: (R13, R23, R33)

        def sounder():
            ca, sa = math.cos(p.sounder_angle), math.sin(p.sounder_angle)   # body (cos a, 0, sin a) in {n}
            return seabed.range(x, y, z, R[0] * ca + R[2] * sa, R[3] * ca + R[5] * sa, R[6] * ca + R[8] * sa,
                                p.sounder_max_range)                  # EQUATIONS 21.6: east matters over a grid

        alt, alt_valid = self.altimeter.update(self.t, altimeter)
        rng, rng_valid = self.sounder.update(self.t, sounder)
        cn, _, cd = self.current.c
        Xa, Ma = self._applied_force_moment()
        T1, T2, n, ds, dr = self.act
        if self.mode != "thrusters":
            T1 = T2 = 0.0
        meas = (x, z, -theta, u, w, -q)
        if self.noise.on:
            meas = self.noise.apply(meas)
        md = self.md
        d = z - md.z_surface
        out = dynamics.emergence(d, R[6], md.hull_half)[0] if md.surface and d < md.hull_half else 0.0
        self.outputs = meas + (Xa, Ma, alt, x, z, math.hypot(cn, cd), math.atan2(cd, cn),
                               T1, T2, alt_valid, rng, rng_valid, alt_true,
                               y, psi, phi, v, pr, r, ds, dr, n,
                               float(self.altimeter.count), float(self.sounder.count),   # sample counters (16.8)
                               seabed.off_grid(x, y), out)    # issue 25: off_grid, out_of_water (15.1, 17.13)
        return self.outputs

    def save(self):
        return {"state": list(self.state), "act": list(self.act), "applied": list(self.applied), "t": self.t,
                "altimeter": self.altimeter.state(), "sounder": self.sounder.state(),
                "current": self.current.state(), "noise": self.noise.state(), "outputs": list(self.outputs)}

    def restore(self, d):
        self.state = tuple(d["state"])
        self.act = tuple(d["act"])
        self.applied = tuple(d["applied"])
        self.t = float(d["t"])
        self.altimeter.restore(d["altimeter"])
        self.sounder.restore(d["sounder"])
        self.current.restore(d["current"])
        self.noise.restore(d["noise"])
        self.outputs = tuple(d["outputs"])
