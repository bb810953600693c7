"""Grasp variants stepped together in a mujoco.batch.Batch: one controller (the batched IK, the
closed loop), one monitor, (nsim, ...) arrays; the recording of simulation 0."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import mujoco
import mujoco.batch
import numpy as np

from handsim.grasp.monitor import GraspMonitor, GraspOutcome
from handsim.grasp.phases import _CLOSE, _HOLD, _LIFT, _PHASE_INDEX, _SQUEEZE, PHASES, min_jerk
from handsim.grasp.variant import GraspVariant
from handsim.physics.batching import batch_of, start_from
from handsim.physics.sensors import _SLOT, CONTACT_SLOTS, OFF_FORCE, OFF_NORMAL, OFF_POS, contact_addresses
from ik import NeuralIK, make_solver

if TYPE_CHECKING:  # rerun only where a run records (a sweep's batches do not): imported there
    from handsim.io.recording import Recorder


FINGER_COLOURS = {"index": (220, 60, 60), "middle": (60, 170, 60), "ring": (60, 90, 220), "little": (200, 150, 30),
                  "thumb": (170, 60, 200)}
# the closed loop's force regulation: target motion per newton short of the planned force, per
# tick [m/N] (the servo-held fingertip is a spring of ~1 kN/m: a fifth of the error per tick),
# its largest step per tick and its largest offset from where the finger stopped [m]
FORCE_GAIN, STEP_MAX, OFFSET_MAX = 4e-4, 5e-4, 0.015
FORCE_DEADBAND = 0.05  # a force within 5% of the plan is left as it is
# re-centring on the first touch: the palm moves by where the object was sensed over
# RECENTRE_TICKS, by at most RECENTRE_MAX [m] a side (a palm on the object rising by PALM_RISE [m]
# meanwhile), the touching fingers backed off by BACKOFF [m] along their pressing directions
RECENTRE_TICKS, RECENTRE_MAX, PALM_RISE, BACKOFF = 15, 0.02, 0.004, 0.004
RECENTRE = True  # the first touch re-centres the palm (bench_closed_loop.py measures it switched off)
REACH_MARGIN = 5e-4  # [m] closed-loop targets keep this far inside a finger's reach
WAIT_MAX = 50  # ticks the closed loop may hold a simulation's schedule, in all (0.5 s at 100 Hz)
SEEK_LEAD = 0.003  # [m] how far ahead of its tip a finger seeking the object has its target
RESUME_STEP = 2.5e-4  # [m] a tick: how fast the fingers go back to their plan after a re-centring
RECENTRE_MIN = 0.002  # [m] an object sensed nearer than this to where it was perceived is left alone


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
        self.nsim = len(variants)
        models = [v.sim.model for v in variants]
        self.threads = threads
        self.batch = batch_of(models, threads)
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
        self.row_scale = sim0._ctrl_scale[self.row_finger]  # (R, 2) command per radian (a tendon's length)
        kind, tol, error, max_iter = v0.ik_key
        fingers = [v.sim.fingers[k] for v in variants for k in v.active_idx]  # per IK row
        # each row's reach (the tip's distance from its MCP axis, fixed by θ2 alone), less REACH_MARGIN
        self.row_reach = np.array([f.reach_range for f in fingers]) + np.array([REACH_MARGIN, -REACH_MARGIN])
        self.solver = make_solver(kind, fingers, tolerance=tol,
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
        self.row_inward = np.concatenate([v.planned_inward for v in variants])  # (R, 2)
        self.row_touched = np.zeros(len(self.row_sim), dtype=bool)  # has touched since the close began
        # re-centring, per simulation (closed loop): the palm's shift towards where
        # the object was sensed, and when it began (-1: not yet)
        self.recentre_on = np.array([v.closed_loop and RECENTRE for v in variants])
        # palms planned within PALM_RISE of the object rise while they re-centre (else they drag it)
        self.palm_on_object = np.array([v.config.grasp.gap[1] <= PALM_RISE for v in variants])
        self.recentre_at = np.full(self.nsim, -1)
        self.shift_goal = np.zeros((self.nsim, 3))
        self.shift = np.zeros((self.nsim, 3))
        self.row_resuming = np.zeros(len(self.row_sim), dtype=bool)  # going back to its plan after a re-centring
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
        # room for the closed loop's waits: a schedule held WAIT_MAX ticks at most
        t_max = int(self.n_ticks.max()) + (WAIT_MAX if any(v.closed_loop for v in self.variants) else 0)
        self.waited = np.zeros(n, dtype=int)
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
        start_from(self.batch, [(v.sim.model, v.start) for v in self.variants])  # each from its start state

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
        xquat_all, xmat_all, sites = b.bind("xquat"), b.bind("xmat"), b.bind("site_xpos")
        mon.start(xpos[:, ob].copy(), xquat_all[:, ob].copy())
        finger_of_body = {int(b): n for n, links in zip(v0.sim.finger_names, v0.sim.link_bodies())
                          for b in links} | {pb: "palm"}
        qadr = v0.sim._qadr  # (F, 3)
        m0 = v0.sim.model
        contact_adr = contact_addresses(m0, v0.sim.finger_names)
        # (F+1, K) where each slot's normal force is
        slot_normals = contact_adr[:, None] + OFF_FORCE + _SLOT * np.arange(CONTACT_SLOTS)[None, :]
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
        everyone = np.arange(n)
        scratch = mujoco.MjData(m0)  # a simulation's whole MjData, read at the end of each phase
        all_live = True
        half_step = 0.5 * self.timestep
        k = -1
        while k + 1 < int(self.n_ticks.max()):  # the closed loop's waits make schedules longer
            k += 1
            check()
            self._tick = k
            if on_tick is not None and k % 10 == 0:
                on_tick(k / int(self.n_ticks.max()))
            if not all_live or k >= int(self.n_ticks.min()):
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
            moving = self.moving[k] if all_live else self.moving[k] & live
            if self.row_closed.any() and k > 0:
                moving = moving | self._close_loop(k, sens, xpos, xmat_all, sites, contact_adr, live)
            mocap[ids, 0] = self.palm[k, ids] + self.shift[ids]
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
                self._frame(recorder, frames, k, t_now, sens[0, slot_normals].sum(axis=1), q[0], xpos[0],
                            xquat_all[0], sites[0], xmat_all[0])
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
        from handsim.grasp.evaluation import perturb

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
        moved = self.row_stopped | self.row_offset.any(axis=1)  # the plan's own targets are reachable
        if not moved.any():
            return base
        t = base + self.row_offset
        r = np.linalg.norm(t[moved], axis=1)
        # within reach: beyond it (a finger backed off or pressed past its straight pose) the neural
        # IK, whose θ2 = u2² has no gradient at 0, jumps instead of converging
        t[moved] *= (np.clip(r, self.row_reach[moved, 0], self.row_reach[moved, 1]) / np.maximum(r, 1e-12))[:, None]
        return t

    def _close_loop(self, k: int, sens: np.ndarray, xpos: np.ndarray, xmat: np.ndarray, site_xpos: np.ndarray,
                    contact_adr: np.ndarray, live: np.ndarray) -> np.ndarray:
        """The closed loop on the hand's contact sensors, for tick k: a finger that touches during
        the close stops there; the first touch re-centres the palm on the sensed object
        (``_recentre``), after which the fingers go back to their plan; in the squeeze and the lift
        a touching finger's target moves along the sensed contact normal so that its normal force
        approaches the planned one; the schedule waits for a re-centring and, at the squeeze's end,
        for every finger to touch (``_wait``); one that reached its squeeze target without touching
        closes further along its planned pressing direction. Returns the simulations whose targets
        changed."""
        rows = np.flatnonzero(self.row_closed & live[self.row_sim] & (self.phase[k, self.row_sim] >= _CLOSE))
        if not len(rows):
            return np.zeros(self.nsim, dtype=bool)
        sims, fingers = self.row_sim[rows], self.row_finger[rows]
        adr = contact_adr[fingers]  # the first slot of each row's finger sensor
        found = sens[sims, adr] > 0
        slots = adr[:, None] + _SLOT * np.arange(CONTACT_SLOTS)[None, :]
        force = sens[sims[:, None], slots + OFF_FORCE].sum(axis=1)  # (r,) the normal force [N]
        normal = sens[sims[:, None], adr[:, None] + OFF_NORMAL + np.arange(3)]  # (r, 3) slot 0's, from the finger into the object
        self.row_touched[rows[found]] = True
        changed_sims = self._recentre(k, rows, sims, adr, found, normal, sens, contact_adr[-1])
        ramping = (self.recentre_at[sims] >= 0) & (k - self.recentre_at[sims] <= RECENTRE_TICKS)
        found = found & ~ramping  # while the palm moves the fingers wait, backed off
        resume = self.row_resuming[rows]
        if resume.any():  # after a re-centring: towards the plan's target until touching or there
            r = rows[resume]
            self.row_resuming[r[found[resume]]] = False  # touching: it stops where it is
            r = r[~found[resume]]
            gap = self.targets[k, r] - self.row_stop[r]
            dist = np.linalg.norm(gap, axis=1)
            there = dist <= RESUME_STEP
            self.row_stop[r] += gap * np.minimum(1.0, RESUME_STEP / np.maximum(dist, 1e-12))[:, None]
            self.row_stopped[r[there]] = False
            self.row_resuming[r[there]] = False
            changed_sims = np.union1d(changed_sims, self.row_sim[r])
        # touching in the close: stop where the finger is (its current target)
        phase = self.phase[k, sims]
        new = found & ~self.row_stopped[rows] & (phase == _CLOSE)
        if new.any():
            r = rows[new]
            self.row_stop[r] = self.targets[k - 1, r]
            self.row_stopped[r] = True
        # in the squeeze and the lift, the planned force along the sensed normal, in the finger's
        # plane; in the hold the commands stand still (the held object comes to rest)
        regulate = found & ((phase == _SQUEEZE) | (phase == _LIFT))
        changed = new.copy()
        if regulate.any():
            r, sm, fg = rows[regulate], sims[regulate], fingers[regulate]
            _, axes = self._row_frames(sm, fg, xpos, xmat)
            push = np.einsum("rik,ri->rk", axes, normal[regulate])  # the normal in the plane
            err = self.row_force[r] - force[regulate]  # [N] short of the plan: push further in
            err[np.abs(err) < FORCE_DEADBAND * self.row_force[r]] = 0.0  # close enough: no new IK
            step = np.clip(FORCE_GAIN * err, -STEP_MAX, STEP_MAX)
            self.row_offset[r] = np.clip(self.row_offset[r] + step[:, None] * push, -OFFSET_MAX, OFFSET_MAX)
            changed[regulate] = step != 0.0
        # the schedule waits (WAIT_MAX ticks at most in all) while the palm re-centres or its fingers
        # go back to their plan, and at the squeeze's end until every finger touches; meanwhile, and
        # in the lift, a finger that reached its squeeze target without touching (the object is not
        # where the planner was told) closes further along its planned pressing direction until it
        # touches: its target SEEK_LEAD ahead of where its tip is (a target far ahead would strike
        # the object when it comes), bounded like the regulation's offset
        squeezed = (phase == _SQUEEZE) & self.last[k, sims]
        busy = (ramping | self.row_resuming[rows]) & (phase <= _SQUEEZE)
        self._wait(k, np.unique(sims[busy | (squeezed & ~found)]))
        seek = ~self.row_touched[rows] & ((phase == _LIFT) | squeezed) & ~ramping
        if seek.any():
            r = rows[seek]
            before = self.row_offset[r].copy()
            sm, fg = sims[seek], fingers[seek]
            origin, rot = self._row_frames(sm, fg, xpos, xmat)
            tip = np.einsum("rij,ri->rj", rot, site_xpos[sm, self.variants[0].sim._site[fg]] - origin)  # in the plane
            base = np.where(self.row_stopped[r, None], self.row_stop[r], self.targets[k, r])  # without its offset
            ahead = np.einsum("ri,ri->r", tip + SEEK_LEAD * self.row_inward[r] - base - before, self.row_inward[r])
            step = np.clip(ahead, 0.0, STEP_MAX)  # forward only, at most STEP_MAX a tick
            self.row_offset[r] = np.clip(before + step[:, None] * self.row_inward[r], -OFFSET_MAX, OFFSET_MAX)
            changed[seek] = np.any(self.row_offset[r] != before, axis=1)
        out = np.zeros(self.nsim, dtype=bool)
        out[sims[changed]] = True
        out[changed_sims] = True
        return out

    def _row_frames(self, sims: np.ndarray, fingers: np.ndarray, xpos: np.ndarray,
                    xmat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The plane frames of rows (simulation, finger) now: origins (r, 3), world-from-plane (r, 3, 2)."""
        sim = self.variants[0].sim
        base = sim._base[fingers]
        return sim.plane_frames_at(xpos[sims, base], xmat[sims, base], fingers=fingers)

    def _wait(self, k: int, sims: np.ndarray) -> None:
        """Hold these simulations' schedules one tick at tick k: its entries repeat at k + 1 (the
        palm and the plan's targets stay), the rest of the schedule comes a tick later."""
        sims = sims[self.waited[sims] < WAIT_MAX]
        if not len(sims):
            return
        for arr in (self.palm, self.phase, self.last, self.moving):
            arr[k + 1 :, sims] = arr[k:-1, sims]
        rows = np.flatnonzero(np.isin(self.row_sim, sims))
        self.targets[k + 1 :, rows] = self.targets[k:-1, rows]
        self.last[k, sims] = False
        self.moving[k + 1, sims] = False
        self.n_ticks[sims] += 1
        self.waited[sims] += 1

    def _recentre(self, k: int, rows: np.ndarray, sims: np.ndarray, adr: np.ndarray, found: np.ndarray,
                  normal: np.ndarray, sens: np.ndarray, palm_adr: int) -> np.ndarray:
        """Re-centre the palm on an object sensed where the planner was not told: on a simulation's
        first touch in the close or the squeeze, the sensed contact point and normal give the
        object's horizontal offset from its perceived pose (``GraspObject.offset_from_contact``: a
        sphere's centre, a cylinder's axis, a box's face); the palm then moves by it (min-jerk over
        RECENTRE_TICKS; a palm on the object rising PALM_RISE and back), every finger waiting where
        it is and the touching ones backed off along their pressing direction meanwhile; then they
        go back to their plan from the moved palm (``row_resuming``, RESUME_STEP a tick).
        Returns the simulations whose finger targets changed."""
        out: list[int] = []
        if not self.recentre_on.any():
            return np.array(out, dtype=int)
        phase = self.phase[k, sims]
        closing = (phase == _CLOSE) | (phase == _SQUEEZE)
        first = found & self.recentre_on[sims] & (self.recentre_at[sims] == -1) & closing
        if first.any():
            idx = np.flatnonzero(first)
            new_sims, at = np.unique(sims[idx], return_index=True)
            sel = idx[at]  # each simulation's first touching row
            pos = sens[sims[sel, None], adr[sel, None] + OFF_POS + np.arange(3)]
            goal = np.array([self._sensed_offset(int(i), int(f), p, nrm)
                             for i, f, p, nrm in zip(new_sims, self.row_finger[rows[sel]], pos, normal[sel])]).reshape(-1, 3)
            far = np.linalg.norm(goal, axis=1) >= RECENTRE_MIN
            self.recentre_at[new_sims[~far]] = -2  # sensed where planned: nothing to correct, ever
            new_sims, goal = new_sims[far], goal[far]
            self.shift_goal[new_sims] = np.clip(goal, -RECENTRE_MAX, RECENTRE_MAX)
            # a palm on the object (or planned within PALM_RISE of it) rises by PALM_RISE while it
            # moves: else it drags the object along
            on = (sens[new_sims, palm_adr] > 0) | self.palm_on_object[new_sims]
            self.shift_goal[new_sims, 2] = np.where(on, PALM_RISE, 0.0)
            self.recentre_at[new_sims] = k
            hold = np.flatnonzero(np.isin(self.row_sim, new_sims))  # every finger waits where it is
            self.row_stop[hold] = np.where(self.row_stopped[hold, None], self.row_stop[hold], self.targets[k - 1, hold])
            self.row_stopped[hold] = True
            # the touching ones back off along their pressing direction (tick_targets keeps it within reach)
            back = hold[self.row_touched[hold]]
            self.row_stop[back] -= BACKOFF * self.row_inward[back]
            out.extend(new_sims.tolist())
        # palms moving now (a finished move keeps its last shift)
        going = np.flatnonzero((self.recentre_at >= 0) & (k - self.recentre_at <= RECENTRE_TICKS))
        if len(going):
            s = np.clip((k - self.recentre_at[going]) / RECENTRE_TICKS, 0.0, 1.0)
            self.shift[going, :2] = min_jerk(s)[:, None] * self.shift_goal[going, :2]
            self.shift[going, 2] = np.sin(np.pi * s) * self.shift_goal[going, 2]  # up and back down
            done = going[k - self.recentre_at[going] == RECENTRE_TICKS]
            if len(done):  # the palm is there: the fingers go back to their plan, RESUME_STEP a tick
                r = np.flatnonzero(np.isin(self.row_sim, done))
                self.row_resuming[r] = True
                self.row_touched[r] = False
                out.extend(done.tolist())
        return np.array(sorted(set(out)), dtype=int)

    def _sensed_offset(self, i: int, finger: int, point: np.ndarray, normal: np.ndarray) -> np.ndarray:
        """Simulation i's object offset from its perceived pose (3,) [m], sensed by ``finger``'s
        contact at ``point`` with ``normal`` (from the finger into the object)."""
        v = self.variants[i]
        planned = v.plan.fingers[v.sim.finger_names[finger]].normal_world
        return v.perceived.offset_from_contact(point, normal, planned)

    def _command(self, k: int, moving: np.ndarray, ctrl: np.ndarray, timing: Any) -> None:
        """Tick k's IK over every simulation's rows; the commands of the simulations whose
        targets moved. (A row whose target did not move stops at once, where it was.)"""
        t0 = time.perf_counter()
        res = self.solver.track(self.tick_targets(k))
        dt = time.perf_counter() - t0
        sel = moving[self.row_sim]
        rs = self.row_sim[sel]
        ctrl[rs, self.row_act[sel, 0]] = res.theta[sel, 0] * self.row_scale[sel, 0]
        ctrl[rs, self.row_act[sel, 1]] = res.theta[sel, 1] * self.row_scale[sel, 1]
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
            metrics["recentred_m"] = self.shift_goal[i, :2].tolist() if self.recentre_at[i] >= 0 else None  # None: not moved
            reasons = [failed[i]] if i in failed else self.monitor.verdict(i, metrics)
            out.append(GraspOutcome(not reasons, reasons, metrics, phases[i], float(tbind[i]), failed=i in failed))
        return out

    def final_data(self, i: int, data: mujoco.MjData) -> mujoco.MjData:
        """Simulation i's whole MjData at the end (contacts included), written into ``data``, its
        derived fields brought level with its state by ``mj_forward`` (the batch steps with
        ``stage=mjSTAGE_VEL``, which leaves the constraint forces of the step before beside the
        contacts of the state reached)."""
        self.batch.get_data(i, data)
        mujoco.mj_forward(self.variants[i].sim.model, data)
        return data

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


