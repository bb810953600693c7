"""Graspable objects built with trimesh and written into a scene as mesh assets.

Shapes and the meaning of ``size`` [m] (the scenario's ``[object]`` table):

    cylinder  [radius, half_length]   lying on the table, its axis along the world y axis
                                      (across the fingers)
    sphere    [radius]
    box       [half_x, half_y, half_z] axis-aligned

The body's mass is the scenario's; its centre of mass and inertia tensor are the mesh's (trimesh,
uniform density), set explicitly so MuJoCo does not recompute them. The object geom has
``priority`` 1, so its own friction applies at every contact (MuJoCo would otherwise take the
larger of the two geoms' frictions, and a "frictionless" object would not be).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import trimesh

from handsim.errors import ScenarioError

__all__ = ["GraspObject", "insert_object", "check_on_table", "OBJECT_BODY", "TABLE_GEOM"]

OBJECT_BODY = "object"
TABLE_GEOM = "table"  # the scene's table: a box whose top is at z = 0
# [s] contact time constant of the object (MuJoCo's default 0.02 lets a 10 N grip sink ~4 mm);
# 2.5 timesteps of the grasp scene, the stiffest that stays stable at its 2 ms step.
CONTACT_TIMECONST = 0.005
SIZES = {"cylinder": 2, "sphere": 1, "box": 3}
CYLINDER_SECTIONS = 48  # facets of the cylinder's mesh
PAD_CLASS, FINGERTIP_CLASS = "pad", "fingertip"  # the hand model's default classes of pad pairs and pad geoms


@dataclass(frozen=True)
class GraspObject:
    """An object of the grasp scenarios.

    Args:
        shape: "cylinder", "sphere" or "box".
        size: see the module docstring [m].
        mass: [kg].
        friction: sliding friction coefficient [-] (torsional uses MuJoCo's default scaled by
            it; the object's contacts have condim 4, so no rolling resistance: a sphere on the
            table rolls freely. condim 6, with MuJoCo's rolling default, was measured: the pinch
            lost a pose error and a noise seed of its target sweeps).
        position: (x, y) of its centre on the table [m]; it rests on the table top (z = 0).
        rgba: colour.
    """

    shape: str
    size: tuple[float, ...]
    mass: float
    friction: float
    position: tuple[float, float] = (0.0, 0.0)
    rgba: tuple[float, float, float, float] = (0.2, 0.6, 0.3, 1.0)
    yaw: float = 0.0  # [rad] about the vertical through its centre (0: the axes above)

    def __post_init__(self) -> None:
        if self.shape not in SIZES:
            raise ScenarioError(f"object shape must be one of {', '.join(map(repr, SIZES))}, got {self.shape!r}")
        if len(self.size) != SIZES[self.shape]:
            raise ScenarioError(f"a {self.shape} needs {SIZES[self.shape]} size values [m], got {len(self.size)}")

    @property
    def half_height(self) -> float:
        """How high above the table its centre rests [m]: the half height of a box, a sphere's
        radius, and a cylinder's apothem (its mesh rests on a facet, not on an edge)."""
        if self.shape == "box":
            return float(self.size[2])
        if self.shape == "cylinder":
            return float(self.size[0] * np.cos(np.pi / CYLINDER_SECTIONS))
        return float(self.size[0])

    @property
    def footprint(self) -> tuple[float, float]:
        """Half its extents along world x and y [m] (the cylinder lies with its axis along y; a
        yawed object, the box bounding its turned footprint)."""
        if self.shape == "sphere":
            return float(self.size[0]), float(self.size[0])
        fx, fy = float(self.size[0]), float(self.size[1])
        c, s = abs(np.cos(self.yaw)), abs(np.sin(self.yaw))
        return c * fx + s * fy, s * fx + c * fy

    @property
    def centre(self) -> np.ndarray:
        """(3,) centre when resting on the table [m]."""
        return np.array([self.position[0], self.position[1], self.half_height])

    def mesh(self) -> trimesh.Trimesh:
        """The object's surface in its body frame (centred at the origin)."""
        if self.shape == "cylinder":
            r, h = self.size
            m = trimesh.creation.cylinder(radius=r, height=2 * h, sections=CYLINDER_SECTIONS)
            m.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))  # axis z -> y
            # half a facet about the axis: a facet, not an edge, faces the table (no rocking)
            m.apply_transform(trimesh.transformations.rotation_matrix(np.pi / CYLINDER_SECTIONS, [0, 1, 0]))
        elif self.shape == "sphere":
            m = trimesh.creation.icosphere(subdivisions=3, radius=self.size[0])
        else:
            m = trimesh.creation.box(extents=2 * np.asarray(self.size))
        return m

    def section(self, point: np.ndarray, u: np.ndarray) -> tuple[str, np.ndarray, np.ndarray] | None:
        """The cross-section by the vertical plane through ``point`` (3,) along the horizontal unit
        ``u`` (3,), in plane coordinates (s, z) with s = p·u for a world point p.

        A sphere is cut by any vertical plane; a cylinder or box only by planes across its y axis
        (u = ±x: the fingers' planes at zero abduction), which is all the planner asks of them.

        Returns:
            ("circle", centre (2,), [radius]) or ("box", centre (2,), half extents (2,)), or None
            where the plane misses the object (or cuts a cylinder or box obliquely).
        """
        c = self.centre
        u = np.asarray(u, dtype=float)
        v = np.array([-u[1], u[0], 0.0])  # horizontal, normal to the plane
        d = float((c - np.asarray(point, dtype=float)) @ v)  # the centre's distance from the plane
        centre = np.array([float(c @ u), c[2]])
        if self.shape == "sphere":
            r = self.size[0]
            return ("circle", centre, np.array([np.sqrt(r * r - d * d)])) if abs(d) < r else None
        if abs(u[1]) > 1e-9:
            return None
        if self.shape == "cylinder":
            r, h = self.size
            return ("circle", centre, np.array([r])) if abs(d) < h else None
        hx, hy, hz = self.size
        return ("box", centre, np.array([hx, hz])) if abs(d) < hy else None

    def offset_from_contact(self, point: np.ndarray, normal: np.ndarray, face: np.ndarray) -> np.ndarray:
        """Where the object is relative to this (perceived) one, from one sensed contact: the
        horizontal shift (3,) [m] that puts ``point`` (3,) on its surface, with ``normal`` (3,) the
        sensed unit normal from the hand into the object and ``face`` (3,) the outward normal
        where the touching finger was planned to press.

        A sphere's centre is the point plus its radius along the normal (both horizontal
        components); a cylinder's axis likewise, across it (x; nothing is learned along the axis).
        A box: the point's distance beyond the face the finger was to press, along that face's
        normal (nothing is learned along the face); a touch on the top face (a fingertip landing
        on the edge of a box nearer than perceived) says the box reaches at least that far. The
        estimate assumes the object is turned as perceived."""
        p, n = np.asarray(point, dtype=float), np.asarray(normal, dtype=float)
        c = self.centre
        out = np.zeros(3)
        if self.shape in ("sphere", "cylinder"):
            out[:2] = (p + self.size[0] * n - c)[:2]
            if self.shape == "cylinder":
                out[1] = 0.0
            return out
        cy, sy = np.cos(self.yaw), np.sin(self.yaw)
        axes = np.array([[cy, sy, 0.0], [-sy, cy, 0.0]])  # the box's horizontal axes (rows), world
        along = axes @ np.asarray(face, dtype=float)
        a = int(np.argmax(np.abs(along)))
        u = np.sign(along[a]) * axes[a]  # the pressed face's outward normal
        beyond = float((p - c) @ u) - float(self.size[a])
        if abs(n[2]) > np.sqrt(0.5):  # on the top face: at least this far
            beyond = max(beyond, 0.0)
        return beyond * u


def check_on_table(obj: GraspObject, table_centre: np.ndarray, table_half: np.ndarray) -> str | None:
    """None if the object's whole footprint lies on the table top, else what is wrong and what is allowed.

    Args:
        table_centre: (2,) the table top's centre (x, y) [m].
        table_half: (2,) the table top's half extents along x and y [m].
    """
    fx, fy = obj.footprint
    lo, hi = table_centre - table_half, table_centre + table_half
    allowed_lo, allowed_hi = lo + (fx, fy), hi - (fx, fy)
    x, y = obj.position
    if allowed_lo[0] <= x <= allowed_hi[0] and allowed_lo[1] <= y <= allowed_hi[1]:
        return None
    where = (f"the table top spans x {lo[0]:g} .. {hi[0]:g} m, y {lo[1]:g} .. {hi[1]:g} m, so this {obj.shape} "
             f"(half extents {fx:g} × {fy:g} m) must have its centre within ")
    if allowed_lo[0] > allowed_hi[0] or allowed_lo[1] > allowed_hi[1]:
        return (f"position {[x, y]} m: the {obj.shape} is larger than the table top "
                f"(x {lo[0]:g} .. {hi[0]:g} m, y {lo[1]:g} .. {hi[1]:g} m)")
    return (f"position {[x, y]} m puts the {obj.shape} (partly) off the table: {where}"
            f"x {allowed_lo[0]:g} .. {allowed_hi[0]:g} m, y {allowed_lo[1]:g} .. {allowed_hi[1]:g} m")


def insert_object(spec: mujoco.MjSpec, obj: GraspObject) -> None:
    """Replace the scene's body ``object`` (if any) by ``obj`` as a trimesh-built mesh asset."""
    old = spec.body(OBJECT_BODY)
    if old is not None:
        spec.delete(old)
    for name in ("object_mesh",):
        m = spec.mesh(name)
        if m is not None:
            spec.delete(m)
    half = 0.5 * obj.yaw
    body = spec.worldbody.add_body(name=OBJECT_BODY, pos=obj.centre.tolist(), quat=[np.cos(half), 0.0, 0.0, np.sin(half)])
    body.add_freejoint(name="object_free")
    common = dict(name=OBJECT_BODY, contype=1, conaffinity=3, priority=1, condim=4,
                  friction=_friction(obj), rgba=list(obj.rgba), mass=0,
                  density=0)
    body.explicitinertial = True
    body.mass = obj.mass
    if obj.shape == "sphere":  # MuJoCo's primitive: a faceted sphere rests on a vertex and rolls
        i = 0.4 * obj.mass * obj.size[0] ** 2  # a solid sphere's moment of inertia [kg m^2]
        body.ipos = [0.0, 0.0, 0.0]
        body.fullinertia = [i, i, i, 0.0, 0.0, 0.0]
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[obj.size[0], 0, 0], solref=[CONTACT_TIMECONST, 1.0],
                      **common)
        _pad_pairs(spec, obj)
        return
    mesh = obj.mesh()
    spec.add_mesh(name="object_mesh", uservert=np.asarray(mesh.vertices, dtype=float).ravel().tolist(),
                  userface=np.asarray(mesh.faces, dtype=int).ravel().tolist())
    # The mesh's own inertia, scaled to the scenario's mass (uniform density).
    density = obj.mass / mesh.volume
    inertia = np.asarray(mesh.moment_inertia) * density  # (3, 3) [kg m^2] about the centre of mass
    body.ipos = np.asarray(mesh.center_mass, dtype=float)
    body.fullinertia = [inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2]]
    body.add_geom(
        type=mujoco.mjtGeom.mjGEOM_MESH, meshname="object_mesh",
        solref=[CONTACT_TIMECONST, 1.0], **common,
    )
    _pad_pairs(spec, obj)


def _friction(obj: GraspObject) -> list[float]:
    """The object's sliding, torsional and rolling friction (MuJoCo's defaults scaled by its μ)."""
    return [obj.friction, 0.005 * obj.friction, 0.0001 * obj.friction]


def _pad_pairs(spec: mujoco.MjSpec, obj: GraspObject) -> None:
    """The fingertip pads touch the object softly: where the model defines a default class
    ``pad`` for contact pairs (hand.xml does), each pad geom (class ``fingertip``) meets the
    object through an explicit pair of that class, with the object's friction, instead of the
    contact the object's priority would give (its own stiffness); the pads' contacts with the
    rest of the hand stay as stiff as the bones'."""
    pad = spec.find_default(PAD_CLASS)
    if pad is None:
        return
    slide, torsion, rolling = _friction(obj)
    friction = [slide, slide, torsion, rolling, rolling]  # a pair's five coefficients
    for geom in spec.geoms:
        if geom.classname.name != FINGERTIP_CLASS:
            continue
        spec.add_exclude(bodyname1=OBJECT_BODY, bodyname2=geom.parent.name)
        spec.add_pair(pad, name=f"pad_{geom.name}", geomname1=geom.name, geomname2=OBJECT_BODY, friction=friction)
