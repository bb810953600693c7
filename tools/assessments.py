"""``handsim assess`` of every object of the library (scenarios/objects/*.toml) and of the five
shipped grasps, one table in Markdown (docs/objects.md holds the last one):
``python -m tools.assessments [OUT]``.

Each row is one assessment with its defaults: holds (the scenario as it is), how strongly (the
heaviest of 1, 1.5, 2, 3, 5 and 8 times its mass held with every lighter one held, the first
mass not held and why, and at its own mass the pushes at twice its weight) and how surely (20 draws
of its pose told with noise σ 7 mm and 0.15 rad: how many held, the Wilson 95% interval).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from handsim.sweep.assess import assess
from tools.options import checked, output_dir

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ("power_grasp_cylinder", "envelop_cylinder", "box_grasp", "pinch_sphere", "tripod_sphere")


def main(argv: list[str]) -> int:
    code = checked(argv, __doc__, "tools.assessments", "python -m tools.assessments [OUT]")
    if code is not None:
        return code
    out = output_dir(argv, "assessments-")
    paths = [*sorted((ROOT / "scenarios" / "objects").glob("*.toml")), *(ROOT / "scenarios" / f"{n}.toml" for n in SHIPPED)]
    print("| object | grasp | its mass [kg] | held up to | first not held | pushed at 2× its weight "
          "| pose noise: ok of 20 (95% interval) |")
    print("|---|---|---|---|---|---|---|")
    t0 = time.perf_counter()
    for path in paths:
        a = assess(path, out / path.stem, force=True, show_progress=False)
        r = a.report
        s, u = r["strength"], r["sureness"]
        first = s["first_not_held"]
        gone = "—" if first is None else f"{first['mass_kg']:g} kg: {first['reasons'].split('; ')[0].split(' relative')[0]}"
        upto = "not held" if s["held_up_to_kg"] is None else f"{s['held_up_to_kg']:g} kg (×{s['held_up_to_factor']:g})"
        pushed = "ok" if s["pushed_with_twice_its_weight"]["ok"] else \
            s["pushed_with_twice_its_weight"]["reasons"].split("; ")[0].split(" relative")[0]
        lo, hi = u["wilson_95"]
        print(f"| {path.stem} | {r['grasp']['type']} | {r['holds']['mass_kg']:g} | {upto} | {gone} | {pushed} | "
              f"{u['ok']} ({100 * lo:.0f}–{100 * hi:.0f}%) |", flush=True)
    print(f"\n{len(paths)} assessments in {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
