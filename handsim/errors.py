"""Exceptions raised by handsim. Every user mistake ends as one of these, shown as one line."""

from __future__ import annotations

import signal

__all__ = ["HandsimError", "ScenarioError", "SimulationError", "OutputError", "OutputExistsError", "Interrupted",
           "EXIT_INTERRUPTED"]

#: Exit codes of a run stopped by a signal (the shell's 128 + signal number).
EXIT_INTERRUPTED = {signal.SIGINT: 130, signal.SIGTERM: 143}


class HandsimError(Exception):
    """Base class of handsim errors; the CLI prints the message and exits with ``exit_code``."""

    exit_code = 2


class ScenarioError(HandsimError, ValueError):
    """A scenario file is missing, malformed or asks for something impossible."""


class OutputError(HandsimError):
    """The output directory cannot hold a run's results (not creatable, not a directory, read-only)."""


class OutputExistsError(OutputError):
    """The output directory exists and ``--force`` was not given."""


class SimulationError(HandsimError):
    """The physics diverged or warned during a run."""

    exit_code = 1


class Interrupted(Exception):
    """A SIGINT or SIGTERM arrived; the run stops at the next safe point."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum
