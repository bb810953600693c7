"""MuJoCo's warning messages, captured while a run or a sweep is inside a ``WarningLog``.

MuJoCo prints a warning (a bad acceleration, say) on stderr through a process-wide handler. A run
installs its own handler for its duration only (``with WarningLog() as log``) and restores
MuJoCo's on leaving: the message goes into the run's one-line error instead of a second line, and
nothing outlives the run.
"""

from __future__ import annotations

import mujoco

__all__ = ["WarningLog"]


class WarningLog:
    """The last MuJoCo warning message while inside; the default handler is back on exit."""

    def __init__(self) -> None:
        self.last = ""

    def _keep(self, message: str) -> None:
        self.last = message.strip()

    def __enter__(self) -> WarningLog:
        self.last = ""
        mujoco.set_mju_user_warning(self._keep)
        return self

    def __exit__(self, *exc: object) -> None:
        mujoco.set_mju_user_warning(None)
