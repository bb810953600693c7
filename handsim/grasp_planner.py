"""Grasp planning: from the object's geometry and pose, where each finger goes and how.

For every active finger the object's cross-section by that finger's plane (all the hand's
finger planes are vertical x-z planes) gives a contact point: on the side of the object the
finger is on, ``φ`` below the equator (circles) or ``sin φ`` of the half height below the middle
of the side face (boxes). The fingertip site is sent to

    pre-contact  p + n r_tip + clearance (±x)   beside the surface, before closing
    squeeze      p + n r_tip + J C Jᵀ (-n) f     inside it, so that the servos press with force f

(n the outward normal, r_tip the distal capsule's radius). A finger held by position servos is a
spring whose tip stiffness is K = J⁻ᵀ diag(kp) J⁻¹, with J the coupled Jacobian and kp the MCP and
PIP gains read from the model: not isotropic, so a target displaced along -n would push partly
along the surface and spend the friction the lift needs. The displacement C-weighted above
(C = diag(1/kp)) makes the tip force f·(-n), purely normal. Fingers on one side press with
``grip_force``; those opposing them (the thumb) with the force that balances them along x. The approach path from the open finger
to the pre-contact point is the paper's eq. (10) curve mapped onto the finger by a similarity
transform (the human-like closing arc, scaled and turned to fit), or, where that curve leaves the
workspace or cuts the object, the path the tip sweeps when the joints move linearly.

The palm's offset over the object, its height gap above it and φ are searched on a grid. A grasp
that lifts must cage the object: contacts below the equator press it up against the palm, while
contacts at the equator open as the hand rises and the object lags. So the plan kept is the one
with the largest φ among those whose targets keep ``MIN_MARGIN`` from every joint limit, then the
smallest palm gap, then the largest margin. A size the hand
cannot grasp (no candidate reaches every contact) is refused before the run.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from handsim.curves import paper_curve
from handsim.errors import ScenarioError
from handsim.objects import GraspObject
from handsim.sim import Simulation
from ik import Finger, solve_exact

__all__ = ["FingerPlan", "GraspPlan", "plan_grasp"]

PATH_POINTS = 25  # points of each approach path
MIN_MARGIN = 0.05  # [rad] every target keeps this far from its joint limits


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


@dataclass(frozen=True)
class GraspPlan:
    palm: np.ndarray  # (3,) palm position at the grasp [m]
    contact_angle: float  # φ [rad]
    margin: float  # smallest distance of any target's joints from their limits [rad]
    fingers: dict[str, FingerPlan]


def _contact(section: tuple[str, np.ndarray, np.ndarray], side: float, phi: float) -> tuple[np.ndarray, np.ndarray]:
    """Contact point and outward normal in world (x, z) on one side (+1: +x) of a cross-section."""
    kind, c, dims = section
    if kind == "circle":
        n = np.array([side * np.cos(phi), -np.sin(phi)])
        return c + dims[0] * n, n
    hx, hz = dims
    return np.array([c[0] + side * hx, c[1] - 0.9 * hz * np.sin(phi)]), np.array([side, 0.0])


def _outside(section: tuple[str, np.ndarray, np.ndarray], xz: np.ndarray, margin: float) -> np.ndarray:
    """(M,) True where world (x, z) points keep ``margin`` from the cross-section."""
    kind, c, dims = section
    d = xz - c
    if kind == "circle":
        return np.linalg.norm(d, axis=1) >= dims[0] + margin
    q = np.abs(d) - dims
    dist = np.linalg.norm(np.maximum(q, 0), axis=1) + np.minimum(np.max(q, axis=1), 0)
    return dist >= margin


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


def open_pose(finger: Finger) -> np.ndarray:
    """(2,) the relaxed open finger before a grasp [rad]: nearly straight, slightly flexed and
    strictly inside the limits (the neural IK is slowest at θ2 = 0, where eq. (5)'s θ2 = u2²
    has no gradient, and on a limit); a finger whose base points downwards (the thumb) is extended
    towards its MCP limit, so that it starts level rather than reaching for the table."""
    lo1 = finger.limits[0][0]
    pointing_down = finger.rotation[2, 0] < -1e-6  # the plane's x axis has a downward component
    lo2 = finger.theta2_range[0]
    return np.array([lo1 + OPEN_MARGIN if pointing_down else 0.0, lo2 + OPEN_FLEXION])


def _finger_plan(finger: Finger, origin: np.ndarray, rot: np.ndarray, obj: GraspObject, phi: float, force: float,
                 clearance: float, r_tip: float, table_top: float, kp: np.ndarray,
                 torque_limit: np.ndarray) -> tuple[FingerPlan, float] | None:
    y = origin[1]
    section = obj.section(y)
    if section is None:
        return None
    side = 1.0 if origin[0] > section[1][0] else -1.0
    p, n = _contact(section, side, phi)

    def plane(xz: np.ndarray) -> np.ndarray:
        w = np.column_stack([xz[:, 0], np.full(len(xz), y), xz[:, 1]])
        return (w - origin) @ rot

    pre_xz = p + n * r_tip + np.array([side * clearance, 0.0])  # approach sideways, then press along -n
    touch_xz = p + n * r_tip  # the pad just touching
    if min(pre_xz[1], touch_xz[1]) - r_tip < table_top + TABLE_CLEARANCE:
        return None
    pre, touch = plane(np.array([pre_xz, touch_xz]))
    n_plane = (np.array([n[0], 0.0, n[1]]) @ rot)  # outward normal in the finger plane
    at_touch = solve_exact(finger, touch[None], best_effort=True)
    if not at_touch.converged[0]:
        return None
    jac = finger.jacobian(at_touch.theta[0, :2])  # (2, 2) [m/rad]
    sq = touch + jac @ ((jac.T @ (-n_plane)) / kp) * force
    torque = jac.T @ (-n_plane * force)  # joint torques that press with the force [N m]
    if np.any(np.abs(torque) > torque_limit):
        return None
    ends = solve_exact(finger, np.array([pre, sq]), best_effort=True)
    if not ends.converged.all():
        return None
    margin = min(_margin(finger, ends.theta[0]), _margin(finger, ends.theta[1]))
    theta_open = open_pose(finger)
    open_tip = finger.tip(theta_open[None])[0]

    def world_xz(points: np.ndarray) -> np.ndarray:
        w = origin + points @ rot.T
        return w[:, [0, 2]]

    def clear(points: np.ndarray, margin: float) -> bool:
        xz = world_xz(points)
        return bool(_outside(section, xz, margin).all() and (xz[:, 1] - r_tip >= table_top + TABLE_CLEARANCE).all())

    # Candidate approach paths, most human-like first.
    s = np.linspace(0.0, 1.0, PATH_POINTS)[:, None]
    goal = ends.theta[0, :2]
    half = np.clip(2 * s, 0, 1), np.clip(2 * s - 1, 0, 1)
    curl_then_swing = np.column_stack([theta_open[0] + half[1][:, 0] * (goal[0] - theta_open[0]),
                                       theta_open[1] + half[0][:, 0] * (goal[1] - theta_open[1])])
    candidates = [
        ("paper curve", _similarity_path(open_tip, pre, PATH_POINTS), True),
        ("joint sweep", finger.tip(theta_open + s * (goal - theta_open)), False),
        ("curl, then swing", finger.tip(curl_then_swing), False),
    ]
    def usable(path: np.ndarray, needs_ik: bool) -> bool:
        reachable = not needs_ik or bool(solve_exact(finger, path, best_effort=True).converged.all())
        return reachable and clear(path[:-1], 0.5 * r_tip)

    chosen = next(((kind, path) for kind, path, needs_ik in candidates if usable(path, needs_ik)), None)
    if chosen is None:
        return None
    kind, path = chosen
    contact_world = np.array([p[0], y, p[1]])
    normal_world = np.array([n[0], 0.0, n[1]])
    return FingerPlan(finger.name, contact_world, normal_world, path, sq, ends.theta[1], kind, float(force)), margin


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


def plan_grasp(sim: Simulation, obj: GraspObject, fingers: list[str], grip_force: float, clearance: float,
               gap: tuple[float, float], palm_offset: float, phi_max: float, source: str) -> GraspPlan:
    """Search palm placements and contact angles for a grasp of ``obj`` with ``fingers``.

    Raises:
        ScenarioError: no placement reaches every contact (the object is out of the hand's range).
    """
    idx = [sim.finger_names.index(f) for f in fingers]
    origin0, rot = sim.plane_frames()  # at the palm's initial pose
    palm0 = sim.data.xpos[sim.model.body("palm").id].copy()
    palm_half = float(sim.model.geom_size[sim.model.geom("palm_collision").id][2])
    r_tips = {f: float(sim.model.geom_size[sim.model.geom(f"{f}_distal_collision").id][0]) for f in fingers}
    table = sim.model.geom("table").id if "table" in [sim.model.geom(i).name for i in range(sim.model.ngeom)] else None
    table_top = float(sim.data.geom_xpos[table][2] + sim.model.geom_size[table][2]) if table is not None else -np.inf
    model = sim.model
    kp = {f: model.actuator_gainprm[sim._act[k], 0] for k, f in zip(idx, fingers)}  # (2,) [N m/rad]
    torque_limit = {f: np.where(model.actuator_forcelimited[sim._act[k]], model.actuator_forcerange[sim._act[k], 1], np.inf)
                    for k, f in zip(idx, fingers)}
    centre = obj.centre
    top = centre[2] + obj.half_height
    # Which side of the object each finger is on: the larger group presses with grip_force.
    sides = {f: (1.0 if origin0[k][0] - palm0[0] > 0 else -1.0) for k, f in zip(idx, fingers)}
    majority = 1.0 if sum(sides.values()) >= 0 else -1.0
    # Palm y: the active fingers' planes centred on the object.
    palm_y = centre[1] - float(np.mean(origin0[idx, 1] - palm0[1]))
    dims = ", ".join(f"{v:g}" for v in obj.size)
    missed = sorted(f for k, f in zip(idx, fingers) if obj.section(origin0[k][1] + palm_y - palm0[1]) is None)
    if missed:
        raise ScenarioError(f"{source}: [object] {obj.shape} of size [{dims}] m is missed by the plane of finger(s) "
                            f"{', '.join(missed)}; make it longer or use fewer [grasp] fingers")
    weights = _torque_weights(origin0, idx, fingers, sides, majority)
    order = sorted(zip(idx, fingers), key=lambda kf: sides[kf[1]] != majority)  # majority first
    minority = [f for f in fingers if sides[f] != majority]

    def candidate(dx: float, g: float, phi: float) -> GraspPlan | None:
        palm = np.array([centre[0] + dx, palm_y, top + g + palm_half])
        shift = palm - palm0
        plans: dict[str, FingerPlan] = {}
        margin = np.inf
        pushed = 0.0  # x force of the majority side [N]
        for k, f in order:
            o = origin0[k] + shift
            if sides[f] == majority:
                force = grip_force * weights[f]
            else:
                sec = obj.section(o[1])
                nx = abs(_contact(sec, sides[f], phi)[1][0]) if sec is not None else 1.0
                force = pushed / (len(minority) * max(nx, 1e-3))
            fp = _finger_plan(sim.fingers[k], o, rot[k], obj, phi, force, clearance, r_tips[f], table_top,
                              kp[f], torque_limit[f])
            if fp is None:
                return None
            if sides[f] == majority:
                pushed += force * abs(fp[0].normal_world[0])
            plans[f] = fp[0]
            margin = min(margin, fp[1])
        return GraspPlan(palm, float(phi), float(margin), plans) if margin >= MIN_MARGIN else None

    # The plan kept maximises (φ, -gap, margin) in that order, so search φ from high to low and the
    # gap from low to high: the first (φ, gap) with a feasible palm offset holds the answer.
    for phi in np.linspace(0.0, phi_max, 7)[::-1]:
        for g in np.linspace(gap[0], gap[1], 5):
            best: GraspPlan | None = None
            for dx in np.linspace(-palm_offset, palm_offset, 7):
                plan = candidate(float(dx), float(g), float(phi))
                if plan is not None and (best is None or plan.margin > best.margin):
                    best = plan
            if best is not None:
                return best
    raise ScenarioError(f"{source}: [object] {obj.shape} of size [{dims}] m is out of the hand's grasp range: no palm "
                        f"placement lets {', '.join(fingers)} reach it within their joint limits")

