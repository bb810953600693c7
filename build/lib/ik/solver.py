"""The one interface of every solver, and the factory scenarios choose a solver by name with."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import numpy.typing as npt

from ik.dls import DLSIK
from ik.errors import InputError
from ik.exact import ExactIK
from ik.finger import Finger
from ik.neural import NeuralIK
from ik.result import IKResult

__all__ = ["Solver", "SOLVERS", "make_solver"]

#: The solvers a scenario's ``[ik] solver`` may name.
SOLVERS = ("neural", "exact", "dls")


class Solver(Protocol):
    """What every solver offers.

    - ``solve``: validated targets, solved cold (or as the solver defines).
    - ``warm_up``: a control loop's first call, its targets learned with the full
      ``max_iterations`` (a cold start), so that the loop starts warm.
    - ``track``: the control loop's call, one target per row, N fixed across calls: warm where
      the solver has a state, no workspace check, at most ``budget`` iterations per call (None:
      ``max_iterations``); a row not converged within it goes on from there next call.
    """

    name: str
    max_iterations: int

    def solve(self, targets: npt.ArrayLike, best_effort: bool = False) -> IKResult: ...

    def warm_up(self, targets: npt.ArrayLike) -> IKResult: ...

    def track(self, targets: npt.ArrayLike, budget: int | None = None) -> IKResult: ...


def make_solver(kind: str, finger: Finger | Sequence[Finger], tolerance: float = 5e-4, seed: int = 0,
                error: str = "plain", max_iterations: int = 2000,
                row_seeds: Sequence[int | tuple[int, ...]] | None = None) -> Solver:
    """A solver by name: "neural" (the paper's network; ``error``, ``seed``, ``row_seeds``),
    "exact" (the reference, to machine precision) or "dls" (damped least squares)."""
    if kind == "neural":
        return NeuralIK(finger, tolerance=tolerance, seed=seed, max_iterations=max_iterations, error=error,
                        row_seeds=row_seeds)
    if kind == "exact":
        return ExactIK(finger, tolerance=tolerance)
    if kind == "dls":
        return DLSIK(finger, tolerance=tolerance, max_iterations=min(max_iterations, 200))
    raise InputError(f"solver must be one of {', '.join(map(repr, SOLVERS))}, got {kind!r}")
