"""Step cost and resident memory of the measured path against distance flown: old cells trimmed or kept.

    python benchmarks/terrain_cost.py [--km 6] [--out FILE.json] [--cpu N]

docs/EQUATIONS.md 16.12.  The scenario ``bottom-measured`` (3-DOF plant, real thrusters, sampled design,
20 Hz, path = "measured") over a long real bottom: the shipped transect ``jacksboro.csv`` flown out and
back and out again (mirrored, so it is continuous), as many times as ``--km`` needs.  The loop is the
controller FMU's step without FMI: :class:`fmu_plant.vehicle.Vehicle` and
:class:`fmu_controller.discrete.DiscreteController` driven as :func:`harness.engines.sampled.run_sampled`
drives them, plus the per-step ``snapshot()`` the FMU slave takes before each step
(:class:`auvcore.fmi.ControllerSlave`), which copies the terrain state.

Two variants, each in its own child process (so their memory is their own), one after the other, pinned to
the same CPU: ``trimmed`` (the shipped code: cells and knots more than KEEP_BEHIND = 128 m behind the target
dropped) and ``kept`` (KEEP_BEHIND set to infinity: the old behaviour, every cell kept and copied).  For each
km flown: the mean wall time of a step over that km (µs), the process's resident memory at its end (MB,
/proc/self/statm), the cells and knots held.  Printed side by side with the ratios km N / km 1 and
kept / trimmed.  The two variants' paths are the same bit for bit (tests/core/test_terrain_path_fly.py).
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time

from _common import ROOT, base_parser, machine, pin_one_core, table, write_json


def _long_profile(km, path):
    """jacksboro.csv mirrored out and back until it covers km kilometres (a continuous real bottom)."""
    rows = [ln for ln in (ROOT / "harness" / "profiles" / "jacksboro.csv").read_text().splitlines()[1:] if ln]
    pts = [tuple(float(v) for v in ln.split(",")) for ln in rows]
    length = pts[-1][0]
    out, x0, k = [], 0.0, 0
    while x0 <= km * 1000.0 + 100.0:
        seq = pts if k % 2 == 0 else [(length - x, d) for x, d in reversed(pts)]
        out += [(x0 + x, d) for x, d in (seq if k == 0 else seq[1:])]
        x0 += length
        k += 1
    with open(path, "w", encoding="utf-8") as fh:
        fh.write("x_m,depth_m\n" + "".join(f"{x:.3f},{d:.3f}\n" for x, d in out))


def _child(variant, km, profile):
    """Fly km kilometres; print one JSON line per km flown."""
    import fmu_controller.terrain_path as tpm
    from fmu_controller import ports as cports
    from fmu_controller.discrete import DiscreteController
    from fmu_plant import ports as pports
    from fmu_plant.vehicle import Vehicle
    from harness.scenario import load_scenario
    if variant == "kept":
        tpm.KEEP_BEHIND = math.inf
    sc = load_scenario("bottom-measured")
    sc = sc.replace(plant={"bottom": profile}, t_end=km * 1000.0 / 0.9)
    plant, ctrl = Vehicle(sc.plant), DiscreteController(sc.controller)
    pick = [pports.OUTPUTS.index(n) for n in cports.INPUTS]
    iX, iM, iT1, iT2 = [cports.OUTPUTS.index(n) for n in pports.INPUTS]
    y = plant.outputs
    ctrl.evaluate(tuple(y[i] for i in pick))
    c = ctrl.outputs()
    h, page = sc.step_s, os.sysconf("SC_PAGE_SIZE")
    next_km, n_km, t_km = 1, 0, time.perf_counter()
    while next_km <= km:
        ctrl.snapshot()                                    # as the FMU slave, before every step
        y = plant.step(c[iX], c[iM], h, c[iT1], c[iT2])
        ctrl.advance(h)
        ctrl.evaluate(tuple(y[i] for i in pick))
        c = ctrl.outputs()
        n_km += 1
        if y[pports.OUTPUTS.index("x_true")] >= next_km * 1000.0:
            dt = time.perf_counter() - t_km
            with open("/proc/self/statm", encoding="ascii") as fh:
                rss = int(fh.read().split()[1]) * page / 1e6
            tp = ctrl.terrain
            print(json.dumps({"km": next_km, "step_us": 1e6 * dt / n_km, "rss_mb": rss, "cells": len(tp.cells),
                              "knots": len(tp.P), "x": y[0], "z_p": c[cports.OUTPUTS.index("z_p")]}), flush=True)
            next_km, n_km, t_km = next_km + 1, 0, time.perf_counter()


def main(argv=None):
    ap = base_parser(__doc__.splitlines()[0])
    ap.add_argument("--km", type=int, default=6, help="kilometres flown (default 6)")
    ap.add_argument("--child", nargs=3, help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.child:
        _child(a.child[0], int(a.child[1]), a.child[2])
        return 0
    cpu = pin_one_core(a.cpu)
    res = {"machine": machine(), "cpu": cpu, "km": a.km, "runs": {}}
    with tempfile.TemporaryDirectory() as tmp:
        profile = os.path.join(tmp, "long.csv")
        _long_profile(a.km, profile)
        for variant in ("trimmed", "kept"):
            env = dict(os.environ, PYTHONPATH=str(ROOT))
            p = subprocess.run([sys.executable, __file__, "--cpu", str(cpu), "--child", variant, str(a.km), profile],
                               capture_output=True, text=True, env=env, check=True)
            res["runs"][variant] = [json.loads(ln) for ln in p.stdout.splitlines() if ln.startswith("{")]
    tr, kp = res["runs"]["trimmed"], res["runs"]["kept"]
    rows = []
    for a_, b_ in zip(tr, kp):
        rows.append([a_["km"], f"{a_['step_us']:.0f}", f"{a_['step_us'] / tr[0]['step_us']:.2f}", f"{a_['rss_mb']:.1f}",
                     a_["cells"], f"{b_['step_us']:.0f}", f"{b_['step_us'] / kp[0]['step_us']:.2f}",
                     f"{b_['rss_mb']:.1f}", b_["cells"], f"{b_['step_us'] / a_['step_us']:.2f}",
                     "same" if (a_["x"], a_["z_p"]) == (b_["x"], b_["z_p"]) else "DIFFER"])
    table(f"Measured path over {a.km} km of jacksboro.csv mirrored (bottom-measured, 20 Hz, snapshot every step)",
          ["km", "trimmed: step (us)", "/ km 1", "RSS (MB)", "cells", "kept: step (us)", "/ km 1",
                 "RSS (MB)", "cells", "kept / trimmed", "x, z_p"], rows)
    write_json(a.out, res)
    return 0


if __name__ == "__main__":
    sys.exit(main())
