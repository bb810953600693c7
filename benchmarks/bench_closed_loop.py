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
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import handsim.grasp.controller as batch_module  # noqa: E402
from handsim.grasp import GraspBatch, GraspVariant  # noqa: E402
from handsim.sweep import load_sweep  # noqa: E402

GRASPS = {"power_grasp_cylinder": "cylinder", "envelop_cylinder": "envelop", "box_grasp": "box",
          "pinch_sphere": "sphere", "tripod_sphere": "tripod"}


@contextmanager
def patched(name: str, value: object) -> Iterator[None]:
    old = getattr(batch_module, name)
    setattr(batch_module, name, value)
    try:
        yield
    finally:
        setattr(batch_module, name, old)


def ok_count(sweep_file: Path, variant_edit: Callable[[GraspVariant], None] | None = None,
             loop: str | None = None) -> tuple[int, int]:
    """(ok, variants) of one sweep, its variants edited first."""
    sweep = load_sweep(sweep_file)
    variants = []
    for s in sweep.scenarios:
        if loop is not None:
            grasp = dataclasses.replace(s.config.grasp, loop=loop)
            s = dataclasses.replace(s, config=dataclasses.replace(s.config, grasp=grasp))
        v = GraspVariant(s)
        if variant_edit is not None:
            variant_edit(v)
        variants.append(v)
    outcomes = GraspBatch(variants, threads=0).run()
    return sum(o.ok for o in outcomes), len(outcomes)


def no_noslip(v: GraspVariant) -> None:
    v.sim.model.opt.noslip_iterations = 0


CONFIGS: dict[str, Callable[[Path], tuple[int, int]]] = {
    "as shipped": lambda f: ok_count(f),
    "no re-centring": lambda f: _with("RECENTRE", False, f),
    "no waits": lambda f: _with("WAIT_MAX", 0, f),
    "no noslip": lambda f: ok_count(f, no_noslip),
    "open loop": lambda f: ok_count(f, loop="open"),
}


def _with(name: str, value: object, f: Path) -> tuple[int, int]:
    with patched(name, value):
        return ok_count(f)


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
