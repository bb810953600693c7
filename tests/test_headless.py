"""A fresh headless machine: no display and no OpenGL library must stop nothing but rendering.

The machines this runs on may have GL libraries (installed by hand, or Mesa's EGL in the base
image), so the proof hides them: as root, ``unshare -m`` gives a subprocess its own mount table,
in which /dev/null is bound over every libEGL, libGL, libGLX, libOpenGL and libOSMesa file that
``ldconfig -p`` lists. In there the library exists but cannot be loaded, as on a machine without it.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from handsim.io import gl
from handsim.io.recording import read_recording
from tests.conftest import MODELS, ROOT

PAPER = ROOT / "scenarios" / "paper_curve.toml"
PINCH = ROOT / "scenarios" / "pinch_sphere.toml"
HANDSIM = [sys.executable, "-m", "handsim"]
_GL = re.compile(r"^\s*(lib(EGL|GL|GLX|OpenGL|OSMesa)[^\s]*\.so[^\s]*)\s.*=>\s*(\S+)$")


def gl_library_files() -> list[str]:
    """The real files behind every GL library the dynamic linker knows of."""
    out = subprocess.run(["ldconfig", "-p"], capture_output=True, text=True, check=True).stdout
    files = {os.path.realpath(m.group(3)) for line in out.splitlines() if (m := _GL.match(line))}
    return sorted(f for f in files if os.path.isfile(f))


def _can_hide() -> str | None:
    if os.geteuid() != 0:
        return "hiding libraries needs root (unshare -m and bind mounts)"
    if shutil.which("unshare") is None or shutil.which("ldconfig") is None:
        return "needs unshare(1) and ldconfig"
    return None


needs_hiding = pytest.mark.skipif(_can_hide() is not None, reason=_can_hide() or "")


def without_gl(*cmd: str, env: dict[str, str] | None = None, timeout: float = 300) -> subprocess.CompletedProcess:
    """Run ``cmd`` with every GL library hidden, no DISPLAY and no MUJOCO_GL (unless ``env`` sets it)."""
    mounts = "; ".join(f"mount --bind /dev/null {f}" for f in gl_library_files())
    base = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "MUJOCO_GL", "PYOPENGL_PLATFORM")}
    script = f'{mounts + ";" if mounts else ""} exec "$@"'
    return subprocess.run(["unshare", "-m", "sh", "-c", script, "sh", *cmd], capture_output=True, text=True,
                          env=base | (env or {}), timeout=timeout, cwd=ROOT)


def absolute(text: str) -> str:
    return text.replace('model = "../models', f'model = "{MODELS}')


@needs_hiding
def test_the_hiding_really_leaves_no_gl_backend() -> None:
    probe = "from handsim.io import gl; print(gl.backend_loads('egl'), gl.backend_loads('osmesa'))"
    res = without_gl(sys.executable, "-c", probe)
    assert res.returncode == 0, res.stderr
    assert res.stdout.split() == ["False", "False"]


@needs_hiding
def test_import_handsim_and_ik_need_no_gl_even_with_a_broken_mujoco_gl() -> None:
    code = "import handsim, ik, handsim.io.gl, sys; assert 'mujoco' not in sys.modules; print('ok')"
    res = without_gl(sys.executable, "-c", code, env={"MUJOCO_GL": "osmesa"})
    assert res.returncode == 0 and res.stdout.strip() == "ok", res.stderr


@needs_hiding
@pytest.mark.parametrize("user_gl", [None, "osmesa", "egl"])
def test_paper_scenario_runs_without_any_gl_library(tmp_path: Path, user_gl) -> None:
    out = tmp_path / "run"
    res = without_gl(*HANDSIM, "run", str(PAPER), "--out", str(out), env={"MUJOCO_GL": user_gl} if user_gl else None)
    assert res.returncode == 0, res.stderr
    assert "Traceback" not in res.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["ok"] and (out / "recording.rrd").is_file()


@needs_hiding
def test_grasp_and_ik_run_without_any_gl_library(tmp_path: Path) -> None:
    short = tmp_path / "pinch.toml"
    short.write_text(absolute(PINCH.read_text()))
    res = without_gl(*HANDSIM, "run", str(short), "--out", str(tmp_path / "grasp"))
    assert res.returncode == 0, res.stderr
    assert json.loads((tmp_path / "grasp" / "summary.json").read_text())["ok"]
    res = without_gl(*HANDSIM, "ik", "0.08", "0.04", "--json")
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout)["converged"]


@needs_hiding
@pytest.mark.parametrize("user_gl", [None, "osmesa"])
def test_camera_without_any_gl_library_exits_2_with_one_line_and_writes_nothing(tmp_path: Path, user_gl) -> None:
    out = tmp_path / "run"
    res = without_gl(*HANDSIM, "run", str(PAPER), "--out", str(out), "--camera",
                     env={"MUJOCO_GL": user_gl} if user_gl else None)
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "apt-get install" in lines[0], res.stderr
    assert ("neither EGL nor OSMesa loads" if user_gl is None else "MUJOCO_GL=osmesa but libOSMesa") in lines[0]
    assert not out.exists()


@needs_hiding
def test_make_figures_without_any_gl_library_exits_2_with_one_line() -> None:
    res = without_gl(sys.executable, str(ROOT / "docs" / "make_figures.py"), "--out", "/nonexistent-never-written")
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "neither EGL nor OSMesa loads" in lines[0] and "apt-get install" in lines[0], res.stderr


@pytest.mark.skipif(not (gl.backend_loads("egl") or gl.backend_loads("osmesa")),
                    reason="no offscreen GL backend here (neither EGL nor OSMesa loads): nothing to render with")
def test_camera_frames_are_rendered_headless_where_a_backend_loads(tmp_path: Path) -> None:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "MUJOCO_GL")}
    out = tmp_path / "run"
    res = subprocess.run([*HANDSIM, "run", str(PAPER), "--out", str(out), "--camera"], capture_output=True, text=True,
                         env=env)
    assert res.returncode == 0, res.stderr
    rec = read_recording(out / "recording.rrd")
    times, blobs = rec["/camera"]["EncodedImage:blob"]
    sim_s = json.loads((out / "summary.json").read_text())["timing"]["sim_s"]
    assert len(blobs) >= int(5 * sim_s)  # 5 frames per simulated second, the scenario default
    assert len({bytes(b[0]) for b in blobs}) > 1, "the finger moves: the frames differ"


@pytest.mark.skipif(not (gl.backend_loads("egl") or gl.backend_loads("osmesa")),
                    reason="no offscreen GL backend here (neither EGL nor OSMesa loads): nothing to render with")
def test_video_is_written_for_a_run_at_640x480_and_ten_frames_per_simulated_second(tmp_path: Path) -> None:
    from PIL import Image

    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "MUJOCO_GL")}
    out = tmp_path / "run"
    res = subprocess.run([*HANDSIM, "run", str(PAPER), "--out", str(out), "--video"], capture_output=True, text=True, env=env)
    assert res.returncode == 0, res.stderr
    sim_s = json.loads((out / "summary.json").read_text())["timing"]["sim_s"]
    gif = Image.open(out / "video.gif")
    assert gif.size == (640, 480)
    assert abs(gif.n_frames - 10 * sim_s) <= 2
    gif.seek(0)
    first = gif.convert("RGB").tobytes()
    gif.seek(gif.n_frames - 1)
    assert gif.convert("RGB").tobytes() != first, "the finger moved"
    assert not list(out.glob(".*partial*"))
