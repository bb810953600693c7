"""Exceptions raised by handsim. Every user mistake ends as one of these, shown as one line."""

from __future__ import annotations

__all__ = ["HandsimError", "ScenarioError", "SimulationError", "OutputExistsError"]


class HandsimError(Exception):
    """Base class of handsim errors; the CLI prints the message and exits with ``exit_code``."""

    exit_code = 2


class ScenarioError(HandsimError, ValueError):
    """A scenario file is missing, malformed or asks for something impossible."""


class OutputExistsError(HandsimError):
    """The output directory exists and ``--force`` was not given."""


class SimulationError(HandsimError):
    """The physics diverged or warned during a run."""

    exit_code = 1
