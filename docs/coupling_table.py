"""The two DIP-PIP couplings side by side: runs scenarios/sweeps/coupling_*.toml and prints the
markdown table of docs/hand.md.

    .venv/bin/python docs/coupling_table.py [OUT_DIR]     # ~1 min on 2 cores

Per grasp and coupling: variants ok (over the grasp issue's pose errors), the perturbation test's
worst displacement and rotation (the median over the ok variants; the test allows 20 mm and 15°),
the contacts at the end of the hold by link (the error-free variant) and the largest
|DIP - λ PIP| (the median over the variants: the equality's bound, the tendon's yield under load).
"""

from __future__ import annotations

import statistics
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from handsim.sweep import run_sweep  # noqa: E402

GRASPS = (("power_grasp_cylinder", "cylinder"), ("envelop_cylinder", "envelop"), ("box_grasp", "box"), ("pinch_sphere", "sphere"),
          ("tripod_sphere", "tripod"))
COUPLING = {"scene_grasp.xml": "joint equality", "scene_grasp_tendon.xml": "tendon + springs"}


def _median(values: list[float]) -> float:
    return statistics.median(values) if values else float("nan")


def main() -> None:
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp(prefix="couplings-"))
    lines = ["| grasp | coupling | ok | worst push: displacement [mm] | rotation [°] "
             "| contacts distal / proximal, middle / palm | max \\|DIP − λ PIP\\| [rad] |",
             "|---|---|---|---|---|---|---|"]
    for scenario, short in GRASPS:
        outcome = run_sweep(ROOT / "scenarios" / "sweeps" / f"coupling_{short}.toml", out / short, force=True,
                            show_progress=False)
        for model, name in COUPLING.items():
            rows = [r for r in outcome.rows if str(r["scenario.model"]).endswith(model)]
            ok = [r for r in rows if r["ok"]]
            nominal = next(r for r in rows if str(r["perception.position_error"]) in ("[0.0, 0.0]", "[0, 0]")
                           and float(r.get("perception.yaw_error", 0.0)) == 0.0)
            disp = _median([r["perturbation_worst_displacement_m"] * 1e3 for r in ok
                            if r["perturbation_worst_displacement_m"] is not None])
            rot = _median([r["perturbation_worst_rotation_rad"] * 57.29577951308232 for r in ok
                           if r["perturbation_worst_rotation_rad"] is not None])
            dip = _median([r["coupling_max_error_rad"] for r in rows])
            contacts = f"{nominal['contacts_distal']} / {nominal['contacts_proximal_or_middle']} / {nominal['contacts_palm']}"
            lines.append(f"| {scenario} | {name} | {len(ok)}/{len(rows)} | {disp:.1f} | {rot:.1f} | {contacts} | {dip:.3f} |")
    print("\n".join(lines))
    print(f"\n(sweeps in {out})")


if __name__ == "__main__":
    main()
