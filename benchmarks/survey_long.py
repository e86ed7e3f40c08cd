"""A 100 km survey mission: step cost and resident memory against the distance flown (issue 21).

    python benchmarks/survey_long.py [--km 100] [--probe-km 1] [--scenario survey-measured]
                                     [--out docs/performance/survey-100km.json] [--figure FILE.png] [--cpu N]

The scenario's vehicle, sensors, autopilots and bottom follower (``survey-measured``: REMUS 100 on the
measured path over the real grid jacksboro.asc) fly a closed survey circuit over and over: the four lines
of the scenario's waypoint file and its turns, then a semicircle from the end of the last line back to the
start of the first (:func:`circuit`), repeated until ``--km`` of track.  The run is the plain loop
(:func:`harness.engines.sampled.run_sampled`: the three FMUs' slave classes in this process, bit for bit the
FMUs), keeping one row per ``--probe-km`` (``record_every``) so that the record itself stays small; at each
kept row a probe notes the wall clock and the process's resident set (VmRSS).  Printed: per chunk of
distance, the cost of a step (us) and the RSS (MB); the ratios of the last chunk's step cost and RSS to the
first's (flat: 1).  Pinned to one CPU.
"""
import json
import math
import pathlib
import sys
import tempfile
import time

import numpy as np

from _common import base_parser, machine, pin_one_core, table, write_json


#: The fraction of u_d the run is planned at (see main); the distance flown is measured (x_along).
ALONG_SPEED_FRACTION = 0.95


def _rss_mb():
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    raise RuntimeError("no VmRSS in /proc/self/status")


def circuit(survey, repeats):
    """Waypoints ((north, east), ...) of ``repeats`` laps of the survey's lines and turns closed by a return turn.

    The survey must have an even number of lines (the last one flown back towards the first line's start);
    the return is a semicircle of radius (across-track width) / 2 in ``ARC_STEP_DEG`` segments, on the side
    away from the lines, from the end of the last line to the start of the first.
    """
    from harness.survey import ARC_STEP_DEG
    lines = survey.survey_lines()
    if len(lines) % 2:
        raise ValueError(f"circuit: {len(lines)} lines; the return turn needs an even number")
    first, last = lines[0], lines[-1]
    lap = list(survey.points[first.first:last.last + 1])           # line 1 start .. last line end
    (n0, e0), (n1, e1) = last.end, first.start
    cn, ce = 0.5 * (n0 + n1), 0.5 * (e0 + e1)
    r = 0.5 * math.hypot(n1 - n0, e1 - e0)
    un, ue = (n0 - cn) / r, (e0 - ce) / r                          # from the centre to the last line's end
    dn, de = math.cos(last.chi), math.sin(last.chi)                # on along the last line: away from the lines
    m = int(math.ceil(180.0 / ARC_STEP_DEG))
    arc = [(cn + r * (math.cos(f) * un + math.sin(f) * dn), ce + r * (math.cos(f) * ue + math.sin(f) * de))
           for f in (math.pi * j / m for j in range(1, m))]
    pts = [survey.points[0]]
    for _ in range(repeats):
        pts.extend(lap)
        pts.extend(arc)
    pts.extend(lap)
    return pts


def _length(pts):
    return sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(pts, pts[1:]))


def main(argv=None):
    ap = base_parser(__doc__.splitlines()[0])
    ap.add_argument("--km", type=float, default=100.0, help="track length to fly (km)")
    ap.add_argument("--probe-km", type=float, default=1.0, help="distance between probes (km)")
    ap.add_argument("--scenario", default="survey-measured")
    ap.add_argument("--figure", default=None, help="PNG of step cost and RSS against distance")
    args = ap.parse_args(argv)
    cpu = pin_one_core(args.cpu)
    from harness.engines.sampled import run_sampled
    from harness.scenario import load_scenario
    from harness.survey import scenario_survey
    sc = load_scenario(args.scenario)
    survey = scenario_survey(sc)
    if survey is None:
        raise SystemExit(f"{args.scenario}: no survey lines in its heading autopilot's waypoints")
    lap = _length(circuit(survey, 1)) - _length(circuit(survey, 0))
    repeats = max(0, int(math.ceil((args.km * 1000.0 - _length(circuit(survey, 0))) / lap)))
    pts = circuit(survey, repeats)
    u = sc.controller.u_d
    h = sc.step_s
    # time for --km of track at 0.95 u_d: along the track the vehicle makes less than u_d through the water
    # (survey-measured: 97.0 km in the 66,667 s of 100 km at u_d, 0.970 u_d); the record says what was flown
    t_end = round(args.km * 1000.0 / (ALONG_SPEED_FRACTION * u) / h) * h
    every = max(1, int(round(args.probe_km * 1000.0 / u / h)))
    with tempfile.TemporaryDirectory() as tmp:
        wp = pathlib.Path(tmp) / "circuit.csv"
        wp.write_text("north_m,east_m\n" + "".join(f"{a:.4f},{b:.4f}\n" for a, b in pts), encoding="utf-8")
        run = sc.replace(tables={"heading": {"waypoints": str(wp)}}, t_end=t_end)
        probes = []

        def probe(done):
            probes.append((done, time.perf_counter(), _rss_mb(), time.process_time()))

        t0, rss0 = time.perf_counter(), _rss_mb()
        probes.append((0, t0, rss0, time.process_time()))
        r = run_sampled(run, h, record_every=every, probe=probe)
    wall = time.perf_counter() - t0
    along = r.columns.get("x_along", r.columns.get("heading.x_along"))
    steps = np.array([p[0] for p in probes])
    clock = np.array([p[1] for p in probes])
    rss = np.array([p[2] for p in probes])
    cpu_clock = np.array([p[3] for p in probes])
    dist_km = np.asarray(along, dtype=float)[:len(probes)] / 1000.0
    # per step over each chunk: the process's CPU time (what the step costs; on a shared machine the wall clock
    # also counts the time other processes had the core) and the wall clock
    us = np.diff(cpu_clock) / np.maximum(np.diff(steps), 1) * 1e6
    us_wall = np.diff(clock) / np.maximum(np.diff(steps), 1) * 1e6
    result = {"scenario": args.scenario, "status": r.status, "reason": r.reason, "km_planned": args.km,
              "km_flown": float(dist_km[-1]), "t_end_s": float(r.t_end), "steps": int(r.steps), "step_s": h,
              "wall_s": wall, "laps": repeats + 1, "waypoints": len(pts), "probe_every_steps": every,
              "distance_km": dist_km.tolist(), "rss_mb": rss.tolist(), "us_per_step_cpu": us.tolist(),
              "us_per_step_wall": us_wall.tolist(),
              "min_altitude_m": float(np.nanmin(r.columns.get("altitude_true"))),
              "machine": machine(cpu)}
    n = len(us)
    k = max(1, n // 10)
    first, last = float(np.median(us[:k])), float(np.median(us[-k:]))
    result["step_cost_ratio_last_to_first"] = last / first
    result["rss_growth_mb_after_first_chunk"] = float(rss[-1] - rss[1]) if len(rss) > 1 else 0.0
    rows = [(f"{dist_km[i + 1]:.1f}", f"{us[i]:.0f}", f"{us_wall[i]:.0f}", f"{rss[i + 1]:.1f}")
            for i in range(0, n, max(1, n // 20))]
    table(f"{args.scenario}: {result['km_flown']:.1f} km in {wall:.0f} s wall ({r.status})",
          ("km flown", "CPU us per step (chunk)", "wall us per step", "RSS MB"), rows)
    print(f"CPU time per step, median of the last {k} chunks / the first {k}: {last:.0f} / {first:.0f} us = "
          f"{last / first:.3f}")
    print(f"RSS: {rss[1]:.1f} MB after the first chunk, {rss[-1]:.1f} MB at the end "
          f"(+{result['rss_growth_mb_after_first_chunk']:.1f} MB)")
    if args.out:
        write_json(args.out, result)
    if args.figure:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True, layout="constrained")
        a1.plot(dist_km[1:], us_wall, lw=0.8, color="0.6", label="wall clock (shared machine)")
        a1.plot(dist_km[1:], us, lw=1.2, label="CPU time of the process")
        a1.legend(fontsize=8, loc="upper right")
        a1.set_ylabel("cost of a 0.05 s step (us)")
        a1.set_ylim(0, 1.3 * float(np.max(us_wall)))
        a1.grid(alpha=0.3)
        a2.plot(dist_km, rss, lw=1.0, color="C1")
        a2.set_ylabel("resident memory (MB)")
        a2.set_ylim(0, 1.3 * float(np.max(rss)))
        a2.set_xlabel("distance flown (km)")
        a2.grid(alpha=0.3)
        fig.suptitle(f"{args.scenario}: {result['km_flown']:.0f} km survey, plain loop, one core "
                     f"(benchmarks/survey_long.py)")
        fig.savefig(args.figure, dpi=110)
    return 0 if r.status == "ok" else 1


if __name__ == "__main__":
    sys.exit(main())
