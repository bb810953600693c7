"""Grasp variants stepped together in a ``mujoco.batch.Batch``: the loop that composes the parts.

Each control tick: the schedule says where every simulation is; the closed loop reads the contact
sensors and moves targets (and may hold a simulation's schedule); the batched IK turns the targets
of the simulations whose targets moved into servo commands; the batch steps; the health check
retires diverged simulations; the monitor records; hooks (the recording, a benchmark's input log)
see the tick before and after the step. After the last tick, the perturbation test. As
dm_control's composer has the environment own the loop and tasks hook into it, ``run`` owns the
loop and reads in one screen; each part is its own module with its own tests.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any, Protocol

import mujoco
import mujoco.batch
import numpy as np

from handsim.grasp.closed_loop import FORCE_DEADBAND, PALM_RISE, ClosedLoop
from handsim.grasp.fingers import FingerRows
from handsim.grasp.grip import GRIP_MAX, LOAD_LAG, LoadCoupling
from handsim.grasp.health import Health
from handsim.grasp.monitor import GraspMonitor, GraspOutcome
from handsim.grasp.phases import CLOSE, HOLD, PHASES
from handsim.grasp.planner import table_top
from handsim.grasp.schedule import Schedule
from handsim.grasp.state import BatchState
from handsim.grasp.touch import Sensing, Touch, sensing_key
from handsim.grasp.variant import GraspVariant
from handsim.physics.batching import batch_of, mocap_between, start_from
from handsim.physics.quat import quat_multiply
from handsim.physics.sensors import ContactSensors
from ik import make_solver

__all__ = ["GraspBatch", "BatchHook", "STEP_CHUNK"]

STEP_CHUNK = 500  # physics steps stepped between two checks for a signal (a hand's 500 steps: ~50 ms)


class BatchHook(Protocol):
    """What sees a batch's ticks from outside: ``start`` once, then every tick ``before_step``
    (the commands written) and ``after_step`` (the state stepped and recorded), ``finish`` last."""

    def start(self, batch: GraspBatch) -> None: ...

    def before_step(self, k: int) -> None: ...

    def after_step(self, k: int) -> None: ...

    def finish(self) -> None: ...


class GraspBatch:
    """Variants stepped together: one schedule, one closed loop, one IK, one monitor.

    Args:
        variants: variants with equal ``batch_key()``.
        threads: MuJoCo's threads across simulations (0: all cores).
    """

    def __init__(self, variants: Sequence[GraspVariant], threads: int = 1) -> None:
        if not variants:
            raise ValueError("a batch needs at least one variant")
        if len({v.batch_key() for v in variants}) != 1:
            raise ValueError("variants of one batch must share their model layout, timestep, tick and IK settings")
        self.variants = list(variants)
        self.nsim = n = len(variants)
        v0 = variants[0]
        self.threads = threads
        self.batch = batch_of([v.sim.model for v in variants], threads)
        self.steps_per_tick = v0.steps_per_tick
        self.timestep = float(v0.sim.model.opt.timestep)
        self.hand = v0.sim.hand
        self.rows = rows = FingerRows.of(variants)
        ik = v0.config.ik
        self.solver = make_solver(ik.solver, [v.sim.fingers[k] for v in variants for k in v.active_idx],
                                  tolerance=ik.tolerance, error=ik.error, max_iterations=ik.max_iterations,
                                  row_seeds=rows.seeds)
        # Part of planning: the solver starts on the open pose, the first tick's targets (for the
        # neural IK a cold start of ~100 iterations), so that the control loop starts warm.
        self.solver.warm_up(np.concatenate([v.schedule[0][2][0] for v in variants]))
        self.budget = min(v0.config.motion.ik_iterations, ik.max_iterations)  # learning iterations per tick
        self.schedule = Schedule(variants, rows.sim)
        self.sensors = ContactSensors(v0.sim.model, v0.sim.finger_names)
        self.touch = Touch(self.sensors, _sensing(variants))
        self.health = Health(np.array([v.sim.max_penetration for v in variants]), self.timestep, self.steps_per_tick)
        self.alive = np.ones(n, dtype=bool)
        self.tick = 0  # the control tick in progress
        self.ik_ticks: list[float] = []  # wall time of each IK-phase tick's IK [s] (0 where none ran)
        self.ik_moving: list[bool] = []

    # -- the loop ---------------------------------------------------------------------------------
    def _turn_palm(self, sims: np.ndarray) -> None:
        """Simulations ``sims``' palms turned about the vertical through the object sensed by the
        re-centring's turn (``ClosedLoop.turn`` about ``ClosedLoop.pivot``): the position written
        this tick, and the orientation planned."""
        st, loop = self.state, self.loop
        a = loop.turn[sims]
        c, s = np.cos(a), np.sin(a)
        d = st.mocap_pos[sims, 0, :2] - loop.pivot[sims]
        st.mocap_pos[sims, 0, 0] = loop.pivot[sims, 0] + c * d[:, 0] - s * d[:, 1]
        st.mocap_pos[sims, 0, 1] = loop.pivot[sims, 1] + s * d[:, 0] + c * d[:, 1]
        about_z = np.zeros((len(sims), 4))
        about_z[:, 0], about_z[:, 3] = np.cos(a / 2), np.sin(a / 2)
        st.mocap_quat[sims, 0] = quat_multiply(about_z, self._palm_quat[sims])

    def run(self, check: Callable[[], None] = lambda: None, hooks: Sequence[BatchHook] = (), timing: Any = None,
            on_tick: Callable[[float], None] | None = None) -> list[GraspOutcome]:
        """Run every simulation to the end of its schedule, then the perturbation test.

        Args:
            check: called every tick; raises ``Interrupted`` to stop (``in_progress`` then says
                where each simulation was).
            hooks: see the ticks (``BatchHook``): a run's recording, a benchmark's input log.
            timing: a ``Timing`` to add the wall times of the step, the IK, the touch, the closed
                loop, the monitor and the health checks to.
            on_tick: called every 10 ticks with the fraction of the ticks done (a sweep's progress).
        """
        self._start(hooks)
        sched, st, loop = self.schedule, self.state, self.loop
        plan = sched.tick_plan()  # the tick in progress, as the closed loop reads it
        k, longest = -1, sched.longest
        while True:
            k += 1
            check()
            if on_tick is not None and k % 10 == 0:
                on_tick(k / longest)
            live = sched.running() & self.alive
            if not live.any():
                break
            self.tick = k
            moving = sched.moving_now() & live
            if loop.any and k > 0:
                t0, read = time.perf_counter(), self.touch.spent
                self.touch.feel(k)
                changed, wait = loop.update(k, plan, self.touch, live, self._frames, self._tips)
                sched.hold(wait)
                moving |= changed
                if timing is not None:  # the touch is read when the loop first asks for it
                    read = self.touch.spent - read
                    timing.touch += read
                    timing.loop += time.perf_counter() - t0 - read
            palm_was = st.mocap_pos[:, 0].copy(), st.mocap_quat[:, 0].copy()  # the last tick's target
            if live.all():
                st.mocap_pos[:, 0] = sched.palm_now() + loop.palm_offset
            else:
                idx = np.flatnonzero(live)
                st.mocap_pos[idx, 0] = sched.palm_now()[idx] + loop.palm_offset[idx]
            turned = np.flatnonzero(live & (loop.turn != 0.0))
            if len(turned):
                self._turn_palm(turned)
            self._command(moving, timing)
            for h in hooks:
                h.before_step(k)
            self._step(live, timing, check, palm_was)
            t0 = time.perf_counter()
            self.monitor.record(k, live, sched.phase_now, st, self.sensors)
            if timing is not None:
                timing.monitor += time.perf_counter() - t0
            self._end_phases(live & sched.last_now())
            for h in hooks:
                h.after_step(k)
            self._phase_done = sched.phase_now.copy()  # where each simulation was (an interrupt reports it)
            sched.advance()
        self.monitor.finish()
        for h in hooks:
            h.finish()
        from handsim.grasp.evaluation import perturb

        # (an object the hand no longer touches at the end of the hold has nothing to be pushed out
        # of: its trials are not run, metrics.perturbation is None, the verdict says why)
        tested = [i for i in range(self.nsim) if i not in self.health.failed
                  and self.variants[i].config.evaluation.perturbation and sched.length[i] > 0 and self.monitor.contacts[i]]
        self.perturbation = perturb(self, tested, self.threads, check)
        return self._outcomes()

    def _start(self, hooks: Sequence[BatchHook]) -> None:
        """Every simulation at its start state, every part at its start."""
        start_from(self.batch, [(v.sim.model, v.start) for v in self.variants])
        self.state = st = BatchState.bind(self.batch)
        self.sensors.bind(st.sensordata)
        self.schedule.start()
        self.loop = ClosedLoop(self.rows, [v.perceived for v in self.variants],
                               np.array([v.config.grasp.recentre for v in self.variants]),
                               np.array([v.gap[1] <= PALM_RISE for v in self.variants]),
                               np.array([max(1, round(v.config.sensing.reaction_time * v.config.motion.control_rate))
                                         for v in self.variants]), self._coupling(),
                               np.array([v.gap[1] > PALM_RISE and v.plan.approach.name == "top"
                                         for v in self.variants]),
                               np.array([v.config.sensing.normal_noise for v in self.variants]))
        self._palm_quat = st.mocap_quat[:, 0].copy()  # each palm's orientation as planned (the re-centring turns it)
        self.health.start(st.time)
        self.alive[:] = True
        self.phases: list[list[dict[str, Any]]] = [[] for _ in range(self.nsim)]
        self.monitor = GraspMonitor(self.variants, self.schedule.longest)
        self.monitor.start(st.xpos[:, self.variants[0].object_body].copy(), st.xquat[:, self.variants[0].object_body].copy())
        self.scratch = mujoco.MjData(self.variants[0].sim.model)  # a simulation's whole MjData, read at phase ends
        self._phase_done = self.schedule.phase_now.copy()
        for h in hooks:
            h.start(self)

    def _coupling(self) -> LoadCoupling:
        """The grip's coupling to the felt load over the batch's rows: each simulation's grip may
        rise until its strongest pressing finger presses with ``GRIP_MAX`` (``[grasp]
        load_coupling = false``: not at all), from the load its plan was sized for over the one
        it expects to feel (``GraspVariant.load`` over ``expected_load``)."""
        top = np.ones(self.nsim)
        for i, v in enumerate(self.variants):
            pressing = [fp.force for fp in v.plan.fingers.values() if not fp.balancing]
            if v.config.grasp.load_coupling and pressing:
                top[i] = GRIP_MAX / max(max(pressing), 1e-9)
        tick = np.array([1.0 / v.config.motion.control_rate for v in self.variants])
        margin = np.array([v.load / max(v.expected_load, 1e-12) for v in self.variants])
        return LoadCoupling(self.rows.sim, self.rows.force, np.array([v.perceived.friction for v in self.variants]), margin,
                            top, tick / (tick + LOAD_LAG), FORCE_DEADBAND)

    def _frames(self, sims: np.ndarray, fingers: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The plane frames of rows (simulation, finger) now: origins (r, 3), world-from-plane (r, 3, 2)."""
        base = self.hand.bases[fingers]
        return self.hand.plane_frames_at(self.state.xpos[sims, base], self.state.xmat[sims, base], fingers=fingers)

    def _tips(self, sims: np.ndarray, fingers: np.ndarray) -> np.ndarray:
        """The fingertips of rows (simulation, finger) now, in the world (r, 3) [m]."""
        return self.state.site_xpos[sims, self.hand.tip_sites[fingers]]

    def _command(self, moving: np.ndarray, timing: Any) -> None:
        """The IK over every simulation's rows, and the commands of the simulations whose targets
        moved (a row whose target did not move stops at once, where it was). No IK on a tick
        where no target moved: the last solutions stand."""
        if not moving.any():
            if self.schedule.phase_now[0] >= CLOSE:
                self.ik_ticks.append(0.0)
                self.ik_moving.append(False)
            return
        t0 = time.perf_counter()
        res = self.solver.track(self.loop.targets(self.schedule.targets_now()), budget=self.budget)
        dt = time.perf_counter() - t0
        rows = self.rows
        sel = moving[rows.sim]
        rs = rows.sim[sel]
        ctrl = self.state.ctrl
        ctrl[rs, rows.actuators[sel, 0]] = res.theta[sel, 0] * rows.scale[sel, 0]
        ctrl[rs, rows.actuators[sel, 1]] = res.theta[sel, 1] * rows.scale[sel, 1]
        if not res.all_converged:
            np.add.at(self.monitor.unconverged, rs, ~res.converged[sel])
        if timing is not None:
            timing.ik += dt
        self.ik_ticks.append(dt)
        self.ik_moving.append(True)

    def _step(self, live: np.ndarray, timing: Any, check: Callable[[], None],
              palm_was: tuple[np.ndarray, np.ndarray]) -> None:
        """One tick of physics for the live simulations, then their health (diverged ones retired).

        The palm's target goes from where it was (``palm_was``: positions and orientations) to this
        tick's over the tick's physics steps,
        a step at a time, as an arm carries a hand: written once a tick, the target jumps ~1 mm
        in the lift, the palm's weld yanks the hand at each jump and the grip's contacts relax
        over the rest of the tick, so that the touch read at the tick's end felt about half the
        load the hand carried (measured on the can: 1.95 N for 3.4 N through the lift;
        docs/grasping.md). A tick where no palm moves is stepped in calls of up to ``STEP_CHUNK``
        steps (the same steps, fewer calls). ``check`` runs every ``STEP_CHUNK`` steps of a long
        tick (a tiny timestep): a signal is honoured within a chunk."""
        st, every = self.state, bool(live.all())
        sims = np.flatnonzero(live)
        ids: Any = slice(None) if every else sims  # a view when every simulation steps
        t0 = time.perf_counter()
        errors: dict[int, str] = {}
        stepping: Any = None if every else sims
        p0, q0 = palm_was
        p1, q1 = st.mocap_pos[:, 0].copy(), st.mocap_quat[:, 0].copy()
        n = self.steps_per_tick
        # where no palm moves this tick (the close, the squeeze, the hold) the steps go in calls of up
        # to STEP_CHUNK: the same steps, fewer calls; else one step a call, the target moved between
        still = bool((p0[sims] == p1[sims]).all() and (q0[sims] == q1[sims]).all())
        done = 0
        while done < n:
            if stepping is not None and not len(stepping):
                break
            k = min(n - done, STEP_CHUNK) if still else 1
            if not still:
                st.mocap_pos[:, 0], st.mocap_quat[:, 0] = mocap_between(p0, q0, p1, q1, (done + 1) / n)
            try:
                # the sensors current after the tick's last step only (as mj_step1 makes them): a stage
                # computed after an earlier step would be computed again, the palm's target having moved
                self.batch.step(stepping, nstep=k,
                                stage=mujoco.mjtStage.mjSTAGE_VEL if done + k == n else mujoco.mjtStage.mjSTAGE_NONE)
            except mujoco.batch.SimulationError as exc:  # the others stepped on: they go on
                for i in exc.ids:
                    errors[int(i)] = self.batch.error(int(i)).strip()
                stepping = np.setdiff1d(sims, list(errors))
            done += k
            if done % STEP_CHUNK == 0 and done < n:
                check()
        t1 = time.perf_counter()
        if timing is not None:
            timing.step += t1 - t0
        self.health.stepped(ids, errors)
        any_deep = self.sensors.any_deepest
        sens = st.sensordata
        bad = self.health.check(sims, ids, st.time[ids], st.qpos[ids], st.qvel[ids], sens[ids, any_deep] > 0,
                                -sens[ids, any_deep + 1])
        for i in bad:
            st.time[i] = self.health.expected[i]  # the clock the simulation reached
            self.phases[i].append(self._phase_result(i, int(self.schedule.phase_now[i]), complete=False))
        self.alive[bad] = False
        live[bad] = False
        if timing is not None:
            timing.health += time.perf_counter() - t1

    def _end_phases(self, ending: np.ndarray) -> None:
        """The simulations whose phase ends this tick: its entry of the summary, MuJoCo's warnings,
        and at the end of the hold the contacts."""
        sims = np.flatnonzero(ending)
        if not len(sims):
            return
        phase = self.schedule.phase_now[sims]
        for i, p in zip(sims, phase):
            self.phases[i].append(self._phase_result(int(i), int(p), complete=True))
        bad = self.health.phase_end(self.batch, sims, [PHASES[p].name for p in phase], self.scratch, self.state.time[sims])
        for i, p in zip(sims, phase):
            if p == HOLD:  # its whole state: its contacts
                self.batch.get_data(int(i), self.scratch)
                self.monitor.record_contacts(int(i), self.variants[int(i)].sim.model, self.scratch,
                                             self.hand.parts())
        self.alive[bad] = False

    # -- results ----------------------------------------------------------------------------------
    def in_progress(self) -> list[list[dict[str, Any]]]:
        """After an interrupt: each simulation's phases so far, the one in progress marked incomplete."""
        for i, ph in enumerate(self.phases):
            p = int(self._phase_done[i])
            if i not in self.health.failed and p >= 0 and not (ph and ph[-1]["phase"] == PHASES[p].name):
                ph.append(self._phase_result(i, p, complete=False))
        return self.phases

    def _phase_result(self, i: int, phase: int, complete: bool) -> dict[str, Any]:
        """A phase's entry of the summary's ``targets``: where it ended (or was stopped)."""
        st, v = self.state, self.variants[i]
        return {"phase": PHASES[phase].name, "complete": complete, "t_end_s": float(st.time[i]),
                "object_m": st.xpos[i, v.object_body].tolist(), "palm_m": st.xpos[i, v.palm_body].tolist(),
                "palm_target_m": st.mocap_pos[i, 0].tolist()}

    def _outcomes(self) -> list[GraspOutcome]:
        out = []
        failed = self.health.failed
        for i, v in enumerate(self.variants):
            metrics = self.monitor.metrics(i, float(self.state.xpos[i, v.object_body, 2]), self.perturbation.get(i),
                                           self.loop.recentred(i), self.loop.grip(i),
                                           self.loop.turned(i))
            reasons = [failed[i]] if i in failed else self.monitor.verdict(i, metrics)
            out.append(GraspOutcome(not reasons, reasons, metrics, self.phases[i], float(self.state.time[i]),
                                    failed=i in failed))
        return out

    def final_data(self, i: int, data: mujoco.MjData) -> mujoco.MjData:
        """Simulation i's whole MjData at the end (contacts included), written into ``data``, its
        derived fields brought level with its state by ``mj_forward`` (the batch steps with
        ``stage=mjSTAGE_VEL``, which leaves the constraint forces of the step before beside the
        contacts of the state reached)."""
        self.batch.get_data(i, data)
        mujoco.mj_forward(self.variants[i].sim.model, data)
        return data


def _sensing(variants: Sequence[GraspVariant]) -> Sensing:
    """Each variant's ``[sensing]``, its noise key from its seed, and the table it knows of: a felt
    point within three standard deviations of its position noise and the penetration bound of the
    table's top may be the table's."""
    cfg = [v.config.sensing for v in variants]
    pos = np.array([c.position_noise for c in cfg])
    return Sensing(threshold=np.array([c.threshold for c in cfg]), force_noise=np.array([c.force_noise for c in cfg]),
                   position_noise=pos, normal_noise=np.array([c.normal_noise for c in cfg]),
                   keys=np.array([sensing_key(v.scenario.seed) for v in variants], dtype=np.uint64),
                   table_top=np.array([table_top(v.sim) for v in variants]),
                   table_band=3.0 * pos + np.array([v.config.success.max_penetration for v in variants]))
