"""Offscreen frames from MuJoCo's renderer: for the README and, optionally, the recording.

Headless machines render through EGL (Mesa's software renderer works without a GPU) or OSMesa;
:mod:`handsim.io.gl` chooses, before MuJoCo is imported. Importing this module chooses too, when
MuJoCo has not been imported yet; a failure to render shows only when a :class:`Camera` is made.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

from handsim.io.gl import INSTALL_HINT, RenderingUnavailable, select_backend

try:  # before mujoco's first import, which fixes the backend
    select_backend()
except RenderingUnavailable:
    pass  # Camera() says so, in one line

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import rerun as rr  # noqa: E402

from handsim.io.recording import CAMERA, Recorder  # noqa: E402
from handsim.physics.simulation import Simulation  # noqa: E402

__all__ = ["Camera", "CameraLogger"]


class Camera:
    """An offscreen renderer of one model; close it (or use ``with``) to free the GL context."""

    def __init__(self, model: mujoco.MjModel, width: int = 320, height: int = 240, camera: str | int | None = None) -> None:
        backend = os.environ.get("MUJOCO_GL", "glfw")
        try:
            with warnings.catch_warnings():  # GLFW warns on stderr before failing: the error below says it all
                warnings.simplefilter("ignore")
                self._renderer = mujoco.Renderer(model, height=height, width=width)
        except Exception as exc:  # the GL backend is only tried here
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise RenderingUnavailable(
                f"offscreen rendering is unavailable with MUJOCO_GL={backend} ({first}); {INSTALL_HINT}"
            ) from exc
        if camera is None and model.ncam > 0:
            camera = 0
        self.camera = camera if camera is not None else -1

    def render(self, data: mujoco.MjData) -> np.ndarray:
        """(H, W, 3) uint8 RGB frame of the current state."""
        self._renderer.update_scene(data, camera=self.camera)
        return self._renderer.render()

    def close(self) -> None:
        self._renderer.close()

    def __enter__(self) -> Camera:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class CameraLogger:
    """Logs rendered frames into a recording at ``rate`` frames per simulated second."""

    def __init__(self, sim: Simulation, recorder: Recorder, rate: float, width: int = 320, height: int = 240) -> None:
        self.sim = sim
        self.recorder = recorder
        self.period = 1.0 / rate
        self.next_t = 0.0
        self.camera = Camera(sim.model, width, height)

    def __call__(self, t: float) -> None:
        if t + 1e-12 < self.next_t:
            return
        self.next_t = t + self.period
        frame = self.camera.render(self.sim.data)
        self.recorder.log_at(CAMERA, t, rr.Image(frame).compress(jpeg_quality=85))

    def close(self) -> None:
        self.camera.close()


class VideoWriter:
    """Frames rendered at ``fps`` per simulated second, written as an animated GIF when closed
    (atomically: ``.partial`` then renamed), played at real time.

    Args:
        sim: the simulation whose ``data`` is rendered.
        path: the GIF to write.
        camera: the model's camera (default: "opposition" where the scene has it, else its first).
    """

    def __init__(self, sim: Simulation, path: Path, fps: float = 10.0, width: int = 640, height: int = 480,
                 camera: str | None = None) -> None:
        model = sim.model
        names = [model.camera(i).name for i in range(model.ncam)]
        chosen = camera if camera is not None else ("opposition" if "opposition" in names else None)
        self.sim, self.path, self.period = sim, Path(path), 1.0 / fps
        self.next_t = 0.0
        self.frames: list[np.ndarray] = []
        self.camera = Camera(model, width, height, camera=chosen)

    def __call__(self, t: float) -> None:
        if t + 1e-12 < self.next_t:
            return
        self.next_t = t + self.period
        self.frames.append(self.camera.render(self.sim.data))

    def close(self) -> None:
        self.camera.close()
        if not self.frames:
            return
        from PIL import Image  # Pillow comes with matplotlib

        images = [Image.fromarray(f).quantize(colors=128, method=Image.Quantize.MEDIANCUT) for f in self.frames]
        tmp = self.path.with_name(f".{self.path.name}.partial")
        images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:], duration=int(1000 * self.period),
                       loop=0, optimize=True)
        os.replace(tmp, self.path)
