"""The grasp metrics of every simulation of a batch, and each simulation's verdict."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from handsim.grasp.phases import HOLD, LIFT, SQUEEZE
from handsim.grasp.state import BatchState
from handsim.grasp.variant import GraspVariant
from handsim.physics.quat import quat_angle, quat_relative, quat_rotate
from handsim.physics.sensors import ContactSensors

__all__ = ["GraspMonitor", "GraspMetrics", "GraspOutcome", "LIFT_WINDOW", "PAD_DEPTH_WINDOW", "mm", "seating", "sustained"]

LIFT_WINDOW = 0.3  # [s] the end of the lift over which the regulated forces are averaged
PAD_DEPTH_WINDOW = 0.07  # [s] a pad's depth counts where it lasts this long, a reaction time (the grip's reflex
# latency, 60-80 ms, Johansson & Westling 1987): a fingertip striking an object sinks past its pulp for a tick or
# two (8 mm at 16 N for one tick of the can's squeeze at 1.5x its mass, with pads as soft as a pulp), an impact the
# pulp and the bone behind it absorb, not a grip pressing bone into the object


def sustained(depth: np.ndarray, ticks: int) -> np.ndarray:
    """(n, F) The deepest each column of ``depth`` (T, n, F) stays for ``ticks`` consecutive ticks:
    the largest over the run of each window's least (the whole run's least where it is shorter)."""
    if depth.shape[0] == 0:
        return np.zeros(depth.shape[1:])
    w = max(1, min(int(ticks), depth.shape[0]))
    return np.lib.stride_tricks.sliding_window_view(depth, w, axis=0).min(axis=-1).max(axis=0)


def seating(disp: np.ndarray, faces: np.ndarray, bears: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(T, n) How far an object moved relative to the palm, ``disp`` (T, n, 3) [m], other than
    towards a palm that bears on it (``bears`` (n,); ``faces`` (T, n, 3): the palm's unit facing
    direction, from the palm towards the object), and (T, n) how far towards that palm: a power
    grasp drawing its object into the palm seats it; it does not slide through the fingers."""
    towards = np.where(bears[None, :], np.minimum(np.einsum("tni,tni->tn", disp, faces), 0.0), 0.0)  # (T, n) <= 0
    return np.linalg.norm(disp - towards[..., None] * faces, axis=2), -towards


def mm(metres: float, digits: int = 1) -> str:
    """A length in millimetres for a message, rounded to ``digits`` (never "-0.0")."""
    return f"{round(metres * 1e3, digits) + 0.0:.{digits}f}"


def beyond(value: float, bound: float, digits: int = 1) -> str:
    """``value`` for a message saying it exceeds ``bound``: rounded to ``digits``, or to as many more
    (up to 6) as show it beyond the bound ("15.03", not "15.0", for a turn allowed 15°)."""
    for d in range(digits, 7):
        if round(value, d) > bound:
            return f"{round(value, d) + 0.0:.{d}f}"
    return f"{value + 0.0:.6f}"


class GraspMonitor:
    """The grasp metrics of every simulation of a batch. Each tick stores the raw ``(nsim, ...)``
    state it needs (a few array copies); ``finish`` reduces the whole run at once, per simulation.

    Args:
        variants: the batch's variants.
        ticks: the most ticks any simulation may take.
    """

    def __init__(self, variants: Sequence[GraspVariant], ticks: int) -> None:
        n, nf = len(variants), len(variants[0].sim.finger_names)
        t = ticks
        self.variants = variants
        self.phase = np.full((t, n), -1)  # each tick's phase index (-1: not run)
        self._bodies = np.array([variants[0].object_body, variants[0].palm_body])
        self._qpos = variants[0].sim.hand.qpos
        self._lam = variants[0].sim.couplings
        # raw, per tick: the object's and the palm's positions [m] and orientations, the fingers'
        # joint angles [rad], the sensor columns the metrics need (reduced in ``finish``)
        self.poses = np.full((t, n, 2, 3), np.nan)
        self.quats = np.full((t, n, 2, 4), np.nan)
        self.q = np.full((t, n, nf, 3), np.nan)
        self._sensors: ContactSensors | None = None
        self.raw = np.zeros((t, n, 0))
        self.unconverged = np.zeros(n, dtype=int)
        self.contacts: list[list[dict[str, Any]]] = [[] for _ in range(n)]  # at the end of the hold
        self.start_pos = np.zeros((n, 3))
        self.start_quat = np.zeros((n, 4))

    def start(self, obj_pos: np.ndarray, obj_quat: np.ndarray) -> None:
        self.start_pos[:] = obj_pos
        self.start_quat[:] = obj_quat

    def record(self, k: int, live: np.ndarray, phase: np.ndarray, st: BatchState, sensors: ContactSensors) -> None:
        """Tick k of the ``live`` (n,) simulations: their phases (n,), and from the batch's state
        the object's and palm's poses, the joint angles and the contact sensors the metrics need."""
        if self._sensors is None:
            self._sensors, self._columns = sensors, sensors.record_columns
            self.raw = np.zeros((*self.phase.shape, len(self._columns)))
        ids: Any = slice(None) if live.all() else np.flatnonzero(live)
        b = self._bodies
        self.phase[k, ids] = phase[ids]
        self.poses[k, ids] = st.xpos[ids][:, b]
        self.quats[k, ids] = st.xquat[ids][:, b]
        self.q[k, ids] = st.qpos[ids][:, self._qpos]
        self.raw[k, ids] = st.sensordata[ids][:, self._columns]

    def finish(self) -> None:
        """Reduce the stored ticks to each simulation's metrics."""
        t, n = self.phase.shape
        self.obj, self.palm = self.poses[:, :, 0], self.poses[:, :, 1]  # (T, n, 3) [m]
        self.obj_quat, self.palm_quat = self.quats[:, :, 0], self.quats[:, :, 1]  # (T, n, 4)
        self.dip_error = np.abs(self.q[..., 2] - self._lam * self.q[..., 1])  # (T, n, F) |DIP - λ PIP| [rad]
        if self._sensors is not None:  # (T, n) the object's deepest contact [m], the hand touches it; (T, n, F + 1) forces [N]
            self.deep, self.touching, self.forces = self._sensors.decode(self.raw)
        else:
            self.deep, self.touching, self.forces = np.zeros((t, n)), np.zeros((t, n), dtype=bool), np.zeros((t, n, 1))
        rel = self.obj - self.palm  # (T, n, 3) the object relative to the palm
        rel_q = quat_relative(np.ascontiguousarray(self.palm_quat).reshape(-1, 4),
                              np.ascontiguousarray(self.obj_quat).reshape(-1, 4)).reshape(t, n, 4)
        ticks = np.arange(t)[:, None]

        def first_and_last(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            has = np.asarray(mask.any(axis=0))
            first = np.where(has, mask.argmax(axis=0), 0)
            last = np.where(has, t - 1 - mask[::-1].argmax(axis=0), 0)
            return has, first, last

        cols = np.arange(n)
        recorded = ~np.isnan(self.obj[..., 0])  # (T, n): the tick ran (not after a divergence)
        lift, hold = (self.phase == LIFT) & recorded, (self.phase == HOLD) & recorded
        has_lift, lift0, lift1 = first_and_last(lift)
        # the object's largest displacement relative to the palm over the lift, from the lift's first tick [m];
        # where the palm bears on it at the lift's end, its motion towards the palm (along the palm's facing
        # direction, turned with the palm) is the grasp seating it, as a power grasp draws an object into
        # the palm, not the object sliding through the fingers: reported apart (``lift_seated``)
        lift_ref = rel[lift0, cols]  # (n, 3)
        disp = np.nan_to_num(rel - lift_ref[None])  # (T, n, 3)
        faces0 = np.array([-v.plan.approach.away for v in self.variants], dtype=float)  # (n, 3) as planned: at the start
        start_q = np.ascontiguousarray(self.palm_quat[0])  # (n, 4) the palm as it started, turned as planned
        local = quat_rotate(start_q * np.array([1.0, -1.0, -1.0, -1.0]), faces0)  # in the palm's frame
        faces = quat_rotate(np.nan_to_num(np.ascontiguousarray(self.palm_quat)).reshape(-1, 4),
                            np.broadcast_to(local, (t, n, 3)).reshape(-1, 3)).reshape(t, n, 3)
        bears = has_lift & (self.forces[lift1, cols, -1] > 0.0)  # (n,) the palm's sensor at the lift's end
        slipped, seated = seating(disp, faces, bears)
        self.lift_slip = np.where(has_lift, np.where(lift, slipped, 0.0).max(axis=0), np.nan)
        self.lift_seated = np.where(has_lift, np.where(lift, seated, 0.0).max(axis=0), np.nan)
        # the object's turn relative to the palm over the lift, from the lift's first tick [rad]
        lift_q = rel_q[lift0, cols]  # (n, 4)
        lift_turn = quat_angle(rel_q.reshape(-1, 4), np.broadcast_to(lift_q, (t, n, 4)).reshape(-1, 4)).reshape(t, n)
        self.lift_rotation = np.where(has_lift, np.where(lift, np.nan_to_num(lift_turn), 0.0).max(axis=0), np.nan)
        has_squeeze, _, squeeze1 = first_and_last((self.phase == SQUEEZE) & recorded)
        self.force_squeezed = np.where(has_squeeze[:, None], self.forces[squeeze1, cols], np.nan)  # (n, F + 1)
        self.force_lifted = np.where(has_lift[:, None], self.forces[lift1, cols], np.nan)
        # the regulated forces' mean over the lift's last LIFT_WINDOW seconds (the instant at its end
        # rides the lift's accelerations: ±0.15 N on the smallest, ~0.4 N, planned forces)
        window = max(1, round(LIFT_WINDOW * self.variants[0].motion.control_rate))
        late = lift & (ticks > lift1[None, :] - window)  # (T, n)
        with np.errstate(invalid="ignore"):
            self.force_lifted_mean = np.where(has_lift[:, None], (self.forces * late[..., None]).sum(axis=0)
                                              / np.maximum(late.sum(axis=0), 1)[:, None], np.nan)
        has_hold, hold0, hold1 = first_and_last(hold)
        self.force_held = np.where(has_hold[:, None], self.forces[hold1, cols], np.nan)
        ref, ref_q = rel[hold0, cols], rel_q[hold0, cols]  # (n, 3), (n, 4) at the hold's first tick
        with np.errstate(invalid="ignore"):
            drift = np.nan_to_num(np.linalg.norm(rel - ref, axis=2))
        turn = quat_angle(rel_q.reshape(-1, 4), np.broadcast_to(ref_q, (t, n, 4)).reshape(-1, 4)).reshape(t, n)
        self.slip = np.where(has_hold, np.where(hold, drift, 0.0).max(axis=0), 0.0)
        self.rotation = np.where(has_hold, np.where(hold, turn, 0.0).max(axis=0), 0.0)
        if self._sensors is not None:  # each finger's pad's deepest sinking (n, F), the rigid parts' (n,) [m]
            pads, rigid = self._sensors.decode_depths(self.raw)
            window = round(PAD_DEPTH_WINDOW * self.variants[0].motion.control_rate)
            self.pad_deepest, self.deepest = sustained(pads, window), rigid.max(axis=0)
            self.table_force = np.where(recorded, self._sensors.decode_table(self.raw), 0.0).max(axis=0)  # (n,) [N]
            # every two fingers' largest total normal force on each other over the run (n, P) [N]
            self.finger_force = np.where(recorded[..., None], self._sensors.decode_fingers(self.raw), 0.0).max(
                axis=0, initial=0.0)
            # the object pressed into the table beyond its weight while the hand touches it [N]
            weight = np.array([v.obj.mass for v in self.variants]) * float(np.linalg.norm(self.variants[0].sim.model.opt.gravity))
            beyond = self._sensors.decode_object_table(self.raw) - weight[None, :]
            self.pressed = np.where(recorded & self.touching, beyond, 0.0).max(axis=0, initial=0.0)
        else:
            self.pad_deepest, self.deepest = np.zeros((n, len(self._lam))), self.deep.max(axis=0)
            self.table_force = np.zeros(n)
            self.finger_force = np.zeros((n, 0))
            self.pressed = np.zeros(n)
        self.coupling = np.where(np.isnan(self.dip_error), 0.0, self.dip_error).max(axis=0)
        # before the hand first touches it the object should not move
        touched, first_touch, _ = first_and_last(self.touching)
        before = ticks < np.where(touched, first_touch, t)[None, :]
        moved = np.linalg.norm(self.obj - self.start_pos, axis=2)
        turned = quat_angle(np.ascontiguousarray(self.obj_quat).reshape(-1, 4),
                            np.broadcast_to(self.start_quat, (t, n, 4)).reshape(-1, 4)).reshape(t, n)
        self.moved_before = np.where(before & recorded, moved, 0.0).max(axis=0)
        self.turned_before = np.where(before & recorded, turned, 0.0).max(axis=0)
        self.z0 = self.start_pos[:, 2]

    def record_contacts(self, i: int, model: mujoco.MjModel, data: mujoco.MjData, parts: dict[int, tuple[str, str]]) -> None:
        """The hand's contacts with the object in simulation i's whole state (the end of its hold).

        The batch steps with ``stage=mjSTAGE_VEL``, which leaves the constraint arrays of the new
        positions beside the forces of the old ones: ``mj_forward`` brings the forces level first
        (``data`` is a scratch copy; the simulation goes on unchanged)."""
        mujoco.mj_forward(model, data)
        v = self.variants[i]
        ob = v.object_body
        f6 = np.zeros(6)
        out = []
        for k in range(data.ncon):
            c = data.contact[k]
            g1, g2 = int(c.geom[0]), int(c.geom[1])
            b1, b2 = int(model.geom_bodyid[g1]), int(model.geom_bodyid[g2])
            if ob not in (b1, b2):
                continue
            first = b1 == ob  # the object is geom1
            body = b2 if first else b1
            if body not in parts:
                continue  # the table, say: not the hand
            mujoco.mj_contactForce(model, data, k, f6)
            if f6[0] <= 0.0:
                continue  # within the contact margin, pressing nothing: not a contact that holds it
            normal = c.frame[:3] * (1.0 if first else -1.0)  # the frame's normal points from geom1 to geom2
            finger, segment = parts[body]
            out.append({"finger": finger, "link": model.body(body).name, "segment": segment, "force_n": float(f6[0]),
                        "normal": normal.tolist()})
        self.contacts[i] = out

    def metrics(self, i: int, obj_z: float, perturbation: dict[str, Any] | None = None,
                recentred: list[float] | None = None, grip: tuple[float, float | None] = (1.0, None),
                turned: float | None = None) -> GraspMetrics:
        """Simulation i's metrics, its object at height ``obj_z`` [m] at the end, with its
        perturbation trials, its palm's re-centring (x, y) [m] (None: none) and its grip's scale
        and felt load [N] at the end (``LoadCoupling``; None: never felt)."""
        v = self.variants[i]
        lifted = not np.isnan(self.lift_slip[i])
        lift_slip = float(self.lift_slip[i]) if lifted else None
        lift_turn = float(self.lift_rotation[i]) if lifted else None
        lift_seated = float(self.lift_seated[i]) if lifted else None
        links: dict[str, int] = {}
        for c in self.contacts[i]:
            links[c["link"]] = links.get(c["link"], 0) + 1
        return GraspMetrics(
            lift_m=float(obj_z - self.z0[i]),
            slip_during_hold_m=float(self.slip[i]),
            rotation_during_hold_rad=float(self.rotation[i]),
            before_contact={"displacement_m": float(self.moved_before[i]), "rotation_rad": float(self.turned_before[i])},
            contacts=self.contacts[i],
            normal_force_n={when: {n: float(f) for n, f in zip([*v.sim.finger_names, "palm"], forces[i]) if f > 0}
                               for when, forces in (("end_of_squeeze", self.force_squeezed),
                                                    ("end_of_lift", self.force_lifted),
                                                    (f"last_{LIFT_WINDOW:g}_s_of_lift_mean", self.force_lifted_mean),
                                                    ("end_of_hold", self.force_held))},
            contacts_per_link=links,
            # planned fingers off the object at the end of the hold (lost in the lift, say): the
            # grasp may still hold, and the count says on how many fingers
            fingers_without_contact=sorted(set(v.active) - {c["finger"] for c in self.contacts[i]}),
            slip_during_lift_m=lift_slip,
            rotation_during_lift_rad=lift_turn,
            seated_during_lift_m=lift_seated,
            table_force_max_n=float(self.table_force[i]),
            finger_force_max_n=self._finger_force(i),
            object_pressed_max_n=float(self.pressed[i]),
            max_penetration_m=float(self.deepest[i]),
            pad_penetration_m={n: float(d) for n, d in zip(v.sim.finger_names, self.pad_deepest[i])},
            coupling_max_error_rad={n: float(e) for n, e in zip(v.sim.finger_names, self.coupling[i])},
            ik_unconverged=int(self.unconverged[i]),
            perturbation=perturbation,
            recentred_m=recentred,
            recentred_turn_rad=turned,
            grip_scale=float(grip[0]),
            felt_load_n=grip[1],
        )

    def _finger_force(self, i: int) -> dict[str, float]:
        """Simulation i's every two fingers that pressed each other: their largest total normal
        force on each other over the run [N] (pairs that never touched left out)."""
        labels = self._sensors.finger_pairs if self._sensors is not None else []
        return {label: float(f) for label, f in zip(labels, self.finger_force[i]) if f > 0}

    def verdict(self, i: int, metrics: GraspMetrics) -> list[str]:
        """The reasons simulation i failed its success criteria (none: ok)."""
        v = self.variants[i]
        succ, lift, slip, deepest = v.config.success, metrics.lift_m, metrics.slip_during_hold_m, metrics.max_penetration_m
        reasons = []
        if lift < succ.min_lift:
            weight = v.obj.mass * float(np.linalg.norm(v.sim.model.opt.gravity))
            normal = sum(fp.force for fp in v.plan.fingers.values())
            grip = v.obj.friction * normal
            hint = (f"; the grip's friction, μ {v.obj.friction:g} × {normal:.1f} N of planned normal force = "
                    f"{grip:.1f} N, is below the object's weight, {weight:.1f} N: raise [grasp] grip_force or the "
                    "friction, or lower [object] mass" if grip < weight else "")
            rise = v.motion.lift_height
            where = ("the hand lost it" if not metrics.contacts
                     else f"the object stayed in the hand, {mm(rise - lift)} mm lower than it was held" if rise > lift
                     else "the object stayed in the hand")
            reasons.append(f"object rose {mm(lift)} mm, less than min_lift = {mm(succ.min_lift, 0)} mm "
                           f"(the palm rose {mm(rise, 0)} mm; {where}{hint})")
        if v.durations["hold"] > 0 and slip > succ.max_slip:
            reasons.append(f"object slipped {beyond(slip * 1e3, succ.max_slip * 1e3)} mm relative to the palm during the hold "
                           f"(allowed {mm(succ.max_slip)} mm)")
        if metrics.table_force_max_n > succ.max_table_force:
            reasons.append(f"the hand pressed on the table with up to {metrics.table_force_max_n:.1f} N "
                           f"(allowed {succ.max_table_force:g} N, max_table_force)")
        jammed = {pair: f for pair, f in metrics.finger_force_max_n.items() if f > succ.max_finger_force}
        if jammed:
            pair, force = max(jammed.items(), key=lambda kv: kv[1])
            reasons.append(f"the {pair} fingers pressed each other with up to {force:.1f} N "
                           f"(allowed {succ.max_finger_force:g} N, max_finger_force)")
        tests = metrics.perturbation or {}
        ev = v.config.evaluation
        for name, r in tests.items():
            if "pass" in r and not r["pass"]:
                why = [] if r["contact"] else ["lost contact with the hand"]
                if r.get("left_hand_s") is not None:
                    why = [f"lost contact with the hand, leaving it after {r['left_hand_s']:.2f} s"]
                if r["displacement_m"] > ev.max_displacement:
                    why.append(f"moved {beyond(r['displacement_m'] * 1e3, ev.max_displacement * 1e3)} mm "
                               f"(allowed {mm(ev.max_displacement, 0)})")
                if r["rotation_rad"] > ev.max_rotation:
                    why.append(f"turned {beyond(np.degrees(r['rotation_rad']), np.degrees(ev.max_rotation))}° "
                               f"(allowed {np.degrees(ev.max_rotation):.0f}°)")
                if r["max_penetration_m"] > succ.max_penetration:
                    why.append(f"was penetrated {mm(r['max_penetration_m'], 2)} mm by a rigid part "
                               f"(allowed {mm(succ.max_penetration)} mm)")
                load = (f"twisted with {ev.perturbation_g:g} × its weight × {mm(ev.torque_arm, 0)} mm" if "torque_nm" in r
                        else f"pushed with {ev.perturbation_g:g} × its weight (the net force, gravity cancelled)")
                reasons.append(f"perturbation {name}: {load} for {ev.duration:g} s the object {', '.join(why)} "
                               "relative to the palm")
        if metrics.slip_during_lift_m is not None and metrics.slip_during_lift_m > succ.max_lift_slip:
            reasons.append(f"object slipped up to {beyond(metrics.slip_during_lift_m * 1e3, succ.max_lift_slip * 1e3)} mm "
                           "relative to the palm during the lift "
                           f"(allowed {mm(succ.max_lift_slip)} mm, max_lift_slip)")
        if metrics.rotation_during_lift_rad is not None and metrics.rotation_during_lift_rad > succ.max_lift_rotation:
            lift_turn = beyond(np.degrees(metrics.rotation_during_lift_rad), np.degrees(succ.max_lift_rotation))
            reasons.append(f"object turned up to {lift_turn}° relative to the palm "
                           f"during the lift (allowed {np.degrees(succ.max_lift_rotation):.1f}°, max_lift_rotation = "
                           f"{succ.max_lift_rotation:.4g} rad)")
        turn = metrics.rotation_during_hold_rad
        if v.durations["hold"] > 0 and turn > succ.max_rotation:
            reasons.append(f"object turned {beyond(np.degrees(turn), np.degrees(succ.max_rotation))}° relative to the palm "
                           "during the hold "
                           f"(allowed {np.degrees(succ.max_rotation):.1f}°, max_rotation = {succ.max_rotation:.4g} rad)")
        if deepest > succ.max_penetration:
            reasons.append(f"a rigid contact (a bone, the palm or the table) penetrated the object {mm(deepest, 2)} mm "
                           f"(allowed {mm(succ.max_penetration)} mm)")
        hand = v.sim.hand
        for f, depth in metrics.pad_penetration_m.items():
            pulp = float(hand.pulp[hand.index(f)])
            if depth > pulp:
                reasons.append(f"the {f}'s pad sank {mm(depth, 2)} mm into the object, deeper than its pulp "
                               f"({mm(pulp)} mm: bone would meet it)")
        return reasons


@dataclass(frozen=True)
class GraspMetrics:
    """What a grasp measured, one simulation (``summary.json``'s ``metrics``; docs/grasping.md).

    Attributes:
        lift_m: the object's rise from its start to the end of the hold [m].
        slip_during_hold_m, rotation_during_hold_rad: its largest motion relative to the palm
            during the hold [m], [rad].
        before_contact: how far it moved and turned before the hand first touched it.
        contacts: the hand's contacts with it at the end of the hold (finger, link, force, normal).
        normal_force_n: each finger's and the palm's normal force on it [N] at the end of the
            squeeze, the lift and the hold, and averaged over the lift's last ``LIFT_WINDOW``.
        contacts_per_link: those contacts counted by link.
        fingers_without_contact: planned fingers off the object at the end of the hold.
        slip_during_lift_m: its largest motion relative to the palm over the lift, from the lift's
            start [m] (None: no lift), less any motion towards a palm that bears on it at the lift's end.
        rotation_during_lift_rad: its largest turn relative to the palm over the lift, from the
            lift's start [rad] (None: no lift).
        seated_during_lift_m: how far the lift drew it towards a palm that bears on it at the
            lift's end [m]: the grasp seating it, as a power grasp draws an object into the palm,
            not the object sliding through the fingers (0: the palm does not bear on it; None: no lift).
        table_force_max_n: the hand's largest total normal force on the table over the run [N].
        finger_force_max_n: every two fingers that pressed each other, their largest total normal
            force on each other over the run [N] ("index and middle": 1.2, say; none: they never touched).
        object_pressed_max_n: the most the hand pressed the object into the table, beyond its
            weight, while touching it (its contacts' normal force on the table less its weight) [N];
            reported, not part of ``ok`` (fingers closing on an object told 1 cm off press it with
            7-9 N: what a person does too; how much an object bears is its own).
        max_penetration_m: the deepest contact with it of a rigid part: a bone (a finger's
            proximal or middle link), the palm or the table [m].
        pad_penetration_m: how deep each finger's pad (a compliant pulp) sank into it and stayed for
            ``PAD_DEPTH_WINDOW`` (a reaction time) [m].
        coupling_max_error_rad: each finger's largest |θ3 - λ θ2| [rad].
        ik_unconverged: control ticks on which an IK row did not converge.
        perturbation: the perturbation trials after the hold (None: not run).
        recentred_m: the palm's re-centring (x, y) [m] (None: it did not move).
        recentred_turn_rad: its turn about the vertical with the object sensed [rad] (None: it did not turn).
        grip_scale: how much the felt load raised the planned grip by the end of the hold (1: not
            at all; ``handsim/grasp/grip.py``).
        felt_load_n: the load the hand felt at the end of the hold, filtered [N] (None: never felt).
    """

    lift_m: float
    slip_during_hold_m: float
    rotation_during_hold_rad: float
    before_contact: dict[str, float]
    contacts: list[dict[str, Any]]
    normal_force_n: dict[str, dict[str, float]]
    contacts_per_link: dict[str, int]
    fingers_without_contact: list[str]
    slip_during_lift_m: float | None
    rotation_during_lift_rad: float | None
    seated_during_lift_m: float | None
    table_force_max_n: float
    finger_force_max_n: dict[str, float]
    object_pressed_max_n: float
    max_penetration_m: float
    pad_penetration_m: dict[str, float]
    coupling_max_error_rad: dict[str, float]
    ik_unconverged: int
    perturbation: dict[str, dict[str, Any]] | None
    recentred_m: list[float] | None
    recentred_turn_rad: float | None
    grip_scale: float
    felt_load_n: float | None

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


@dataclass
class GraspOutcome:
    """One simulation's result: its verdict, metrics and phases (``targets`` in the summary)."""

    ok: bool
    reasons: list[str]
    metrics: GraspMetrics
    phases: list[dict[str, Any]]
    sim_s: float
    failed: bool = False  # the physics diverged (a reason says where)


