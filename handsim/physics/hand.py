"""Named access to a compiled hand (or single finger): one frozen object, built once from the model.

Everything the planner, the controller, the monitor and the finger path need to know of the model
is read here from the compiled ``MjModel``, never restated in Python: the fingers (from the joint
names, ``ik.mjcf``), each finger's chain, its joint, actuator, site and body ids, the joint that
turns its plane (an abduction hinge on the body carrying its θ1 joint), the radius of its fingertip
pad, the palm (the free body welded to a mocap body) with its collision geom, and the scene's
table. As ``physics.named`` in dm_control and ``Configuration`` in mink give named access to a
model, this is the one place that maps names to ids.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
import numpy.typing as npt

from handsim.errors import ScenarioError
from handsim.physics.names import TABLE_GEOM, TIP_SITE
from ik import Finger, ModelError
from ik.mjcf import chain_joints

__all__ = ["HandModel", "PULP_MODULUS", "SEGMENTS", "hertz_modulus", "pad_presses", "pad_rolling_lever", "pulp_depth"]

SEGMENTS = ("proximal", "middle", "distal")  # a chain's θ1, θ2 and θ3 links (a thumb's metacarpal, proximal, distal)
# [m] half the width of the distal phalanx's bone under the pad: its tuft is about 7 mm wide
# (C. Dumontier, "Anatomy and physiology of the fingertip pulp", after Mintalucci et al. 2014, J
# Hand Surg Am 39:1068, and Wang et al. 2015, J Hand Surg Am 40:1404). A pad's pulp, what may sink
# into an object before bone meets it, is the pad's radius less this.
DISTAL_BONE_HALF_WIDTH = 0.0035


def pulp_depth(radius: npt.ArrayLike) -> np.ndarray:
    """[m] How deep a fingertip pad of ``radius`` may sink before bone meets the object: its
    radius less ``DISTAL_BONE_HALF_WIDTH`` (none for a pad thinner than the bone)."""
    return np.maximum(np.asarray(radius, dtype=float) - DISTAL_BONE_HALF_WIDTH, 0.0)


# [Pa] Young's modulus of a human index finger's pulp pressed by a rigid cylinder at 0.5-10 N, from
# Hertz's law fitted to its force and depth (Oprisan, Carlescu, Barnea, Prisacaru, Olaru & Plesu,
# "Experimental determination of the Young's modulus for the fingers with application in prehension
# systems for small cylindrical objects", IOP Conf. Ser.: Mater. Sci. Eng. 147, 012058, 2016)
PULP_MODULUS = (0.07e6, 0.2e6)
PULP_POISSON = 0.5  # soft tissue, nearly incompressible


def hertz_modulus(force: float, depth: float, radius: float) -> float:
    """[Pa] The Young's modulus of an elastic sphere of ``radius`` [m] (Poisson's ratio
    ``PULP_POISSON``) that sinks ``depth`` [m] into a rigid flat under ``force`` [N], by Hertz's
    law F = 4/3 · E/(1 − ν²) · √R · δ^1.5: how a pad's contact compares with a finger's pulp
    (``PULP_MODULUS``, measured the same way)."""
    if depth <= 0.0:
        raise ValueError(f"a pad pressing with {force} N must sink into the object, not {depth} m")
    return 3.0 * force * (1.0 - PULP_POISSON**2) / (4.0 * math.sqrt(radius) * depth**1.5)


def pad_rolling_lever(radius: float) -> float:
    """[m] How far off its centre a fingertip pad's contact patch can carry its normal force: the
    rolling moment the pad resists per newton pressed (MuJoCo's rolling friction of its pairs).

    The pulp meets an object through a patch, not a point; a patch resists being rolled on, as
    it resists being twisted (its torsional friction), until the pressure at one edge falls to
    zero. For a circular patch of radius ``a`` on an elastic foundation (pressure p₀ + kθx under
    a tilt θ) that is at a moment N·a/4 (N = πa²p₀, M = πa⁴kθ/4, lift-off at p₀ = kθa). The
    patch is the pad's (radius r) sunk as deep as its pulp, to the bone, ``a = √(2 r d)`` with
    d = r - ``DISTAL_BONE_HALF_WIDTH``: 6–9 mm for these pads, the size of a fingertip's
    contact with a flat object pressed firmly (a print some 12–18 mm across)."""
    return math.sqrt(2.0 * radius * float(pulp_depth(radius))) / 4.0


def tip_compliance(finger: Finger, theta: np.ndarray, gains: np.ndarray) -> np.ndarray:
    """(2, 2) [m/N] How a finger held by its position servos yields at the tip, in its plane, at
    joint angles ``theta`` (θ1, θ2): C = J diag(1/kp) Jᵀ, J the coupled Jacobian and kp the MCP
    and PIP servos' gains (``HandModel.gains``): the tip moves by C·F under a force F."""
    jac = finger.jacobian(np.asarray(theta, dtype=float)[:2])
    return jac @ np.diag(1.0 / np.asarray(gains, dtype=float)) @ jac.T


def stiffness_along(compliance: np.ndarray, normal: np.ndarray) -> float:
    """[N/m] A tip's stiffness along the surface it presses, in its plane (``normal``: the surface's
    normal there, in the plane), the tip held on the surface along the normal (the object far
    stiffer there than the servos): t·K·t with K = C⁻¹, 1 / (C_tt − C_tn² / C_nn) of the
    compliance C; infinite where the finger lies straight along the surface."""
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    t = np.array([-n[1], n[0]])
    c_tt, c_tn, c_nn = t @ compliance @ t, t @ compliance @ n, n @ compliance @ n
    soft = float(c_tt - c_tn ** 2 / c_nn)
    return 1.0 / soft if soft > 1e-12 * abs(float(c_tt)) else math.inf


def _prefix(finger: str) -> str:
    return f"{finger}_" if finger else ""


def _colliding(model: mujoco.MjModel, body: int) -> list[int]:
    """The geoms of a body that take part in collisions (contype or conaffinity set)."""
    return [g for g in range(model.body_geomadr[body], model.body_geomadr[body] + model.body_geomnum[body])
            if model.geom_contype[g] or model.geom_conaffinity[g]]


@dataclass(frozen=True, eq=False)
class HandModel:
    """The fingers, palm and table of a compiled model, by id; read-only arrays, one row per finger.

    Attributes:
        finger_names: the driven fingers, in model order ('' for a single finger's joints).
        fingers: each finger's kinematics (lengths, λ, limits, plane) read from the model.
        chains: each finger's θ1, θ2, θ3 joint names.
        couplings: (F,) λ of each finger.
        joints, qpos, dofs: (F, 3) the chain's joint ids, qpos and dof addresses.
        tip_sites: (F,) fingertip site ids.
        actuators: (F, 2) the position actuators of θ1 and θ2 (θ2's may pull a tendon).
        ctrl_scale: (F, 2) command per radian of θ1, θ2 (1, or a tendon's length per radian).
        gains: (F, 2) those actuators' kp [N m/rad].
        torque_limits: (F, 2) their force limits [N m] (inf where unlimited).
        bases: (F,) the body carrying each finger's θ1 body: the plane frame is fixed in it.
        plane_joints, plane_actuators: (F,) the hinge on ``bases`` that turns the finger's plane
            (MCP abduction, a thumb's CMC abduction) and its servo; -1 where the plane is fixed.
        plane_limits: (F, 2) each plane joint's range [rad] ((0, 0) where the plane is fixed).
        link_bodies: (F, 3) the bodies of the θ1, θ2, θ3 joints.
        link_geoms: each finger's colliding geoms on those bodies (``finger_gap`` measures them).
        tip_radius: (F,) radius of each finger's fingertip pad: its distal link's colliding
            geom nearest the tip site [m] (0 if it has none).
        pulp: (F,) how deep each pad may sink into an object, its radius less half the bone's
            width (``DISTAL_BONE_HALF_WIDTH``) [m].
        palm_body: the palm, a free body welded to a mocap target (-1: no palm, a fixed finger).
        palm_geom: the palm's colliding geom (the largest, if several; -1: none).
        palm_qpos: the qpos address of the palm's free joint (-1: none).
        palm_mocap: the mocap index of the palm's target (-1: none).
        table_geom: the scene's table geom (-1: none).
    """

    source: str
    finger_names: tuple[str, ...]
    fingers: tuple[Finger, ...]
    chains: tuple[tuple[str, str, str], ...]
    couplings: np.ndarray
    joints: np.ndarray
    qpos: np.ndarray
    dofs: np.ndarray
    tip_sites: np.ndarray
    actuators: np.ndarray
    ctrl_scale: np.ndarray
    gains: np.ndarray
    torque_limits: np.ndarray
    bases: np.ndarray
    plane_joints: np.ndarray
    plane_actuators: np.ndarray
    plane_limits: np.ndarray
    origin_local: np.ndarray  # (F, 3) each plane's origin in its base body's frame [m]
    rot_local: np.ndarray  # (F, 3, 2) its axes in the base body's frame
    link_bodies: np.ndarray
    link_geoms: tuple[tuple[int, ...], ...]
    tip_radius: np.ndarray
    pulp: np.ndarray
    palm_body: int
    palm_geom: int
    palm_qpos: int
    palm_mocap: int
    table_geom: int

    @classmethod
    def from_model(cls, model: mujoco.MjModel, names: list[str], source: str,
                   data0: mujoco.MjData | None = None) -> HandModel:
        """Read the fingers ``names`` of a compiled model (validated: each needs position actuators
        on its θ1 and θ2, or on a tendon over θ2 and θ3; at most one plane hinge, with a servo).

        ``data0``: an MjData forwarded at qpos0 (the straight fingers), where the plane frames are read.

        Raises:
            ScenarioError: the model lacks something a driven finger needs.
        """
        m = model
        d0 = data0
        if d0 is None:
            d0 = mujoco.MjData(m)
            mujoco.mj_forward(m, d0)
        try:
            fingers = tuple(Finger.from_model(m, n or None, source, d0) for n in names)
        except ModelError as exc:
            raise ScenarioError(str(exc)) from exc
        chains = tuple(chain_joints(m, n or None) for n in names)
        jnt = np.array([[m.joint(j).id for j in chain] for chain in chains], dtype=int).reshape(-1, 3)
        sites = np.array([m.site(_prefix(n) + TIP_SITE).id for n in names], dtype=int)
        trn = mujoco.mjtTrn
        act_of_joint = {int(m.actuator_trnid[i, 0]): i for i in range(m.nu) if m.actuator_trntype[i] == trn.mjTRN_JOINT}
        act_of_tendon = {int(m.actuator_trnid[i, 0]): i for i in range(m.nu) if m.actuator_trntype[i] == trn.mjTRN_TENDON}
        acts, scales = [], []
        for n, finger, (mcp, pip, dip) in zip(names, fingers, jnt):
            if mcp not in act_of_joint:
                raise ScenarioError(f"{source}: every driven finger needs a position actuator on its MCP ({n or 'finger'})")
            if pip in act_of_joint:
                acts.append([act_of_joint[mcp], act_of_joint[pip]])
                scales.append([1.0, 1.0])
                continue
            found = None
            for t, a in act_of_tendon.items():
                adr, num = m.tendon_adr[t], m.tendon_num[t]
                coef = {int(m.wrap_objid[adr + w]): float(m.wrap_prm[adr + w]) for w in range(num)}
                if set(coef) == {pip, dip}:
                    # the length that holds θ2 with θ3 = λ θ2 against the springs: the tendon's pull
                    # F = k_pip θ2 / a_pip, so L = (a_pip + a_dip λ) θ2 + F / kp
                    kp = float(m.actuator_gainprm[a, 0])
                    found = (a, coef[pip] + coef[dip] * finger.coupling + float(m.jnt_stiffness[pip]) / (coef[pip] * kp))
            if found is None:
                raise ScenarioError(f"{source}: finger {n or 'finger'!r} needs a position actuator on its PIP or on a "
                                    "tendon over its PIP and DIP")
            acts.append([act_of_joint[mcp], found[0]])
            scales.append([1.0, found[1]])
        act = np.array(acts, dtype=int).reshape(-1, 2)
        limited = m.actuator_forcelimited[act].astype(bool)
        torque = np.where(limited, m.actuator_forcerange[act, 1], np.inf)
        # each finger's plane frame is fixed in the body that carries its θ1 joint's body (the
        # palm, a base, or a knuckle that an abduction hinge turns): it follows the hand and the
        # abduction every tick. Read at qpos0, where Finger was read.
        bases = np.array([m.body_parentid[m.jnt_bodyid[j[0]]] for j in jnt], dtype=int)
        plane_j, plane_a = [], []
        for n, b in zip(names, bases):
            hinges = [j for j in range(m.body_jntadr[b], m.body_jntadr[b] + m.body_jntnum[b])
                      if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE] if m.body_jntnum[b] else []
            if len(hinges) > 1:
                raise ScenarioError(f"{source}: finger {n!r}: its knuckle has {len(hinges)} hinges; one turns the plane")
            j = hinges[0] if hinges else -1
            if j >= 0 and j not in act_of_joint:
                raise ScenarioError(f"{source}: finger {n!r}: its plane joint {m.joint(j).name!r} needs a position actuator")
            plane_j.append(j)
            plane_a.append(act_of_joint[j] if j >= 0 else -1)
        plane_j_arr = np.array(plane_j, dtype=int)
        plane_limits = np.zeros((len(names), 2))
        plane_limits[plane_j_arr >= 0] = m.jnt_range[plane_j_arr[plane_j_arr >= 0]]
        r_body = d0.xmat[bases].reshape(-1, 3, 3)  # (F, 3, 3) world-from-body
        rot_local = np.einsum("fji,fjk->fik", r_body, np.array([f.rotation[:, :2] for f in fingers]).reshape(-1, 3, 2))
        origin_local = np.einsum("fji,fj->fi", r_body, np.array([f.origin for f in fingers]).reshape(-1, 3) - d0.xpos[bases])
        links = m.jnt_bodyid[jnt]
        tip_radius = np.zeros(len(names))
        for k, (body, site) in enumerate(zip(links[:, 2], sites)):
            geoms = _colliding(m, int(body))
            if geoms:
                near = min(geoms, key=lambda g: float(np.linalg.norm(d0.geom_xpos[g] - d0.site_xpos[site])))
                tip_radius[k] = float(m.geom_size[near, 0])
        palm, palm_geom, palm_qpos, palm_mocap = cls._palm(m)
        table = int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, TABLE_GEOM))
        dofs = np.array([[m.jnt_dofadr[j] for j in row] for row in jnt], dtype=int).reshape(-1, 3)
        arrays = dict(couplings=np.array([f.coupling for f in fingers]), joints=jnt, qpos=m.jnt_qposadr[jnt], dofs=dofs,
                      tip_sites=sites, actuators=act, ctrl_scale=np.array(scales).reshape(-1, 2),
                      gains=m.actuator_gainprm[act, 0], torque_limits=torque, bases=bases, plane_joints=plane_j_arr,
                      plane_actuators=np.array(plane_a, dtype=int), plane_limits=plane_limits, origin_local=origin_local,
                      rot_local=rot_local, link_bodies=links, tip_radius=tip_radius,
                      pulp=pulp_depth(tip_radius))
        for a in arrays.values():
            a.flags.writeable = False
        link_geoms = tuple(tuple(g for b in row for g in _colliding(m, int(b))) for row in links)
        return cls(source=source, finger_names=tuple(names), fingers=fingers, chains=chains, link_geoms=link_geoms,
                   palm_body=palm, palm_geom=palm_geom, palm_qpos=palm_qpos, palm_mocap=palm_mocap, table_geom=table, **arrays)

    @staticmethod
    def _palm(m: mujoco.MjModel) -> tuple[int, int, int, int]:
        """The palm: a free body welded to a mocap body (its target), with its colliding geom."""
        for e in range(m.neq):
            if m.eq_type[e] != mujoco.mjtEq.mjEQ_WELD or m.eq_objtype[e] != mujoco.mjtObj.mjOBJ_BODY:
                continue
            a, b = int(m.eq_obj1id[e]), int(m.eq_obj2id[e])
            for target, body in ((a, b), (b, a)):
                adr = m.body_jntadr[body]
                if m.body_mocapid[target] >= 0 and adr >= 0 and m.jnt_type[adr] == mujoco.mjtJoint.mjJNT_FREE:
                    geoms = _colliding(m, body)
                    size = [float(np.prod(m.geom_size[g])) for g in geoms]
                    geom = geoms[int(np.argmax(size))] if geoms else -1
                    return body, geom, int(m.jnt_qposadr[adr]), int(m.body_mocapid[target])
        return -1, -1, -1, -1

    # -- derived ----------------------------------------------------------------------------------
    def __len__(self) -> int:
        return len(self.finger_names)

    def index(self, finger: str) -> int:
        """The row of a finger (a ScenarioError listing the fingers if there is none)."""
        try:
            return self.finger_names.index(finger)
        except ValueError:
            listed = ", ".join(repr(n) for n in self.finger_names)
            raise ScenarioError(f"{self.source}: no finger {finger!r}; fingers are: {listed}") from None

    def finger_gap(self, model: mujoco.MjModel, data: mujoco.MjData, cutoff: float = 0.01,
                   fingers: Sequence[int] | None = None) -> float:
        """[m] The least distance between two different fingers' links at ``data``'s pose (its
        kinematics computed by the caller): negative where they overlap; ``cutoff`` where every
        pair is farther apart than that (MuJoCo's ``mj_geomDistance`` on their colliding geoms).
        ``fingers``: the rows of the fingers measured (None: all)."""
        geoms = self.link_geoms
        rows = list(range(len(geoms))) if fingers is None else list(fingers)
        least = cutoff
        for i, a in enumerate(rows):
            for b in rows[i + 1:]:
                for ga in geoms[a]:
                    for gb in geoms[b]:
                        least = min(least, float(mujoco.mj_geomDistance(model, data, ga, gb, cutoff, None)))
        return least

    def parts(self) -> dict[int, tuple[str, str]]:
        """Each body of the fingers' chains, and the palm, by id -> (its finger's name, its
        segment: "proximal", "middle" or "distal" by its place in the chain; ("palm", "palm"))."""
        out = {int(b): (n, seg) for n, links in zip(self.finger_names, self.link_bodies)
               for b, seg in zip(links, SEGMENTS)}
        if self.palm_body >= 0:
            out[self.palm_body] = ("palm", "palm")
        return out

    def plane_frames_at(self, xpos: np.ndarray, xmat: np.ndarray,
                        fingers: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Plane frames for base poses (..., F, 3) and (..., F, 9) (the ``bases`` rows of xpos and
        xmat; stacked over time, say): origins (..., F, 3) [m] and world-from-plane axes
        (..., F, 3, 2). With ``fingers`` (R,) the poses are those fingers' bases, (..., R, 3) and
        (..., R, 9)."""
        idx = slice(None) if fingers is None else fingers
        r_body = np.asarray(xmat).reshape(*np.shape(xmat)[:-1], 3, 3)
        origin = xpos + np.einsum("...fij,fj->...fi", r_body, self.origin_local[idx])
        return origin, np.einsum("...fij,fjk->...fik", r_body, self.rot_local[idx])


def pad_presses(hand: HandModel, model: mujoco.MjModel, data: mujoco.MjData, body: int) -> np.ndarray:
    """(F, 2) How each finger's pad presses on ``body`` now: the normal force [N] summed over its
    distal link's contacts with it and the deepest of them [m] (0, 0 where it does not touch).
    A capsule on a flat or a cylinder touches at two points; their forces are the pad's together.
    Read from a copy of ``data`` brought forward (``mj_forward``): a batch stepping with
    ``stage=mjSTAGE_VEL`` leaves the contacts of the new state beside the constraint forces of the
    step before (read in a hook as a contact came or went: 157821 N where the forward copy reads 5.1 N)."""
    data = copy.copy(data)
    mujoco.mj_forward(model, data)
    out = np.zeros((len(hand.finger_names), 2))
    distal = {int(b): f for f, b in enumerate(hand.link_bodies[:, 2])}
    f6 = np.zeros(6)
    for i in range(data.ncon):
        c = data.contact[i]
        for mine, other in ((c.geom1, c.geom2), (c.geom2, c.geom1)):
            f = distal.get(int(model.geom_bodyid[mine]))
            if f is not None and model.geom_bodyid[other] == body:
                mujoco.mj_contactForce(model, data, i, f6)
                out[f, 0] += f6[0]
                out[f, 1] = max(out[f, 1], -float(c.dist))
    return out

