"""The phases of a bottom-following mission (``mission = true``): docs/EQUATIONS.md section 23.

Standard library only (bundled into the controller FMU).

A real altitude-mode mission does not start at its altitude: it starts at the surface (or wherever it was
launched), descends within the vehicle's dive limits until the altimeter finds the bottom, converges to the
altitude and follows; at the end of the mission, or on an abort, it climbs back to the surface (DUNE's
``Maneuver/Elevator`` and altitude mode, LSTS; MBARI LRAUV's AltitudeServo, which descends to an initial depth
for bottom lock; REALISM.md).  The phases (docs/EQUATIONS.md 23.1):

====  =========  ======================================================================================
0     descend    no bottom lock yet: the path descends from the start at the dive limit (23.2)
1     acquire    the altimeter has a valid reading: the path goes on down (or up) to the altitude
2     follow     the altimeter reads within ``acquire_band`` of ``altitude_d``: following (section 16)
3     ascend     ``mission_length``, ``mission_time`` reached or ``abort`` seen: the path climbs to the surface
4     surface    depth <= ``surface_depth``: propeller stopped, fins and thrusters at zero, the law frozen
====  =========  ======================================================================================

The phase only moves forward (0 -> 1 -> 2, any of them -> 3 -> 4).  It changes in the step's state update
(:meth:`Mission.update`, from the inputs of the evaluation that ended the step), so ``phase`` has no direct
feedthrough.  What each phase does to the path is :class:`fmu_controller.terrain_path.TerrainPath`'s
(section 23.2); what it does to the commands and the adaptation is :meth:`Mission.shape` (23.5).
"""
import math

from auvcore import propulsion

__all__ = ["Mission", "PHASES", "mission_slope", "surface_target"]

#: The phase codes (docs/EQUATIONS.md 23.1).
PHASES = {0: "descend", 1: "acquire", 2: "follow", 3: "ascend", 4: "surface"}
DESCEND, ACQUIRE, FOLLOW, ASCEND, SURFACE = range(5)
#: Index of the abort input in the controller's inputs (after the 12 inputs and the 2 sample counters).
ABORT_INDEX = 14


def mission_slope(cp):
    """Largest slope |dz/dx| of the descent and the ascent paths (23.2): the lesser of tan(dive_angle) and the
    slope whose depth rate at u_d is depth_rate_max, u_d sin(gamma) = depth_rate_max."""
    r = cp.depth_rate_max / cp.u_d
    rate_slope = math.inf if r >= 1.0 else r / math.sqrt(1.0 - r * r)
    return min(math.tan(cp.dive_angle), rate_slope)


def surface_target(cp):
    """Depth the ascent path levels off at (23.4): half of surface_depth, so that the vehicle crosses it."""
    return 0.5 * cp.surface_depth


class Mission:
    """The phase, the time since the start, the start's x and the abort latch (docs/EQUATIONS.md 23.1)."""

    def __init__(self, cp):
        self.cp = cp
        self.phase = DESCEND
        self.t = 0.0
        self.x_start = None
        self.aborted = False

    def start(self, meas):
        """The start's x, from the inputs before the first step (again until the first step)."""
        if self.t == 0.0:
            self.x_start = meas[0]

    def update(self, meas, x_p, h):
        """Move the phase over the step of h that the evaluation at the inputs ``meas`` ended (23.1); x_p: the
        virtual target's x there."""
        cp = self.cp
        self.t += h
        if self.x_start is None:
            self.x_start = meas[0]
        if len(meas) > ABORT_INDEX and meas[ABORT_INDEX] > 0.5:
            self.aborted = True                        # latched (EQUATIONS 23.1)
        ph = self.phase
        if ph <= FOLLOW:
            end = (self.aborted or (cp.mission_length > 0.0 and x_p - self.x_start >= cp.mission_length)
                   or (cp.mission_time > 0.0 and self.t >= cp.mission_time))
            if end:
                ph = ASCEND
            else:
                valid = meas[9] > 0.5
                if ph == DESCEND and valid:
                    ph = ACQUIRE
                if ph == ACQUIRE and valid and abs(meas[8] - cp.altitude_d) <= cp.acquire_band:
                    ph = FOLLOW
        if ph == ASCEND and meas[1] <= cp.surface_depth:
            ph = SURFACE
        self.phase = ph
        return ph

    def shape(self, out, sampled, u=None):
        """The law's output as the phase makes it (23.5): the adaptation only while following (phase 2: the
        descent, the acquisition, the climb and a start from rest or a turn are not the following's regressors,
        and adapting over them was measured to leave the 3-DOF loop oscillating once it follows); at the surface
        every command zero.  In the descent and the acquisition, below spinup_u (the measured speed ``u``), the
        propeller at least at spinup_n (23.9)."""
        ph = self.phase
        if ph == FOLLOW:
            return out
        out = out._replace(theta_hat_dot=(0.0,) * len(out.theta_hat_dot))
        cp = self.cp
        if cp.spinup_n > 0.0 and ph <= ACQUIRE and u is not None and u < cp.spinup_u and out.n_prop < cp.spinup_n:
            out = out._replace(n_prop=cp.spinup_n)
            if sampled:                                # what the floor gives, by the follower's own model (19.3)
                keep = 1.0 - cp.thrust_deduction
                out = out._replace(X_a=keep * propulsion.propeller_thrust(
                    cp.spinup_n, (1.0 - cp.wake_fraction) * u, cp.rho, cp.prop_D, cp.prop_KT0, cp.prop_KT1))
        if ph == SURFACE:
            zero = dict(X=0.0, M=0.0, delta_s=0.0, n_prop=0.0)
            if sampled:
                zero.update(T1=0.0, T2=0.0, X_a=0.0, M_a=0.0)
            out = out._replace(**zero)
        return out

    def state(self):
        return {"phase": self.phase, "t": self.t, "x_start": self.x_start, "aborted": self.aborted}

    def restore(self, d):
        self.phase = int(d["phase"])
        self.t = float(d["t"])
        self.x_start = None if d.get("x_start") is None else float(d["x_start"])
        self.aborted = bool(d["aborted"])
