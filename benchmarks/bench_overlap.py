"""Can the machine's second core hide the grasp's IK and metrics behind its physics?

    python benchmarks/bench_overlap.py [scenario]

The grasp's controller is feed-forward: its palm and fingertip targets are functions of time, so
the servo targets of a stretch of ticks can be computed (the per-tick neural IK, warm-started as
in the run) while the previous stretch is simulated. ``mujoco.mj_step`` holds Python's GIL, so
such overlap needs ``mujoco.rollout``, which releases it. This experiment runs the same work, in
chunks of 50 ticks, both serially and pipelined on two threads (physics in a worker, IK and a
per-tick metrics replay with ``mj_forward`` in the main thread), and prints both wall times. It
is not the runner (no recording, no checks); it measures what a pipelined runner could gain.
"""

from __future__ import annotations

import sys
import time
from concurrent.futures import ThreadPoolExecutor

import mujoco
import numpy as np
from bench_grasp import FULL, start_state  # the run's start state, as bench_grasp replays it
from mujoco import rollout

from handsim.grasp import GraspTask
from handsim.paths import SCENARIOS_DIR
from handsim.scenario import load_scenario

CONTROL = mujoco.mjtState.mjSTATE_CTRL | mujoco.mjtState.mjSTATE_MOCAP_POS
CHUNK = 50  # control ticks per rollout


class Experiment:
    def __init__(self, name: str) -> None:
        self.task = task = GraspTask(load_scenario(SCENARIOS_DIR / f"{name}.toml"))
        self.m = task.sim.model
        self.state0 = start_state(task)  # the run's start state
        self.chunks = [(phase, palm[a : a + CHUNK], desired[a : a + CHUNK])
                       for phase, palm, desired in task.phase_paths() for a in range(0, len(palm), CHUNK)]
        self.last: np.ndarray | None = None
        self.rollout_data = mujoco.MjData(self.m)
        self.replay = mujoco.MjData(self.m)

    def controls(self, chunk: tuple) -> np.ndarray:
        """(steps, nu + 3) servo and mocap targets of a chunk, from the per-tick neural IK."""
        phase, palm, desired = chunk
        task, spt, nu = self.task, self.task.steps_per_tick, self.m.nu
        out = np.empty((len(palm) * spt, mujoco.mj_stateSize(self.m, CONTROL)))
        d = task.sim.data  # only its ctrl is written here: the physics runs in its own data
        for k in range(len(palm)):
            if phase not in ("settle", "descend") and (self.last is None or not np.array_equal(desired[k], self.last)):
                theta = task._open.copy()
                theta[task._active_idx] = task.solver.track(desired[k]).theta[:, :2]
                task.sim.command(theta)
                self.last = desired[k]
            out[k * spt : (k + 1) * spt, :nu] = d.ctrl
            out[k * spt : (k + 1) * spt, nu : nu + 3] = palm[k]
        return out

    def physics(self, state: np.ndarray, control: np.ndarray, warm: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        states, _ = rollout.rollout(self.m, self.rollout_data, state, control, control_spec=CONTROL,
                                    initial_warmstart=warm)
        return states[0], self.rollout_data.qacc_warmstart.copy()

    def metrics(self, states: np.ndarray) -> float:
        """Deepest contact over the chunk's ticks, each state replayed with mj_forward."""
        deepest = 0.0
        for k in range(self.task.steps_per_tick - 1, len(states), self.task.steps_per_tick):
            mujoco.mj_setState(self.m, self.replay, states[k], FULL)
            mujoco.mj_forward(self.m, self.replay)
            if self.replay.ncon:
                deepest = max(deepest, -float(self.replay.contact.dist.min()))
        return deepest

    def serial(self) -> float:
        t0 = time.perf_counter()
        state, warm = self.state0, None
        for chunk in self.chunks:
            states, warm = self.physics(state, self.controls(chunk), warm)
            self.metrics(states)
            state = states[-1]
        return time.perf_counter() - t0

    def pipelined(self) -> float:
        t0 = time.perf_counter()
        with ThreadPoolExecutor(1) as pool:
            future = pool.submit(self.physics, self.state0, self.controls(self.chunks[0]), None)
            previous = None
            for i in range(1, len(self.chunks) + 1):
                upcoming = self.controls(self.chunks[i]) if i < len(self.chunks) else None  # beside the physics
                if previous is not None:
                    self.metrics(previous)
                states, warm = future.result()
                previous = states
                if upcoming is not None:
                    future = pool.submit(self.physics, states[-1], upcoming, warm)
            self.metrics(previous)
        return time.perf_counter() - t0


def main() -> None:
    name = sys.argv[1] if len(sys.argv) > 1 else "power_grasp_cylinder"
    sys.setswitchinterval(2e-4)  # let the worker take the GIL back promptly between rollouts
    rows = []
    for mode in ("serial", "pipelined") * 5:
        rows.append((mode, getattr(Experiment(name), mode)()))  # a fresh task each: the same IK from the start
    print(f"{name}: IK, physics and a per-tick metrics replay, in chunks of {CHUNK} ticks (best of 5 each, interleaved)")
    print(f"| {'mode':<10} | {'wall [ms]':>9} |")
    print(f"|{'-' * 12}|{'-' * 11}|")
    best = {mode: min(w for m, w in rows if m == mode) for mode in ("serial", "pipelined")}
    for mode, wall in best.items():
        print(f"| {mode:<10} | {wall * 1e3:>9.1f} |")
    print(f"pipelined / serial = {best['pipelined'] / best['serial']:.2f}")


if __name__ == "__main__":
    main()
