"""The paper scenario, run headless: physics, recording and summary agree with the maths."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from handsim.io.recording import read_recording
from handsim.runner import run_scenario
from ik import Finger
from tests.conftest import FINGER_SCENE, ROOT

PAPER = ROOT / "scenarios" / "paper_curve.toml"
TOL = 5e-4  # [m], the paper's ±0.5 mm


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory) -> tuple[Path, dict]:
    out = tmp_path_factory.mktemp("paper") / "run"
    outcome = run_scenario(PAPER, out, show_progress=False)
    assert outcome.exit_code == 0, outcome.summary["reasons"]
    return out, json.loads((out / "summary.json").read_text())


def test_every_simulated_fingertip_ends_within_half_a_millimetre(paper_run) -> None:
    _, summary = paper_run
    assert summary["ok"] and not summary["interrupted"]
    targets = summary["targets"]
    assert len(targets) == 21
    np.testing.assert_allclose([t["desired"][0] for t in targets], np.linspace(0.1, 0.0, 21))
    for t in targets:
        assert t["settled"] and t["ik_converged"]
        assert t["sim_error_m"] <= TOL
        assert np.linalg.norm(np.subtract(t["sim_tip"], t["desired"])) == pytest.approx(t["sim_error_m"], abs=1e-15)


def test_summary_agrees_with_an_independent_fk_of_the_logged_joint_angles(paper_run) -> None:
    _, summary = paper_run
    finger = Finger.from_mjcf(FINGER_SCENE)  # read afresh, independent of the run
    for t in summary["targets"]:
        q = np.array(t["sim_joint_angles"])
        # the simulated tip is the FK of the simulated joints (eqs. 1-3, ≤ 1e-9 m as in the model test)
        np.testing.assert_allclose(finger.forward(q)[:2], t["sim_tip"], atol=1e-9)
        assert abs(q[2] - finger.coupling * q[1]) <= 1e-3  # the coupling held at rest
        # the IK answer reaches the target within the tolerance, and the servos reached the IK answer
        assert np.linalg.norm(finger.forward(t["theta"])[:2] - t["desired"]) == pytest.approx(t["ik_error_m"], abs=1e-12)
        np.testing.assert_allclose(q[:2], t["theta"][:2], atol=1e-4)
    timing = summary["timing"]
    assert timing["sim_s"] > 0 and timing["wall_s"] > 0
    assert timing["real_time_factor"] == pytest.approx(timing["sim_s"] / timing["wall_s"])


def test_recording_passes_rerun_verify(paper_run) -> None:
    out, _ = paper_run
    rerun = shutil.which("rerun", path=str(Path(sys.executable).parent)) or shutil.which("rerun")
    assert rerun, "the rerun CLI comes with rerun-sdk"
    res = subprocess.run([rerun, "rrd", "verify", str(out / "recording.rrd")], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert not (out / ".recording.rrd.partial").exists()


def test_recording_holds_desired_and_actual_paths_plots_and_meshes(paper_run) -> None:
    out, summary = paper_run
    rec = read_recording(out / "recording.rrd")
    for entity in ("/world/desired/path", "/world/desired/tip", "/world/actual/tip", "/world/actual/path",
                   "/plots/fig4/x_desired", "/plots/fig4/x_actual", "/plots/fig4/y_desired", "/plots/fig4/y_actual",
                   "/plots/fig4/x_ik_done", "/plots/fig5/theta1", "/plots/fig5/theta2", "/plots/fig5/theta3",
                   "/plots/ik/iterations", "/plots/ik/error_mm"):
        assert entity in rec, entity
    for body in ("proximal", "middle", "distal"):
        comps = rec[f"/world/bodies/{body}"]
        assert "Mesh3D:vertex_positions" in comps and "Transform3D:translation" in comps
    # the logged actual tip ends where the summary says, on the sim_time timeline
    t, x = rec["/plots/fig4/x_actual"]["Scalars:scalars"]
    assert t[-1] == pytest.approx(summary["timing"]["sim_s"])
    assert x[-1][0] == pytest.approx(summary["targets"][-1]["sim_tip"][0], abs=1e-12)
    # one IK-completion marker and one iteration count per target
    assert len(rec["/plots/ik/iterations"]["Scalars:scalars"][1]) == 21
    its = [v[0] for v in rec["/plots/ik/iterations"]["Scalars:scalars"][1]]
    assert its == [t["ik_iterations"] for t in summary["targets"]]
    # the 3D desired path is eq. (10) placed in the world by the finger's plane frame
    finger = Finger.from_mjcf(FINGER_SCENE)
    path = np.array(rec["/world/desired/path"]["LineStrips3D:strips"][1][0][0], dtype=float)  # row 0, strip 0
    np.testing.assert_allclose(path, finger.to_world(np.array([t["desired"] for t in summary["targets"]])), atol=1e-12)


def test_existing_output_directory_is_refused_without_force(paper_run) -> None:
    out, summary = paper_run
    before = (out / "summary.json").read_bytes()
    res = subprocess.run([sys.executable, "-m", "handsim.cli", "run", str(PAPER), "--out", str(out)],
                         capture_output=True, text=True)
    assert res.returncode == 2 and "exists; pass --force" in res.stderr
    assert (out / "summary.json").read_bytes() == before


def test_force_overwrites_the_results(tmp_path) -> None:
    out = tmp_path / "run"
    out.mkdir()
    (out / "summary.json").write_text("old")
    outcome = run_scenario(PAPER, out, force=True, show_progress=False)
    assert outcome.exit_code == 0
    assert json.loads((out / "summary.json").read_text())["ok"] is True


def test_scenario_overrides_reach_the_model_and_the_ik(tmp_path) -> None:
    """[finger] lengths and coupling are applied to the MJCF through MjSpec, and the IK reads the
    overridden model: the run still lands every target, and the summary reports the new finger."""
    text = PAPER.read_text().replace('model = "../models', f'model = "{ROOT / "models"}')
    text += "\n[finger]\nlengths = [0.055, 0.032, 0.026]\ncoupling = 0.7\n"
    path = tmp_path / "override.toml"
    path.write_text(text)
    outcome = run_scenario(path, tmp_path / "run", show_progress=False)
    s = outcome.summary
    assert outcome.exit_code == 0, s["reasons"]
    np.testing.assert_allclose(s["finger"]["lengths_m"], [0.055, 0.032, 0.026], atol=1e-12)
    assert s["finger"]["coupling"] == 0.7
    finger = Finger(tuple(s["finger"]["lengths_m"]), 0.7, tuple(map(tuple, s["finger"]["limits_rad"])))
    for t in s["targets"]:
        q = np.array(t["sim_joint_angles"])
        np.testing.assert_allclose(finger.forward(q)[:2], t["sim_tip"], atol=1e-9)  # MuJoCo moved the new finger
        assert abs(q[2] - 0.7 * q[1]) <= 1e-3
