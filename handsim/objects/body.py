"""A graspable object: a shape (``handsim.objects.shapes``), its mass, friction and pose on the table."""

from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from handsim.errors import ScenarioError
from handsim.objects.shapes import SHAPES, Section, Shape

__all__ = ["GraspObject", "make_shape"]


def make_shape(name: str, size: tuple[float, ...] = (), mesh: Path | None = None, scale: float = 1.0,
               rest: str = "file", max_pieces: int = 32, hull_tolerance: float = 0.002) -> Shape:
    """The shape ``[object] shape`` names: a primitive of ``[object] size``, or ``mesh``'s file."""
    if name not in SHAPES:
        raise ScenarioError(f"object shape must be one of {', '.join(map(repr, SHAPES))}, got {name!r}")
    if name == "mesh":
        from handsim.objects.shapes.mesh import MeshShape

        if mesh is None:
            raise ScenarioError('shape = "mesh" needs mesh = "FILE" (a mesh file, relative to the scenario file)')
        if size:
            raise ScenarioError("a mesh has its own size: leave out size (scale it with scale = ...)")
        return MeshShape.from_file(mesh, scale, rest, max_pieces, hull_tolerance)
    if mesh is not None:
        raise ScenarioError(f"mesh = ... is for shape = \"mesh\"; a {name} is made from size")
    return SHAPES[name].from_size(tuple(float(v) for v in size))


@dataclass(frozen=True)
class GraspObject:
    """An object of the grasp scenarios.

    Args:
        shape: its shape and size (``make_shape``).
        mass: [kg].
        friction: sliding friction coefficient [-] (torsional uses MuJoCo's default scaled by
            it; the object's contacts have condim 4, so no rolling resistance: a sphere on the
            table rolls freely. condim 6, with MuJoCo's rolling default, was measured: the pinch
            lost a pose error and a noise seed of its target sweeps).
        position: (x, y) of its centre on the table [m]; it rests on the table top (z = 0).
        rgba: colour.
        yaw: [rad] about the vertical through its centre (0: the shape's own axes).
    """

    shape: Shape
    mass: float
    friction: float
    position: tuple[float, float] = (0.0, 0.0)
    rgba: tuple[float, float, float, float] = (0.2, 0.6, 0.3, 1.0)
    yaw: float = 0.0

    @property
    def size(self) -> tuple[float, ...]:
        return self.shape.size

    @property
    def com(self) -> np.ndarray:
        """(3,) its centre of mass resting on the table (uniform density) [m]."""
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        local = self.shape.center_mass
        return self.centre + np.array([c * local[0] - s * local[1], s * local[0] + c * local[1], local[2]])

    @property
    def radial(self) -> bool:
        """Every vertical plane through its centre cuts it alike (``Shape.radial``)."""
        return self.shape.radial

    @property
    def half_height(self) -> float:
        """How high above the table its centre rests [m]."""
        return self.shape.rest_height

    @property
    def footprint(self) -> tuple[float, float]:
        """Half its extents along world x and y [m] (a yawed object: the box bounding its turned footprint)."""
        return self.shape.footprint(self.yaw)

    @property
    def centre(self) -> np.ndarray:
        """(3,) centre when resting on the table [m]."""
        return np.array([self.position[0], self.position[1], self.half_height])

    def section(self, point: np.ndarray, u: np.ndarray) -> Section | None:
        """Its cross-section by the vertical plane through ``point`` (3,) along the horizontal
        unit ``u`` (3,), in plane coordinates (s, z) with s = p·u (see ``Shape.section``). Each
        plane is cut once: the planner asks the same planes again at other palm placements."""
        u = np.asarray(u, dtype=float)
        n = np.array([-u[1], u[0], 0.0])
        key = (*np.round(u, 12), round(float(n @ np.asarray(point, dtype=float)), 12))
        cache = self.__dict__.setdefault("_sections", {})
        if key not in cache:
            cache[key] = self.shape.section(self.centre, self.yaw, point, u)
        return cache[key]

    @functools.cached_property
    def triangles(self) -> np.ndarray:
        """(T, 3, 3) its mesh's triangles resting on the table [m] (the surface its sections cut)."""
        v, f = self.shape.world(self.centre, self.yaw)
        return v[f]

    def turn_from_contact(self, point: np.ndarray, normal: np.ndarray, offset: np.ndarray | None = None) -> float:
        """How far the object is turned about the vertical from this (perceived) one, from one
        sensed contact (see ``Shape.turn_from_contact``; ``offset``: its ``offset_from_contact``) [rad]."""
        return self.shape.turn_from_contact(self.centre, self.yaw, point, normal, offset)

    def offset_from_contact(self, point: np.ndarray, normal: np.ndarray) -> np.ndarray:
        """Where the object is relative to this (perceived) one, from one sensed contact (see
        ``Shape.offset_from_contact``)."""
        return self.shape.offset_from_contact(self.centre, self.yaw, point, normal)
