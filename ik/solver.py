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
    """What every solver offers: ``solve`` (validated, cold or as the solver defines) and
    ``track`` (the control loop's call: warm where the solver has a state, no workspace check)."""

    name: str

    def solve(self, targets: npt.ArrayLike, best_effort: bool = False) -> IKResult: ...

    def track(self, targets: npt.ArrayLike) -> IKResult: ...


def make_solver(kind: str, finger: Finger | Sequence[Finger], tolerance: float = 5e-4, seed: int = 0,
                error: str = "plain", max_iterations: int = 2000,
                row_seeds: Sequence[int | tuple[int, ...]] | None = None) -> Solver:
    """A solver by name: "neural" (the paper's network; ``error``, ``seed``, ``row_seeds``),
    "exact" (the reference, to machine precision) or "dls" (damped least squares)."""
    if kind == "neural":
        return NeuralIK(finger, tolerance=tolerance, seed=seed, max_iterations=max_iterations, error=error,
                        row_seeds=row_seeds)
    if kind == "exact":
        return ExactIK(finger)
    if kind == "dls":
        return DLSIK(finger, tolerance=tolerance, max_iterations=min(max_iterations, 200))
    raise InputError(f"solver must be one of {', '.join(map(repr, SOLVERS))}, got {kind!r}")
