"""A capsule lying on the table, its axis along the body's y axis, collided as MuJoCo's capsule."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from handsim.objects.shapes.base import Shape, set_inertia

if TYPE_CHECKING:
    import mujoco
    import trimesh


@dataclass(frozen=True)
class Capsule(Shape):
    radius: float
    half_length: float  # of its cylindrical part, between the centres of its end caps

    name = "capsule"
    size_doc = "(radius, half_length of the cylindrical part), lying, its axis along y"
    size_names = ("radius", "half_length")

    def build_mesh(self) -> trimesh.Trimesh:
        import trimesh

        m = trimesh.creation.capsule(height=2 * self.half_length, radius=self.radius, count=[192, 96])
        m.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))  # axis z -> y
        return m

    def add_geom(self, body: mujoco.MjsBody, spec: mujoco.MjSpec, mass: float, geom: dict[str, Any]) -> None:
        import mujoco

        set_inertia(body, self._mesh, mass)
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[self.radius, self.half_length, 0],
                      quat=[np.cos(np.pi / 4), np.sin(np.pi / 4), 0.0, 0.0], **geom)  # MuJoCo's capsule lies along z
