"""Standard manoeuvres of the 6-DOF plant: turning circle, zig-zag, top speed (standard library only).

docs/EQUATIONS.md 17.12.  Each starts the plant in its Newton trim at the given propeller rate
(:func:`fmu_6dof.trim.trim`, mode ``cruise``: straight level flight relative to still water), holds
the depth with a plain stern-plane PD (the pitch commanded from the depth error, as any depth
autopilot does; no heading control), and steps :class:`fmu_6dof.vehicle.Vehicle` at 20 Hz:

* :func:`turning_circle`: the rudder stepped to ``delta_r`` (deg, Prestero's sign: positive turns
  to port) and held; the steady turning diameter 2 U / |r| over the last quarter of the run and
  the track's own extent over the last full turn, the speed, drift angle and heel there;
* :func:`zigzag`: the 10/10 manoeuvre (ITTC): the rudder to +delta, reversed each time the heading
  has changed by the check angle; the overshoot angles (how far the heading goes past the check
  angle after each reversal) and the time between the reversals;
* :func:`top_speed`: straight at the largest rate ``n_max``; the steady speed.

Used by tests/core/test_manoeuvres.py and docs/manoeuvres.py (which writes docs/manoeuvres.md).
"""
import dataclasses
import math

from .params import SixDofParams
from .ports import OUTPUTS
from .trim import trim
from .vehicle import Vehicle

__all__ = ["start", "turning_circle", "zigzag", "top_speed", "DEPTH", "STEP"]

#: Depth of the manoeuvres (m) and the communication step (s, 20 Hz as the shipped 6-DOF scenarios).
DEPTH = 40.0
STEP = 0.05
_I = {name: i for i, name in enumerate(OUTPUTS)}


def start(n=25.0, **params):
    """``(params, trim)``: remus100 with fins in its straight level trim at propeller rate n (rev/s) and 40 m.

    Extra keyword arguments are :class:`~fmu_6dof.params.SixDofParams` fields (e.g. ``Y_vv_scale``).
    The trim's pitch and roll, sway and heave, fins and rate are the initial state, so the run
    starts in equilibrium (section 17.9).
    """
    base = dict(vehicle="remus100", bottom="", z0=DEPTH)
    base.update(params)
    p = SixDofParams(**base)
    t = trim(p, u=1.5, n=n, mode="cruise")
    p = dataclasses.replace(p, u0=t["u"], v0=t["v"], w0=t["w"], theta0=-t["theta"], phi0=t["phi"],
                            n0=t["n"], delta_s0=t["delta_s"], delta_r0=t["delta_r"])
    return p, t


class _DepthHold:
    """Stern-plane PD on the pitch, the pitch commanded from the depth error (NED; Prestero's delta_s sign).

    theta_d = -clamp(k_z (z_d - z), +-theta_max); delta_s = ds_trim + K_p (theta - theta_d) + K_d q.
    A vehicle above its depth pitches nose down (positive delta_s lifts the tail).
    """

    def __init__(self, z_d, ds_trim, k_z=0.2, theta_max=math.radians(20.0), k_p=2.0, k_d=1.0):
        self.z_d, self.ds_trim, self.k_z, self.theta_max, self.k_p, self.k_d = z_d, ds_trim, k_z, theta_max, k_p, k_d

    def __call__(self, z, theta_ned, q_ned):
        e = self.k_z * (self.z_d - z)
        theta_d = -max(-self.theta_max, min(self.theta_max, e))
        return self.ds_trim + self.k_p * (theta_ned - theta_d) + self.k_d * q_ned


def _run(p, t_trim, t_end, rudder):
    """Step the plant; ``rudder(t, out)`` gives the rudder command (rad). Returns the list of output rows."""
    veh = Vehicle(p)
    hold = _DepthHold(p.z0, t_trim["delta_s"])
    out = veh.outputs
    rows = [(0.0,) + tuple(out)]
    n = t_trim["n"]
    t = 0.0
    for _ in range(int(round(t_end / STEP))):
        ds = hold(out[_I["z"]], -out[_I["theta"]], -out[_I["q"]])
        dr = rudder(t, out)
        out = veh.step((0.0, 0.0, 0.0, 0.0, ds, n, dr), STEP)
        t += STEP
        rows.append((t,) + tuple(out))
    return rows


def _col(rows, name):
    k = _I[name] + 1
    return [r[k] for r in rows]


def turning_circle(delta_r_deg, n=25.0, t_end=200.0, t_rudder=5.0, **params):
    """Steady turn at a held rudder angle (deg, positive: to port). Returns a dict of figures (SI, deg).

    ``diameter_m`` = 2 U / |r| averaged over the last quarter (U the speed over ground, no current);
    ``track_diameter_m`` the larger extent of the track (north or east) over the last full turn (None if
    the run holds less than one); ``u``, ``drift_deg`` = atan2(v, u), ``heel_deg``, ``r`` over the last
    quarter; ``spin`` True when |r| exceeds 1 rad/s anywhere (the hull's departure).
    """
    p, tr = start(n, **params)
    d = math.radians(delta_r_deg)
    rows = _run(p, tr, t_end, lambda t, out: tr["delta_r"] if t < t_rudder else d)
    k0 = int(len(rows) * 0.75)
    last = rows[k0:]
    u, v, r = (_col(last, c) for c in ("u", "v", "r"))
    U = [math.hypot(a, b) for a, b in zip(u, v)]
    rm = sum(r) / len(r)
    out = {"delta_r_deg": delta_r_deg, "u": sum(u) / len(u), "U": sum(U) / len(U), "r": rm,
           "diameter_m": 2.0 * (sum(U) / len(U)) / abs(rm) if rm != 0.0 else math.inf,
           "drift_deg": math.degrees(sum(math.atan2(b, a) for a, b in zip(u, v)) / len(u)),
           "heel_deg": math.degrees(sum(_col(last, "phi")) / len(last)),
           "z_range_m": max(_col(rows, "z")) - min(_col(rows, "z")),
           "spin": max(abs(x) for x in _col(rows, "r")) > 1.0,
           "direction": "port" if rm < 0.0 else "starboard"}
    period = 2.0 * math.pi / abs(rm) if rm != 0.0 else math.inf
    k1 = len(rows) - int(round(period / STEP)) - 1
    if k1 > len(rows) // 4:
        xs, ys = _col(rows[k1:], "x"), _col(rows[k1:], "y")
        out["track_diameter_m"] = max(max(xs) - min(xs), max(ys) - min(ys))
    else:
        out["track_diameter_m"] = None
    out["path"] = (_col(rows, "x"), _col(rows, "y"))
    return out


def zigzag(delta_deg=10.0, check_deg=10.0, n=25.0, t_end=80.0, t_start=5.0, **params):
    """The delta/check zig-zag (ITTC; 10/10 by default). Returns overshoots (deg), reversal times (s), the run.

    The rudder goes to +delta (a turn to port: the heading falls) at ``t_start``; each time the heading
    change from the initial heading passes -check (then +check, ...) the rudder is reversed.  The
    k-th overshoot is how far the heading goes past the check angle after the k-th reversal.
    """
    p, tr = start(n, **params)
    dr = math.radians(delta_deg)
    chk = math.radians(check_deg)
    state = {"sign": 0, "t_rev": [], "psi0": None}

    def rudder(t, out):
        psi = out[_I["psi"]]
        if state["psi0"] is None:
            state["psi0"] = psi
        if t < t_start:
            return tr["delta_r"]
        dpsi = math.atan2(math.sin(psi - state["psi0"]), math.cos(psi - state["psi0"]))
        if state["sign"] == 0:
            state["sign"] = 1
        elif state["sign"] > 0 and dpsi <= -chk:
            state["sign"] = -1
            state["t_rev"].append(t)
        elif state["sign"] < 0 and dpsi >= chk:
            state["sign"] = 1
            state["t_rev"].append(t)
        return state["sign"] * dr

    rows = _run(p, tr, t_end, rudder)
    psi0 = rows[0][_I["psi"] + 1]
    times = [r[0] for r in rows]
    dpsi = [math.degrees(math.atan2(math.sin(a - psi0), math.cos(a - psi0))) for a in _col(rows, "psi")]
    overshoots = []
    revs = state["t_rev"]
    for k, tk in enumerate(revs):
        t_next = revs[k + 1] if k + 1 < len(revs) else times[-1]
        seg = [a for t, a in zip(times, dpsi) if tk <= t <= t_next]
        if k + 1 >= len(revs) and t_next - tk < (revs[k] - revs[k - 1] if k else 0.0):
            break                                 # the last reversal's swing is not complete
        overshoots.append(-check_deg - min(seg) if k % 2 == 0 else max(seg) - check_deg)
    return {"overshoots_deg": overshoots, "reversals_s": revs, "time": times, "dpsi_deg": dpsi,
            "delta_r_deg": [math.degrees(x) for x in _col(rows, "delta_r_applied")]}


def top_speed(n=None, t_end=150.0, **params):
    """Steady straight speed (m/s) at propeller rate n (rev/s; default the preset's n_max), depth held."""
    p, _ = start(25.0, **params)
    from .model import resolve
    n = resolve(p).n_max if n is None else n
    tr = trim(p, u=1.5, n=n, mode="cruise")
    p = dataclasses.replace(p, u0=tr["u"], v0=tr["v"], w0=tr["w"], theta0=-tr["theta"], phi0=tr["phi"],
                            n0=tr["n"], delta_s0=tr["delta_s"], delta_r0=tr["delta_r"])
    psi0 = Vehicle(p).outputs[_I["psi"]]

    def heading_hold(t, out):        # rudder PD on the heading: the hull is directionally unstable (17.9)
        e = math.atan2(math.sin(out[_I["psi"]] - psi0), math.cos(out[_I["psi"]] - psi0))
        return tr["delta_r"] + 1.0 * e + 0.5 * out[_I["r"]]

    rows = _run(p, tr, t_end, heading_hold)
    u = _col(rows[int(len(rows) * 0.75):], "u")
    return {"n": n, "rpm": 60.0 * n, "u": sum(u) / len(u), "u_trim": tr["u"]}
