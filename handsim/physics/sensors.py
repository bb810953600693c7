"""The MuJoCo contact sensors a grasp's monitor and closed loop read (a batch exposes sensordata,
not the contact list)."""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from handsim.objects import OBJECT_BODY
from ik.mjcf import chain_joints

CONTACT_SLOTS = 8  # contacts a contact sensor reports per finger (the largest forces first)
_FOUND, _FORCE, _DIST, _POS, _NORMAL = 1, 2, 8, 16, 32  # mjtConDataField bits: found, force (3), dist, pos (3), normal (3)
_SLOT = 10  # floats per contact of a finger's sensor, in MuJoCo's order: found, force (3), pos (3), normal (3)
OFF_FORCE, OFF_POS, OFF_NORMAL = 1, 4, 7  # where each field starts within a slot
_MINDIST, _MAXFORCE = 1, 2  # contact sensor reductions


def add_contact_sensors(spec: mujoco.MjSpec, fingers: Sequence[str]) -> None:
    """MuJoCo contact sensors the monitor reads (a batch exposes sensordata, not the contact
    list): per finger (the subtree of its first moving body: a knuckle, else its θ1 link, found
    from the model's joints) and for the palm, the normal forces of its contacts
    with the object; the object's deepest contact; and the deepest contact of all."""
    xbody, body = mujoco.mjtObj.mjOBJ_XBODY, mujoco.mjtObj.mjOBJ_BODY
    for f in fingers:
        spec.add_sensor(name=f"contact_{f}", type=mujoco.mjtSensor.mjSENS_CONTACT, objtype=xbody,
                        objname=finger_root(spec, f), reftype=body, refname=OBJECT_BODY,
                        intprm=[_FOUND | _FORCE | _POS | _NORMAL, _MAXFORCE, CONTACT_SLOTS])
    spec.add_sensor(name="contact_palm", type=mujoco.mjtSensor.mjSENS_CONTACT, objtype=body, objname="palm",
                    reftype=body, refname=OBJECT_BODY, intprm=[_FOUND | _FORCE | _POS | _NORMAL, _MAXFORCE, CONTACT_SLOTS])
    spec.add_sensor(name="object_deepest", type=mujoco.mjtSensor.mjSENS_CONTACT, objtype=body, objname=OBJECT_BODY,
                    intprm=[_FOUND | _DIST, _MINDIST, 1])
    spec.add_sensor(name="any_deepest", type=mujoco.mjtSensor.mjSENS_CONTACT, intprm=[_FOUND | _DIST, _MINDIST, 1])



def finger_root(spec: mujoco.MjSpec, finger: str) -> str:
    """The name of a finger's first moving body: its knuckle when a plane joint (abduction)
    carries the chain, else the body of its θ1 joint."""
    body = spec.joint(chain_joints(spec, finger)[0]).parent
    parent = body.parent
    return parent.name if parent is not None and parent.joints else body.name


def contact_addresses(model: mujoco.MjModel, fingers: Sequence[str]) -> np.ndarray:
    """(F + 1,) where each finger's contact sensor, then the palm's, starts in ``sensordata``."""
    return np.array([model.sensor(f"contact_{f}").adr[0] for f in [*fingers, "palm"]])
