"""A hook of the grasp controller that logs every tick's inputs (the palm's mocap target and the
servo commands), for the benchmarks' bare replays of the same physics."""

from __future__ import annotations

from typing import Any

import numpy as np


class InputLog:
    """``BatchHook``: before each step, every simulation's mocap_pos (nsim, nmocap, 3) and ctrl (nsim, nu)."""

    def __init__(self) -> None:
        self.ticks: list[tuple[np.ndarray, np.ndarray]] = []

    def start(self, batch: Any) -> None:
        self.batch = batch
        self.ticks = []

    def before_step(self, k: int) -> None:
        st = self.batch.state
        self.ticks.append((st.mocap_pos.copy(), st.ctrl.copy()))

    def after_step(self, k: int) -> None:
        pass

    def finish(self) -> None:
        pass
