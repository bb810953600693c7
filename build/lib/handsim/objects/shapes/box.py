"""A box, axis-aligned in its body frame, collided as its mesh."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from handsim.objects.shapes.base import Shape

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

    def build_mesh(self) -> trimesh.Trimesh:
        import trimesh

        return trimesh.creation.box(extents=2 * np.asarray(self.size))
