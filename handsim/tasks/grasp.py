"""The grasp task: the hand descends onto an object, closes its fingers through the neural IK,
squeezes, lifts and holds. One code path for one run or a thousand.

- :class:`GraspVariant` is one grasp scenario made ready to simulate: the object inserted into the
  scene with the contact sensors the monitor reads, the plan, and the per-tick schedule of palm and
  fingertip targets (the table of phases).
- :class:`GraspBatch` runs any number of variants at once in a ``mujoco.batch.Batch`` (the GIL
  released, threads across simulations): every control tick it reads ``(nsim, ...)`` arrays, runs
  one neural IK over every simulation's fingers (each row seeded by its own variant, so that a row
  does not depend on the rows beside it), writes the commands, steps, and updates the
  :class:`GraspMonitor`, which keeps the metrics per simulation.
- :class:`GraspTask` is what ``handsim run`` drives: one variant, a batch of one, with its recording.
  ``handsim sweep`` runs batches of many, without recordings; a sweep's row equals the single run
  of the same variant (tested).

Phases (durations from ``[motion]``): settle, descend (palm from ``approach_height`` above the
grasp pose to it, fingers open), close (each active fingertip along its planned approach path),
squeeze (to the squeeze targets), lift (palm up by ``lift_height``), hold. In the close and
squeeze every tick whose targets moved runs the IK; in the lift and hold the last solution stands.

Success: the object rises by at least ``min_lift``, moves at most ``max_slip`` relative to the
palm during the hold, no contact with it penetrates deeper than ``max_penetration``, and the
physics stays sound (finite, not reset by MuJoCo, no contact deeper than the divergence bound).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import mujoco
import mujoco.batch
import numpy as np

from handsim.errors import Interrupted, ScenarioError
from handsim.grasp_planner import GraspPlan, open_pose, plan_grasp
from handsim.objects import OBJECT_BODY, TABLE_GEOM, GraspObject, check_on_table, insert_object
from handsim.quat import quat_angle, quat_relative
from handsim.scenario import Scenario
from handsim.sim import Simulation, load_spec
from handsim.tasks.base import RunContext
from handsim.tasks.schemas import GraspConfig
from ik import NeuralIK, make_solver

if TYPE_CHECKING:  # rerun only where a run records (a sweep's batches do not): imported there
    import rerun.blueprint as rrb

    from handsim.recording import Recorder

__all__ = ["GraspVariant", "GraspBatch", "GraspOutcome", "GraspTask", "PHASES", "min_jerk", "add_contact_sensors"]

FINGER_COLOURS = {"index": (220, 60, 60), "middle": (60, 170, 60), "ring": (60, 90, 220), "little": (200, 150, 30),
                  "thumb": (170, 60, 200)}
CONTACT_SLOTS = 8  # contacts a contact sensor reports per finger (the largest forces first)
# the closed loop's force regulation: target motion per newton short of the planned force, per
# tick [m/N] (the servo-held fingertip is a spring of ~1 kN/m: a fifth of the error per tick),
# its largest step per tick and its largest offset from where the finger stopped [m]
FORCE_GAIN, STEP_MAX, OFFSET_MAX = 2e-4, 5e-4, 0.015
FORCE_DEADBAND = 0.05  # a force within 5% of the plan is left as it is
_FOUND, _FORCE, _DIST, _NORMAL = 1, 2, 8, 32  # mjtConDataField bits: found, force (3), dist, normal (3)
_SLOT = 7  # floats per contact of a finger's sensor: found, force (3), normal (3)
_MINDIST, _MAXFORCE = 1, 2  # contact sensor reductions


def min_jerk(s: np.ndarray) -> np.ndarray:
    """Minimum-jerk profile 0 -> 1 over s in [0, 1] (elementwise)."""
    s = np.clip(np.asarray(s, dtype=float), 0.0, 1.0)
    return s * s * s * (10 - 15 * s + 6 * s * s)


def arc_lengths(path: np.ndarray) -> np.ndarray:
    """(M,) cumulative arc length of a polyline (M, 2), from 0."""
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])


def along(path: np.ndarray, cum: np.ndarray, s: np.ndarray) -> np.ndarray:
    """(T, 2) points at fractions s (T,) of a polyline's arc length, given its ``arc_lengths``."""
    if cum[-1] == 0:
        return np.repeat(path[-1:], len(s), axis=0)
    d = np.asarray(s, dtype=float) * cum[-1]
    return np.column_stack([np.interp(d, cum, path[:, 0]), np.interp(d, cum, path[:, 1])])


# -- the table of phases -------------------------------------------------------------------------
@dataclass(frozen=True)
class Phase:
    """One phase of a grasp: where the palm is (fractions of the approach height above the grasp
    pose and of the lift, as functions of the phase fraction s), where the fingertips go, and
    whether the IK runs."""

    name: str
    above: Callable[[np.ndarray], np.ndarray]
    lifted: Callable[[np.ndarray], np.ndarray]
    fingers: str  # "open", "approach", "squeeze" or "hold"
    ik: bool


def _zero(s: np.ndarray) -> np.ndarray:
    return np.zeros_like(s)


def _one(s: np.ndarray) -> np.ndarray:
    return np.ones_like(s)


def _falling(s: np.ndarray) -> np.ndarray:
    return 1 - min_jerk(s)


PHASES: tuple[Phase, ...] = (
    Phase("settle", _one, _zero, "open", ik=False),
    Phase("descend", _falling, _zero, "open", ik=False),
    Phase("close", _zero, _zero, "approach", ik=True),
    Phase("squeeze", _zero, _zero, "squeeze", ik=True),
    Phase("lift", _zero, min_jerk, "hold", ik=True),
    Phase("hold", _zero, _one, "hold", ik=True),
)


def add_contact_sensors(spec: mujoco.MjSpec, fingers: Sequence[str]) -> None:
    """MuJoCo contact sensors the monitor reads (a batch exposes sensordata, not the contact
    list): per finger (its proximal subtree) and for the palm, the normal forces of its contacts
    with the object; the object's deepest contact; and the deepest contact of all."""
    xbody, body = mujoco.mjtObj.mjOBJ_XBODY, mujoco.mjtObj.mjOBJ_BODY
    for f in fingers:
        spec.add_sensor(name=f"contact_{f}", type=mujoco.mjtSensor.mjSENS_CONTACT, objtype=xbody,
                        objname=f"{f}_proximal", reftype=body, refname=OBJECT_BODY,
                        intprm=[_FOUND | _FORCE | _NORMAL, _MAXFORCE, CONTACT_SLOTS])
    spec.add_sensor(name="contact_palm", type=mujoco.mjtSensor.mjSENS_CONTACT, objtype=body, objname="palm",
                    reftype=body, refname=OBJECT_BODY, intprm=[_FOUND | _FORCE | _NORMAL, _MAXFORCE, CONTACT_SLOTS])
    spec.add_sensor(name="object_deepest", type=mujoco.mjtSensor.mjSENS_CONTACT, objtype=body, objname=OBJECT_BODY,
                    intprm=[_FOUND | _DIST, _MINDIST, 1])
    spec.add_sensor(name="any_deepest", type=mujoco.mjtSensor.mjSENS_CONTACT, intprm=[_FOUND | _DIST, _MINDIST, 1])


# -- one variant -----------------------------------------------------------------------------------
def perceive(obj: GraspObject, p: Any, seed: int) -> tuple[GraspObject, tuple[float, float, float]]:
    """The object as the planner is told it, and the error (dx [m], dy [m], dyaw [rad]): the
    scenario's fixed errors plus Gaussian noise drawn from its seed (its own stream)."""
    dx, dy = p.position_error
    dyaw = p.yaw_error
    sxy, syaw = p.noise
    if sxy > 0 or syaw > 0:
        rng = np.random.default_rng((seed, 0x9E3779B9))
        nx, ny, nyaw = rng.normal(0.0, 1.0, 3)
        dx, dy, dyaw = dx + sxy * nx, dy + sxy * ny, dyaw + syaw * nyaw
    told = dataclasses.replace(obj, position=(obj.position[0] + dx, obj.position[1] + dy))
    return told, (float(dx), float(dy), float(dyaw))



_PLANS: dict[tuple, GraspPlan] = {}  # plans by what they depend on (GraspPlan is frozen)


class GraspVariant:
    """One grasp scenario, planned and scheduled; validated here (exit 2 on bad input).

    Attributes:
        sim: the compiled scene (planning, frames, names; the physics runs in a batch).
        plan: the grasp plan.
        schedule: per phase, the palm targets (T, 3) [m] and the active fingertips' targets
            (T, A, 2) [m], one row per control tick.
    """

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        self.config = cfg = scenario.config
        assert isinstance(cfg, GraspConfig)
        o = cfg.object
        try:
            self.obj = GraspObject(o.shape, tuple(o.size), o.mass, o.friction, (o.position[0], o.position[1]))
            self.perceived, self.perception_error = perceive(self.obj, cfg.perception, scenario.seed)
        except ScenarioError as exc:
            raise ScenarioError(f"{scenario.path}: [object] {exc}") from exc
        spec = load_spec(scenario.model)
        # the physics has the true object; the planner's frame is the perceived one, its axes
        # aligned: relative to it the true object is turned by minus the perceived yaw
        self.true_obj = dataclasses.replace(self.obj, yaw=-self.perception_error[2]) if self.perception_error[2] else self.obj
        insert_object(spec, self.true_obj)
        add_contact_sensors(spec, [j.name[: -len("_mcp")] for j in spec.joints if j.name.endswith("_mcp")])
        timestep = cfg.scenario.timestep or None
        self.sim = Simulation(scenario.model, spec=spec, timestep=timestep)
        model = self.sim.model
        self._check_on_table()
        g = cfg.grasp
        self.active = list(g.fingers)
        # The plan depends on the hand, the object's geometry and pose and the grasp table, not on
        # its mass, friction or the seed: a sweep over those plans once.
        key = (str(scenario.model), float(self.sim.timestep), self.perceived.shape, self.perceived.size, self.perceived.position,
               tuple(self.active), g.grip_force, g.clearance, tuple(g.gap), g.palm_offset, g.contact_angle_max)
        plan = _PLANS.get(key)
        if plan is None:
            plan = plan_grasp(self.sim, self.perceived, self.active, g.grip_force, g.clearance, (g.gap[0], g.gap[1]),
                              g.palm_offset, g.contact_angle_max, str(scenario.path))
            if len(_PLANS) >= 256:
                _PLANS.pop(next(iter(_PLANS)))
            _PLANS[key] = plan
        self.plan: GraspPlan = plan
        self.active_idx = np.array([self.sim.finger_names.index(f) for f in self.active])
        self._arc = {f: arc_lengths(fp.approach) for f, fp in self.plan.fingers.items()}
        self.motion = m = cfg.motion
        self.steps_per_tick = max(1, round(1.0 / (m.control_rate * self.sim.timestep)))
        self.ticks_per_frame = max(1, round(m.control_rate / cfg.recording.rate))
        self.durations = {p.name: float(getattr(m, p.name)) for p in PHASES}  # the phases' names are [motion]'s keys
        self.open = np.array([open_pose(f) for f in self.sim.fingers])  # (F, 2) [rad]
        self.object_body = model.body(OBJECT_BODY).id
        self.object_geom = model.geom(OBJECT_BODY).id
        self.palm_body = model.body("palm").id
        palm_joint = int(model.body_jntadr[self.palm_body])
        if palm_joint < 0 or model.jnt_type[palm_joint] != mujoco.mjtJoint.mjJNT_FREE:
            raise ScenarioError(f"{scenario.model}: the palm must be a free body (welded to the mocap target)")
        self._palm_qadr = int(model.jnt_qposadr[palm_joint])
        self.schedule = self.phase_paths()
        self._check_start_clear()
        # the start state, as MuJoCo's state vector (a run starts there, alone or in a batch)
        self.reset_to_start()
        self.start = np.empty(mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_INTEGRATION))
        mujoco.mj_getState(model, self.sim.data, self.start, mujoco.mjtState.mjSTATE_INTEGRATION)
        ik = cfg.ik
        self.ik_key = (ik.solver, float(ik.tolerance), ik.error, int(ik.max_iterations))
        self.row_seeds = [(scenario.seed, int(k)) for k in self.active_idx]
        self.closed_loop = cfg.grasp.loop == "closed"
        self.planned_force = np.array([self.plan.fingers[f].force for f in self.active])  # (A,) [N]

    # -- trajectories -------------------------------------------------------------------------
    def _fingers(self, kind: str, s: np.ndarray) -> np.ndarray:
        """(T, A, 2) desired fingertips of the active fingers in their planes at phase fractions s (T,)."""
        out = np.empty((len(s), len(self.active), 2))
        for a, f in enumerate(self.active):
            fp = self.plan.fingers[f]
            if kind == "open":
                out[:, a] = fp.approach[0]
            elif kind == "approach":
                out[:, a] = along(fp.approach, self._arc[f], min_jerk(s))
            elif kind == "squeeze":
                out[:, a] = fp.approach[-1] + min_jerk(s)[:, None] * (fp.squeeze - fp.approach[-1])
            else:
                out[:, a] = fp.squeeze
        return out

    def _palm(self, phase: Phase, s: np.ndarray) -> np.ndarray:
        """(T, 3) palm target [m] at phase fractions s (T,)."""
        up = np.array([0.0, 0.0, self.motion.approach_height])
        lift = np.array([0.0, 0.0, self.motion.lift_height])
        return self.plan.palm + phase.above(s)[:, None] * up + phase.lifted(s)[:, None] * lift

    def phase_paths(self) -> list[tuple[Phase, np.ndarray, np.ndarray]]:
        """Each phase with its palm targets (T, 3) [m] and the active fingertips' targets (T, A, 2)
        [m], one row per control tick: the feed-forward plan the control loop follows."""
        out = []
        tick = self.steps_per_tick * self.sim.timestep
        for phase in PHASES:
            duration = self.durations[phase.name]
            n_ticks = max(1, round(duration / tick)) if duration > 0 else 0
            s = np.arange(1, n_ticks + 1) / max(n_ticks, 1)
            out.append((phase, self._palm(phase, s), self._fingers(phase.fingers, s)))
        return out

    @property
    def n_ticks(self) -> int:
        return sum(len(palm) for _, palm, _ in self.schedule)

    def total(self) -> float:
        return float(sum(self.durations.values()))  # progress in simulated seconds

    # -- start state and checks ---------------------------------------------------------------
    def reset_to_start(self) -> None:
        """Put ``sim.data`` where a run starts: at rest, the palm at its first target, the fingers
        open and commanded there. (From the model's straight fingers a step to the open pose
        would be a transient the coupling lags behind, and no part of the task.)"""
        sim, d = self.sim, self.sim.data
        mujoco.mj_resetData(sim.model, d)
        d.mocap_pos[0] = self._palm(PHASES[0], np.zeros(1))[0]
        d.qpos[self._palm_qadr : self._palm_qadr + 3] = d.mocap_pos[0]
        sim.set_pose(self.open)
        sim.command(self.open)
        mujoco.mj_forward(sim.model, d)

    def _check_on_table(self) -> None:
        """Refuse an object that would not rest wholly on the scene's table."""
        model, source = self.sim.model, self.scenario.path
        try:
            table = model.geom(TABLE_GEOM)
        except KeyError:
            raise ScenarioError(f"{source}: the scene {self.scenario.model} has no geom {TABLE_GEOM!r} for the object "
                                "to rest on") from None
        if table.type[0] != mujoco.mjtGeom.mjGEOM_BOX:
            raise ScenarioError(f"{source}: the scene's {TABLE_GEOM!r} must be a box")
        centre, half = self.sim.data.geom_xpos[table.id], table.size
        if abs(centre[2] + half[2]) > 1e-9:
            raise ScenarioError(f"{source}: the scene's table top must be at z = 0 (objects rest there), "
                                f"it is at {centre[2] + half[2]:g} m")
        problem = check_on_table(self.true_obj, centre[:2], half[:2])
        if problem:
            raise ScenarioError(f"{source}: [object] {problem}")

    def _check_start_clear(self) -> None:
        """Refuse an object that the hand's start pose (palm above the grasp, fingers open) already
        penetrates: the run would start inside it."""
        self.reset_to_start()
        model, d = self.sim.model, self.sim.data
        table = model.geom(TABLE_GEOM).id
        for i in range(d.ncon):
            c = d.contact[i]
            g1, g2 = int(c.geom[0]), int(c.geom[1])
            if self.object_geom not in (g1, g2) or table in (g1, g2) or c.dist >= 0:
                continue
            other = g2 if g1 == self.object_geom else g1
            body = model.body(int(model.geom_bodyid[other])).name
            raise ScenarioError(
                f"{self.scenario.path}: [object] at position {list(self.obj.position)} m overlaps the hand's start pose "
                f"({body} is {-c.dist * 1e3:.1f} mm inside it); move the object, or raise [motion] approach_height")

    # -- the summary --------------------------------------------------------------------------
    def describe(self) -> dict[str, Any]:
        """The object and the plan, for the summary."""
        o = self.obj
        dx, dy, dyaw = self.perception_error
        return {
            "object": {"shape": o.shape, "size_m": list(o.size), "mass_kg": o.mass, "friction": o.friction,
                       "position_m": list(o.position),
                       "perceived": {"position_m": list(self.perceived.position), "yaw_rad": dyaw,
                                     "error": {"dx_m": dx, "dy_m": dy, "yaw_rad": dyaw}}},
            "plan": {
                "palm_m": self.plan.palm.tolist(),
                "contact_angle_rad": self.plan.contact_angle,
                "joint_margin_rad": self.plan.margin,
                "fingers": {f: {"contact_world_m": fp.contact_world.tolist(), "squeeze_target_m": fp.squeeze.tolist(),
                                "theta_squeeze_rad": fp.theta_squeeze.tolist(), "approach": fp.path_kind,
                                "planned_force_N": fp.force}
                            for f, fp in self.plan.fingers.items()},
            },
        }

    def batch_key(self) -> tuple:
        """Variants with equal keys can share a batch: the same MjData layout, timestep and tick,
        and the same IK settings (one solver serves them all)."""
        m = self.sim.model
        sizes = (m.nq, m.nv, m.nu, m.na, m.nbody, m.njnt, m.ngeom, m.nsite, m.nmocap, m.nsensordata, m.neq, m.ntendon,
                 m.nuserdata, m.narena, m.nbuffer)
        return sizes, float(m.opt.timestep), self.steps_per_tick, self.ik_key, tuple(self.sim.finger_names)


# -- metrics per simulation ------------------------------------------------------------------------
class GraspMonitor:
    """The grasp metrics of every simulation of a batch. Each tick stores the raw ``(nsim, ...)``
    state it needs (a few array copies); ``finish`` reduces the whole run at once, per simulation.

    Args:
        variants: the batch's variants.
        phase: (T, nsim) each tick's phase index (-1: the simulation's schedule has ended).
    """

    def __init__(self, variants: Sequence[GraspVariant], phase: np.ndarray) -> None:
        n, nf = len(variants), len(variants[0].sim.finger_names)
        t = phase.shape[0]
        self.variants = variants
        self.phase = phase
        self.obj = np.full((t, n, 3), np.nan)  # object and palm positions [m]
        self.palm = np.full((t, n, 3), np.nan)
        self.obj_quat = np.full((t, n, 4), np.nan)
        self.palm_quat = np.full((t, n, 4), np.nan)
        self.dip_error = np.full((t, n, nf), np.nan)  # |DIP - λ PIP| [rad]
        self.deep = np.zeros((t, n))  # the object's deepest contact [m]
        self.touching = np.zeros((t, n), dtype=bool)  # the hand touches the object
        self.forces = np.zeros((t, n, nf + 1))  # each finger's and the palm's normal force on it [N]
        self.unconverged = np.zeros(n, dtype=int)
        self.contacts: list[list[dict[str, Any]]] = [[] for _ in range(n)]  # at the end of the hold
        self.start_pos = np.zeros((n, 3))
        self.start_quat = np.zeros((n, 4))

    def start(self, obj_pos: np.ndarray, obj_quat: np.ndarray) -> None:
        self.start_pos[:] = obj_pos
        self.start_quat[:] = obj_quat

    def record(self, k: int, ids: Any, obj: np.ndarray, palm: np.ndarray, obj_quat: np.ndarray, palm_quat: np.ndarray,
               q: np.ndarray, lam: np.ndarray, deep: np.ndarray, touching: np.ndarray, forces: np.ndarray) -> None:
        """Tick k of the simulations ``ids`` (a slice or indices): object and palm positions
        (k, 3) and orientations (k, 4), joint angles (k, F, 3), couplings (F,), the object's
        deepest contact (k,) [m], whether the hand touches it (k,), the fingers' and the palm's
        normal forces on it (k, F + 1) [N]."""
        self.obj[k, ids] = obj
        self.palm[k, ids] = palm
        self.obj_quat[k, ids] = obj_quat
        self.palm_quat[k, ids] = palm_quat
        self.dip_error[k, ids] = np.abs(q[:, :, 2] - lam * q[:, :, 1])
        self.deep[k, ids] = deep
        self.touching[k, ids] = touching
        self.forces[k, ids] = forces

    def finish(self) -> None:
        """Reduce the stored ticks to each simulation's metrics."""
        t, n = self.phase.shape
        rel = self.obj - self.palm  # (T, n, 3) the object relative to the palm
        rel_q = quat_relative(self.palm_quat.reshape(-1, 4), self.obj_quat.reshape(-1, 4)).reshape(t, n, 4)
        ticks = np.arange(t)[:, None]

        def first_and_last(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            has = np.asarray(mask.any(axis=0))
            first = np.where(has, mask.argmax(axis=0), 0)
            last = np.where(has, t - 1 - mask[::-1].argmax(axis=0), 0)
            return has, first, last

        cols = np.arange(n)
        recorded = ~np.isnan(self.obj[..., 0])  # (T, n): the tick ran (not after a divergence)
        lift, hold = (self.phase == _LIFT) & recorded, (self.phase == _HOLD) & recorded
        has_lift, lift0, lift1 = first_and_last(lift)
        self.lift_ref = np.where(has_lift[:, None], rel[lift0, cols], np.nan)
        self.lift_end = np.where(has_lift[:, None], rel[lift1, cols], np.nan)
        has_squeeze, _, squeeze1 = first_and_last((self.phase == _SQUEEZE) & recorded)
        self.force_squeezed = np.where(has_squeeze[:, None], self.forces[squeeze1, cols], np.nan)  # (n, F + 1)
        self.force_lifted = np.where(has_lift[:, None], self.forces[lift1, cols], np.nan)
        has_hold, hold0, hold1 = first_and_last(hold)
        self.force_held = np.where(has_hold[:, None], self.forces[hold1, cols], np.nan)
        ref, ref_q = rel[hold0, cols], rel_q[hold0, cols]  # (n, 3), (n, 4) at the hold's first tick
        with np.errstate(invalid="ignore"):
            drift = np.nan_to_num(np.linalg.norm(rel - ref, axis=2))
        turn = quat_angle(rel_q.reshape(-1, 4), np.broadcast_to(ref_q, (t, n, 4)).reshape(-1, 4)).reshape(t, n)
        self.slip = np.where(has_hold, np.where(hold, drift, 0.0).max(axis=0), 0.0)
        self.rotation = np.where(has_hold, np.where(hold, turn, 0.0).max(axis=0), 0.0)
        self.deepest = self.deep.max(axis=0)
        self.coupling = np.where(np.isnan(self.dip_error), 0.0, self.dip_error).max(axis=0)
        # before the hand first touches it the object should not move
        touched, first_touch, _ = first_and_last(self.touching)
        before = ticks < np.where(touched, first_touch, t)[None, :]
        moved = np.linalg.norm(self.obj - self.start_pos, axis=2)
        turned = quat_angle(self.obj_quat.reshape(-1, 4),
                            np.broadcast_to(self.start_quat, (t, n, 4)).reshape(-1, 4)).reshape(t, n)
        self.moved_before = np.where(before & recorded, moved, 0.0).max(axis=0)
        self.turned_before = np.where(before & recorded, turned, 0.0).max(axis=0)
        self.z0 = self.start_pos[:, 2]

    def record_contacts(self, i: int, model: mujoco.MjModel, data: mujoco.MjData, finger_of_body: dict[int, str]) -> None:
        """The hand's contacts with the object in simulation i's whole state (the end of its hold)."""
        v = self.variants[i]
        obj = v.object_geom
        f6 = np.zeros(6)
        out = []
        for k in range(data.ncon):
            c = data.contact[k]
            g1, g2 = int(c.geom[0]), int(c.geom[1])
            if obj not in (g1, g2):
                continue
            other = g2 if g1 == obj else g1
            body = int(model.geom_bodyid[other])
            if body not in finger_of_body:
                continue  # the table, say: not the hand
            mujoco.mj_contactForce(model, data, k, f6)
            normal = c.frame[:3] * (1.0 if g1 == obj else -1.0)  # the frame's normal points from geom1 to geom2
            out.append({"finger": finger_of_body[body], "link": model.body(body).name, "force_n": float(f6[0]),
                        "normal": normal.tolist()})
        self.contacts[i] = out

    def metrics(self, i: int, obj_z: float) -> dict[str, Any]:
        v = self.variants[i]
        lift_slip = float(np.linalg.norm(self.lift_end[i] - self.lift_ref[i])) if not np.isnan(self.lift_end[i, 0]) else None
        links: dict[str, int] = {}
        for c in self.contacts[i]:
            links[c["link"]] = links.get(c["link"], 0) + 1
        return {
            "lift_m": float(obj_z - self.z0[i]),
            "slip_during_hold_m": float(self.slip[i]),
            "rotation_during_hold_rad": float(self.rotation[i]),
            "before_contact": {"displacement_m": float(self.moved_before[i]), "rotation_rad": float(self.turned_before[i])},
            "contacts": self.contacts[i],
            "normal_force_n": {when: {n: float(f) for n, f in zip([*v.sim.finger_names, "palm"], forces[i]) if f > 0}
                               for when, forces in (("end_of_squeeze", self.force_squeezed),
                                                    ("end_of_lift", self.force_lifted),
                                                    ("end_of_hold", self.force_held))},
            "contacts_per_link": links,
            "slip_during_lift_m": lift_slip,
            "max_penetration_m": float(self.deepest[i]),
            "coupling_max_error_rad": {n: float(e) for n, e in zip(v.sim.finger_names, self.coupling[i])},
            "ik_unconverged": int(self.unconverged[i]),
        }

    def verdict(self, i: int, metrics: dict[str, Any]) -> list[str]:
        """The reasons simulation i failed its success criteria (none: ok)."""
        v = self.variants[i]
        succ, lift, slip, deepest = v.config.success, metrics["lift_m"], metrics["slip_during_hold_m"], metrics[
            "max_penetration_m"]
        reasons = []
        if lift < succ.min_lift:
            weight = v.obj.mass * float(np.linalg.norm(v.sim.model.opt.gravity))
            normal = sum(fp.force for fp in v.plan.fingers.values())
            grip = v.obj.friction * normal
            hint = (f"; the grip's friction, μ {v.obj.friction:g} × {normal:.1f} N of planned normal force = "
                    f"{grip:.1f} N, is below the object's weight, {weight:.1f} N: raise [grasp] grip_force or the "
                    "friction, or lower [object] mass" if grip < weight else "")
            reasons.append(f"object rose {lift * 1e3:.1f} mm, less than min_lift = {succ.min_lift * 1e3:.0f} mm "
                           f"(it slipped out of the hand{hint})")
        if v.durations["hold"] > 0 and slip > succ.max_slip:
            reasons.append(f"object slipped {slip * 1e3:.1f} mm relative to the palm during the hold "
                           f"(allowed {succ.max_slip * 1e3:.1f} mm)")
        tests = metrics.get("perturbation") or {}
        ev = v.config.evaluation
        for name, r in tests.items():
            if "pass" in r and not r["pass"]:
                why = [] if r["contact"] else ["lost contact with the hand"]
                if r["displacement_m"] > ev.max_displacement:
                    why.append(f"moved {r['displacement_m'] * 1e3:.1f} mm (allowed {ev.max_displacement * 1e3:.0f})")
                if r["rotation_rad"] > ev.max_rotation:
                    why.append(f"turned {np.degrees(r['rotation_rad']):.1f}° (allowed {np.degrees(ev.max_rotation):.0f}°)")
                reasons.append(f"perturbation {name}: pushed with {ev.perturbation_g:g} × its weight for {ev.duration:g} s "
                               f"the object {', '.join(why)} relative to the palm")
        turn = metrics["rotation_during_hold_rad"]
        if v.durations["hold"] > 0 and turn > succ.max_rotation:
            reasons.append(f"object turned {np.degrees(turn):.1f}° relative to the palm during the hold "
                           f"(allowed {np.degrees(succ.max_rotation):.1f}°, max_rotation = {succ.max_rotation:.4g} rad)")
        if deepest > succ.max_penetration:
            reasons.append(f"a contact penetrated {deepest * 1e3:.2f} mm (allowed {succ.max_penetration * 1e3:.1f} mm)")
        return reasons


_PHASE_INDEX = {p.name: k for k, p in enumerate(PHASES)}
_CLOSE = _PHASE_INDEX["close"]  # the first phase whose ticks run the IK
_SQUEEZE, _LIFT, _HOLD = _PHASE_INDEX["squeeze"], _PHASE_INDEX["lift"], _PHASE_INDEX["hold"]


@dataclass
class GraspOutcome:
    """One simulation's result: its verdict, metrics and phases (``targets`` in the summary)."""

    ok: bool
    reasons: list[str]
    metrics: dict[str, Any]
    phases: list[dict[str, Any]]
    sim_s: float
    failed: bool = False  # the physics diverged (a reason says where)


# -- the batch -----------------------------------------------------------------------------------
@dataclass
class _Frames:
    """Raw per-frame state of the recorded simulation, turned into entities at each flush."""

    keys: tuple[str, ...] = ("t", "q", "tips", "desired", "base_pos", "base_mat", "forces", "z")
    buf: dict[str, list] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.buf = {k: [] for k in self.keys}


class GraspBatch:
    """Variants stepped together: one controller, one monitor, ``(nsim, ...)`` arrays.

    Args:
        variants: variants with equal ``batch_key()``.
        threads: MuJoCo's threads across simulations (0: all cores).
        keep_inputs: keep each tick's mocap and control inputs (for the benchmarks' bare replays).
    """

    def __init__(self, variants: Sequence[GraspVariant], threads: int = 1, keep_inputs: bool = False) -> None:
        if not variants:
            raise ValueError("a batch needs at least one variant")
        keys = {v.batch_key() for v in variants}
        if len(keys) != 1:
            raise ValueError("variants of one batch must share their model layout, timestep, tick and IK settings")
        self.variants = list(variants)
        v0 = variants[0]
        n = self.nsim = len(variants)
        models = [v.sim.model for v in variants]
        self.threads = threads
        self.batch = mujoco.batch.Batch(models[0], n, threads, persistent=True)
        if any(m is not models[0] for m in models[1:]):
            self.batch.set_models(models)
        self.steps_per_tick = v0.steps_per_tick
        self.timestep = float(models[0].opt.timestep)
        self.keep_inputs = keep_inputs

        sim0 = v0.sim
        self.couplings = sim0.couplings
        # rows of the one IK: every simulation's active fingers, each seeded by its variant
        self.row_sim = np.concatenate([np.full(len(v.active), i) for i, v in enumerate(variants)])
        self.row_finger = np.concatenate([v.active_idx for v in variants])
        act = sim0._act  # (F, 2) actuators of each finger's MCP and PIP (one layout for all)
        self.row_act = act[self.row_finger]  # (R, 2)
        kind, tol, error, max_iter = v0.ik_key
        self.solver = make_solver(kind, [v.sim.fingers[k] for v in variants for k in v.active_idx], tolerance=tol,
                                  error=error, max_iterations=max_iter, row_seeds=[s for v in variants for s in v.row_seeds])
        # Part of planning: the solver starts on the open pose, the first tick's targets (for the
        # neural IK a cold start of ~100 iterations), so that the control loop starts warm.
        open_targets = np.concatenate([v.schedule[0][2][0] for v in variants])
        if isinstance(self.solver, NeuralIK):
            self.solver.track(open_targets, max_iterations=2000)
        else:
            self.solver.track(open_targets)
        self._build_schedule()
        self.monitor = GraspMonitor(variants, self.phase)
        # the closed loop's state per IK row: where its finger stopped on touching, and the offset
        # along the sensed normal that holds its planned force
        self.row_closed = np.concatenate([np.full(len(v.active), v.closed_loop) for v in variants])
        self.row_force = np.concatenate([v.planned_force for v in variants])
        self.row_stopped = np.zeros(len(self.row_sim), dtype=bool)
        self.row_stop = np.zeros((len(self.row_sim), 2))
        self.row_offset = np.zeros((len(self.row_sim), 2))
        self.ik_ticks: list[float] = []  # wall time of each tick's IK [s] (0 where none ran)
        self.ik_moving: list[bool] = []
        self.inputs: list[tuple[np.ndarray, np.ndarray]] = []

    def _build_schedule(self) -> None:
        """Per tick and simulation: palm target, phase, and (per IK row) fingertip target."""
        n, rows = self.nsim, len(self.row_sim)
        self.n_ticks = np.array([v.n_ticks for v in self.variants])
        t_max = int(self.n_ticks.max())
        self.palm = np.empty((t_max, n, 3))
        self.phase: np.ndarray = np.full((t_max, n), -1)
        self.last = np.zeros((t_max, n), dtype=bool)  # the tick ends its phase
        self.targets = np.empty((t_max, rows, 2))
        start = 0
        for i, v in enumerate(self.variants):
            r = slice(start, start + len(v.active))
            start = r.stop
            k = 0
            for phase, palm, desired in v.schedule:
                t = len(palm)
                if not t:
                    continue
                self.palm[k : k + t, i] = palm
                self.phase[k : k + t, i] = _PHASE_INDEX[phase.name]
                self.last[k + t - 1, i] = True
                # outside the IK phases the rows hold the open pose's targets (they learned them in setup)
                self.targets[k : k + t, r] = desired if phase.ik else v.schedule[0][2][0]
                k += t
            self.palm[k:, i] = self.palm[k - 1, i]
            self.targets[k:, r] = self.targets[k - 1, r]
        ik_phase = np.isin(self.phase, [_PHASE_INDEX[p.name] for p in PHASES if p.ik])
        prev = np.concatenate([np.full((1, rows, 2), np.nan), self.targets[:-1]])
        changed = np.zeros((t_max, n), dtype=bool)
        np.logical_or.at(changed.T, self.row_sim, (self.targets != prev).any(axis=2).T)
        first_ik = ik_phase & ~np.concatenate([np.zeros((1, n), dtype=bool), ik_phase[:-1]])
        self.moving = ik_phase & (changed | first_ik)  # (T, n): this tick's IK targets moved

    def _reset(self) -> None:
        b = self.batch
        b.reset(stage=mujoco.mjtStage.mjSTAGE_NONE)
        spec = mujoco.mjtState.mjSTATE_INTEGRATION
        for i, v in enumerate(self.variants):  # each simulation from its variant's start state
            d = b.get_data(i)
            mujoco.mj_setState(v.sim.model, d, v.start, spec)
            for name in ("qpos", "qvel", "act", "ctrl", "mocap_pos", "mocap_quat", "qacc_warmstart", "time"):
                b.bind(name)[i] = getattr(d, name)
        b.forward()

    def run(self, check: Callable[[], None] = lambda: None, recorder: Recorder | None = None,
            on_frame: Callable[[float], None] | None = None, timing: Any = None,
            progress: Callable[[float, str], None] | None = None,
            on_tick: Callable[[float], None] | None = None) -> list[GraspOutcome]:
        """Run every simulation to the end of its schedule.

        Args:
            check: called every tick; raises ``Interrupted`` to stop (the outcomes so far are
                then in ``self.partial``).
            recorder: record simulation 0 (a batch of one: ``handsim run``).
            on_frame: called at each recorded frame with the simulated time (the camera).
            timing: a ``Timing`` to add the IK and step wall times to.
            progress: called with simulation 0's time and phase at each recorded frame.
            on_tick: called every 10 ticks with the fraction of the ticks done (a sweep's progress).
        """
        b, mon, n = self.batch, self.monitor, self.nsim
        v0 = self.variants[0]
        self._reset()
        qpos, ctrl, mocap, tbind = b.bind("qpos"), b.bind("ctrl"), b.bind("mocap_pos"), b.bind("time")
        qvel, xpos, sens = b.bind("qvel"), b.bind("xpos"), b.bind("sensordata")
        ob, pb = v0.object_body, v0.palm_body
        xquat_all, xmat_all = b.bind("xquat"), b.bind("xmat")
        mon.start(xpos[:, ob].copy(), xquat_all[:, ob].copy())
        finger_of_body = {v0.sim.model.body(f"{n}_{part}").id: n for n in v0.sim.finger_names
                          for part in ("proximal", "middle", "distal")} | {pb: "palm"}
        qadr = v0.sim._qadr  # (F, 3)
        m0 = v0.sim.model
        contact_adr = np.array([m0.sensor(f"contact_{f}").adr[0] for f in [*v0.sim.finger_names, "palm"]])
        slot_normals = contact_adr[:, None] + 1 + _SLOT * np.arange(CONTACT_SLOTS)[None, :]  # (F+1, K) normal force of each slot
        obj_deep = m0.sensor("object_deepest").adr[0]
        any_deep = m0.sensor("any_deepest").adr[0]
        bound = np.array([v.sim.max_penetration for v in self.variants])
        bound_min = float(bound.min())
        live = np.ones(n, dtype=bool)
        failed: dict[int, str] = {}
        phases: list[list[dict[str, Any]]] = [[] for _ in range(n)]
        self.partial = (phases, failed)
        self._tick = 0
        t_expected = tbind.copy()
        frames = _Frames()
        if recorder is not None:
            self._style(recorder)
            recorder.on_flush(lambda: self._flush(recorder, frames))
        step_stage = mujoco.mjtStage.mjSTAGE_VEL  # positions and velocities current after each tick
        tick_s = self.steps_per_tick * self.timestep
        xquat, site_xpos, xmat = (b.bind(f) for f in ("xquat", "site_xpos", "xmat")) if recorder is not None else (xpos,) * 3
        everyone = np.arange(n)
        scratch = mujoco.MjData(m0)  # a simulation's whole MjData, read at the end of each phase
        all_live, shortest = True, int(self.n_ticks.min())
        half_step = 0.5 * self.timestep
        t_max = int(self.n_ticks.max())
        for k in range(t_max):
            check()
            self._tick = k
            if on_tick is not None and k % 10 == 0:
                on_tick(k / t_max)
            if not all_live or k >= shortest:
                live &= self.n_ticks > k
                all_live = bool(live.all())
            ids: Any = slice(None) if all_live else np.flatnonzero(live)  # a view when every simulation steps
            sims = everyone if all_live else ids
            if not len(sims):
                break
            phase_k = self.phase[k]
            if recorder is not None and (k == 0 or phase_k[0] != self.phase[k - 1, 0]):
                import rerun as rr

                recorder.log_at("/events", float(tbind[0]), rr.TextLog(f"phase {PHASES[phase_k[0]].name}"))
            mocap[ids, 0] = self.palm[k, ids]
            moving = self.moving[k] if all_live else self.moving[k] & live
            if self.row_closed.any() and k > 0:
                moving = moving | self._close_loop(k, sens, xpos, xmat_all, contact_adr, live)
            if moving.any():  # unchanged targets everywhere: the last solutions stand, no IK to run
                self._command(k, moving, ctrl, timing)
            elif phase_k[0] >= _CLOSE:
                self.ik_ticks.append(0.0)
                self.ik_moving.append(False)
            if self.keep_inputs:
                self.inputs.append((mocap[:, 0].copy(), ctrl.copy()))
            t0 = time.perf_counter()
            try:
                b.step(None if all_live else ids, nstep=self.steps_per_tick, stage=step_stage)
            except mujoco.batch.SimulationError as exc:
                for i in exc.ids:
                    failed[int(i)] = (f"physics diverged at t = {t_expected[i]:.4f}..{t_expected[i] + tick_s:.4f} s: "
                                      f"MuJoCo error ({b.error(int(i)).strip()})")
            if timing is not None:
                timing.step += time.perf_counter() - t0
            t_expected[ids] += tick_s
            # the physics' health, per simulation: MuJoCo resets a simulation whose acceleration
            # blows up (its clock restarts), NaN, or a contact deeper than the divergence bound
            # one cheap test of the whole batch first; per simulation only when it fails
            t_now, q_now, v_now, deep_now = tbind[ids], qpos[ids], qvel[ids], sens[ids, any_deep + 1]
            sound = (np.abs(t_now - t_expected[ids]).max() <= half_step and np.isfinite(q_now).all()
                     and np.isfinite(v_now).all() and -deep_now.min() <= bound_min)
            if failed or not sound:
                self._diagnose(sims, t_now - t_expected[ids], q_now, v_now, sens[ids, any_deep] > 0, -deep_now, bound[ids],
                               t_expected[ids], tick_s, failed)
                bad = [int(i) for i in sims if int(i) in failed and live[i]]
                for i in bad:
                    tbind[i] = t_expected[i]  # the clock the simulation reached
                    phases[i].append(self._phase_result(i, int(phase_k[i]), complete=False))
                live[bad] = False
                all_live = bool(live.all())
                ids = sims = np.flatnonzero(live)
                if recorder is not None and 0 in bad:
                    break
            q = qpos[ids][:, qadr]  # (k, F, 3)
            deep = np.where(sens[ids, obj_deep] > 0, -sens[ids, obj_deep + 1], 0.0)
            last_k = self.last[k, ids]
            sens_k = sens[ids]
            mon.record(k, ids, xpos[ids, ob], xpos[ids, pb], xquat_all[ids, ob], xquat_all[ids, pb], q, self.couplings,
                       deep, (sens_k[:, contact_adr] > 0).any(axis=1), sens_k[:, slot_normals].sum(axis=2))
            if last_k.any():
                for i in sims[last_k]:
                    phases[i].append(self._phase_result(int(i), int(phase_k[i]), complete=True))
                    self._warnings(int(i), PHASES[phase_k[i]].name, float(tbind[i]), scratch, failed)
                    if phase_k[i] == _HOLD:  # the scratch holds its whole state now: its contacts
                        mon.record_contacts(int(i), self.variants[int(i)].sim.model, scratch, finger_of_body)
                if failed.keys() & set(sims[last_k].tolist()):
                    bad = [int(i) for i in sims[last_k] if int(i) in failed]
                    live[bad] = False
                    all_live = bool(live.all())
                    if recorder is not None and 0 in bad:
                        break
            if recorder is not None and live[0] and (k % v0.ticks_per_frame == v0.ticks_per_frame - 1):
                t_log = time.perf_counter()
                t_now = float(tbind[0])
                self._frame(recorder, frames, k, t_now, sens[0, slot_normals].sum(axis=1), q[0], xpos[0], xquat[0],
                            site_xpos[0], xmat[0])
                if on_frame is not None:  # it renders the variant's sim.data: the batch's state, copied there
                    b.get_data(0, v0.sim.data)
                    on_frame(t_now)
                if progress is not None:
                    progress(t_now, PHASES[phase_k[0]].name)
                if timing is not None:
                    timing.log += time.perf_counter() - t_log
            if recorder is not None and self.last[k, 0]:
                recorder.maybe_flush()
        self.partial = (phases, failed)
        mon.finish()
        from handsim.tasks.evaluation import perturb

        tested = [i for i in range(n) if i not in failed and self.variants[i].config.evaluation.perturbation
                  and self.n_ticks[i] > 0]
        self.perturbation = perturb(self, tested, self.threads, check)
        return self._outcomes(phases, failed)

    def _warnings(self, i: int, phase: str, t: float, scratch: mujoco.MjData, failed: dict[int, str]) -> None:
        """MuJoCo's warnings of simulation i (a batch exposes them only in its whole MjData, read
        here at the end of each phase): any is a failure, as in a plain mj_step loop."""
        counts = self.batch.get_data(i, scratch).warning.number
        if counts.any() and i not in failed:
            names = ", ".join(mujoco.mjtWarning(w).name for w in np.flatnonzero(counts))
            failed[i] = f"physics diverged by t = {t:.4f} s (in the {phase} phase): MuJoCo warning {names}"

    def tick_targets(self, k: int) -> np.ndarray:
        """(R, 2) the IK rows' targets at tick k: the plan's, or where the closed loop has them."""
        if not self.row_closed.any():
            return self.targets[k]
        base = np.where(self.row_stopped[:, None], self.row_stop, self.targets[k])
        return base + self.row_offset

    def _close_loop(self, k: int, sens: np.ndarray, xpos: np.ndarray, xmat: np.ndarray, contact_adr: np.ndarray,
                    live: np.ndarray) -> np.ndarray:
        """The closed loop on the hand's contact sensors, for tick k: a finger that touches during
        the close stops there; in the squeeze and the lift its target moves along the sensed contact
        normal so that its normal force approaches the planned one. Returns the
        simulations whose targets changed."""
        rows = np.flatnonzero(self.row_closed & live[self.row_sim] & (self.phase[k, self.row_sim] >= _CLOSE))
        if not len(rows):
            return np.zeros(self.nsim, dtype=bool)
        sims, fingers = self.row_sim[rows], self.row_finger[rows]
        adr = contact_adr[fingers]  # the first slot of each row's finger sensor
        found = sens[sims, adr] > 0
        slots = adr[:, None] + _SLOT * np.arange(CONTACT_SLOTS)[None, :]
        force = sens[sims[:, None], slots + 1].sum(axis=1)  # (r,) the normal force [N]
        normal = sens[sims[:, None], adr[:, None] + 4 + np.arange(3)]  # (r, 3) slot 0's, from the finger into the object
        # touching in the close: stop where the finger is (its current target)
        new = found & ~self.row_stopped[rows] & (self.phase[k, sims] == _CLOSE)
        if new.any():
            r = rows[new]
            self.row_stop[r] = self.targets[k - 1, r]
            self.row_stopped[r] = True
        # in the squeeze and the lift, the planned force along the sensed normal, in the finger's
        # plane; in the hold the commands stand still (the held object comes to rest)
        regulate = found & ((self.phase[k, sims] == _SQUEEZE) | (self.phase[k, sims] == _LIFT))
        changed = new.copy()
        if regulate.any():
            r, sm, fg = rows[regulate], sims[regulate], fingers[regulate]
            v0 = self.variants[0]
            frames = v0.sim._rot_local[fg]  # (r, 3, 2) plane axes in the base body's frame
            r_body = xmat[sm, v0.sim._base[fg]].reshape(-1, 3, 3)
            axes = np.einsum("rij,rjk->rik", r_body, frames)  # (r, 3, 2) world-from-plane
            push = np.einsum("rik,ri->rk", axes, normal[regulate])  # the normal in the plane
            err = self.row_force[r] - force[regulate]  # [N] short of the plan: push further in
            err[np.abs(err) < FORCE_DEADBAND * self.row_force[r]] = 0.0  # close enough: no new IK
            step = np.clip(FORCE_GAIN * err, -STEP_MAX, STEP_MAX)
            self.row_offset[r] = np.clip(self.row_offset[r] + step[:, None] * push, -OFFSET_MAX, OFFSET_MAX)
            changed[regulate] = step != 0.0
        out = np.zeros(self.nsim, dtype=bool)
        out[sims[changed]] = True
        return out

    def _command(self, k: int, moving: np.ndarray, ctrl: np.ndarray, timing: Any) -> None:
        """Tick k's IK over every simulation's rows; the commands of the simulations whose
        targets moved. (A row whose target did not move stops at once, where it was.)"""
        t0 = time.perf_counter()
        res = self.solver.track(self.tick_targets(k))
        dt = time.perf_counter() - t0
        sel = moving[self.row_sim]
        rs = self.row_sim[sel]
        ctrl[rs, self.row_act[sel, 0]] = res.theta[sel, 0]
        ctrl[rs, self.row_act[sel, 1]] = res.theta[sel, 1]
        if not res.all_converged:
            np.add.at(self.monitor.unconverged, rs, ~res.converged[sel])
        if timing is not None:
            timing.ik += dt
        self.ik_ticks.append(dt)
        self.ik_moving.append(True)

    @staticmethod
    def _diagnose(sims: np.ndarray, clock_error: np.ndarray, q: np.ndarray, v: np.ndarray, touching: np.ndarray,
                  depth: np.ndarray, bound: np.ndarray, t_end: np.ndarray, tick_s: float, failed: dict[int, str]) -> None:
        """Why each of ``sims`` (k,) is unsound after a tick ending at ``t_end`` (k,) [s], if it is:
        MuJoCo reset it (its clock is off: a bad acceleration), NaN, or a contact deeper than the
        divergence bound. Adds the reasons to ``failed``."""
        reset = np.abs(clock_error) > 1e-6  # a reset restarts the clock: off by at least a step
        finite = np.isfinite(q).all(axis=1) & np.isfinite(v).all(axis=1)
        deep = np.where(touching, depth, 0.0)
        for j in np.flatnonzero(reset | ~finite | (deep > bound)):
            i = int(sims[j])
            if i in failed:
                continue
            when = f"t = {t_end[j] - tick_s:.4f}..{t_end[j]:.4f} s"
            if reset[j]:
                failed[i] = f"physics diverged at {when}: MuJoCo warning mjWARN_BADQACC (it reset the simulation)"
            elif not finite[j]:
                failed[i] = f"physics diverged at {when}: non-finite state"
            else:
                failed[i] = (f"physics diverged at {when}: a contact penetrates {deep[j] * 1e3:.1f} mm "
                             f"(bound {bound[j] * 1e3:.0f} mm)")

    def in_progress(self) -> list[list[dict[str, Any]]]:
        """After an interrupt: each simulation's phases so far, the one in progress marked incomplete."""
        phases, failed = self.partial
        k = min(self._tick, len(self.phase) - 1)
        for i, ph in enumerate(phases):
            if i not in failed and self.phase[k, i] >= 0 and not (ph and ph[-1]["phase"] == PHASES[self.phase[k, i]].name):
                ph.append(self._phase_result(i, int(self.phase[k, i]), complete=False))
        return phases

    def _phase_result(self, i: int, phase: int, complete: bool) -> dict[str, Any]:
        """A phase's entry of the summary's ``targets``: where it ended (or was stopped)."""
        b, v = self.batch, self.variants[i]
        xpos = b.bind("xpos")[i]
        return {"phase": PHASES[phase].name, "complete": complete, "t_end_s": float(b.bind("time")[i]),
                "object_m": xpos[v.object_body].tolist(), "palm_m": xpos[v.palm_body].tolist(),
                "palm_target_m": b.bind("mocap_pos")[i, 0].tolist()}

    def _outcomes(self, phases: list[list[dict[str, Any]]], failed: dict[int, str]) -> list[GraspOutcome]:
        out = []
        xpos, tbind = self.batch.bind("xpos"), self.batch.bind("time")
        for i, v in enumerate(self.variants):
            metrics = self.monitor.metrics(i, float(xpos[i, v.object_body, 2]))
            metrics["perturbation"] = getattr(self, "perturbation", {}).get(i)
            reasons = [failed[i]] if i in failed else self.monitor.verdict(i, metrics)
            out.append(GraspOutcome(not reasons, reasons, metrics, phases[i], float(tbind[i]), failed=i in failed))
        return out

    def final_data(self, i: int, data: mujoco.MjData) -> mujoco.MjData:
        """Simulation i's whole MjData at the end (contacts included), written into ``data``."""
        return self.batch.get_data(i, data)

    # -- the recording of simulation 0 --------------------------------------------------------
    def _style(self, rec: Recorder) -> None:
        import rerun as rr

        v = self.variants[0]
        sim, names = v.sim, v.sim.finger_names
        for name in names:
            rec.style(f"/world/actual/{name}/tip", rr.Points3D.from_fields(colors=[FINGER_COLOURS[name]], radii=[0.002]))
            rec.style(f"/world/desired/{name}/tip", rr.Points3D.from_fields(colors=[(240, 140, 20)], radii=[0.0025]))
            rec.style(f"/plots/contact/{name}", rr.SeriesLines(colors=[FINGER_COLOURS[name]], names=[name]))
        v.reset_to_start()  # the desired paths at the grasp pose, in the world
        origin0, rot = sim.plane_frames()
        shift = v.plan.palm - sim.data.xpos[v.palm_body]
        for f, fp in v.plan.fingers.items():
            k = names.index(f)
            pts = np.vstack([fp.approach, fp.squeeze[None]])
            world = origin0[k] + shift + pts @ rot[k].T
            rec.static(f"/world/desired/{f}/path", rr.LineStrips3D([world], colors=[(240, 140, 20)], radii=[0.0005]))
        self._trails: dict[str, list[np.ndarray]] = {f: [] for f in v.active}

    def _frame(self, rec: Recorder, frames: _Frames, k: int, t: float, forces: np.ndarray, q: np.ndarray,
               xpos: np.ndarray, xquat: np.ndarray, site_xpos: np.ndarray, xmat: np.ndarray) -> None:
        """Buffer one frame of simulation 0 (its arrays from the batch)."""
        v = self.variants[0]
        tips = site_xpos[v.sim._site]
        base = v.sim._base
        buf = frames.buf
        for key, value in (("t", t), ("q", q), ("tips", tips), ("desired", self.targets[k, : len(v.active)]),
                           ("base_pos", xpos[base]), ("base_mat", xmat[base]), ("forces", forces),
                           ("z", float(xpos[v.object_body, 2]))):
            buf[key].append(value)
        rec.frame_at(t, xpos, xquat)
        if self.phase[k, 0] != 0 and (k // v.ticks_per_frame) % 5 == 0:
            for a, f in enumerate(v.active):
                self._trails[f].append(tips[v.active_idx[a]].copy())

    def _flush(self, rec: Recorder, frames: _Frames) -> None:
        buf = frames.buf
        if not buf["t"]:
            return
        v = self.variants[0]
        sim, names = v.sim, v.sim.finger_names
        t = np.array(buf["t"])
        q = np.array(buf["q"])  # (T, F, 3)
        tips = np.array(buf["tips"])  # (T, F, 3)
        forces = np.array(buf["forces"])  # (T, F + 1): the fingers, then the palm
        origin, rot = sim.plane_frames_at(np.array(buf["base_pos"]), np.array(buf["base_mat"]))
        a_idx = v.active_idx
        desired = origin[:, a_idx] + np.einsum("taij,taj->tai", rot[:, a_idx], np.array(buf["desired"]))
        for k, name in enumerate(names):
            rec.send_points(f"/world/actual/{name}/tip", t, tips[:, k])
            rec.send_scalars(f"/plots/contact/{name}", t, forces[:, k])
            for j in range(3):
                rec.send_scalars(f"/plots/joints/{name}/theta{j + 1}", t, q[:, k, j])
        for a, f in enumerate(v.active):
            rec.send_points(f"/world/desired/{f}/tip", t, desired[:, a])
        rec.send_scalars("/plots/contact/palm", t, forces[:, -1])
        rec.send_scalars("/plots/contact/total", t, forces.sum(axis=1))
        rec.send_scalars("/plots/object/height", t, np.array(buf["z"]))
        for key in buf:
            buf[key] = []

    def finish_recording(self, rec: Recorder) -> None:
        import rerun as rr

        for f, trail in getattr(self, "_trails", {}).items():
            if trail:
                rec.static(f"/world/actual/{f}/path", rr.LineStrips3D([np.array(trail)], colors=[FINGER_COLOURS[f]],
                                                                      radii=[0.0005]))


# -- the task ``handsim run`` drives -------------------------------------------------------------
class GraspTask:
    """One grasp scenario as a run: a batch of one with its recording."""

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        self.variant = GraspVariant(scenario)
        self.sim = self.variant.sim
        self.batch = GraspBatch([self.variant], threads=1, keep_inputs=True)
        self.steps_per_tick = self.variant.steps_per_tick
        self.results: list[dict[str, Any]] = []
        self.metrics: dict[str, Any] = {}
        # what the tests read of a finished run (the last state is written into sim.data)
        v = self.variant
        self.obj, self._object_body, self._object_geom = v.obj, v.object_body, v.object_geom
        model = self.sim.model
        body_finger = {model.body(f"{n}_{p}").id: k for k, n in enumerate(self.sim.finger_names)
                       for p in ("proximal", "middle", "distal")}
        nf = len(self.sim.finger_names)
        self._geom_slot = np.array([body_finger.get(int(model.geom_bodyid[g]), nf + 1) for g in range(model.ngeom)])
        self._geom_slot[model.geom("palm_collision").id] = nf

    @property
    def inputs(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """(mocap_pos (3,), ctrl (nu,)) of every tick, for the benchmarks' bare replays."""
        return [(m[0], c[0]) for m, c in self.batch.inputs]

    def reset_to_start(self) -> None:
        self.variant.reset_to_start()

    def total(self) -> float:
        return self.variant.total()

    def blueprint(self) -> rrb.Blueprint:
        from handsim.recording import camera_eye, layout

        plots = [("contact normal force [N]", "/plots/contact"), ("object height [m]", "/plots/object"),
                 ("joint angles [rad]", "/plots/joints")]
        return layout("hand", plots, eye=camera_eye(self.sim, "opposition"))

    def summary_extra(self) -> dict[str, Any]:
        return {**self.variant.describe(), "metrics": self.metrics}

    def _ik_per_tick_us(self) -> dict[str, Any]:
        """Wall time of the IK per control tick [µs], over the ticks of the IK phases (close to
        hold), where a tick whose targets had not moved runs no IK (0), and over the ticks on
        which it ran."""
        t = 1e6 * np.array(self.batch.ik_ticks)
        ran = t[np.array(self.batch.ik_moving, dtype=bool)] if len(t) else t
        return {"ticks": int(len(t)), "mean_all_ticks": float(t.mean()) if len(t) else None,
                "ticks_ran": int(len(ran)), "mean_when_run": float(ran.mean()) if len(ran) else None,
                "median_when_run": float(np.median(ran)) if len(ran) else None,
                "max": float(t.max()) if len(t) else None}

    def execute(self, ctx: RunContext) -> tuple[bool, list[str]]:
        rec, batch = ctx.recorder, self.batch
        try:
            (outcome,) = batch.run(check=ctx.check, recorder=rec, on_frame=ctx.camera, timing=ctx.timing,
                                   progress=ctx.progress.update)
        except Interrupted:
            self.results = batch.in_progress()[0]
            self._finish(rec)
            raise
        self.results = outcome.phases
        self.metrics = {**outcome.metrics, "ik_per_tick_us": self._ik_per_tick_us()}
        self._finish(rec)
        if outcome.failed:
            from handsim.errors import SimulationError

            raise SimulationError(outcome.reasons[0])
        return outcome.ok, outcome.reasons

    def _finish(self, rec: Recorder) -> None:
        self.batch.finish_recording(rec)
        self.batch.final_data(0, self.sim.data)  # the whole final state, contacts included
