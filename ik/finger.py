"""A planar three-joint finger: link lengths, DIP/PIP coupling, joint limits, placement."""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from ik import kinematics, mjcf  # mjcf imports MuJoCo only when called
from ik.errors import InputError

__all__ = ["Finger", "HUMAN_LIMITS", "FingerArrays", "finger_arrays"]

#: Human active range of motion [rad] (Hume et al. 1990): MCP -20..90 deg, PIP 0..110 deg,
#: DIP 0..90 deg. Used when a Finger is built by hand without limits.
HUMAN_LIMITS: tuple[tuple[float, float], ...] = (
    (math.radians(-20.0), math.radians(90.0)),
    (0.0, math.radians(110.0)),
    (0.0, math.radians(90.0)),
)

_GRID = 1025  # samples of r(θ2) used to check that the tip distance is monotone in θ2


@dataclass(frozen=True)
class Finger:
    """A finger whose DIP is coupled to its PIP, θ3 = λ·θ2, moving in a plane.

    Args:
        lengths: (l1, l2, l3) proximal, middle and distal link lengths [m].
        coupling: λ in θ3 = λ·θ2 [-], in (0, 1.5].
        limits: ((lo, hi),) * 3 joint ranges of MCP, PIP, DIP [rad]; human ranges by default.
        name: the finger's name (its joint prefix in a hand model).
        origin: (3,) world position of the MCP axis [m].
        rotation: (3, 3) world-from-plane rotation; columns are the plane's x_f and y_f axes and
            the joint axis.
    """

    lengths: tuple[float, float, float]
    coupling: float
    limits: tuple[tuple[float, float], ...] = HUMAN_LIMITS
    name: str = "finger"
    origin: np.ndarray = field(default_factory=lambda: np.zeros(3), compare=False, repr=False)
    rotation: np.ndarray = field(default_factory=lambda: np.eye(3), compare=False, repr=False)
    _r2_table: tuple[np.ndarray, np.ndarray] = field(init=False, compare=False, repr=False)  # θ2 grid, r² on it
    _r2_lists: tuple[list[float], list[float]] = field(init=False, compare=False, repr=False)  # θ2 grid, -r² on it

    def __post_init__(self) -> None:
        lengths = tuple(float(v) for v in self.lengths)
        if len(lengths) != 3 or not all(math.isfinite(v) and v > 0 for v in lengths):
            raise InputError(f"finger {self.name!r}: lengths must be three positive finite metres, got {self.lengths}")
        lam = float(self.coupling)
        if not (math.isfinite(lam) and 0.0 < lam <= 1.5):
            raise InputError(f"finger {self.name!r}: coupling λ must be in (0, 1.5], got {self.coupling}")
        limits = tuple((float(lo), float(hi)) for lo, hi in self.limits)
        if len(limits) != 3 or not all(math.isfinite(lo) and math.isfinite(hi) and lo < hi for lo, hi in limits):
            raise InputError(f"finger {self.name!r}: limits must be three finite (lo < hi) pairs [rad], got {self.limits}")
        object.__setattr__(self, "lengths", lengths)
        object.__setattr__(self, "coupling", lam)
        object.__setattr__(self, "limits", limits)
        object.__setattr__(self, "origin", np.asarray(self.origin, dtype=float).reshape(3))
        object.__setattr__(self, "rotation", np.asarray(self.rotation, dtype=float).reshape(3, 3))
        lo2, hi2 = self.theta2_range
        if lo2 >= hi2:
            raise InputError(
                f"finger {self.name!r}: PIP range {limits[1]} and DIP range {limits[2]} admit no θ2 with θ3 = {lam}·θ2"
            )
        grid = np.linspace(lo2, hi2, _GRID)
        r2 = kinematics.tip_distance_sq(self.lengths, lam, grid)
        object.__setattr__(self, "_r2_table", (grid, r2))
        # the same table as Python floats, for the scalar path (``theta2_bracket_scalar``)
        object.__setattr__(self, "_r2_lists", (grid.tolist(), (-r2).tolist()))
        if not np.all(np.diff(r2) < 0):
            raise InputError(
                f"finger {self.name!r}: the tip distance is not monotone over θ2 in [{lo2:.3f}, {hi2:.3f}] rad; "
                "the coupled inverse kinematics would not be unique"
            )

    # -- construction -------------------------------------------------------------------------
    @classmethod
    def from_mjcf(cls, path: str | Path, finger: str | None = None) -> Finger:
        """Read a finger from an MJCF model (lengths, λ, limits and placement).

        Args:
            path: an MJCF file (a robot or a scene including it).
            finger: the finger's name in a hand model (its joints are ``{finger}_mcp`` ...);
                None for a single finger whose joints are ``mcp``, ``pip``, ``dip``.
        """
        return cls(**mjcf.read_finger_file(path, finger))

    @classmethod
    def from_model(cls, model: Any, finger: str | None = None, source: str = "model", data: Any = None) -> Finger:
        """Read a finger from a compiled ``mujoco.MjModel`` (optionally with an ``MjData`` forwarded
        at qpos0, shared by the model's fingers); see :meth:`from_mjcf`."""
        return cls(**mjcf.read_finger(model, finger, source, data))

    # -- derived quantities -------------------------------------------------------------------
    @property
    def theta2_range(self) -> tuple[float, float]:
        """Range of θ2 [rad] that keeps both PIP and DIP = λ·θ2 inside their limits."""
        (_, _), (plo, phi), (dlo, dhi) = self.limits
        lam = self.coupling
        return max(plo, dlo / lam), min(phi, dhi / lam)

    def theta2_bracket(self, r2: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(lo, hi, start) θ2 [rad] for r(θ2)² = r2 (r2 clipped to the reach), from a table: the
        table's cell holding the root widened by a cell each side (within the range), so that a
        root on a node of the table lies inside the bracket, not on its end; and the linear
        interpolation of the cell, Newton's start."""
        grid, table = self._r2_table  # table decreases along grid
        k = np.searchsorted(-table, -r2)  # first index with table <= r2
        k = np.clip(k, 1, len(grid) - 1)
        r2a, r2b = table[k - 1], table[k]
        frac = np.clip((r2a - r2) / np.where(r2a > r2b, r2a - r2b, 1.0), 0.0, 1.0)
        start = grid[k - 1] + frac * (grid[k] - grid[k - 1])
        return grid[np.maximum(k - 2, 0)], grid[np.minimum(k + 1, len(grid) - 1)], start

    def theta2_bracket_scalar(self, r2: float) -> tuple[float, float, float]:
        """``theta2_bracket`` for one ``r2`` in Python floats, step for step (the same bits): the
        planner's few-target IK, where numpy's per-call overhead would be the whole cost."""
        grid, neg = self._r2_lists
        k = min(max(bisect.bisect_left(neg, -r2), 1), len(grid) - 1)  # np.searchsorted(-table, -r2)
        r2a, r2b = -neg[k - 1], -neg[k]
        frac = min(max((r2a - r2) / (r2a - r2b if r2a > r2b else 1.0), 0.0), 1.0)
        start = grid[k - 1] + frac * (grid[k] - grid[k - 1])
        return grid[max(k - 2, 0)], grid[min(k + 1, len(grid) - 1)], start

    @property
    def reach_range(self) -> tuple[float, float]:
        """(r_min, r_max): the tip's distance from the MCP axis over the θ2 range [m]."""
        lo2, hi2 = self.theta2_range
        r2 = kinematics.tip_distance_sq(self.lengths, self.coupling, np.array([hi2, lo2]))
        return float(np.sqrt(r2[0])), float(np.sqrt(r2[1]))

    @property
    def coupled_limits(self) -> np.ndarray:
        """(2, 2) limits of the independent joints (θ1, θ2) under the coupling [rad]."""
        return np.array([self.limits[0], self.theta2_range])

    # -- kinematics ---------------------------------------------------------------------------
    def forward(self, theta: npt.ArrayLike) -> np.ndarray:
        """Eqs. (1)-(3): (..., 3) joint angles [rad] -> (..., 3) (x_f, y_f, θ_f) [m, m, rad]."""
        return kinematics.forward(self.lengths, theta)

    def coupled(self, theta12: npt.ArrayLike) -> np.ndarray:
        """(..., 2) (θ1, θ2) -> (..., 3) (θ1, θ2, λ·θ2) [rad]."""
        t = np.asarray(theta12, dtype=float)
        return np.concatenate([t, self.coupling * t[..., 1:2]], axis=-1)

    def tip(self, theta12: npt.ArrayLike) -> np.ndarray:
        """(..., 2) (θ1, θ2) [rad] -> (..., 2) fingertip (x_f, y_f) [m] under the coupling."""
        return kinematics.coupled_forward(self.lengths, self.coupling, theta12)

    def joints(self, theta12: npt.ArrayLike) -> np.ndarray:
        """(..., 2) (θ1, θ2) [rad] -> (..., 3, 2) the PIP, DIP and fingertip (x_f, y_f) [m]."""
        return kinematics.coupled_joints(self.lengths, self.coupling, theta12)

    def jacobian(self, theta12: npt.ArrayLike) -> np.ndarray:
        """(..., 2) (θ1, θ2) [rad] -> (..., 2, 2) d(x_f, y_f)/d(θ1, θ2) [m/rad]."""
        return kinematics.coupled_jacobian(self.lengths, self.coupling, theta12)

    def within_limits(self, theta: npt.ArrayLike, atol: float = 1e-9) -> np.ndarray:
        """(..., 3) joint angles -> (...) True where every joint is inside its range (± atol)."""
        t = np.asarray(theta, dtype=float)
        lim = np.asarray(self.limits)
        return np.all((t >= lim[:, 0] - atol) & (t <= lim[:, 1] + atol), axis=-1)

    # -- frames -------------------------------------------------------------------------------
    def to_world(self, points: npt.ArrayLike) -> np.ndarray:
        """(..., 2) points in the finger plane [m] -> (..., 3) world points [m]."""
        p = np.asarray(points, dtype=float)
        return self.origin + p[..., 0:1] * self.rotation[:, 0] + p[..., 1:2] * self.rotation[:, 1]

    def to_plane(self, points: npt.ArrayLike) -> np.ndarray:
        """(..., 3) world points [m] -> (..., 2) coordinates in the finger plane [m]."""
        p = np.asarray(points, dtype=float) - self.origin
        return p @ self.rotation[:, :2]


@dataclass(frozen=True)
class FingerArrays:
    """Per-row finger parameters for a batch of N targets (several fingers solved at once)."""

    lengths: np.ndarray  # (N, 3) [m]
    coupling: np.ndarray  # (N,) [-]
    limits: np.ndarray  # (N, 2, 2) limits of (θ1, θ2) [rad]
    fingers: tuple[Finger, ...]  # (N,) the finger of each row


def finger_arrays(finger: Finger | Sequence[Finger], n: int) -> FingerArrays:
    """Broadcast one finger, or one finger per target, to arrays for n targets."""
    if isinstance(finger, Finger):
        fingers: tuple[Finger, ...] = (finger,) * n
    else:
        fingers = tuple(finger)
        if len(fingers) != n:
            raise InputError(f"got {len(fingers)} fingers for {n} targets; give one finger or one per target")
        for f in fingers:
            if not isinstance(f, Finger):
                raise TypeError(f"expected ik.Finger, got {type(f).__name__}")
    if not fingers:
        return FingerArrays(np.zeros((0, 3)), np.zeros(0), np.zeros((0, 2, 2)), ())
    if len({id(f) for f in fingers}) == 1:
        f = fingers[0]
        return FingerArrays(
            np.broadcast_to(np.asarray(f.lengths), (n, 3)),
            np.full(n, f.coupling),
            np.broadcast_to(f.coupled_limits, (n, 2, 2)),
            fingers,
        )
    return FingerArrays(
        np.array([f.lengths for f in fingers]),
        np.array([f.coupling for f in fingers]),
        np.array([f.coupled_limits for f in fingers]),
        fingers,
    )
