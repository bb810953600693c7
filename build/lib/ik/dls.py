"""Damped least squares (Levenberg-Marquardt) baseline on the coupled joints (θ1, θ2).

Each iteration solves (JᵀJ + μ²I) Δθ = Jᵀe with the 2x2 coupled Jacobian, projects θ back into
the joint limits, and adapts μ the Levenberg-Marquardt way: a step that lowers the error is kept
and μ halves, one that does not is undone and μ doubles. Vectorised over N targets.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from ik import kinematics
from ik.errors import InputError
from ik.exact import check_targets, coupled_theta
from ik.finger import Finger
from ik.result import IKResult

__all__ = ["DLSIK"]


class DLSIK:
    """Levenberg-Marquardt IK behind the common solver interface.

    Args:
        finger: one finger, or one per target.
        tolerance: fingertip error at which iteration stops [m].
        damping: initial damping μ [m] (the Jacobian is in m/rad).
        max_iterations: cap per target.
    """

    name = "dls"

    def __init__(
        self, finger: Finger | Sequence[Finger], tolerance: float = 5e-4, damping: float = 1e-2, max_iterations: int = 200
    ) -> None:
        if not (np.isfinite(tolerance) and tolerance > 0):
            raise InputError(f"tolerance must be a positive number of metres, got {tolerance}")
        self.finger = finger
        self.tolerance = float(tolerance)
        self.damping = float(damping)
        self.max_iterations = int(max_iterations)

        self._last: np.ndarray | None = None  # (N, 2) the last solution, where track() starts

    def solve(self, targets: npt.ArrayLike, best_effort: bool = False) -> IKResult:
        """Cold: every target from the middle of the joint limits."""
        return self._solve(targets, best_effort, warm=False)

    def warm_up(self, targets: npt.ArrayLike) -> IKResult:
        return self._solve(targets, True, warm=False)

    def track(self, targets: npt.ArrayLike, budget: int | None = None) -> IKResult:
        """Control-loop IK: each target from the last call's solution (the same N), best effort,
        at most ``budget`` iterations (None: ``max_iterations``)."""
        return self._solve(targets, True, warm=True, budget=budget)

    def _solve(self, targets: npt.ArrayLike, best_effort: bool, warm: bool, budget: int | None = None) -> IKResult:
        t, fa, _, reachable = check_targets(self.finger, targets, best_effort)
        n = t.shape[0]
        lo, hi = fa.limits[:, :, 0], fa.limits[:, :, 1]
        if warm and self._last is not None and self._last.shape == (n, 2):
            theta = self._last.copy()
        else:
            theta = 0.5 * (lo + hi)  # cold start in the middle of the limits
        mu2 = np.full(n, self.damping**2)
        tip, jac = kinematics.coupled_forward_and_jacobian(fa.lengths, fa.coupling, theta)
        e = t - tip
        err2 = np.einsum("ni,ni->n", e, e)
        iters = np.zeros(n, dtype=int)
        active = err2 > self.tolerance**2
        for _ in range(self.max_iterations if budget is None else min(budget, self.max_iterations)):
            if not active.any():
                break
            a = np.flatnonzero(active)
            ja, ea = jac[a], e[a]
            jtj = np.einsum("nri,nrj->nij", ja, ja)
            jte = np.einsum("nri,nr->ni", ja, ea)
            jtj[:, 0, 0] += mu2[a]
            jtj[:, 1, 1] += mu2[a]
            det = jtj[:, 0, 0] * jtj[:, 1, 1] - jtj[:, 0, 1] * jtj[:, 1, 0]
            step = np.stack(
                [jtj[:, 1, 1] * jte[:, 0] - jtj[:, 0, 1] * jte[:, 1], jtj[:, 0, 0] * jte[:, 1] - jtj[:, 1, 0] * jte[:, 0]],
                axis=1,
            ) / det[:, None]
            trial = np.clip(theta[a] + step, lo[a], hi[a])
            ttip, tjac = kinematics.coupled_forward_and_jacobian(fa.lengths[a], fa.coupling[a], trial)
            te = t[a] - ttip
            terr2 = np.einsum("ni,ni->n", te, te)
            better = terr2 < err2[a]
            keep = a[better]
            theta[keep], jac[keep], e[keep], err2[keep] = trial[better], tjac[better], te[better], terr2[better]
            mu2[a] = np.where(better, 0.25 * mu2[a], 4.0 * mu2[a])
            iters[a] += 1
            active[a] = (err2[a] > self.tolerance**2) & (mu2[a] < 1e6)
        err = np.sqrt(err2)
        self._last = theta
        return IKResult(coupled_theta(fa, theta), err, iters, reachable & (err <= self.tolerance), self.name)
