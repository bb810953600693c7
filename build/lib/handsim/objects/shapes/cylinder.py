"""A cylinder lying on the table, its axis along the body's y axis (across the fingers), collided
as its mesh (which rests on a facet, not an edge, so that it does not rock)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from handsim.objects.shapes.base import Shape

if TYPE_CHECKING:
    import trimesh

SECTIONS = 48  # facets of the mesh MuJoCo collides it as
SURFACE_SECTIONS = 256  # facets of the surface the planner and the closed loop read: its curvature, finely


@dataclass(frozen=True)
class Cylinder(Shape):
    radius: float
    half_length: float

    name = "cylinder"
    size_doc = "(radius, half_length), lying, its axis along y"
    size_names = ("radius", "half_length")

    def _lying(self, sections: int) -> trimesh.Trimesh:
        import trimesh

        m = trimesh.creation.cylinder(radius=self.radius, height=2 * self.half_length, sections=sections)
        m.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))  # axis z -> y
        # half a facet about the axis: a facet, not an edge, faces the table (no rocking)
        m.apply_transform(trimesh.transformations.rotation_matrix(np.pi / sections, [0, 1, 0]))
        return m

    def build_mesh(self) -> trimesh.Trimesh:
        return self._lying(SURFACE_SECTIONS)

    def build_collision_mesh(self) -> trimesh.Trimesh:
        return self._lying(SECTIONS)
