"""Playing a recording back: rerun's native viewer where there is a display, its web viewer
(served on 127.0.0.1 only) where there is none.

The viewer is the ``rerun`` binary that rerun-sdk installs beside this Python
(``site-packages/rerun_cli/rerun``), so nothing needs to be on PATH or activated. The ``rerun``
script in the venv's ``bin/`` is a wrapper whose child outlives it, so the web viewer is started
as the binary itself and ended by its PID.
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from urllib.parse import quote

from handsim.errors import HandsimError

__all__ = ["viewer_binary", "recording_path", "open_native", "serve_web", "web_url", "live_url", "spawn_native"]

RECORDING = "recording.rrd"


def viewer_binary() -> Path:
    """The rerun viewer installed with this Python's rerun-sdk (else the one on PATH)."""
    try:
        import rerun_cli

        binary = Path(rerun_cli.__file__).parent / "rerun"
        if binary.is_file() and os.access(binary, os.X_OK):
            return binary
    except ImportError:
        pass
    beside = Path(sys.executable).parent / "rerun"
    found = str(beside) if beside.is_file() else shutil.which("rerun")
    if found is None:
        raise HandsimError("the rerun viewer is not installed beside this Python nor on PATH; "
                           "install rerun-sdk: pip install 'rerun-sdk>=0.41,<0.42'")
    return Path(found)


def recording_path(arg: str | Path) -> Path:
    """A recording file, or the run directory holding ``recording.rrd``."""
    path = Path(arg)
    if path.is_dir():
        path = path / RECORDING
    if not path.is_file():
        raise HandsimError(f"recording {str(path)!r} does not exist (give a .rrd file or a run directory holding {RECORDING})")
    try:
        with path.open("rb") as f:
            magic = f.read(4)
    except OSError as exc:
        raise HandsimError(f"recording {str(path)!r} cannot be read: {exc.strerror}") from exc
    if magic != b"RRF2":  # rerun's .rrd files begin so
        raise HandsimError(f"{str(path)!r} is not a rerun recording (an .rrd file begins with RRF2); give the "
                           f"recording.rrd a run wrote, or its directory")
    return path


def _has_display() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def open_native(path: Path, web_hint: str) -> int:
    """Replace this process by the native viewer on ``path``; headless, say what to do instead."""
    if not _has_display():
        raise HandsimError(f"no display for the native viewer (DISPLAY and WAYLAND_DISPLAY are unset); "
                           f"serve the web viewer instead: {web_hint}")
    binary = str(viewer_binary())
    os.execv(binary, [binary, str(path)])
    return 0  # pragma: no cover - execv does not return


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _listening(port: int) -> bool:
    with socket.socket() as s:
        s.settimeout(0.2)
        return s.connect_ex(("127.0.0.1", port)) == 0


def web_url(web_port: int, grpc_port: int) -> str:
    """The address to open in a browser: the web viewer, told where the recording is served."""
    return f"http://127.0.0.1:{web_port}/?url={quote(f'rerun+http://127.0.0.1:{grpc_port}/proxy', safe='')}"


def serve_web(path: Path, port: int = 9090, ready_timeout: float = 30.0, stop_after: float | None = None) -> int:
    """Serve ``path`` to rerun's web viewer on 127.0.0.1:``port`` until Ctrl-C (or SIGTERM).

    Prints the URL to open once the viewer answers; exit code 0 when stopped by the user.

    Args:
        path: the recording.
        port: the web viewer's HTTP port; the recording's gRPC port is chosen free.
        ready_timeout: how long the viewer may take to start [s].
        stop_after: stop by itself after this long [s] (for tests); None: until interrupted.
    """
    if _listening(port):
        raise HandsimError(f"port {port} on 127.0.0.1 is in use; choose another with --port")
    grpc_port = _free_port()
    args = [str(viewer_binary()), "--web-viewer", "--bind", "127.0.0.1", "--web-viewer-port", str(port),
            "--port", str(grpc_port), str(path)]
    stopping: list[int] = []

    def on_signal(signum: int, _frame: object) -> None:
        stopping.append(signum)

    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    with tempfile.TemporaryFile("w+") as log:
        # its own process group: the terminal's Ctrl-C reaches us, and we end it
        proc = subprocess.Popen(args, stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT,
                                env=os.environ | {"BROWSER": "true"}, start_new_session=True)  # no browser to open here
        try:
            deadline = time.monotonic() + ready_timeout
            while not (_listening(port) and _listening(grpc_port)):
                if proc.poll() is not None or time.monotonic() > deadline or stopping:
                    break
                time.sleep(0.1)
            if proc.poll() is not None or not _listening(port):
                if stopping:
                    return 0
                log.seek(0)
                last = [line.strip() for line in log.read().splitlines() if line.strip()]
                raise HandsimError(f"rerun's web viewer did not start ({last[-1] if last else 'no output'})")
            print(f"serving {path} to rerun's web viewer: open {web_url(port, grpc_port)}   (Ctrl-C stops)", flush=True)
            end = None if stop_after is None else time.monotonic() + stop_after
            while not stopping and proc.poll() is None and (end is None or time.monotonic() < end):
                time.sleep(0.1)
            if proc.poll() is not None and not stopping and (end is None or time.monotonic() < end):
                raise HandsimError(f"rerun's web viewer stopped by itself (exit code {proc.returncode})")
            print("stopped the web viewer", flush=True)
            return 0
        finally:
            if proc.poll() is None:
                proc.terminate()
                try:
                    proc.wait(timeout=5)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait()
            for s, h in previous.items():
                signal.signal(s, h)


def live_url(url: str) -> str:
    """Check a viewer's gRPC URL (``rerun+http://HOST:PORT/proxy``) and that something answers there."""
    from urllib.parse import urlparse

    u = urlparse(url)
    if u.scheme not in ("rerun", "rerun+http", "rerun+https") or u.path != "/proxy" or not u.hostname:
        raise HandsimError(f"--connect {url!r} must look like rerun+http://HOST:PORT/proxy")
    port = u.port or 9876
    with socket.socket() as s:
        s.settimeout(2.0)
        if s.connect_ex((u.hostname, port)) != 0:
            raise HandsimError(f"no viewer answers at {url}; start one (rerun, or handsim's --spawn) or check the address")
    return url


def spawn_native(port: int = 9876) -> str:
    """Start rerun's native viewer for a live run (it needs a display); returns its gRPC URL."""
    if not _has_display():
        raise HandsimError("no display for --spawn (DISPLAY and WAYLAND_DISPLAY are unset); stream to a viewer "
                           "elsewhere with --connect rerun+http://HOST:PORT/proxy, or play the recording back later")
    if _listening(port):  # a viewer already there: use it
        return f"rerun+http://127.0.0.1:{port}/proxy"
    subprocess.Popen([str(viewer_binary()), "--port", str(port), "--hide-welcome-screen"], stdin=subprocess.DEVNULL,
                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + 20
    while not _listening(port):
        if time.monotonic() > deadline:
            raise HandsimError(f"the viewer spawned for --spawn did not answer on port {port}")
        time.sleep(0.1)
    return f"rerun+http://127.0.0.1:{port}/proxy"
