"""The tendon-coupled hand: the same hand as hand.xml, its DIPs following their PIPs through
flexor tendons and joint springs, at rest by λ and under load yielding; every shipped grasp holds
with it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from handsim.physics.simulation import Simulation
from handsim.runner import run_scenario
from tests.conftest import MODELS, ROOT
from tools.tendon_variant import HAND, HAND_TENDON, tendon_variant

SCENE = MODELS / "hand" / "scene_grasp.xml"
TENDON_SCENE = MODELS / "hand" / "scene_grasp_tendon.xml"
GRASPS = ("power_grasp_cylinder", "pinch_sphere", "box_grasp", "envelop_cylinder", "tripod_sphere")


def test_the_committed_tendon_hand_is_the_one_written_from_hand_xml() -> None:
    assert HAND_TENDON.read_text() == tendon_variant(HAND.read_text()), "run: python -m tools.tendon_variant"


def test_the_tendon_hand_reads_the_same_fingers_and_couplings_from_its_tendons_and_springs() -> None:
    equality, tendon = Simulation(SCENE), Simulation(TENDON_SCENE)
    assert tendon.finger_names == equality.finger_names
    assert tendon.model.neq == 1, "only the palm's weld: no joint equality couples the fingers"
    for a, b in zip(equality.fingers, tendon.fingers):
        assert b.coupling == pytest.approx(a.coupling, abs=1e-12)  # λ = (b k2) / (a k3)
        assert b.lengths == a.lengths and b.limits == a.limits
    assert np.all(tendon.hand.ctrl_scale[:, 1] > 1.0 + tendon.couplings), "θ2 commands a tendon length"


def test_in_free_motion_every_distal_joint_rests_at_lambda_times_its_middle_joint() -> None:
    """Commanded to random poses high above the table, at rest (2 s), |DIP − λ PIP| ≤ 2e-3 rad in
    every finger (the thumb: IP and MCP), and the joints on their targets within 2e-3 rad (the
    command includes the springs' pull)."""
    sim = Simulation(TENDON_SCENE)
    sim.data.mocap_pos[0] = [0.0, 0.0, 0.3]
    sim.data.qpos[:3] = [0.0, 0.0, 0.3]
    rng = np.random.default_rng(5)
    for _ in range(3):
        theta = np.array([rng.uniform(f.limits[0][0] + 0.2, f.limits[0][1] - 0.3, 1)[0] for f in sim.fingers])
        theta = np.column_stack([theta, [rng.uniform(0.2, f.theta2_range[1] - 0.3) for f in sim.fingers]])
        sim.command(theta)
        sim.step(1000)
        q = sim.joint_angles()
        np.testing.assert_array_less(np.abs(q[:, 2] - sim.couplings * q[:, 1]), 2e-3)
        np.testing.assert_array_less(np.abs(q[:, :2] - theta), 2e-3)


@pytest.fixture(scope="module", params=GRASPS)
def tendon_run(request, tmp_path_factory) -> dict:
    tmp = tmp_path_factory.mktemp(request.param)
    text = (ROOT / "scenarios" / f"{request.param}.toml").read_text()
    text = text.replace('model = "../models/hand/scene_grasp.xml"', f'model = "{TENDON_SCENE}"')
    path = tmp / "s.toml"
    path.write_text(text)
    return run_scenario(path, tmp / "run", show_progress=False).summary


def test_every_shipped_grasp_holds_with_the_tendon_coupling_and_reports_each_fingers_yield(tendon_run) -> None:
    """ok (the perturbation test included) with the tendon hand, and the deviation from
    DIP = λ PIP reported per finger: under the grip the pressing distal joints yield (more than
    0.05 rad somewhere; the equality's bound is 5e-3 rad)."""
    assert tendon_run["ok"], tendon_run["reasons"]
    deviation = tendon_run["metrics"]["coupling_max_error_rad"]
    assert set(deviation) == {"index", "middle", "ring", "little", "thumb"}
    assert max(deviation[f] for f in tendon_run["plan"]["fingers"]) > 0.05


def test_the_coupling_sweeps_compare_both_models_over_the_same_variants() -> None:
    from handsim.sweep import load_sweep

    for short in ("cylinder", "envelop", "box", "sphere", "tripod"):
        sweep = load_sweep(Path(ROOT / "scenarios" / "sweeps" / f"coupling_{short}.toml"))
        models = {str(sweep.values(i)[sweep.keys.index("scenario.model")]) for i in range(len(sweep))}
        assert {Path(m).name for m in models} == {"scene_grasp.xml", "scene_grasp_tendon.xml"}
