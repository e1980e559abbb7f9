"""The master's exceptions, one hierarchy (in the manner of python-control's exception.py)::

    MasterError                 every error the master and the studies raise on purpose
    +-- ProblemsError           invalid input, one line per problem (field and value)
    |   +-- ScenarioError       a scenario (master.scenario)
    |   +-- UsageError          a combination of command-line options
    |   +-- SweepError, LimitsError, CasesError, SpaceError   (the studies' inputs)
    +-- SimulationError         a run failed (master.cosim)
    |   +-- WorkerFailure       an isolated FMU's process failed (master.isolate)
    +-- ArchiveError            an FMU or SSP archive refused (master.archive)
    Interrupted (KeyboardInterrupt)   a run stopped by a signal

``except MasterError`` catches all of them but an interruption."""

from __future__ import annotations

import signal
from typing import List, Optional


class MasterError(Exception):
    """The base of the errors the master and the studies raise on purpose (module docstring)."""


class ProblemsError(MasterError):
    """Invalid input; ``problems``: one line per problem naming the field and the value (the
    message joins them).  The base of the input errors of the sweep, guarantee and tuning
    options (SweepError, LimitsError, CasesError, SpaceError)."""

    def __init__(self, problems: List[str]):
        super().__init__("\n".join(problems))
        self.problems = problems


class UsageError(ProblemsError):
    """An invalid combination of command-line options (the CLIs print it as a usage error,
    exit status 2); ``problem``: one line, or a list of them."""

    def __init__(self, problem):
        super().__init__([problem] if isinstance(problem, str) else list(problem))


class SimulationError(MasterError):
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
