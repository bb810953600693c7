"""Each shipped grasp with only its mass changed and the grip left to the controller (``[grasp]
grip_force`` removed: the grip from the load), at its own mass and at the capacity a human hand
has for it, and at its own mass pushed and twisted with twice its weight (``[evaluation]
perturbation_g = 2``; issue 21's targets); then each at its own mass with its planner told half
of it (``[perception] mass_error = -0.5``), its grip coupled to the felt load (the default) and
not (``[grasp] load_coupling = false``): ``python -m tools.capacity [OUT]`` prints both tables in
Markdown (the README holds the last ones).
"""

from __future__ import annotations

import sys
from pathlib import Path

from handsim.config.scenario import read_toml, scenario_from_tables
from handsim.runner import run_scenario
from tools.options import checked, output_dir

ROOT = Path(__file__).resolve().parents[1]
TARGETS = {"power_grasp_cylinder": 0.5, "envelop_cylinder": 1.0, "box_grasp": 0.5, "pinch_sphere": 0.2, "tripod_sphere": 0.3}


def main(argv: list[str]) -> int:
    code = checked(argv, __doc__, "tools.capacity", "python -m tools.capacity [OUT]")
    if code is not None:
        return code
    out = output_dir(argv, "capacity-")
    print("| grasp | mass [kg] | push [× weight] | grip [N/finger] | verdict |")
    print("|---|---|---|---|---|")
    held = pushed = 0
    for name, target in TARGETS.items():
        path, raw = read_toml(ROOT / "scenarios" / f"{name}.toml")
        own = float(raw["object"]["mass"])
        for mass, push in ((own, None), (target, None), (own, 2.0)):
            tables = {k: dict(v) if isinstance(v, dict) else v for k, v in raw.items()}
            tables["object"]["mass"] = mass
            tables.get("grasp", {}).pop("grip_force", None)
            if push is not None:
                tables.setdefault("evaluation", {})["perturbation_g"] = push
            g = push if push is not None else tables.get("evaluation", {}).get("perturbation_g", 1.0)
            run = out / f"{name}-{mass:g}-{g:g}"
            s = run_scenario(scenario_from_tables(path, tables), run, show_progress=False, force=True).summary
            verdict = "ok" if s["ok"] else "FAILED: " + s["reasons"][0].split(" relative")[0]
            held += bool(s["ok"]) and mass == target
            pushed += bool(s["ok"]) and push is not None
            print(f"| {name} | {mass:g}{' (its own)' if mass == own else ''} | {g:g} | {s['grasp']['grip_force_n']:.2f} | "
                  f"{verdict} |", flush=True)
    print(f"\n{held} of {len(TARGETS)} grasps hold their capacity mass; {pushed} of {len(TARGETS)} at their own mass "
          "pass the perturbation test at twice its push")
    print("\n| grasp | planner told | grip coupled to the felt load | grip scale at the end | verdict |")
    print("|---|---|---|---|---|")
    coupled_ok = alone_ok = 0
    for name in TARGETS:
        path, raw = read_toml(ROOT / "scenarios" / f"{name}.toml")
        for coupled in (True, False):
            tables = {k: dict(v) if isinstance(v, dict) else v for k, v in raw.items()}
            tables.setdefault("perception", {})["mass_error"] = -0.5
            tables.setdefault("grasp", {})["load_coupling"] = coupled
            run = out / f"{name}-told-half-{'coupled' if coupled else 'planned'}"
            s = run_scenario(scenario_from_tables(path, tables), run, show_progress=False, force=True).summary
            verdict = "ok" if s["ok"] else "FAILED: " + s["reasons"][0].split(" relative")[0]
            coupled_ok += bool(s["ok"]) and coupled
            alone_ok += bool(s["ok"]) and not coupled
            print(f"| {name} | half its mass | {'yes' if coupled else 'no'} | {s['metrics']['grip_scale']:.2f} | {verdict} |",
                  flush=True)
    print(f"\ntold half the mass: {coupled_ok} of {len(TARGETS)} ok with the grip coupled to the felt load, "
          f"{alone_ok} of {len(TARGETS)} with the planned grip alone")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
