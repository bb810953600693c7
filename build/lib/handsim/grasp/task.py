"""The grasp as ``handsim run`` drives it: one variant, a batch of one, recorded."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from handsim.config.scenario import Scenario
from handsim.errors import Interrupted, SimulationError
from handsim.grasp.controller import GraspBatch
from handsim.grasp.recording import GraspRecording
from handsim.grasp.variant import GraspVariant
from handsim.tasks.base import RunContext

if TYPE_CHECKING:  # rerun only where a run records (a sweep's batches do not): imported there
    import rerun.blueprint as rrb

__all__ = ["GraspTask"]


class GraspTask:
    """One grasp scenario as a run: a batch of one with its recording."""

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        self.variant = GraspVariant(scenario)
        self.sim = self.variant.sim
        self.batch = GraspBatch([self.variant], threads=1)
        self.results: list[dict[str, Any]] = []
        self.metrics: dict[str, Any] = {}

    def reset_to_start(self) -> None:
        self.variant.reset_to_start()

    def total(self) -> float:
        return self.variant.total()

    def blueprint(self, camera: bool = False) -> rrb.Blueprint:
        from handsim.io.recording import camera_eye, layout

        joints = [(f, f"/plots/joints/{f}") for f in self.sim.finger_names]  # a tab a finger: θ1, θ2, θ3 each
        plots: list = [("contact normal force [N]", "/plots/contact"), ("object height [m]", "/plots/object"),
                       ("joint angles [rad]", joints)]
        return layout("hand", plots, eye=camera_eye(self.sim, "opposition"), camera=camera)

    def summary_extra(self) -> dict[str, Any]:
        return {**self.variant.describe(), "metrics": self.metrics}

    def _ik_per_tick_us(self) -> dict[str, Any]:
        """Wall time of the IK per control tick [µs], over the ticks of the IK phases (close to
        hold), where a tick whose targets had not moved runs no IK (0), and over the ticks on
        which it ran."""
        t = 1e6 * np.array(self.batch.ik_ticks)
        ran = t[np.array(self.batch.ik_moving, dtype=bool)] if len(t) else t
        return {"ticks": int(len(t)), "mean_all_ticks": float(t.mean()) if len(t) else None,
                "ticks_ran": int(len(ran)), "mean_when_run": float(ran.mean()) if len(ran) else None,
                "median_when_run": float(np.median(ran)) if len(ran) else None,
                "max": float(t.max()) if len(t) else None}

    def execute(self, ctx: RunContext) -> tuple[bool, list[str]]:
        recording = GraspRecording(ctx.recorder, self.variant.ticks_per_frame, on_frame=ctx.camera,
                                   progress=ctx.progress.update, timing=ctx.timing)
        try:
            (outcome,) = self.batch.run(check=ctx.check, hooks=[recording, *ctx.hooks], timing=ctx.timing)
        except Interrupted:
            self.results = self.batch.in_progress()[0]
            recording.finish()
            self.batch.final_data(0, self.sim.data)
            raise
        self.results = outcome.phases
        self.metrics = {**outcome.metrics.to_dict(), "ik_per_tick_us": self._ik_per_tick_us()}
        trials = outcome.metrics.perturbation or {}
        ctx.timing.evaluation_sim_s += len(trials) * self.variant.config.evaluation.duration
        self.batch.final_data(0, self.sim.data)  # the whole final state, contacts included
        if outcome.failed:
            raise SimulationError(outcome.reasons[0])
        return outcome.ok, outcome.reasons
