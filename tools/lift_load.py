"""The load the hand feels in the lift against the load it carries: each shipped grasp and the
library's can run once, and over the lift's ticks with the object clear of the table (2 mm above
where it rose from) the grip's filtered felt load (``LoadCoupling.load``) summed over m (g + a), the
object's acceleration from its measured heights. ``python -m tools.lift_load [OUT]`` prints the
Markdown table of docs/grasping.md ("Known failures").
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from handsim.grasp.phases import LIFT
from handsim.runner import run_scenario
from tools.options import checked

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ("power_grasp_cylinder", "envelop_cylinder", "box_grasp", "pinch_sphere", "tripod_sphere", "objects/can")
CLEAR = 0.002  # [m] above its height at the lift's start: the table bears none of the object


class LiftLoad:
    """A run's hook (``GraspBatch.run``): each tick's phase, the object's height [m] and the grip's
    filtered felt load [N], of the batch's first simulation."""

    def start(self, b: Any) -> None:
        self.b, self.rows = b, []
        v = b.variants[0]
        self.body, self.mass, self.tick = v.object_body, float(v.obj.mass), v.steps_per_tick * v.sim.timestep
        self.g = float(np.linalg.norm(v.sim.model.opt.gravity))

    def before_step(self, k: int) -> None:
        pass

    def after_step(self, k: int) -> None:
        b = self.b
        self.rows.append((int(b.schedule.phase_now[0]), float(b.state.xpos[0, self.body, 2]),
                          float(b.loop.coupling.load[0])))

    def finish(self) -> None:
        pass

    def felt_and_carried(self) -> tuple[np.ndarray, np.ndarray, int]:
        """The felt and the carried load [N] over the lift's ticks with the object clear, and the lift's length [ticks]."""
        phase, z, felt = np.array(self.rows).T
        carried = self.mass * (self.g + np.gradient(np.gradient(z, self.tick), self.tick))
        lift = np.flatnonzero(phase == LIFT)
        clear = lift[z[lift] > z[lift[0]] + CLEAR]
        return felt[clear], carried[clear], len(lift)


def main(argv: list[str]) -> int:
    code = checked(argv, __doc__, "tools.lift_load", "python -m tools.lift_load [OUT]")
    if code is not None:
        return code
    out = Path(argv[0]) if argv else Path(tempfile.mkdtemp(prefix="lift-load-"))
    out.mkdir(parents=True, exist_ok=True)
    print("| grasp | ticks clear of the table | felt / carried | worst tick |")
    print("|---|---|---|---|")
    for name in SCENARIOS:
        hook = LiftLoad()
        run_scenario(ROOT / "scenarios" / f"{name}.toml", out / name.replace("/", "_"), force=True,
                     show_progress=False, hooks=[hook])
        felt, carried, n = hook.felt_and_carried()
        worst = float((felt / carried).min()) if len(felt) else float("nan")
        print(f"| {name} | {len(felt)} of {n} | {felt.sum() / carried.sum():.2f} | {worst:.2f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
