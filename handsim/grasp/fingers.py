"""The IK rows of a batch: every simulation's active fingers, one row each, and what each row's
closed loop and commands need to know of its plan and its finger."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from handsim.grasp.variant import GraspVariant
from handsim.physics.hand import tip_compliance

__all__ = ["FingerRows", "REACH_MARGIN"]

REACH_MARGIN = 5e-4  # [m] closed-loop targets keep this far inside a finger's reach


@dataclass(frozen=True, eq=False)
class FingerRows:
    """The batch's IK rows (R of them), simulation by simulation, each a finger of its variant.

    Attributes:
        sim: (R,) the row's simulation.
        finger: (R,) the row's finger in the hand model.
        actuators: (R, 2) the servos of its θ1 and θ2; ``scale``: (R, 2) command per radian.
        reach: (R, 2) the tip's distance from the MCP axis that the closed loop keeps it within
            [m] (fixed by θ2 alone; the finger's range less ``REACH_MARGIN`` each side).
        closed: (R,) its simulation runs the closed loop.
        force: (R,) its planned normal force [N].
        inward: (R, 2) its planned pressing direction (the inward surface normal) in its plane.
        normal: (R, 3) the outward surface normal where it was planned to press, in the world.
        seeds: each row's seed (its variant's seed and the finger), for the IK.
        distal: (R,) its distal phalanx's length [m]: a contact felt within it of the fingertip is on
            the pad's phalanx, farther on a link nearer the palm.
        stiffness: (R, 2, 2) its servo-held tip's stiffness in its plane at the planned squeeze pose
            [N/m]: K = J^-T diag(kp) J^-1, J the coupled Jacobian there and kp its servos' gains.
        tip_radius: (R,) its fingertip pad's radius [m].
    """

    sim: np.ndarray
    finger: np.ndarray
    actuators: np.ndarray
    scale: np.ndarray
    reach: np.ndarray
    closed: np.ndarray
    force: np.ndarray
    inward: np.ndarray
    normal: np.ndarray
    seeds: tuple[tuple[int, int], ...]
    distal: np.ndarray
    stiffness: np.ndarray
    tip_radius: np.ndarray

    @classmethod
    def of(cls, variants: Sequence[GraspVariant]) -> FingerRows:
        hand = variants[0].sim.hand  # one layout for all: the batch key says so
        sim = np.concatenate([np.full(len(v.active), i) for i, v in enumerate(variants)])
        finger = np.concatenate([v.active_idx for v in variants])
        fingers = [v.sim.fingers[k] for v in variants for k in v.active_idx]
        reach = np.array([f.reach_range for f in fingers]) + np.array([REACH_MARGIN, -REACH_MARGIN])
        normal = np.array([v.plan.fingers[f].normal_world for v in variants for f in v.active])
        stiffness = []
        for v in variants:
            for f, k in zip(v.active, v.active_idx):
                stiffness.append(np.linalg.inv(tip_compliance(v.sim.fingers[k], v.plan.fingers[f].theta_squeeze,
                                                              hand.gains[k])))
        return cls(sim, finger, hand.actuators[finger], hand.ctrl_scale[finger], reach,
                   np.concatenate([np.full(len(v.active), v.closed_loop) for v in variants]),
                   np.concatenate([v.planned_force for v in variants]),
                   np.concatenate([v.planned_inward for v in variants]), normal,
                   tuple(s for v in variants for s in v.row_seeds), np.array([f.lengths[2] for f in fingers]),
                   np.array(stiffness).reshape(-1, 2, 2), hand.tip_radius[finger])

    def __len__(self) -> int:
        return len(self.sim)

    def of_sims(self, sims: np.ndarray) -> np.ndarray:
        """The rows of these simulations."""
        return np.flatnonzero(np.isin(self.sim, sims))
