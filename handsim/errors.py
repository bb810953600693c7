"""Exceptions raised by handsim. Every user mistake ends as one of these, shown as one line."""

from __future__ import annotations

import importlib.abc
import signal
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

__all__ = ["HandsimError", "ScenarioError", "SimulationError", "OutputError", "OutputExistsError", "Interrupted",
           "EXIT_INTERRUPTED", "catching_signals", "raising_signals"]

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


@contextmanager
def catching_signals(flag: list[int]) -> Iterator[None]:
    """While inside, SIGINT and SIGTERM are appended to ``flag`` instead of stopping the process:
    a run or sweep checks it at safe points and stops there, keeping what it has done."""

    def handler(signum: int, _frame: object) -> None:
        flag.append(signum)

    previous = {s: signal.signal(s, handler) for s in EXIT_INTERRUPTED}
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


@contextmanager
def raising_signals() -> Iterator[None]:
    """While inside, SIGINT and SIGTERM raise ``Interrupted`` at once, after the handler installed
    before (``catching_signals``' flag) has seen them: for work that writes nothing and has no safe
    point to wait for (imports, planning, a mesh's checks, its stable poses). Raised again on
    leaving if the code inside swallowed it (trimesh's optional imports catch every exception).
    Outside the main thread, where no handler can be installed: nothing changes."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    got: list[int] = []

    def handler(signum: int, frame: Any) -> None:
        got.append(signum)
        before = previous[signal.Signals(signum)]
        if callable(before) and before is not signal.default_int_handler:
            before(signum, frame)
        raise Interrupted(signum)

    class _NextImport(importlib.abc.MetaPathFinder):
        """After a swallowed interrupt, the next import raises it again (the code that swallowed it
        goes on importing: trimesh's modules after an optional one)."""

        def find_spec(self, *args: Any, **kwargs: Any) -> None:
            if got:
                raise Interrupted(got[0])

    # the handlers before, read before any is replaced: a signal arriving while they are
    # replaced finds them all (it used to find ``previous`` unassigned: a NameError, not Interrupted)
    previous = {s: signal.getsignal(s) for s in EXIT_INTERRUPTED}
    finder = _NextImport()
    sys.meta_path.insert(0, finder)
    try:
        for s in EXIT_INTERRUPTED:
            signal.signal(s, handler)
        yield
    finally:
        sys.meta_path.remove(finder)
        for s, h in previous.items():
            signal.signal(s, h)
    if got:
        raise Interrupted(got[0])
