"""Run every object of the library (scenarios/objects/*.toml) and print its success table in
Markdown (docs/objects.md holds the last one): ``python -m tools.library [OUT]``.

Each row is one run with every key but the object's defaulted: the approach, the grasp type and
the fingers the planner chose, the grip from the load, and the verdict with its first reason.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np

from handsim.runner import run_scenario

ROOT = Path(__file__).resolve().parents[1]


def main(argv: list[str]) -> int:
    out = Path(argv[0]) if argv else Path(tempfile.mkdtemp(prefix="library-"))
    rows = []
    for path in sorted((ROOT / "scenarios" / "objects").glob("*.toml")):
        s = run_scenario(path, out / path.stem, show_progress=False, force=True).summary
        g, o, m = s.get("grasp", {}), s["object"], s.get("metrics") or {}
        ext = " × ".join(f"{100 * e:.1f}" for e in sorted(o.get("extents_m", []), reverse=True))
        lift_turn = m.get("rotation_during_lift_rad")
        rows.append((path.stem, ext, f"{1e3 * o['mass_kg']:.0f}", str(o.get("collision_pieces", "")), g.get("approach", "—"),
                     g.get("type", "—"), ", ".join(g.get("fingers", [])), f"{g.get('grip_force_n', 0):.2f}",
                     f"{1e3 * (m.get('slip_during_lift_m') or 0):.1f}",
                     f"{np.degrees(lift_turn):.1f}" if lift_turn is not None else "—",
                     "ok" if s["ok"] else "FAILED: " + s["reasons"][0].split(" (")[0]))
        print(f"{path.stem}: {rows[-1][-1]}", file=sys.stderr, flush=True)
    head = ("object", "extents [cm]", "mass [g]", "pieces", "approach", "grasp", "fingers", "grip [N/finger]",
            "lift slip [mm]", "lift turn [°]", "verdict")
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for r in rows:
        print("| " + " | ".join(r) + " |")
    print(f"\n{sum(r[-1] == 'ok' for r in rows)} of {len(rows)} ok")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
