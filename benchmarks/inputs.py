"""A hook of the grasp controller that logs every tick's inputs (the palm's mocap target at each
physics step and the servo commands), for the benchmarks' bare replays of the same physics."""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from handsim.physics.batching import mocap_between


class InputLog:
    """``BatchHook``: each tick's inputs as ``ticks`` = [(mocap_pos (steps, nsim, 3), mocap_quat
    (steps, nsim, 4), ctrl (nsim, nu))]: the palm's target (mocap 0) at each of the tick's physics
    steps, moved from the last tick's target to this one's as the controller moves it
    (``mocap_between``), and the servo commands."""

    def __init__(self) -> None:
        self.ticks: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []

    def start(self, batch: Any) -> None:
        self.batch = batch
        self.ticks = []
        self.steps = batch.steps_per_tick
        self._was = batch.state.mocap_pos[:, 0].copy(), batch.state.mocap_quat[:, 0].copy()

    def before_step(self, k: int) -> None:
        st = self.batch.state
        p1, q1 = st.mocap_pos[:, 0].copy(), st.mocap_quat[:, 0].copy()
        p0, q0 = self._was
        path = [mocap_between(p0, q0, p1, q1, j / self.steps) for j in range(1, self.steps + 1)]
        self.ticks.append((np.array([p for p, _ in path]), np.array([q for _, q in path]), st.ctrl.copy()))
        self._was = p1, q1

    def after_step(self, k: int) -> None:
        pass

    def finish(self) -> None:
        pass


def replay_ticks(m: mujoco.MjModel, d: mujoco.MjData, ticks: list, sim: int = 0) -> None:
    """Simulation ``sim``'s logged inputs replayed in ``d``: the palm's target set before each
    physics step, the servo commands once a tick; a tick whose target stands stepped in one call,
    as the controller steps it."""
    for pos, quat, ctrl in ticks:
        d.ctrl[:] = ctrl[sim]
        if still(pos[:, sim], quat[:, sim]):
            d.mocap_pos[0], d.mocap_quat[0] = pos[-1, sim], quat[-1, sim]
            mujoco.mj_step(m, d, nstep=len(pos))
            continue
        for p, q in zip(pos[:, sim], quat[:, sim]):
            d.mocap_pos[0] = p
            d.mocap_quat[0] = q
            mujoco.mj_step(m, d)


def still(pos: np.ndarray, quat: np.ndarray) -> bool:
    """Whether a tick's palm targets (steps, ..., 3) and (steps, ..., 4) stand where they start."""
    return bool((pos == pos[-1]).all() and (quat == quat[-1]).all())
