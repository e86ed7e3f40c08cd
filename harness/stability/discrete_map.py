"""The linear step limit of the loop from its own one-step map (docs/EQUATIONS.md 10.1).

The linear analysis of :mod:`harness.stability.sampled_data` discretises a
continuous python-control linearisation of the **paper** law (ZOH of the frame
plant, closed by the static frame controller).  For ``design = "sampled"``
(docs/EQUATIONS.md section 14) that is the wrong law: prediction over the
hold, the command filter (q_c, r_c), the compensators (xi_e, xi_1, xi_2), the
exponential integrator of s and the thruster lag all live inside the step.
This module linearises instead the exact computation of one macro step of
the co-simulation, the plain-Python loop of :func:`harness.engines.sampled.run_sampled`
(which the FMUs equal bit for bit), Gauss-Seidel order:

    u_n = g(y_n, xi_n);  y_{n+1} = Phi_h(y_n, u_n);  xi_{n+1} = advance_h(xi_n, evaluation at y_n)

as the map ``x_{n+1} = F_h(x_n)`` of the whole loop state (:class:`OneStepMap`):

* the plant state (x, z, theta, u, w, q), the two thrusts T1, T2 (plant
  ``.thrust``; with ``actuators = "thrusters"``) or the applied X, M (with the
  rate-limited ``"force"`` actuators, where they are a state of the step);
* the controller's s and, for the sampled design, the filter and compensator
  states q_c, r_c, xi_e, xi_1, xi_2, the held force and moment and s_rate
  (the hold length ``h`` of the prediction is the map's step).

**Conventions.**  Horizontal straight path (``path = "straight"``,
:func:`auvcore.paths.straight_path`, exactly straight: frame(s) = (s, 0, 0, 0, 0)
over [-60, 1060] m), the scenario's plant and gains, the adaptation frozen
at the true plant values (``adapt = false``; the convention of the existing
linear analysis, :func:`harness.stability.systems.frozen_controller` with
:func:`~harness.stability.systems.true_estimates`), measurement noise and
current drift off (a deterministic map).  The current observer
(``estimate_current``) is not in the map (its states are not included).

**The translation along the path.**  Shifting x and s by the same amount
leaves F_h invariant (an eigenvalue exactly 1 with eigenvector e_x + e_s, and
no fixed point, since x and s grow by about u_d h a step).  The map is
therefore written in the reduced coordinates in which x is replaced by
``x - s`` and s is dropped (:attr:`OneStepMap.names`); s is put back at
``S_REF = 0`` before each step.  The reduced map has a fixed point, the trim.

**Trim.**  :func:`map_trim` runs the loop from the vehicle on the path at
u_d (x = z = theta = w = q = 0, u = u_d, the controller's own initial state)
for :data:`TRIM_TIME_S`, then polishes the fixed point of the reduced map by
Newton steps on its central-difference Jacobian to :data:`NEWTON_TOL`.  The
trim could depend on h (the prediction and the hold), so every step h gets
its own fixed point, by continuation from the neighbouring h; on the straight
line with the true estimates it does not move (measured: the same point to
rounding over 5 ms ... 2 s, ``max_trim_shift_over_scan``).

**Jacobian.**  Central differences with the step :data:`DIFF_STEP` x
max(1, |x_j|) (and the same for the input).  The map is smooth at the trim
when nothing saturates (checked: :func:`unsaturated_margins`): the thrust
clamps, the allocation, q_max, q_dot_max are away from their limits; the
remaining non-smooth terms w|w|, q|q| (and u|w| ... with coefficients zero
at the true values) are C1 at w = q = 0, where a central difference is off by
|coefficient| x step: measured 5.6e-7 of the largest entry at this step
(proportional to it), which moves rho by 2.5e-8.  The Jacobian is wrapped
as ``control.ss(A, B, C, D, dt=h)`` with one input, a moment disturbance dM
added at the plant's input (the thrusts get +-dM / (2 d)) and one output z,
so that ``control.poles`` gives the eigenvalues.  The spectral radius
rho(h) < 1 means linearly stable at h.

Cost: one Jacobian is 2 n + 2 steps of the loop (n = 16 for the sampled
design on thrusters, 6 for the paper law on force actuators); a whole
:func:`linear_step_limit` took 0.8 s for ``slope-real`` (trim run 2400 steps,
about 50 linearisations) and 1.4-5 s for the paper's ``slope`` (its trim run
at 2.5 ms is 48000 steps) on one core.
"""
import dataclasses
import math
import time

import control as ct
import numpy as np

from fmu_controller import ports as controller_ports
from fmu_controller.discrete import DiscreteController
from fmu_controller.params import THETA_NAMES
from fmu_plant import ports as plant_ports
from fmu_plant.vehicle import Vehicle
from harness.stability.systems import StabilityError, true_estimates

__all__ = ["OneStepMap", "MapLinearisation", "straight_scenario", "map_trim", "map_jacobian", "linearize_map",
           "unsaturated_margins", "linear_step_limit", "DIFF_STEP", "TRIM_TIME_S", "NEWTON_TOL", "S_REF",
           "LIMIT_RTOL", "SCAN_POINTS", "STEP_RANGE_S", "SAMPLED_DESIGN_PROMISE",
           "PAPER_MAP_PROMISE"]

#: Central-difference step of the map's Jacobian, relative to max(1, |x_j|) (SI units).
DIFF_STEP = 1e-6
#: Simulated time of the trim run (s) before the Newton polish.
TRIM_TIME_S = 120.0
#: Largest accepted max |F_h(x*) - x*| of the trim (SI units of each state).
NEWTON_TOL = 1e-11
#: Abscissa of the target at which the reduced state is put back before each step (m).
S_REF = 0.0
#: Relative width of the final bisection bracket of the step limit.
LIMIT_RTOL = 1e-4
#: Points of the coarse log scan of rho(h).
SCAN_POINTS = 25
#: Default scanned range of h (s).
STEP_RANGE_S = (0.005, 2.0)
#: What the linear limit of the sampled design promises (``step_limits["linear_promise"]``).
SAMPLED_DESIGN_PROMISE = (
    "the sampled design's own one-step map (prediction over the hold, command filter, compensators, exact s, "
    "thruster lag; the exact per-step computation of the FMUs, Gauss-Seidel), linearised by central differences "
    "around its fixed point on the horizontal straight line (the scenario's plant and gains, adaptation frozen at "
    "the true values), has spectral radius < 1 at every step below it that the scan and bisection tried: small "
    "offsets from that line decay, with nothing saturated (thrusts, q_max, q_dot_max inside their limits); it does "
    "not promise the mission's start, curved path, running adaptation or saturated manoeuvres")
#: The same for the paper law's one-step map (``design = "paper"``; not used by run_stability, whose paper-law
#: limit stays the ZOH analysis of :mod:`harness.stability.sampled_data`).
PAPER_MAP_PROMISE = (
    "the paper law's one-step map (the law evaluated once a step, s advanced by explicit Euler; the exact per-step "
    "computation of the FMUs, Gauss-Seidel), linearised by central differences around its fixed point on the "
    "horizontal straight line (adaptation frozen at the true values), has spectral radius < 1 at every step below "
    "it that the scan and bisection tried: small offsets from that line decay; nothing more")

_PLANT_STATES = plant_ports.STATES
_FILTER = ("q_c", "r_c", "xi_e", "xi_1", "xi_2")


def straight_scenario(scenario):
    """The scenario flown on the horizontal straight line, adaptation frozen, deterministic.

    Parameters
    ----------
    scenario : harness.scenario.Scenario

    Returns
    -------
    harness.scenario.Scenario
        Plant started on the path at u_d (x = z = theta = w = q = 0, u = u_d),
        no noise, no current drift; controller on ``path = "straight"`` from
        s0 = 0 with ``adapt = false`` and the estimates at the true plant values.

    Raises
    ------
    StabilityError
        With ``estimate_current`` (the observer's states are not in the map).
    """
    pp, cp = scenario.plant, scenario.controller
    if cp.estimate_current:
        raise StabilityError(f"{scenario.name}: the one-step map does not include the current observer "
                             "(estimate_current = true)")
    plant = {"x0": 0.0, "z0": 0.0, "theta0": 0.0, "u0": float(cp.u_d), "w0": 0.0, "q0": 0.0,
             "current_sigma": 0.0, "sigma_x": 0.0, "sigma_z": 0.0, "sigma_theta": 0.0, "sigma_u": 0.0,
             "sigma_w": 0.0, "sigma_q": 0.0, "sigma_altitude": 0.0}
    ctrl = {"path": "straight", "s0": 0.0, "adapt": False}
    ctrl.update({n + "_hat0": float(v) for n, v in zip(THETA_NAMES, true_estimates(pp))})
    return scenario.replace(plant=plant, controller=ctrl)


class OneStepMap:
    """One macro step of the Gauss-Seidel loop as a function of the loop state.

    Parameters
    ----------
    scenario : harness.scenario.Scenario
        Usually :func:`straight_scenario` of a scenario.
    h : float
        Communication step (s).

    Attributes
    ----------
    full_names : tuple of str
        The loop state: plant state, thrusts (or applied X, M), s, the sampled design's states.
    names : tuple of str
        The reduced state: ``x_minus_s`` instead of x, s dropped.
    """

    def __init__(self, scenario, h):
        self.scenario = scenario
        self.h = float(h)
        pp, cp = scenario.plant, scenario.controller
        self.plant = Vehicle(pp)
        self.ctrl = DiscreteController(cp)
        self.thrusters = pp.actuators == "thrusters"
        self.applied_state = (not self.thrusters) and self.plant.limited
        self.sampled = self.ctrl.design is not None
        extra = ("T1", "T2") if self.thrusters else ("X_applied", "M_applied") if self.applied_state else ()
        ctrl_names = ("s",) + (_FILTER + ("X_held", "M_held", "s_rate") if self.sampled else ())
        self.full_names = _PLANT_STATES + extra + ctrl_names
        self._i_s = len(_PLANT_STATES) + len(extra)
        self.names = ("x_minus_s",) + self.full_names[1:self._i_s] + self.full_names[self._i_s + 1:]
        pick = [plant_ports.OUTPUTS.index(n) for n in controller_ports.INPUTS]   # the wiring by name
        self._pick = pick
        self._cmd = [controller_ports.OUTPUTS.index(n) for n in plant_ports.INPUTS]   # X, M, T1, T2
        self._d = pp.thruster_d

    # -- the loop state ------------------------------------------------------------------------
    def load(self, full):
        """Put the loop state ``full`` (:attr:`full_names`) into the plant and the controller."""
        v = [float(a) for a in full]
        plant, ctrl = self.plant, self.ctrl
        plant.state = tuple(v[:6])
        k = 6
        if self.thrusters:
            plant.thrust = (v[6], v[7])
            k = 8
        elif self.applied_state:
            plant.applied = (v[6], v[7])
            k = 8
        ctrl.s = v[k]
        if self.sampled:
            des = ctrl.design
            des.f = v[k + 1:k + 6]
            des.held = (v[k + 6], v[k + 7])
            des.s_rate = v[k + 8]
            des.h = self.h
        plant.measure()

    def read(self):
        """The loop state (:attr:`full_names`) of the plant and the controller."""
        plant, ctrl = self.plant, self.ctrl
        out = list(plant.state)
        if self.thrusters:
            out += list(plant.thrust)
        elif self.applied_state:
            out += list(plant.applied)
        out.append(ctrl.s)
        if self.sampled:
            des = ctrl.design
            out += list(des.f) + list(des.held) + [des.s_rate if des.s_rate is not None else 0.0]
        return np.array(out, dtype=float)

    def step(self, dM=0.0):
        """One macro step from the loaded state, in run_sampled's order; ``dM`` (N.m) added at the plant input."""
        plant, ctrl = self.plant, self.ctrl
        y = plant.outputs
        ctrl.evaluate(tuple(y[i] for i in self._pick))
        c = ctrl.outputs()
        X, M, T1, T2 = (c[i] for i in self._cmd)
        if dM:
            M += dM
            T1 += 0.5 * dM / self._d
            T2 -= 0.5 * dM / self._d
        plant.step(X, M, self.h, T1, T2)
        ctrl.advance(self.h)

    def step_full(self, full, dM=0.0):
        """F_h on the full loop state."""
        self.load(full)
        self.step(dM)
        return self.read()

    # -- reduced coordinates -------------------------------------------------------------------
    def reduce(self, full):
        """Reduced state (:attr:`names`): x - s in place of x, s dropped."""
        full = np.asarray(full, dtype=float)
        r = np.delete(full, self._i_s)
        r[0] = full[0] - full[self._i_s]
        return r

    def expand(self, red, s_ref=S_REF):
        """Full loop state from the reduced one with the target at ``s_ref``."""
        red = np.asarray(red, dtype=float)
        full = np.insert(red, self._i_s, s_ref)
        full[0] = s_ref + red[0]
        return full

    def __call__(self, red, dM=0.0):
        """The reduced map: F_h in (x - s, ...) coordinates."""
        return self.reduce(self.step_full(self.expand(red), dM))


@dataclasses.dataclass
class MapLinearisation:
    """The one-step map linearised at its fixed point for one step h.

    Attributes
    ----------
    h : float
        Communication step (s).
    names : tuple of str
        Reduced state names.
    x : ndarray
        Fixed point of the reduced map (the trim at h).
    residual : float
        max |F_h(x) - x| (SI units).
    newton_iterations : int
    A, B, C, D : ndarray
        Jacobian in the state, in the moment disturbance dM (N.m), output z.
    sys : control.StateSpace
        ``control.ss(A, B, C, D, dt=h)``.
    eigenvalues : ndarray
        ``control.poles(sys)``.
    rho : float
        Spectral radius.
    """

    h: float
    names: tuple
    x: np.ndarray
    residual: float
    newton_iterations: int
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    sys: object
    eigenvalues: np.ndarray
    rho: float

    @property
    def dominant(self):
        """The eigenvalue of largest modulus (complex)."""
        return complex(self.eigenvalues[int(np.argmax(np.abs(self.eigenvalues)))])


def map_jacobian(fmap, x, step=DIFF_STEP):
    """Central-difference Jacobian of the reduced map and its column in dM.

    Parameters
    ----------
    fmap : OneStepMap
    x : array
        Reduced state.
    step : float
        The step of x_j is ``step * max(1, |x_j|)``; that of dM ``step * max(1, |M_held|)``
        (``step`` N.m for the paper law).

    Returns
    -------
    (A, B) : tuple of ndarray
        n x n and n x 1.
    """
    x = np.asarray(x, dtype=float)
    n = x.size
    A = np.zeros((n, n))
    for j in range(n):
        d = step * max(1.0, abs(x[j]))
        xp, xm = x.copy(), x.copy()
        xp[j] += d
        xm[j] -= d
        A[:, j] = (fmap(xp) - fmap(xm)) / (2.0 * d)
    m_ref = abs(x[fmap.names.index("M_held")]) if "M_held" in fmap.names else 0.0
    d = step * max(1.0, m_ref)
    B = ((fmap(x, d) - fmap(x, -d)) / (2.0 * d)).reshape(n, 1)
    return A, B


def _newton(fmap, x, tol=NEWTON_TOL, max_iter=12):
    """Fixed point of the reduced map by Newton steps on (J - I) from ``x``; returns (x, residual, iterations)."""
    x = np.asarray(x, dtype=float).copy()
    r = fmap(x) - x
    res = float(np.max(np.abs(r)))
    it = 0
    while res >= tol and it < max_iter:
        A, _ = map_jacobian(fmap, x)
        try:
            dx = np.linalg.solve(A - np.eye(x.size), -r)
        except np.linalg.LinAlgError:
            break
        xn = x + dx
        rn = fmap(xn) - xn
        resn = float(np.max(np.abs(rn)))
        it += 1
        if not resn < res:
            break
        x, r, res = xn, rn, resn
    return x, res, it


def map_trim(scenario, h, t_trim=TRIM_TIME_S):
    """The trim of the loop at step h: a run from the path at u_d, then Newton on the reduced map.

    Parameters
    ----------
    scenario : harness.scenario.Scenario
        Usually :func:`straight_scenario` of a scenario.
    h : float
        Communication step (s) of the run and of the map.
    t_trim : float
        Simulated time of the run (s).

    Returns
    -------
    dict
        ``x`` (reduced fixed point), ``names``, ``h_s``, ``t_trim_s``,
        ``run_residual`` (max |F_h(x) - x| at the end of the run: how steady
        it was), ``residual`` (after the polish), ``newton_iterations``.

    Raises
    ------
    StabilityError
        When the run breaks down or the polish misses :data:`NEWTON_TOL`.
    """
    fmap = OneStepMap(scenario, h)
    plant, ctrl = fmap.plant, fmap.ctrl
    try:
        ctrl.evaluate(tuple(plant.outputs[i] for i in fmap._pick))
        for _ in range(int(round(t_trim / h))):
            c = ctrl.outputs()
            plant.step(*(c[i] for i in fmap._cmd[:2]), h, *(c[i] for i in fmap._cmd[2:]))
            ctrl.advance(h)
            ctrl.evaluate(tuple(plant.outputs[i] for i in fmap._pick))
        x0 = fmap.reduce(fmap.read())
        run_res = float(np.max(np.abs(fmap(x0) - x0)))
    except (ArithmeticError, ValueError) as exc:
        raise StabilityError(f"{scenario.name}: the trim run at h = {h:g} s broke down: {exc}") from exc
    if not math.isfinite(run_res):
        raise StabilityError(f"{scenario.name}: the trim run at h = {h:g} s did not stay finite")
    x, res, it = _newton(fmap, x0)
    if not res < NEWTON_TOL:
        raise StabilityError(f"{scenario.name}: no fixed point of the one-step map at h = {h:g} s "
                             f"(residual {res:.3g} after the run's {run_res:.3g})")
    return {"x": x, "names": fmap.names, "h_s": float(h), "t_trim_s": float(t_trim), "run_residual": run_res,
            "residual": res, "newton_iterations": it}


def linearize_map(scenario, h, guess=None, t_trim=TRIM_TIME_S):
    """The one-step map at step h linearised at its own fixed point, as a discrete python-control system.

    Parameters
    ----------
    scenario : harness.scenario.Scenario
        Usually :func:`straight_scenario` of a scenario.
    h : float
        Communication step (s).
    guess : array, optional
        Starting point of the Newton search for the fixed point (reduced
        state, e.g. the fixed point at a nearby h); default: :func:`map_trim` at h.
    t_trim : float
        Simulated time of the trim run when ``guess`` is None (s).

    Returns
    -------
    MapLinearisation

    Raises
    ------
    StabilityError
        When no fixed point is found.
    """
    fmap = OneStepMap(scenario, h)
    if guess is None:
        tr = map_trim(scenario, h, t_trim)
        x, res, it = tr["x"], tr["residual"], tr["newton_iterations"]
    else:
        x, res, it = _newton(fmap, guess)
        if not res < NEWTON_TOL:
            raise StabilityError(f"{scenario.name}: no fixed point of the one-step map at h = {h:g} s "
                                 f"(residual {res:.3g})")
    A, B = map_jacobian(fmap, x)
    n = x.size
    C = np.zeros((1, n))
    C[0, fmap.names.index("z")] = 1.0
    D = np.zeros((1, 1))
    sys = ct.ss(A, B, C, D, dt=float(h), states=list(fmap.names), inputs=["dM"], outputs=["z"],
                name="one_step_map")
    ev = np.asarray(ct.poles(sys))
    return MapLinearisation(float(h), fmap.names, x, res, it, A, B, C, D, sys, ev, float(np.max(np.abs(ev))))


def unsaturated_margins(scenario, lin):
    """How far the trim of ``lin`` is from every limit whose clamp would make the map non-smooth.

    Parameters
    ----------
    scenario : harness.scenario.Scenario
        The scenario of ``lin`` (:func:`straight_scenario`).
    lin : MapLinearisation

    Returns
    -------
    dict
        Relative margins (1 - |value| / limit) of the thrust commands
        (thrusters) or of X, M (rate-limited force actuators), of q_c / q_max
        and r_c / q_dot_max (sampled design); ``allocation_exact``: the
        allocation gives the demanded X, M; ``unsaturated``: that and every
        margin > 0.
    """
    fmap = OneStepMap(scenario, lin.h)
    fmap.load(fmap.expand(lin.x))
    out = fmap.ctrl.evaluate(tuple(fmap.plant.outputs[i] for i in fmap._pick))
    pp, cp = scenario.plant, scenario.controller
    m = {}
    if fmap.thrusters:
        for name, t in (("T1", fmap.ctrl.thrusts[0]), ("T2", fmap.ctrl.thrusts[1])):
            m[f"{name}_command"] = 1.0 - (t / pp.T_fwd_max if t >= 0 else -t / pp.T_rev_max)
    elif fmap.applied_state:
        m["X_applied"] = 1.0 - abs(out.X) / pp.X_max
        m["M_applied"] = 1.0 - abs(out.M) / pp.M_max
    exact = True
    if fmap.sampled:
        q_c, r_c = fmap.ctrl.design.f[0], fmap.ctrl.design.f[1]
        m["q_c"] = 1.0 - abs(q_c) / cp.q_max
        m["r_c"] = 1.0 - abs(r_c) / cp.q_dot_max
        exact = out.X_a == out.X and out.M_a == out.M
    m = {k: float(v) for k, v in m.items()}
    m["allocation_exact"] = bool(exact)
    m["unsaturated"] = bool(exact and all(v > 0.0 for k, v in m.items() if k != "allocation_exact"))
    return m


def _ev_list(ev):
    return [[float(v.real), float(v.imag)] for v in sorted(ev, key=lambda v: (-abs(v), v.imag))]


def linear_step_limit(scenario, h_lo=STEP_RANGE_S[0], h_hi=STEP_RANGE_S[1], n_scan=SCAN_POINTS, rtol=LIMIT_RTOL,
                      t_trim=TRIM_TIME_S, h_trim=None):
    """The largest step h at which the linearised one-step map is stable (rho < 1), by scan and bisection.

    A log scan of ``n_scan`` steps over [h_lo, h_hi] (each with its own fixed
    point, by continuation from the trim at ``h_trim``) locates the first h
    with rho >= 1 and tells whether rho crosses 1 once on the scan
    (``single_crossing``: stable at every scanned step below, unstable at every
    one above); bisection then narrows [last stable, first unstable] to
    ``rtol``.

    Parameters
    ----------
    scenario : harness.scenario.Scenario
        The scenario (its plant and gains); flown on the straight line by
        :func:`straight_scenario`.
    h_lo, h_hi : float
        Scanned range of h (s).
    n_scan : int
        Points of the log scan.
    rtol : float
        Relative width of the final bracket.
    t_trim : float
        Simulated time of the trim run (s).
    h_trim : float, optional
        Step of the trim run (default: the scenario's own step).

    Returns
    -------
    dict
        ``limit_s`` (largest h found stable; None when unstable at h_lo),
        ``first_unstable_s`` (None when stable up to h_hi), ``rho_at_limit``,
        ``rho_past_limit``, ``status`` ("found", "stable up to h_hi",
        "unstable at h_lo"), ``scan`` ({"h_s", "rho"} per point),
        ``single_crossing``, ``crossings`` (h pairs where the scan crosses
        rho = 1), the trim, the eigenvalues at the limit and at the
        scenario's step, the conventions (``method``) and ``wall_s``.
    """
    t0 = time.perf_counter()
    scn = straight_scenario(scenario)
    h_trim = scenario.step_s if h_trim is None else float(h_trim)
    try:
        tr = map_trim(scn, h_trim, t_trim)
    except StabilityError:                        # the loop is unstable at h_trim: trim at the smallest step
        h_trim = float(h_lo)
        tr = map_trim(scn, h_trim, t_trim)
    grid = np.geomspace(h_lo, h_hi, n_scan)

    def lin_at(h, guess):
        return linearize_map(scn, h, guess=guess)

    scan, lins = [], []
    guess = tr["x"]
    for h in grid:                                # continuation: each fixed point from the previous one
        lin = lin_at(h, guess)
        guess = lin.x
        lins.append(lin)
        scan.append({"h_s": float(h), "rho": lin.rho, "residual": lin.residual,
                     "trim_shift": float(np.max(np.abs(lin.x - tr["x"])))})
    rho = np.array([p["rho"] for p in scan])
    stable = rho < 1.0
    crossings = [[float(grid[i]), float(grid[i + 1])] for i in range(n_scan - 1) if stable[i] != stable[i + 1]]
    k = next((i for i in range(n_scan) if not stable[i]), None)
    single = bool(k is None or (np.all(stable[:k]) and not np.any(stable[k:])))
    lin_lo = lin_hi = None
    if k is None:
        status, lo, hi = "stable up to h_hi", float(grid[-1]), None
        lin_lo = lins[-1]
    elif k == 0:
        status, lo, hi = "unstable at h_lo", None, float(grid[0])
        lin_hi = lins[0]
    else:
        status = "found"
        lo, hi = float(grid[k - 1]), float(grid[k])
        lin_lo, lin_hi = lins[k - 1], lins[k]
        while hi - lo > rtol * hi:
            mid = math.sqrt(lo * hi)
            lin = lin_at(mid, lin_lo.x)
            if lin.rho < 1.0:
                lo, lin_lo = mid, lin
            else:
                hi, lin_hi = mid, lin
    lin_s = linearize_map(scn, scenario.step_s, guess=tr["x"]) if scenario.step_s else None
    pp = scn.plant
    margins = unsaturated_margins(scn, lin_lo if lin_lo is not None else lins[0])
    return {
        "design": scenario.controller.design, "master": "gauss-seidel",
        "limit_s": lo if status != "unstable at h_lo" else None,
        "first_unstable_s": hi, "status": status,
        "rho_at_limit": lin_lo.rho if lin_lo is not None else None,
        "rho_past_limit": lin_hi.rho if lin_hi is not None else None,
        "rtol": rtol, "h_range_s": [float(h_lo), float(h_hi)],
        "scan": scan, "single_crossing": single, "crossings": crossings,
        "eigenvalues_at_limit": _ev_list(lin_lo.eigenvalues) if lin_lo is not None else None,
        "eigenvalues_past_limit": _ev_list(lin_hi.eigenvalues) if lin_hi is not None else None,
        "scenario_step_s": scenario.step_s,
        "rho_at_scenario_step": lin_s.rho if lin_s is not None else None,
        "eigenvalues_at_scenario_step": _ev_list(lin_s.eigenvalues) if lin_s is not None else None,
        "states": list(tr["names"]),
        "dominant_at_scenario_step": ([float(lin_s.dominant.real), float(lin_s.dominant.imag)]
                                      if lin_s is not None else None),
        "trim": {"h_s": tr["h_s"], "t_trim_s": tr["t_trim_s"], "run_residual": tr["run_residual"],
                 "residual": tr["residual"], "state": dict(zip(tr["names"], (float(v) for v in tr["x"]))),
                 "max_trim_shift_over_scan": float(max(p["trim_shift"] for p in scan))},
        "saturation_margins_at_limit": margins,
        "promise": SAMPLED_DESIGN_PROMISE if scenario.controller.design == "sampled" else PAPER_MAP_PROMISE,
        "method": {
            "map": "one Gauss-Seidel macro step of harness.engines.sampled.run_sampled's loop (Vehicle.step with the held "
                   "commands, DiscreteController.advance, evaluate at the new outputs): the FMUs' computation",
            "state": "plant state, thrusts (thrusters) or applied X, M (rate-limited force actuators), s and the "
                     "sampled design's q_c, r_c, xi_e, xi_1, xi_2, held X, M and s_rate",
            "translation": f"x and s shifted together leave the map invariant: reduced coordinates x - s in place "
                           f"of x, s dropped (put back at s = {S_REF:g} m before each step)",
            "operating_point": f"horizontal straight path, vehicle started on it at u_d, {t_trim:g} s run at "
                               f"h = {h_trim:g} s, then Newton on the reduced map at each h (continuation) to "
                               f"max |F(x) - x| < {NEWTON_TOL:g}",
            "adaptation": "frozen at the true plant values (adapt = false), as in the paper-law linear analysis",
            "environment": f"noise and current drift off; the mean current V_c = {pp.V_c:g} m/s at "
                           f"theta_c = {pp.theta_c:g} rad kept",
            "jacobian": f"central differences, step {DIFF_STEP:g} x max(1, |x_j|); control.ss(A, B, C, D, dt=h), "
                        "input a moment disturbance dM at the plant (thrusts +-dM/(2 d)), output z; "
                        "control.poles gives the eigenvalues",
            "search": f"log scan of {n_scan} steps over [{h_lo:g}, {h_hi:g}] s, then bisection to {rtol:g} relative",
        },
        "wall_s": time.perf_counter() - t0,
    }
