"""``handsim assess SCENARIO --out DIR``: does the hand hold this object, how strongly, and how surely.

Three answers for one grasp scenario (a user's mesh in a minimal scenario, say), each from
simulations as ``handsim run`` makes them, run as two sweeps (``handsim.sweep.run``) whose files
and rows stay in DIR, so that each answer can be rerun and read row by row:

- **holds**: the scenario as it is (the first row of the strength sweep).
- **strength** (``DIR/strength.toml``, ``DIR/strength/``): the same object heavier, its mass times
  each of ``factors`` and nothing else changed (the grip as the scenario has it: from the load
  unless it fixes ``[grasp] grip_force``), and at its own mass pushed and twisted with twice its
  weight (``[evaluation] perturbation_g = 2``). The answer is the heaviest mass held with every
  lighter one held too: a grasp that holds 0.8 kg but drops 0.6 kg is not called strong to 0.8.
  Only the masses tried are known, and holding is not monotonic in the mass between them (the
  shipped cylinder wrap holds 1.0 and 1.6 kg and drops 1.3 kg): the answer names the masses tried.
- **sureness** (``DIR/sureness.toml``, ``DIR/sureness/``): ``draws`` variants whose planner is told
  the object's pose with noise (``noise``: σ of the position [m] and of the yaw [rad]; default
  issue 21's unseen conditions, 7 mm and 0.15 rad), each its own seed; the answer is how many held,
  with the Wilson score interval at 95% (a rate from 20 draws is no better than about ±10%), and
  their reasons for failing, counted.

The shakes are left out (``[evaluation] shake = 0``: reported by a run, never part of ``ok``). A
variant the planner refuses is a failed row saying why (``[sweep] refused = "row"``), not the end
of the assessment; the scenario itself refused ends it in one line, as ``handsim run`` would.
"""

from __future__ import annotations

import json
import math
import re
import signal
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from handsim.config.scenario import load_scenario
from handsim.errors import EXIT_INTERRUPTED, HandsimError, Interrupted, ScenarioError
from handsim.io.output import atomic_write_json, check_output, clear_outputs, prepare_output
from handsim.sweep.run import SweepOutcome, run_sweep
from handsim.tasks import KINDS

__all__ = ["FACTORS", "NOISE", "DRAWS", "ASSESSMENT", "Assessment", "assess", "wilson"]

FACTORS = (1.0, 1.5, 2.0, 3.0, 5.0, 8.0)  # the masses tried, times the scenario's own
NOISE = (0.007, 0.15)  # σ of the position [m] and yaw [rad] told to the planner: issue 21's unseen conditions
DRAWS = 20
ASSESSMENT = "assessment.json"
OUTPUTS = ("strength.toml", "strength", "sureness.toml", "sureness", ASSESSMENT)


def wilson(ok: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The Wilson score interval of a rate of ``ok`` in ``n`` (95% for z = 1.96); (0, 1) for n = 0."""
    if n <= 0:
        return 0.0, 1.0
    p = ok / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def why(reasons: str) -> str:
    """A failure's kind, to count alike failures together: its first reason with every number
    written "…" ("object rose … mm, less than min_lift = … mm"); a refusal's first 200 characters."""
    first = reasons.split("; ")[0] if reasons else "not ok"
    if first.startswith("refused before the run:"):
        return first[:200]
    return re.sub(r"-?\d+(\.\d+)?(e[-+]?\d+)?", "…", first)  # a sign with its number ("rose -0.1 mm")


@dataclass(frozen=True)
class Assessment:
    out_dir: Path
    exit_code: int  # 0: held at its own mass; 1: not; 130/143: interrupted
    interrupted: bool
    report: dict[str, Any]  # what DIR/assessment.json holds (empty when interrupted)


def _toml(value: Any) -> str:
    return json.dumps(value)  # numbers, strings and lists of them are written alike in TOML


def _sweep_file(path: Path, base: Path, comment: str, body: list[str]) -> Path:
    lines = [f"# {comment}", "# written by handsim assess; rerun: handsim sweep THIS_FILE --out DIR", "[sweep]",
             f"scenario = {_toml(str(base))}", 'refused = "row"', "", *body]
    path.write_text("\n".join(lines) + "\n")
    return path


def assess(scenario_path: str | Path, out_dir: str | Path, factors: Sequence[float] = FACTORS, draws: int = DRAWS,
           noise: tuple[float, float] = NOISE, seed: int = 0, force: bool = False, resume: bool = False,
           show_progress: bool | None = None) -> Assessment:
    """Assess a grasp scenario (the module docstring); writes DIR/strength.toml, DIR/sureness.toml,
    their sweeps' directories and DIR/assessment.json.

    Raises:
        ScenarioError: the scenario is not a grasp, is invalid, or its planner refuses it; or a
            bad factor, draw count or noise.
        OutputError, HandsimError: as ``handsim sweep``.
    """
    if force and resume:
        raise HandsimError("--force and --resume exclude each other: start again, or continue")
    factors = tuple(float(f) for f in factors)
    if not factors or factors[0] != 1.0 or any(not math.isfinite(f) or f <= 0 for f in factors) \
            or list(factors) != sorted(set(factors)):
        raise ScenarioError(f"the mass factors must start at 1 (the object's own mass) and rise, each a positive number; "
                            f"got {', '.join(f'{f:g}' for f in factors)}")
    if not 1 <= draws <= 10_000:
        raise ScenarioError(f"the number of pose-noise draws must be in 1..10000, got {draws}")
    if len(noise) != 2 or any(not math.isfinite(x) or x < 0 for x in noise) or noise[0] > 0.05 or noise[1] > 1.0:
        raise ScenarioError(f"the pose noise is σ of the position (0..0.05 m) and of the yaw (0..1 rad), got {list(noise)}")
    scenario = load_scenario(scenario_path)
    if scenario.kind != "grasp":
        raise ScenarioError(f"{scenario_path}: handsim assess asks whether the hand holds an object: it needs a scenario "
                            f"of kind 'grasp', not {scenario.kind!r}")
    out = check_output(out_dir, force or resume)
    described = KINDS["grasp"].variant(scenario).describe()  # refused by its planner: ends here, in one line,
    # as `handsim run` would; else what it is and the grasp chosen, as a run's summary says them
    out = prepare_output(out, force or resume)
    if force:
        clear_outputs(out, OUTPUTS)
    base = Path(scenario.path).resolve()
    mass = float(scenario.config.object.mass)
    chosen = described["grasp"]
    grip = scenario.config.grasp.grip_force  # as the scenario sets it (the plan's forces are its share of it)
    grip_words = "from the load" if not grip else f"a fixed {grip:g} N a pressing finger"
    masses = [float(f"{mass * f:.6g}") for f in factors]
    strength_file = _sweep_file(
        out / "strength.toml", base, f"{base.name}'s object at {', '.join(f'{f:g}' for f in factors)} x its mass, then "
        "at its own mass pushed and twisted with twice its weight",
        [*(f'[[case]]\n"object.mass" = {_toml(m)}\n' for m in masses),
         '[[case]]\n"evaluation.perturbation_g" = 2.0\n', '[vary]\n"evaluation.shake" = [0.0]'])
    sureness_file = _sweep_file(
        out / "sureness.toml", base, f"{base.name} with its planner told the pose with noise, sigma {noise[0]:g} m and "
        f"{noise[1]:g} rad, {draws} draws",
        [f'[vary]\n"perception.noise" = [{_toml(list(noise))}]\n"evaluation.shake" = [0.0]\n',
         f'[draw]\ncount = {draws}\nseed = {seed}\n"scenario.seed" = {{integers = [0, 1000000]}}'])
    runs: dict[str, SweepOutcome] = {}
    for name, file in (("strength", strength_file), ("sureness", sureness_file)):
        try:
            runs[name] = run_sweep(file, out / name, force=force, resume=resume, show_progress=show_progress)
        except Interrupted as exc:  # while a sweep planned: its sweep files, and any sweep before it, are kept
            return Assessment(out, EXIT_INTERRUPTED[signal.Signals(exc.signum)], True, {})
        if runs[name].interrupted:
            return Assessment(out, runs[name].exit_code, True, {})
    strong = runs["strength"].rows
    ladder = strong[:len(masses)]
    held = [bool(r["ok"]) for r in ladder]
    upto = next((j for j, ok in enumerate(held) if not ok), len(held))  # the first mass not held
    pushed = strong[len(masses)]
    sure = runs["sureness"].rows
    held_draws = sum(bool(r["ok"]) for r in sure)
    lo, hi = wilson(held_draws, len(sure))
    failures = Counter(why(r["reasons"]) for r in sure if not r["ok"])
    report = {
        "scenario": str(base),
        "object": {k: described["object"][k] for k in ("shape", "extents_m", "mass_kg", "friction", "collision_pieces")},
        "grasp": chosen,
        "holds": {"ok": held[0], "mass_kg": masses[0], "reasons": ladder[0]["reasons"]},
        "strength": {
            "grip": grip_words,
            "masses_kg": masses, "ok": held,
            "reasons": [r["reasons"] for r in ladder],
            "held_up_to_kg": masses[upto - 1] if upto > 0 else None,
            "held_up_to_factor": factors[upto - 1] if upto > 0 else None,
            "first_not_held": None if upto == len(held) else {"mass_kg": masses[upto], "reasons": ladder[upto]["reasons"]},
            "pushed_with_twice_its_weight": {"ok": bool(pushed["ok"]), "reasons": pushed["reasons"]},
        },
        "sureness": {
            "noise": {"position_m": noise[0], "yaw_rad": noise[1]}, "draws": len(sure), "ok": held_draws,
            "rate": held_draws / len(sure), "wilson_95": [lo, hi],
            "failures": [{"why": w, "count": c} for w, c in failures.most_common()],
        },
        "sweeps": {name: str(o.out_dir) for name, o in runs.items()},
    }
    atomic_write_json(out / ASSESSMENT, report)
    return Assessment(out, 0 if held[0] else 1, False, report)


def lines(a: Assessment) -> list[str]:
    """What ``handsim assess`` prints of an assessment."""
    r = a.report
    h, s, u = r["holds"], r["strength"], r["sureness"]
    from handsim.grasp.variant import grasp_words

    out = [f"grasp:    {grasp_words(r['grasp'])}",
           f"holds:    {'yes' if h['ok'] else 'no'}, at its {h['mass_kg']:g} kg"
           + ("" if h["ok"] else f": {h['reasons'].split('; ')[0]}")]
    if s["held_up_to_kg"] is None:
        out.append(f"strength: not held at its own mass (the grip {s['grip']})")
    else:
        top = s["held_up_to_factor"]
        tried = ", ".join(f"{m:g}" for m in s["masses_kg"])
        out.append(f"strength: held at each mass tried up to {s['held_up_to_kg']:g} kg ({top:g} × its own; tried {tried} kg, "
                   f"none between; the grip {s['grip']})"
                   + ("" if s["first_not_held"] is None else
                      f"; at {s['first_not_held']['mass_kg']:g} kg: {s['first_not_held']['reasons'].split('; ')[0]}"))
        p = s["pushed_with_twice_its_weight"]
        out.append("          at its own mass pushed and twisted with twice its weight: "
                   + ("ok" if p["ok"] else p["reasons"].split("; ")[0]))
    lo, hi = u["wilson_95"]
    out.append(f"sureness: {u['ok']} of {u['draws']} ok with the pose told with noise σ {1000 * u['noise']['position_m']:g} mm "
               f"and {u['noise']['yaw_rad']:g} rad ({100 * u['rate']:.0f}%; 95% interval {100 * lo:.0f}–{100 * hi:.0f}%)")
    for f in u["failures"][:5]:
        out.append(f"          {f['count']} × {f['why']}")
    return out
