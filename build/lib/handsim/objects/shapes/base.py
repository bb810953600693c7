"""The shape of a graspable object, and its cross-sections in a finger's vertical plane.

A shape is a class: its surface (a trimesh mesh), where its centre rests above the table, its
footprint, its section by a vertical plane, the offset of the object that a sensed contact implies,
and the MuJoCo geom it collides as. The planner and the closed loop ask only these questions, so a
new shape is one file in this package (each subclass registers itself by its ``name``).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from handsim.errors import ScenarioError

if TYPE_CHECKING:  # trimesh and MuJoCo only where a mesh or a geom is built
    import mujoco
    import trimesh

__all__ = ["Shape", "Section", "CircleSection", "RectSection", "REGISTRY"]

#: Every shape class by its name (``[object] shape``), filled as the shape modules are imported.
REGISTRY: dict[str, type[Shape]] = {}


class Section(ABC):
    """A shape's cross-section by a vertical plane, in plane coordinates (s, z): s along the
    plane's horizontal unit u (s = p·u for a world point p), z up.

    Attributes:
        centre: (2,) the section's centre (s, z) [m].
        half_width: its half extent along s [m].
        top: the z of its highest point [m].
    """

    centre: np.ndarray
    half_width: float
    top: float

    @abstractmethod
    def contact(self, side: float, phi: float) -> tuple[np.ndarray, np.ndarray]:
        """Contact point (2,) and outward unit normal (2,) on one side (+1: +s) of the section,
        ``phi`` [rad] below its equator."""

    @abstractmethod
    def outside(self, sz: np.ndarray, margin: float) -> np.ndarray:
        """(M,) True where points (M, 2) keep ``margin`` [m] from the section."""


class CircleSection(Section):
    """A disc of radius ``radius``: the section of a sphere, or of a cylinder across its axis."""

    def __init__(self, centre: np.ndarray, radius: float) -> None:
        self.centre, self.radius = np.asarray(centre, dtype=float), float(radius)
        self.half_width, self.top = self.radius, float(self.centre[1] + self.radius)

    def contact(self, side: float, phi: float) -> tuple[np.ndarray, np.ndarray]:
        n = np.array([side * np.cos(phi), -np.sin(phi)])
        return self.centre + self.radius * n, n

    def outside(self, sz: np.ndarray, margin: float) -> np.ndarray:
        return np.linalg.norm(sz - self.centre, axis=1) >= self.radius + margin


class RectSection(Section):
    """A rectangle of half extents ``half`` (2,): the section of a box by a plane across a face.

    Its contact lies on the vertical side, ``sin φ`` of 0.9 of the half height below the middle
    (φ here picks the height on a flat side; the normal is the side's)."""

    def __init__(self, centre: np.ndarray, half: np.ndarray) -> None:
        self.centre, self.half = np.asarray(centre, dtype=float), np.asarray(half, dtype=float)
        self.half_width, self.top = float(self.half[0]), float(self.centre[1] + self.half[1])

    def contact(self, side: float, phi: float) -> tuple[np.ndarray, np.ndarray]:
        hx, hz = self.half
        return np.array([self.centre[0] + side * hx, self.centre[1] - 0.9 * hz * np.sin(phi)]), np.array([side, 0.0])

    def outside(self, sz: np.ndarray, margin: float) -> np.ndarray:
        q = np.abs(sz - self.centre) - self.half
        dist = np.linalg.norm(np.maximum(q, 0), axis=1) + np.minimum(np.max(q, axis=1), 0)
        return dist >= margin


class Shape(ABC):
    """A shape of given size, in its body frame: centred at the origin, resting as it lies on the
    table (yaw 0). Subclasses are frozen dataclasses of their dimensions [m].

    Class attributes:
        name: its ``[object] shape`` name.
        size_doc: what ``[object] size`` lists for it, with units.
        radial: every vertical plane through its centre cuts it alike (a sphere): fingers'
            planes may turn through the centre (``[grasp] abduction = "converge"``).
    """

    name: ClassVar[str]
    size_doc: ClassVar[str]
    size_names: ClassVar[tuple[str, ...]]
    radial: ClassVar[bool] = False

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if "name" in cls.__dict__:
            REGISTRY[cls.name] = cls

    @classmethod
    def from_size(cls, size: tuple[float, ...]) -> Shape:
        """The shape of ``[object] size`` (validated: count and sign)."""
        n = len(cls.size_names)
        if len(size) != n:
            what = ", ".join(cls.size_names)
            raise ScenarioError(f"a {cls.name} needs {n} size value{'s' if n != 1 else ''} [m] ({what}), got {len(size)}")
        if any(not v > 0 for v in size):
            raise ScenarioError(f"a {cls.name}'s size values must all be > 0 [m], got {list(size)}")
        return cls(*size)  # type: ignore[call-arg]

    @property
    def size(self) -> tuple[float, ...]:
        """Its ``[object] size`` values [m]."""
        return tuple(float(getattr(self, n)) for n in self.size_names)

    @property
    @abstractmethod
    def rest_height(self) -> float:
        """How high above the table its centre rests [m]."""

    @abstractmethod
    def half_extents(self) -> tuple[float, float]:
        """Half its extents along its body x and y [m], as it rests."""

    def footprint(self, yaw: float) -> tuple[float, float]:
        """Half the extents along world x and y of its footprint turned by ``yaw`` [rad] (the
        box bounding the turned footprint) [m]."""
        fx, fy = self.half_extents()
        c, s = abs(np.cos(yaw)), abs(np.sin(yaw))
        return c * fx + s * fy, s * fx + c * fy

    @abstractmethod
    def mesh(self) -> trimesh.Trimesh:
        """Its surface, centred at the origin, as it rests."""

    @abstractmethod
    def section(self, centre: np.ndarray, point: np.ndarray, u: np.ndarray) -> Section | None:
        """Its section by the vertical plane through ``point`` (3,) along the horizontal unit ``u``
        (3,), with its centre at ``centre`` (3,) and yaw 0; None where the plane misses it (or
        cuts it where the planner has no section of it)."""

    @abstractmethod
    def offset_from_contact(self, centre: np.ndarray, yaw: float, point: np.ndarray, normal: np.ndarray,
                            face: np.ndarray) -> np.ndarray:
        """Where the object is relative to one at ``centre`` (3,) turned by ``yaw``, from one
        sensed contact: the horizontal shift (3,) [m] that puts ``point`` (3,) on its surface;
        ``normal`` (3,) is the sensed unit normal from the hand into the object, ``face`` (3,) the
        outward normal where the touching finger was planned to press."""

    def add_geom(self, body: mujoco.MjsBody, spec: mujoco.MjSpec, mass: float, geom: dict[str, Any]) -> None:
        """Add its collision geom to ``body`` (a mesh asset of ``mesh()``, with that mesh's
        inertia scaled to ``mass`` [kg], uniform density); ``geom``: the geom's other attributes."""
        import mujoco

        mesh = self.mesh()
        spec.add_mesh(name=f"{geom['name']}_mesh", uservert=np.asarray(mesh.vertices, dtype=float).ravel().tolist(),
                      userface=np.asarray(mesh.faces, dtype=int).ravel().tolist())
        inertia = np.asarray(mesh.moment_inertia) * (mass / mesh.volume)  # (3, 3) [kg m^2] about the centre of mass
        body.ipos = np.asarray(mesh.center_mass, dtype=float)
        body.fullinertia = [inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2]]
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname=f"{geom['name']}_mesh", **geom)


def horizontal_normal(u: np.ndarray) -> np.ndarray:
    """(3,) the horizontal unit normal of the vertical plane along the horizontal unit ``u``."""
    return np.array([-u[1], u[0], 0.0])
