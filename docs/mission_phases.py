"""Mission phases (docs/EQUATIONS.md 23, issue 25 item 2) measured from starts they were not tuned on.

    python docs/mission_phases.py [--out docs/mission_phases] [--quick]

Runs the plain-Python loop (the FMUs' own slave classes, harness.engines.sampled: bit for bit the FMU
co-simulation) of the two shipped mission scenarios:

* ``bottom-measured-6dof-surface`` (REMUS 100 on its fins, the 6-DOF truth plant, heading autopilot), with
  the lateral cross-flow drag of Hall and Anstee (``plant.Y_vv_scale = plant.N_rr_scale = 10``, issue 25's
  emulation of the truth plant's fix) at start headings -90, 0, +90 deg off the track, and without it at 0 deg;
* ``bottom-measured-surface`` (the 160 kg vehicle on its stern thrusters, the 3-DOF plant);

each from the surface (z0 = 1 m, 39 m above the transect), from 20 m above the seabed (z0 = 20 m) and (heading 0)
from 2 m above it (z0 = 38 m), at
start speeds 0, 0.75 and 1.5 m/s (the 3-DOF at 0, 0.5, 1 m/s: its cruise is 1 m/s).  Per run: the status, the
time the bottom is acquired (first phase 2), over the following (phase 2) the least true altitude and the rms
altitude error, the largest |pitch| over the run up to the surface (phase 4: nothing commanded) and over the descent after the
vehicle reached 1 m/s,
the least true altitude over the run, the time of the ascent (phase 3) and of the surface (phase 4).  Writes
``OUT.json`` and ``OUT.md``.
"""
import argparse
import json
import math
import pathlib
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from harness.engines.sampled import run_sampled  # noqa: E402
from harness.scenario import load_scenario  # noqa: E402

DRAG = {"plant": {"Y_vv_scale": 10.0, "N_rr_scale": 10.0}}


def _col(c, name):
    for k in (name, f"plant.{name}", f"controller.{name}"):
        if k in c:
            return np.asarray(c[k], dtype=float)
    return None


def metrics(r, altitude_d):
    """The figures of one run (see the module docstring)."""
    c = r.columns
    t, a, th, ph, u = (_col(c, n) for n in ("time", "altitude_true", "theta", "phase", "u"))
    flown = ph < 4                                   # at the surface (phase 4) nothing is commanded
    out = {"status": r.status, "reason": r.reason, "min_altitude_m": float(np.nanmin(a)),
           "max_abs_pitch_deg": float(np.degrees(np.nanmax(np.abs(th[flown]))))}
    fol = ph == 2
    if fol.any():
        i = int(np.argmax(fol))
        err = a[fol] - altitude_d
        out.update(t_acquire_s=float(t[i]), x_acquire_m=float(_col(c, "x")[i]),
                   min_altitude_following_m=float(np.nanmin(a[fol])),
                   rms_altitude_error_following_m=float(np.sqrt(np.nanmean(err ** 2))),
                   max_abs_altitude_error_following_m=float(np.nanmax(np.abs(err))))
        fast = (np.arange(len(t)) < i) & (np.maximum.accumulate(np.nan_to_num(u)) >= 1.0)
        out["max_abs_pitch_descent_at_speed_deg"] = (float(np.degrees(np.nanmax(np.abs(th[fast]))))
                                                     if fast.any() else None)
    else:
        out.update(t_acquire_s=None, min_altitude_following_m=None, rms_altitude_error_following_m=None)
    for p, key in ((3, "t_ascend_s"), (4, "t_surface_s")):
        out[key] = float(t[int(np.argmax(ph == p))]) if (ph == p).any() else None
    asc = ph == 3
    out["max_abs_pitch_ascent_deg"] = float(np.degrees(np.nanmax(np.abs(th[asc])))) if asc.any() else None
    return out


def cases(quick):
    deg = math.pi / 180.0
    psis = (-90.0, 0.0, 90.0)
    for z0 in (1.0, 20.0):
        for u0 in (0.0, 0.75, 1.5):
            for psi in ((0.0,) if quick else psis):
                yield ("bottom-measured-6dof-surface", "lateral drag x10", z0, psi, u0,
                       {"plant": {**DRAG["plant"], "z0": z0, "psi0": psi * deg, "u0": u0}})
            yield ("bottom-measured-6dof-surface", "plant as shipped", z0, 0.0, u0,
                   {"plant": {"z0": z0, "u0": u0}})
        for u0 in (0.0, 0.5, 1.0):
            yield ("bottom-measured-surface", "3-DOF, thrusters", z0, None, u0, {"plant": {"z0": z0, "u0": u0}})
    for u0 in (0.0, 0.75, 1.5):                      # near the seabed: 2 m above it, below the 8 m altitude
        yield ("bottom-measured-6dof-surface", "lateral drag x10", 38.0, 0.0, u0,
               {"plant": {**DRAG["plant"], "z0": 38.0, "u0": u0}})
    for u0 in (0.0, 0.5, 1.0):
        yield ("bottom-measured-surface", "3-DOF, thrusters", 38.0, None, u0, {"plant": {"z0": 38.0, "u0": u0}})


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "mission_phases"))
    ap.add_argument("--quick", action="store_true", help="heading 0 only")
    args = ap.parse_args(argv)
    rows = []
    for name, plant, z0, psi, u0, tables in cases(args.quick):
        sc = load_scenario(name).replace(tables=tables)
        r = run_sampled(sc, sc.step_s)
        m = metrics(r, sc.controller.altitude_d)
        m.update(scenario=name, plant=plant, z0_m=z0, psi0_deg=psi, u0_m_s=u0,
                 start_altitude_m=float(_col(r.columns, "altitude_true")[0]))
        rows.append(m)
        print(f"{name:30s} {plant:18s} z0={z0:5.1f} psi0={psi} u0={u0:4.2f}: {m['status']} acquire "
              f"{m['t_acquire_s']} s, min alt {m['min_altitude_following_m']}, rms "
              f"{m['rms_altitude_error_following_m']}, max pitch {m['max_abs_pitch_deg']:.1f} deg", flush=True)
    pathlib.Path(args.out + ".json").write_text(json.dumps({"runs": rows}, indent=1) + "\n")
    f = lambda v, d=2: "-" if v is None else f"{v:.{d}f}"   # noqa: E731
    lines = ["# Mission phases from starts they were not tuned on (docs/EQUATIONS.md 23)", "",
             "Written by `python docs/mission_phases.py` (plain-Python loop of the FMUs' slave classes, 20 Hz). "
             "Altitude figures are the true altitude over the following (phase 2), target 8 m; the pitch over "
             "the run up to the surface (phases 0-3) and over the descent once the vehicle has reached 1 m/s.", "",
             "| scenario | plant | z0 (m) | start altitude (m) | psi0 (deg) | u0 (m/s) | status | acquired at (s) "
             "| least altitude following (m) | rms altitude error following (m) | max pitch (deg) "
             "| max pitch at speed, descent (deg) | max pitch ascent (deg) | ascent at (s) | surface at (s) "
             "| least altitude, run (m) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for m in rows:
        psi = "-" if m["psi0_deg"] is None else f"{m['psi0_deg']:+.0f}"
        lines.append(f"| {m['scenario']} | {m['plant']} | {m['z0_m']:.0f} | {m['start_altitude_m']:.1f} | "
                     f"{psi} | {m['u0_m_s']:.2f} | "
                     f"{m['status']} | {f(m['t_acquire_s'], 1)} | {f(m['min_altitude_following_m'])} | "
                     f"{f(m['rms_altitude_error_following_m'], 3)} | {f(m['max_abs_pitch_deg'], 1)} | "
                     f"{f(m.get('max_abs_pitch_descent_at_speed_deg'), 1)} | {f(m['max_abs_pitch_ascent_deg'], 1)} | "
                     f"{f(m['t_ascend_s'], 1)} | {f(m['t_surface_s'], 1)} | {f(m['min_altitude_m'])} |")
    pathlib.Path(args.out + ".md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
