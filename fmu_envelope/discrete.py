"""The safety envelope as a sampled-data system (the controllers' semantics, docs/EQUATIONS.md 7 and 24.1).

One evaluation per communication step at the newest inputs; the commands are held over the step; the internal
state (latches and timers, :class:`fmu_envelope.law.State`) is advanced with the evaluation that produced the held
commands.  The exact computation the FMU performs, usable without FMI.
"""
from fmu_envelope import law

__all__ = ["DiscreteEnvelope"]


class DiscreteEnvelope:
    """The envelope's state and its two operations (``evaluate`` at the inputs, ``advance`` over a step).

    Parameters
    ----------
    cp : fmu_envelope.params.EnvelopeParams
        Checked parameters.
    """

    def __init__(self, cp):
        self.cp = cp
        self.state = law.initial_state()
        self.last = None

    def evaluate(self, meas):
        """The envelope at the inputs (fmu_envelope.ports.INPUTS order) with the state held."""
        self.last = law.evaluate(meas, self.state, self.cp)
        return self.last

    def outputs(self):
        """The output values in port order (fmu_envelope.ports.OUTPUTS)."""
        return tuple(self.last[:11])

    def snapshot(self):
        return self.state

    def rollback(self, snap):
        self.state = snap

    def advance(self, h):
        """Latch the last evaluation's trips and move the timers on by h (s) (EQUATIONS 24.2)."""
        self.state = law.advance(self.state, self.last, h, self.cp)
