"""Every scene under models/ loads and steps under seeded random controls without warnings."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from tests.conftest import MODELS

SCENES = sorted(MODELS.rglob("scene*.xml"))


def test_there_are_scenes() -> None:
    assert SCENES, "no scene*.xml under models/"


@pytest.mark.parametrize("scene", SCENES, ids=lambda p: str(p.relative_to(MODELS)))
def test_scene_steps_one_second_under_random_controls_without_warnings(scene) -> None:
    model = mujoco.MjModel.from_xml_path(str(scene))
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    lo, hi = model.actuator_ctrlrange.T
    for step in range(int(1.0 / model.opt.timestep)):
        if step % 50 == 0:  # a new random command every 50 steps
            data.ctrl[:] = rng.uniform(lo, hi)
        mujoco.mj_step(model, data)
    assert data.warning.number.sum() == 0, [w for w in data.warning if w.number]
    assert np.isfinite(data.qpos).all() and np.isfinite(data.qvel).all()
