"""Which objects the hand grasps: the shipped grasp scenarios with one [object]/[grasp] value changed.

    python benchmarks/grasp_range.py

Each line runs a scenario headless (no recording kept) and prints "ok", "FAILED: <first reason>"
or "refused: <why>" (refused before the run, exit code 2 on the command line).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from handsim.errors import ScenarioError
from handsim.paths import MODELS_DIR, SCENARIOS_DIR
from handsim.runner import run_scenario


def run(name: str, **changes: str) -> str:
    text = (SCENARIOS_DIR / f"{name}.toml").read_text().replace('model = "../models', f'model = "{MODELS_DIR}')
    for key, value in changes.items():
        lines = text.splitlines()
        hits = [i for i, line in enumerate(lines) if line.split("=")[0].strip() == key]
        assert len(hits) == 1, key
        lines[hits[0]] = f"{key} = {value}"
        text = "\n".join(lines) + "\n"
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "s.toml"
        path.write_text(text)
        try:
            s = run_scenario(path, Path(tmp) / "run", show_progress=False).summary
        except ScenarioError as exc:
            return "refused: " + str(exc).split(": ", 1)[-1]
    return "ok" if s["ok"] else "FAILED: " + s["reasons"][0]


def main() -> None:
    cases = [("power_grasp_cylinder", {"size": f"[{r}, 0.06]", "mass": m}) for r in ("0.02", "0.025", "0.03", "0.04")
             for m in ("0.1", "1.0")]
    cases += [("power_grasp_cylinder", {"mass": "1.3"}), ("power_grasp_cylinder", {"mass": "1.6", "grip_force": "2.5"}),
              ("power_grasp_cylinder", {"friction": "0.3"}), ("power_grasp_cylinder", {"friction": "0.0"})]
    cases += [("pinch_sphere", {"size": f"[{r}]"}) for r in ("0.015", "0.02", "0.03")]
    cases += [("box_grasp", {"size": s}) for s in ("[0.025, 0.05, 0.02]", "[0.035, 0.05, 0.02]", "[0.025, 0.05, 0.04]")]
    for name, changes in cases:
        what = ", ".join(f"{k} = {v}" for k, v in changes.items())
        print(f"{name:<21} {what:<38} {run(name, **changes)}")


if __name__ == "__main__":
    main()
