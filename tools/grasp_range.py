"""Which objects of a human hand's one-handed range the planner plans, every key but the object's
defaulted (issue 20's range: objects 2–9 cm across; cylinders standing, up to 4.5 cm in radius,
taken from the side; spheres of radius 1.5–4.5 cm; boxes 2–9 cm across the grasp):
``python -m tools.grasp_range`` prints a Markdown table of what was chosen, or why it was refused.
Planning only: whether each holds is the library's and the sweeps' question.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import trimesh

from handsim.config.scenario import scenario_from_tables
from handsim.errors import ScenarioError
from handsim.grasp.variant import GraspVariant
from tools.options import checked

ROOT = Path(__file__).resolve().parents[1]
MODEL = str(ROOT / "models" / "hand" / "scene_grasp.xml")


def standing_cylinder(radius: float, height: float, where: Path) -> Path:
    """An upright cylinder's mesh (64 facets), its base on z = 0, written as STL."""
    m = trimesh.creation.cylinder(radius=radius, height=height, sections=64)
    m.apply_translation([0.0, 0.0, height / 2])
    path = where / f"cylinder_{1000 * radius:.0f}mm.stl"
    m.export(path)
    return path


def objects(where: Path) -> list[tuple[str, dict[str, Any]]]:
    out: list[tuple[str, dict[str, Any]]] = []
    for r in (0.01, 0.02, 0.03, 0.035, 0.04, 0.045):
        out.append((f"standing cylinder, radius {100 * r:g} cm, 12 cm tall",
                    {"shape": "mesh", "mesh": str(standing_cylinder(r, 0.12, where)), "mass": 0.2}))
    for r in (0.015, 0.02, 0.03, 0.04, 0.045):
        out.append((f"sphere, radius {100 * r:g} cm", {"shape": "sphere", "size": [r], "mass": 0.1}))
    for w in (0.02, 0.04, 0.06, 0.08, 0.09):
        out.append((f"box {100 * w:g} cm across, 4 cm deep, 5 cm tall", {"shape": "box", "size": [w / 2, 0.02, 0.025],
                                                                       "mass": 0.1}))
    return out


def plan(obj: dict[str, Any], where: Path) -> tuple[bool, str]:
    """(planned, what was chosen or why not)."""
    scenario = scenario_from_tables(where / "range.toml", {"scenario": {"kind": "grasp", "model": MODEL}, "object": obj})
    t0 = time.perf_counter()
    try:
        g = GraspVariant(scenario).describe()["grasp"]
    except ScenarioError as exc:
        return False, str(exc).split(": ", 2)[-1]
    return True, f"{g['type']}, from the {'side' if g['approach'] == 'side' else 'top'}, {', '.join(g['fingers'])} " \
                 f"({time.perf_counter() - t0:.1f} s)"


def main(argv: list[str]) -> int:
    code = checked(argv, __doc__, "tools.grasp_range", "python -m tools.grasp_range")
    if code is not None:
        return code
    if argv:
        print(f"tools.grasp_range takes no arguments (it writes nothing): {argv[0]!r}", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        rows = [(name, *plan(obj, Path(tmp))) for name, obj in objects(Path(tmp))]
    print("| object | planned | chosen (set-up and planning time), or why not |")
    print("|---|---|---|")
    for name, ok, what in rows:
        print(f"| {name} | {'yes' if ok else 'NO'} | {what} |")
    print(f"\n{sum(ok for _, ok, _ in rows)} of {len(rows)} planned")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
