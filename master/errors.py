"""The exceptions a co-simulation run ends with (raised by master.cosim, caught by the CLIs),
and the common base of the input errors that list their problems."""

from __future__ import annotations

import signal
from typing import List, Optional


class ProblemsError(Exception):
    """Invalid input; ``problems``: one line per problem naming the field and the value (the
    message joins them).  The base of the input errors of the sweep, guarantee and tuning
    options (SweepError, LimitsError, CasesError, SpaceError)."""

    def __init__(self, problems: List[str]):
        super().__init__("\n".join(problems))
        self.problems = problems


class SimulationError(Exception):
    """A run failed; the message (one line) names the component, the FMI call or variable, the
    status and the time.  ``partial``: the Result up to the last communication point reached
    (every value finite), None if none was reached."""

    partial = None


class Interrupted(KeyboardInterrupt):
    """The run was stopped by a signal (SIGINT, SIGTERM, SIGHUP) at a communication point, or
    while an isolated component was in a call.  ``message``: what stopped (the exception's
    text); ``signum``: the signal; ``partial``: as for SimulationError."""

    partial = None

    def __init__(self, message: str, signum: int = signal.SIGINT):
        super().__init__(message)
        self.signum = signum


class StopRequested(Exception):
    """Raised inside a wait for an isolated component when a signal asked the run to stop;
    the step loop turns it into :class:`Interrupted` with the rows so far.  ``signum``: the
    signal; ``doing``: what the component was doing (its call in flight), or None."""

    def __init__(self, signum: int, doing: Optional[str] = None):
        super().__init__(signal_name(signum))
        self.signum, self.doing = signum, doing


def signal_name(signum: int) -> str:
    """The name of the signal ``signum``: SIGINT, SIGTERM, ... (or "signal N")."""
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"
