"""A progress line on stderr when it is a terminal (silent otherwise: logs stay clean)."""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["Progress"]


class Progress:
    """``done`` of ``total`` units (targets, or simulated seconds), redrawn at most 10 times a second."""

    def __init__(self, total: float, label: str, stream: TextIO | None = None, enabled: bool | None = None,
                 eta: bool = False) -> None:
        self.total = total if total > 0 else 1
        self.label = label
        self.stream = stream or sys.stderr
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self.start = time.perf_counter()
        self.done: float = 0
        self._drawn = 0.0
        self.eta = eta  # show the estimated time left, from the rate so far

    def update(self, done: float, note: str = "") -> None:
        self.done = done
        if isinstance(self.total, float) and done > self.total:
            self.total = done  # a grasp whose closed loop waited runs longer than scheduled
        if not self.enabled:
            return
        now = time.perf_counter()
        if now - self._drawn < 0.1:
            return
        self._drawn = now
        width = 30
        filled = min(width, int(width * done / self.total + 1e-6))  # 4.9999/5 s shows full
        elapsed = time.perf_counter() - self.start
        bar = "#" * filled + "-" * (width - filled)
        count = f"{int(done)}/{self.total}" if isinstance(self.total, int) else f"{done:.2f}/{self.total:.2f} s"
        left = ""
        if self.eta and 0 < done < self.total:
            rest = elapsed * (self.total - done) / done
            left = f" ETA {int(rest // 60):d}:{int(rest % 60):02d}"
        self.stream.write(f"\r{self.label} [{bar}] {count} {note} {elapsed:5.1f}s{left}\x1b[K")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled:
            self._drawn = 0.0
            self.update(self.done)  # the final state, whatever the throttle skipped
            self.stream.write("\n")
            self.stream.flush()
