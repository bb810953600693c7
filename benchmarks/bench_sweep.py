"""A 64-variant grasp sweep against the bare batched physics of the same variants, and against
the same variants run as separate ``handsim run`` processes. Ratios measured in one run.

    python benchmarks/bench_sweep.py [--separate 6]

Both sides without the perturbation test after the hold (``[evaluation] perturbation = false``),
which would add 9 s of simulated trials to each 5 s grasp.

- sweep_vs_bare_batch: the sweep's batch (controller, batched neural IK, monitor) against a
  ``mujoco.batch.Batch`` of the same 64 models replaying the sweep's own inputs (mocap and
  controls per tick) on the same threads: the physics alone. Also with the sweep's set-up
  (validating and planning every variant) and its outputs.
- speedup_vs_separate_runs: 64 x the median wall of ``--separate`` single ``handsim run``
  processes of variants of the sweep (each a whole process: imports, planning, recording),
  against the whole sweep command's wall.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.inputs import InputLog, still  # noqa: E402
from handsim.grasp import GraspBatch  # noqa: E402
from handsim.physics.batching import batch_of, start_from  # noqa: E402
from handsim.sweep import load_sweep  # noqa: E402

SWEEP = """[sweep]
scenario = "{base}"
batch = 64
threads = 0

[vary]
"object.mass" = [0.1, 0.2, 0.5, 1.0]
"object.friction" = [0.3, 0.5, 1.0, 1.5]
"scenario.seed" = [0, 1, 2, 3]
"evaluation.perturbation" = [false]  # the grasp only: what the bare replay replays
"""


def bare(batch: GraspBatch, inputs: InputLog, threads: int) -> float:
    """Wall [s] of a batch of the same models replaying the recorded inputs: physics only."""
    b = batch_of([v.sim.model for v in batch.variants], threads)
    start_from(b, [(v.sim.model, v.start) for v in batch.variants])
    mocap, quat, ctrl = b.bind("mocap_pos"), b.bind("mocap_quat"), b.bind("ctrl")
    t0 = time.perf_counter()
    for pos, q, c in inputs.ticks:
        ctrl[:] = c
        if still(pos, q):  # as the controller steps a tick where no palm moves: one call
            b.step(None, nstep=len(pos))
            continue
        for p_step, q_step in zip(pos, q):  # the palm's target at each physics step, as the controller moves it
            mocap[:, 0] = p_step
            quat[:, 0] = q_step
            b.step(None, nstep=1)
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--separate", type=int, default=6, help="single handsim run processes to time (default: 6)")
    args = parser.parse_args()
    tmp = Path(tempfile.mkdtemp())
    path = tmp / "sweep64.toml"
    path.write_text(SWEEP.format(base=ROOT / "scenarios" / "power_grasp_cylinder.toml"))

    t0 = time.perf_counter()
    sweep = load_sweep(path)
    plans = sweep.task_kind.planning_cache()
    variants = [sweep.task_kind.variant(sweep.scenario(i), plans=plans) for i in range(len(sweep))]
    setup = time.perf_counter() - t0
    import os

    threads = os.cpu_count() or 1
    runs, bares = [], []
    for _ in range(3):  # fastest of 3, alternated
        batch = GraspBatch(variants, threads=threads)
        inputs = InputLog()
        t0 = time.perf_counter()
        outcomes = batch.run(hooks=[inputs])
        runs.append(time.perf_counter() - t0)
        bares.append(bare(batch, inputs, threads))
    run_s, bare_s = min(runs), min(bares)
    ok = sum(o.ok for o in outcomes)

    cmd = [sys.executable, "-m", "handsim", "sweep", str(path), "--out", str(tmp / "cli"), "--force"]
    cmds = []
    for _ in range(3):  # fastest of 3, like the batch rows
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True, cwd=ROOT)
        cmds.append(time.perf_counter() - t0)
    sweep_cmd = min(cmds)

    singles = []
    for i in range(args.separate):
        scenario_file = tmp / f"variant{i}.toml"
        base = (ROOT / "scenarios" / "power_grasp_cylinder.toml").read_text()
        scenario_file.write_text(base.replace('model = "../models', f'model = "{ROOT}/models')
                                 .replace("seed = 0", f"seed = {i % 4}") + "\n[evaluation]\nperturbation = false\n")
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "handsim", "run", str(scenario_file), "--out", str(tmp / f"single{i}")],
                       check=True, capture_output=True, cwd=ROOT)
        singles.append(time.perf_counter() - t0)
    single = statistics.median(singles)

    print(f"Grasp sweep of {len(sweep)} variants (power_grasp_cylinder: 4 masses x 4 frictions x 4 seeds), {ok} ok; "
          f"{threads} threads; runs fastest of 3")
    print("| what                                                         | wall [s] | per variant [ms] |")
    print("|--------------------------------------------------------------|----------|------------------|")
    rows = [("bare batched physics (same models, inputs and threads)", bare_s),
            ("the sweep's batch: controller, batched IK, monitor", run_s),
            ("set-up: validating and planning the 64 variants", setup),
            ("the whole `handsim sweep` command (a process, fastest of 3)", sweep_cmd),
            (f"one `handsim run` process (median of {args.separate})", single)]
    for name, wall in rows:
        per = wall * 1e3 / (1 if name.startswith("one") else len(sweep))
        print(f"| {name:<60} | {wall:8.3f} | {per:16.1f} |")
    print()
    print(f"sweep_vs_bare_batch: {run_s / bare_s:.2f}   (goal <= 1.3)")
    print(f"sweep_with_setup_vs_bare_batch: {(run_s + setup) / bare_s:.2f}")
    print(f"speedup_vs_separate_runs: {single * len(sweep) / sweep_cmd:.1f}   (goal >= 10)")


if __name__ == "__main__":
    main()
