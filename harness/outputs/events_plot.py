"""The mission figure of a run: altitude and depth against time, the mission phase, and every event
(docs/EQUATIONS.md 24.6): ``mission.png``.

Drawn by ``auvbf simulate`` when the run has events (harness.engines.status.events) or a ``phase`` column (the
bottom follower's mission phase, EQUATIONS 23.1).  Top: the true altitude (and the altimeter's valid readings) with
the target and half the target; middle: the depth; bottom: the phase (0 descend, 1 acquire, 2 follow, 3 ascend,
4 surface) and the envelope's state.  Each event is a vertical line across all three, labelled with its name.
Matplotlib's Agg backend; the figure is closed before returning.
"""
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from harness.engines.status import column  # noqa: E402

__all__ = ["plot_mission", "MISSION_FIGURE", "PHASES"]

MISSION_FIGURE = "mission.png"
#: The bottom follower's phases (docs/EQUATIONS.md 23.1).
PHASES = ("descend", "acquire", "follow", "ascend", "surface")


def plot_mission(columns, events, out_path, title="", target=None):
    """Write the mission figure of a run to ``out_path``; return the path."""
    out_path = pathlib.Path(out_path)
    t = np.asarray(columns["time"], dtype=float)
    fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True, gridspec_kw={"height_ratios": (3, 2, 1.4)})
    try:
        ax = axes[0]
        a = column(columns, "altitude_true")
        if a is not None:
            ax.plot(t, a, lw=1.0, label="true altitude")
        m, v = column(columns, "altitude"), column(columns, "altitude_valid")
        if m is not None and v is not None:
            ok = np.asarray(v, dtype=float) > 0.5
            ax.plot(t[ok], np.asarray(m, dtype=float)[ok], ".", ms=1.0, alpha=0.4, label="altimeter (valid)")
        if target is not None:
            ax.axhline(target, color="0.3", ls="--", lw=0.8, label=f"target {target:g} m")
            ax.axhline(0.5 * target, color="tab:orange", ls=":", lw=0.8, label=f"half the target {0.5 * target:g} m")
        ax.axhline(0.0, color="k", lw=1.0)
        ax.set_ylabel("altitude (m)")
        ax.legend(loc="lower left", fontsize=8)
        z = column(columns, "z_true")
        z = column(columns, "z") if z is None else z
        axes[1].plot(t, z, lw=1.0, color="tab:green")
        axes[1].invert_yaxis()
        axes[1].set_ylabel("depth z (m)")
        ax = axes[2]
        ph = columns.get("phase")
        if ph is not None:
            ax.step(t, ph, where="post", lw=1.0, label="phase")
            ax.set_yticks(range(len(PHASES)), PHASES, fontsize=7)
        act = columns.get("envelope_active", columns.get("envelope.envelope_active"))
        if act is not None:
            ax.fill_between(t, 0, np.asarray(act, dtype=float) * (len(PHASES) - 1), step="post", alpha=0.2,
                            color="tab:red", label="envelope flying")
        if ph is None and act is None:
            ax.text(0.5, 0.5, "no phase column (the bottom follower's mission phases are off)", ha="center",
                    va="center", transform=ax.transAxes, fontsize=8)
        ax.set_xlabel("t (s)")
        if ph is not None or act is not None:
            ax.legend(loc="upper right", fontsize=8)
        for e in events:
            for a_ in axes:
                a_.axvline(e["time_s"], color="tab:red" if e["event"] == "collision" else "tab:purple", lw=0.8,
                           alpha=0.7)
            axes[0].annotate(e["event"], (e["time_s"], 1.0), xycoords=("data", "axes fraction"), rotation=90,
                             va="top", ha="right", fontsize=7)
        fig.suptitle(f"{title}: altitude, depth, phase and events" if title else "altitude, depth, phase and events")
        fig.tight_layout()
        fig.savefig(out_path, dpi=110)
    finally:
        plt.close(fig)
    return out_path
