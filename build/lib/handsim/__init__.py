"""handsim: MuJoCo simulation of coupled three-joint fingers and a five-finger hand, driven by
the neural IK of :mod:`ik`, run headless and recorded with rerun.

Importing handsim imports neither MuJoCo nor any OpenGL library: the GL backend is chosen only
when something is rendered (:mod:`handsim.io.gl`).
"""

from handsim.errors import HandsimError, OutputExistsError, ScenarioError, SimulationError

__version__ = "0.2.0"

__all__ = ["HandsimError", "ScenarioError", "SimulationError", "OutputExistsError", "__version__"]
