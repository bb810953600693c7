"""The object in a scene: inserted into the scene's spec as a body with its geom, and checked to
rest on the scene's table.

The body's mass is the scenario's; its centre of mass and inertia tensor are its shape's (uniform
density), set explicitly so MuJoCo does not recompute them. The object geom has ``priority`` 1, so
its own friction applies at every contact (MuJoCo would otherwise take the larger of the two
geoms' frictions, and a "frictionless" object would not be).
"""

from __future__ import annotations

import mujoco
import numpy as np

from handsim.objects.body import GraspObject
from handsim.physics.hand import pad_rolling_lever
from handsim.physics.names import OBJECT_BODY, TABLE_GEOM

__all__ = ["insert_object", "check_on_table", "OBJECT_BODY", "TABLE_GEOM"]

# [s] contact time constant of the object (MuJoCo's default 0.02 lets a 10 N grip sink ~4 mm);
# 2.5 timesteps of the grasp scene, the stiffest that stays stable at its 2 ms step.
CONTACT_TIMECONST = 0.005
PAD_CLASS, FINGERTIP_CLASS = "pad", "fingertip"  # the hand model's default classes of pad pairs and pad geoms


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
    where = (f"the table top spans x {lo[0]:g} .. {hi[0]:g} m, y {lo[1]:g} .. {hi[1]:g} m, so this {obj.shape.name} "
             f"(half extents {fx:.3g} × {fy:.3g} m) must have its centre within ")
    if allowed_lo[0] > allowed_hi[0] or allowed_lo[1] > allowed_hi[1]:
        return (f"position {[x, y]} m: the {obj.shape.name} is larger than the table top "
                f"(x {lo[0]:g} .. {hi[0]:g} m, y {lo[1]:g} .. {hi[1]:g} m)")
    return (f"position {[x, y]} m puts the {obj.shape.name} (partly) off the table: {where}"
            f"x {allowed_lo[0]:.3g} .. {allowed_hi[0]:.3g} m, y {allowed_lo[1]:.3g} .. {allowed_hi[1]:.3g} m")


def insert_object(spec: mujoco.MjSpec, obj: GraspObject) -> None:
    """Replace the scene's body ``object`` (if any) by ``obj``, collided as its shape's geom."""
    old = spec.body(OBJECT_BODY)
    if old is not None:
        spec.delete(old)
    for mesh in [m for m in spec.meshes if m.name.startswith(OBJECT_BODY)]:
        spec.delete(mesh)
    half = 0.5 * obj.yaw
    body = spec.worldbody.add_body(name=OBJECT_BODY, pos=obj.centre.tolist(), quat=[np.cos(half), 0.0, 0.0, np.sin(half)])
    body.add_freejoint(name="object_free")
    body.explicitinertial = True
    body.mass = obj.mass
    obj.shape.add_geom(body, spec, obj.mass, dict(name=OBJECT_BODY, contype=1, conaffinity=3, priority=1, condim=4,
                                                 friction=_friction(obj), rgba=list(obj.rgba), mass=0, density=0,
                                                 solref=[CONTACT_TIMECONST, 1.0]))
    _pad_pairs(spec, obj)


def _friction(obj: GraspObject) -> list[float]:
    """The object's sliding, torsional and rolling friction (MuJoCo's defaults scaled by its μ)."""
    return [obj.friction, 0.005 * obj.friction, 0.0001 * obj.friction]


def _pad_pairs(spec: mujoco.MjSpec, obj: GraspObject) -> None:
    """The fingertip pads touch the object softly: where the model defines a default class
    ``pad`` for contact pairs (hand.xml does), each pad geom (class ``fingertip``) meets the
    object through an explicit pair of that class, with the object's friction, instead of the
    contact the object's priority would give (its own stiffness), and a rolling resistance its
    pulp's contact patch gives (``pad_rolling_lever``); the pads' contacts with the rest of the
    hand stay as stiff as the bones'."""
    pad = spec.find_default(PAD_CLASS)
    if pad is None:
        return
    slide, torsion, _ = _friction(obj)
    body = spec.body(OBJECT_BODY)
    pieces = [g.name for g in body.geoms if g.contype or g.conaffinity]  # each of its collision geoms
    for geom in spec.geoms:
        if geom.classname.name != FINGERTIP_CLASS:
            continue
        spec.add_exclude(bodyname1=OBJECT_BODY, bodyname2=geom.parent.name)
        lever = pad_rolling_lever(float(geom.size[0]))  # its patch resists rolling (the class's condim 6)
        friction = [slide, slide, torsion, lever, lever]  # a pair's five coefficients
        for piece in pieces:
            spec.add_pair(pad, name=f"pad_{geom.name}_{piece}", geomname1=geom.name, geomname2=piece, friction=friction)
