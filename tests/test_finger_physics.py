"""In simulation the finger does what the maths says: coupling, settling, no warnings."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from ik import Finger, solve_exact
from tests.conftest import FINGER_SCENE, ROOT, random_theta12

SETTLE_S = 1.0  # [s]: the servos settle in ~0.1 s (kp=1 N·m/rad, critically damped); 10x margin
COUPLING_ATOL = 1e-3  # [rad], the foundation's requirement for the equality at rest
JOINT_ATOL = 1e-4  # [rad]: gravcomp removes the gravity load, so the steady-state error is ~0
TIP_ATOL = 5e-4  # [m], the paper's ±0.5 mm


@pytest.mark.parametrize("seed", range(10))
def test_actuated_finger_settles_on_ik_targets_with_coupling_held(
    seed: int, paper_finger: Finger, finger_model: mujoco.MjModel
) -> None:
    rng = np.random.default_rng(100 + seed)
    target = paper_finger.tip(random_theta12(paper_finger, 1, rng))[0]  # a reachable point [m]
    theta = solve_exact(paper_finger, target[None]).theta[0]
    data = mujoco.MjData(finger_model)
    data.ctrl[:] = theta[:2]  # MCP and PIP only; DIP follows through the equality
    for _ in range(int(SETTLE_S / finger_model.opt.timestep)):
        mujoco.mj_step(finger_model, data)
    q = data.qpos[[finger_model.joint(n).qposadr[0] for n in ("mcp", "pip", "dip")]]
    assert abs(q[2] - paper_finger.coupling * q[1]) <= COUPLING_ATOL
    np.testing.assert_allclose(q, theta, atol=JOINT_ATOL)
    tip = paper_finger.to_plane(data.site_xpos[finger_model.site("tip").id])
    assert np.linalg.norm(tip - target) <= TIP_ATOL
    assert np.abs(data.qvel).max() < 1e-3  # at rest
    assert data.warning.number.sum() == 0


def test_without_gravity_compensation_the_finger_sags(paper_finger: Finger, finger_model: mujoco.MjModel) -> None:
    """Guards the test above: it must fail if gravcomp is removed from the model."""
    finger_model.body_gravcomp[:] = 0
    data = mujoco.MjData(finger_model)
    data.ctrl[:] = [0.0, 0.0]
    for _ in range(int(SETTLE_S / finger_model.opt.timestep)):
        mujoco.mj_step(finger_model, data)
    assert np.abs(data.qpos[:2]).max() > JOINT_ATOL


def test_coupling_holds_while_moving(paper_finger: Finger, finger_model: mujoco.MjModel) -> None:
    data = mujoco.MjData(finger_model)
    lim = paper_finger.coupled_limits
    data.ctrl[:] = lim[:, 1]  # full flexion step: the hardest transient
    worst = 0.0
    for _ in range(500):
        mujoco.mj_step(finger_model, data)
        worst = max(worst, abs(data.qpos[2] - paper_finger.coupling * data.qpos[1]))
    assert worst < 2e-2  # [rad]: the equality is soft (solref 4 ms) during fast motion, tight at rest
    assert abs(data.qpos[2] - paper_finger.coupling * data.qpos[1]) <= COUPLING_ATOL


TENDON_SCENE = ROOT / "models" / "finger" / "scene_tendon.xml"


def test_the_tendon_finger_reads_the_same_finger_from_its_tendon_and_springs(paper_finger: Finger) -> None:
    tendon = Finger.from_mjcf(TENDON_SCENE)
    assert tendon.coupling == pytest.approx(0.62, abs=1e-12)  # λ = (b k_pip) / (a k_dip)
    assert tendon.lengths == pytest.approx(paper_finger.lengths, abs=1e-12) and tendon.limits == paper_finger.limits


def test_the_tendon_coupling_holds_at_rest_and_yields_under_load() -> None:
    """In free motion, at rest, DIP = λ PIP within 2e-3 rad (the springs balance the tendon's pull);
    pushed back at its tip, the tendon finger's distal joint gives way where the equality's does not."""
    from handsim.physics.simulation import Simulation

    rng = np.random.default_rng(4)
    deviation = {}
    for scene in (FINGER_SCENE, TENDON_SCENE):
        sim = Simulation(scene)
        lam = sim.couplings[0]
        for theta in rng.uniform([0.0, 0.2], [1.2, 1.6], size=(4, 2)):
            sim.command(theta[None])
            sim.step(1000)  # 2 s: at rest
            q = sim.joint_angles()[0]
            assert abs(q[2] - lam * q[1]) <= 2e-3, (scene.name, q)
            assert np.abs(q[:2] - theta).max() <= 2e-3, "the PIP command includes the springs' pull"
        m, d = sim.model, sim.data
        d.xfrc_applied[m.body("distal").id, :3] = [0.0, 0.0, 0.5]  # 0.5 N on the distal phalanx, against flexion
        sim.step(1000)
        q = sim.joint_angles()[0]
        deviation[scene.name] = abs(q[2] - lam * q[1])
    assert deviation["scene.xml"] < 1e-3 and deviation["scene_tendon.xml"] > 0.02, deviation


def test_the_paper_scenario_runs_within_half_a_millimetre_with_the_tendon_finger(tmp_path) -> None:
    from handsim.runner import run_scenario

    s = run_scenario(ROOT / "scenarios" / "paper_curve_tendon.toml", tmp_path / "run", show_progress=False).summary
    assert s["ok"] and max(t["sim_error_m"] for t in s["targets"]) <= 5e-4
    assert s["metrics"]["coupling_error_settled_rad"] <= 2e-3
    assert s["finger"]["coupling"] == pytest.approx(0.62, abs=1e-12)
