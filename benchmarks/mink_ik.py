"""mink (differential IK on MuJoCo) as a baseline behind the common solver interface.

The fingertip site tracks the target with a position-only FrameTask; the DIP/PIP coupling is
mink's EqualityConstraintTask on the model's joint equality; joint limits are a
ConfigurationLimit. mink is an optional extra: ``pip install -e '.[bench]'``.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import numpy.typing as npt

from ik import Finger, IKResult
from ik.exact import check_targets

__all__ = ["MinkIK"]


class MinkIK:
    """Differential IK with mink, integrated until the tip is within tolerance.

    Args:
        model_path: the MJCF scene of the finger.
        finger: finger name in a hand model (None for the single finger).
        tolerance: fingertip error at which iteration stops [m].
        dt: integration step of the velocity solution [s].
        max_iterations: cap per target.
        posture_cost: weight of the posture task towards the middle of the joint ranges.
    """

    name = "mink"

    def __init__(self, model_path: str | Path, finger: str | None = None, tolerance: float = 5e-4,
                 dt: float = 0.05, max_iterations: int = 200, posture_cost: float = 1e-3) -> None:
        try:
            import mink
        except ImportError as exc:
            raise ImportError("the mink baseline needs mink: pip install -e '.[bench]'") from exc
        self._mink = mink
        self.model = mujoco.MjModel.from_xml_path(str(model_path))
        self.finger: Finger = Finger.from_mjcf(model_path, finger)
        prefix = f"{finger}_" if finger else ""
        self.site = prefix + "tip"
        self.joints = [self.model.joint(prefix + n).qposadr[0] for n in ("mcp", "pip", "dip")]
        self.tolerance = float(tolerance)
        self.dt = float(dt)
        self.max_iterations = int(max_iterations)
        self.configuration = mink.Configuration(self.model)
        self.tip_task = mink.FrameTask(self.site, "site", position_cost=1.0, orientation_cost=0.0, lm_damping=1e-3)
        self.coupling_task = mink.EqualityConstraintTask(self.model, cost=100.0)
        # A weak posture task towards mid-range keeps the QP away from the straight finger
        # (θ2 = 0), where ∂r/∂θ2 = 0 and the position task alone stalls on the PIP limit.
        self.posture_task = mink.PostureTask(self.model, cost=posture_cost)
        self.limits = [mink.ConfigurationLimit(self.model)]

    def solve(self, targets: npt.ArrayLike, best_effort: bool = False) -> IKResult:
        mink = self._mink
        t, fa, _, reachable = check_targets(self.finger, targets, best_effort)
        n = t.shape[0]
        theta = np.empty((n, 3))
        err = np.empty(n)
        iters = np.zeros(n, dtype=int)
        lim = self.finger.coupled_limits
        q0 = self.model.qpos0.copy()
        mid = 0.5 * (lim[:, 0] + lim[:, 1])
        q0[self.joints] = [mid[0], mid[1], self.finger.coupling * mid[1]]  # same cold start as DLS
        sid = self.model.site(self.site).id
        for i in range(n):
            self.configuration.update(q0)
            goal = self.finger.to_world(t[i])
            self.tip_task.set_target(mink.SE3.from_translation(goal))
            self.posture_task.set_target(q0)
            tasks = [self.tip_task, self.coupling_task, self.posture_task]
            for k in range(self.max_iterations + 1):
                e = np.linalg.norm(self.configuration.data.site_xpos[sid] - goal)
                if e <= self.tolerance or k == self.max_iterations:
                    break
                vel = mink.solve_ik(self.configuration, tasks, self.dt, solver="daqp", damping=1e-6, limits=self.limits)
                self.configuration.integrate_inplace(vel, self.dt)
                iters[i] = k + 1
            theta[i] = self.configuration.q[self.joints]
            err[i] = e
        ok = reachable & (err <= self.tolerance) & self.finger.within_limits(theta, atol=1e-6)
        return IKResult(theta, err, iters, ok, self.name)
