"""Recording a run with rerun, offscreen, to a file that ``rerun FILE`` plays back.

Per-frame data are buffered in numpy and sent in bulk with ``send_columns`` whenever the runner
flushes (after each target, and at the end or on an interrupt), so logging costs little and a
stopped run keeps what it had flushed. Time runs on the ``sim_time`` timeline (simulated
seconds).
"""

from __future__ import annotations

import time
import uuid
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from handsim.io.meshes import BodyMesh, body_meshes
from handsim.physics.simulation import Simulation

__all__ = ["Recorder", "TIMELINE", "layout"]

TIMELINE = "sim_time"


def camera_eye(sim: Simulation, camera: str) -> rrb.EyeControls3D:
    """The 3D view's eye where the model's camera is: its position and up, looking along its axis
    at the point nearest the model's centre (``<statistic center>``)."""
    m = sim.model
    import mujoco

    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    cid = m.camera(camera).id
    pos = d.cam_xpos[cid].copy()
    axes = d.cam_xmat[cid].reshape(3, 3)  # columns: the camera's x, y (up) and z (backwards)
    forward, up = -axes[:, 2], axes[:, 1]
    target = pos + max(0.05, float((m.stat.center - pos) @ forward)) * forward
    return rrb.EyeControls3D(position=pos.tolist(), look_target=target.tolist(), eye_up=up.tolist())


CAMERA = "/camera"  # MuJoCo-rendered frames (``handsim.io.render.CameraLogger``)


def layout(view: str, plots: Sequence[tuple[str, str | list[tuple[str, str]]]], eye: rrb.EyeControls3D | None = None,
           camera: bool = False) -> rrb.Blueprint:
    """The default viewer layout: a 3D view of /world (above the rendered frames, when the run
    logs them) beside a column of time-series plots.

    Args:
        view: the 3D view's title.
        plots: (title, entity origin) of each plot, top to bottom; an origin may be a list of
            (tab title, origin): tabs of plots, each with a legend of its own (a hand's joints).
        eye: where the 3D view looks from (``camera_eye``); None: the viewer's own framing.
        camera: the run logs rendered frames at ``CAMERA``: an image view for them.
    """
    def plot(title: str, origin: str | list[tuple[str, str]]) -> rrb.TimeSeriesView | rrb.Tabs:
        if isinstance(origin, str):
            return rrb.TimeSeriesView(name=title, origin=origin)
        return rrb.Tabs(*(rrb.TimeSeriesView(name=f"{title}: {tab}", origin=o) for tab, o in origin))

    space: rrb.Spatial3DView | rrb.Vertical = rrb.Spatial3DView(name=view, origin="/world", eye_controls=eye)
    if camera:
        space = rrb.Vertical(space, rrb.Spatial2DView(name="camera (MuJoCo)", origin=CAMERA), row_shares=[3, 2])
    return rrb.Blueprint(
        rrb.Horizontal(space, rrb.Vertical(*(plot(title, origin) for title, origin in plots)), column_shares=[3, 2]),
        collapse_panels=True,
    )


class Recorder:
    """Buffers a run's data and writes them to an .rrd file.

    Args:
        path: the .rrd file to write (streamed as the run goes).
        sim: the simulation whose bodies are drawn as meshes.
        blueprint: the default layout of the viewer.
        application_id: rerun application id (the viewer keeps one blueprint per application).
        meshes: the bodies' meshes, if already built from the model (``body_meshes``); else built here.
        live: a viewer's gRPC URL (``rerun+http://HOST:PORT/proxy``) to stream to as well, beside
            the file; None: the file only, and no connection is opened.
    """

    def __init__(self, path: Path, sim: Simulation, blueprint: rrb.Blueprint, application_id: str = "handsim",
                 flush_interval: float = 2.0, meshes: list[BodyMesh] | None = None, live: str | None = None) -> None:
        self.path = Path(path)
        self.flush_interval = flush_interval  # [s] of wall time between sends of the buffers
        self._last_flush = time.perf_counter()
        self.sim = sim
        self.rec = rr.RecordingStream(application_id, recording_id=uuid.uuid4())
        if live is None:
            self.rec.save(str(self.path), default_blueprint=blueprint)
        else:
            self.rec.set_sinks(rr.FileSink(str(self.path)), rr.GrpcSink(live), default_blueprint=blueprint)
        self._scalars: dict[str, tuple[list[float], list[float]]] = defaultdict(lambda: ([], []))
        self._points: dict[str, tuple[list[float], list[np.ndarray]]] = defaultdict(lambda: ([], []))
        self._frames_t: list[float] = []
        self._frames_pos: list[np.ndarray] = []
        self._frames_quat: list[np.ndarray] = []
        self._flush_hooks: list = []
        self.meshes = meshes if meshes is not None else body_meshes(sim.model)
        ids = [m.body_id for m in self.meshes]
        # a slice when the bodies are contiguous (they usually are): a cheaper copy every frame
        contiguous = bool(ids) and ids == list(range(ids[0], ids[-1] + 1))
        self._mesh_bodies: slice | np.ndarray = slice(ids[0], ids[-1] + 1) if contiguous else np.array(ids, dtype=int)
        self.rec.log("/world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        for m in self.meshes:
            self.rec.log(
                f"/world/bodies/{m.name}",
                rr.Mesh3D(vertex_positions=m.vertices, triangle_indices=m.faces, vertex_normals=m.normals,
                          vertex_colors=m.colors),  # normals: the viewer shades (lights) the hand
                static=True,
            )

    # -- buffered per-frame data --------------------------------------------------------------
    def frame(self) -> None:
        """Buffer the pose of every body with a mesh at the current simulated time."""
        d = self.sim.data
        self.frame_at(d.time, d.xpos, d.xquat)

    def frame_at(self, t: float, xpos: np.ndarray, xquat: np.ndarray) -> None:
        """Buffer the body poses (nbody, 3) [m] and (nbody, 4) wxyz of a state at time t [s]
        (from a batch's arrays, say)."""
        self._frames_t.append(t)
        self._frames_pos.append(xpos[self._mesh_bodies].copy())
        self._frames_quat.append(xquat[self._mesh_bodies].copy())

    def scalar(self, entity: str, t: float, value: float) -> None:
        ts, vs = self._scalars[entity]
        ts.append(t)
        vs.append(float(value))

    def point(self, entity: str, t: float, xyz: np.ndarray) -> None:
        ts, ps = self._points[entity]
        ts.append(t)
        ps.append(np.asarray(xyz, dtype=float))

    def on_flush(self, hook) -> None:  # noqa: ANN001 - a callable taking no argument
        """Register a task's own buffers, sent (with ``send_scalars``/``send_points``) at each flush."""
        self._flush_hooks.append(hook)

    def send_scalars(self, entity: str, t: np.ndarray, values: np.ndarray) -> None:
        """Send a whole series now: t (T,) [s], values (T,)."""
        self.rec.send_columns(entity, indexes=[rr.TimeColumn(TIMELINE, duration=t)],
                              columns=rr.Scalars.columns(scalars=values))

    def send_points(self, entity: str, t: np.ndarray, xyz: np.ndarray) -> None:
        """Send one point per time: t (T,) [s], xyz (T, 3) [m]."""
        self.rec.send_columns(entity, indexes=[rr.TimeColumn(TIMELINE, duration=t)],
                              columns=rr.Points3D.columns(positions=xyz))

    # -- direct logging -----------------------------------------------------------------------
    def style(self, entity: str, *parts: rr.AsComponents) -> None:
        self.rec.log(entity, *parts, static=True)

    def log_at(self, entity: str, t: float, *parts: rr.AsComponents) -> None:
        self.rec.set_time(TIMELINE, duration=t)
        self.rec.log(entity, *parts)

    def static(self, entity: str, *parts: rr.AsComponents) -> None:
        self.rec.log(entity, *parts, static=True)

    # -- output -------------------------------------------------------------------------------
    def maybe_flush(self) -> None:
        """Send the buffers if ``flush_interval`` wall seconds passed since the last send."""
        if time.perf_counter() - self._last_flush >= self.flush_interval:
            self.flush()

    def flush(self) -> None:
        """Send everything buffered since the last flush (non-blocking; ``close`` waits for it)."""
        self._last_flush = time.perf_counter()
        for hook in self._flush_hooks:
            hook()
        if self._frames_t:
            t = np.array(self._frames_t)
            pos = np.stack(self._frames_pos, axis=1)  # (B, T, 3)
            quat = np.stack(self._frames_quat, axis=1)[..., [1, 2, 3, 0]]  # wxyz -> xyzw
            index = [rr.TimeColumn(TIMELINE, duration=t)]
            for k, m in enumerate(self.meshes):
                self.rec.send_columns(
                    f"/world/bodies/{m.name}", indexes=index,
                    columns=rr.Transform3D.columns(translation=pos[k], quaternion=quat[k]),
                )
            self._frames_t, self._frames_pos, self._frames_quat = [], [], []
        for entity, (ts, vs) in self._scalars.items():
            if ts:
                self.send_scalars(entity, np.array(ts), np.array(vs))
        self._scalars.clear()
        for entity, (ts, ps) in self._points.items():
            if ts:
                self.send_points(entity, np.array(ts), np.array(ps))
        self._points.clear()

    def close(self) -> None:
        """Flush and finish the file (footer written)."""
        self.flush()
        self.rec.flush()
        self.rec.disconnect()


def read_recording(path: str | Path) -> dict[str, dict[str, tuple[np.ndarray, list]]]:
    """Read an .rrd back: {entity: {component: (times [s] or empty for static, values)}}.

    For tests and checks; values come back as Python lists per row (rerun stores positions as
    float32).
    """
    from rerun.chunk import RrdReader

    out: dict[str, dict[str, tuple[list, list]]] = defaultdict(lambda: defaultdict(lambda: ([], [])))
    for chunk in RrdReader(str(path)).stream().collect().stream().to_chunks():
        if str(chunk.entity_path).startswith("/__"):  # recording properties, not data
            continue
        batch = chunk.to_record_batch()
        names = batch.schema.names
        times = batch.column(TIMELINE).cast("int64").to_pylist() if TIMELINE in names else None  # [ns]
        for name in names:
            if name in (TIMELINE, "rerun.controls.RowId", "log_time", "log_tick"):  # rerun's own timelines
                continue
            ts, vs = out[str(chunk.entity_path)][name]
            vs.extend(batch.column(name).to_pylist())
            if times is not None:
                ts.extend(times)
    result: dict[str, dict[str, tuple[np.ndarray, list]]] = {}
    for entity, comps in out.items():
        result[entity] = {}
        for name, (ts, vs) in comps.items():
            t = np.array([x / 1e9 if x is not None else np.nan for x in ts]) if ts else np.array([])
            if len(t) == len(vs) and len(t):
                order = np.argsort(t, kind="stable")
                t, vs = t[order], [vs[i] for i in order]
            result[entity][name] = (t, vs)
    return result
