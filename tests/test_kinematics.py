"""Analytic kinematics (eqs. 1-3) against MuJoCo and against finite differences."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from ik import Finger, kinematics
from tests.conftest import random_theta12

FK_ATOL = 1e-9  # [m]: double-precision FK of a 0.1 m chain agrees to ~1e-16; 1e-9 leaves room, catches 1 nm


def test_mujoco_fingertip_matches_analytic_fk(paper_finger: Finger, finger_model: mujoco.MjModel) -> None:
    rng = np.random.default_rng(0)
    theta = paper_finger.coupled(random_theta12(paper_finger, 1000, rng))  # (1000, 3) [rad]
    data = mujoco.MjData(finger_model)
    site = finger_model.site("tip").id
    distal = finger_model.body("distal").id
    qadr = [finger_model.joint(n).qposadr[0] for n in ("mcp", "pip", "dip")]
    sim_tip = np.empty((len(theta), 3))
    sim_heading = np.empty((len(theta), 2))
    for k, t in enumerate(theta):
        data.qpos[qadr] = t
        mujoco.mj_kinematics(finger_model, data)
        sim_tip[k] = data.site_xpos[site]
        sim_heading[k] = paper_finger.rotation[:, :2].T @ data.xmat[distal].reshape(3, 3)[:, 0]
    fk = paper_finger.forward(theta)  # (1000, 3): x, y, θf
    np.testing.assert_allclose(paper_finger.to_world(fk[:, :2]), sim_tip, rtol=0, atol=FK_ATOL)
    # Eq. (3): the distal link points along θf = θ1 + θ2 + θ3 in the finger plane.
    np.testing.assert_allclose(sim_heading, np.stack([np.cos(fk[:, 2]), np.sin(fk[:, 2])], axis=1), atol=1e-12)


def test_fingertip_stays_in_the_finger_plane(paper_finger: Finger, finger_model: mujoco.MjModel) -> None:
    rng = np.random.default_rng(1)
    data = mujoco.MjData(finger_model)
    normal = paper_finger.rotation[:, 2]
    for t in paper_finger.coupled(random_theta12(paper_finger, 100, rng)):
        data.qpos[:3] = t
        mujoco.mj_kinematics(finger_model, data)
        assert abs((data.site_xpos[finger_model.site("tip").id] - paper_finger.origin) @ normal) < 1e-12


def test_forward_broadcasts_over_leading_axes(paper_finger: Finger) -> None:
    rng = np.random.default_rng(2)
    theta = paper_finger.coupled(random_theta12(paper_finger, 24, rng)).reshape(2, 3, 4, 3)
    out = paper_finger.forward(theta)
    assert out.shape == (2, 3, 4, 3)
    np.testing.assert_array_equal(out.reshape(24, 3), paper_finger.forward(theta.reshape(24, 3)))


def test_coupled_jacobian_matches_finite_differences(paper_finger: Finger) -> None:
    rng = np.random.default_rng(3)
    t = random_theta12(paper_finger, 200, rng)
    jac = paper_finger.jacobian(t)  # (200, 2, 2)
    h = 1e-6
    for j in range(2):
        dt = np.zeros(2)
        dt[j] = h
        fd = (paper_finger.tip(t + dt) - paper_finger.tip(t - dt)) / (2 * h)
        # central differences: truncation ~h² * |p'''| ~ 1e-13, round-off ~ eps*0.1/h ~ 1e-11 [m/rad]
        np.testing.assert_allclose(jac[:, :, j], fd, atol=1e-9)


def test_tip_under_coupling_equals_fk_with_theta3_equal_lambda_theta2(paper_finger: Finger) -> None:
    rng = np.random.default_rng(4)
    t = random_theta12(paper_finger, 50, rng)
    full = np.column_stack([t, 0.62 * t[:, 1]])
    np.testing.assert_allclose(paper_finger.tip(t), paper_finger.forward(full)[:, :2], atol=1e-15)


@pytest.mark.parametrize("n", [5, 40])
def test_matrix_product_fk_equals_elementwise_fk(n: int) -> None:
    """The neural IK's inner loop uses the row form below 32 rows; it must be the same function."""
    rng = np.random.default_rng(5)
    lengths = rng.uniform(0.02, 0.06, (n, 3))
    lam = rng.uniform(0.3, 1.0, n)
    theta = rng.uniform(-1.0, 2.0, (n, 2))
    tip, jac = kinematics.coupled_forward_and_jacobian(lengths, lam, theta)
    tip_rows, jac_rows = kinematics.coupled_forward_and_jacobian_rows(lengths, kinematics.link_angle_jacobian(lam), theta)
    # the same sums of the same products in another order: a few ulps of 0.1 m
    np.testing.assert_allclose(tip_rows, tip, rtol=0, atol=1e-16)
    np.testing.assert_allclose(jac_rows, jac, rtol=0, atol=1e-16)


def test_quaternion_helpers_agree_with_mujoco() -> None:
    """The grasp metrics' relative orientation and angle, against MuJoCo's own quaternion maths."""
    import mujoco

    from handsim.physics.quat import quat_angle, quat_relative

    rng = np.random.default_rng(11)
    qa, qb = (q / np.linalg.norm(q, axis=1, keepdims=True) for q in rng.normal(size=(2, 200, 4)))
    ref = np.empty((200, 4))
    conj, axis_angle = np.empty(4), np.empty(3)
    for k in range(200):
        mujoco.mju_negQuat(conj, qa[k])
        mujoco.mju_mulQuat(ref[k], conj, qb[k])
    np.testing.assert_allclose(quat_relative(qa, qb), ref, rtol=0, atol=1e-12)
    angles = quat_angle(qa, qb)
    for k in range(200):  # the angle of the relative rotation, from MuJoCo's axis-angle
        rel = ref[k] if ref[k, 0] >= 0 else -ref[k]
        mujoco.mju_quat2Vel(axis_angle, rel, 1.0)
        assert angles[k] == pytest.approx(np.linalg.norm(axis_angle), abs=1e-7)
