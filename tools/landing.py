"""Where each fingertip pad meets the object against where the planner put its contact:
``python -m tools.landing [--run] [SCENARIO ...]`` (default: the five shipped grasps and the
library's objects) prints, for every active finger of each plan made from above (its finger
planes vertical, the object's sections by them the planner's own), how far above its planned
touch its pad first meets the object's section on the straight line its squeeze targets follow
(pre-contact point to squeeze target), and the surface's normal there against the planned one
(its elevation: + where the surface faces up, so that the pad presses the object down). With
``--run`` each scenario is also run and the pad's first contact with the object in the physics is
measured the same way (its distal geom's first contact point, above the planned touch).

The squeeze target lies a compliance-weighted press beyond the touch (``handsim.grasp.planner``:
``J C Jᵀ (-n) f``, so that the servos press purely along the normal), and the straight line to it
passes the touch wherever that press is not along the way the pad comes in: a measurement, not a
check. docs/objects.md ("Where the pads land") holds the last table.
"""

from __future__ import annotations

import math
import sys
import tempfile
from pathlib import Path

import mujoco
import numpy as np

from handsim.errors import ScenarioError
from tools.options import checked

ROOT = Path(__file__).resolve().parents[1]
SAMPLES = 201  # points along a squeeze line searched for its first touch, then bisected
BISECT = 30


def _first_touch(section, a: np.ndarray, b: np.ndarray, r: float) -> np.ndarray | None:
    """(2,) the pad centre's first point on the segment a -> b (section coordinates) within ``r``
    of the section's outline (None: it never comes so near)."""
    w = np.linspace(0.0, 1.0, SAMPLES)
    clear = section.outside(a + w[:, None] * (b - a), r)
    if clear.all() or not clear[0]:
        return None
    k = int(np.argmin(clear))
    lo, hi = float(w[k - 1]), float(w[k])
    for _ in range(BISECT):
        mid = 0.5 * (lo + hi)
        if section.outside((a + mid * (b - a))[None], r)[0]:
            lo = mid
        else:
            hi = mid
    return a + hi * (b - a)


def _outward(section, p: np.ndarray) -> np.ndarray:
    """(2,) the unit direction from the outline's nearest point to ``p`` (outside it)."""
    a, d = section.segments[:, 0], section.segments[:, 1] - section.segments[:, 0]
    w = np.clip(np.einsum("si,si->s", p - a, d) / np.maximum(np.einsum("si,si->s", d, d), 1e-30), 0.0, 1.0)
    q = a + w[:, None] * d
    k = int(np.argmin(np.linalg.norm(q - p, axis=1)))
    return (p - q[k]) / max(float(np.linalg.norm(p - q[k])), 1e-30)


def _elevation(n_s: float, n_z: float) -> float:
    """[°] a normal's elevation above the horizontal in its finger's plane."""
    return math.degrees(math.atan2(n_z, abs(n_s)))


def landings(path: Path) -> tuple[str, dict[str, tuple[float, float, float]]] | str:
    """(the grasp's words, {finger: (landing above its touch [m], planned elevation [°], landing
    elevation [°])}) of the scenario's plan, or why it is not measured."""
    from handsim.config.scenario import load_scenario
    from handsim.grasp.planner import horizontal
    from handsim.grasp.variant import GraspVariant

    try:
        v = GraspVariant(load_scenario(path))
    except ScenarioError:
        return "refused"
    plan, sim = v.plan, v.sim
    if plan.approach.name != "top":
        return f"not measured ({plan.approach.name} approach: its fingers' planes are not vertical)"
    m, d = sim.model, sim.data
    v.reset_to_start()
    hand = sim.hand
    d.mocap_pos[hand.palm_mocap] = plan.palm  # the palm where the plan puts it (its fingers' planes with it)
    d.qpos[hand.palm_qpos:hand.palm_qpos + 3] = plan.palm
    mujoco.mj_forward(m, d)
    origin, rot = sim.plane_frames()
    out = {}
    for f, fp in plan.fingers.items():
        i = sim.finger_names.index(f)
        r = float(sim.hand.tip_radius[i])
        u = horizontal(rot[i])
        section = v.perceived.section(origin[i], u)
        if section is None:
            continue
        pre, sq = (origin[i] + np.array([fp.approach[-1], fp.squeeze]) @ rot[i].T)
        a, b = np.array([pre @ u, pre[2]]), np.array([sq @ u, sq[2]])
        p = _first_touch(section, a, b, r)
        if p is None:
            continue
        n = _outward(section, p)
        touch_z = fp.contact_world[2] + r * fp.normal_world[2]
        out[f] = (float(p[1] - touch_z), _elevation(fp.normal_world @ u, fp.normal_world[2]), _elevation(*n))
    return v.describe()["grasp"]["type"], out


def run_landings(path: Path, out: Path) -> tuple[bool, dict[str, tuple[float, float]]]:
    """The scenario run: (ok, {finger: (its pad's first contact above its planned contact [m], the
    object's outward normal's elevation there [°])}), from each finger's distal geom's first contact
    with the object."""
    from handsim.runner import run_scenario

    first: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    seen: dict = {}

    class FirstContacts:
        def start(self, b) -> None:
            seen["b"], seen["d"] = b, mujoco.MjData(b.variants[0].sim.model)

        def before_step(self, k: int) -> None:
            pass

        def after_step(self, k: int) -> None:
            b, d = seen["b"], seen["d"]
            b.final_data(0, d)
            model = b.variants[0].sim.model
            obj = b.variants[0].object_geoms
            for j in range(d.ncon):
                c = d.contact[j]
                g1, g2 = int(c.geom[0]), int(c.geom[1])
                if c.dist >= 0 or (g1 in obj) == (g2 in obj):
                    continue
                other = g2 if g1 in obj else g1
                name = model.geom(other).name
                if name.endswith("_distal_collision") and name.split("_")[0] not in first:
                    # MuJoCo's normal points from geom1 to geom2: the object's outward normal points to the pad
                    first[name.split("_")[0]] = (c.pos.copy(), -c.frame[:3] if g1 == other else c.frame[:3].copy())

        def finish(self) -> None:
            pass

    outcome = run_scenario(path, out, force=True, show_progress=False, hooks=[FirstContacts()])
    plan = outcome.summary.get("plan") or {}
    result = {}
    for f, (pos, n) in first.items():
        fp = plan.get("fingers", {}).get(f)
        if fp is None:
            continue
        result[f] = (float(pos[2] - fp["contact_world_m"][2]), math.degrees(math.asin(float(np.clip(n[2], -1, 1)))))
    return bool(outcome.summary["ok"]), result


def main(argv: list[str]) -> int:
    """``[--run] [SCENARIO ...]``: the table of where the pads land."""
    argv = list(argv)
    code = checked(argv, __doc__, "tools.landing", "python -m tools.landing [--run] [SCENARIO ...]", ("--run",))
    if code is not None:
        return code
    run = "--run" in argv
    paths = [Path(a) for a in argv if a != "--run"] or [
        *(ROOT / "scenarios" / f"{g}.toml" for g in ("power_grasp_cylinder", "envelop_cylinder", "pinch_sphere",
                                                     "box_grasp", "tripod_sphere")),
        *sorted((ROOT / "scenarios" / "objects").glob("*.toml"))]
    missing = [p for p in paths if not p.is_file()]
    if missing:
        print(f"tools.landing: {missing[0]} is not a scenario file", file=sys.stderr)
        return 2
    print("| scenario | grasp | finger | its squeeze line meets the object above its touch [mm] | normal elevation "
          "planned → there [°] |" + (" in the run: first contact above the touch [mm], its elevation [°] |" if run else ""))
    print("|---|---|---|---|---|" + ("---|" if run else ""))
    with tempfile.TemporaryDirectory() as tmp:
        for path in paths:
            got = landings(path)
            if isinstance(got, str):
                print(f"| {path.stem} | {got} | | | |" + (" |" if run else ""), flush=True)
                continue
            kind, fingers = got
            ran = run_landings(path, Path(tmp) / path.stem)[1] if run else {}
            for f, (dz, el0, el) in fingers.items():
                extra = ""
                if run:
                    extra = (f" {1e3 * ran[f][0]:+.1f}, {ran[f][1]:+.0f} |" if f in ran else " no contact |")
                print(f"| {path.stem} | {kind} | {f} | {1e3 * dz:+.1f} | {el0:+.0f} → {el:+.0f} |{extra}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
