"""Recordings play back in rerun's real viewer as a user sees them (headless; Vulkan through
Mesa's lavapipe on a machine without a GPU, Debian's mesa-vulkan-drivers, which .ci/run installs)."""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from handsim.io.playback import VIEWER_HINT, HeadlessViewer, vulkan_driver
from handsim.runner import run_scenario
from tests.conftest import ROOT

pytestmark = pytest.mark.skipif(vulkan_driver() is None, reason=f"no Vulkan driver: {VIEWER_HINT}")
SCENARIOS = tuple(sorted(p.stem for p in (ROOT / "scenarios").glob("*.toml")))  # every shipped one


def pixels(png: bytes) -> np.ndarray:
    import matplotlib.image

    return (matplotlib.image.imread(io.BytesIO(png), format="png")[..., :3] * 255).astype(int)  # (H, W, 3)


def object_rows(img: np.ndarray) -> np.ndarray:
    """Rows of the object's pixels (green: its colour, 0.2 0.6 0.3, shaded)."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return np.nonzero((g > 80) & (g > 1.3 * r) & (g > 1.3 * b))[0]


def finger_columns(img: np.ndarray) -> np.ndarray:
    """Columns of the finger's pixels (skin: 0.93 0.78 0.66, lit and shaded: its hue, g/r ~0.84 and
    b/r ~0.71, not the orange desired path's, 0.58 and 0.08)."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return np.nonzero((r > 90) & (g < r) & (b < g) & (g > 0.72 * r) & (b > 0.55 * r))[1]


@pytest.fixture(scope="module")
def recordings(tmp_path_factory) -> dict[str, tuple[Path, dict]]:
    out = {}
    for name in SCENARIOS:
        o = run_scenario(ROOT / "scenarios" / f"{name}.toml", tmp_path_factory.mktemp(name) / "run", show_progress=False)
        out[name] = (o.recording, o.summary)
    return out


@pytest.fixture(scope="module")
def viewer():
    with HeadlessViewer() as v:
        yield v


@pytest.mark.parametrize("name", SCENARIOS)
def test_every_shipped_recording_plays_back_in_the_real_viewer(viewer, recordings, name: str) -> None:
    path, summary = recordings[name]
    state = viewer.open(path)
    start, end = viewer.span(state)
    rate = 1 / 100  # [s] the recordings' frame period
    assert start == pytest.approx(0.0, abs=rate) and end == pytest.approx(summary["timing"]["sim_s"], abs=rate)
    views = {v.name: v for v in state.views}
    finger = name.startswith("paper_curve")
    # the default blueprint: a 3D view and three plots; a hand's joint angles a tab a finger (one shown)
    tabs = 0 if finger else len(summary["metrics"]["coupling_max_error_rad"])
    assert len(views) == (4 if finger else 3 + tabs), sorted(views)
    own = "Fig. 4: fingertip x, y [m]" if finger else "contact normal force [N]"
    assert own in views, f"the recording's own layout, not another's: {sorted(views)}"
    for v in views.values():
        assert v.visible and not v.reports, (v.name, v.reports)
    assert sum(n.startswith("joint angles [rad]: ") for n in views) == tabs
    (view3d,) = [v for v in state.views if v.view_class == "3D"]
    viewer.seek("start", state)
    first = pixels(viewer.png(view3d.view_id))
    viewer.seek("end", state)
    last = pixels(viewer.png(view3d.view_id))
    if finger:  # the tip travels from x = 0.1 m to 0: the finger's right edge moves left
        a, b = finger_columns(first), finger_columns(last)
        assert len(a) > 500 and len(b) > 500
        assert np.percentile(b, 99) < np.percentile(a, 99) - 0.05 * first.shape[1]
    else:  # lifted 12 cm: the object's region moves up the picture
        a, b = object_rows(first), object_rows(last)
        assert len(a) > 500 and len(b) > 500
        assert np.median(b) < np.median(a) - 0.05 * first.shape[0]


def test_view_screenshot_saves_what_the_viewer_shows(recordings, tmp_path: Path) -> None:
    path, _ = recordings["paper_curve"]
    out = tmp_path / "end.png"
    cmd = [sys.executable, "-m", "handsim", "view", "--screenshot", str(out), str(path.parent), "--at", "end"]
    res = subprocess.run(cmd, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    img = pixels(out.read_bytes())
    assert img.shape[0] >= 900 and img.shape[1] >= 1400 and img.std() > 10
    again = subprocess.run(cmd, capture_output=True, text=True)
    assert again.returncode == 2 and "pass --force" in again.stderr  # never overwritten silently
    bad = subprocess.run(cmd[:-1] + ["9999"] + ["--force"], capture_output=True, text=True)
    assert bad.returncode == 2 and "outside the recording's sim_time" in bad.stderr
    assert json.loads((path.parent / "summary.json").read_text())["ok"]


def test_connect_streams_the_run_live_with_the_recordings_entities_and_layout(viewer, tmp_path: Path) -> None:
    url = f"rerun+http://127.0.0.1:{viewer.port}/proxy"
    out = tmp_path / "live"
    res = subprocess.run([sys.executable, "-m", "handsim", "run", str(ROOT / "scenarios" / "pinch_sphere.toml"), "--out",
                          str(out), "--connect", url], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    state = viewer.client.get_state()
    live = [r for r in state.recordings if r.store_id.startswith("Recording:handsim_grasp")]
    assert live, [r.store_id for r in state.recordings]
    streamed = next(t for t in live[-1].timelines if t.name == "sim_time")
    summary = json.loads((out / "summary.json").read_text())
    assert streamed.end / 1e9 == pytest.approx(summary["timing"]["sim_s"], abs=0.01)
    from handsim.io.recording import read_recording

    on_disk = read_recording(out / "recording.rrd")  # the file is written as well, whole
    assert "/world/bodies/object" in on_disk and "/plots/contact/total" in on_disk


def test_a_run_without_live_flags_opens_no_connection(tmp_path: Path) -> None:
    import signal
    import time

    import psutil

    long = tmp_path / "long.toml"
    text = (ROOT / "scenarios" / "pinch_sphere.toml").read_text().replace('model = "../models', f'model = "{ROOT}/models')
    long.write_text(text.replace("hold = 2.0 ", "hold = 600.0 "))
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "handsim", "run", str(long), "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while not (out / ".recording.rrd.partial").exists():
            assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
            time.sleep(0.05)
        time.sleep(1.0)  # mid-run
        conns = psutil.Process(proc.pid).net_connections(kind="inet")
        assert conns == [], conns
    finally:
        proc.send_signal(signal.SIGINT)
        proc.communicate(timeout=60)
    assert proc.returncode == 130


def test_a_run_that_logs_camera_frames_shows_them_in_an_image_view(viewer, tmp_path: Path) -> None:
    """With ``--camera`` the default layout has an image view of the rendered frames beside the
    3D view (without, none: a view of nothing would only take room)."""
    from handsim.io import gl

    if not (gl.backend_loads("egl") or gl.backend_loads("osmesa")):
        pytest.skip("no offscreen GL backend here (neither EGL nor OSMesa loads): nothing to render with")
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "MUJOCO_GL")}
    out = tmp_path / "run"
    res = subprocess.run([sys.executable, "-m", "handsim", "run", str(ROOT / "scenarios" / "paper_curve.toml"), "--out",
                          str(out), "--camera"], capture_output=True, text=True, env=env)
    assert res.returncode == 0, res.stderr
    views = {v.name: v for v in viewer.open(out / "recording.rrd").views}
    assert "camera (MuJoCo)" in views and views["camera (MuJoCo)"].view_class == "2D", sorted(views)
    assert not views["camera (MuJoCo)"].reports
