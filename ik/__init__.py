"""Inverse kinematics of coupled three-joint fingers, in pure numpy.

The paper's neural IK, an exact reference solver and baselines, sharing one interface
(``solver.solve(targets) -> IKResult``) and one result type.
"""

from ik.dls import DLSIK
from ik.errors import FingerNotFoundError, IKError, ModelError, UnreachableTargetError
from ik.exact import ExactIK, solve_exact
from ik.finger import HUMAN_LIMITS, Finger
from ik.neural import NeuralIK
from ik.result import IKResult

__all__ = [
    "Finger",
    "HUMAN_LIMITS",
    "IKResult",
    "IKError",
    "ModelError",
    "FingerNotFoundError",
    "UnreachableTargetError",
    "ExactIK",
    "solve_exact",
    "NeuralIK",
    "DLSIK",
]
