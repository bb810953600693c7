"""Reliability: interrupted runs keep their data, divergence is caught, bad input is refused,
results are reproducible. Fault injection and fuzzing."""

from __future__ import annotations

import json
import math
import os
import pty
import select
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from handsim.cli import main
from handsim.config.scenario import load_scenario
from handsim.errors import ScenarioError, SimulationError
from handsim.io.recording import read_recording
from handsim.physics.simulation import Simulation
from handsim.runner import run_scenario
from handsim.tasks import SCHEMAS
from tests.conftest import FINGER_SCENE, MODELS, ROOT

PAPER = ROOT / "scenarios" / "paper_curve.toml"
PINCH = ROOT / "scenarios" / "pinch_sphere.toml"


def absolute(text: str) -> str:
    return text.replace('model = "../models', f'model = "{MODELS}')


def rrd_verify(path: Path) -> subprocess.CompletedProcess:
    rerun = shutil.which("rerun", path=str(Path(sys.executable).parent)) or shutil.which("rerun")
    return subprocess.run([rerun, "rrd", "verify", str(path)], capture_output=True, text=True)


# -- interrupts --------------------------------------------------------------------------------
def _read_until(fd: int, proc: subprocess.Popen, marker: bytes, timeout: float) -> bytes:
    """What a subprocess writes on the terminal ``fd`` until ``marker`` appears (it must, within
    ``timeout`` [s], while the process runs)."""
    seen = b""
    deadline = time.monotonic() + timeout
    while marker not in seen:
        assert proc.poll() is None, (proc.communicate(), seen)
        assert time.monotonic() < deadline, f"no {marker!r} on the terminal within {timeout} s: {seen[-300:]!r}"
        ready, _, _ = select.select([fd], [], [], 0.2)
        if ready:
            seen += os.read(fd, 4096)
    return seen


def _drain(fd: int) -> bytes:
    out = b""
    while select.select([fd], [], [], 0.1)[0]:
        try:
            chunk = os.read(fd, 4096)
        except OSError:  # the other end closed
            break
        if not chunk:
            break
        out += chunk
    return out



@pytest.mark.parametrize(("sig", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signal_mid_run_leaves_a_verified_recording_and_an_interrupted_summary(tmp_path: Path, sig, code) -> None:
    long = tmp_path / "long.toml"
    # long enough (a 600 s hold, ~10 s of wall time or more) that the signal comes mid-run
    long.write_text(absolute(PINCH.read_text()).replace("hold = 2.0 ", "hold = 600.0 "))
    out = tmp_path / "run"
    # stderr on a pseudo-terminal: the run draws its progress line there, naming the phase; the
    # signal goes when it says "hold" (whatever the machine's speed), not after a guessed sleep
    master, slave = pty.openpty()
    proc = subprocess.Popen([sys.executable, "-m", "handsim.cli", "run", str(long), "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=slave, text=True)
    os.close(slave)
    seen = _read_until(master, proc, b" hold ", timeout=240)
    proc.send_signal(sig)
    stdout, _ = proc.communicate(timeout=120)
    stderr = (seen + _drain(master)).decode(errors="replace")
    os.close(master)
    assert proc.returncode == code, (stdout, stderr)
    assert "Traceback" not in stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["interrupted"] is True and summary["ok"] is False
    assert any(signal.Signals(sig).name in r for r in summary["reasons"])
    assert summary["targets"], "what was done so far is kept"
    *done, current = summary["targets"]
    assert [p["phase"] for p in done] == ["settle", "descend", "close", "squeeze", "lift"] and all(p["complete"] for p in done)
    assert current["phase"] == "hold" and current["complete"] is False, "the phase in progress, marked incomplete"
    assert current["t_end_s"] == pytest.approx(summary["timing"]["sim_s"])
    assert 0 < summary["timing"]["sim_s"] < 600
    assert not (out / ".recording.rrd.partial").exists()
    assert rrd_verify(out / "recording.rrd").returncode == 0
    assert "INTERRUPTED" in stdout


# -- divergence ----------------------------------------------------------------------------------
def test_non_finite_state_is_caught_with_its_time(paper_finger) -> None:
    sim = Simulation(FINGER_SCENE)
    sim.step(10)
    sim.data.qvel[0] = np.inf
    with pytest.raises(SimulationError, match=r"physics diverged at t = 0\.0220 s: MuJoCo warning mjWARN_BADQVEL"):
        sim.step(1)
    assert sim.time == pytest.approx(0.022)  # the clock reached, although MuJoCo reset the state


def test_injected_blow_up_stops_the_run_with_exit_1_and_keeps_the_recording(tmp_path: Path, monkeypatch) -> None:
    calls = {"n": 0}
    original = Simulation.step

    def faulty(self, n=1):  # noqa: ANN001 - fault injection: a state blow-up after 200 ticks
        calls["n"] += 1
        if calls["n"] == 200:
            self.data.qvel[:] = 1e12
        return original(self, n)

    monkeypatch.setattr(Simulation, "step", faulty)
    outcome = run_scenario(PAPER, tmp_path / "run", show_progress=False)
    s = outcome.summary
    assert outcome.exit_code == 1 and s["ok"] is False
    assert len(s["reasons"]) == 1 and s["reasons"][0].startswith("physics diverged at t = ")
    assert "MuJoCo warning" in s["reasons"][0] or "non-finite" in s["reasons"][0]
    assert rrd_verify(outcome.recording).returncode == 0
    rec = read_recording(outcome.recording)
    t, _ = rec["/plots/fig4/x_actual"]["Scalars:scalars"]
    assert t[-1] == pytest.approx(s["timing"]["sim_s"], abs=0.011)  # logged up to the stop


def test_penetration_beyond_the_bound_stops_the_run(tmp_path: Path, monkeypatch) -> None:
    original = Simulation.__init__

    def strict(self, *a, **kw):  # noqa: ANN001 - a bound every grasp contact exceeds
        kw["max_penetration"] = 1e-9
        original(self, *a, **kw)

    monkeypatch.setattr(Simulation, "__init__", strict)
    outcome = run_scenario(PINCH, tmp_path / "run", show_progress=False)
    assert outcome.exit_code == 1
    assert "penetrates" in outcome.summary["reasons"][0]


# -- bad input, grasp-specific (the finger-path cases are in test_scenario_errors.py) -------------
GRASP_CASES = {
    "negative mass": ("mass = 0.05 ", "mass = -0.05 ", "[object] mass must be > 0"),
    "zero size": ("size = [0.02]", "size = [0.0]", "[object] size must all be > 0"),
    "size of the wrong length": ("size = [0.02]", "size = [0.02, 0.03]", "a sphere needs 1 size value [m] (radius), got 2"),
    "unknown shape": ('shape = "sphere"', 'shape = "torus"', "[object] shape must be one of"),
    "unknown finger": ('fingers = ["index", "thumb"]', 'fingers = ["index", "pinky"]',
                       "'pinky' is not a finger of the model scene_grasp.xml"),
    "negative friction": ("friction = 1.0", "friction = -1.0", "[object] friction must be >= 0"),
    "misspelt table": ("[grasp]", "[grap]", "did you mean 'grasp'?"),
    "negative perception noise": ("[object]", "[perception]\nnoise = [-0.01, 0.0]\n\n[object]",
                                  "[perception] noise must all be >= 0"),
    "perturbation too strong": ("[object]", "[evaluation]\nperturbation_g = 50.0\n\n[object]",
                                "[evaluation] perturbation_g must be in"),
}


@pytest.mark.parametrize("case", list(GRASP_CASES), ids=list(GRASP_CASES))
def test_bad_grasp_scenario_exits_2_with_one_line(case: str, tmp_path: Path, capsys) -> None:
    old, new, message = GRASP_CASES[case]
    text = absolute(PINCH.read_text())
    assert old in text
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(old, new, 1))
    code = main(["run", str(path), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and message in err[0], err
    assert not (tmp_path / "out").exists()


# -- determinism ---------------------------------------------------------------------------------
def test_same_seed_gives_identical_summary_and_logged_trajectories(tmp_path: Path) -> None:
    a = run_scenario(PAPER, tmp_path / "a", show_progress=False)
    b = run_scenario(PAPER, tmp_path / "b", show_progress=False)
    sa, sb = dict(a.summary), dict(b.summary)
    for s in (sa, sb):
        s.pop("timing")
    assert json.dumps(sa, sort_keys=True) == json.dumps(sb, sort_keys=True)
    ra, rb = read_recording(a.recording), read_recording(b.recording)
    assert ra.keys() == rb.keys()
    for entity in ra:
        for comp in ra[entity]:
            ta, va = ra[entity][comp]
            tb, vb = rb[entity][comp]
            np.testing.assert_array_equal(ta, tb, err_msg=f"{entity} {comp}")
            assert va == vb, f"{entity} {comp}"


def test_a_different_seed_changes_the_learning(tmp_path: Path) -> None:
    other = tmp_path / "seed1.toml"
    other.write_text(absolute(PAPER.read_text()).replace("seed = 0", "seed = 1"))
    a = run_scenario(PAPER, tmp_path / "a", show_progress=False).summary
    b = run_scenario(other, tmp_path / "b", show_progress=False).summary
    assert [t["ik_iterations"] for t in a["targets"]] != [t["ik_iterations"] for t in b["targets"]]


# -- fuzzing the scenario loader -----------------------------------------------------------------
def toml_value(v) -> str:  # noqa: ANN001
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v == math.inf else ("-inf" if v == -math.inf else repr(v)))
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return json.dumps(v)
    return "[" + ", ".join(toml_value(x) for x in v) + "]"


KNOWN = sorted({(t, k) for schema in SCHEMAS.values() for t, fields in schema.items() for k in fields})
values = st.one_of(st.booleans(), st.integers(-10, 10**6), st.floats(allow_nan=True, allow_infinity=True),
                   st.text(max_size=12), st.lists(st.floats(-1, 1), max_size=4), st.sampled_from(["paper", "grasp",
                   "finger_path", "cylinder", "index", "../models/finger/scene.xml"]))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(entries=st.lists(st.tuples(st.one_of(st.sampled_from(KNOWN), st.tuples(st.text("abcxyz_", min_size=1, max_size=6),
                                                                              st.text("abcxyz_", min_size=1, max_size=6))),
                                  values), max_size=12),
       kind=st.sampled_from(["finger_path", "grasp", "dance"]))
def test_loader_on_random_documents_returns_a_scenario_or_a_scenario_error(tmp_path_factory, entries, kind) -> None:
    tables: dict[str, dict[str, object]] = {"scenario": {"kind": kind}}
    for (table, key), value in entries:
        tables.setdefault(table, {})[key] = value
    text = "\n".join(f"[{t}]\n" + "\n".join(f"{json.dumps(k)} = {toml_value(v)}" for k, v in kv.items())
                     for t, kv in tables.items())
    path = tmp_path_factory.mktemp("fuzz") / "s.toml"
    path.write_text(text)
    try:
        load_scenario(path)
    except ScenarioError as exc:
        assert str(exc) and "\n" not in str(exc)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.binary(max_size=200))
def test_loader_on_random_bytes_returns_a_scenario_error(tmp_path_factory, data: bytes) -> None:
    path = tmp_path_factory.mktemp("bytes") / "s.toml"
    path.write_bytes(data)
    with pytest.raises(ScenarioError):
        load_scenario(path)


def test_output_is_never_half_written(tmp_path: Path) -> None:
    """Only complete files carry the final names: the summary and the recording are renamed into place."""
    out = tmp_path / "run"
    run_scenario(PAPER, out, show_progress=False)
    assert sorted(p.name for p in out.iterdir()) == ["recording.rrd", "summary.json"]
    assert os.stat(out / "summary.json").st_mode & 0o444 == 0o444


def _swallowing_signal() -> None:
    """A SIGINT arriving in code that swallows every exception (as trimesh's optional imports do)."""
    try:
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(1.0)  # the handler runs here, at once
    except BaseException:  # noqa: BLE001 - the swallowing this test is about
        pass


def test_a_signal_swallowed_during_set_up_is_raised_again_at_the_next_import_and_on_leaving() -> None:
    """``raising_signals`` (a run's and a sweep's set-up): an ``Interrupted`` that the code inside
    swallowed comes back at its next import, and, with no import after it, when the block ends;
    the flag of ``catching_signals`` outside sees the signal too."""
    from handsim.errors import Interrupted, catching_signals, raising_signals

    flag: list[int] = []
    reached = []
    with catching_signals(flag):
        with pytest.raises(Interrupted):
            with raising_signals():
                _swallowing_signal()
                reached.append("after the swallow")
                import handsim_not_yet_imported  # type: ignore[import-not-found]  # noqa: F401 - any import raises it
                reached.append("after the import")
        assert reached == ["after the swallow"] and flag == [signal.SIGINT]
        with pytest.raises(Interrupted):
            with raising_signals():
                _swallowing_signal()
                reached.append("end of the block")
        assert reached[-1] == "end of the block" and flag == [signal.SIGINT, signal.SIGINT]


def test_a_signal_arriving_while_the_handlers_are_installed_raises_interrupted(monkeypatch) -> None:
    """A SIGINT delivered the moment ``raising_signals`` has installed its first handler (the
    decomposition's test sent one then: its child had just started) is an ``Interrupted``, and the
    handler that was there before (``catching_signals``' flag) sees it; it used to find the
    handlers' table unassigned, a NameError that the run reported as a failed decomposition."""
    from handsim.errors import Interrupted, catching_signals, raising_signals

    install = signal.signal
    delivered: list[int] = []

    def installing(signum, handler):  # type: ignore[no-untyped-def]
        before = install(signum, handler)
        if signum == signal.SIGINT and callable(handler) and not delivered:
            delivered.append(signum)
            handler(signum, None)  # the signal arrives now
        return before

    flag: list[int] = []
    with catching_signals(flag):
        monkeypatch.setattr(signal, "signal", installing)
        with pytest.raises(Interrupted):
            with raising_signals():
                pass
        monkeypatch.setattr(signal, "signal", install)
        # raising_signals' handler is gone with it: catching_signals' is back, it records, it does not raise
        signal.getsignal(signal.SIGINT)(signal.SIGINT, None)  # type: ignore[operator]
    assert delivered == [signal.SIGINT] and flag == [signal.SIGINT, signal.SIGINT]
