"""A digest of every grasp plan the repository makes, to check that a change to the planner keeps
its plans: ``python -m tools.plan_digest OUT.json`` writes, for every shipped grasp scenario,
library object, sweep variant (the ``*_unseen`` sweeps' first twelve, whose every variant draws a
new size) and unseen object (``tools.unseen``'s sets, built into a temporary directory), a hash of its
plan's arrays to the last bit, or its refusal's message; and prints how many and the time the
variants took. ``python -m tools.plan_digest OUT.json --against BEFORE.json`` also names every
entry that differs from an earlier digest (exit 1 if any does).
"""

from __future__ import annotations

import hashlib
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from handsim.config.scenario import Scenario, load_scenario, scenario_from_tables
from handsim.errors import ScenarioError
from handsim.grasp import GraspVariant
from handsim.grasp.planner import GraspPlan
from handsim.grasp.plans import PlanCache
from handsim.sweep.spec import load_sweep
from tools.options import checked

ROOT = Path(__file__).resolve().parents[1]
UNSEEN_VARIANTS = 12  # of each *_unseen sweep


def digest(plan: GraspPlan) -> str:
    """A hash of everything the plan holds, to the bit."""
    h = hashlib.sha256()
    if plan.gap is not None:
        h.update(np.asarray(plan.gap, dtype=float).tobytes())
    for a in (plan.palm, np.float64(plan.contact_angle), np.float64(plan.margin), plan.plane_angles):
        h.update(np.ascontiguousarray(a).tobytes())
    h.update(repr(plan.approach).encode())
    for name, fp in plan.fingers.items():
        h.update(name.encode())
        for a in (fp.contact_world, fp.normal_world, fp.approach, fp.squeeze, fp.theta_squeeze, fp.theta_open,
                  np.float64(fp.force)):
            h.update(np.ascontiguousarray(a).tobytes())
        h.update(fp.path_kind.encode() + bytes([fp.balancing]))
    return h.hexdigest()[:16]


def scenarios(tmp: Path) -> list[tuple[str, Scenario, PlanCache | None]]:
    """(name, scenario, the plan cache it shares) of everything the repository plans."""
    from tools.unseen import SETS

    out: list[tuple[str, Scenario, PlanCache | None]] = []
    for p in sorted((ROOT / "scenarios").glob("*.toml")) + sorted((ROOT / "scenarios" / "objects").glob("*.toml")):
        sc = load_scenario(p)
        if sc.config.scenario.kind == "grasp":
            out.append((p.name, sc, None))
    for p in sorted((ROOT / "scenarios" / "sweeps").glob("*.toml")):
        sweep, plans = load_sweep(p), PlanCache()  # as the sweep plans: each geometry once
        n = min(len(sweep), UNSEEN_VARIANTS) if p.name.endswith("_unseen.toml") else len(sweep)
        out += [(f"{p.name}[{i}]", sweep.scenario(i), plans) for i in range(n)]
    model = str(ROOT / "models" / "hand" / "scene_grasp.xml")
    for obj in [o for _, objects in SETS for o in objects]:
        obj.build().export(tmp / f"{obj.name}.stl")
        tables = {"scenario": {"kind": "grasp", "model": model},
                  "object": {"shape": "mesh", "mesh": f"{obj.name}.stl", "mass": obj.mass, "friction": obj.friction,
                             "rest": obj.rest}}
        out.append((f"unseen:{obj.name}", scenario_from_tables(tmp / f"{obj.name}.toml", tables), None))
    return out


def main(argv: list[str]) -> int:
    code = checked(argv, __doc__, "tools.plan_digest", "python -m tools.plan_digest OUT.json [--against BEFORE.json]",
                   ("--against",))
    if code is not None:
        return code
    if not argv or argv[0].startswith("-"):
        print("usage: python -m tools.plan_digest OUT.json [--against BEFORE.json]", file=sys.stderr)
        return 2
    out: dict[str, str] = {}
    wall = 0.0
    with tempfile.TemporaryDirectory() as tmp:
        for name, scenario, plans in scenarios(Path(tmp)):
            t0 = time.perf_counter()
            try:
                out[name] = digest(GraspVariant(scenario, plans=plans).plan)
            except ScenarioError as exc:
                out[name] = "refused: " + str(exc).split(": ", 1)[-1]
            wall += time.perf_counter() - t0
    Path(argv[0]).write_text(json.dumps(out, indent=0, sort_keys=True) + "\n")
    print(f"{len(out)} plans or refusals; the variants made in {wall:.1f} s")
    if len(argv) == 3 and argv[1] == "--against":
        before = json.loads(Path(argv[2]).read_text())
        differ = sorted(k for k in set(out) | set(before) if out.get(k) != before.get(k))
        for k in differ:
            print(f"differs: {k}")
        print(f"{len(differ)} differ from {argv[2]}")
        return 1 if differ else 0
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
