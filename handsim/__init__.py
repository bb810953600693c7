"""handsim: MuJoCo simulation of coupled three-joint fingers and a five-finger hand, driven by
the neural IK of :mod:`ik`, run headless and recorded with rerun."""

from handsim.errors import HandsimError, OutputExistsError, ScenarioError, SimulationError

__all__ = ["HandsimError", "ScenarioError", "SimulationError", "OutputExistsError"]
