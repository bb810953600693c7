"""An ellipsoid, its semi-axes along the body's axes, collided as MuJoCo's ellipsoid."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from handsim.objects.shapes.base import Shape, set_inertia

if TYPE_CHECKING:
    import mujoco
    import trimesh


@dataclass(frozen=True)
class Ellipsoid(Shape):
    semi_x: float
    semi_y: float
    semi_z: float

    name = "ellipsoid"
    size_doc = "(semi_x, semi_y, semi_z)"
    size_names = ("semi_x", "semi_y", "semi_z")

    def build_mesh(self) -> trimesh.Trimesh:
        import trimesh

        m = trimesh.creation.icosphere(subdivisions=5, radius=1.0)
        m.apply_scale(self.size)
        return m

    def add_geom(self, body: mujoco.MjsBody, spec: mujoco.MjSpec, mass: float, geom: dict[str, Any]) -> None:
        import mujoco

        set_inertia(body, self._mesh, mass)
        body.ipos = [0.0, 0.0, 0.0]  # the tessellation's centre of mass is the ellipsoid's, but for round-off
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_ELLIPSOID, size=list(self.size), **geom)
