"""A box, axis-aligned in its body frame."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from handsim.objects.shapes.base import RectSection, Section, Shape, horizontal_normal

if TYPE_CHECKING:
    import trimesh


@dataclass(frozen=True)
class Box(Shape):
    half_x: float
    half_y: float
    half_z: float

    name = "box"
    size_doc = "(half_x, half_y, half_z)"
    size_names = ("half_x", "half_y", "half_z")

    @property
    def rest_height(self) -> float:
        return float(self.half_z)

    def half_extents(self) -> tuple[float, float]:
        return float(self.half_x), float(self.half_y)

    def mesh(self) -> trimesh.Trimesh:
        import trimesh

        return trimesh.creation.box(extents=2 * np.asarray(self.size))

    def section(self, centre: np.ndarray, point: np.ndarray, u: np.ndarray) -> Section | None:
        """A rectangle, for planes across its y axis (u = ±x) within its width; else None."""
        u = np.asarray(u, dtype=float)
        if abs(u[1]) > 1e-9:
            return None
        d = float((centre - np.asarray(point, dtype=float)) @ horizontal_normal(u))
        if abs(d) >= self.half_y:
            return None
        return RectSection(np.array([float(centre @ u), centre[2]]), np.array([self.half_x, self.half_z]))

    def offset_from_contact(self, centre: np.ndarray, yaw: float, point: np.ndarray, normal: np.ndarray,
                            face: np.ndarray) -> np.ndarray:
        """The point's distance beyond the face the finger was to press, along that face's normal
        (nothing is learned along the face); a touch on the top face (a fingertip landing on the
        edge of a box nearer than perceived) says the box reaches at least that far. The estimate
        assumes the box is turned as perceived."""
        p, n = np.asarray(point, dtype=float), np.asarray(normal, dtype=float)
        cy, sy = np.cos(yaw), np.sin(yaw)
        axes = np.array([[cy, sy, 0.0], [-sy, cy, 0.0]])  # the box's horizontal axes (rows), world
        along = axes @ np.asarray(face, dtype=float)
        a = int(np.argmax(np.abs(along)))
        u = np.sign(along[a]) * axes[a]  # the pressed face's outward normal
        beyond = float((p - centre) @ u) - float(self.size[a])
        if abs(n[2]) > np.sqrt(0.5):  # on the top face: at least this far
            beyond = max(beyond, 0.0)
        return beyond * u
