"""A cylinder lying on the table, its axis along the body's y axis (across the fingers)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from handsim.objects.shapes.base import CircleSection, Section, Shape, horizontal_normal

if TYPE_CHECKING:
    import trimesh

SECTIONS = 48  # facets of the cylinder's mesh


@dataclass(frozen=True)
class Cylinder(Shape):
    radius: float
    half_length: float

    name = "cylinder"
    size_doc = "(radius, half_length), lying, its axis along y"
    size_names = ("radius", "half_length")

    @property
    def rest_height(self) -> float:
        """Its apothem: the mesh rests on a facet, not on an edge."""
        return float(self.radius * np.cos(np.pi / SECTIONS))

    def half_extents(self) -> tuple[float, float]:
        return float(self.radius), float(self.half_length)

    def mesh(self) -> trimesh.Trimesh:
        import trimesh

        m = trimesh.creation.cylinder(radius=self.radius, height=2 * self.half_length, sections=SECTIONS)
        m.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))  # axis z -> y
        # half a facet about the axis: a facet, not an edge, faces the table (no rocking)
        m.apply_transform(trimesh.transformations.rotation_matrix(np.pi / SECTIONS, [0, 1, 0]))
        return m

    def section(self, centre: np.ndarray, point: np.ndarray, u: np.ndarray) -> Section | None:
        """A disc, for planes across its axis (u = ±x) within its length; else None."""
        u = np.asarray(u, dtype=float)
        if abs(u[1]) > 1e-9:
            return None
        d = float((centre - np.asarray(point, dtype=float)) @ horizontal_normal(u))
        return CircleSection(np.array([float(centre @ u), centre[2]]), self.radius) if abs(d) < self.half_length else None

    def offset_from_contact(self, centre: np.ndarray, yaw: float, point: np.ndarray, normal: np.ndarray,
                            face: np.ndarray) -> np.ndarray:
        """The axis is the point plus the radius along the normal, across it (x); nothing is
        learned along the axis."""
        out = np.zeros(3)
        out[0] = (np.asarray(point, dtype=float) + self.radius * np.asarray(normal, dtype=float) - centre)[0]
        return out
