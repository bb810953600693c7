"""A sphere, collided as MuJoCo's primitive (a faceted sphere would rest on a vertex and roll)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from handsim.objects.shapes.base import Shape

if TYPE_CHECKING:
    import mujoco
    import trimesh


@dataclass(frozen=True)
class Sphere(Shape):
    radius: float

    name = "sphere"
    size_doc = "(radius,)"
    size_names = ("radius",)

    def build_mesh(self) -> trimesh.Trimesh:
        import trimesh

        return trimesh.creation.icosphere(subdivisions=5, radius=self.radius)

    def add_geom(self, body: mujoco.MjsBody, spec: mujoco.MjSpec, mass: float, geom: dict[str, Any]) -> None:
        import mujoco

        i = 0.4 * mass * self.radius**2  # a solid sphere's moment of inertia [kg m^2]
        body.ipos = [0.0, 0.0, 0.0]
        body.fullinertia = [i, i, i, 0.0, 0.0, 0.0]
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[self.radius, 0, 0], **geom)
