"""The shape of a graspable object: a class a shape, whose triangle mesh is its geometry.

A shape says only what it is: its ``[object] size`` values and its surface as a mesh, centred
(its bounding box's centre at the origin) and resting as it lies on the table, and, where MuJoCo
has a smooth primitive for it (a sphere, a capsule, an ellipsoid), which geom it collides as.
Everything the planner and the closed loop ask of it is read from that mesh, the same way for
every shape (``handsim.objects.geometry``): the height its centre rests at and its footprint (the
mesh's bounds), its section by a finger's vertical plane, a contact and its normal on that section
(a ray from the section's centre), and the point of its surface a sensed contact implies (its
support point along the sensed normal). So a new shape is one file here (each subclass registers
itself by its ``name``).
"""

from __future__ import annotations

import functools
from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from handsim.errors import ScenarioError
from handsim.objects.geometry import MeshSection, closest_points, face_normals, plane_section, revolution_twist, surface_match

if TYPE_CHECKING:  # trimesh and MuJoCo only where a mesh or a geom is built
    import mujoco
    import trimesh

__all__ = ["Shape", "REGISTRY", "RADIAL_TWIST"]

RADIAL_TWIST = 0.1  # [rad] a surface of revolution's facets twist its normals by up to this (a 32-gon's π/32)
TURN_PATCH = 0.01  # [m] the patch of the perceived surface around a matched contact read for a straight side
TURN_SPREAD = 0.05  # [rad] its faces' horizontal normals within this of one direction: a straight side (a flat
# face's are one; a lying cylinder's side's, along its axis, one; a 32-gon's neighbours around it 0.2 apart)
TURN_MAX = 0.5  # [rad] a sensed normal further than this from the side's is another face's, not a turn

#: Every shape class by its name (``[object] shape``), filled as the shape modules are imported.
REGISTRY: dict[str, type[Shape]] = {}


def _yaw(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class Shape(ABC):
    """A shape of given size, in its body frame: its bounding box centred at the origin, resting
    as it lies on the table (yaw 0). Subclasses are frozen dataclasses of their dimensions [m].

    Class attributes:
        name: its ``[object] shape`` name.
        size_doc: what ``[object] size`` lists for it, with units.
        size_names: the dataclass fields ``[object] size`` fills, in order.
    Its ``radial`` (every vertical plane through its centre cuts it alike: a sphere, a standing
    can) is measured on its mesh (``geometry.revolution_twist`` within ``RADIAL_TWIST``).
    """

    name: ClassVar[str]
    size_doc: ClassVar[str]
    size_names: ClassVar[tuple[str, ...]]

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

    @abstractmethod
    def build_mesh(self) -> trimesh.Trimesh:
        """Its surface as it rests (any placement: ``mesh`` centres it), fine enough that its
        facets' normals sample its curvature (the planner's and the closed loop's geometry)."""

    def build_collision_mesh(self) -> trimesh.Trimesh:
        """The surface MuJoCo collides it as, placed as ``build_mesh`` places its surface: by
        default the same mesh; a shape may collide as a coarser one (a cylinder's 48 facets)."""
        return self.build_mesh()

    @functools.cached_property
    def _meshes(self) -> tuple[trimesh.Trimesh, trimesh.Trimesh, np.ndarray]:
        """(surface, collision, shift): both moved by shift (3,) [m] so that the collision mesh's
        bounding box is centred."""
        surface, collision = self.build_mesh(), self.build_collision_mesh()
        shift = -collision.bounds.mean(axis=0)
        surface.apply_translation(shift)
        collision.apply_translation(shift)
        return surface, collision, shift

    @property
    def body_shift(self) -> np.ndarray:
        """(3,) what moves ``build_mesh``'s frame onto the body frame [m]."""
        return self._meshes[2].copy()

    @property
    def _mesh(self) -> trimesh.Trimesh:
        return self._meshes[0]

    def mesh(self) -> trimesh.Trimesh:
        """Its surface, placed in its body frame (the collision mesh's bounding box centred at the
        origin), as it rests (a copy)."""
        return self._meshes[0].copy()

    def collision_mesh(self) -> trimesh.Trimesh:
        """What MuJoCo collides it as, in its body frame (a copy)."""
        return self._meshes[1].copy()

    @functools.cached_property
    def _arrays(self) -> tuple[np.ndarray, np.ndarray]:
        m = self._mesh
        return np.asarray(m.vertices, dtype=float), np.asarray(m.faces, dtype=int)

    @functools.cached_property
    def _collision_vertices(self) -> np.ndarray:
        return np.asarray(self._meshes[1].vertices, dtype=float)

    @functools.cached_property
    def _collision_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        m = self._meshes[1]
        return np.asarray(m.vertices, dtype=float), np.asarray(m.faces, dtype=int)

    def touched_world(self, centre: np.ndarray, yaw: float) -> tuple[np.ndarray, np.ndarray]:
        """The surface a finger touches, placed as ``world``: what MuJoCo collides it as (a decomposed
        mesh's convex pieces, a cylinder's facets), whose normals are the ones a contact reports."""
        v, f = self._collision_arrays
        return (v @ _yaw(yaw).T if yaw else v) + np.asarray(centre, dtype=float), f

    @functools.cached_property
    def center_mass(self) -> np.ndarray:
        """(3,) its centre of mass in its body frame, of uniform density [m]."""
        return np.asarray(self._mesh.center_mass, dtype=float)

    @functools.cached_property
    def radial(self) -> bool:
        """Every vertical plane through its centre cuts it alike (a surface of revolution about
        the vertical): fingers' planes may turn through its centre (``[grasp] abduction``)."""
        v, f = self._arrays
        return revolution_twist(v, f, np.zeros(3)) <= RADIAL_TWIST

    @property
    def rest_height(self) -> float:
        """How high above the table its centre rests [m]: half its collision mesh's height."""
        return float(-self._collision_vertices[:, 2].min())

    @property
    def extents(self) -> np.ndarray:
        """(3,) its extents along its body axes [m]."""
        v = self._collision_vertices
        return v.max(axis=0) - v.min(axis=0)

    def footprint(self, yaw: float) -> tuple[float, float]:
        """Half the extents along world x and y of its footprint turned by ``yaw`` [rad] [m]."""
        xy = self._collision_vertices[:, :2]
        if yaw:
            xy = xy @ _yaw(yaw)[:2, :2].T
        half = 0.5 * (xy.max(axis=0) - xy.min(axis=0))
        return float(half[0]), float(half[1])

    def world(self, centre: np.ndarray, yaw: float) -> tuple[np.ndarray, np.ndarray]:
        """Its mesh placed: vertices (V, 3) [m] with its centre at ``centre`` turned by ``yaw``, faces (F, 3)."""
        v, f = self._arrays
        return (v @ _yaw(yaw).T if yaw else v) + np.asarray(centre, dtype=float), f

    def section(self, centre: np.ndarray, yaw: float, point: np.ndarray, u: np.ndarray) -> MeshSection | None:
        """Its section by the vertical plane through ``point`` (3,) along the horizontal unit ``u``
        (3,), placed at ``centre`` turned by ``yaw``; None where the plane misses it."""
        v, f = self.world(centre, yaw)
        return plane_section(v, f, np.asarray(point, dtype=float), np.asarray(u, dtype=float))

    def offset_from_contact(self, centre: np.ndarray, yaw: float, point: np.ndarray, normal: np.ndarray) -> np.ndarray:
        """Where the object is relative to one at ``centre`` turned by ``yaw``, from one sensed
        contact at ``point`` (3,) with unit normal ``normal`` (3,) from the hand into the object:
        the horizontal shift (3,) [m] from the perceived surface's point that best explains the
        contact (``geometry.surface_match``: its normal the sensed one reversed, and, where the
        surface is flat along some direction, the nearest along it) to the contact. A sphere's centre, a cylinder's axis across it
        (nothing learned along it), a box's face along its normal (nothing learned along the face;
        a touch on the top face beyond the perceived box: the box reaches at least that far)."""
        v, f = self.touched_world(centre, yaw)
        q = surface_match(v, f, np.asarray(point, dtype=float), -np.asarray(normal, dtype=float))
        out = np.asarray(point, dtype=float) - q
        out[2] = 0.0
        return out

    def turn_from_contact(self, centre: np.ndarray, yaw: float, point: np.ndarray, normal: np.ndarray,
                          offset: np.ndarray | None = None) -> float:
        """How far the object is turned about the vertical from one at ``centre`` turned by
        ``yaw``, from one sensed contact (as ``offset_from_contact``) [rad]: where the perceived
        surface that best explains the contact (``geometry.surface_match``, shifted by the offset)
        is a straight side there (its faces within ``TURN_PATCH`` of the match face one horizontal
        direction, within ``TURN_SPREAD``: a box's face, a lying cylinder's side), the sensed
        normal's horizontal direction from that side's; 0 on a surface of revolution about the
        vertical (its turn changes nothing it touches), on a curved patch (a ball's, an apple's:
        its normals say where it is, not how it is turned), on a top (no horizontal normal) or
        where the two differ by more than ``TURN_MAX`` (another face than the one matched).
        ``offset``: ``offset_from_contact`` of the same contact, where the caller has it."""
        if self.radial:
            return 0.0
        v, f = self.touched_world(centre, yaw)
        p = np.asarray(point, dtype=float)
        m = -np.asarray(normal, dtype=float)  # the surface's outward normal, sensed
        shift = self.offset_from_contact(centre, yaw, p, normal) if offset is None else np.asarray(offset, dtype=float)
        q = surface_match(v, f, p - shift, m)  # the matched point, on the perceived surface
        tri = v[f]
        fn = face_normals(tri)
        size = np.linalg.norm(fn[:, :2], axis=1)
        gap = np.linalg.norm(closest_points(tri, q) - q, axis=1)  # each face's distance from the matched point
        at = int(np.argmin(gap))
        if np.linalg.norm(m[:2]) < 0.5 or size[at] < 0.5:
            return 0.0  # a top or a bottom there, or a touch from above: no side to read a turn from
        near = (gap <= TURN_PATCH) & (size >= 0.5)  # the side's faces around it (the matched one among them)
        h = fn[near, :2] / size[near, None]
        sensed = m[:2] / np.linalg.norm(m[:2])
        mean = h.mean(axis=0)
        mean /= max(float(np.linalg.norm(mean)), 1e-12)
        spread = np.arccos(np.clip(h @ mean, -1.0, 1.0)).max()
        if spread > TURN_SPREAD:
            return 0.0
        turn = float(np.arctan2(mean[0] * sensed[1] - mean[1] * sensed[0], mean @ sensed))
        return turn if abs(turn) <= TURN_MAX else 0.0

    def add_geom(self, body: mujoco.MjsBody, spec: mujoco.MjSpec, mass: float, geom: dict[str, Any]) -> None:
        """Add its collision geom to ``body`` (a mesh asset of ``mesh()``, with that mesh's
        inertia scaled to ``mass`` [kg], uniform density); ``geom``: the geom's other attributes."""
        import mujoco

        mesh = self._meshes[1]
        spec.add_mesh(name=f"{geom['name']}_mesh", uservert=np.asarray(mesh.vertices, dtype=float).ravel().tolist(),
                      userface=np.asarray(mesh.faces, dtype=int).ravel().tolist())
        set_inertia(body, mesh, mass)
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname=f"{geom['name']}_mesh", **geom)


def set_inertia(body: mujoco.MjsBody, mesh: trimesh.Trimesh, mass: float) -> None:
    """The body's inertia: the mesh's, of uniform density, scaled to ``mass`` [kg]."""
    inertia = np.asarray(mesh.moment_inertia) * (mass / mesh.volume)  # (3, 3) [kg m^2] about the centre of mass
    body.ipos = np.asarray(mesh.center_mass, dtype=float)
    body.fullinertia = [inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2]]
