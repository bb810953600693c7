"""The approach: the palm's orientation at the grasp, and the frame the planner works in.

The planner (``handsim.grasp.planner``) places a palm that faces down onto an object below it.
Every approach is that grasp in a turned frame: the *plan frame* is the world turned about the
object's centre by ``Approach.rotation``ᵀ, so that in it the palm faces down; the object is turned
with it (``TurnedObject``), the table becomes a plane that is no longer horizontal (``floor``),
and the plan found there is turned back into the world (``to_world``), the palm's orientation
then ``rotation``.

- ``top``: the palm faces down (the plan frame is the world), the hand descends onto the object.
- ``side``: the palm faces the object horizontally, the fingers' row upright (the index on top)
  and their planes horizontal, so that they wrap around an object standing upright as a person
  takes a bottle, a can or a glass; the hand comes towards the object along the floor.
  ``yaw`` is the direction it faces (about the vertical): where the object is narrowest across
  the fingers' contacts first, so that a mug's handle points along the approach, out of the
  fingers' way (Cini et al., "On the choice of grasp type and location when handling an object",
  Science Robotics 2019: people take an upright object from the side, by its body).

Which approach, for ``[grasp] approach = "auto"``: from the side first for an object that stands
upright (taller than it is wide across its narrowest, by more than a millimetre), from above first
for one that lies or is as tall as wide (a ball, a cube); the other is tried where the first finds
no grasp. Either faces one of ``YAWS`` fixed directions or along one of the object's own footprint axes.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from handsim.objects.body import GraspObject
from handsim.objects.geometry import plane_section, revolution_twist
from handsim.objects.shapes import Section
from handsim.objects.shapes.base import RADIAL_TWIST

__all__ = ["Approach", "TurnedObject", "approaches", "floor", "to_world", "YAWS"]

YAWS = 8  # directions an approach may face, evenly about the vertical


def _rz(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


_RX90 = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])  # +90° about x: y -> z, z -> -y


@dataclass(frozen=True)
class Approach:
    """How the palm meets the object: ``name`` "top" or "side"; ``yaw`` [rad] the hand's turn
    about the vertical (0: the fingers point +x; a side approach's palm then faces +y)."""

    name: str
    yaw: float = 0.0

    @property
    def rotation(self) -> np.ndarray:
        """(3, 3) world <- plan frame: the palm's orientation at the grasp."""
        return _rz(self.yaw) if self.name == "top" else _rz(self.yaw) @ _RX90

    @property
    def away(self) -> np.ndarray:
        """(3,) world unit vector from the object to the palm: the hand comes in against it and
        backs off along it (up, for ``top``)."""
        return self.rotation[:, 2].copy()

    @property
    def quat(self) -> np.ndarray:
        """(4,) the palm's orientation (w, x, y, z)."""
        import mujoco

        q = np.empty(4)
        mujoco.mju_mat2Quat(q, self.rotation.ravel())
        return q

    def describe(self) -> dict[str, object]:
        return {"approach": self.name, "yaw_rad": self.yaw, "palm_faces": (-self.away).round(6).tolist()}


class TurnedObject:
    """The object as the planner sees it in an approach's plane frame: its mesh turned by
    ``rotation``ᵀ about its centre; the interface of ``GraspObject`` the planner reads."""

    def __init__(self, obj: GraspObject, rotation: np.ndarray) -> None:
        self.obj, self.shape, self.size, self.friction = obj, obj.shape, obj.size, obj.friction
        self.centre = obj.centre
        self.com = self.centre + rotation.T @ (obj.com - self.centre)
        v, self._faces = obj.shape.world(obj.centre, obj.yaw)
        self._v = self.centre + (v - self.centre) @ rotation  # rows: Rᵀ (v - c)
        self.half_height = float(self._v[:, 2].max() - self.centre[2])
        lo, hi = self._v[:, :2].min(axis=0), self._v[:, :2].max(axis=0)
        self.footprint = (float(hi[0] - lo[0]) / 2, float(hi[1] - lo[1]) / 2)
        self._sections: dict[tuple[float, ...], Section | None] = {}
        self.radial = revolution_twist(self._v, self._faces, self.centre) <= RADIAL_TWIST

    def section(self, point: np.ndarray, u: np.ndarray) -> Section | None:
        u = np.asarray(u, dtype=float)
        n = np.array([-u[1], u[0], 0.0])
        key = (*np.round(u, 12), round(float(n @ np.asarray(point, dtype=float)), 12))
        if key not in self._sections:
            self._sections[key] = plane_section(self._v, self._faces, np.asarray(point, dtype=float), u)
        return self._sections[key]


def floor(approach: Approach, centre: np.ndarray, table_top: float) -> tuple[np.ndarray, float]:
    """The table top in the plan frame: (n (3,), c) such that a point x of the plan frame is above
    the table by n·x - c."""
    n = approach.rotation.T @ np.array([0.0, 0.0, 1.0])
    return n, float(table_top - centre[2] + n @ centre)


TIE = 1e-3  # [m] extents a millimetre apart count as equal (a mesh's facets make a ball's differ by less)


def _wrap(angle: float) -> float:
    return float((angle + np.pi) % (2 * np.pi) - np.pi)


def _narrowest(v: np.ndarray) -> tuple[float, float]:
    """The direction [rad] across which the vertices ``v`` (V, 3) are narrowest horizontally, and
    that width [m] (searched over half a turn in quarter-degree steps)."""
    a = np.linspace(0.0, np.pi, 720, endpoint=False)
    widths = np.ptp(v[:, :2] @ np.stack([np.cos(a), np.sin(a)]), axis=0)
    k = int(np.argmin(widths))
    return float(a[k]), float(widths[k])


def _own_axes(v: np.ndarray) -> list[float]:
    """The directions [rad] of the object's own footprint axes: across its narrowest horizontal
    width (of its vertices ``v`` (V, 3), ``_narrowest``) and the three quarter turns from it. An
    object turned on the table (a box's faces, a marker lying at 34°) is faced along itself, not
    along the nearest of the fixed ``YAWS``; a round one's are any, and the fixed ones win their
    ties."""
    narrow = _narrowest(v)[0]
    return [_wrap(narrow + q * np.pi / 2) for q in range(4)]


def _turns(obj: GraspObject, name: str) -> list[Approach]:
    """The ``name`` approaches at every yaw, best first: the narrowest across the fingers'
    contacts (the plan frame's x), then the one whose near side is nearest the object's centre
    of mass (a mug's handle away from the palm, not towards it), then the one whose far side is
    farthest from it (the handle straight back, out of the fingers' wrap); extents a millimetre
    apart count as ties (the fixed ``YAWS`` first, then the object's own axes and the direction
    of its centre of mass from its footprint's centre), and a yaw that repeats another's extents
    is taken as a symmetry of the object and dropped."""
    mesh = obj.shape.mesh()
    v = obj.shape.world(np.zeros(3), obj.yaw)[0]  # about its centre
    com = _rz(obj.yaw) @ np.asarray(mesh.center_mass)  # uniform density
    yaws = [_wrap(2 * np.pi * k / YAWS) for k in range(YAWS)] + _own_axes(v)
    if np.hypot(com[0], com[1]) > TIE:  # its mass off its footprint's centre (a mug's handle): along it too
        yaws += [_wrap(float(np.arctan2(com[1], com[0])) + q * np.pi / 2) for q in range(4)]
    turns = []
    for k, yaw in enumerate(yaws):
        a = Approach(name, yaw)
        R = a.rotation
        across = round(float(np.ptp(v @ R[:, 0])), 3)
        depth = round(float(((v - com) @ R[:, 2]).max()), 3)  # its near side from its centre of mass
        behind = round(float(((com - v) @ R[:, 2]).max()), 3)  # its far side: a handle straight back, the most
        turns.append((across, depth, -behind, k, a))
    out, seen = [], set()
    for across, depth, _, _, a in sorted(turns, key=lambda t: t[:4]):
        if (across, depth) not in seen:
            seen.add((across, depth))
            out.append(a)
    return out


def approaches(obj: GraspObject, which: str) -> list[Approach]:
    """The approaches to try, best first (the module docstring): ``which`` "top", "side" or "auto"."""
    top, side = _turns(obj, "top"), _turns(obj, "side")
    if which == "top":
        return top
    if which == "side":
        return side
    v = obj.shape.world(np.zeros(3), obj.yaw)[0]
    # taller than it is wide across its narrowest, by more than a tie (a ball, a cube, a cylinder
    # lying as tall as it is wide: from above, whatever way they are turned)
    upright = float(np.ptp(v[:, 2])) > _narrowest(v)[1] + TIE
    return side + top if upright else top + side


def to_world(plan, approach: Approach, centre: np.ndarray):  # type: ignore[no-untyped-def]
    """A plan found in ``approach``'s plan frame, turned into the world (its palm position and its
    contacts; the finger-plane targets and joint angles are the hand's own and stay)."""
    R = approach.rotation

    def point(x: np.ndarray) -> np.ndarray:
        return centre + R @ (x - centre)

    fingers = {f: dataclasses.replace(fp, contact_world=point(fp.contact_world), normal_world=R @ fp.normal_world)
               for f, fp in plan.fingers.items()}
    return dataclasses.replace(plan, palm=point(plan.palm), fingers=fingers, approach=approach)
