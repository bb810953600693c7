"""Offscreen frames from MuJoCo's renderer: for the README and, optionally, the recording.

Headless machines render through OSMesa (``MUJOCO_GL=osmesa``, Debian's ``libosmesa6``), which
handsim selects when there is no display; EGL works too where a GPU driver provides it.
"""

from __future__ import annotations

import os
import warnings

import mujoco
import numpy as np
import rerun as rr

from handsim.errors import HandsimError
from handsim.recording import Recorder
from handsim.sim import Simulation

__all__ = ["Camera", "CameraLogger"]


class Camera:
    """An offscreen renderer of one model; close it (or use ``with``) to free the GL context."""

    def __init__(self, model: mujoco.MjModel, width: int = 320, height: int = 240, camera: str | int | None = None) -> None:
        backend = os.environ.get("MUJOCO_GL", "default")
        try:
            with warnings.catch_warnings():  # GLFW warns on stderr before failing: the error below says it all
                warnings.simplefilter("ignore")
                self._renderer = mujoco.Renderer(model, height=height, width=width)
        except Exception as exc:  # the GL backend is only tried here
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise HandsimError(
                f"offscreen rendering is unavailable with MUJOCO_GL={backend} ({first}); use MUJOCO_GL=osmesa "
                "with Debian's libosmesa6 (apt-get install libosmesa6), or MUJOCO_GL=egl"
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
        self.recorder.log_at("/camera", t, rr.Image(frame).compress(jpeg_quality=85))

    def close(self) -> None:
        self.camera.close()
