"""Each shipped grasp with only its mass changed and the grip left to the controller (``[grasp]
grip_force`` removed: the grip from the load), at its own mass and at the capacity a human hand
has for it (issue 21's targets): ``python -m tools.capacity [OUT]`` prints the table in Markdown
(the README holds the last one).
"""

from __future__ import annotations

import re
import sys
import tempfile
from pathlib import Path

from handsim.runner import run_scenario

ROOT = Path(__file__).resolve().parents[1]
TARGETS = {"power_grasp_cylinder": 0.5, "envelop_cylinder": 1.0, "box_grasp": 0.5, "pinch_sphere": 0.2, "tripod_sphere": 0.3}


def main(argv: list[str]) -> int:
    out = Path(argv[0]) if argv else Path(tempfile.mkdtemp(prefix="capacity-"))
    out.mkdir(parents=True, exist_ok=True)
    print("| grasp | mass [kg] | grip [N/finger] | verdict |")
    print("|---|---|---|---|")
    held = 0
    for name, target in TARGETS.items():
        text = (ROOT / "scenarios" / f"{name}.toml").read_text()
        text = re.sub(r"(?m)^grip_force\s*=.*$", "", text).replace('model = "../models', f'model = "{ROOT / "models"}')
        own = float(re.search(r"(?m)^mass\s*=\s*([0-9.]+)", text).group(1))  # type: ignore[union-attr]
        for mass in (own, target):
            path = out / f"{name}-{mass:g}.toml"
            path.write_text(re.sub(r"(?m)^mass\s*=\s*[0-9.]+", f"mass = {mass:g}", text))
            s = run_scenario(path, out / path.stem, show_progress=False, force=True).summary
            verdict = "ok" if s["ok"] else "FAILED: " + s["reasons"][0].split(" relative")[0]
            held += bool(s["ok"]) and mass == target
            print(f"| {name} | {mass:g}{' (its own)' if mass == own else ''} | {s['grasp']['grip_force_n']:.2f} | {verdict} |",
                  flush=True)
    print(f"\n{held} of {len(TARGETS)} grasps hold their capacity mass")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
