"""The recording of a batch's simulation 0 (``handsim run``: a batch of one), as a hook of the
controller: the phases as events, the bodies' poses, the fingertips' desired and actual paths,
joint angles, contact forces and the object's height, buffered per frame and sent in bulk at each
flush (``handsim.io.recording.Recorder``)."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from handsim.grasp.phases import PHASES

if TYPE_CHECKING:  # rerun only where a run records (a sweep's batches do not)
    from handsim.grasp.controller import GraspBatch
    from handsim.io.recording import Recorder

__all__ = ["GraspRecording", "FINGER_COLOURS", "finger_colours"]

#: The colours of the recording's fingers (the palm's and the total's beside them), by name; a
#: finger the table does not name gets one of ``_SPARE``.
FINGER_COLOURS = {"index": (220, 60, 60), "middle": (60, 170, 60), "ring": (60, 90, 220), "little": (200, 150, 30),
                  "thumb": (170, 60, 200), "palm": (110, 110, 110), "total": (20, 20, 20)}
_SPARE = ((0, 160, 160), (160, 0, 90), (120, 80, 40), (90, 90, 200))
DESIRED = (240, 140, 20)  # orange, as the finger path's


def finger_colours(names: list[str] | tuple[str, ...]) -> dict[str, tuple[int, int, int]]:
    """A colour for each of the model's fingers, the palm and the total force (distinct)."""
    spare = iter(_SPARE)
    return {n: FINGER_COLOURS.get(n) or next(spare, (128, 128, 128)) for n in [*names, "palm", "total"]}


class GraspRecording:
    """Records simulation 0 of a batch while it runs.

    Args:
        recorder: the run's recorder.
        ticks_per_frame: control ticks between recorded frames.
        on_frame: called at each recorded frame with the simulated time (the camera), after the
            simulation's state is copied into its variant's ``sim.data``.
        progress: called with the simulated time and the phase at each recorded frame.
        timing: a ``Timing`` whose ``log`` collects this hook's wall time.
    """

    def __init__(self, recorder: Recorder, ticks_per_frame: int, on_frame: Callable[[float], None] | None = None,
                 progress: Callable[[float, str], None] | None = None, timing: Any = None) -> None:
        self.rec = recorder
        self.ticks_per_frame = ticks_per_frame
        self.on_frame, self.progress, self.timing = on_frame, progress, timing
        self.buf: dict[str, list] = {}
        self.trails: dict[str, list[np.ndarray]] = {}
        self._phase = -1

    # -- the hook ---------------------------------------------------------------------------------
    def start(self, batch: GraspBatch) -> None:
        import rerun as rr

        self.batch = batch
        v = batch.variants[0]
        sim, names = v.sim, v.sim.finger_names
        self.colours = finger_colours(names)
        for name in names:
            self.rec.style(f"/world/actual/{name}/tip", rr.Points3D.from_fields(colors=[self.colours[name]], radii=[0.002]))
            self.rec.style(f"/world/desired/{name}/tip", rr.Points3D.from_fields(colors=[DESIRED], radii=[0.0025]))
            self.rec.style(f"/plots/contact/{name}", rr.SeriesLines(colors=[self.colours[name]], names=[name]))
        for part in ("palm", "total"):
            self.rec.style(f"/plots/contact/{part}", rr.SeriesLines(colors=[self.colours[part]], names=[part]))
        # the desired paths in the palm's frame, under its body's entity: they move with the hand
        # (the plan holds the finger planes' angles fixed relative to the palm)
        v.reset_to_start()
        origin0, rot = sim.plane_frames()
        palm = sim.data.xpos[v.palm_body]
        palm_rot = sim.data.xmat[v.palm_body].reshape(3, 3)
        palm_entity = f"/world/bodies/{sim.model.body(v.palm_body).name}"
        for f, fp in v.plan.fingers.items():
            k = names.index(f)
            pts = np.vstack([fp.approach, fp.squeeze[None]])
            local = (origin0[k] + pts @ rot[k].T - palm) @ palm_rot  # world -> palm frame
            self.rec.static(f"{palm_entity}/desired/{f}/path", rr.LineStrips3D([local], colors=[DESIRED], radii=[0.0005]))
        self.trails = {f: [] for f in v.active}
        self.active, self.n_active = list(v.active), len(v.active)
        self.tip_sites = sim.hand.tip_sites[v.active_idx]
        self.buf = {k: [] for k in ("t", "qpos", "site_xpos", "xpos", "xmat", "sensordata", "desired")}
        self.rec.on_flush(self._flush)
        self._phase = -1

    def before_step(self, k: int) -> None:
        """A phase's first tick: an event at its simulated time."""
        b = self.batch
        phase = int(b.schedule.phase_now[0])
        if phase != self._phase and b.alive[0]:
            import rerun as rr

            self.rec.log_at("/events", float(b.state.time[0]), rr.TextLog(f"phase {PHASES[phase].name}"))
        self._phase = phase

    def after_step(self, k: int) -> None:
        """Every ``ticks_per_frame`` ticks a frame; at the end of a phase a flush (if one is due)."""
        b = self.batch
        if not b.alive[0]:
            return
        if k % self.ticks_per_frame == self.ticks_per_frame - 1:
            t_log = time.perf_counter()
            t = float(b.state.time[0])
            self._frame(k, t)
            if self.on_frame is not None:  # it renders the variant's sim.data: the batch's state, copied there
                b.batch.get_data(0, b.variants[0].sim.data)
                self.on_frame(t)
            if self.progress is not None:
                self.progress(t, PHASES[int(b.schedule.phase_now[0])].name)
            if self.timing is not None:
                self.timing.log += time.perf_counter() - t_log
        if b.schedule.last_now()[0]:
            self.rec.maybe_flush()

    def finish(self) -> None:
        import rerun as rr

        for f, trail in self.trails.items():
            if trail:
                self.rec.static(f"/world/actual/{f}/path", rr.LineStrips3D([np.array(trail)], colors=[self.colours[f]],
                                                                           radii=[0.0005]))

    # -- frames -----------------------------------------------------------------------------------
    def _frame(self, k: int, t: float) -> None:
        """Buffer one frame of simulation 0: copies of its state's rows, read at the flush."""
        b = self.batch
        st, buf = b.state, self.buf
        buf["t"].append(t)
        for key in ("qpos", "site_xpos", "xpos", "xmat", "sensordata"):
            buf[key].append(getattr(st, key)[0].copy())
        buf["desired"].append(b.schedule.targets_now()[: self.n_active])
        self.rec.frame_at(t, st.xpos[0], st.xquat[0])
        if b.schedule.phase_now[0] != 0 and (k // self.ticks_per_frame) % 5 == 0:
            tips = buf["site_xpos"][-1][self.tip_sites]
            for a, f in enumerate(self.active):
                self.trails[f].append(tips[a])

    def _flush(self) -> None:
        buf = self.buf
        if not buf.get("t"):
            return
        v = self.batch.variants[0]
        sim, names, rec, hand = v.sim, v.sim.finger_names, self.rec, v.sim.hand
        t = np.array(buf["t"])
        q = np.array(buf["qpos"])[:, hand.qpos]  # (T, F, 3)
        tips = np.array(buf["site_xpos"])[:, hand.tip_sites]  # (T, F, 3)
        _, _, forces = self.batch.sensors.decode(np.array(buf["sensordata"])[:, self.batch.sensors.record_columns])  # (T, F + 1)
        xpos = np.array(buf["xpos"])
        origin, rot = sim.plane_frames_at(xpos[:, hand.bases], np.array(buf["xmat"])[:, hand.bases])
        a_idx = v.active_idx
        desired = origin[:, a_idx] + np.einsum("taij,taj->tai", rot[:, a_idx], np.array(buf["desired"]))
        for k, name in enumerate(names):
            rec.send_points(f"/world/actual/{name}/tip", t, tips[:, k])
            rec.send_scalars(f"/plots/contact/{name}", t, forces[:, k])
            for j in range(3):
                rec.send_scalars(f"/plots/joints/{name}/theta{j + 1}", t, q[:, k, j])
        for a, f in enumerate(v.active):
            rec.send_points(f"/world/desired/{f}/tip", t, desired[:, a])
        rec.send_scalars("/plots/contact/palm", t, forces[:, -1])
        rec.send_scalars("/plots/contact/total", t, forces.sum(axis=1))
        rec.send_scalars("/plots/object/height", t, xpos[:, v.object_body, 2])
        for key in buf:
            buf[key] = []
