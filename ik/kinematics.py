"""Forward kinematics of a planar three-joint finger, eqs. (1)-(3) of the paper.

All functions broadcast: ``lengths`` is (..., 3) [m], ``coupling`` is (...) [-], joint arrays are
(..., 3) or (..., 2) [rad]. They know nothing about limits; see :class:`ik.Finger` for those.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

__all__ = [
    "forward",
    "coupled_forward",
    "coupled_joints",
    "coupled_jacobian",
    "coupled_forward_and_jacobian",
    "link_angle_jacobian",
    "coupled_forward_and_jacobian_rows",
    "tip_distance_sq",
    "tip_distance_sq_derivative",
    "tip_distance_drop",
]


def forward(lengths: npt.ArrayLike, theta: npt.ArrayLike) -> np.ndarray:
    """Eqs. (1)-(3): fingertip pose for independent joint angles.

    Args:
        lengths: link lengths (l1, l2, l3), shape (..., 3) [m].
        theta: joint angles (θ1, θ2, θ3), shape (..., 3) [rad].

    Returns:
        (..., 3) array of (x_f, y_f, θ_f) [m, m, rad].
    """
    l = np.asarray(lengths, dtype=float)
    t = np.asarray(theta, dtype=float)
    a1 = t[..., 0]
    a12 = a1 + t[..., 1]
    a123 = a12 + t[..., 2]
    x = l[..., 0] * np.cos(a1) + l[..., 1] * np.cos(a12) + l[..., 2] * np.cos(a123)
    y = l[..., 0] * np.sin(a1) + l[..., 1] * np.sin(a12) + l[..., 2] * np.sin(a123)
    return np.stack(np.broadcast_arrays(x, y, a123), axis=-1)


def _coupled_angles(lengths: npt.ArrayLike, coupling: npt.ArrayLike, theta12: npt.ArrayLike) -> tuple[np.ndarray, ...]:
    """Lengths, λ and the absolute link angles θ1, θ1 + θ2, θ1 + (1 + λ) θ2 under the coupling."""
    l = np.asarray(lengths, dtype=float)
    lam = np.asarray(coupling, dtype=float)
    t = np.asarray(theta12, dtype=float)
    a1 = t[..., 0]
    a12 = a1 + t[..., 1]
    return l, lam, a1, a12, a12 + lam * t[..., 1]


def coupled_forward(lengths: npt.ArrayLike, coupling: npt.ArrayLike, theta12: npt.ArrayLike) -> np.ndarray:
    """Fingertip position (x_f, y_f) with θ3 = λ·θ2.

    Args:
        lengths: (..., 3) [m].
        coupling: λ, shape (...) [-].
        theta12: (θ1, θ2), shape (..., 2) [rad].

    Returns:
        (..., 2) fingertip position [m].
    """
    l, lam, a1, a12, a123 = _coupled_angles(lengths, coupling, theta12)
    x = l[..., 0] * np.cos(a1) + l[..., 1] * np.cos(a12) + l[..., 2] * np.cos(a123)
    y = l[..., 0] * np.sin(a1) + l[..., 1] * np.sin(a12) + l[..., 2] * np.sin(a123)
    return np.stack([x, y], axis=-1)


def coupled_joints(lengths: npt.ArrayLike, coupling: npt.ArrayLike, theta12: npt.ArrayLike) -> np.ndarray:
    """The PIP, the DIP and the fingertip (x, y) with θ3 = λ·θ2: (..., 3, 2) [m] (the MCP is at 0)."""
    l, lam, a1, a12, a123 = _coupled_angles(lengths, coupling, theta12)
    steps = [np.stack([l[..., k] * np.cos(a), l[..., k] * np.sin(a)], axis=-1) for k, a in enumerate((a1, a12, a123))]
    return np.cumsum(np.stack(steps, axis=-2), axis=-2)


def coupled_jacobian(lengths: npt.ArrayLike, coupling: npt.ArrayLike, theta12: npt.ArrayLike) -> np.ndarray:
    """Jacobian d(x_f, y_f)/d(θ1, θ2) with θ3 = λ·θ2.

    Returns:
        (..., 2, 2) array; [..., i, j] = d p_i / d θ_j [m/rad].
    """
    return coupled_forward_and_jacobian(lengths, coupling, theta12)[1]


def coupled_forward_and_jacobian(
    lengths: npt.ArrayLike, coupling: npt.ArrayLike, theta12: npt.ArrayLike
) -> tuple[np.ndarray, np.ndarray]:
    """Tip position (..., 2) [m] and Jacobian (..., 2, 2) [m/rad] from one set of sines and cosines
    (the inner loop of the iterative solvers)."""
    l, lam, a1, a12, a123 = _coupled_angles(lengths, coupling, theta12)
    s1, s12, s123 = l[..., 0] * np.sin(a1), l[..., 1] * np.sin(a12), l[..., 2] * np.sin(a123)
    c1, c12, c123 = l[..., 0] * np.cos(a1), l[..., 1] * np.cos(a12), l[..., 2] * np.cos(a123)
    g = 1.0 + lam
    jac = np.empty(np.broadcast_shapes(a1.shape, lam.shape) + (2, 2))
    jac[..., 0, 0] = -(s1 + s12 + s123)
    jac[..., 0, 1] = -(s12 + g * s123)
    jac[..., 1, 0] = c1 + c12 + c123
    jac[..., 1, 1] = c12 + g * c123
    return np.stack([jac[..., 1, 0], -jac[..., 0, 0]], axis=-1), jac


_TURN = np.array([[-1.0], [1.0]])


def link_angle_jacobian(coupling: npt.ArrayLike) -> np.ndarray:
    """(N, 3, 2) d(absolute link angles)/d(θ1, θ2) under θ3 = λ·θ2: rows (1, 0), (1, 1), (1, 1 + λ).

    The absolute angles are linear in (θ1, θ2), so this matrix also maps (θ1, θ2) to them.
    """
    lam = np.atleast_1d(np.asarray(coupling, dtype=float))
    a = np.ones((lam.shape[0], 3, 2))
    a[:, 0, 1] = 0.0
    a[:, 2, 1] += lam
    return a


def coupled_forward_and_jacobian_rows(lengths: np.ndarray, angle_jacobian: np.ndarray,
                                      theta12: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`coupled_forward_and_jacobian` for N rows in a few matrix products: the inner loop of
    the neural IK, where N is often a hand's five fingers and numpy's per-call cost dominates.

    Args:
        lengths: (N, 3) [m].
        angle_jacobian: (N, 3, 2) from :func:`link_angle_jacobian`.
        theta12: (N, 2) [rad].

    Returns:
        tip (N, 2) [m] and Jacobian (N, 2, 2) [m/rad], equal to the elementwise version to rounding.
    """
    n = theta12.shape[0]
    angles = (angle_jacobian @ theta12[:, :, None])[:, :, 0]  # (N, 3) absolute link angles
    cs = np.empty((n, 2, 3))
    np.cos(angles, out=cs[:, 0])
    np.sin(angles, out=cs[:, 1])
    cs *= lengths[:, None, :]  # l_k (cos, sin) of each link
    # m[:, :, j] = Σ_k l_k (cos, sin)_k ∂angle_k/∂θ_j. Every link angle has ∂/∂θ1 = 1, so column 0
    # is the tip itself; the Jacobian's columns are those vectors turned by 90°: (x, y) -> (-y, x).
    m = cs @ angle_jacobian
    jac = m[:, ::-1, :] * _TURN
    return m[:, :, 0], jac


def tip_distance_sq(lengths: npt.ArrayLike, coupling: npt.ArrayLike, theta2: npt.ArrayLike) -> np.ndarray:
    """Squared MCP-to-tip distance r² [m²]; with θ3 = λθ2 it depends on θ2 alone."""
    l = np.asarray(lengths, dtype=float)
    lam = np.asarray(coupling, dtype=float)
    t2 = np.asarray(theta2, dtype=float)
    l1, l2, l3 = l[..., 0], l[..., 1], l[..., 2]
    return (
        l1 * l1
        + l2 * l2
        + l3 * l3
        + 2 * l1 * l2 * np.cos(t2)
        + 2 * l1 * l3 * np.cos((1 + lam) * t2)
        + 2 * l2 * l3 * np.cos(lam * t2)
    )


def tip_distance_sq_derivative(lengths: npt.ArrayLike, coupling: npt.ArrayLike, theta2: npt.ArrayLike) -> np.ndarray:
    """d(r²)/dθ2 [m²/rad]."""
    l = np.asarray(lengths, dtype=float)
    lam = np.asarray(coupling, dtype=float)
    t2 = np.asarray(theta2, dtype=float)
    l1, l2, l3 = l[..., 0], l[..., 1], l[..., 2]
    return -2 * (
        l1 * l2 * np.sin(t2) + l1 * l3 * (1 + lam) * np.sin((1 + lam) * t2) + l2 * l3 * lam * np.sin(lam * t2)
    )


def tip_distance_drop(lengths: npt.ArrayLike, coupling: npt.ArrayLike, theta2_ref: npt.ArrayLike,
                      theta2: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """D = r²(θ2_ref) - r²(θ2) [m²] and dD/dθ2, without the cancellation of subtracting r².

    Uses cos a - cos b = 2 sin((a+b)/2) sin((b-a)/2), so D is accurate to relative eps even where
    θ2 is close to θ2_ref (where r² has its maximum and a plain difference loses all digits).
    """
    l = np.asarray(lengths, dtype=float)
    lam = np.asarray(coupling, dtype=float)
    a = np.asarray(theta2_ref, dtype=float)
    b = np.asarray(theta2, dtype=float)
    l1, l2, l3 = l[..., 0], l[..., 1], l[..., 2]
    drop = np.zeros(np.broadcast_shapes(a.shape, b.shape, l1.shape, lam.shape))
    for w, k in ((l1 * l2, 1.0), (l1 * l3, 1.0 + lam), (l2 * l3, lam)):
        drop = drop + 4 * w * np.sin(k * (a + b) / 2) * np.sin(k * (b - a) / 2)
    return drop, -tip_distance_sq_derivative(l, lam, b)
