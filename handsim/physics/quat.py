"""Unit quaternions (MuJoCo's w, x, y, z), vectorised over rows: what the grasp metrics compare."""

from __future__ import annotations

import numpy as np

__all__ = ["quat_multiply", "quat_relative", "quat_angle", "quat_rotate", "quat_nlerp"]


def quat_multiply(qa: np.ndarray, qb: np.ndarray) -> np.ndarray:
    """(k, 4) qa ⊗ qb, wxyz (MuJoCo's ``mju_mulQuat``, row by row)."""
    w1, x1, y1, z1 = qa[:, 0], qa[:, 1], qa[:, 2], qa[:, 3]
    w2, x2, y2, z2 = qb[:, 0], qb[:, 1], qb[:, 2], qb[:, 3]
    return np.stack([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2], axis=1)


def quat_relative(qa: np.ndarray, qb: np.ndarray) -> np.ndarray:
    """(k, 4) conj(qa) ⊗ qb, wxyz: the orientation of b in a's frame, for (k, 4) unit quaternions."""
    return quat_multiply(qa * np.array([1.0, -1.0, -1.0, -1.0]), qb)


def quat_angle(qa: np.ndarray, qb: np.ndarray) -> np.ndarray:
    """(k,) the rotation angle [rad] between (k, 4) unit quaternions (either sign)."""
    return 2.0 * np.arccos(np.clip(np.abs(np.einsum("ki,ki->k", qa, qb)), 0.0, 1.0))


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(k, 3) each vector of ``v`` (k, 3) turned by its unit quaternion of ``q`` (k, 4), wxyz
    (MuJoCo's ``mju_rotVecQuat``, row by row): v + 2 w (u × v) + 2 u × (u × v), u the vector part."""
    w, u = q[:, :1], q[:, 1:]
    c = np.cross(u, v)
    return v + 2.0 * w * c + 2.0 * np.cross(u, c)


def quat_nlerp(qa: np.ndarray, qb: np.ndarray, f: float) -> np.ndarray:
    """(k, 4) the unit quaternions a fraction ``f`` of the way from ``qa`` to ``qb`` (k, 4), along
    the shorter way (``qb``'s sign flipped where the two are more than a half turn apart): the
    normalised linear blend, off the slerp's angle by at most θ³/249 for a turn of θ (0.003% of
    a 5° turn; a re-centring turns the palm at most 0.35 rad, over many ticks)."""
    qb = np.where(np.einsum("ki,ki->k", qa, qb)[:, None] < 0.0, -qb, qb)
    q = qa + f * (qb - qa)
    return q / np.linalg.norm(q, axis=1, keepdims=True)
