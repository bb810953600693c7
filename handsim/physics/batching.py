"""``mujoco.batch`` helpers shared by the grasp controller, its perturbation test and the
benchmarks: a batch of models, and simulations started from MuJoCo state vectors."""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import mujoco.batch
import numpy as np

from handsim.physics.quat import quat_nlerp

__all__ = ["STATE", "batch_of", "start_from", "mocap_between"]

STATE = mujoco.mjtState.mjSTATE_INTEGRATION  # what a simulation needs to go on: state, inputs, clock
# the batch's bindable fields that STATE covers
_FIELDS = ("qpos", "qvel", "act", "ctrl", "mocap_pos", "mocap_quat", "qacc_warmstart", "time", "xfrc_applied")


def batch_of(models: Sequence[mujoco.MjModel], threads: int) -> mujoco.batch.Batch:
    """A persistent batch with simulation i on ``models[i]`` (models of one MjData layout)."""
    b = mujoco.batch.Batch(models[0], len(models), threads, persistent=True)
    if any(m is not models[0] for m in models[1:]):
        b.set_models(list(models))
    return b


def start_from(b: mujoco.batch.Batch, states: Sequence[tuple[mujoco.MjModel, np.ndarray]]) -> None:
    """Put simulation i of ``b`` in ``states[i]`` = (its model, a ``STATE`` vector), then forward."""
    b.reset(stage=mujoco.mjtStage.mjSTAGE_NONE)
    for i, (model, state) in enumerate(states):
        d = b.get_data(i)
        mujoco.mj_setState(model, d, state, STATE)
        for name in _FIELDS:
            b.bind(name)[i] = getattr(d, name)
    b.forward()


def mocap_between(p0: np.ndarray, q0: np.ndarray, p1: np.ndarray, q1: np.ndarray, f: float) -> tuple[np.ndarray, np.ndarray]:
    """A mocap target's pose a fraction ``f`` of the way from (``p0``, ``q0``) to (``p1``, ``q1``),
    rows of positions (k, 3) and unit quaternions (k, 4): the position on the straight line, the
    orientation blended (``quat_nlerp``) in the rows where it turns, ``q1`` itself in the others (so
    that a row is moved alike whatever the other rows do: a sweep's simulation as its own run). How
    the grasp controller moves the palm's target over a control tick's physics steps, and the
    benchmarks' bare replays with it."""
    same = (q0 == q1).all(axis=1)
    if same.all():
        return p0 + f * (p1 - p0), q1
    q = quat_nlerp(q0, q1, f)
    q[same] = q1[same]
    return p0 + f * (p1 - p0), q
