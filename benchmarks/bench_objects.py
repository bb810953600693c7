"""Mesh-object costs: planning time, and the physics of a decomposed object against its hull's.

    python benchmarks/bench_objects.py

For each object of the library (scenarios/objects/): the variant made cold (the mesh loaded and
checked, its hull's gap measured, its pieces read from their cache, the scene compiled, the grasp
planned), the planner's part of it timed on its own. Then its grasp (without
the perturbation test) run once, logging every control tick's inputs, and two bare ``mj_step``
loops replaying them: in its own scene (collided as it is: the hull, or CoACD's pieces) and in
the scene of the same object collided as its convex hull. For a convex object the two are the same
scene (ratio ~1); for a concave one the ratio is what keeping its shape costs. All in this one run.
"""

from __future__ import annotations

import sys
import tempfile
import time
from collections.abc import Callable, Hashable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # the repository: its packages, benchmarks included

from benchmarks.bench_grasp import replay, start_state  # noqa: E402
from benchmarks.inputs import InputLog, replay_ticks  # noqa: E402
from handsim.config.scenario import load_scenario, read_toml, scenario_from_tables  # noqa: E402
from handsim.grasp import GraspTask  # noqa: E402
from handsim.grasp.planner import GraspPlan  # noqa: E402
from handsim.grasp.plans import PlanCache  # noqa: E402
from handsim.grasp.variant import GraspVariant  # noqa: E402
from handsim.paths import SCENARIOS_DIR  # noqa: E402
from handsim.runner import run_scenario  # noqa: E402

REPEATS = 5  # bare loops each, alternated: the best of 5 (this machine's timings vary by about ±20%)


def tables(path: Path, **edits: dict) -> tuple[Path, dict]:
    """The scenario's tables, with ``edits`` merged into them (table: {key: value})."""
    p, raw = read_toml(path)
    raw = {k: dict(v) if isinstance(v, dict) else v for k, v in raw.items()}
    for table, keys in edits.items():
        raw.setdefault(table, {}).update(keys)
    return p, raw


class TimedPlans(PlanCache):
    """A plan cache that times the planner: ``wall`` [s] spent making the plans it did not hold."""

    wall = 0.0

    def get(self, key: Hashable, make: Callable[[], GraspPlan]) -> GraspPlan:
        def timed() -> GraspPlan:
            t0 = time.perf_counter()
            try:
                return make()
            finally:
                self.wall += time.perf_counter() - t0

        return super().get(key, timed)


APART = 0.01  # [m] the two replays' objects this far apart: the hull's physics is no longer the pieces'


def held_alike(tasks: list[GraspTask], inputs: list) -> int:
    """How many of ``inputs``' ticks the replays in ``tasks``' scenes keep their objects within
    ``APART`` of each other: where the hull lets go what the pieces hold (a banana's concave side,
    filled), its physics is a dropped object's, cheaper, and comparing it would count that as a
    cost of the pieces."""
    import mujoco

    from benchmarks.bench_grasp import FULL

    datas = []
    for t in tasks:
        d = mujoco.MjData(t.sim.model)
        mujoco.mj_setState(t.sim.model, d, start_state(t), FULL)
        mujoco.mj_forward(t.sim.model, d)
        datas.append(d)
    for k, tick in enumerate(inputs):
        for t, d in zip(tasks, datas):
            replay_ticks(t.sim.model, d, [tick])
        where = [d.xpos[t.variant.object_body] for t, d in zip(tasks, datas)]
        if max(float(abs(w - where[0]).max()) for w in where) > APART:
            return k
    return len(inputs)


def bare(tasks: list[GraspTask], inputs: list) -> list[float]:
    """The best of ``REPEATS`` bare replays of ``inputs`` in each task's scene, alternated (so that
    the machine's drifts fall on all alike) [s]."""
    starts = [start_state(t) for t in tasks]
    walls: list[list[float]] = [[] for _ in tasks]
    for _ in range(REPEATS):
        for t, state, w in zip(tasks, starts, walls):
            w.append(replay(t.sim.model, t.sim.data, state, inputs))
    return [min(w) for w in walls]


def main() -> None:
    paths = sorted((SCENARIOS_DIR / "objects").glob("*.toml"))
    print("Library objects: planning, and a grasp's bare physics collided as the object is against as its hull;")
    print(f"bare loops the best of {REPEATS}, alternated, in this one run")
    head = (f"| {'object':<13} | {'collision':<34} | {'cold [s]':>8} | {'plan [s]':>8} | {'sim [s]':>7} | "
            f"{'alike [s]':>9} | {'bare [s]':>8} | {'hull [s]':>8} | {'bare/hull':>9} |")
    print(head)
    print("".join("|" if c == "|" else "-" for c in head))
    plans, ratios = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for path in paths:
            scenario = load_scenario(path)
            cache = TimedPlans()
            t0 = time.perf_counter()
            variant = GraspVariant(scenario, plans=cache)
            cold = time.perf_counter() - t0
            plan = cache.wall
            collision = variant.describe()["object"]["collision"]
            p, raw = tables(path, evaluation={"perturbation": False})
            grasp = scenario_from_tables(p, raw)
            log = InputLog()
            out = run_scenario(grasp, Path(tmp) / path.stem, show_progress=False, hooks=[log])
            # the same object collided as its hull: a hull may stand this far from the surface
            p, raw = tables(path, evaluation={"perturbation": False}, success={"max_penetration": 0.1})
            pair = [out.task, GraspTask(scenario_from_tables(p, raw))]
            alike = max(1, held_alike(pair, log.ticks))  # compared only while the hull holds what the pieces do
            own, hull = bare(pair, log.ticks[:alike])
            sim = out.summary["timing"]["sim_s"]
            plans.append(plan)
            ratios.append(own / hull)
            compared = alike * out.task.variant.steps_per_tick * out.task.sim.timestep
            print(f"| {path.stem:<13} | {collision:<34.34} | {cold:>8.2f} | {plan:>8.2f} | {sim:>7.2f} | "
                  f"{compared:>9.2f} | {own:>8.3f} | {hull:>8.3f} | {own / hull:>9.2f} |")
    print("\ncold: the variant made from its scenario (mesh, checks, pieces from their cache, compile, plan);")
    print("plan: of that, the planner's (every approach and finger set it tried). bare: the grasp's inputs")
    print("replayed in its own scene; hull: the same inputs in the scene of the object collided as its convex")
    print("hull (the physics differs where the hull fills what the pieces keep open; the cost is compared), both")
    print("over the run's first 'alike' seconds: while the two objects stay within 1 cm of each other (where the")
    print("hull lets go what the pieces hold, its dropped object's cheaper physics is no cost of the pieces).")
    print("Goals (issue 20): planning a mesh object <= 0.5 s; a decomposed object's physics <= 1.5 x its hull's")
    print(f"  planning: max {max(plans):.2f} s, median {sorted(plans)[len(plans) // 2]:.2f} s")
    print(f"  physics:  max {max(ratios):.2f} x its hull's")


if __name__ == "__main__":
    main()
