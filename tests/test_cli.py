"""The command line: results on stdout, one-line errors with exit code 2, never a traceback."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from handsim.cli import main
from ik import Finger
from tests.conftest import ROOT

PAPER = ROOT / "scenarios" / "paper_curve.toml"
HAND = ROOT / "models" / "hand" / "hand.xml"


def handsim(*args: str, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "handsim.cli", *args], capture_output=True, text=True, cwd=cwd)


def test_ik_prints_angles_error_and_iterations_as_json(tmp_path, paper_finger: Finger) -> None:
    out = handsim("ik", "0.08", "0.04", "--json", cwd=tmp_path)  # from another directory: default model still found
    assert out.returncode == 0, out.stderr
    res = json.loads(out.stdout)
    assert res["converged"] and res["error_m"] <= 5e-4 and res["iterations"] >= 1
    tip = paper_finger.forward([res["theta_rad"]])[0, :2]
    assert abs(tip[0] - 0.08) <= 5e-4 and abs(tip[1] - 0.04) <= 5e-4
    assert res["theta_rad"][2] == pytest.approx(0.62 * res["theta_rad"][1], abs=1e-15)


def test_camera_without_a_gl_backend_exits_2_before_writing(tmp_path) -> None:
    env = {k: v for k, v in os.environ.items() if k != "DISPLAY"} | {"MUJOCO_GL": "glx"}  # GLX needs a display
    out = tmp_path / "run"
    res = subprocess.run([sys.executable, "-m", "handsim.cli", "run", str(PAPER), "--out", str(out), "--camera"],
                         capture_output=True, text=True, env=env)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    # with libGL present GLX fails for want of a display; without it handsim says so before trying
    assert ("offscreen rendering is unavailable with MUJOCO_GL=glx" in lines[0]
            or "MUJOCO_GL=glx but libGL cannot be loaded" in lines[0]), res.stderr
    assert not out.exists()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("ik", "0.3", "0.0"), "reachable distances are"),
        (("ik", "nan", "0.0"), "not finite"),
        (("ik", "abc", "0.0"), "not a number"),
        (("ik", "0.08", "0.04", "--model", "missing.xml"), "does not exist"),
        (("ik", "0.08", "0.04", "--finger", "index"), "no finger 'index': it is a single finger; leave out --finger"),
        (("ik", "0.08", "0.04", "--model", str(HAND)), "has several fingers; choose one with --finger NAME, one of: 'index',"),
        (("ik", "0.08", "0.04", "--model", str(HAND), "--finger", "pinky"), "no finger 'pinky'; choose one with --finger NAME"),
        (("view", "--web", "missing", "--port", "0"), "must be in 1..65535"),
        (("run", str(PAPER), "--out", "o", "--connect", "rerun+http://127.0.0.1:9/proxy"), "no viewer answers at"),
        (("run", str(PAPER), "--out", "o", "--connect", "http://x"), "must look like rerun+http://HOST:PORT/proxy"),
        (("ik", "0.08", "0.04", "--tolerance", "-1"), "must be > 0"),
        (("frobnicate",), "invalid choice"),
        (("view", "missing/recording.rrd"), "does not exist"),
    ],
)
def test_bad_input_exits_2_with_one_line(args, message, tmp_path) -> None:
    out = handsim(*args, cwd=tmp_path)
    assert out.returncode == 2
    assert "Traceback" not in out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], out.stderr


def _read_only_dir(tmp_path):
    """A directory the run cannot write into: a read-only bind mount as root (root ignores mode
    bits), mode 0555 otherwise. Returns the command prefix that sees it read-only."""
    ro = tmp_path / "ro"
    ro.mkdir()
    if os.geteuid() == 0:
        if shutil.which("unshare") is None:
            pytest.skip("as root, a read-only directory needs unshare(1) and a read-only bind mount")
        return ro, ["unshare", "-m", "sh", "-c", f"mount --bind {ro} {ro} && mount -o remount,ro,bind {ro} && exec \"$@\"", "sh"]
    ro.chmod(0o555)
    return ro, []


@pytest.mark.parametrize("case", ["inside /proc", "under a file", "is a file", "read-only", "not empty"])
def test_unusable_output_directory_exits_2_naming_path_and_cause_and_writes_nothing(tmp_path, case) -> None:
    prefix: list[str] = []
    a_file = tmp_path / "notes.txt"
    a_file.write_text("mine")
    if case == "inside /proc":
        out, cause = "/proc/handsim-test-out", "inside /proc, a kernel file system"
    elif case == "under a file":
        out, cause = str(a_file / "sub"), "is not a directory"
    elif case == "is a file":
        out, cause = str(a_file), "exists and is not a directory"
    elif case == "read-only":
        ro, prefix = _read_only_dir(tmp_path)
        out = str(ro / "run")
        cause = "cannot be created: " + ("Read-only file system" if prefix else "Permission denied")
    else:
        full = tmp_path / "full"
        full.mkdir()
        (full / "summary.json").write_text("{}")
        out, cause = str(full), "exists; pass --force"
    before = sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*"))
    res = subprocess.run([*prefix, sys.executable, "-m", "handsim", "run", str(PAPER), "--out", out],
                         capture_output=True, text=True)
    assert res.returncode == 2, res.stderr
    assert "Traceback" not in res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and out in lines[0] and cause in lines[0], res.stderr
    assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*")) == before  # nothing written
    assert a_file.read_text() == "mine"


def test_version_is_the_packages_version() -> None:
    from importlib.metadata import version

    out = handsim("--version")
    assert out.returncode == 0 and out.stdout.strip() == f"handsim {version('handsim')}"


def test_spawn_without_a_display_says_so_and_names_connect(tmp_path) -> None:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    res = subprocess.run([sys.executable, "-m", "handsim", "run", str(PAPER), "--out", str(tmp_path / "o"), "--spawn"],
                         capture_output=True, text=True, env=env)
    assert res.returncode == 2 and "no display for --spawn" in res.stderr and "--connect" in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1 and not (tmp_path / "o").exists()


def test_native_viewer_without_a_display_says_so_and_names_the_web_viewer(tmp_path) -> None:
    rec = tmp_path / "recording.rrd"
    rec.write_bytes(b"RRF2" + bytes(60))  # only its header matters before the display check
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    res = subprocess.run([sys.executable, "-m", "handsim", "view", str(tmp_path)], capture_output=True, text=True, env=env)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "no display for the native viewer" in lines[0] and f"view --web {tmp_path}" in lines[0]


def _serve_printed_line_then_stop(command: list[str], env: dict[str, str]) -> tuple[str, int, str]:
    """Start a web viewer command, fetch the URL it prints, Ctrl-C it: (URL, exit code, stdout)."""
    import signal
    import time
    import urllib.request

    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        line = proc.stdout.readline()  # printed once the viewer answers
        assert "open http://127.0.0.1:" in line, (line, proc.stderr.read() if proc.poll() is not None else "")
        url = line.split("open ", 1)[1].split()[0]
        with urllib.request.urlopen(url, timeout=10) as page:
            assert page.status == 200 and b"<html" in page.read(2000).lower()
        time.sleep(0.2)
        proc.send_signal(signal.SIGINT)
        rest, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert "Traceback" not in err, err
    return url, proc.returncode, line + rest


def test_playback_line_of_a_run_serves_the_web_viewer_as_printed_and_stops_on_ctrl_c(tmp_path) -> None:
    import shlex

    out = tmp_path / "run"
    run = subprocess.run([sys.executable, "-m", "handsim", "run", str(PAPER), "--out", str(out)], capture_output=True,
                         text=True)
    assert run.returncode == 0, run.stderr
    line = next(x for x in run.stdout.splitlines() if x.startswith("play back:"))
    headless = line.split("(headless: ", 1)[1].rstrip(")")
    command = shlex.split(headless) + ["--port", str(_free_port())]
    url, code, stdout = _serve_printed_line_then_stop(command, dict(os.environ))
    assert url.startswith("http://127.0.0.1:") and "url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A" in url
    assert code == 0 and "stopped the web viewer" in stdout


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_force_replaces_a_runs_previous_outputs_and_keeps_a_users_own_files(tmp_path: Path) -> None:
    """``run --force`` over an earlier run with a video and an export: the new run's files, none
    of the old ones beside them; a file of the user's in the directory stays."""
    out = tmp_path / "run"
    out.mkdir()
    for name in ("video.gif", "timeseries.npz", "summary.json"):
        (out / name).write_text("old")
    (out / "timeseries").mkdir()
    (out / "notes.txt").write_text("mine")
    assert main(["run", str(ROOT / "scenarios" / "paper_curve.toml"), "--out", str(out), "--force"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt", "recording.rrd", "summary.json"]
    assert json.loads((out / "summary.json").read_text())["ok"]


@pytest.mark.parametrize("fmt", ["csv", "npz", "parquet"])
def test_export_writes_the_recordings_time_series(tmp_path: Path, fmt: str) -> None:
    """``handsim export`` writes the series the recording holds: the Fig. 4 fingertip x equals the
    summary's simulated tip at each target's end, in every format."""
    out = tmp_path / "run"
    assert main(["run", str(ROOT / "scenarios" / "paper_curve.toml"), "--out", str(out)]) == 0
    assert main(["export", str(out), "--format", fmt]) == 0
    summary = json.loads((out / "summary.json").read_text())
    last = summary["targets"][-1]
    if fmt == "csv":
        import csv

        rows = list(csv.DictReader((out / "timeseries" / "plots.fig4.x_actual.csv").open()))
        t, x = np.array([float(r["time_s"]) for r in rows]), np.array([float(r["value"]) for r in rows])
        assert (out / "timeseries" / "events.csv").is_file()
    elif fmt == "npz":
        data = np.load(out / "timeseries.npz")
        t, x = data["plots/fig4/x_actual/time_s"], data["plots/fig4/x_actual/values"][:, 0]
    else:
        import pyarrow.parquet as pq

        table = pq.read_table(out / "timeseries.parquet").to_pydict()
        pick = [i for i, s in enumerate(table["series"]) if s == "plots/fig4/x_actual"]
        t = np.array([table["time_s"][i] for i in pick])
        x = np.array([table["values"][i][0] for i in pick])
    assert len(t) > 100 and np.all(np.diff(t) > 0)
    assert x[np.argmin(np.abs(t - last["t_end_s"]))] == pytest.approx(last["sim_tip"][0], abs=1e-6)
    assert main(["export", str(out), "--format", fmt]) == 2, "an earlier export is not overwritten silently"


def test_a_run_held_in_memory_writes_nothing_and_returns_its_series(tmp_path: Path, monkeypatch) -> None:
    from handsim.runner import run_scenario

    monkeypatch.chdir(tmp_path)
    out = run_scenario(ROOT / "scenarios" / "paper_curve.toml", write=False, show_progress=False)
    assert out.exit_code == 0 and out.out_dir is None and not any(tmp_path.iterdir())
    t, tip = out.series["world/actual/tip"]
    assert tip.shape == (len(t), 3) and out.summary["ok"]
