"""The grasp task: the hand descends onto an object, closes its fingers through the neural IK,
squeezes, lifts and holds.

Phases (durations from ``[motion]``): settle, descend (palm from ``approach_height`` above the
grasp pose to it, fingers open), close (each active fingertip along its planned approach path),
squeeze (to the squeeze targets), lift (palm up by ``lift_height``), hold. At every control tick
the neural IK solves all active fingers at once in batched mode, warm-started from the previous
tick, and its (θ1, θ2) become the MCP and PIP servo targets.

Success is computed in the run: the object rises by at least ``min_lift``, moves at most
``max_slip`` relative to the palm during the hold, no contact penetrates deeper than
``max_penetration``, and MuJoCo raises no warning.
"""

from __future__ import annotations

import time
from typing import Any

import mujoco
import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from handsim.errors import Interrupted, ScenarioError, SimulationError
from handsim.grasp_planner import GraspPlan, open_pose, plan_grasp
from handsim.objects import OBJECT_BODY, TABLE_GEOM, GraspObject, check_on_table, insert_object
from handsim.recording import layout
from handsim.runner import RunContext
from handsim.scenario import Scenario
from handsim.sim import Simulation, load_spec
from ik import NeuralIK

__all__ = ["GraspTask", "min_jerk"]

FINGER_COLOURS = {"index": (220, 60, 60), "middle": (60, 170, 60), "ring": (60, 90, 220), "little": (200, 150, 30),
                  "thumb": (170, 60, 200)}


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


class GraspTask:
    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        o = scenario["object"]
        try:
            self.obj = GraspObject(o["shape"], tuple(o["size"]), o["mass"], o["friction"], tuple(o["position"]))
        except ScenarioError as exc:
            raise ScenarioError(f"{scenario.path}: [object] {exc}") from exc
        spec = load_spec(scenario.model)
        insert_object(spec, self.obj)
        timestep = scenario["scenario"]["timestep"] or None
        self.sim = Simulation(scenario.model, spec=spec, timestep=timestep)
        self._check_on_table()
        g = scenario["grasp"]
        self.active = list(g["fingers"])
        self.plan: GraspPlan = plan_grasp(self.sim, self.obj, self.active, g["grip_force"], g["clearance"], tuple(g["gap"]),
                                          g["palm_offset"], g["contact_angle_max"], str(scenario.path))
        self._active_idx = np.array([self.sim.finger_names.index(f) for f in self.active])
        self._arc = {f: arc_lengths(fp.approach) for f, fp in self.plan.fingers.items()}  # once, not per tick
        ik = scenario["ik"]
        self.solver = NeuralIK([self.sim.fingers[k] for k in self._active_idx], tolerance=ik["tolerance"], error=ik["error"],
                               seed=scenario.seed, max_iterations=ik["max_iterations"])
        # Part of planning: the networks learn the open pose, the first tick's targets (a cold start
        # of ~100 iterations), so that the control loop starts warm. Counted in setup_s.
        self.solver.track(np.array([self.plan.fingers[f].approach[0] for f in self.active]), max_iterations=2000)
        m = self.motion = scenario["motion"]
        self.steps_per_tick = max(1, round(1.0 / (m["control_rate"] * self.sim.timestep)))
        self.ticks_per_frame = max(1, round(m["control_rate"] / scenario["recording"]["rate"]))
        self.phases = [("settle", m["settle"]), ("descend", m["descend"]), ("close", m["close"]),
                       ("squeeze", m["squeeze"]), ("lift", m["lift"]), ("hold", m["hold"])]
        self.results: list[dict[str, Any]] = []
        self._open = np.array([open_pose(f) for f in self.sim.fingers])  # (5, 2)
        model = self.sim.model
        self._object_body = model.body(OBJECT_BODY).id
        self._object_geom = model.geom(OBJECT_BODY).id
        body_finger = {}
        for k, name in enumerate(self.sim.finger_names):
            for part in ("proximal", "middle", "distal"):
                body_finger[model.body(f"{name}_{part}").id] = k
        # per geom, where its contact force on the object is summed: fingers 0-4, the palm 5, else 6
        nf = len(self.sim.finger_names)
        self._geom_slot = np.array([body_finger.get(int(model.geom_bodyid[g]), nf + 1) for g in range(model.ngeom)])
        self._geom_slot[model.geom("palm_collision").id] = nf
        self._no_force = np.zeros(nf + 1)
        self._palm_body = model.body("palm").id
        palm_joint = int(model.body_jntadr[self._palm_body])
        if palm_joint < 0 or model.jnt_type[palm_joint] != mujoco.mjtJoint.mjJNT_FREE:
            raise ScenarioError(f"{scenario.model}: the palm must be a free body (welded to the mocap target)")
        self._palm_qadr = int(model.jnt_qposadr[palm_joint])
        self._check_start_clear()
        self.ik_ticks: list[float] = []  # wall time of each tick's IK [s]
        self.ik_moving: list[bool] = []  # whether that tick's targets had moved
        self.inputs: list[tuple[np.ndarray, np.ndarray]] = []  # (mocap_pos, ctrl) per tick, for replays

    def _phase_result(self, phase: str, complete: bool) -> dict[str, Any]:
        """A phase's entry of the summary's ``targets``: where it ended (or was stopped)."""
        d = self.sim.data
        return {"phase": phase, "complete": complete, "t_end_s": d.time, "object_m": d.xpos[self._object_body].tolist(),
                "palm_m": d.xpos[self._palm_body].tolist(), "palm_target_m": d.mocap_pos[0].tolist()}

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
        problem = check_on_table(self.obj, centre[:2], half[:2])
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
            if self._object_geom not in (g1, g2) or table in (g1, g2) or c.dist >= 0:
                continue
            other = g2 if g1 == self._object_geom else g1
            body = model.body(int(model.geom_bodyid[other])).name
            raise ScenarioError(
                f"{self.scenario.path}: [object] at position {list(self.obj.position)} m overlaps the hand's start pose "
                f"({body} is {-c.dist * 1e3:.1f} mm inside it); move the object, or raise [motion] approach_height")
        mujoco.mj_resetData(model, d)
        mujoco.mj_forward(model, d)

    def _ik_per_tick_us(self) -> dict[str, Any]:
        """Wall time of the IK per control tick [µs], over the ticks of the IK phases (close to
        hold), where a tick whose targets had not moved runs no IK (0), and over the ticks on
        which it ran."""
        t = 1e6 * np.array(self.ik_ticks)
        ran = t[np.array(self.ik_moving, dtype=bool)] if len(t) else t
        return {"ticks": int(len(t)), "mean_all_ticks": float(t.mean()) if len(t) else None,
                "ticks_ran": int(len(ran)), "mean_when_run": float(ran.mean()) if len(ran) else None,
                "median_when_run": float(np.median(ran)) if len(ran) else None,
                "max": float(t.max()) if len(t) else None}

    def reset_to_start(self) -> None:
        """Put the simulation where a run starts: at rest, the palm at its first target, the
        fingers open and commanded there. (From the model's straight fingers a step to the open
        pose would be a transient the coupling lags behind, and no part of the task.)"""
        sim, d = self.sim, self.sim.data
        mujoco.mj_resetData(sim.model, d)
        d.mocap_pos[0] = self._palm("settle", np.zeros(1))[0]
        d.qpos[self._palm_qadr : self._palm_qadr + 3] = d.mocap_pos[0]
        sim.set_pose(self._open)
        sim.command(self._open)
        mujoco.mj_forward(sim.model, d)

    def total(self) -> float:
        return float(sum(duration for _, duration in self.phases))  # progress in simulated seconds

    def blueprint(self) -> rrb.Blueprint:
        return layout("hand", [("contact normal force [N]", "/plots/contact"), ("object height [m]", "/plots/object"),
                               ("joint angles [rad]", "/plots/joints")])

    def summary_extra(self) -> dict[str, Any]:
        o = self.obj
        return {
            "object": {"shape": o.shape, "size_m": list(o.size), "mass_kg": o.mass, "friction": o.friction,
                       "position_m": list(o.position)},
            "plan": {
                "palm_m": self.plan.palm.tolist(),
                "contact_angle_rad": self.plan.contact_angle,
                "joint_margin_rad": self.plan.margin,
                "fingers": {f: {"contact_world_m": fp.contact_world.tolist(), "squeeze_target_m": fp.squeeze.tolist(),
                                "theta_squeeze_rad": fp.theta_squeeze.tolist(), "approach": fp.path_kind,
                                "planned_force_N": fp.force}
                            for f, fp in self.plan.fingers.items()},
            },
            "metrics": getattr(self, "metrics", {}),
        }

    # -- trajectories ---------------------------------------------------------------------------
    def _desired(self, phase: str, s: np.ndarray) -> np.ndarray:
        """(T, A, 2) desired fingertips of the active fingers in their planes at phase fractions s (T,)."""
        out = np.empty((len(s), len(self.active), 2))
        for a, f in enumerate(self.active):
            fp = self.plan.fingers[f]
            if phase in ("settle", "descend"):
                out[:, a] = fp.approach[0]
            elif phase == "close":
                out[:, a] = along(fp.approach, self._arc[f], min_jerk(s))
            elif phase == "squeeze":
                out[:, a] = fp.approach[-1] + min_jerk(s)[:, None] * (fp.squeeze - fp.approach[-1])
            else:
                out[:, a] = fp.squeeze
        return out

    def _palm(self, phase: str, s: np.ndarray) -> np.ndarray:
        """(T, 3) palm target [m] at phase fractions s (T,)."""
        up = np.array([0.0, 0.0, self.motion["approach_height"]])
        lift = np.array([0.0, 0.0, self.motion["lift_height"]])
        zero, one = np.zeros_like(s), np.ones_like(s)
        above, lifted = {  # fractions of the approach height above the grasp pose, and of the lift
            "settle": (one, zero), "descend": (1 - min_jerk(s), zero), "close": (zero, zero),
            "squeeze": (zero, zero), "lift": (zero, min_jerk(s)), "hold": (zero, one),
        }[phase]
        return self.plan.palm + above[:, None] * up + lifted[:, None] * lift

    def phase_paths(self) -> list[tuple[str, np.ndarray, np.ndarray]]:
        """Each phase with its palm targets (T, 3) [m] and the active fingertips' targets (T, A, 2)
        [m], one row per control tick: the feed-forward plan the control loop follows."""
        out = []
        for phase, duration in self.phases:
            n_ticks = max(1, round(duration / (self.steps_per_tick * self.sim.timestep))) if duration > 0 else 0
            s = np.arange(1, n_ticks + 1) / max(n_ticks, 1)
            out.append((phase, self._palm(phase, s), self._desired(phase, s)))
        return out

    def _contacts(self) -> tuple[np.ndarray, float]:
        """Normal force on the object [N] per finger and from the palm (one array, the palm last),
        and the deepest penetration of any contact with the object [m]."""
        d = self.sim.data
        if d.ncon == 0:
            return self._no_force, 0.0
        con = d.contact
        g = con.geom
        mine = (g[:, 0] == self._object_geom) | (g[:, 1] == self._object_geom)
        if not np.count_nonzero(mine):
            return self._no_force, 0.0
        other = g[mine].sum(axis=1) - self._object_geom
        # elliptic cones: the first constraint row of a contact is its normal force
        normal = d.efc_force[con.efc_address[mine]]
        slots = len(self._no_force)  # the fingers and the palm; the last bin, anything else, is dropped
        forces = np.bincount(self._geom_slot[other], weights=normal, minlength=slots + 1)[:slots]
        return forces, float(-con.dist[mine].min())

    def execute(self, ctx: RunContext) -> tuple[bool, list[str]]:
        sim, rec = self.sim, ctx.recorder
        d = sim.data
        names = sim.finger_names
        for name in names:
            rec.style(f"/world/actual/{name}/tip", rr.Points3D.from_fields(colors=[FINGER_COLOURS[name]], radii=[0.002]))
            rec.style(f"/world/desired/{name}/tip", rr.Points3D.from_fields(colors=[(240, 140, 20)], radii=[0.0025]))
            rec.style(f"/plots/contact/{name}", rr.SeriesLines(colors=[FINGER_COLOURS[name]], names=[name]))
        self.reset_to_start()
        # desired paths at the grasp pose, in the world
        origin0, rot = sim.plane_frames()
        shift = self.plan.palm - d.xpos[self._palm_body]
        for f, fp in self.plan.fingers.items():
            k = names.index(f)
            pts = np.vstack([fp.approach, fp.squeeze[None]])
            world = origin0[k] + shift + pts @ rot[k].T
            rec.static(f"/world/desired/{f}/path", rr.LineStrips3D([world], colors=[(240, 140, 20)], radii=[0.0005]))

        z0 = float(d.xpos[self._object_body][2])
        trails: dict[str, list[np.ndarray]] = {f: [] for f in self.active}
        coupling_err = np.zeros(len(names))
        deepest = 0.0
        hold_ref = None
        slip = 0.0
        lift_ref_rel = None
        rel_at_lift_end = None
        unconverged = 0
        last_desired: np.ndarray | None = None
        # per logged frame, raw; turned into entities in bulk at each flush
        buf: dict[str, list] = {k: [] for k in ("t", "q", "tips", "desired", "base_pos", "base_mat", "forces", "z")}

        def flush_hook() -> None:
            if not buf["t"]:
                return
            t = np.array(buf["t"])
            q = np.array(buf["q"])  # (T, 5, 3)
            tips = np.array(buf["tips"])  # (T, 5, 3)
            forces = np.array(buf["forces"])  # (T, 6): five fingers, then the palm
            origin, rot = sim.plane_frames_at(np.array(buf["base_pos"]), np.array(buf["base_mat"]))
            a_idx = self._active_idx
            desired = origin[:, a_idx] + np.einsum("taij,taj->tai", rot[:, a_idx], np.array(buf["desired"]))
            for k, name in enumerate(names):
                rec.send_points(f"/world/actual/{name}/tip", t, tips[:, k])
                rec.send_scalars(f"/plots/contact/{name}", t, forces[:, k])
                for j in range(3):
                    rec.send_scalars(f"/plots/joints/{name}/theta{j + 1}", t, q[:, k, j])
            for a, f in enumerate(self.active):
                rec.send_points(f"/world/desired/{f}/tip", t, desired[:, a])
            rec.send_scalars("/plots/contact/palm", t, forces[:, -1])
            rec.send_scalars("/plots/contact/total", t, forces.sum(axis=1))
            rec.send_scalars("/plots/object/height", t, np.array(buf["z"]))
            for key in buf:
                buf[key] = []

        rec.on_flush(flush_hook)
        tips_every = 5 * self.ticks_per_frame  # ticks between the points of the actual paths' polylines
        for phase, palm_path, desired_path in self.phase_paths():
            n_ticks = len(palm_path)
            rec.log_at("/events", d.time, rr.TextLog(f"phase {phase}"))
            ik_phase = phase not in ("settle", "descend")  # before, the fingers hold the open pose
            try:
                for tick in range(n_ticks):
                    ctx.check()
                    d.mocap_pos[0] = palm_path[tick]
                    desired = desired_path[tick]
                    if ik_phase:
                        moving = last_desired is None or not np.array_equal(desired, last_desired)
                        last_desired = desired
                        if moving:  # unchanged targets: the last solution stands, no IK to run
                            t0 = time.perf_counter()
                            # the planner validated every path point; track() skips the per-call check
                            res = self.solver.track(desired)
                            dt = time.perf_counter() - t0
                            ctx.timing.ik += dt  # one timer for the run's split and the per-tick metric
                            self.ik_ticks.append(dt)
                            unconverged += len(res.converged) - int(np.count_nonzero(res.converged))
                            theta = self._open.copy()
                            theta[self._active_idx] = res.theta[:, :2]
                            sim.command(theta)
                        else:
                            self.ik_ticks.append(0.0)
                        self.ik_moving.append(moving)
                    self.inputs.append((d.mocap_pos[0].copy(), d.ctrl.copy()))
                    with ctx.timing.measure("step"):
                        sim.step(self.steps_per_tick)
                    forces, deep = self._contacts()  # metrics: every tick
                    if deep > deepest:
                        deepest = deep
                    q = sim.joint_angles()
                    np.maximum(coupling_err, np.abs(q[:, 2] - sim.couplings * q[:, 1]), out=coupling_err)
                    obj = d.xpos[self._object_body]
                    if tick % self.ticks_per_frame == self.ticks_per_frame - 1:
                        with ctx.timing.measure("log"):
                            tips = sim.tips_world()
                            base_pos, base_mat = sim.base_poses()
                            for key, value in (("t", d.time), ("q", q), ("tips", tips), ("desired", desired),
                                               ("base_pos", base_pos), ("base_mat", base_mat), ("forces", forces),
                                               ("z", obj[2])):
                                buf[key].append(value)
                            rec.frame()
                            if ctx.camera is not None:
                                ctx.camera(d.time)
                            if phase != "settle" and tick % tips_every == 0:
                                for a, f in enumerate(self.active):
                                    trails[f].append(tips[self._active_idx[a]])
                        ctx.progress.update(d.time, phase)
                    if phase in ("lift", "hold"):
                        rel = obj - d.xpos[self._palm_body]
                        if phase == "lift" and lift_ref_rel is None:
                            lift_ref_rel = rel
                        if phase == "hold":
                            if hold_ref is None:
                                hold_ref = rel
                            slip = max(slip, float(np.linalg.norm(rel - hold_ref)))
                        if phase == "lift" and tick == n_ticks - 1:
                            rel_at_lift_end = rel
            except (Interrupted, SimulationError):  # the phase in progress is kept, marked incomplete
                self.results.append(self._phase_result(phase, complete=False))
                raise
            with ctx.timing.measure("log"):
                rec.maybe_flush()
            self.results.append(self._phase_result(phase, complete=True))
        for f, trail in trails.items():
            if trail:
                rec.static(f"/world/actual/{f}/path", rr.LineStrips3D([np.array(trail)], colors=[FINGER_COLOURS[f]],
                                                                      radii=[0.0005]))
        lift = float(d.xpos[self._object_body][2] - z0)
        succ = self.scenario["success"]
        lift_slip = float(np.linalg.norm(rel_at_lift_end - lift_ref_rel)) if rel_at_lift_end is not None else None
        self.metrics = {
            "lift_m": lift,
            "slip_during_hold_m": slip,
            "slip_during_lift_m": lift_slip,
            "max_penetration_m": deepest,
            "coupling_max_error_rad": {n: float(e) for n, e in zip(names, coupling_err)},
            "ik_unconverged": unconverged,
            "ik_per_tick_us": self._ik_per_tick_us(),
        }
        reasons = []
        if lift < succ["min_lift"]:
            weight = self.obj.mass * float(np.linalg.norm(self.sim.model.opt.gravity))
            normal = sum(fp.force for fp in self.plan.fingers.values())
            grip = self.obj.friction * normal
            hint = (f"; the grip's friction, μ {self.obj.friction:g} × {normal:.1f} N of planned normal force = "
                    f"{grip:.1f} N, is below the object's weight, {weight:.1f} N: raise [grasp] grip_force or the "
                    "friction, or lower [object] mass" if grip < weight else "")
            reasons.append(f"object rose {lift * 1e3:.1f} mm, less than min_lift = {succ['min_lift'] * 1e3:.0f} mm "
                           f"(it slipped out of the hand{hint})")
        if self.motion["hold"] > 0 and slip > succ["max_slip"]:
            reasons.append(f"object slipped {slip * 1e3:.1f} mm relative to the palm during the hold "
                           f"(allowed {succ['max_slip'] * 1e3:.1f} mm)")
        if deepest > succ["max_penetration"]:
            reasons.append(f"a contact penetrated {deepest * 1e3:.2f} mm (allowed {succ['max_penetration'] * 1e3:.1f} mm)")
        return not reasons, reasons
