"""What every engine returns: one result type and the one table of result columns.

The three engines, the FMU co-simulation (:func:`harness.engines.cosim.run_cosim`),
its plain-Python twin (:func:`harness.engines.sampled.run_sampled`) and the monolithic
reference (:func:`harness.engines.monolithic.simulate_monolithic`), return a
:class:`RunResult`; ``auvbf simulate``, compare, sweep, the benchmarks and the
docs scripts read it the same way whatever the engine.
"""
import dataclasses

import numpy as np

from fmu_controller import ports as controller_ports
from fmu_plant import ports as plant_ports

__all__ = ["EngineError", "RunResult", "RESULT_COLUMNS", "ENGINES"]


class EngineError(ValueError):
    """A run the chosen engine cannot represent; the message names the parameter, its value and the way out."""

#: Columns of every results table (co-simulation, sampled loop and CSV files): time, then every
#: plant output and every controller output, in their port tables' order.
RESULT_COLUMNS = ("time",) + plant_ports.OUTPUTS + controller_ports.OUTPUTS

#: ``RunResult.engine`` of each engine.
ENGINES = ("fmu", "sampled", "monolithic")


@dataclasses.dataclass
class RunResult:
    """Outcome of one run of any engine.

    ``columns`` maps a column name to a numpy array, one entry per recorded
    instant, in the table's order: :data:`RESULT_COLUMNS` for the
    co-simulation engines ("fmu", "sampled"); for "monolithic" the
    RESULT_COLUMNS it has (time, the plant states, every controller output)
    and then ``V3``.  On failure the co-simulation keeps every row up to the
    last good step (none when instantiation or initialization failed); the
    sampled loop keeps its full length, NaN after the failing step.
    """

    columns: dict
    #: "ok", "failed" or "collision" (the FMU engine stops at the first step at or below the seabed: EQUATIONS 24.6).
    status: str = "ok"
    #: "" when ok, else one line: what stopped the run and when.
    reason: str = ""
    #: "" when ok, else where the run stopped: "instantiation", "initialization" or "stepping"
    #: (co-simulation engines; docs/RELIABILITY.md), "integration" (monolithic).
    phase: str = ""
    #: Macro steps completed (co-simulation engines); output intervals (monolithic).
    steps: int = 0
    #: Communication step h (s); None for the monolithic engine.
    step_s: float | None = None
    #: Time reached (s): that of the last good row.
    t_end: float = 0.0
    #: Master order ("gauss-seidel", "jacobi"); None for the monolithic engine.
    master: str | None = None
    #: One of :data:`ENGINES`.
    engine: str = ""
    #: Wall time of the run (s): instantiation to release (fmu), the loop (sampled), solve_ivp (monolithic).
    wall_s: float = 0.0
    #: The FMUs' log messages ``(instance, status, message)`` (fmu engine; else empty).
    log: list = dataclasses.field(default_factory=list)
    #: Right-hand-side evaluations (monolithic engine; else None).
    nfev: int | None = None
    #: State samples, shape (n_states, len(t)) (monolithic engine: ``solve_ivp``'s ``y``; else None).
    y: np.ndarray | None = None
    #: True when the run was stopped by Ctrl-C (its rows up to then are kept; the command line exits 130).
    interrupted: bool = False

    @property
    def t(self):
        """The time column."""
        return self.columns["time"]

    @property
    def ok(self):
        return self.status == "ok"
