"""Inverse kinematics of coupled three-joint fingers, in pure numpy.

The paper's neural IK, an exact reference solver and baselines, sharing one interface
(``solver.solve(targets) -> IKResult``) and one result type.
"""

from ik.dls import DLSIK
from ik.errors import FingerNotFoundError, IKError, InputError, ModelError, UnreachableTargetError
from ik.exact import ExactIK, solve_exact
from ik.finger import HUMAN_LIMITS, Finger
from ik.neural import NeuralIK
from ik.result import IKResult
from ik.solver import SOLVERS, Solver, make_solver

__all__ = [
    "Finger",
    "HUMAN_LIMITS",
    "IKResult",
    "IKError",
    "InputError",
    "ModelError",
    "FingerNotFoundError",
    "UnreachableTargetError",
    "ExactIK",
    "solve_exact",
    "NeuralIK",
    "DLSIK",
    "Solver",
    "SOLVERS",
    "make_solver",
]
