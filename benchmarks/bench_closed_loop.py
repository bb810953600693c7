"""What each part of the closed loop buys: the grasp issue's robustness targets with one part off.

    .venv/bin/python benchmarks/bench_closed_loop.py      # ~5 min on 2 cores

For every shipped grasp it runs its two target sweeps (scenarios/sweeps/*_pose_errors.toml: each
pose error alone; *_noise_seeds.toml: 20 seeds of perception noise) as shipped, then with one part
of the controller or the physics switched off, nothing else changed, and prints the variants
that are ok (the perturbation test included):

- as shipped;
- no re-centring (the palm stays where the planner put it; the fingers still stop on touch,
  squeeze to their forces and seek the object);
- no waits (the schedule runs on the clock: the lift starts on time whatever the fingers sense);
- no noslip (MuJoCo's soft friction constraints alone: held objects creep);
- open loop (``[grasp] loop = "open"``: the plan as computed).

docs/grasping.md quotes the table.
"""

from __future__ import annotations

import dataclasses
import sys
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from handsim.grasp import GraspBatch, GraspVariant  # noqa: E402
from handsim.sweep import load_sweep  # noqa: E402

GRASPS = {"power_grasp_cylinder": "cylinder", "envelop_cylinder": "envelop", "box_grasp": "box",
          "pinch_sphere": "sphere", "tripod_sphere": "tripod"}


def ok_count(sweep_file: Path, variant_edit: Callable[[GraspVariant], None] | None = None,
             grasp: dict[str, object] | None = None, waits: bool = True) -> tuple[int, int]:
    """(ok, variants) of one sweep, its ``[grasp]`` keys and variants edited first; ``waits``
    False: the schedule never waits (its ``max_wait`` 0)."""
    sweep = load_sweep(sweep_file)
    variants = []
    for i in range(len(sweep)):
        s = sweep.scenario(i)
        if grasp:
            table = dataclasses.replace(s.config.grasp, **grasp)
            s = dataclasses.replace(s, config=dataclasses.replace(s.config, grasp=table))
        v = GraspVariant(s)
        if variant_edit is not None:
            variant_edit(v)
        variants.append(v)
    batch = GraspBatch(variants, threads=0)
    if not waits:
        batch.schedule.max_wait[:] = 0
    outcomes = batch.run()
    return sum(o.ok for o in outcomes), len(outcomes)


def no_noslip(v: GraspVariant) -> None:
    v.sim.model.opt.noslip_iterations = 0


CONFIGS: dict[str, Callable[[Path], tuple[int, int]]] = {
    "as shipped": lambda f: ok_count(f),
    "no re-centring": lambda f: ok_count(f, grasp={"recentre": False}),
    "no waits": lambda f: ok_count(f, waits=False),
    "no noslip": lambda f: ok_count(f, no_noslip),
    "open loop": lambda f: ok_count(f, grasp={"loop": "open"}),
}


def main() -> None:
    sweeps = ROOT / "scenarios" / "sweeps"
    print("ok variants of the grasp issue's target sweeps (pose errors alone | 20 noise seeds)\n")
    print("| grasp | " + " | ".join(CONFIGS) + " |")
    print("|---|" + "---|" * len(CONFIGS))
    for grasp, short in GRASPS.items():
        cells = []
        for run in CONFIGS.values():
            pose, n_pose = run(sweeps / f"{short}_pose_errors.toml")
            noise, n_noise = run(sweeps / f"{short}_noise_seeds.toml")
            cells.append(f"{pose}/{n_pose} \\| {noise}/{n_noise}")
        print(f"| {grasp} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
