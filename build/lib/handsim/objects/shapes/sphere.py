"""A sphere, collided as MuJoCo's primitive (a faceted sphere would rest on a vertex and roll)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from handsim.objects.shapes.base import CircleSection, Section, Shape, horizontal_normal

if TYPE_CHECKING:
    import mujoco
    import trimesh


@dataclass(frozen=True)
class Sphere(Shape):
    radius: float

    name = "sphere"
    size_doc = "(radius,)"
    size_names = ("radius",)
    radial = True

    @property
    def rest_height(self) -> float:
        return float(self.radius)

    def half_extents(self) -> tuple[float, float]:
        return float(self.radius), float(self.radius)

    def footprint(self, yaw: float) -> tuple[float, float]:
        return float(self.radius), float(self.radius)

    def mesh(self) -> trimesh.Trimesh:
        import trimesh

        return trimesh.creation.icosphere(subdivisions=3, radius=self.radius)

    def section(self, centre: np.ndarray, point: np.ndarray, u: np.ndarray) -> Section | None:
        u = np.asarray(u, dtype=float)
        d = float((centre - np.asarray(point, dtype=float)) @ horizontal_normal(u))  # the centre's distance from the plane
        r = self.radius
        return CircleSection(np.array([float(centre @ u), centre[2]]), np.sqrt(r * r - d * d)) if abs(d) < r else None

    def offset_from_contact(self, centre: np.ndarray, yaw: float, point: np.ndarray, normal: np.ndarray,
                            face: np.ndarray) -> np.ndarray:
        """The centre is the point plus the radius along the normal (both horizontal components)."""
        out = np.zeros(3)
        out[:2] = (np.asarray(point, dtype=float) + self.radius * np.asarray(normal, dtype=float) - centre)[:2]
        return out

    def add_geom(self, body: mujoco.MjsBody, spec: mujoco.MjSpec, mass: float, geom: dict[str, Any]) -> None:
        import mujoco

        i = 0.4 * mass * self.radius**2  # a solid sphere's moment of inertia [kg m^2]
        body.ipos = [0.0, 0.0, 0.0]
        body.fullinertia = [i, i, i, 0.0, 0.0, 0.0]
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[self.radius, 0, 0], **geom)
