"""Stability of the loop a system file flies: the 6-DOF truth loop (docs/EQUATIONS.md section 25).

:func:`loop_system` reads a scenario's system file and builds one python-control system per
FMU (:mod:`harness.stability.kinds`, from the same pure code each slave runs), connected by
``control.interconnect`` by signal name, the file's connections as written: a discrete-time
system (dt = the macro step h) whose update is the master's Gauss-Seidel step.  External
inputs: an additive disturbance at each actuator channel of the plant (:data:`CHANNELS`: pitch
moment or stern plane, surge force or propeller, rudder); outputs: the command each channel
receives from the controllers.

**Error coordinates (25.2).**  On a straight path of angle theta_F the loop is invariant to a
translation along the path: the plant's (x, z) by ds (cos theta_F, -sin theta_F) together with
the bottom follower's target abscissa s by ds.  The reduced state drops s (put back at
S_REF = 0 before each step) and measures the plant's x, z from the target; that invariance is
the only one of the closed loop (the heading autopilot's track is north-going, along x; its
heading psi is held by the autopilot, so psi is a state of the loop, not an invariance: the
plant alone is invariant to psi, which the open-loop analysis at the rudder shows as its
integrator).  The attitude is the Euler angles (the quaternion's norm is no degree of freedom).

**Trim (25.2).**  The loop is run from the vehicle on the path at u_d for :data:`TRIM_RUN_S`,
then the fixed point of the reduced one-step map is polished by Newton steps on its
central-difference Jacobian (:data:`DIFF_STEP`) to :data:`NEWTON_TOL`.  The adaptation is frozen
at the controller's initial estimates (``adapt = false``): the truth plant has no "true" 3-DOF
values.

**Linearisation (25.3).**  A = dF/dx at the trim (central differences); discrete eigenvalues z,
their continuous equivalents lambda = log(z) / h (1/s, rad/s); :mod:`harness.stability.truth_modes`
names each by its participation factors (:data:`MODE_GROUPS`: heave-pitch, surge, sway-yaw, roll,
actuator) and finds the margins, the step limit and the decay checks.
"""
import dataclasses
import functools
import math

import control as ct
import numpy as np

from auvcore.paths import FrozenArcPath
from harness.stability.kinds import FOLLOWER_KINDS, PLANT_KINDS, SUPPORTED_KINDS, adapter, jacobi_system, kind_system
from harness.stability.numerics import central_jacobian
from harness.stability.systems import StabilityError

__all__ = ["TruthLoop", "loop_system", "loop_trim", "loop_linearize", "TruthLinear",
           "linearize_check", "jacobi_guess", "CHANNELS", "MODE_GROUPS", "TRIM_RUN_S",
           "NEWTON_TOL", "NEWTON_RCOND", "NEUTRAL_TOL", "DIFF_STEP", "S_REF", "Z_REF_M", "is_truth_system"]

#: Simulated time of the trim run (s).
TRIM_RUN_S = 90.0
#: Largest accepted max |F(x*) - x*| at the trim (SI units of each state).
NEWTON_TOL = 1e-10
#: Central-difference step, relative to max(1, |x_j|).
DIFF_STEP = 1e-6
#: Target abscissa the reduced state is put back at (m).
S_REF = 0.0
#: Depth of the analysed path through s = 0 (m): well below the surface, no seabed in the analysis.
Z_REF_M = 50.0
#: Actuator channels of each plant mode: name -> (unit, {plant input port: weight of the disturbance},
#: {plant input port: weight of its source command in the channel's command}); ``d`` = thruster_d.
CHANNELS = {
    "thrusters": lambda d: {"M": ("N.m", {"T1": 0.5 / d, "T2": -0.5 / d}, {"T1": d, "T2": -d}),
                            "X": ("N", {"T1": 0.5, "T2": 0.5}, {"T1": 1.0, "T2": 1.0}),
                            "delta_r": ("rad", {"delta_r": 1.0}, {"delta_r": 1.0})},
    "fins": lambda d: {"delta_s": ("rad", {"delta_s": 1.0}, {"delta_s": 1.0}),
                       "n_prop": ("1/s", {"n_prop": 1.0}, {"n_prop": 1.0}),
                       "delta_r": ("rad", {"delta_r": 1.0}, {"delta_r": 1.0})},
    "force": lambda d: {"M": ("N.m", {"M": 1.0}, {"M": 1.0}), "X": ("N", {"X": 1.0}, {"X": 1.0}),
                        "delta_r": ("rad", {"delta_r": 1.0}, {"delta_r": 1.0})},
}
#: Which states make up each named mode (participation factors summed over them).
MODE_GROUPS = {
    "heave-pitch": ("z", "theta", "w", "q", "q_c", "r_c", "xi_e", "xi_2", "M_held", "delta_s", "M_a", "z_int",
                    "theta_int", "held_M", "held_delta_s"),
    "surge": ("x", "u", "xi_1", "X_held", "s_rate", "n", "X_a", "u_int", "held_X", "held_n_prop"),
    "sway-yaw": ("y", "psi", "v", "r", "delta_r", "y_int", "psi_int", "held_delta_r"),
    "roll": ("phi", "p"),
    "actuator": ("T1", "T2", "held_T1", "held_T2"),
    # the bottom follower's estimates: the extended law's three (EQUATIONS 26, states whether or not the 13 of the
    # paper's law adapt) and, with ``adapt``, those 13
    "adaptation": ("W_zG_hat", "B_minus_W_hat", "M_trim_hat", "m_u_hat", "m_q_hat", "m_wq_hat", "M_uw_hat",
                   "M_uabsw_hat", "M_ww_hat", "M_wabsw_hat", "M_uq_hat", "M_wabsq_hat", "M_qabsq_hat", "X_uu_hat",
                   "X_ww_hat", "X_qq_hat"),
}
#: An estimate's mode with | |z| - 1 | below this is neutral (EQUATIONS 25.9): the trim is one point of a set of
#: equilibria along it (time constant above h / NEUTRAL_TOL, 14 hours at 20 Hz), so it neither decays nor grows.
NEUTRAL_TOL = 1e-6
#: Singular values of (A - I) below this fraction of the largest are dropped from Newton's step (least squares):
#: along a set of equilibria the step moves to the nearest one instead of along the set without bound.
NEWTON_RCOND = 1e-9


def is_truth_system(scenario):
    """True when this module analyses the scenario's system: it has the 6-DOF plant, or it is another file
    than the paper's closed_loop.toml of one plant, one bottom follower and FMUs that all have an adapter
    (:data:`SUPPORTED_KINDS`; e.g. closed_loop_baseline.toml, the 3-DOF plant and the baseline).

    Parameters
    ----------
    scenario : harness.scenario.Scenario
    """
    from harness.engines.system import fmu_kind, read_system
    desc = read_system(scenario.system)
    kinds = [fmu_kind(f) for f in desc.fmus.values()]
    return "plant6dof" in kinds or (not scenario.default_system and all(k in SUPPORTED_KINDS for k in kinds)
                                    and sum(k in PLANT_KINDS for k in kinds) == 1
                                    and sum(k in FOLLOWER_KINDS for k in kinds) == 1)


class _OffsetLine(FrozenArcPath):
    """The straight line of angle theta_F through (0, z_ref): :class:`FrozenArcPath` moved down by z_ref."""

    def __init__(self, theta_F, z_ref, name):
        super().__init__(theta_F, 0.0, name=name)
        self.z_ref = float(z_ref)

    def frame(self, s):
        xp, zp, th, c, g = super().frame(s)
        return xp, zp + self.z_ref, th, c, g


def _quiet(params):
    """Noise, current drift and the seabed off (a deterministic map)."""
    fields = params.__dataclass_fields__
    ch = {k: 0.0 for k in ("sigma_x", "sigma_z", "sigma_theta", "sigma_u", "sigma_w", "sigma_q", "sigma_altitude",
                           "sigma_sounder", "current_sigma") if k in fields}
    if "bottom" in fields:
        ch["bottom"] = fields["bottom"].default
    return dataclasses.replace(params, **ch)


def _no_seabed(params):
    """The altimeter without a return (a straight bottom 10 km below its built-in path, a 1 m range): with the
    safety envelope in the file (25.8), whose least-altitude and bottom-lock checks read the altimeter, the analysed
    point has no seabed for them either (the bottom followers fly the analysed line and do not read it)."""
    fields = params.__dataclass_fields__
    ch = {k: v for k, v in (("bottom", "straight"), ("bottom_offset", 1.0e4), ("altimeter_max_range", 1.0))
          if k in fields}
    return dataclasses.replace(params, **ch)


class TruthLoop:
    """The interconnected python-control system of a scenario's system file at step h, and its reduced map.

    Parameters
    ----------
    scenario : harness.scenario.Scenario
    h : float
        Macro step (s).
    theta_F : float
        Angle of the straight path analysed (rad, positive rising).
    adapt : bool
        Keep the bottom follower's adaptation running (its 13 estimates are states); default frozen.
    master : {"gauss-seidel", "jacobi"}
        The master's order the one-step map follows (EQUATIONS 7, 25.7).
    as_given : bool
        Keep the scenario's parameters and paths as they are (no quieting, the bottom follower's own
        path and adaptation): the map of the scenario's own run, from :meth:`initial_state` (the
        adapters against the slaves; the map is deterministic only without noise and current drift).
    """

    def __init__(self, scenario, h, theta_F=0.0, adapt=False, label="level", master="gauss-seidel",
                 as_given=False):
        from harness.engines.cosim import MASTERS
        if master not in MASTERS:
            raise ValueError(f"master = {master!r} is not one of {MASTERS}")
        self.master = master
        from harness.engines.cosim import role_parameters
        from harness.engines.system import fmu_kind, read_system
        self.scenario, self.h, self.theta_F, self.label = scenario, float(h), float(theta_F), label
        desc = read_system(scenario.system)
        self.desc = desc
        params = role_parameters(scenario, desc)
        self.path = _OffsetLine(theta_F, Z_REF_M, label)
        self.adapters, self.kinds, self._made = {}, {}, {}
        for role, f in desc.fmus.items():
            kind = fmu_kind(f)
            p = params[role]
            if as_given:
                pass
            elif kind in PLANT_KINDS:
                p = _quiet(p)
                if any(fmu_kind(g) == "envelope" for g in desc.fmus.values()):
                    p = _no_seabed(p)
            elif kind == "controller":
                p = dataclasses.replace(p, adapt=bool(adapt), s0=0.0)
            elif kind == "baseline":
                p = dataclasses.replace(p, s0=0.0)
            elif kind == "heading" and (p.track_chi != 0.0 or str(p.waypoints).strip()):
                raise StabilityError(f"{desc.source}: {role}: the analysis needs the straight north-going track "
                                     f"(track_chi = 0, no waypoints; here track_chi = {p.track_chi!r}, waypoints = "
                                     f"{str(p.waypoints)[:40]!r}) for the along-track invariance")
            try:
                self.adapters[role] = adapter(kind, p, path=None if as_given else self.path, h=h)
            except ValueError as exc:
                raise StabilityError(f"{desc.source}: {role} ({f}): {exc}") from None
            self.kinds[role] = kind
            self._made[role] = (kind, p)
        plants = [r for r, k in self.kinds.items() if k in PLANT_KINDS]
        ctrls = [r for r, k in self.kinds.items() if k in FOLLOWER_KINDS]
        if len(plants) != 1 or len(ctrls) != 1:
            raise StabilityError(f"{desc.source}: the truth-loop analysis needs one plant (6-DOF or 3-DOF) and one "
                                 f"bottom follower (adaptive or baseline) (found plants {plants}, bottom followers "
                                 f"{ctrls})")
        self.plant_role, self.ctrl_role = plants[0], ctrls[0]
        self._initial = {r: list(ad.read()) for r, ad in self.adapters.items()}    # the slaves' initial states
        self.plant = self.adapters[self.plant_role]
        self.roles = tuple(desc.fmus)
        # --- python-control: one system per FMU, interconnected by signal name -----------------------------
        self.sources = {(d, dp): (s, sp) for (s, sp), (d, dp) in desc.connections}
        if master == "jacobi":              # a feedthrough slave's connected outputs are held a step (25.7)
            read = {r: [o for o in self.adapters[r].outputs if any(s == (r, o) for s in self.sources.values())]
                    for r in self.roles}
            self.subsystems = [jacobi_system(self.adapters[r], h, r, read[r]) for r in self.roles]
        else:
            self.subsystems = [kind_system(self.adapters[r], h, r) for r in self.roles]
        pp = self.plant.pp
        chans = CHANNELS[self.plant.mode](getattr(pp, "thruster_d", 1.0))
        self.channels, dist_rows, outlist, cnames = {}, {}, [], []
        for ch, (unit, dist, cmd) in chans.items():
            src = [self.sources.get((self.plant_role, port)) for port in cmd]
            if any(s is None for s in src):
                continue                      # the channel's plant input is not connected: no loop to break
            self.channels[ch] = unit
            for port, w in dist.items():
                dist_rows.setdefault(port, {})[ch] = w
            outlist.append([(s[0], s[1], w) for s, w in zip(src, cmd.values())])
            cnames.append(ch)
        self.channel_names = tuple(cnames)
        # the disturbances enter through a static mixer (interconnect takes no gain on an input): d_<channel> -> the
        # plant ports, each summed with the command the system file connects to that port
        ports = tuple(dist_rows)
        G = np.array([[dist_rows[p].get(c, 0.0) for c in cnames] for p in ports])
        mixer = ct.nlsys(None, lambda t, x, u, params: G @ np.asarray(u), inputs=[f"d_{c}" for c in cnames],
                         outputs=[f"to_{p}" for p in ports], dt=float(h), name="disturbance")
        by_dst = {}
        for (s, sp), (d, dp) in desc.connections:
            by_dst.setdefault(f"{d}.{dp}", []).append(f"{s}.{sp}")
        for p in ports:
            by_dst.setdefault(f"{self.plant_role}.{p}", []).append(f"disturbance.to_{p}")
        conns = [[dst] + srcs for dst, srcs in by_dst.items()]
        self.sys = ct.interconnect(self.subsystems + [mixer], connections=conns,
                                   inplist=[f"disturbance.d_{c}" for c in cnames], outlist=outlist,
                                   inputs=[f"d_{c}" for c in cnames], outputs=[f"c_{c}" for c in cnames],
                                   dt=float(h), name=f"{scenario.name}:{label}", check_unused=False)
        # --- state layout ------------------------------------------------------------------------------------
        self.full_names, self.owner = [], []
        for r, sub in zip(self.roles, self.subsystems):
            for n in sub.state_labels:
                self.full_names.append(n)
                self.owner.append(r)
        self.n_full = len(self.full_names)
        self.index = {(r, n): i for i, (r, n) in enumerate(zip(self.owner, self.full_names))}
        self.i_s = self.index[(self.ctrl_role, "s")]
        T = np.zeros(self.n_full)
        T[self.index[(self.plant_role, "x")]] = math.cos(self.theta_F)
        T[self.index[(self.plant_role, "z")]] = -math.sin(self.theta_F)
        T[self.i_s] = 1.0
        self.T = T
        keep = [i for i in range(self.n_full) if i != self.i_s]
        self.keep = keep
        self.names = tuple(f"{self.owner[i]}.{self.full_names[i]}" for i in keep)

    # -- maps -----------------------------------------------------------------------------------------------
    def step_full(self, full, d=None):
        """One macro step of the interconnected system: (next full state, channel commands at this state)."""
        u = np.zeros(len(self.channel_names)) if d is None else np.asarray(d, dtype=float)
        full = np.asarray(full, dtype=float)
        return np.asarray(self.sys.dynamics(0.0, full, u), dtype=float), np.asarray(self.sys.output(0.0, full, u))

    def reduce(self, full):
        full = np.asarray(full, dtype=float)
        return (full - (full[self.i_s] - S_REF) * self.T)[self.keep]

    def expand(self, red):
        full = np.empty(self.n_full)
        full[self.keep] = red
        full[self.i_s] = S_REF
        return full

    def __call__(self, red, d=None):
        nxt, _ = self.step_full(self.expand(red), d)
        return self.reduce(nxt)

    def commands(self, red):
        return self.step_full(self.expand(red))[1]

    def start_state(self):
        """The vehicle on the path at u_d heading north, actuators at rest, controllers' states at rest."""
        full = np.zeros(self.n_full)
        cp = self.adapters[self.ctrl_role].obj.cp
        P = self.plant_role
        full[self.index[(P, "z")]] = Z_REF_M
        full[self.index[(P, "theta")]] = -self.theta_F
        full[self.index[(P, "u")]] = cp.u_d
        if (self.ctrl_role, "s_rate") in self.index:
            full[self.index[(self.ctrl_role, "s_rate")]] = cp.u_d
        if self.adapters[self.ctrl_role].adapt:
            for j, v in enumerate(cp.theta_hat0()):
                full[self.index[(self.ctrl_role, "s")] + 1 + (8 if self.adapters[self.ctrl_role].sampled else 0)
                     + j] = v
        return full

    def outputs_in_order(self, parts):
        """Every slave's outputs and inputs at the adapters' states ``parts`` ({role: state}), evaluated in the
        system file's order, each on the outputs of those before it (an input fed by a later FMU: 0, its start
        value): the initialization's and, at a fixed point, the Gauss-Seidel step's exchange.  (y, u) by role."""
        ad, y, u = self.adapters, {}, {}
        for r in self.roles:
            src = self.sources
            u[r] = [y[src[(r, p)][0]][list(ad[src[(r, p)][0]].outputs).index(src[(r, p)][1])]
                    if (r, p) in src and src[(r, p)][0] in y else 0.0 for p in ad[r].inputs]
            y[r] = ad[r].output(parts[r], u[r])
        return y, u

    def jacobi_parts(self, parts):
        """The Jacobi loop's full state from the adapters' states ``parts`` at an exchange (:meth:`outputs_in_order`):
        a feedthrough slave advanced once from its evaluation there, its held outputs that evaluation's."""
        y, u = self.outputs_in_order(parts)
        out = []
        for r, sub in zip(self.roles, self.subsystems):
            ad = self.adapters[r]
            if not ad.feedthrough:
                out.append(list(parts[r]))
                continue
            held = [lab[5:] for lab in sub.state_labels[len(ad.names):]]
            out.append(list(ad.update(parts[r], u[r], self.h)) + [y[r][list(ad.outputs).index(o)] for o in held])
        return np.concatenate([np.asarray(p, dtype=float) for p in out]) if out else np.zeros(0)

    def initial_state(self):
        """The full state at t = 0 as the master leaves the slaves after initialization (EQUATIONS 7): every
        slave's initial state; under Jacobi a feedthrough slave's state is the one it evaluates the inputs of t_n
        at, after its first advance from the initial evaluation, and its held outputs the initial evaluation's
        (:func:`harness.stability.kinds.jacobi_system`).  Exact for the adapters whose slave's first step is like
        every other (all but the adaptive law's sampled design, whose first step has no s_rate and h yet)."""
        if self.master == "jacobi":
            return self.jacobi_parts(self._initial)
        return np.concatenate([np.asarray(self._initial[r], dtype=float) for r in self.roles])

    def first_step_state(self):
        """The full state after the master's first macro step (n = 1), computed with fresh slave objects as the
        master runs them: the initialization in the file's order (each slave evaluated on the initial outputs of
        those before it), then step 0 in the master's order (a controller: ``advance(h)`` from its initial
        evaluation).  Exact for every adapter, the adaptive law's sampled design included, whose first step (no
        s_rate and h yet) no flat state expresses; from it on the map is the slaves' run."""
        ad = self.adapters
        fresh = {r: adapter(k, p, path=ad[r].obj.path if hasattr(getattr(ad[r], "obj", None), "path") else None,
                            h=self.h) if ad[r].feedthrough else None for r, (k, p) in self._made.items()}
        src = self.sources

        def inputs(r, y):
            return [y[src[(r, p)][0]][list(ad[src[(r, p)][0]].outputs).index(src[(r, p)][1])]
                    if (r, p) in src and src[(r, p)][0] in y else 0.0 for p in ad[r].inputs]

        y0 = {}
        for r in self.roles:                     # initialization
            if ad[r].feedthrough:
                fresh[r].obj.evaluate(tuple(float(v) for v in inputs(r, y0)))
                y0[r] = fresh[r].obj.outputs()
            else:
                y0[r] = ad[r].output(self._initial[r])
        y1, parts = dict(y0), {}
        for r in self.roles:                     # step 0
            if ad[r].feedthrough:
                u = inputs(r, y1 if self.master == "gauss-seidel" else y0)
                fresh[r].obj.advance(self.h)
                parts[r] = list(fresh[r].read())
                if self.master == "gauss-seidel":
                    fresh[r].obj.evaluate(tuple(float(v) for v in u))
                    y1[r] = fresh[r].obj.outputs()
            else:
                parts[r] = list(ad[r].update(self._initial[r], inputs(r, y0), self.h))
                if self.master == "gauss-seidel":
                    y1[r] = ad[r].output(parts[r])
        if self.master == "jacobi":              # the exchange of t_1: the plants' new outputs, the controllers'
            out = []                             # evaluations at the inputs of t_0 after their advance
            for r, sub in zip(self.roles, self.subsystems):
                if not ad[r].feedthrough:
                    out.append(parts[r])
                    continue
                u0 = inputs(r, y0)
                held = [lab[5:] for lab in sub.state_labels[len(ad[r].names):]]
                yr = ad[r].output(parts[r], u0)
                out.append(list(ad[r].update(parts[r], u0, self.h)) + [yr[list(ad[r].outputs).index(o)] for o in held])
            return np.concatenate([np.asarray(p, dtype=float) for p in out])
        return np.concatenate([np.asarray(parts[r], dtype=float) for r in self.roles])

    def group_of(self, i_red):
        name = self.full_names[self.keep[i_red]]
        return next((g for g, members in MODE_GROUPS.items() if name in members), "other")


def loop_system(scenario, h=None, theta_F=0.0, adapt=False, label="level", master="gauss-seidel"):
    """:class:`TruthLoop` of ``scenario`` at step ``h`` (default the scenario's).

    Parameters
    ----------
    scenario : harness.scenario.Scenario
    h : float, optional
        Macro step (s).
    theta_F : float
        Angle of the straight path (rad, positive rising).
    adapt : bool
        Keep the adaptation running (its estimates are states).
    label : str
        Name of the operating point.
    master : {"gauss-seidel", "jacobi"}
        The master's order of the one-step map.
    """
    return TruthLoop(scenario, scenario.step_s if h is None else h, theta_F, adapt, label, master)


def _newton(loop, x, tol=NEWTON_TOL, max_iter=12):
    x = np.asarray(x, dtype=float).copy()
    r = loop(x) - x
    res = float(np.max(np.abs(r)))
    it = 0
    while res >= tol and it < max_iter:
        A = central_jacobian(loop, x, DIFF_STEP)
        try:   # least squares, minimum norm (NEWTON_RCOND): the same step as a solve where A - I is well conditioned
            dx = np.linalg.lstsq(A - np.eye(x.size), -r, rcond=NEWTON_RCOND)[0]
        except np.linalg.LinAlgError:
            break
        xn = x + dx
        rn = loop(xn) - xn
        resn = float(np.max(np.abs(rn)))
        it += 1
        if not resn < res:
            break
        x, r, res = xn, rn, resn
    return x, res, it


def loop_trim(loop, t_run=TRIM_RUN_S, guess=None):
    """The fixed point of the reduced map: a run from :meth:`TruthLoop.start_state` (or ``guess``), then Newton.

    Parameters
    ----------
    loop : TruthLoop
    t_run : float
        Simulated time of the run (s).
    guess : array, optional
        Reduced state to start Newton from (no run).

    Returns
    -------
    dict
        ``x``, ``residual``, ``run_residual``, ``newton_iterations``, ``t_run_s``.

    Raises
    ------
    StabilityError
        No fixed point (naming the actuators at their limits, if any).
    """
    envs = [r for r, k in loop.kinds.items() if k == "envelope"]
    for r in envs:
        loop.adapters[r].departures.clear()
    if guess is None:
        full = loop.start_state()
        try:
            for _ in range(int(round(t_run / loop.h))):
                full, _ = loop.step_full(full)
            x0 = loop.reduce(full)
            run_res = float(np.max(np.abs(loop(x0) - x0)))
        except (ArithmeticError, ValueError) as exc:
            raise StabilityError(f"{loop.label}: the trim run at h = {loop.h:g} s broke down: {exc}") from exc
    else:
        x0, run_res, t_run = np.asarray(guess, dtype=float), None, 0.0
    if run_res is not None and not math.isfinite(run_res):
        raise StabilityError(f"{loop.label}: the trim run at h = {loop.h:g} s did not stay finite")
    x, res, it = _newton(loop, x0)
    if not res < NEWTON_TOL:
        dep = {r: sorted(loop.adapters[r].departures) for r in envs if loop.adapters[r].departures}
        raise StabilityError(f"{loop.label}: no fixed point at h = {loop.h:g} s (residual {res:.3g})"
                             + _saturation(loop, loop.expand(x0))
                             + ("; the safety envelope departs from pass-through on the way (" + "; ".join(
                                 f"{r}: {', '.join(v)}" for r, v in dep.items()) + "): the loop is its climb or "
                                "abort" if dep else ""))
    envelope = _envelope_at(loop, x)
    return {"x": x, "residual": res, "run_residual": run_res, "newton_iterations": it, "t_run_s": t_run,
            **({"envelope": envelope} if envelope else {})}


def jacobi_guess(lj, lg, x):
    """The Gauss-Seidel trim ``x`` of loop ``lg`` in the Jacobi loop ``lj``'s reduced coordinates (a start for
    Newton: ``loop_trim(lj, guess=...)``): at a fixed point the exchange is the same in both orders, so the Jacobi
    state is the trim with the feedthrough slaves advanced once and the held outputs their commands there.

    Parameters
    ----------
    lj, lg : TruthLoop
        The same scenario, step and path angle; ``lj.master`` "jacobi", ``lg.master`` "gauss-seidel".
    x : array
        A trim of ``lg`` (reduced).
    """
    full, parts, k = lg.expand(x), {}, 0
    for r in lg.roles:
        n = len(lg.adapters[r].names)
        parts[r] = full[k:k + n]
        k += n
    return lj.reduce(lj.jacobi_parts(parts))


def _envelope_at(loop, x):
    """The safety envelope at the trim (EQUATIONS 25.8): "pass-through" when its slave's state would stay the held
    one (nothing trips, no timer runs); else StabilityError naming what departs."""
    envs = [r for r, k in loop.kinds.items() if k == "envelope"]
    if not envs:
        return None
    for r in envs:
        loop.adapters[r].departures.clear()
    loop(x)
    bad = {r: sorted(loop.adapters[r].departures) for r in envs if loop.adapters[r].departures}
    if bad:
        raise StabilityError(f"{loop.label}: at the trim the safety envelope departs from pass-through ("
                             + "; ".join(f"{r}: {', '.join(v)}" for r, v in bad.items())
                             + "): the loop there is the envelope's switched climb/abort, which the linearisation "
                               "does not describe; not analysed")
    return "pass-through (no check trips, no timer runs: the identity on the command channels)"


def _saturation(loop, full):
    """What sits at its limit at the end of the trim run (why there is no trim), as a clause."""
    pp, P = loop.plant.pp, loop.plant_role
    at = []
    for nm in ("T1", "T2"):
        if (P, nm) in loop.index:
            v = full[loop.index[(P, nm)]]
            if v >= pp.T_fwd_max * (1 - 1e-6) or v <= -pp.T_rev_max * (1 - 1e-6):
                at.append(f"{nm} = {v:.4g} N")
    for nm in ("delta_s", "delta_r"):
        if (P, nm) in loop.index:
            v = full[loop.index[(P, nm)]]
            if abs(v) >= pp.fin_delta_max * (1 - 1e-6):
                at.append(f"{nm} = {v:.4g} rad")
    if not at:
        return ""
    return (f"; at the end of the {TRIM_RUN_S:g} s run the actuators sit at their limits ({', '.join(at)}): "
            "the vehicle cannot hold this path angle")


@dataclasses.dataclass
class TruthLinear:
    """The loop linearised at its trim: x+ = A x + B d, c = C x (d, c: the channel disturbances and commands)."""

    loop: TruthLoop
    x: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    z: np.ndarray
    V: np.ndarray
    W: np.ndarray
    #: State columns without a derivative at the trim, and the one-sided branches' eigenvalues (see _kinks).
    kinks: list = dataclasses.field(default_factory=list)
    branch_eigenvalues: dict = dataclasses.field(default_factory=dict)

    @property
    def h(self):
        return self.loop.h

    @property
    def rho(self):
        return float(np.max(np.abs(self.z)))

    @functools.cached_property
    def neutral(self):
        """Indices of the neutral modes (EQUATIONS 25.9): | |z| - 1 | < :data:`NEUTRAL_TOL` with most of their
        participation on the bottom follower's estimates (group "adaptation")."""
        out = []
        for k, zk in enumerate(self.z):
            if abs(abs(zk) - 1.0) < NEUTRAL_TOL:
                p = np.abs(self.V[:, k] * self.W[k, :])
                tot = p.sum()
                est = sum(float(p[i]) for i in range(p.size) if self.loop.group_of(i) == "adaptation")
                if tot > 0 and est > 0.5 * tot:
                    out.append(k)
        return out

    @property
    def rho_decaying(self):
        """The spectral radius over every mode but the neutral ones (0 when there is none): < 1 is stable."""
        neutral = set(self.neutral)
        keep = [abs(zk) for k, zk in enumerate(self.z) if k not in neutral]
        return float(max(keep)) if keep else 0.0

    @property
    def stable(self):
        """Every mode decays but the neutral ones (EQUATIONS 25.9), which neither decay nor grow."""
        return bool(self.rho_decaying < 1.0)

    def neutral_states(self):
        """For each neutral mode, the estimate that carries most of it, with |z| - 1: [(state, |z| - 1)]."""
        out = []
        for k in self.neutral:
            p = np.abs(self.V[:, k] * self.W[k, :])
            i = int(np.argmax(p))
            out.append((self.loop.names[i], float(abs(self.z[k]) - 1.0)))
        return out

    @property
    def lam(self):
        """Continuous equivalents log(z)/h (complex; -inf real part for z = 0)."""
        with np.errstate(divide="ignore"):
            return np.log(self.z.astype(complex)) / self.h

    def ss(self):
        return ct.ss(self.A, self.B, self.C, self.D, dt=self.h, states=list(self.loop.names),
                     inputs=[f"d_{c}" for c in self.loop.channel_names],
                     outputs=[f"c_{c}" for c in self.loop.channel_names])


def loop_linearize(loop, x):
    """:class:`TruthLinear` of ``loop`` at the reduced state ``x`` (central differences), with its kinks.

    Parameters
    ----------
    loop : TruthLoop
    x : array
        Reduced state (usually the trim).
    """
    x = np.asarray(x, dtype=float)
    nd = len(loop.channel_names)

    def f(v):
        nxt, c = loop.step_full(loop.expand(v[:x.size]), v[x.size:])
        return np.concatenate([loop.reduce(nxt), c])

    x0 = np.concatenate([x, np.zeros(nd)])
    J = central_jacobian(f, x0, DIFF_STEP)
    n = x.size
    A, B, C, D = J[:n, :n], J[:n, n:], J[n:, :n], J[n:, n:]
    z, V = np.linalg.eig(A)
    W = np.linalg.inv(V)
    lin = TruthLinear(loop, x, A, B, C, D, z, V, W)
    lin.kinks, lin.branch_eigenvalues = _kinks(f, x0, n, A, loop)
    return lin


def linearize_check(lin, eps=1e-7):
    """``control.linearize`` of the interconnected system (full state, one-sided differences with ``eps``) brought
    to the reduced coordinates, against the central-difference A: the largest row-normalised difference outside
    the kink columns (there the two differ by construction), and inside them.

    Parameters
    ----------
    lin : TruthLinear
    eps : float
        Step of ``control.linearize``.
    """
    loop = lin.loop
    full = loop.expand(lin.x)
    P = ct.linearize(loop.sys, full, np.zeros(len(loop.channel_names)), eps=eps)
    n = loop.n_full
    R = np.eye(n) - np.outer(loop.T, np.eye(n)[loop.i_s])      # reduce: x - (s - s_ref) T, then drop s
    R = R[loop.keep, :]
    E = np.eye(n)[:, loop.keep]                                  # expand: s put back at s_ref
    A = R @ np.asarray(P.A) @ E
    scale = np.maximum(np.max(np.abs(lin.A), axis=1), 1e-12)
    rel = np.abs(A - lin.A) / scale[:, None]
    kinks = [loop.names.index(k["state"]) for k in lin.kinks]
    smooth = [j for j in range(A.shape[1]) if j not in kinks]
    return {"control_linearize_eps": eps, "max_rel_diff": float(np.max(rel[:, smooth])),
            "max_rel_diff_kink_columns": float(np.max(rel[:, kinks])) if kinks else None}


#: Row-normalised jump between the forward and backward quotients above which a state column is a kink.
KINK_RTOL = 1e-4


def _kinks(f, x0, n, A, loop):
    """State columns where the map has no derivative (one-sided quotients differ: a |w| term of the law with a
    nonzero estimate at w = 0, ...), and the spectral radius and slowest eigenvalues of every one-sided branch."""
    f0 = np.asarray(f(x0))
    Jr, Jl = np.zeros((f0.size, n)), np.zeros((f0.size, n))
    for j in range(n):
        d = DIFF_STEP * max(1.0, abs(x0[j]))
        xp, xm = x0.copy(), x0.copy()
        xp[j] += d
        xm[j] -= d
        Jr[:, j] = (np.asarray(f(xp)) - f0) / d
        Jl[:, j] = (f0 - np.asarray(f(xm))) / d
    scale = np.maximum(np.max(np.abs(Jr[:n, :n]), axis=1), 1e-12)
    jump = np.max(np.abs(Jr[:n, :n] - Jl[:n, :n]) / scale[:, None], axis=0)
    cols = [j for j in range(n) if jump[j] > KINK_RTOL]
    kinks = [{"state": loop.names[j], "jump_rel": float(jump[j]), "value": float(x0[j])} for j in cols]
    branches = {}
    if cols and len(cols) <= 4:
        import itertools
        for signs in itertools.product("+-", repeat=len(cols)):
            Ab = A.copy()
            for j, sg in zip(cols, signs):
                Ab[:, j] = (Jr if sg == "+" else Jl)[:n, j]
            zb = np.linalg.eigvals(Ab)
            lam = np.log(zb[np.abs(zb) > 1e-9].astype(complex)) / loop.h
            lam = lam[np.argsort(-lam.real)][:6]
            branches[",".join(f"{loop.names[j]}{sg}" for j, sg in zip(cols, signs))] = {
                "spectral_radius": float(np.max(np.abs(zb))),
                "slowest_lambda": [[float(v.real), float(v.imag)] for v in lam]}
    return kinks, branches
