"""Where a grasp's physics step spends its time, and what the noslip post-solver costs.

    python benchmarks/bench_step.py [SCENARIO ...]

For each grasp scenario (default: the cylinder wrap and the pinch): the headless grasp (without its
perturbation test) logs its inputs; a bare ``mj_step`` loop replays them (as bench_grasp's bare loop)
with MuJoCo's timers read, once as the scene is and once with ``noslip_iterations = 0``, in this one
run. Prints each MuJoCo stage's share of the step, the solver's iterations a step, and the replay's
wall time without noslip over with it (the fastest of 3 each).
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # the repository: its packages, benchmarks included

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from benchmarks.bench_grasp import FULL, grasp_only, start_state  # noqa: E402
from benchmarks.inputs import InputLog  # noqa: E402
from handsim.config.scenario import load_scenario  # noqa: E402
from handsim.grasp import GraspTask  # noqa: E402
from handsim.paths import SCENARIOS_DIR  # noqa: E402
from handsim.runner import run_scenario  # noqa: E402

REPEATS = 3
STAGES = ("mjTIMER_POSITION", "mjTIMER_POS_COLLISION", "mjTIMER_VELOCITY", "mjTIMER_ACTUATION", "mjTIMER_CONSTRAINT",
          "mjTIMER_ADVANCE")


def replay(m: mujoco.MjModel, d: mujoco.MjData, state: np.ndarray, inputs: list) -> tuple[float, float]:
    """The bare loop from ``state``: (wall [s], mean solver iterations a step, noslip's included).
    MuJoCo's timers accumulate over calls: the caller reads them as differences."""
    mujoco.mj_setState(m, d, state, FULL)
    mujoco.mj_forward(m, d)
    iterations = 0
    t0 = time.perf_counter()
    for pos, quat, ctrl in inputs:
        d.ctrl[:] = ctrl[0]
        for p, q in zip(pos[:, 0], quat[:, 0]):
            d.mocap_pos[0], d.mocap_quat[0] = p, q
            mujoco.mj_step(m, d)
            iterations += int(d.solver_niter[0])
    return time.perf_counter() - t0, iterations / sum(len(pos) for pos, _, _ in inputs)


def main(names: list[str]) -> None:
    print("| scenario | " + " | ".join(s.removeprefix("mjTIMER_").lower() for s in STAGES)
          + " | iterations/step | without noslip / with |")
    print("|---" * (len(STAGES) + 3) + "|")
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            log = InputLog()
            run_scenario(grasp_only(name, Path(tmp)), Path(tmp) / name, show_progress=False, hooks=[log])
            task = GraspTask(load_scenario(SCENARIOS_DIR / f"{name}.toml"))
            m, d = task.sim.model, task.sim.data
            state = start_state(task)
            before = {s: d.timer[getattr(mujoco.mjtTimer, s)].duration for s in (*STAGES, "mjTIMER_STEP")}
            wall, its = min(replay(m, d, state, log.ticks) for _ in range(REPEATS))
            spent = {s: d.timer[getattr(mujoco.mjtTimer, s)].duration - before[s] for s in before}
            noslip = m.opt.noslip_iterations
            m.opt.noslip_iterations = 0
            bare = min(replay(m, d, state, log.ticks)[0] for _ in range(REPEATS))
            m.opt.noslip_iterations = noslip
            shares = " | ".join(f"{spent[s] / spent['mjTIMER_STEP']:.0%}" for s in STAGES)
            print(f"| {name} | {shares} | {its:.1f} | {bare / wall:.2f} |")
    print("\nShares of mj_step's own timer over the replays with noslip (collision is part of position, the")
    print("noslip post-solver part of constraint); iterations: the main solver's and noslip's, as solver_niter counts them.")


if __name__ == "__main__":
    main(sys.argv[1:] or ["power_grasp_cylinder", "pinch_sphere"])
