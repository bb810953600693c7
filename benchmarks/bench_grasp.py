"""Grasp benchmark: real-time factor, IK per control tick, and cost against a bare mj_step loop.

    python benchmarks/bench_grasp.py

For each grasp scenario: the headless run with its recording (timing split from summary.json),
then a bare ``mj_step`` loop of the same compiled scene that replays the run's own inputs (the
hand's mocap target and the servo targets of every control tick) for the same simulated duration:
the same physics, contacts included, without IK, checks or logging. All in this one run. Both
without the perturbation test after the hold ([evaluation] perturbation = false): the grasp itself.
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

from benchmarks.inputs import InputLog, replay_ticks  # noqa: E402
from handsim.config.scenario import load_scenario  # noqa: E402
from handsim.grasp import GraspTask  # noqa: E402
from handsim.paths import SCENARIOS_DIR  # noqa: E402
from handsim.runner import run_scenario  # noqa: E402

GRASPS = ("power_grasp_cylinder", "envelop_cylinder", "pinch_sphere", "box_grasp", "tripod_sphere")
PARTS = ("touch_s", "loop_s", "monitor_s", "health_s", "log_s")  # the controller's parts beside the step and the IK
REPEATS = 3  # runs and bare loops each: the best of 3 (this machine's timings vary by about ±20%)


FULL = mujoco.mjtState.mjSTATE_FULLPHYSICS


def grasp_only(name: str, tmp: Path) -> Path:
    """The shipped scenario without its perturbation test: the grasp, as the bare loop replays it."""
    text = (SCENARIOS_DIR / f"{name}.toml").read_text().replace('model = "../models', f'model = "{SCENARIOS_DIR.parent}/models')
    path = tmp / f"{name}_grasp_only.toml"
    path.write_text(text + "\n[evaluation]\nperturbation = false\n")
    return path


def start_state(task: GraspTask) -> np.ndarray:
    """The full physics state a grasp run starts from."""
    task.reset_to_start()
    state = np.empty(mujoco.mj_stateSize(task.sim.model, FULL))
    mujoco.mj_getState(task.sim.model, task.sim.data, state, FULL)
    return state


def replay(m: mujoco.MjModel, d: mujoco.MjData, state: np.ndarray, inputs: list) -> float:
    """The bare loop: from ``state``, a run's (mocap, ctrl) of every control tick and nothing else; wall [s]."""
    mujoco.mj_setState(m, d, state, FULL)
    mujoco.mj_forward(m, d)
    t0 = time.perf_counter()
    replay_ticks(m, d, inputs)
    return time.perf_counter() - t0


def bare_loop(name: str, inputs: list, repeats: int = REPEATS) -> tuple[float, float]:
    """Replay a run's inputs in a fresh copy of its scene; returns (best wall [s], final object z [m])."""
    task = GraspTask(load_scenario(SCENARIOS_DIR / f"{name}.toml"))
    m, d = task.sim.model, task.sim.data
    state = start_state(task)
    wall = min(replay(m, d, state, inputs) for _ in range(repeats))
    return wall, float(d.xpos[task.variant.object_body][2])


def main() -> None:
    print("Grasp scenarios with their recordings vs a bare mj_step loop of the same scene and simulated duration;")
    print(f"each the fastest of {REPEATS} in this process (so without rerun's first-use cost, a few ms; the row is the")
    print("fastest run's summary)")
    print(f"| {'scenario':<21} | {'ok':<3} | {'sim [s]':>7} | {'wall [s]':>8} | {'RTF':>5} | {'step':>5} | {'IK':>5} | "
          f"{'touch':>5} | {'loop':>5} | {'mon.':>5} | {'hlth':>5} | {'log':>5} | {'rest':>5} | "
          f"{'IK/tick [µs] all, ran':>22} | {'setup [s]':>9} | {'bare [s]':>8} | {'bare RTF':>8} | {'run/bare':>8} |")
    widths = (23, 5, 9, 10, 7, 7, 7, 7, 7, 7, 7, 7, 7, 24, 11, 10, 10, 10)
    print("|" + "|".join("-" * w for w in widths) + "|")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in GRASPS:
            logs = [InputLog() for _ in range(REPEATS)]
            runs = [run_scenario(grasp_only(name, Path(tmp)), Path(tmp) / f"{name}{k}", show_progress=False, hooks=[log])
                    for k, log in enumerate(logs)]
            fastest = min(range(REPEATS), key=lambda k: runs[k].summary["timing"]["wall_s"])  # each column from the fastest run
            out, log = runs[fastest], logs[fastest]
            s = out.summary
            tm = s["timing"]
            ik = s["metrics"]["ik_per_tick_us"]
            bare, z = bare_loop(name, log.ticks)
            # the replay reproduces the run (to round-off: the run also calls mj_kinematics each tick)
            assert abs(z - s["targets"][-1]["object_m"][2]) < 1e-4, "the replay must reproduce the run"
            wall = tm["wall_s"]
            rows.append((name, wall, bare, tm["sim_s"]))
            print(f"| {name:<21} | {'yes' if s['ok'] else 'NO':<3} | {tm['sim_s']:>7.2f} | {wall:>8.3f} | "
                  f"{tm['real_time_factor']:>5.1f} | {tm['step_s'] / wall:>5.0%} | {tm['ik_s'] / wall:>5.0%} | "
                  + "".join(f"{tm[k] / wall:>5.0%} | " for k in PARTS)
                  + f"{1 - sum(tm[k] for k in ('step_s', 'ik_s', *PARTS)) / wall:>5.0%} | "
                  f"{ik['mean_all_ticks']:>10.0f}, {ik['mean_when_run']:>10.0f} | "
                  f"{tm['setup_s']:>9.2f} | {bare:>8.3f} | "
                  f"{tm['sim_s'] / bare:>8.0f} | {wall / bare:>8.1f} |")
    print("\nstep ... rest: shares of the run's wall time: the physics step, the IK, reading the hand's touch, the")
    print("closed loop's update, the monitor's record of the tick, the health checks, the recording, and the rest")
    print("(the schedule, the commands, the phase ends, Python's loop).")
    print("IK/tick: mean over the control ticks of the IK phases (close to hold; 0 where the targets had not moved")
    print("and the last solution stands), and over the ticks on which the IK ran. setup: loading, compiling, grasp")
    print("planning and building the body meshes, before the timed run (wall).")
    print("Goals (issue 5): RTF >= 50, IK <= 200 µs per tick, run <= 1.3 x bare loop")
    print("\nBudget: RTF >= 50 allows 100 ms of wall time per 5 s of grasp. The bare physics alone takes the 'bare'")
    print("column of that; what is left is all the IK, metrics and logging may cost:")
    for name, wall, bare, sim_s in rows:
        budget = sim_s / 50 - bare
        print(f"  {name:<21} left for everything but physics: {budget * 1e3:6.1f} ms; spent on it: {(wall - bare) * 1e3:6.1f} ms")


if __name__ == "__main__":
    main()
