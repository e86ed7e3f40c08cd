"""Bottom following with the path built from the sensors (path = "measured"): the numbers of docs/measured_results.md.

    python docs/measured_results.py          # writes docs/measured_results.md, .json and docs/figures/measured-*.png

Every run is the plain-Python sampled-data loop (harness.engines.sampled.run_sampled,
the computation of the FMU pair bit for bit) of the scenario ``bottom-measured``
(real thrusters, sampled design, 20 Hz) with the bottom and the sensors changed
as each table says.  "known" is the same vehicle, gains and start with the
controller given the bottom in advance (path = the profile file, altitude_d =
8 m, the same fillets w_s = 2 m, as `auvbf compare --against known`).  Metrics (harness.outputs.metrics): the least
true altitude over the run, and the RMS and largest |true altitude - 8 m| after
the first entry into the 1 m band.
"""
import json
import math
import pathlib
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from harness.outputs.metrics import summarize  # noqa: E402
from harness.engines.sampled import run_sampled  # noqa: E402
from harness.scenario import load_scenario  # noqa: E402

PROFILES = ROOT / "harness" / "profiles"
OUT_MD, OUT_JSON = ROOT / "docs" / "measured_results.md", ROOT / "docs" / "measured_results.json"
FIG = ROOT / "docs" / "figures"
BOTTOMS = ("jacksboro", "slope", "sine", "step", "rough")


def _start(name):
    """Depth of the profile's first sample (m): the vehicle starts 10 m above it."""
    with open(PROFILES / f"{name}.csv", encoding="utf-8") as fh:
        rows = [ln for ln in fh if ln.strip() and not ln.startswith("#")]
    return float(rows[1].split(",")[1])          # the depth of the first sample (rows[0] is the header)


def run(bottom, known=False, plant=None, controller=None, t_end=None, step_s=None):
    sc = load_scenario("bottom-measured")
    f = str(PROFILES / f"{bottom}.csv")
    ctrl = {"path": f} if known else {}
    sc = sc.replace(plant={"bottom": f, "z0": _start(bottom) - 10.0, **(plant or {})},
                    controller={**ctrl, **(controller or {})}, t_end=t_end or sc.t_end)
    r = run_sampled(sc, step_s or sc.step_s)
    m = summarize(r.columns, sc.controller.u_d, sc.controller.altitude_d)
    keep = ("min_altitude_m", "rms_altitude_error_m", "max_abs_altitude_error_m", "max_abs_M")
    out = {"status": r.status, **{k: m.get(k) for k in keep}}
    if "path_mode" in r.columns and not known:
        pm = np.asarray(r.columns["path_mode"])
        out["time_in_mode_s"] = {str(k): float(np.sum(pm == k) * sc.step_s) for k in range(4)}
    return out, r.columns, sc


def _row(label, a, b=None):
    cells = [label, f"{a['min_altitude_m']:.2f}", f"{a['rms_altitude_error_m']:.3f}",
             f"{a['max_abs_altitude_error_m']:.2f}"]
    if b is not None:
        cells += [f"{b['min_altitude_m']:.2f}", f"{b['rms_altitude_error_m']:.3f}", f"{b['max_abs_altitude_error_m']:.2f}"]
    return "| " + " | ".join(cells) + " |"


def main():
    from harness.cli import plant_bottom
    from harness.outputs.plots import plot_measured
    FIG.mkdir(parents=True, exist_ok=True)
    res = {"bottoms": {}, "sounder_range": {}, "noise": {}, "cases": {}}
    md = ["# Bottom following with the path built from the sensors", "",
          "Written by `python docs/measured_results.py` (docs/EQUATIONS.md 16).  Scenario `bottom-measured` "
          "(two stern thrusters |M| <= 22.5 N.m, design sampled, 20 Hz, target altitude 8 m, minimum 1.5 m; "
          "altimeter 5 Hz sigma 0.05 m, forward sounder 5 Hz, 30 deg down, 50 m, sigma 0.1 m), the bottom "
          "changed per row; 'known': the same with the bottom given in advance.  Metrics from the first entry "
          "into the 1 m band around 8 m.", "",
          "## Measured against known bottom", "",
          "| bottom | measured: min alt (m) | rms err (m) | max err (m) | known: min alt (m) | rms err (m) | max err (m) |",
          "|---|---|---|---|---|---|---|"]
    for b in BOTTOMS:
        meas, cols, sc = run(b)
        kn, kcols, _ = run(b, known=True)
        res["bottoms"][b] = {"measured": meas, "known": kn}
        md.append(_row(b, meas, kn))
        if b in ("jacksboro", "step"):
            plot_measured(cols, plant_bottom(sc.plant), FIG / f"measured-{b}.png",
                          f"{b}: path built from the sensors (blue) vs bottom known (green dashed)",
                          8.0, sc.controller.min_altitude, known=kcols)
    md += ["", "## Both designs of the law (jacksboro, real thrusters)", "",
           "| design | h (s) | measured: min alt (m) | rms err (m) | max err (m) | known: min alt (m) | rms err (m) | max err (m) |",
           "|---|---|---|---|---|---|---|---|"]
    res["designs"] = {}
    for design, h in (("sampled", 0.05), ("paper", 0.05), ("paper", 0.0025)):
        m, _, _ = run("jacksboro", controller={"design": design}, step_s=h)
        k, _, _ = run("jacksboro", known=True, controller={"design": design}, step_s=h)
        res["designs"][f"{design}@{h:g}"] = {"measured": m, "known": k}
        md.append("| " + f"{design} | {h:g} " + _row("", m, k)[3:])
    md += ["", "Figures: `docs/figures/measured-jacksboro.png`, `docs/figures/measured-step.png`.", "",
           "## Forward sounder range (jacksboro)", "",
           "At 8 m altitude the 30 deg down-look ray meets a level bottom at 16 m: a shorter range gives no "
           "forward return and the path is built from the altimeter alone (its trend ahead).", "",
           "| sounder max range (m) | min alt (m) | rms err (m) | max err (m) |", "|---|---|---|---|"]
    for rng in (50.0, 20.0, 12.0):
        m, _, _ = run("jacksboro", plant={"sounder_max_range": rng})
        res["sounder_range"][str(rng)] = m
        md.append(_row(f"{rng:g}", m))
    md += ["", "## Sensor noise (jacksboro)", "", "| sigma sounder (m) | sigma altimeter (m) | min alt (m) | rms err (m) | max err (m) |",
           "|---|---|---|---|---|"]
    for sig in (0.0, 0.1, 0.5, 1.0):
        m, _, _ = run("jacksboro", plant={"sigma_sounder": sig, "sigma_altitude": sig / 2})
        res["noise"][str(sig)] = m
        md.append("| " + f"{sig:g} | {sig / 2:g} " + _row("", m)[3:])
    # dropouts and walls: a trench deeper than the sensors reach, then a wall steeper than the climb
    m, cols, sc = run("trench", plant={"altimeter_max_range": 15.0, "sounder_max_range": 15.0}, t_end=390.0)
    res["cases"]["trench"] = m
    plot_measured(cols, plant_bottom(sc.plant), FIG / "measured-trench.png",
                  "trench beyond the 15 m sensor range: hold, safe climb after 5 s, then the wall", 8.0,
                  sc.controller.min_altitude)
    md += ["", "## Dropouts and a wall (trench, sensors' range 15 m)", "",
           f"Least true altitude {m['min_altitude_m']:.2f} m; time per path_mode (s): "
           + ", ".join(f"{k}: {v:.1f}" for k, v in m["time_in_mode_s"].items())
           + ".  Figure: `docs/figures/measured-trench.png`.", ""]
    OUT_JSON.write_text(json.dumps(res, indent=1, sort_keys=True) + "\n")
    OUT_MD.write_text("\n".join(md) + "\n")
    print("\n".join(md))
    bad = [k for k, v in res["bottoms"].items() if v["measured"]["status"] != "ok"]
    return 1 if bad or not all(math.isfinite(v["measured"]["min_altitude_m"]) for v in res["bottoms"].values()) else 0


if __name__ == "__main__":
    sys.exit(main())
