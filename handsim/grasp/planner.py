"""Grasp planning: from the object's geometry and pose, where each finger goes and how.

Every finger's plane is made vertical first: a plane joint about a horizontal axis (the thumb's
CMC abduction) is set where its plane stands upright (opposition: the thumb's plane is then the
x-z plane through its CMC, parallel to the fingers'), one about the vertical (a finger's MCP
abduction) is left at 0. For every active finger the object's cross-section by that finger's
plane gives a contact point: on the side of the object the
finger is on, ``φ`` below the equator (circles) or ``sin φ`` of the half height below the middle
of the side face (boxes). The fingertip site is sent to

    pre-contact  p + n r_tip + clearance (±x)   beside the surface, before closing
    squeeze      p + n r_tip + J C Jᵀ (-n) f     inside it, so that the servos press with force f

(n the outward normal, r_tip the distal capsule's radius). A finger held by position servos is a
spring whose tip stiffness is K = J⁻ᵀ diag(kp) J⁻¹, with J the coupled Jacobian and kp the MCP and
PIP gains read from the model: not isotropic, so a target displaced along -n would push partly
along the surface and spend the friction the lift needs. The displacement C-weighted above
(C = diag(1/kp)) makes the tip force f·(-n), purely normal. The squeeze's targets go straight from
the pre-contact point to the squeeze target; a pad whose straight line would land it over the
object's top edge goes onto its touch first (``_over_the_top``). Fingers on one side press with
``grip_force``; those opposing them (the thumb) with the force that balances them along x. The approach path from the open finger
to the pre-contact point is the paper's eq. (10) curve mapped onto the finger by a similarity
transform (the human-like closing arc, scaled and turned to fit), or, where that curve leaves the
workspace or cuts the object, the path the tip sweeps when the joints move linearly.

The palm's offset over the object, its height gap above it and φ are searched on a grid. A grasp
that lifts must cage the object: contacts below the equator press it up against the palm, while
contacts at the equator open as the hand rises and the object lags. So the plan kept is the one
with the largest φ among those whose targets keep ``MIN_MARGIN`` from every joint limit, then the
smallest palm gap, then the largest margin (a pinch, whose object can roll between its two pads:
the stiffest pads along the surface instead of the smallest gap, the comment in ``at``); a palm
off the object (above ``PALM_RISE``: a fingertip
grasp) keeps tan φ ≤ μ / ``GRIP_SAFETY``, the grip's squeeze towards the palm held by friction with
the grip's margin, and that squeeze with the perturbation test's push towards the palm on top of it
(the comment at ``rises``). A size the hand
cannot grasp (no candidate reaches every contact) is refused before the run.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from handsim.curves import paper_curve
from handsim.errors import ScenarioError
from handsim.grasp.approach import Approach, TurnedObject, approaches, floor, to_world
from handsim.grasp.grip import GRIP_MAX, GRIP_MIN, GRIP_SAFETY, grip_for_load
from handsim.grasp.phases import PALM_ON, PALM_RISE
from handsim.objects.body import GraspObject
from handsim.objects.geometry import surface_normal
from handsim.objects.scene import TORSION
from handsim.objects.shapes import Section
from handsim.physics.hand import stiffness_along, tip_compliance
from handsim.physics.simulation import Simulation
from ik import Finger, IKResult, solve_exact
from ik.exact import TOLERANCE, solve_point, solve_points

__all__ = ["FingerPlan", "GraspPlan", "Refusals", "GRASP_TYPES", "plan_grasp", "plan_chosen", "finger_sets", "grasp_type",
           "twist_capacity"]

# [grasp] type: how many fingers press against the others (the thumb) in each grasp a scenario can
# name, at least and at most (None: no bound; an enveloping grasp is any number, the palm on the object)
GRASP_TYPES: dict[str, tuple[int, int | None]] = {"enveloping": (1, None), "wrap": (3, None), "tripod": (2, 2),
                                                  "pinch": (1, 1)}
PATH_POINTS = 25  # points of each approach path
MIN_MARGIN = 0.05  # [rad] every target keeps this far from its joint limits
GAP_STEP = 0.01  # [m] the palm gaps searched are this far apart at most (and at least 5)
SQUARE_HIGHER = (0.5, 0.7)  # sin |φ| of the contacts tried above the friction rule's angle, on faces square to the
# push (a pad at 0.7 of the half height above the middle keeps 30% of it to the top edge, where its patch stays on
# the face; the cage rule refuses a sloping surface there)
SHIFT_STEP, SHIFT_MAX = 0.002, 0.08  # [m] the palm's shifts across the fingers tried to set every pad on a part as
# wide as it (at most the hand's width)
PHI_STEPS = 7  # contact angles searched from contact_angle_max down to 0 (every 1/6 of it)
PALM_PROBE = 0.005  # [m] the planes probing where the palm bears are this far apart at most (a fingertip's width)
X_AXIS = np.array([1.0, 0.0, 0.0])


@dataclass(frozen=True)
class FingerPlan:
    name: str
    contact_world: np.ndarray  # (3,) contact point on the object's surface [m]
    normal_world: np.ndarray  # (3,) outward surface normal there
    approach: np.ndarray  # (M, 2) fingertip path in the finger plane, open -> pre-contact [m]
    squeeze: np.ndarray  # (2,) squeeze target in the finger plane [m]
    theta_squeeze: np.ndarray  # (3,) exact IK of the squeeze target [rad]
    path_kind: str  # "paper curve", "joint sweep" or "curl, then swing"
    force: float  # planned normal force on the object [N]
    theta_open: np.ndarray  # (2,) the open pose the approach starts from [rad]
    balancing: bool = False  # opposes the other fingers with the force that balances theirs (the thumb)
    stiffness: float = math.nan  # [N/m] its servo-held tip's along the surface at the squeeze pose (``stiffness_along``)
    touch_first: np.ndarray | None = None  # (2,) its squeeze goes onto this touch first [m] (``_over_the_top``); None: straight


@dataclass(frozen=True)
class GraspPlan:
    palm: np.ndarray  # (3,) palm position at the grasp [m]
    contact_angle: float  # φ [rad]
    margin: float  # smallest distance of any target's joints from their limits [rad]
    fingers: dict[str, FingerPlan]
    plane_angles: np.ndarray  # (F,) every finger's plane joint (abduction) angle [rad], 0 where none
    approach: Approach = Approach("top")  # the palm's orientation (``handsim.grasp.approach``)
    gap: tuple[float, float] | None = None  # the palm gap it was searched in, where not the one asked for


def _rotate(axis: np.ndarray, angle: float, v: np.ndarray) -> np.ndarray:
    """Rodrigues: ``v`` (..., 3) turned by ``angle`` about the unit ``axis``."""
    c, s = np.cos(angle), np.sin(angle)
    ax, ay, az = axis
    vx, vy, vz = v[..., 0], v[..., 1], v[..., 2]
    cross = np.stack([ay * vz - az * vy, az * vx - ax * vz, ax * vy - ay * vx], axis=-1)  # np.cross(axis, v), term for term
    return v * c + cross * s + np.outer(v @ axis, axis).reshape(v.shape) * (1 - c)


@dataclass(frozen=True)
class _PlaneJoint:
    """A finger's plane joint at the palm's start pose, all joints at zero: its world axis and
    anchor, its range, and the finger's plane frame there."""

    axis: np.ndarray | None  # (3,) unit, None: no plane joint
    anchor: np.ndarray
    limits: tuple[float, float]
    origin: np.ndarray  # (3,) the plane's origin at angle 0
    rot: np.ndarray  # (3, 2) its axes at angle 0

    def frame(self, angle: float) -> tuple[np.ndarray, np.ndarray]:
        if self.axis is None:
            return self.origin, self.rot
        origin = self.anchor + _rotate(self.axis, angle, self.origin - self.anchor)
        return origin, _rotate(self.axis, angle, self.rot.T).T

    def turns_about_vertical(self) -> bool:
        return self.axis is not None and abs(abs(self.axis[2]) - 1.0) < 1e-9

    def aim(self, target: np.ndarray, shift: np.ndarray) -> float:
        """The angle (clipped to range) that turns a plane about a vertical axis through the
        vertical line of ``target``, with the hand shifted by ``shift``."""
        assert self.axis is not None
        d = (target - (self.origin + shift))[:2]
        u0 = self.rot[:2, 0] / np.linalg.norm(self.rot[:2, 0])
        angle = float(np.arctan2(u0[0] * d[1] - u0[1] * d[0], u0 @ d))
        angle = (angle + np.pi / 2) % np.pi - np.pi / 2  # a plane, not a ray: the target may lie behind the MCP
        return float(np.clip(angle * np.sign(self.axis[2]), *self.limits))

    def upright(self) -> float | None:
        """The angle in range that makes the plane vertical (its normal horizontal): 0 if it
        already is and the axis is vertical (any angle would do), else the solution of
        n_z(ψ) = 0 nearest the middle of the range; None if there is none."""
        n0 = np.cross(self.rot[:, 0], self.rot[:, 1])
        if self.axis is None:
            return 0.0 if abs(n0[2]) < 1e-9 else None
        a = self.axis
        # n(ψ) = n0 cos ψ + (a × n0) sin ψ + a (a·n0)(1 - cos ψ)
        A = n0[2] - a[2] * (a @ n0)
        B = np.cross(a, n0)[2]
        C = a[2] * (a @ n0)
        R = float(np.hypot(A, B))
        if R < 1e-9:
            return 0.0 if abs(C) < 1e-9 else None
        if abs(C) > R:
            return None
        base, half = float(np.arctan2(B, A)), float(np.arccos(-C / R))
        lo, hi = self.limits
        mid = 0.5 * (lo + hi)
        sols = [psi for b in (base + half, base - half) for k in (-1, 0, 1)
                if lo - 1e-9 <= (psi := b + 2 * np.pi * k) <= hi + 1e-9]
        return float(np.clip(min(sols, key=lambda x: abs(x - mid)), lo, hi)) if sols else None


def _apart(sim: Simulation, psi0: np.ndarray, psi: np.ndarray, steps: int = 8) -> np.ndarray:
    """The plane angles ``psi`` (F,), or the turn from ``psi0`` scaled down as little as keeps
    the fingers' links apart (``HandModel.finger_gap`` at least 0 with the fingers straight, the
    pose they approach in): fingers turned alike about knuckles set at different depths close on
    each other (this hand's index and middle meet from 0.2 rad turned together towards the little
    finger, and at 0.35 rad they jam, pressing each other with 100 N while the grasp goes on).
    Bisected over the scale; ``psi0`` itself where even a small turn closes them."""
    if np.array_equal(psi, psi0):
        return psi
    d = _scratch(sim)

    def gap(scale: float) -> float:
        _pose(sim, d, psi0 + scale * (psi - psi0))
        return sim.hand.finger_gap(sim.model, d)

    if gap(1.0) >= 0.0:
        return psi
    lo, hi = 0.0, 1.0
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if gap(mid) >= 0.0 else (lo, mid)
    return psi0 + lo * (psi - psi0)


def _scratch(sim: Simulation) -> mujoco.MjData:
    """A data of ``sim``'s model at its current state, to pose the hand in without touching ``sim``."""
    d = mujoco.MjData(sim.model)
    d.qpos[:] = sim.data.qpos
    return d


def _pose(sim: Simulation, d: mujoco.MjData, psi: np.ndarray, palm: np.ndarray | None = None,
          rows: list[int] | None = None, theta: np.ndarray | None = None) -> None:
    """Pose the hand in ``d`` and compute its kinematics: every plane joint at ``psi`` (F,) [rad],
    the palm at ``palm`` (3,) [m] (None: where it is), the fingers ``rows`` at ``theta`` (R, 2)
    (θ1, θ2) [rad], the DIP coupled to the PIP."""
    hand = sim.hand
    turning = hand.plane_joints >= 0
    d.qpos[sim.model.jnt_qposadr[hand.plane_joints[turning]]] = psi[turning]
    if palm is not None:
        d.qpos[hand.palm_qpos:hand.palm_qpos + 3] = palm
    if rows:
        t = np.asarray(theta, dtype=float)
        d.qpos[hand.qpos[rows]] = np.column_stack([t, hand.couplings[rows] * t[:, 1]])
    mujoco.mj_kinematics(sim.model, d)


def plane_joints(sim: Simulation) -> list[_PlaneJoint]:
    """Every finger's plane joint, read from ``sim.data`` at the palm's start pose with every
    finger joint at zero (set by the caller)."""
    origin0, rot0 = sim.plane_frames()
    limits = sim.hand.plane_limits
    d = sim.data
    return [_PlaneJoint(d.xaxis[j].copy() if j >= 0 else None, d.xanchor[j].copy() if j >= 0 else origin0[k],
                        (float(limits[k, 0]), float(limits[k, 1])), origin0[k], rot0[k])
            for k, j in enumerate(sim.hand.plane_joints)]


def horizontal(rot: np.ndarray) -> np.ndarray:
    """(3,) the horizontal unit vector of a vertical plane with axes ``rot`` (3, 2), pointing
    along the plane's x axis where that has a horizontal part."""
    (a0, b0), (a1, b1), (a2, b2) = rot.tolist()
    nx, ny = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2  # the plane's normal, x and y (its cross product)
    u = np.array([ny, -nx, 0.0])  # n × z
    u = u / np.linalg.norm(u)
    return u if u @ rot[:, 0] >= 0 else -u


def _similarity_path(p0: np.ndarray, p1: np.ndarray, n: int) -> np.ndarray:
    """Eq. (10) from x = 0.1 to 0 mapped by z -> a z + b (or its mirror) onto p0 -> p1.

    Of the two similarities taking the curve's ends to p0 and p1, the one that maps the paper's
    MCP (the origin) nearer to this finger's MCP (the origin) keeps the arc bulging away from it,
    as a closing finger does.
    """
    curve = paper_curve(n)
    z = curve[:, 0] + 1j * curve[:, 1]
    w0, w1 = p0[0] + 1j * p0[1], p1[0] + 1j * p1[1]
    best: tuple[float, np.ndarray] | None = None
    for zz in (z, np.conj(z)):
        a = (w1 - w0) / (zz[-1] - zz[0])
        b = w0 - a * zz[0]
        mcp_image = abs(b)  # image of the paper's origin, distance to ours
        if best is None or mcp_image < best[0]:
            best = (mcp_image, a * zz + b)
    assert best is not None
    w = best[1]
    return np.stack([w.real, w.imag], axis=1)


def _margin(finger: Finger, theta: np.ndarray) -> float:
    lim = np.asarray(finger.limits)
    return float(np.min(np.minimum(theta - lim[:, 0], lim[:, 1] - theta)))


TABLE_CLEARANCE = 0.003  # [m] the fingertip pad keeps this far above the table top


OPEN_FLEXION = 0.15  # [rad] PIP flexion of the relaxed open hand
OPEN_MARGIN = 0.1  # [rad] the open pose keeps this far inside the MCP range


def open_pose(finger: Finger, rot: np.ndarray) -> np.ndarray:
    """(2,) the relaxed open finger before a grasp [rad], in its plane with axes ``rot`` (3, 2):
    nearly straight, slightly flexed and strictly inside the limits (the neural IK is slowest at
    θ2 = 0, where eq. (5)'s θ2 = u2² has no gradient, and on a limit); a finger whose base points
    downwards (the opposed thumb) is extended towards its θ1 limit, away from the object."""
    lo1 = finger.limits[0][0]
    pointing_down = rot[2, 0] < -1e-6  # the plane's x axis has a downward component
    lo2 = finger.theta2_range[0]
    return np.array([lo1 + OPEN_MARGIN if pointing_down else 0.0, lo2 + OPEN_FLEXION])


def open_poses(finger: Finger, rot: np.ndarray) -> list[np.ndarray]:
    """Open poses a plan may start from, the relaxed one first: a finger pointing downwards (the
    opposed thumb) may also start curled, its tip higher above the table, in steps of its θ2 range."""
    first = open_pose(finger, rot)
    if rot[2, 0] >= -1e-6:
        return [first]
    lo2, hi2 = finger.theta2_range
    return [first] + [np.array([first[0], t]) for t in np.linspace(first[1], hi2 - OPEN_MARGIN, 5)[1:]]


@dataclass
class Refusals:
    """Why the planner's candidates were refused, counted by reason, so that a grasp out of range
    says what stops it: ``strongest`` holds, per finger, the largest normal force its servos'
    torque limits allow at a contact refused for torque [N]."""

    counts: dict[str, int] = dataclasses.field(default_factory=dict)
    strongest: dict[str, float] = dataclasses.field(default_factory=dict)
    asked: dict[str, float] = dataclasses.field(default_factory=dict)

    def add(self, reason: str) -> None:
        self.counts[reason] = self.counts.get(reason, 0) + 1

    def main(self) -> str | None:
        return max(self.counts, key=lambda r: self.counts[r]) if self.counts else None


Floor = tuple[np.ndarray, float]  # the table top in the plan frame: x is n·x - c above it (``approach.floor``)


@dataclass(frozen=True)
class _Contact:
    """A finger's contact and squeeze in its plane, before its approach path is searched (the
    cheap checks of ``_finger_contact``, done for every finger of a candidate first)."""

    finger: Finger
    origin: np.ndarray
    rot: np.ndarray
    u: np.ndarray
    section: Section
    side: float
    contact_world: np.ndarray  # (3,) the contact [m]
    normal_world: np.ndarray  # (3,) its outward normal
    pre: np.ndarray  # (2,) the pre-contact point in the plane [m]
    sq: np.ndarray  # (2,) the squeeze target in the plane [m]
    ends: IKResult  # the exact IK of pre and sq
    margin: float  # [rad] of the pre and squeeze poses from the joint limits
    force: float
    r_tip: float
    floor: Floor
    stiffness: float  # [N/m] the servo-held tip's along the surface at the squeeze pose (``stiffness_along``)
    at_touch: np.ndarray  # (2,) (θ1, θ2) [rad] with the pad just touching
    touch: np.ndarray  # (2,) the pad just touching its contact, in the finger plane [m]


def _section_to_frame(origin: np.ndarray, u: np.ndarray, s0: float, sz: np.ndarray) -> np.ndarray:
    """(m, 2) points (s, z) of the section of the vertical plane through ``origin`` along ``u``
    (``s0`` = origin·u) -> (m, 3) in the plan frame: origin + (s - s0) u + (z - origin_z) ẑ, whose
    height along any axis does not depend on the origin's z (the palm's height cancels)."""
    out = origin + (sz[:, 0] - s0)[:, None] * u
    out[:, 2] += sz[:, 1] - origin[2]  # the outer product with ẑ: its z column alone
    return out


@dataclass(frozen=True)
class _Touch:
    """Where a finger's plane meets the object at contact angle φ, clear of the table: what does not
    depend on the palm's height (a vertical plane cuts the object alike wherever along it the
    palm is), worked out once per palm offset and angle (``_touch``) and shared by the heights."""

    u: np.ndarray  # (3,) the plane's horizontal unit vector
    section: Section
    side: float  # +1 / -1: the finger on the section's +s / -s side
    s0: float  # the plane origin's s coordinate [m]
    p: np.ndarray  # (2,) the contact on the section (s, z) [m]
    pre_xz: np.ndarray  # (2,) the pre-contact point (s, z) [m]
    touch_xz: np.ndarray  # (2,) the pad just touching (s, z) [m]
    normal_world: np.ndarray  # (3,) the outward normal at the contact


def _touch(origin: np.ndarray, u: np.ndarray, section: Section | None, phi: float, clearance: float,
           r_tip: float, floor: Floor) -> _Touch | str:
    """The finger's contact on ``section``, the object's section by its plane (through ``origin``
    along the horizontal ``u``), or why there is none ("missed", "table"): independent of the
    palm's height (``origin``'s z)."""
    if section is None:
        return "missed"
    s0 = float(origin @ u)
    side = 1.0 if s0 > section.centre[0] else -1.0
    hit = section.contact(side, phi)
    if hit is None:
        return "missed"
    p, n = hit
    pre_xz = p + n * r_tip + np.array([side * clearance, 0.0])  # approach sideways, then press along -n
    touch_xz = p + n * r_tip  # the pad just touching
    up, table_at = floor
    height = _section_to_frame(origin, u, s0, np.array([pre_xz, touch_xz])) @ up
    if float(height.min()) - r_tip < table_at + TABLE_CLEARANCE:
        return "table"
    return _Touch(u, section, side, s0, p, pre_xz, touch_xz, n[0] * u + np.array([0.0, 0.0, n[1]]))


def _targets(origin: np.ndarray, rot: np.ndarray, t: _Touch) -> np.ndarray:
    """(2, 2) the pre-contact point and the pad just touching at ``t``, in the finger's plane [m]."""
    return (_section_to_frame(origin, t.u, t.s0, np.array([t.pre_xz, t.touch_xz])) - origin) @ rot


def _solved(finger: Finger, p: np.ndarray) -> np.ndarray | None:
    """(θ1, θ2) [rad] of the finger's exact IK of the point ``p`` (2,) of its plane, None where it
    does not reach it: ``solve_exact``'s row and its ``converged``, one point at a time."""
    t1, t2, _, err, reachable = solve_point(finger, float(p[0]), float(p[1]))
    return np.array([t1, t2]) if reachable and err <= TOLERANCE else None


def _reaches(finger: Finger, origin: np.ndarray, rot: np.ndarray, t: _Touch, why: Refusals) -> np.ndarray | None:
    """The finger's (θ1, θ2) at its touch ``t`` (the first check of ``_finger_contact``, which
    needs no force, and what it starts from); None, counted in ``why``, where it does not reach it."""
    theta = _solved(finger, _targets(origin, rot, t)[1])
    if theta is None:
        why.add("reach")
    return theta


def _finger_contact(finger: Finger, origin: np.ndarray, rot: np.ndarray, t: _Touch, force: float, r_tip: float,
                    floor: Floor, kp: np.ndarray, torque_limit: np.ndarray, why: Refusals,
                    at_touch: np.ndarray | None = None) -> _Contact | None:
    """The cheap part of a finger's plan at its touch ``t``: its pre-contact and squeeze targets
    within reach and torque; None (the reason counted in ``why``) where there are none.
    ``at_touch``: its (θ1, θ2) there where ``_reaches`` found them."""
    pre, touch = _targets(origin, rot, t)
    n_plane = t.normal_world @ rot  # outward normal in the finger plane
    if at_touch is None:
        at_touch = _solved(finger, touch)
    if at_touch is None:
        why.add("reach")
        return None
    jac = finger.jacobian(at_touch)  # (2, 2) [m/rad]
    sq = touch + jac @ ((jac.T @ (-n_plane)) / kp) * force
    torque = jac.T @ (-n_plane * force)  # joint torques that press with the force [N m]
    if np.any(np.abs(torque) > torque_limit):
        why.add("torque")
        per_newton = np.abs(jac.T @ n_plane)  # [N m] per newton pressed
        strongest = float(np.min(torque_limit / np.maximum(per_newton, 1e-12)))
        why.strongest[finger.name] = max(why.strongest.get(finger.name, 0.0), strongest)
        why.asked[finger.name] = float(force)
        return None
    ends = solve_points(finger, (pre, sq))
    if not ends.converged.all():
        why.add("reach")
        return None
    margin = min(_margin(finger, ends.theta[0]), _margin(finger, ends.theta[1]))
    stiffness = stiffness_along(tip_compliance(finger, ends.theta[1], kp), n_plane)
    return _Contact(finger, origin, rot, t.u, t.section, t.side, _section_to_frame(origin, t.u, t.s0, t.p[None])[0],
                    t.normal_world, pre, sq, ends, margin, force, r_tip, floor, stiffness, at_touch, touch)


def _over_the_top(origin: np.ndarray, rot: np.ndarray, pre: np.ndarray, touch: np.ndarray, sq: np.ndarray,
                  n_plane: np.ndarray, section: Section, r_tip: float, floor: Floor) -> bool:
    """Whether a pad squeezed straight from its pre-contact point ``pre`` to its squeeze target
    ``sq`` (in its plane) would land with its centre within its radius ``r_tip`` of the object's top,
    reaching over the top edge, in a grasp from above: then it is squeezed onto its ``touch`` first.

    The squeeze target lies a compliance-weighted press beyond the touch (``J C Jᵀ (-n) f``), and
    for a thumb that press points 30-50° off the way its pad comes in: its straight line meets the
    object 1-8 mm above its touch in every plan from above (``tools/landing.py``; the fingers' lines
    within 1 mm, their first contacts in the run within 2 mm). On an object 2-3.6 cm tall lying
    flat the pad then met the top edge's slope, facing up by 11-24°, and pressed the object down out
    of the grip as the lift began (the hex nut, the padlock, the power bank, the TV remote of
    ``tools.unseen``). Where it lands clear of the top the straight line is kept: the round objects'
    grasps hold better with it (the enveloping cylinder's thumb, squeezed onto its touch, slipped
    5.3 mm in the lift and turned 9.5°, against 0.3 mm and 0.9°).
    The landing is where the line crosses the surface's tangent at the touch (a face's own plane)."""
    if abs(float(floor[0][2])) <= 0.5:  # the table beside the palm (a side approach): its top is not the object's
        return False
    across = float((sq - pre) @ n_plane)
    if across >= 0.0:  # a line that does not press into the surface: nothing to land on
        return False
    landing = origin + (pre + float((touch - pre) @ n_plane) / across * (sq - pre)) @ rot.T
    return bool(landing[2] > section.top - r_tip)


def _finger_path(c: _Contact, why: Refusals, clearance: float = 0.0) -> FingerPlan | None:
    """The finger's approach path to its contact ``c``: from one of its open poses, the most
    human-like path clear of the object and the table; None (counted in ``why``) where none is.
    ``clearance``: how far beside the object an open fingertip descends (``descends_clear``)."""
    finger, origin, rot, u, section, side = c.finger, c.origin, c.rot, c.u, c.section, c.side
    r_tip, ends, pre = c.r_tip, c.ends, c.pre
    up, table_at = c.floor

    def world_xz(points: np.ndarray) -> np.ndarray:
        w = origin + points @ rot.T
        return np.column_stack([w @ u, w[:, 2]])

    def clear(points: np.ndarray, margin: float) -> bool:
        xz = world_xz(points)
        height = (origin + points @ rot.T) @ up  # above the table, along its normal
        return bool(section.outside(xz, margin).all() and (height - r_tip >= table_at + TABLE_CLEARANCE).all())

    def descends_clear(theta_open: np.ndarray) -> bool:
        """The open fingertip, lowered onto the grasp from above, passes beside the object (on
        the finger's side of it) by the pre-contact ``clearance`` (at least half a pad): the
        margin the plan keeps from the surface for an object not quite where it was perceived,
        so that a hand descending onto it lands no open finger on it; or stays above it."""
        sz = world_xz(finger.tip(theta_open[None]))[0]
        beside = side * (sz[0] - section.centre[0]) >= section.half_width + max(0.5 * r_tip, clearance)
        above = sz[1] - r_tip >= section.top
        return bool(beside or above)

    s = np.linspace(0.0, 1.0, PATH_POINTS)[:, None]
    goal = ends.theta[0, :2]
    half = np.clip(2 * s, 0, 1), np.clip(2 * s - 1, 0, 1)

    def links_above_table(thetas: np.ndarray) -> bool:
        """The finger's MCP, PIP and DIP (its links' ends: a straight link is lowest at one of
        them) keep the pad's radius (``r_tip``) above the table at every pose ``thetas`` (m, 2):
        a link may graze the table (an enveloping grasp's fingers reach under a lying cylinder).
        The model's links are thicker than their pads (by up to 2.5 mm, the thumb's metacarpal),
        so a link planned at this bound can press on the table, and the closed loop lifts that
        finger off it; each link's own radius here was measured and not taken (docs/objects.md,
        "Known failures": the tripod held fewer of its sweeps' variants)."""
        ends = finger.joints(thetas)[:, :2]  # (m, 2, 2): PIP, DIP in the plane
        height = np.concatenate([[origin @ up], ((origin + ends.reshape(-1, 2) @ rot.T) @ up)])
        return bool((height - r_tip >= table_at).all())

    def usable(path: np.ndarray, thetas: np.ndarray | None) -> bool:
        """The tip's path reachable (``thetas`` None: solved for) and clear of the object and the
        table, and the finger's links clear of the table along it. (Its links are not checked
        against the object: in an enveloping grasp they wrap it as the pad closes, and a check that
        kept them clear refused the grasp that holds it on the palm.)"""
        if thetas is None:
            solved = solve_exact(finger, path, best_effort=True)
            if not bool(solved.converged.all()):
                return False
            thetas = solved.theta[:, :2]
        return clear(path[:-1], 0.5 * r_tip) and links_above_table(np.vstack([thetas, ends.theta[1:2, :2]]))

    chosen = None
    for theta_open in open_poses(finger, rot):
        open_tip = finger.tip(theta_open[None])[0]
        if not descends_clear(theta_open):
            continue
        # Candidate approach paths, most human-like first.
        curl_then_swing = np.column_stack([theta_open[0] + half[1][:, 0] * (goal[0] - theta_open[0]),
                                           theta_open[1] + half[0][:, 0] * (goal[1] - theta_open[1])])
        sweep = theta_open + s * (goal - theta_open)
        candidates = [
            ("paper curve", _similarity_path(open_tip, pre, PATH_POINTS), None),
            ("joint sweep", finger.tip(sweep), sweep),
            ("curl, then swing", finger.tip(curl_then_swing), curl_then_swing),
        ]
        chosen = next(((kind, path, theta_open) for kind, path, thetas in candidates if usable(path, thetas)), None)
        if chosen is not None:
            break
    if chosen is None:
        why.add("path")
        return None
    kind, path, theta_open = chosen
    over = _over_the_top(origin, rot, pre, c.touch, c.sq, c.normal_world @ rot, section, r_tip, c.floor)
    return FingerPlan(finger.name, c.contact_world, c.normal_world, path, c.sq, ends.theta[1], kind, float(c.force),
                      theta_open, stiffness=c.stiffness, touch_first=c.touch if over else None)


def cage(plan: GraspPlan) -> float:
    """How much of the plan's grip presses the object towards the palm (its planned forces'
    weighted mean of the inward normals' component along the palm's normal, in the plan frame,
    where the palm faces down): sin φ on a round section, 0 on faces along the approach."""
    force = np.array([fp.force for fp in plan.fingers.values()])
    towards = np.array([-fp.normal_world[2] for fp in plan.fingers.values()])
    return float((force * towards).sum() / max(force.sum(), 1e-12))


def table_top(sim: Simulation) -> float:
    """The height of the scene's table top [m] (-inf: no table)."""
    table = sim.hand.table_geom
    return float(sim.data.geom_xpos[table][2] + sim.model.geom_size[table][2]) if table >= 0 else -np.inf


def _refusal(why: Refusals, grip_force: float, friction: float, height: float, pad: float) -> str:
    """What stopped every candidate, in words, with what to change (``height``: the object's [m];
    ``pad``: the smallest radius of the fingers' pads [m])."""
    reason = why.main()
    if reason == "torque":
        f = min(why.strongest, key=lambda k: why.strongest[k] / max(why.asked[k], 1e-12))
        return (f"the servos' torque limits let {f} press at most {why.strongest[f]:.1f} N where it would touch, less than "
                f"the {why.asked[f]:.1f} N planned ([grasp] grip_force = {grip_force:g} N): lower grip_force")
    if "squeeze" in why.counts:  # a plan the geometry allowed, refused by friction: the most telling reason
        return (f"where the fingertips reach it clear of the table its surface slopes towards the palm by more than "
                f"half the friction cone (atan(mu) / 2 = {np.degrees(0.5 * np.arctan(friction)):.0f} deg at mu "
                f"{friction:g}): the grip would squeeze it out of the hand")
    if "twist" in why.counts:  # the same: a placement refused by friction, not by reach
        return ("where its fingers reach it, their grip would twist it about the palm's normal by more than friction "
                f"can hold beside the load (the thumb's plane beyond the pressing fingers', mu {friction:g}): "
                "other [grasp] fingers, or a grip on its middle")
    if reason == "table":
        low = pad + TABLE_CLEARANCE  # a pad touches a vertical side at its own centre's height, at best this low
        return (f"its contacts lie too low: a fingertip would come within {TABLE_CLEARANCE * 1e3:.0f} mm of the table "
                f"(it stands {height * 1e3:.0f} mm tall, its middle {height / 2 * 1e3:.0f} mm up; a pad of {pad * 1e3:.1f} mm "
                f"radius kept {TABLE_CLEARANCE * 1e3:.0f} mm above the table touches a vertical side no lower than "
                f"{low * 1e3:.0f} mm up)")
    if reason == "palm":
        return ("the palm on it would bear only beyond the fingers' planes (on a part wider than where they hold it), "
                "a lever about their line: the palm off it, a fingertip grasp ([grasp] gap above 4 mm)")
    if reason == "crossed":
        return "wherever the fingertips reach it, two fingers would overlap, each pad touching it"
    if reason == "path":
        return "no approach path of the fingertips passes clear of it (it is too large for the open hand)"
    if reason == "missed":
        return "a finger's plane misses it at every palm placement"
    if reason == "margin":
        return f"every placement puts a joint within {MIN_MARGIN:g} rad of its limit"
    return "it is out of the fingers' reach within their joint limits (too large or too small for the hand)"


def _torque_weights(origin: np.ndarray, idx: list[int], fingers: list[str], sides: dict[str, float],
                    majority: float) -> dict[str, float]:
    """Weights of the majority fingers' forces (mean 1) that put no torque about z on the object
    around the opposing fingers' planes: the x forces at different y would otherwise twist a bar,
    and the friction that resists the twist is friction the lift cannot use."""
    ys = {f: float(origin[k][1]) for k, f in zip(idx, fingers)}
    major = [f for f in fingers if sides[f] == majority]
    minor = [f for f in fingers if sides[f] != majority]
    if not minor or len(major) < 2:
        return {f: 1.0 for f in major}
    y_opp = float(np.mean([ys[f] for f in minor]))
    y = np.array([ys[f] for f in major])
    ybar = y.mean()
    denom = float(np.sum((y - ybar) * (y - y_opp)))
    alpha = -float(np.sum(y - y_opp)) / denom if abs(denom) > 1e-12 else 0.0
    w = np.clip(1.0 + alpha * (y - ybar), 0.3, None)
    w = w / w.mean()
    return dict(zip(major, w.tolist()))


def plan_grasp(sim: Simulation, obj: GraspObject | TurnedObject, fingers: list[str], grip_force: float,
               clearance: float, gap: tuple[float, float], palm_offset: float, phi_max: float, source: str,
               converge: bool = False, floor: Floor | None = None, toward: float = 0.0) -> GraspPlan:
    """Search palm placements and contact angles for a grasp of ``obj`` with ``fingers``.

    ``toward`` [N]: the load that pushes the object towards the palm on top of the grip's own
    squeeze (the perturbation test's push along the palm's normal, gravity cancelled); below the
    equator friction carries both (the comment at ``rises``).

    ``converge``: around a sphere, each finger whose plane turns about the vertical (MCP
    abduction) turns it through the sphere's centre (clipped to its range), so that its contact
    normal lies in its plane; the fingers whose planes cannot turn (the thumb) centre the palm.

    Raises:
        ScenarioError: no placement reaches every contact (the object is out of the hand's range).
    """
    idx = [sim.finger_names.index(f) for f in fingers]
    if np.any(sim.plane_angles() != 0) or np.any(sim.joint_angles() != 0):
        raise ValueError("plan_grasp reads the hand at its model pose (qpos0): plan before moving it")
    joints = plane_joints(sim)  # at the palm's initial pose, every joint at zero
    hand = sim.hand
    if hand.palm_body < 0 or hand.palm_geom < 0:
        raise ScenarioError(f"{source}: the model has no palm (a free body welded to a mocap target, with a colliding geom)")
    palm0 = sim.data.xpos[hand.palm_body].copy()
    palm_half = float(sim.model.geom_size[hand.palm_geom][2])
    r_tips = {f: float(hand.tip_radius[k]) for k, f in zip(idx, fingers)}
    if floor is None:
        floor = (np.array([0.0, 0.0, 1.0]), table_top(sim))
    palm_box = np.asarray(sim.model.geom_size[hand.palm_geom], dtype=float)  # its collision box's half sizes [m]
    # the lowest the palm may be along the table's normal: its box clear of the table
    palm_low = floor[1] + TABLE_CLEARANCE + float(np.abs(floor[0]) @ palm_box)
    kp = {f: hand.gains[k] for k, f in zip(idx, fingers)}  # (2,) [N m/rad]
    torque_limit = {f: hand.torque_limits[k] for k, f in zip(idx, fingers)}
    centre = obj.centre
    top = centre[2] + obj.half_height
    shape = obj.shape.name
    # what the refusals call it: a primitive by its size, a mesh by its extents
    what = (f"{shape} of size [{', '.join(f'{v:g}' for v in obj.size)}] m" if obj.size else
            f"{shape} of extents {' x '.join(f'{100 * v:.1f}' for v in obj.shape.extents)} cm")
    # Every active finger's plane upright (a thumb opposed); a finger's abduction stays at 0, an
    # idle thumb lies in the palm's plane.
    psi0 = np.zeros(len(joints))
    for k in idx:
        up = joints[k].upright()
        if up is None:
            raise ScenarioError(f"{source}: finger {sim.finger_names[k]!r}: no angle of its plane joint within its "
                                "range stands its plane upright, as the grasp planner needs")
        psi0[k] = up
    origin0 = np.array([joints[k].frame(psi0[k])[0] for k in range(len(joints))])
    rot = np.array([joints[k].frame(psi0[k])[1] for k in range(len(joints))])
    # Which side of the object each finger is on: the larger group presses with grip_force.
    sides = {f: (1.0 if origin0[k][0] - palm0[0] > 0 else -1.0) for k, f in zip(idx, fingers)}
    majority = 1.0 if sum(sides.values()) >= 0 else -1.0
    # Palm y: the object's centre of mass under the centroid of the planned forces (each finger's plane
    # weighted by the force it will press with; the opposing fingers share the others' sum), so
    # that the grip carries the weight without a roll about x. For a pinch between two parallel
    # planes a distance Δ apart this is midway: the contacts antipodal but for 2 asin(Δ / 2r), the
    # best a pair of parallel planes can do.
    weights = _torque_weights(origin0, idx, fingers, sides, majority)
    pressing = {f: weights[f] for f in fingers if sides[f] == majority}
    share = sum(pressing.values()) / max(1, len(fingers) - len(pressing))
    planned = np.array([pressing.get(f, share) for f in fingers])
    palm_y = obj.com[1] - float(planned @ (origin0[idx, 1] - palm0[1]) / planned.sum())
    aims = [k for k in idx if converge and obj.radial and joints[k].turns_about_vertical()]
    fixed = [k for k in idx if k not in aims]
    idle = [k for k in range(len(joints)) if k not in idx and joints[k].turns_about_vertical()]
    if aims and fixed:  # the planes that cannot turn through the centre, centred on it
        palm_y = centre[1] - float(np.mean(origin0[fixed, 1] - palm0[1]))

    def sections_at(y: float) -> dict[str, Section | None]:
        """Each finger's section with the palm at ``y`` (None: its plane misses the object); the
        fingers whose planes turn through the centre left out."""
        return {f: obj.section(origin0[k] + [0.0, y - palm0[1], 0.0], horizontal(rot[k]))
                for k, f in zip(idx, fingers) if k not in aims}

    def thin(cut: dict[str, Section | None]) -> bool:  # a plane across a part narrower than its finger's pad
        return any(sec is not None and sec.half_width < r_tips[f] for f, sec in cut.items())

    if thin(sections_at(palm_y)):  # the least shift across the fingers that sets every pad on a part as wide as it
        shifts = np.arange(1, int(SHIFT_MAX / SHIFT_STEP) + 1) * SHIFT_STEP
        wide = next((palm_y + d for s_ in shifts for d in (s_, -s_)
                     if None not in (shifted := sections_at(palm_y + d)).values() and not thin(shifted)), None)
        if wide is not None:
            palm_y = float(wide)
    if abs(floor[0][1]) > 0.5:  # the table beside the palm (a side approach): the palm raised clear of it
        short = palm_low - np.array([centre[0], palm_y, top + gap[0] + palm_half]) @ floor[0]
        if short > 0:
            palm_y += short / floor[0][1]
    missed = sorted(f for f, sec in sections_at(palm_y).items() if sec is None)
    if missed:
        ys = ", ".join(f"{origin0[sim.finger_names.index(f), 1] + palm_y - palm0[1]:.3g}" for f in missed)
        half_y = obj.footprint[1]
        raise MissedPlanes(f"{source}: [object] {what} is missed by the plane of finger(s) "
                            f"{', '.join(missed)} (at y = {ys} m; the object spans y {centre[1] - half_y:.3g} .. "
                            f"{centre[1] + half_y:.3g} m across the fingers): a larger object, or fewer [grasp] fingers")
    # The palm on the object (a gap within PALM_RISE) bears on what comes within PALM_RISE of it: that
    # must reach between the fingers' planes (along the palm, across them), where the grip balances
    # the palm's push. A palm that bears only beyond them (a toy cone's square base, 7 mm wider than
    # the cone, under a side grasp of the cone) pushes on a lever about the fingers' line: the cone
    # turned 15.9° in the lift and fell, where the same grasp with its palm off the object held.
    # Probed by the object's sections by planes along x across the fingers' span, PALM_PROBE apart.
    bears_between = True
    if gap[0] <= PALM_RISE:  # a palm that may be planned on it
        planes_y = origin0[idx, 1] + (palm_y - palm0[1])
        probes = np.linspace(planes_y.min(), planes_y.max(), int(np.ceil(np.ptp(planes_y) / PALM_PROBE)) + 1)
        tops = [sec.top for y in probes if (sec := obj.section(np.array([centre[0], y, centre[2]]), X_AXIS)) is not None]
        bears_between = bool(tops) and max(tops) >= top - PALM_RISE
    order = sorted(zip(idx, fingers), key=lambda kf: sides[kf[1]] != majority)  # majority first
    majors = [(k, f) for k, f in order if sides[f] == majority]
    minors = [(k, f) for k, f in order if sides[f] != majority]
    failing: list[str | None] = [None]  # the finger that refused the last candidate
    why = Refusals()

    Frames = dict[int, tuple[np.ndarray, np.ndarray]]
    planes: dict[float, tuple[np.ndarray, Frames]] = {}

    def turned(dx: float, shift: np.ndarray) -> tuple[np.ndarray, Frames]:
        """The plane angles and frames (origin before ``shift``, axes) of the palm placed ``dx``
        along x (its height does not turn a plane about the vertical): computed once a ``dx``."""
        if dx not in planes:
            psi = psi0
            if aims:
                psi = psi0.copy()
                for k in aims:
                    psi[k] = joints[k].aim(centre, shift)
                for k in idle:  # an idle finger turns with its nearest converging neighbour, out of its way
                    near = min(aims, key=lambda a: abs(joints[a].origin[1] - joints[k].origin[1]))
                    psi[k] = float(np.clip(psi[near], *joints[k].limits))
                psi = _apart(sim, psi0, psi)
            frames = {k: (origin0[k], rot[k]) if psi is psi0 else joints[k].frame(psi[k]) for k in idx}
            planes[dx] = psi, frames
        return planes[dx]

    # The planned normal forces' twist about the palm's normal (the plan frame's z, about the
    # object's centre of mass): the torque weights cancel it where the opposing fingers' planes
    # lie among the pressing fingers' (``_torque_weights``); where they cannot, the opposing plane
    # beyond them all (the thumb beyond the middle, ring and little fingers across a marker), no
    # share of the pushes does, and friction must hold what their levers leave (normals that
    # converge on the centre, a ball's, leave little). The grip is sized to carry the load with
    # ``1 / GRIP_SAFETY`` of friction's reach; what is left, each contact's tangential friction at
    # its lever about that axis, bounds the twist it resists. The palm's own push (along its
    # normal) has no moment about that axis, so the bound holds for grasps that bear on the palm
    # too.
    spare = 1.0 - 1.0 / GRIP_SAFETY
    y_major = [origin0[k][1] for k, _ in majors]
    y_minor = float(np.mean([origin0[k][1] for k, _ in minors])) if minors else 0.0
    beyond = len(majors) >= 2 and bool(minors) and not min(y_major) <= y_minor <= max(y_major)

    def twisted(contacts: dict[str, _Contact]) -> bool:
        r = np.array([c.contact_world for c in contacts.values()]) - obj.com  # (n, 3) [m]
        n = np.array([c.normal_world for c in contacts.values()])
        f = np.array([c.force for c in contacts.values()])
        twist = float(f @ (n[:, 1] * r[:, 0] - n[:, 0] * r[:, 1]))  # sum of (r x (-f n)) . z [N m]
        resists = obj.friction * float(f @ np.hypot(r[:, 0], r[:, 1]))
        return abs(twist) > spare * resists

    touches: dict[tuple[int, float, float], _Touch | str] = {}
    cuts: dict[tuple[int, float], tuple[np.ndarray, Section | None]] = {}

    def cut(k: int, dx: float, o: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, Section | None]:
        """Finger ``k``'s plane at palm offset ``dx`` (at origin ``o``, axes ``r``): its horizontal
        unit vector and the object's section by it, the same at every palm height and angle."""
        key = (k, dx)
        if key not in cuts:
            u = horizontal(r)
            cuts[key] = u, obj.section(o, u)
        return cuts[key]

    def touch(k: int, dx: float, phi: float, o: np.ndarray, r: np.ndarray, f: str) -> _Touch | None:
        """Finger ``k``'s touch at palm offset ``dx`` and angle ``phi`` (its plane at origin ``o``),
        worked out at the first palm height asked; a refusal counted in ``why`` each time asked."""
        key = (k, dx, phi)
        if key not in touches:
            touches[key] = _touch(o, *cut(k, dx, o, r), phi, clearance, r_tips[f], floor)
        t = touches[key]
        if isinstance(t, str):
            why.add(t)
            return None
        return t

    Placed = tuple[np.ndarray, np.ndarray, dict[str, _Contact], float]

    def contacts_at(dx: float, g: float, phi: float) -> Placed | None:
        """The palm, its plane angles, every finger's contact at (``dx``, ``g``, ``phi``) and their
        joints' margin, at least ``MIN_MARGIN`` from every limit, the grip's twist within
        friction's; None (counted in ``why``) where not."""
        palm = np.array([centre[0] + dx, palm_y, top + g + palm_half])
        if palm @ floor[0] < palm_low:  # the palm would sink into the table
            why.add("table")
            return None
        shift = palm - palm0
        psi, frames = turned(dx, shift)
        # every finger's contact first (cheap), then, if they all have one, their approach paths;
        # the pressing fingers' contacts (independent of one another) tried from the one that
        # refused the last candidate: a placement one finger cannot take costs that finger alone
        contacts: dict[str, _Contact] = {}
        reached: dict[int, np.ndarray] = {}
        for k, f in minors:  # an opposing finger that refused the last candidate: its reach first (it needs no force)
            if f == failing[0]:
                o, r = frames[k]
                t = touch(k, dx, phi, o + shift, r, f)
                theta = None if t is None else _reaches(sim.fingers[k], o + shift, r, t, why)
                if theta is None:
                    return None
                reached[k] = theta
        for k, f in sorted(majors, key=lambda kf: kf[1] != failing[0]):
            o, r = frames[k]
            t = touch(k, dx, phi, o + shift, r, f)
            c = None if t is None else _finger_contact(sim.fingers[k], o + shift, r, t, grip_force * weights[f],
                                                       r_tips[f], floor, kp[f], torque_limit[f], why)
            if c is None:
                failing[0] = f
                return None
            contacts[f] = c
        pushed = 0.0  # x force of the majority side [N], summed in the fingers' order
        for _, f in majors:
            pushed += grip_force * weights[f] * abs(contacts[f].normal_world[0])
        for k, f in minors:
            o, r = frames[k]
            o = o + shift
            sec = cut(k, dx, o, r)[1]
            hit = sec.contact(sides[f], phi) if sec is not None else None
            nx = abs(hit[1][0]) if hit is not None else 1.0
            force = pushed / (len(minors) * max(nx, 1e-3))
            t = touch(k, dx, phi, o, r, f)
            c = None if t is None else _finger_contact(sim.fingers[k], o, r, t, force, r_tips[f], floor, kp[f],
                                                       torque_limit[f], why, reached.get(k))
            if c is None:
                failing[0] = f
                return None
            contacts[f] = c
        contacts = {f: contacts[f] for _, f in order}
        if beyond and twisted(contacts):
            why.add("twist")
            return None
        margin = min(c.margin for c in contacts.values())
        if margin < MIN_MARGIN:
            why.add("margin")
            return None
        return palm, psi, contacts, margin

    posed = _scratch(sim)  # the hand at a candidate's touch, for its fingers' gap (``crossed``)

    def crossed(palm: np.ndarray, psi: np.ndarray, contacts: dict[str, _Contact]) -> bool:
        """Whether two of the fingers' links overlap with every pad just touching its contact: a
        placement no hand can take (a chess king's thumb and index, planned 6.4 mm into each other
        round its neck, pressed each other with 7–20 N)."""
        _pose(sim, posed, psi, palm, idx, np.array([contacts[f].at_touch for f in fingers]))
        return hand.finger_gap(sim.model, posed, 0.0, idx) < 0.0

    def with_paths(placed: Placed, phi: float) -> GraspPlan | None:
        """The plan of those contacts with every finger's approach path; None (counted) where a
        finger has none, or where the fingers would overlap at their touch."""
        palm, psi, contacts, margin = placed
        if crossed(palm, psi, contacts):
            why.add("crossed")
            return None
        plans: dict[str, FingerPlan] = {}
        for f, c in contacts.items():
            fp = _finger_path(c, why, clearance)
            if fp is None:
                return None
            plans[f] = dataclasses.replace(fp, balancing=sides[f] != majority)
        return GraspPlan(palm, float(phi), float(margin), plans, psi)

    # The plan kept maximises (φ, -gap, margin) in that order, so search φ from high to low and the
    # gap from low to high: the first (φ, gap) with a feasible palm offset holds the answer. Last,
    # contacts above the equator (an object too thin for a pad to reach below it, a marker on the
    # table): a pinch there presses the object down by F sin|φ| and friction must lift it, so
    # |φ| stays within half the friction cone's angle, atan(μ) / 2.
    # Where going below the equator turns no normal towards the palm (flat faces along the
    # approach: a box's sides), it cages nothing and only brings the fingers' links over the
    # object's edge (a box 4% taller was planned 19 mm below its middle, and the little finger's
    # middle link, caught on the top edge, dropped it): there the contacts nearest the equator
    # are kept instead.
    # The same bound holds for any outline, on the normals themselves: a plan whose grip presses
    # the object away from the palm (``cage`` below -sin of half the friction cone's angle: a low
    # dome's slope where the pads can reach it clear of the table, a mouse's back) would squeeze
    # it out of the hand, and is refused. So the contacts may go higher than atan(μ) / 2 where the
    # faces they meet stay square to the push (a die, an eraser, a matchbox lying: too low for the
    # pads below the friction rule's height, as a person pinches it near its top): up to
    # ``SQUARE_HIGHER`` of the section's half height above its middle, the cage rule refusing
    # wherever the surface slopes there (a marker's, a pen's).
    # Below the equator the grip squeezes the object towards the palm, by Σ N sin φ. Where the palm
    # bears on it (within PALM_RISE: an enveloping grasp) the palm takes that; else friction must
    # hold it, at most μ Σ N cos φ, and does so under an upward push (the perturbation test's +z,
    # gravity cancelled) only with a margin: the squeeze, a load the grip makes itself and which
    # grows with it, stays within 1 / GRIP_SAFETY of friction's reach as the load does, tan φ ≤
    # μ / GRIP_SAFETY (an egg at μ 0.5 planned at 19° below its equator, its palm 22 mm above it,
    # rose out of the tripod pushed up in 4 of 20 draws of pose noise and held 9 of 20; at 9.5°, 19).
    # A push towards the palm (``toward``: the +z push, gravity cancelled) comes on top of the
    # squeeze, and friction carries both at once: μ Σ N cos φ ≥ GRIP_SAFETY (Σ N sin φ + toward),
    # with Σ N the grip's normal forces on both sides (twice the pressing side's, as
    # ``grip_for_load`` takes them). At tan φ = μ / GRIP_SAFETY the squeeze alone spends the margin:
    # a lime, a kiwi and a rubber bear at μ 0.54 (tools.unseen under the unseen conditions) planned
    # there (19.1°) each left the hand pushed up with its weight, where the same at μ 0.8 held.
    rises = obj.friction / GRIP_SAFETY
    total = 2.0 * len(majors) * grip_force
    lifts = GRIP_SAFETY * toward / total if toward > 0 and total > 0 else 0.0

    def squeezed_up(phi: float) -> bool:
        """Below the equator, the squeeze and the push towards the palm beyond friction's margin."""
        if np.tan(phi) > rises:
            return True
        return lifts > 0 and phi > 0 and obj.friction * np.cos(phi) - GRIP_SAFETY * np.sin(phi) < lifts
    above = -0.5 * float(np.arctan(obj.friction))
    squeeze_max = float(np.sin(-above))
    gaps = np.linspace(gap[0], gap[1], max(5, int(np.ceil((gap[1] - gap[0]) / GAP_STEP)) + 1))
    pinch = len(majors) == 1 and len(minors) == 1

    def at(phi: float) -> GraspPlan | None:
        """The plan at contact angle ``phi``: the smallest palm gap with a feasible offset, its
        offset the one of the largest margin (of equal margins the first along x) whose fingers all
        have approach paths: the paths, the costly part, searched in the order of the margins. A
        pinch: of every gap and offset, the stiffest whose fingers have paths."""
        pinched: list[Placed] = []
        for g in gaps:
            if g > PALM_RISE and squeezed_up(phi):  # the grip would squeeze it up off the contacts (above)
                continue
            if g <= PALM_RISE and not bears_between:  # the palm would bear on it beyond the fingers (above)
                why.add("palm")
                continue
            found = []
            for dx in np.linspace(-palm_offset, palm_offset, 13):
                placed = contacts_at(float(dx), float(g), phi)
                if placed is not None:
                    found.append(placed)
            if pinch and g > PALM_RISE:
                pinched += found
                continue
            for placed in sorted(found, key=lambda c: -c[3]):
                plan = with_paths(placed, phi)
                if plan is not None:
                    return plan
        # A pinch (one pad against the other, the palm off the object) leaves the object free to
        # roll between its pads about the axis across them: only the pads' stiffness along the
        # surface resists a push along the pads or a twist across them (the frozen servos of the
        # perturbation test), and it varies with the posture many-fold (the thumb's 0.47 N/mm at
        # the lowest palm above a 2 cm ball, 5.6 N/mm 40 mm higher, its fingers pointing down, as
        # a person's tip pinch; pushed up with its weight, gravity cancelled, the ball of 0.2 kg
        # turned 23.1° there and 0.4° here). So of every palm height and offset the pinch takes the
        # stiffest: the largest of the two pads' least stiffness along the surface, then the margin.
        for placed in sorted(pinched, key=lambda c: (-min(x.stiffness for x in c[2].values()), -c[3])):
            plan = with_paths(placed, phi)
            if plan is not None:
                return plan
        return None

    below = np.linspace(0.0, phi_max, PHI_STEPS)
    higher = [-float(np.arcsin(k)) for k in SQUARE_HIGHER if -np.arcsin(k) < above]
    for phi in [*below[::-1], *np.linspace(0.0, above, 3)[1:], *higher]:
        best = at(float(phi))
        if best is None:
            continue
        caged = cage(best)
        if caged < -squeeze_max:
            why.add("squeeze")  # its grip would press it out of the hand (a low dome's slope)
            continue
        if phi <= 0.0 or caged >= 0.5 * np.sin(phi):
            return best
        for lower in below[below < phi]:  # no cage: the contacts nearest the equator
            plan = at(float(lower))
            if plan is not None:
                return plan
        return best
    error = SqueezedOut if "squeeze" in why.counts or "twist" in why.counts else ScenarioError
    raise error(f"{source}: [object] {what}: no palm placement lets "
                f"{', '.join(fingers)} grasp it: "
                f"{_refusal(why, grip_force, obj.friction, 2.0 * obj.half_height, min(r_tips.values()))}")



class MissedPlanes(ScenarioError):
    """A finger's plane does not cut the object: the least informative refusal."""


class SqueezedOut(ScenarioError):
    """A placement the geometry allows whose grip would press the object out of the hand or twist
    it there: the most informative refusal (the object's slope, or the fingers' lever about the
    palm's normal, against its friction, not the hand's reach)."""


def finger_sets(sim: Simulation) -> list[list[str]]:
    """The finger sets a grasp chosen from the object tries, best first: every finger that opposes
    the others (the thumb) with a run of the others side by side, the longest runs first and, of
    runs as long, the one nearest the thumb (a person pinches with the index, not the little
    finger). A run is contiguous because a finger between two that touch cannot stay out of the
    way, and the thumb is in every set because nothing opposes the fingers without it."""
    joints = plane_joints(sim)
    palm0 = sim.data.xpos[sim.hand.palm_body]
    usable = [k for k, j in enumerate(joints) if j.upright() is not None]
    origin = {k: joints[k].frame(joints[k].upright() or 0.0)[0] for k in usable}
    side = {k: float(np.sign(origin[k][0] - palm0[0])) for k in usable}
    majority = 1.0 if sum(side.values()) >= 0 else -1.0
    opposers = [k for k in usable if side[k] != majority]
    if not opposers:
        return [[sim.finger_names[k] for k in usable]]
    thumb_y = float(np.mean([origin[k][1] for k in opposers]))
    row = sorted((k for k in usable if side[k] == majority), key=lambda k: origin[k][1])  # side by side across y
    sets: list[tuple[int, float, list[int]]] = []
    for n in range(len(row), 0, -1):
        for s in range(len(row) - n + 1):
            run = row[s:s + n]
            sets.append((-n, float(np.mean([abs(origin[k][1] - thumb_y) for k in run])), run))
    sets.sort(key=lambda t: (t[0], t[1]))
    return [[sim.finger_names[k] for k in sorted(run + opposers)] for _, _, run in sets]


def _sides(sim: Simulation) -> dict[str, float]:
    """Which side of the palm (±1 along its x) each finger's upright plane stands on."""
    joints = plane_joints(sim)
    palm0 = sim.data.xpos[sim.hand.palm_body]
    return {f: float(np.sign(j.frame(j.upright() or 0.0)[0][0] - palm0[0])) for f, j in zip(sim.finger_names, joints)}


def _pressing(sides: dict[str, float], fingers: list[str]) -> int:
    """How many of ``fingers`` press on the larger side (the others, the thumb, balance them)."""
    side = [sides[f] for f in fingers]
    return max(side.count(1.0), side.count(-1.0))


def plan_chosen(sim: Simulation, obj: GraspObject, fingers: list[str] | None, approach: str, grip_force: float | None,
                clearance: float, gap: tuple[float, float], palm_offset: float, phi_max: float, source: str,
                converge: bool = False, load: float = 0.0, kind: str = "auto", envelop_first: bool = False,
                torque: float = 0.0, toward: float = 0.0) -> GraspPlan:
    """The grasp of ``obj``: for each of its approaches (``approach.approaches``: "top", "side" or
    "auto"), best first, with ``fingers`` or, None, with each of ``finger_sets`` in turn, the
    first the planner can place (every finger's plane cuts the object and reaches its contact
    within its range and torque), turned into the world. ``grip_force`` None or 0: each set's
    from ``load`` [N] (``grip_for_load``). Refused, when none can, with the first placement
    refused by friction alone (``SqueezedOut``: squeezed out or twisted), else the first approach's and the first set's
    reason. ``kind`` ("auto", or a grasp type of ``GRASP_TYPES``) keeps the sets with as many
    pressing fingers as the type has (``fingers`` given: refused unless it has them).
    ``torque`` [N m]: the twist the grip from ``load`` must also resist about every axis through
    the object's centre of mass (``twist_capacity``) with ``GRIP_SAFETY`` to spare: a fingertip
    grasp whose contacts resist less is planned again with its grip raised to it (at most
    ``GRIP_MAX`` a pressing finger).
    ``toward`` [N]: the push towards the palm on top of a cage's squeeze (``plan_grasp``).
    ``envelop_first`` (``type = "auto"``, the planner choosing the fingers): each approach tries
    first the palm on the object (the gap 0 to ``PALM_RISE``) with the sets of a wrap (three or
    more pressing fingers; of each length the run nearest the thumb), an enveloping grasp, as a
    person takes in the whole hand what fills it (the power grasps of Feix et al. 2016), then the
    fingertip grasps in ``gap``; a plan so found carries its gap (``GraspPlan.gap``), and the
    enveloping tries' refusals are not said.

    Raises:
        ScenarioError: no approach and no finger set grasps it, or ``fingers`` are not of ``kind``.
    """
    sets = [list(fingers)] if fingers else finger_sets(sim)
    sides = _sides(sim)
    pressing = {tuple(fs): _pressing(sides, fs) for fs in sets}  # how many of each set press against the others
    if kind in GRASP_TYPES:
        least, most = GRASP_TYPES[kind]
        fit = [fs for fs in sets if least <= pressing[tuple(fs)] and (most is None or pressing[tuple(fs)] <= most)]
        if fingers and not fit:
            n = pressing[tuple(fingers)]
            raise ScenarioError(f"{source}: [grasp] fingers {', '.join(fingers)} press with {n} finger(s) against the "
                                f"others, not the {_pressing_words(least, most)} of [grasp] type = {kind!r}; change "
                                "one, or leave fingers empty for the planner to choose")
        if not fit:
            raise ScenarioError(f"{source}: [grasp] type = {kind!r} needs {_pressing_words(least, most)} against the "
                                "thumb, which this hand's fingers cannot make")
        sets = fit
    grips = {tuple(fs): grip_force if grip_force else grip_for_load(load, obj.friction, pressing[tuple(fs)]) for fs in sets}
    first: ScenarioError | None = None  # the first refusal of a set whose planes all cut the object
    missed: ScenarioError | None = None
    squeezed: ScenarioError | None = None  # the first refused by friction alone, said before the others
    tried = []
    # an enveloping grasp closes the hand from the finger next to the thumb: of each wrap's length,
    # the run nearest the thumb (the first of its length in ``sets``)
    first_of: dict[int, list[str]] = {}
    for fs in sets:
        first_of.setdefault(pressing[tuple(fs)], fs)
    wraps = [fs for n, fs in first_of.items() if n >= GRASP_TYPES["wrap"][0]] if envelop_first else []

    def planned(a: Approach, view: GraspObject | TurnedObject, fl: Floor, fs: list[str], grip: float,
                palm_gap: tuple[float, float]) -> GraspPlan:
        return to_world(plan_grasp(sim, view, fs, grip, clearance, palm_gap, palm_offset, phi_max, source, converge,
                                   floor=fl, toward=toward), a, obj.centre)

    def off_plane(plan: GraspPlan, fs: list[str], grip: float, again: Callable[[float], GraspPlan]) -> GraspPlan:
        """A grip from the load raised for its squeeze along the planes' normal (``squeeze_off_plane``),
        planned ``again`` at the grip it needs; refused where no grip carries it."""
        if grip_force:
            return plan
        need = grip_with_squeeze(load, obj.friction, pressing[tuple(fs)],
                                 squeeze_off_plane(plan, obj) / grip)
        if math.isinf(need):
            raise SqueezedOut(f"{source}: [object] its surface slopes along the fingers' planes' normal where "
                              f"{', '.join(fs)} would touch it: their squeeze along it would take more than friction "
                              f"carries at mu {obj.friction:g}, whatever the grip")
        return again(need) if need > grip * (1 + 1e-9) else plan

    for a in approaches(obj, approach):
        view = obj if a.name == "top" and a.yaw == 0 else TurnedObject(obj, a.rotation)
        fl = floor(a, obj.centre, table_top(sim))
        tried.append(f"{'from above' if a.name == 'top' else 'from the side'} at yaw {np.degrees(a.yaw):.0f}°")
        for fs in wraps:  # the palm on the object, as a person takes what fills the hand: a power grasp
            try:
                plan = planned(a, view, fl, fs, grips[tuple(fs)], PALM_ON)
                plan = off_plane(plan, fs, grips[tuple(fs)], functools.partial(planned, a, view, fl, fs, palm_gap=PALM_ON))
                return dataclasses.replace(plan, gap=PALM_ON)
            except ScenarioError:
                pass  # a preference, not a refusal: the fingertip grasps' reasons are the ones said
        for fs in sets:
            try:
                again = functools.partial(planned, a, view, fl, fs, palm_gap=gap)
                grip = grips[tuple(fs)]
                plan = again(grip)
                if not grip_force and torque > 0 and grip < GRIP_MAX:  # a grip from the load: the twists too
                    resists = twist_capacity(plan, obj)
                    if resists < GRIP_SAFETY * torque:
                        grip = min(GRIP_MAX, grip * GRIP_SAFETY * torque / max(resists, 1e-12))
                        plan = again(grip)
                return off_plane(plan, fs, grip, again)
            except MissedPlanes as exc:
                missed = missed or exc
            except SqueezedOut as exc:
                squeezed = squeezed or exc
            except ScenarioError as exc:
                first = first or exc
    first = squeezed or first or missed
    assert first is not None
    if fingers:
        also = ""
    elif kind in GRASP_TYPES:
        also = f", nor with the other finger sets of [grasp] type = {kind!r}"
    else:
        also = ", nor with fewer fingers (the thumb and every run of side-by-side fingers)"
    raise ScenarioError(f"{first} (approached {tried[0]}{also}; also tried: {', '.join(tried[1:]) or 'nothing else'})")


def squeeze_off_plane(plan: GraspPlan, obj: GraspObject) -> float:
    """[N] The net push of the plan's grip along its fingers' planes' normal: each pad presses
    along the surface's own normal at its contact (``surface_normal``, on the object's mesh),
    where the planner, working in each finger's plane, saw only that normal's part in the plane.
    On a tapered surface (a cone, a tumbler taken from the side, a bottle's shoulder) every pad's
    push leans the same way, towards the wider end, and friction must carry it beside the load;
    round an object the planes cut off its centre (a sphere's) the leans oppose and cancel."""
    up = plan.approach.rotation[:, 2]  # every finger's plane stands upright in the plan frame: it holds its z
    net = np.zeros(3)
    for fp in plan.fingers.values():
        across = np.cross(fp.normal_world, up)
        across /= max(float(np.linalg.norm(across)), 1e-12)  # the finger's plane's normal
        true = surface_normal(obj.triangles, fp.contact_world, fp.normal_world)
        net += fp.force * float(true @ across) * across  # the pad pushes along -true: the sign cancels in the norm
    return float(np.linalg.norm(net))


def grip_with_squeeze(load: float, friction: float, pressing: int, squeeze_per_newton: float) -> float:
    """The grip from the load (``grip_for_load``) when the grip also pushes the object by
    ``squeeze_per_newton`` [N/N] of its own force along the planes' normal (``squeeze_off_plane``
    over the grip): friction, μ × the normal forces (twice the pressing side's), carries the load
    and that push with ``GRIP_SAFETY`` to spare, μ 2 n G ≥ GRIP_SAFETY (load + s G), within
    ``GRIP_MIN`` .. ``GRIP_MAX`` as ``grip_for_load`` (s = 0: its grip to the bit); inf where no
    grip does (the push grows with the grip as fast as friction's reach)."""
    if not friction > 0:
        return grip_for_load(load, friction, pressing)
    spare = 2.0 * friction * max(1, pressing) - GRIP_SAFETY * squeeze_per_newton
    if spare <= 0:
        return math.inf
    return float(np.clip(GRIP_SAFETY * load / spare, GRIP_MIN, GRIP_MAX))


def twist_capacity(plan: GraspPlan, obj: GraspObject) -> float:
    """The least torque [N m] the plan's contacts resist by friction about any of the world's axes:
    turned about an axis, each contact resists with its tangential friction (μ N) at its lever about
    the axis, in its tangent plane, and its pad's torsional friction (``TORSION`` μ N, the patch's:
    ``handsim.objects.scene``) on the normal's part along it. The object turns about the axis that
    resists least: a line through its centre of mass along the twist, or the line through two of
    its contacts (whose levers vanish there: a pinch turns about the line between its pads, a
    tripod with a light third finger nearly so), by the twist's part along that line."""
    p = np.array([f.contact_world for f in plan.fingers.values()])
    n = np.array([f.normal_world for f in plan.fingers.values()])
    force = np.array([f.force for f in plan.fingers.values()])

    def resists(u: np.ndarray, through: np.ndarray) -> float:
        arm = np.cross(u, p - through)
        arm -= np.einsum("ij,ij->i", arm, n)[:, None] * n  # in the tangent plane
        return obj.friction * float(force @ (np.linalg.norm(arm, axis=1) + TORSION * np.abs(n @ u)))

    lines = []
    for i in range(len(p)):
        for j in range(i + 1, len(p)):
            d = p[j] - p[i]
            if float(np.linalg.norm(d)) > 1e-9:
                lines.append((d / np.linalg.norm(d), p[i]))
    least = np.inf
    for axis in np.eye(3):
        least = min(least, resists(axis, obj.com))
        for u, through in lines:
            along = abs(float(u @ axis))
            if along > 1e-9:
                least = min(least, resists(u, through) / along)
    return float(least)


def _pressing_words(least: int, most: int | None) -> str:
    """How many pressing fingers a grasp type has, in words."""
    if least == most:
        return f"{least} pressing finger{'s' if least > 1 else ''}"
    return f"{least} or more pressing fingers" if most is None else f"{least} to {most} pressing fingers"


def grasp_type(plan: GraspPlan, gap_max: float) -> str:
    """The plan's grasp by a person's names for it (Feix et al., "The GRASP taxonomy of human
    grasp types", IEEE THMS 2016): the palm on the object (its gap searched no higher than the
    closed loop's palm rise) is an enveloping grasp; else by the fingers opposing the thumb, one a
    pinch, two a tripod, more a wrap, from above a fingertip wrap and from the side a side wrap."""
    if gap_max <= PALM_RISE:
        return "enveloping"
    pressing = sum(not fp.balancing for fp in plan.fingers.values())
    if pressing <= 1:
        return "pinch"
    if pressing == 2:
        return "tripod"
    return "fingertip wrap" if plan.approach.name == "top" else "side wrap"
