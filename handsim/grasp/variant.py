"""One grasp scenario made ready to simulate: the object and its sensors, the perceived pose,
the plan, the per-tick schedule; validated here."""

from __future__ import annotations

import dataclasses
from typing import Any

import mujoco
import numpy as np

from handsim.config.scenario import Scenario
from handsim.errors import ScenarioError
from handsim.grasp.evaluation import DIRECTIONS, SHAKES, TORQUES
from handsim.grasp.phases import PALM_ON, PALM_RISE, PHASES, WAIT_MAX, Phase, along, arc_lengths, min_jerk
from handsim.grasp.planner import GraspPlan, grasp_type, open_pose, plan_chosen
from handsim.grasp.plans import PlanCache
from handsim.objects.body import GraspObject, make_shape
from handsim.objects.scene import check_on_table, insert_object
from handsim.objects.shapes.mesh import MeshShape
from handsim.physics.batching import STATE
from handsim.physics.budget import MASS_RATIO, check_memory, check_steps, check_timestep, mass_range
from handsim.physics.names import OBJECT_BODY, TABLE_GEOM
from handsim.physics.sensors import ContactSensors, add_contact_sensors, palm_name
from handsim.physics.simulation import Simulation, load_spec
from handsim.tasks.schemas import GraspConfig, GraspTable
from ik.mjcf import finger_names

DEFAULT_GAP = tuple(GraspTable().gap)  # [grasp] gap unset


def perceive(obj: GraspObject, p: Any, seed: int) -> tuple[GraspObject, tuple[float, float, float]]:
    """The object as the planner is told it, and the error (dx [m], dy [m], dyaw [rad]): the
    scenario's fixed errors plus Gaussian noise drawn from its seed (its own stream); its mass
    told with ``mass_error``."""
    dx, dy = p.position_error
    dyaw = p.yaw_error
    sxy, syaw = p.noise
    if sxy > 0 or syaw > 0:
        rng = np.random.default_rng((seed, 0x9E3779B9))
        nx, ny, nyaw = rng.normal(0.0, 1.0, 3)
        dx, dy, dyaw = dx + sxy * nx, dy + sxy * ny, dyaw + syaw * nyaw
    told = dataclasses.replace(obj, position=(obj.position[0] + dx, obj.position[1] + dy),
                               mass=obj.mass * (1.0 + p.mass_error))
    return told, (float(dx), float(dy), float(dyaw))


# A mesh left alone on the table for REST_CHECK_S must have settled where it was put: moved less
# than the closed loop's RECENTRE_MIN (what it does not correct), turned less than the hold's
# default max_rotation, and be still at the end (a tessellated egg rocks onto its true low point
# and stops; pieces chattering on the table rock at up to 2 mm/s and 0.1 rad/s, measured on the
# banana, without going anywhere; an apple balanced on a bump was past 0.06 m/s in 0.5 s).
REST_CHECK_S = 0.5  # [s]
# Then it is left alone again, nudged: tilted by REST_NUDGE about a horizontal diagonal, its lowest
# point kept on the table. A rest is an equilibrium a nudge does not undo (a table is level to about
# a degree, and the hand's approach is never without a touch): a box or a bottle on its base comes
# back, a ball or a lying cylinder rolls a facet and stays as high; an object balanced on a rounded
# point (a pear whose base curves tighter than its centre of mass stands high, symmetric enough to
# stand unnudged) topples, its centre of mass falling more than REST_MOVE.
REST_NUDGE = 0.0175  # [rad], 1°
REST_MOVE, REST_TURN = 0.002, 0.0873  # [m], [rad]
REST_SPEED, REST_SPIN = 0.01, 0.5  # [m/s], [rad/s] at the end


class NotAtRest(ScenarioError):
    """A mesh that does not rest on the table where it was put down (``GraspVariant._check_rests``);
    ``what`` is what it did, without the scenario's path."""

    def __init__(self, message: str, what: str = "") -> None:
        super().__init__(message)
        self.what = what or message


def grasp_words(grasp: dict[str, Any]) -> str:
    """The grasp a summary's ``grasp`` says was chosen, in one line ("pinch from above with index,
    thumb; grip 1.13 N a pressing finger (from the load)")."""
    grip = f"{grasp['grip_force_n']:.2f} N a pressing finger" + (" (from the load)" if grasp.get("grip_from_load") else "")
    return (f"{grasp['type']} from {'the side' if grasp['approach'] == 'side' else 'above'} with "
            f"{', '.join(grasp['fingers'])}; grip {grip}")


def _check_hand_scene(spec: mujoco.MjSpec, scenario: Scenario) -> None:
    """A grasp needs a hand's scene: fingers, a palm welded to a mocap target, a table
    (``ScenarioError`` naming what the model lacks, and the scenes that have them)."""
    missing = []
    if not finger_names(spec):
        missing.append("no finger")
    try:
        palm_name(spec)
    except ValueError:
        missing.append("no palm (a body welded to a mocap target)")
    if spec.geom(TABLE_GEOM) is None:
        missing.append(f"no table (a geom named {TABLE_GEOM!r})")
    if missing:
        raise ScenarioError(f"{scenario.path}: [scenario] model {str(scenario.model)!r} has {', '.join(missing)}: kind "
                            "'grasp' needs a hand's grasp scene (models/hand/scene_grasp.xml, or scene_grasp_tendon.xml)")


class GraspVariant:
    """One grasp scenario, planned and scheduled; validated here (exit 2 on bad input).

    Args:
        scenario: a validated grasp scenario.
        plans: a cache of plans to share between variants (a sweep's); None plans afresh.

    Attributes:
        sim: the compiled scene (planning, frames, names; the physics runs in a batch).
        plan: the grasp plan.
        gap: the palm gap the planner searched ([grasp] gap, or the palm on the object for an
            enveloping ``type``) [m].
        schedule: per phase, the palm targets (T, 3) [m] and the active fingertips' targets
            (T, A, 2) [m], one row per control tick.
    """

    def __init__(self, scenario: Scenario, plans: PlanCache | None = None) -> None:
        self.rest_note: str | None = None
        try:
            self._build(scenario, plans)
        except NotAtRest as exc:
            cfg = scenario.config
            if cfg.object.rest != "auto" or cfg.object.friction <= 0.0:  # (without friction no pose rests)
                raise
            # rest = "auto": a mesh that does not rest as the file stands is put down as a person
            # would find it after letting go, in its most probable stable pose (said in the summary)
            stable = dataclasses.replace(cfg, object=dataclasses.replace(cfg.object, rest="stable"))
            try:
                self._build(dataclasses.replace(scenario, config=stable), plans)
            except NotAtRest as again:
                raise NotAtRest(f"{exc}; nor in its most probable stable pose: {again.what}") from None
            self.rest_note = f"did not rest as the file stands (+z up): {exc.what}"

    def _build(self, scenario: Scenario, plans: PlanCache | None) -> None:
        self.scenario = scenario
        self.config = cfg = scenario.config
        assert isinstance(cfg, GraspConfig)
        o = cfg.object
        try:
            mesh = (scenario.path.parent / o.mesh).resolve() if o.mesh else None
            shape = make_shape(o.shape, tuple(o.size), mesh, o.scale, "file" if o.rest == "auto" else o.rest, o.max_pieces,
                               cfg.success.max_penetration)  # auto: as the file stands, unless it does not rest so
            self.obj = GraspObject(shape, o.mass, o.friction, (o.position[0], o.position[1]), yaw=o.yaw)
            self.perceived, self.perception_error = perceive(self.obj, cfg.perception, scenario.seed)
        except ScenarioError as exc:
            raise ScenarioError(f"{scenario.path}: [object] {exc}") from exc
        spec = load_spec(scenario.model)
        _check_hand_scene(spec, scenario)
        # the physics has the true object; the planner's frame is the perceived one, its axes
        # aligned: relative to it the true object is turned by minus the perceived yaw
        self.true_obj = (dataclasses.replace(self.obj, yaw=self.obj.yaw - self.perception_error[2]) if self.perception_error[2]
                         else self.obj)
        insert_object(spec, self.true_obj)
        add_contact_sensors(spec, finger_names(spec))
        timestep = cfg.scenario.timestep or None
        self.sim = Simulation(scenario.model, spec=spec, timestep=timestep)
        model = self.sim.model
        self._check_on_table()
        self.active = self._active_fingers(cfg.grasp.fingers)
        self.motion = m = cfg.motion
        self.steps_per_tick = max(1, round(1.0 / (m.control_rate * self.sim.timestep)))
        self.ticks_per_frame = max(1, round(m.control_rate / cfg.recording.rate))
        self.durations = {p.name: float(getattr(m, p.name)) for p in PHASES}  # the phases' names are [motion]'s keys
        self._check_budget()
        g = cfg.grasp
        # what the grip must carry: the weight, the perturbation test's push on top of it and the
        # lift's peak acceleration (a min-jerk rise of h in T peaks at 10 h / (√3 T²))
        ev = cfg.evaluation
        accel = 10 * m.lift_height / (np.sqrt(3) * m.lift**2) if m.lift > 0 else 0.0
        # and the twist trials' torque, carried by friction at the contacts on either side: a
        # tangential load of torque / the object's half width across
        push = ev.perturbation_g if ev.perturbation else 0.0
        g_abs = float(np.linalg.norm(model.opt.gravity))
        twist = push * ev.torque_arm / max(min(self.perceived.footprint), 1e-3)
        told = self.perceived.mass  # the planner's: [perception] mass_error
        self.load = told * (g_abs * (1 + push + twist) + accel)  # [N]
        self.expected_load = told * (g_abs + accel)  # [N] what the lift itself brings: the weight, the acceleration
        self.toward = told * g_abs * push  # [N] the push towards the palm (gravity cancelled), on top of a cage's squeeze
        self.torque = self.toward * ev.torque_arm  # [N m] the twist trials' torque, resisted about every axis

        self.gap = self._gap(g, str(scenario.path))
        # type "auto" with the planner choosing the fingers and the palm's height (the default gap):
        # the palm on the object first, an enveloping grasp, then the fingertips (``plan_chosen``);
        # a scenario's own fingers or gap are kept

        def plan() -> GraspPlan:
            return plan_chosen(self.sim, self.perceived, self.active if g.fingers else None, g.approach, g.grip_force,
                               g.clearance, self.gap, g.palm_offset, g.contact_angle_max, str(scenario.path),
                               converge=g.abduction == "converge", load=self.load, kind=g.type, torque=self.torque,
                               toward=self.toward,
                               envelop_first=g.type == "auto" and not g.fingers and tuple(g.gap) == DEFAULT_GAP)

        # The plan depends on the hand, the object's geometry and pose and the grasp table (and, its
        # grip from the load, on the load and the friction), not on the seed: a sweep plans once.
        key = (str(scenario.model), float(self.sim.timestep), self.perceived.shape, self.perceived.position,
               tuple(g.fingers) or "chosen", g.approach, g.grip_force or (self.load, o.friction), g.clearance,
               self.gap, g.palm_offset, g.contact_angle_max, g.abduction, g.type, self.toward)
        self.plan: GraspPlan = plan() if plans is None else plans.get(key, plan)
        if self.plan.gap is not None:
            self.gap = self.plan.gap  # the palm on the object, chosen by the planner
        if not g.fingers:
            self.active = [f for f in self.sim.finger_names if f in self.plan.fingers]
        self.active_idx = np.array([self.sim.finger_names.index(f) for f in self.active])
        self._arc = {f: arc_lengths(fp.approach) for f, fp in self.plan.fingers.items()}
        self.sim.set_plane_angles(self.plan.plane_angles)
        _, rot = self.sim.plane_frames()  # the planes as the plan turned them
        self.open = np.array([self.plan.fingers[f.name].theta_open if f.name in self.plan.fingers else open_pose(f, r)
                              for f, r in zip(self.sim.fingers, rot)])  # (F, 2) [rad]
        self.object_body = model.body(OBJECT_BODY).id
        self.object_geoms = {int(g) for g in np.flatnonzero(model.geom_bodyid == self.object_body)}
        hand = self.sim.hand
        if hand.palm_body < 0:
            raise ScenarioError(f"{scenario.model}: the hand needs a palm: a free body welded to a mocap target")
        self.palm_body = hand.palm_body
        self._palm_qadr = hand.palm_qpos
        self._palm_mocap = hand.palm_mocap
        self.schedule = self.phase_paths()
        self._check_start_clear()
        if self.obj.shape.name == "mesh":
            self._check_rests()
        # the start state, as MuJoCo's state vector (a run starts there, alone or in a batch)
        self.reset_to_start()
        self.start = np.empty(mujoco.mj_stateSize(model, STATE))
        mujoco.mj_getState(model, self.sim.data, self.start, STATE)
        ik = cfg.ik
        self.ik_key = (ik.solver, float(ik.tolerance), ik.error, int(ik.max_iterations), int(cfg.motion.ik_iterations))
        self.row_seeds = [(scenario.seed, int(k)) for k in self.active_idx]
        self.closed_loop = cfg.grasp.loop == "closed"
        self.recentre = self.closed_loop and cfg.grasp.recentre
        self.planned_force = np.array([self.plan.fingers[f].force for f in self.active])  # (A,) [N]
        # (A, 2) each active finger's planned pressing direction (the inward normal) in its plane
        # (the planes at the model's palm pose: the plan frame, where the normal is Rᵀ n)
        turn = self.plan.approach.rotation
        inward = np.array([-((turn.T @ self.plan.fingers[f].normal_world) @ rot[k])
                           for f, k in zip(self.active, self.active_idx)])
        self.planned_inward = inward / np.linalg.norm(inward, axis=1, keepdims=True)

    @staticmethod
    def _gap(g: GraspTable, source: str) -> tuple[float, float]:
        """The palm gap the planner searches: ``[grasp] gap``, or for ``type = "enveloping"`` the palm
        on the object (0 to ``PALM_RISE``, the closed loop's palm rise, unless the gap is already
        within it); a gap within ``PALM_RISE`` is an enveloping grasp, refused for another type."""
        lo, hi = float(g.gap[0]), float(g.gap[1])
        if g.type == "enveloping":
            if lo > PALM_RISE:
                raise ScenarioError(f"{source}: [grasp] type = 'enveloping' puts the palm on the object (a gap of at most "
                                    f"{PALM_RISE * 1e3:g} mm), but [grasp] gap starts at {lo * 1e3:g} mm; lower it or "
                                    "choose another type")
            return (lo, hi) if hi <= PALM_RISE else PALM_ON
        if g.type != "auto" and hi <= PALM_RISE:
            raise ScenarioError(f"{source}: [grasp] gap up to {hi * 1e3:g} mm puts the palm on the object, an enveloping "
                                f"grasp, not [grasp] type = {g.type!r}; widen the gap or set type = 'enveloping'")
        return (lo, hi)

    @staticmethod
    def planning_cache() -> PlanCache:
        """A cache of plans for variants planned together (a sweep's)."""
        return PlanCache()

    def _active_fingers(self, names: tuple[str, ...]) -> list[str]:
        """The active fingers: ``[grasp] fingers``, each a finger of the model (none: all of them
        until the plan chooses its own, ``plan_chosen``)."""
        model_fingers = list(self.sim.finger_names)
        if not names:
            return model_fingers
        unknown = [f for f in names if f not in model_fingers]
        if unknown:
            import difflib

            near = difflib.get_close_matches(unknown[0], model_fingers, n=1)
            hint = f"; did you mean {near[0]!r}?" if near else ""
            raise ScenarioError(f"{self.scenario.path}: [grasp] fingers: {unknown[0]!r} is not a finger of the model "
                                f"{self.scenario.model.name}{hint} (its fingers: {', '.join(map(repr, model_fingers))})")
        return list(names)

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
            elif kind == "squeeze" and fp.touch_first is not None:  # onto its touch by the middle, then pressing
                # (a pad whose straight line would land it over the object's top edge: planner._over_the_top)
                w = min_jerk(s)[:, None]
                meet, press = np.clip(2 * w, 0, 1), np.clip(2 * w - 1, 0, 1)
                t = fp.touch_first
                out[:, a] = fp.approach[-1] + meet * (t - fp.approach[-1]) + press * (fp.squeeze - t)
            elif kind == "squeeze":
                out[:, a] = fp.approach[-1] + min_jerk(s)[:, None] * (fp.squeeze - fp.approach[-1])
            else:
                out[:, a] = fp.squeeze
        return out

    def _palm(self, phase: Phase, s: np.ndarray) -> np.ndarray:
        """(T, 3) palm target [m] at phase fractions s (T,)."""
        up = self.plan.approach.away * self.motion.approach_height  # above it, or beside it (a side approach)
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
        d.mocap_pos[self._palm_mocap] = self._palm(PHASES[0], np.zeros(1))[0]
        d.qpos[self._palm_qadr : self._palm_qadr + 3] = d.mocap_pos[self._palm_mocap]
        quat = np.empty(4)  # the approach's turn of the palm's model orientation
        mujoco.mju_mulQuat(quat, self.plan.approach.quat, sim.model.qpos0[self._palm_qadr + 3 : self._palm_qadr + 7])
        d.mocap_quat[self._palm_mocap] = d.qpos[self._palm_qadr + 3 : self._palm_qadr + 7] = quat
        sim.set_plane_angles(self.plan.plane_angles)
        sim.set_pose(self.open)
        sim.command(self.open)
        mujoco.mj_forward(sim.model, d)

    def _check_on_table(self) -> None:
        """Refuse an object that would not rest wholly on the scene's table."""
        model, source = self.sim.model, self.scenario.path
        if self.sim.hand.table_geom < 0:
            raise ScenarioError(f"{source}: the scene {self.scenario.model} has no geom {TABLE_GEOM!r} for the object "
                                "to rest on")
        table = model.geom(self.sim.hand.table_geom)
        if table.type[0] != mujoco.mjtGeom.mjGEOM_BOX:
            raise ScenarioError(f"{source}: the scene's {TABLE_GEOM!r} must be a box")
        centre, half = self.sim.data.geom_xpos[table.id], table.size
        if abs(centre[2] + half[2]) > 1e-9:
            raise ScenarioError(f"{source}: the scene's table top must be at z = 0 (objects rest there), "
                                f"it is at {centre[2] + half[2]:g} m")
        problem = check_on_table(self.true_obj, centre[:2], half[:2])
        if problem:
            raise ScenarioError(f"{source}: [object] {problem}")

    def _check_budget(self) -> None:
        """Refuse what the run cannot do (``handsim.physics.budget``): a timestep that would soften
        the model's contacts, a mass the solver cannot carry beside the hand, more steps or memory
        than a run takes."""
        cfg, model, source = self.config, self.sim.model, self.scenario.path
        check_timestep(model, str(source), cfg.scenario.timestep or None)
        lo, hi = mass_range(model, exclude=model.body(OBJECT_BODY).id)
        if not lo <= self.obj.mass <= hi:
            raise ScenarioError(f"{source}: [object] mass = {self.obj.mass:g} kg is outside what the solver carries beside "
                                f"this hand: {lo:.3g} .. {hi:.3g} kg ({MASS_RATIO:g} times its lightest body each way)")
        tick = self.steps_per_tick * self.sim.timestep
        ticks = sum(max(1, round(d / tick)) if d > 0 else 0 for d in self.durations.values())
        ev = cfg.evaluation
        kinds = (len(DIRECTIONS) + (len(TORQUES) if ev.torque_arm > 0 else 0)
                 + (len(SHAKES) if ev.shake > 0 else 0))  # pushes, twists, shakes
        trials = kinds * max(1, round(ev.duration / tick)) if ev.perturbation else 0
        check_steps(float(ticks + trials) * self.steps_per_tick, str(source),
                    "the grasp ([motion]'s durations, the perturbation test) at this timestep")
        # per tick: the schedule (palm, phase, targets) and the monitor's raw rows (poses, joints, sensors)
        nf = len(self.sim.finger_names)
        kept = len(ContactSensors(self.sim.model, self.sim.finger_names).record_columns)  # the monitor's sensor columns
        per_tick = 8 * (3 + 3 + 2 * len(self.active) + 6 + 8 + 3 * nf + kept)
        self.memory_bytes = float(ticks + WAIT_MAX) * per_tick
        check_memory(self.memory_bytes, str(source), "the grasp's schedule and metrics ([motion]'s durations)")

    def _check_start_clear(self) -> None:
        """Refuse an object that the hand's start pose (palm above the grasp, fingers open) already
        penetrates: the run would start inside it."""
        self.reset_to_start()
        model, d = self.sim.model, self.sim.data
        table = self.sim.hand.table_geom
        for i in range(d.ncon):
            c = d.contact[i]
            g1, g2 = int(c.geom[0]), int(c.geom[1])
            if not self.object_geoms & {g1, g2} or table in (g1, g2) or c.dist >= 0:
                continue
            other = g2 if g1 in self.object_geoms else g1
            body = model.body(int(model.geom_bodyid[other])).name
            raise ScenarioError(
                f"{self.scenario.path}: [object] at position {list(self.obj.position)} m overlaps the hand's start pose "
                f"({body} is {-c.dist * 1e3:.1f} mm inside it); move the object, or raise [motion] approach_height")

    def _check_rests(self) -> None:
        """Refuse a mesh that does not rest as it was put down (the file's orientation, its
        centre of mass beyond what it stands on, or on a point that tips): left alone on the
        table under the hand's start pose for ``REST_CHECK_S`` it rolls or topples (the
        constants' comment), and the plan made for it would meet an object that has gone."""
        self.reset_to_start()
        model, d = self.sim.model, self.sim.data
        body = self.object_body
        p0, q0 = d.xpos[body].copy(), d.xquat[body].copy()
        self._leave_alone()
        moved = float(np.linalg.norm(d.xpos[body] - p0))
        turned = float(2 * np.arccos(np.clip(abs(float(np.dot(d.xquat[body], q0))), 0.0, 1.0)))
        vel = np.empty(6)
        mujoco.mj_objectVelocity(model, d, mujoco.mjtObj.mjOBJ_BODY, body, vel, 0)
        still = np.linalg.norm(vel[3:]) <= REST_SPEED and np.linalg.norm(vel[:3]) <= REST_SPIN
        if moved > REST_MOVE or turned > REST_TURN or not still:
            self._refuse_rest("does not rest on the table {how}: left alone it moved "
                              f"{moved * 1e3:.1f} mm and turned {np.degrees(turned):.1f}° in {REST_CHECK_S:g} s "
                              "(rolling or toppling)")
        self.reset_to_start()
        z0 = float(d.xipos[body][2])
        self._nudge()
        self._leave_alone()
        fell = z0 - float(d.xipos[body][2])
        if fell > REST_MOVE:
            self._refuse_rest("stands balanced, not at rest, on the table {how}: nudged by "
                              f"{np.degrees(REST_NUDGE):.0f}° its centre of mass fell {fell * 1e3:.1f} mm in "
                              f"{REST_CHECK_S:g} s (toppling)")

    def _leave_alone(self) -> None:
        """Step the scene ``REST_CHECK_S`` with nothing commanded anew (``_check_rests``)."""
        model, d = self.sim.model, self.sim.data
        for _ in range(max(1, round(REST_CHECK_S / model.opt.timestep))):
            mujoco.mj_step(model, d)

    def _refuse_rest(self, what: str) -> None:
        """Raise the rest check's refusal: ``what`` the mesh did, ``{how}`` in it its resting pose."""
        o = self.config.object
        how = "in the stable pose trimesh found" if o.rest == "stable" else "as the file stands (+z up)"
        hint = '; use rest = "stable"' if o.rest == "file" else ""
        if o.friction <= 0.0:  # nothing holds a faceted mesh still where it settles, whatever its pose
            hint = "; with friction = 0 nothing holds it still on the table (and no grip could hold it either)"
        raise NotAtRest(f"{self.scenario.path}: [object] mesh {o.mesh!r} {what.format(how=how)}{hint}",
                        what.replace(" {how}", ""))

    def _nudge(self) -> None:
        """Tilt the resting object by ``REST_NUDGE`` about the horizontal diagonal through its
        centre of mass, raised so that it presses the table no deeper than it rested (``_check_rests``)."""
        model, d = self.sim.model, self.sim.data
        jnt = model.body_jntadr[self.object_body]
        adr = model.jnt_qposadr[jnt]
        half = 0.5 * REST_NUDGE
        turn = np.array([np.cos(half), np.sin(half) / np.sqrt(2.0), np.sin(half) / np.sqrt(2.0), 0.0])
        quat = np.empty(4)
        mujoco.mju_mulQuat(quat, turn, d.qpos[adr + 3 : adr + 7].copy())
        before = self._deepest_on_table()
        d.qpos[adr + 3 : adr + 7] = quat
        mujoco.mj_forward(model, d)
        d.qpos[adr + 2] += max(0.0, before - self._deepest_on_table())
        mujoco.mj_forward(model, d)

    def _deepest_on_table(self) -> float:
        """The object's deepest contact distance with the table now (0: none) [m]."""
        model, d = self.sim.model, self.sim.data
        table = self.sim.hand.table_geom
        deepest = 0.0
        for c in d.contact[: d.ncon]:
            if table in (c.geom1, c.geom2) and self.object_body in (model.geom_bodyid[c.geom1], model.geom_bodyid[c.geom2]):
                deepest = min(deepest, float(c.dist))
        return deepest

    # -- the summary --------------------------------------------------------------------------
    def describe(self) -> dict[str, Any]:
        """The object and the plan, for the summary."""
        o = self.obj
        dx, dy, dyaw = self.perception_error
        shape = o.shape
        geometry: dict[str, Any] = {"extents_m": shape.extents.tolist(), "volume_m3": float(shape.mesh().volume),
                                    "rest_height_m": shape.rest_height, "yaw_rad": o.yaw}
        if isinstance(shape, MeshShape):
            pieces, how, gap = shape.collision
            mended = [self.rest_note, *shape.mended] if self.rest_note else list(shape.mended)
            geometry.update(mesh=shape.path, scale=shape.scale, rest=shape.rest, mended=mended,
                            resting_pose=shape.rest_transform.tolist(), collision_pieces=len(pieces), collision=how,
                            hull_gap_m=gap)
        else:
            geometry.update(collision_pieces=1, collision="convex hull")
        plan = self.plan
        return {
            "object": {"shape": shape.name, "size_m": list(o.size), "mass_kg": o.mass, "friction": o.friction,
                       "position_m": list(o.position), **geometry,
                       "perceived": {"position_m": list(self.perceived.position), "yaw_rad": dyaw,
                                     "error": {"dx_m": dx, "dy_m": dy, "yaw_rad": dyaw}}},
            "grasp": {"type": grasp_type(plan, self.gap[1]), **plan.approach.describe(),
                      "fingers": list(self.active), "chosen": not self.config.grasp.fingers,
                      "grip_force_n": float(np.mean([fp.force for fp in plan.fingers.values() if not fp.balancing])),
                      "grip_from_load": not self.config.grasp.grip_force, "load_n": self.load,
                      "torque_nm": self.torque},
            "plan": {
                "palm_m": self.plan.palm.tolist(),
                "contact_angle_rad": self.plan.contact_angle,
                "joint_margin_rad": self.plan.margin,
                "fingers": {f: {"contact_world_m": fp.contact_world.tolist(), "squeeze_target_m": fp.squeeze.tolist(),
                                "theta_squeeze_rad": fp.theta_squeeze.tolist(), "approach": fp.path_kind,
                                "planned_force_N": fp.force, "balancing": fp.balancing}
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


