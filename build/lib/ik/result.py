"""The one result type every solver returns."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["IKResult"]


@dataclass(frozen=True)
class IKResult:
    """Solutions for a batch of N targets.

    Attributes:
        theta: (N, 3) joint angles (θ1, θ2, θ3) [rad], θ3 = λ·θ2.
        error: (N,) Euclidean fingertip error of ``theta`` against the target [m].
        iterations: (N,) iterations the solver spent on each target.
        converged: (N,) True where the error is within the solver's tolerance and ``theta`` is
            inside the joint limits.
        solver: name of the solver that produced the result.
    """

    theta: np.ndarray
    error: np.ndarray
    iterations: np.ndarray
    converged: np.ndarray
    solver: str = ""

    def __len__(self) -> int:
        return int(self.theta.shape[0])

    @property
    def all_converged(self) -> bool:
        return bool(np.all(self.converged))
