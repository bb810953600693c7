"""handsim: MuJoCo simulation of coupled three-joint fingers and a five-finger hand, driven by
the neural IK of :mod:`ik`, run headless and recorded with rerun."""

import os

# Headless by default: with no display, MuJoCo's offscreen renderer uses OSMesa (Debian's
# libosmesa6). MuJoCo reads this once, when it is first imported; an explicit MUJOCO_GL wins.
if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
    os.environ["MUJOCO_GL"] = "osmesa"

from handsim.errors import HandsimError, OutputExistsError, ScenarioError, SimulationError

__all__ = ["HandsimError", "ScenarioError", "SimulationError", "OutputExistsError"]
