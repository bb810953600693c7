"""The grasp as ``handsim run`` drives it: one variant, a batch of one, with its recording."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from handsim.config.scenario import Scenario
from handsim.errors import Interrupted
from handsim.grasp.controller import GraspBatch
from handsim.grasp.variant import GraspVariant
from handsim.tasks.base import RunContext

if TYPE_CHECKING:  # rerun only where a run records (a sweep's batches do not): imported there
    import rerun.blueprint as rrb

    from handsim.io.recording import Recorder


class GraspTask:
    """One grasp scenario as a run: a batch of one with its recording."""

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        self.variant = GraspVariant(scenario)
        self.sim = self.variant.sim
        self.batch = GraspBatch([self.variant], threads=1, keep_inputs=True)
        self.steps_per_tick = self.variant.steps_per_tick
        self.results: list[dict[str, Any]] = []
        self.metrics: dict[str, Any] = {}
        # what the tests read of a finished run (the last state is written into sim.data)
        v = self.variant
        self.obj, self._object_body, self._object_geom = v.obj, v.object_body, v.object_geom
        model = self.sim.model
        body_finger = {int(b): k for k, links in enumerate(self.sim.link_bodies()) for b in links}
        nf = len(self.sim.finger_names)
        self._geom_slot = np.array([body_finger.get(int(model.geom_bodyid[g]), nf + 1) for g in range(model.ngeom)])
        self._geom_slot[model.geom("palm_collision").id] = nf

    @property
    def inputs(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """(mocap_pos (3,), ctrl (nu,)) of every tick, for the benchmarks' bare replays."""
        return [(m[0], c[0]) for m, c in self.batch.inputs]

    def reset_to_start(self) -> None:
        self.variant.reset_to_start()

    def total(self) -> float:
        return self.variant.total()

    def blueprint(self) -> rrb.Blueprint:
        from handsim.io.recording import camera_eye, layout

        plots = [("contact normal force [N]", "/plots/contact"), ("object height [m]", "/plots/object"),
                 ("joint angles [rad]", "/plots/joints")]
        return layout("hand", plots, eye=camera_eye(self.sim, "opposition"))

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
        rec, batch = ctx.recorder, self.batch
        try:
            (outcome,) = batch.run(check=ctx.check, recorder=rec, on_frame=ctx.camera, timing=ctx.timing,
                                   progress=ctx.progress.update)
        except Interrupted:
            self.results = batch.in_progress()[0]
            self._finish(rec)
            raise
        self.results = outcome.phases
        self.metrics = {**outcome.metrics, "ik_per_tick_us": self._ik_per_tick_us()}
        self._finish(rec)
        if outcome.failed:
            from handsim.errors import SimulationError

            raise SimulationError(outcome.reasons[0])
        return outcome.ok, outcome.reasons

    def _finish(self, rec: Recorder) -> None:
        self.batch.finish_recording(rec)
        self.batch.final_data(0, self.sim.data)  # the whole final state, contacts included

