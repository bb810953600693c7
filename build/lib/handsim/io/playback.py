"""Recordings played back in rerun's real viewer, headless: what a user sees, as pictures.

rerun-sdk ships a native viewer that runs without a window (``rerun --headless``) and a client
that drives it (``rerun.experimental.ViewerClient``: open, get_state, set_time, screenshots). It
renders with wgpu; on a machine without a GPU, Vulkan through Mesa's lavapipe (Debian's
``mesa-vulkan-drivers``) does it on the CPU. The binary is started here, not through the ``rerun``
script (a wrapper whose child outlives it), bound to 127.0.0.1, and ended by its PID.

    with HeadlessViewer() as viewer:
        state = viewer.open("runs/paper/recording.rrd")
        viewer.screenshot("end.png", at="end")
"""

from __future__ import annotations

import glob
import os
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Any

from handsim.errors import HandsimError
from handsim.io.viewer import _free_port, viewer_binary

__all__ = ["HeadlessViewer", "vulkan_driver", "TIMELINE", "VIEWER_HINT"]

TIMELINE = "sim_time"
VIEWER_HINT = ("rerun's headless viewer renders with Vulkan: on a machine without a GPU install Mesa's software "
               "driver, apt-get install mesa-vulkan-drivers")
_ICD_DIRS = ("/usr/share/vulkan/icd.d", "/etc/vulkan/icd.d", "/usr/local/share/vulkan/icd.d")


def vulkan_driver() -> str | None:
    """The first Vulkan driver manifest (ICD) installed here, lavapipe's preferred; None if none."""
    found = sorted(f for d in _ICD_DIRS for f in glob.glob(os.path.join(d, "*.json")))
    software = [f for f in found if "lvp" in os.path.basename(f)]
    chosen = software or found
    return chosen[0] if chosen else None


class HeadlessViewer:
    """rerun's native viewer without a window, on a free port of 127.0.0.1.

    Args:
        size: the window's size in logical points (screenshots are this size).
        start_timeout: how long the viewer may take to answer [s].
    """

    def __init__(self, size: tuple[int, int] = (1600, 1000), start_timeout: float = 30.0) -> None:
        icd = vulkan_driver()
        if icd is None:
            raise HandsimError(f"no Vulkan driver here; {VIEWER_HINT}")
        from rerun.experimental import ViewerClient

        self.port = _free_port()
        env = os.environ | {"WGPU_BACKEND": "vulkan"}
        if "lvp" in os.path.basename(icd):  # the software driver: never a GPU driver that cannot start
            env["VK_ICD_FILENAMES"] = icd
        self._log = tempfile.TemporaryFile("w+")
        self._proc = subprocess.Popen(
            [str(viewer_binary()), "--headless", "--bind", "127.0.0.1", "--port", str(self.port),
             "--window-size", f"{size[0]}x{size[1]}", "--hide-welcome-screen"],
            stdin=subprocess.DEVNULL, stdout=self._log, stderr=subprocess.STDOUT, env=env, start_new_session=True)
        deadline = time.monotonic() + start_timeout
        last: Exception | None = None
        while time.monotonic() < deadline:
            if self._proc.poll() is not None:
                break
            try:
                self.client = ViewerClient.connect(f"rerun+http://127.0.0.1:{self.port}/proxy")
                self.client.get_state()
                return
            except Exception as exc:  # not answering yet
                last = exc
                time.sleep(0.2)
        self.close()
        raise HandsimError(f"rerun's headless viewer did not start ({self._last_line() or last}); {VIEWER_HINT}")

    def _last_line(self) -> str:
        self._log.seek(0)
        lines = [x.strip() for x in self._log.read().splitlines() if x.strip()]
        return lines[-1] if lines else ""

    def open(self, path: str | Path, timeout: float = 30.0) -> Any:
        """Open a recording and wait until it has loaded and is the one shown (not a recording
        opened before it); returns the viewer's state."""
        opened = set(self.client.open(str(Path(path).resolve())).store_ids)
        deadline = time.monotonic() + timeout
        while True:
            state = self.client.get_state()
            rec = self._active(state)
            if (rec is not None and (not opened or state.active_recording in opened) and not state.loading
                    and any(t.name == TIMELINE for t in rec.timelines) and state.views):
                return state
            if time.monotonic() > deadline:
                raise HandsimError(f"the viewer did not finish loading {path} within {timeout:.0f} s")
            time.sleep(0.2)

    @staticmethod
    def _active(state: Any) -> Any:
        """The recording the viewer shows (the last opened where none is marked active)."""
        for rec in state.recordings:
            if rec.store_id == state.active_recording:
                return rec
        return state.recordings[-1] if state.recordings else None

    def span(self, state: Any) -> tuple[float, float]:
        """The ``sim_time`` timeline's start and end [s] in a state."""
        t = next(t for t in self._active(state).timelines if t.name == TIMELINE)
        return t.start / 1e9, t.end / 1e9

    def seek(self, at: str | float, state: Any) -> float:
        """Pause at ``at``: seconds of simulated time, or "start" / "end"; returns the time [s]."""
        start, end = self.span(state)
        t = start if at == "start" else end if at == "end" else float(at)
        if not start - 1e-9 <= t <= end + 1e-9:
            raise HandsimError(f"--at {at} is outside the recording's sim_time, {start:g} .. {end:g} s")
        self.client.set_time(TIMELINE, duration=t, play_state="paused")
        time.sleep(0.3)  # a few frames to draw the new time
        return t

    def screenshot(self, out: str | Path, view_id: str | None = None) -> Path:
        """Save the whole viewer, or one view, as a PNG."""
        out = Path(out).resolve()
        self.client.save_screenshot(str(out), view_id=view_id)
        return out

    def png(self, view_id: str | None = None) -> bytes:
        """A screenshot as PNG bytes."""
        return self.client.take_screenshot(view_id)

    def close(self) -> None:
        if self._proc.poll() is None:
            self._proc.terminate()
            try:
                self._proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self._proc.kill()
                self._proc.wait()
        self._log.close()

    def __enter__(self) -> HeadlessViewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
