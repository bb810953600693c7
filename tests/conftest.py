"""Shared fixtures: the repository's models and the fingers read from them."""

from __future__ import annotations

import atexit
import os
import shutil
import tempfile
from pathlib import Path

import mujoco
import numpy as np
import pytest

from ik import Finger

ROOT = Path(__file__).resolve().parents[1]

# The tests' decompositions and stable poses are cached apart from the user's (~/.cache/handsim):
# a test run neither reads what an earlier one left there nor leaves anything behind.
if "HANDSIM_CACHE" not in os.environ:
    os.environ["HANDSIM_CACHE"] = tempfile.mkdtemp(prefix="handsim-test-cache-")
    atexit.register(shutil.rmtree, os.environ["HANDSIM_CACHE"], True)

MODELS = ROOT / "models"
FINGER_SCENE = MODELS / "finger" / "scene.xml"


@pytest.fixture(scope="session")
def finger_scene() -> Path:
    return FINGER_SCENE


@pytest.fixture(scope="session")
def paper_finger() -> Finger:
    return Finger.from_mjcf(FINGER_SCENE)


@pytest.fixture()
def finger_model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(FINGER_SCENE))


def random_theta12(finger: Finger, n: int, rng: np.random.Generator) -> np.ndarray:
    """(n, 2) (θ1, θ2) drawn uniformly inside the coupled limits [rad]."""
    lim = finger.coupled_limits
    return rng.uniform(lim[:, 0], lim[:, 1], size=(n, 2))


# Module fixtures that run whole scenarios: every test that uses one runs on the same xdist worker
# (``--dist loadgroup`` in the Makefile), so that each scenario runs once per session, not once per
# worker; the other tests spread over the workers as before.
SHARED_RUNS = ("grasp_run", "tendon_run", "recordings")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        shared = [f for f in SHARED_RUNS if f in getattr(item, "fixturenames", ())]
        if shared:
            item.add_marker(pytest.mark.xdist_group(shared[0]))
