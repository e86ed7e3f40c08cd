"""The plant as a sampled system: the exact computation of the plant FMU.

Used by the plant slave and by the plain-Python twin of the co-simulation
(``harness/engines/sampled.py``), so the two agree bit for bit.  One communication
step advances the true state with RK4 substeps through the actuators
(saturation and rate limit, or the two stern thrusters), then the drifting current, and forms the outputs:
the measured state (true state plus seeded noise), the applied force and
torque, the altimeter reading and the true position (docs/EQUATIONS.md 13).
With the default parameters (no limits, no drift, no noise) it is exactly
:func:`fmu_plant.dynamics.integrate` with X, M held.
"""
import math

from auvcore.sensors import Bottom, SampledSensor

from . import dynamics
from .environment import GaussMarkovCurrent, Noise, integrate_actuated, integrate_thrusters

__all__ = ["Vehicle"]


class Vehicle:
    """State of the plant and its step."""

    def __init__(self, pp):
        self.pp = pp
        self.state = (pp.x0, pp.z0, pp.theta0, pp.u0, pp.w0, pp.q0)
        self.applied = (0.0, 0.0)
        self.thrust = (0.0, 0.0)
        self.thrusters = pp.actuators == "thrusters"
        self.current = GaussMarkovCurrent(pp.V_c, pp.theta_c, pp.current_sigma, pp.current_tau,
                                          int(pp.current_seed))
        # a sampled altimeter draws its noise per sample (its own stream); at every step it is the 7th output noise
        sampled_alt = pp.altimeter_rate > 0.0
        self.noise = Noise((pp.sigma_x, pp.sigma_z, pp.sigma_theta, pp.sigma_u, pp.sigma_w, pp.sigma_q,
                            0.0 if sampled_alt else pp.sigma_altitude), int(pp.noise_seed))
        # a profile file is the bottom itself; bottom_offset lowers a built-in path (EQUATIONS 15.1)
        self.seabed = Bottom(pp.bottom, pp.bottom_columns, pp.bottom_positive, pp.bottom_offset)
        self.seabed.check_start(pp.x0, 0.0, pp.z0, type(pp).__name__)   # not at or under the seabed (15.1)
        self.t = 0.0
        self.altimeter = SampledSensor(pp.altimeter_rate, pp.sigma_altitude if sampled_alt else 0.0,
                                       int(pp.noise_seed) + 101, pp.altimeter_blanking)
        self.sounder = SampledSensor(pp.sounder_rate, pp.sigma_sounder, int(pp.noise_seed) + 202)
        self.limited = not (pp.X_max >= 1.0e6 and pp.M_max >= 1.0e7 and pp.X_rate_max >= 1.0e12
                            and pp.M_rate_max >= 1.0e12)
        self.outputs = None
        self.measure()

    def altitude(self, x, z):
        """Vertical distance from the vehicle down to the bottom (m; over a grid the vertical plane is y = 0)."""
        return self.seabed.altitude(x, 0.0, z)

    def bottom_z(self, x):
        """Depth of the bottom at x (m, z down; over a grid at y = 0)."""
        return self.seabed.z(x, 0.0)

    def _altimeter_range(self, x, z, theta, alt):
        pp = self.pp
        if self.seabed.path is None:
            return None
        if pp.altimeter_axis == "vertical":
            return alt if alt <= pp.altimeter_max_range else None
        return self.seabed.range(x, 0.0, z, -math.sin(theta), 0.0, math.cos(theta), pp.altimeter_max_range)

    def _sounder_range(self, x, z, theta):
        a = theta + self.pp.sounder_angle
        return self.seabed.range(x, 0.0, z, math.cos(a), 0.0, math.sin(a), self.pp.sounder_max_range)

    def propose(self, X, M, h, T1=0.0, T2=0.0):
        """The state, applied commands and thrusts after one step of h with the inputs held (nothing changed yet).

        With ``actuators = "force"`` X, M drive the plant (T1, T2 unused); with
        ``"thrusters"`` the thrust commands T1, T2 do (X, M unused).
        """
        pp = self.pp
        vc, tc = self.current.polar() if pp.current_sigma > 0.0 else (pp.V_c, pp.theta_c)
        if self.thrusters:
            return integrate_thrusters(self.state, (T1, T2), self.thrust, pp, h, vc, tc)
        if self.limited:
            return integrate_actuated(self.state, X, M, self.applied, pp, h, vc, tc) + (self.thrust,)
        return dynamics.integrate(self.state, X, M, pp, h, vc, tc), (X, M), self.thrust

    def commit(self, proposal, h):
        """Accept a proposal: move the state, drift the current, draw the noise; return the outputs."""
        self.state, self.applied, self.thrust = proposal
        self.current.advance(h)
        self.t += h
        return self.measure()

    def step(self, X, M, h, T1=0.0, T2=0.0):
        """Advance over one communication step with the inputs held; return the outputs."""
        return self.commit(self.propose(X, M, h, T1, T2), h)

    def measure(self):
        """The outputs in port order (fmu_plant.ports.OUTPUTS): measured state, applied commands, altimeter, truth."""
        x, z, theta = self.state[0], self.state[1], self.state[2]
        alt_true = self.altitude(x, z)
        alt, alt_valid = self.altimeter.update(self.t, lambda: self._altimeter_range(x, z, theta, alt_true))
        rng, rng_valid = self.sounder.update(self.t, lambda: self._sounder_range(x, z, theta))
        meas = self.noise.apply(self.state + (alt,))
        alt_out = meas[6] if meas[6] >= 0.0 else 0.0          # a range is never negative, noise or not (15.1)
        vc, tc = self.current.polar() if self.pp.current_sigma > 0.0 else (self.pp.V_c, self.pp.theta_c)
        self.outputs = meas[:6] + self.applied + (alt_out, x, z, vc, tc) + self.thrust + (alt_valid, rng, rng_valid,
                                                                                          alt_true)
        self.outputs += (float(self.altimeter.count), float(self.sounder.count))   # sample counters (16.8)
        self.outputs += (self.seabed.off_grid(x, 0.0),)       # issue 25: off the grid / the profile (15.1)
        return self.outputs

    def save(self):
        return {"state": list(self.state), "applied": list(self.applied), "thrust": list(self.thrust),
                "t": self.t, "altimeter": self.altimeter.state(), "sounder": self.sounder.state(),
                "current": self.current.state(),
                "noise": self.noise.state(), "outputs": list(self.outputs)}

    def restore(self, d):
        self.state = tuple(d["state"])
        self.applied = tuple(d["applied"])
        self.thrust = tuple(d.get("thrust", (0.0, 0.0)))
        self.t = float(d.get("t", 0.0))
        if "altimeter" in d:
            self.altimeter.restore(d["altimeter"])
            self.sounder.restore(d["sounder"])
        self.current.restore(d["current"])
        self.noise.restore(d["noise"])
        self.outputs = tuple(d["outputs"])
