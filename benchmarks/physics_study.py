"""Can the grasps' physics be made cheaper without giving up accuracy?

    python benchmarks/physics_study.py

1. The bare physics of the power grasp (its own recorded inputs replayed, as in bench_grasp.py)
   under other MuJoCo settings, best of 5 each: what each costs, and where the object ends.
3. Every grasp scenario run whole at lower control and recording rates (the IK and logging per
   simulated second shrink; the physics does not).
2. Every grasp scenario run whole at a coarser timestep (the scenario's ``timestep`` override, the
   control rate kept at an integer number of steps per tick), with and without a stiffer solimp
   on the DIP/PIP couplings: success, the coupling's worst error (bound: 5e-3 rad), penetration,
   and the time spent stepping.
"""

from __future__ import annotations

import re
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path

import mujoco
from bench_grasp import replay, start_state  # the same bare loop as bench_grasp.py

from handsim.paths import MODELS_DIR, SCENARIOS_DIR
from handsim.runner import run_scenario
from handsim.scenario import load_scenario
from handsim.tasks.grasp import GraspTask

GRASPS = ("power_grasp_cylinder", "pinch_sphere", "box_grasp")


def settings_table(tmp: Path) -> None:
    name = "power_grasp_cylinder"
    inputs = run_scenario(SCENARIOS_DIR / f"{name}.toml", tmp / "ref", show_progress=False).task.inputs
    task = GraspTask(load_scenario(SCENARIOS_DIR / f"{name}.toml"))
    steps = task.steps_per_tick

    state = start_state(task)

    def bare(edit: Callable[[mujoco.MjSpec], None]) -> tuple[float, float]:
        spec = task.sim.spec.copy()
        edit(spec)
        m = spec.compile()
        d = mujoco.MjData(m)
        best = min(replay(m, d, state, inputs, steps) for _ in range(5))
        return best, float(d.xpos[m.body("object").id][2])

    def option(**kw: object) -> Callable[[mujoco.MjSpec], None]:
        def edit(spec: mujoco.MjSpec) -> None:
            for k, v in kw.items():
                setattr(spec.option, k, v)
        return edit

    def floor_off(spec: mujoco.MjSpec) -> None:
        spec.geom("floor").contype = spec.geom("floor").conaffinity = 0

    def primitive(spec: mujoco.MjSpec) -> None:
        g = spec.geom("object")
        r, half = task.obj.size
        g.type, g.size, g.quat = mujoco.mjtGeom.mjGEOM_CYLINDER, [r, half, 0], [0.7071068, 0.7071068, 0, 0]

    variants: list[tuple[str, Callable[[mujoco.MjSpec], None]]] = [
        ("as shipped", lambda spec: None),
        ("floor not colliding", floor_off),
        ("pyramidal cones", option(cone=mujoco.mjtCone.mjCONE_PYRAMIDAL)),
        ("Euler integrator", option(integrator=mujoco.mjtIntegrator.mjINT_EULER)),
        ("CG solver", option(solver=mujoco.mjtSolver.mjSOL_CG)),
        ("solver tolerance 1e-6", option(tolerance=1e-6)),
        ("ccd 10 iterations, tol 1e-5", option(ccd_iterations=10, ccd_tolerance=1e-5)),
        ("object as a primitive cylinder", primitive),
    ]
    print(f"{name}: bare physics of its own inputs, 5 s simulated, best of 5")
    print(f"| {'setting':<32} | {'wall [ms]':>9} | {'RTF':>5} | {'object z at end [m]':>19} |")
    print(f"|{'-' * 34}|{'-' * 11}|{'-' * 7}|{'-' * 21}|")
    for label, edit in variants:
        wall, z = bare(edit)
        print(f"| {label:<32} | {wall * 1e3:>9.1f} | {5.0 / wall:>5.0f} | {z:>19.4f} |")


def fastest_variant(name: str, tag: str, tmp: Path, model: Path, timestep: float = 0.0, rate: float = 100.0,
                    repeats: int = 3) -> dict:
    """Run a grasp scenario changed in its model, timestep and control/recording rate; the summary
    of the fastest of a few runs (this machine's timings vary)."""
    text = (SCENARIOS_DIR / f"{name}.toml").read_text()
    text = re.sub(r'model = "[^"]+"', f'model = "{model}"', text)
    text = text.replace("seed = 0", f"seed = 0\ntimestep = {timestep}", 1)
    text = re.sub(r"control_rate = [0-9.]+", f"control_rate = {rate}", text) + f"\n[recording]\nrate = {rate}\n"
    path = tmp / f"{name}_{tag}.toml"
    path.write_text(text)
    runs = [run_scenario(path, tmp / "runs" / f"{path.stem}-{k}", show_progress=False).summary for k in range(repeats)]
    return min(runs, key=lambda s: s["timing"]["wall_s"])


def timestep_table(tmp: Path) -> None:
    models = tmp / "models"
    shutil.copytree(MODELS_DIR, models)
    stiff = models / "hand" / "hand_stiff.xml"
    text = (models / "hand" / "hand.xml").read_text()
    stiff.write_text(re.sub(r'(polycoef="0 [0-9.]+ 0 0 0" solref="[0-9.]+ 1")', r'\1 solimp="0.99 0.999 0.001 0.5 2"', text))
    scene = models / "hand" / "scene_grasp_stiff.xml"
    scene.write_text((models / "hand" / "scene_grasp.xml").read_text().replace('file="hand.xml"', 'file="hand_stiff.xml"'))
    print("\nWhole grasp runs at other timesteps (control and recording rate: a whole number of steps per tick;\n"
          "fastest of 3)")
    print(f"| {'scenario':<21} | {'dt [ms]':>7} | {'rate [Hz]':>9} | {'coupling':>8} | {'ok':<3} | "
          f"{'DIP error [rad]':>15} | {'penetr. [mm]':>12} | {'step [ms]':>9} | {'wall [ms]':>9} |")
    print(f"|{'-' * 23}|{'-' * 9}|{'-' * 11}|{'-' * 10}|{'-' * 5}|{'-' * 17}|{'-' * 14}|{'-' * 11}|{'-' * 11}|")
    for name in GRASPS:
        for dt, rate, coupling in ((0.002, 100.0, "shipped"), (0.004, 125.0, "shipped"), (0.004, 125.0, "stiffer"),
                                   (0.005, 100.0, "shipped")):
            model = scene if coupling == "stiffer" else models / "hand" / "scene_grasp.xml"
            s = fastest_variant(name, f"{dt}_{coupling}", tmp, model, timestep=dt, rate=rate)
            m, t = s["metrics"], s["timing"]
            print(f"| {name:<21} | {dt * 1e3:>7.1f} | {rate:>9.0f} | {coupling:>8} | {'yes' if s['ok'] else 'NO':<3} | "
                  f"{max(m['coupling_max_error_rad'].values()):>15.2e} | {m['max_penetration_m'] * 1e3:>12.2f} | "
                  f"{t['step_s'] * 1e3:>9.1f} | {t['wall_s'] * 1e3:>9.1f} |")
    print("Coupling bound (issue 5): 5e-3 rad in every finger during the grasps.")


def rates_table(tmp: Path) -> None:
    print("\nWhole grasp runs at lower control and recording rates (2 ms timestep; fastest of 3)")
    print(f"| {'scenario':<21} | {'rate [Hz]':>9} | {'ok':<3} | {'DIP error [rad]':>15} | {'IK/tick ran [µs]':>16} | "
          f"{'wall [ms]':>9} | {'RTF':>5} |")
    print(f"|{'-' * 23}|{'-' * 11}|{'-' * 5}|{'-' * 17}|{'-' * 18}|{'-' * 11}|{'-' * 7}|")
    for name in GRASPS:
        for rate in (100.0, 50.0, 25.0):
            s = fastest_variant(name, f"rate{rate:.0f}", tmp, MODELS_DIR / "hand" / "scene_grasp.xml", rate=rate)
            m, t = s["metrics"], s["timing"]
            print(f"| {name:<21} | {rate:>9.0f} | {'yes' if s['ok'] else 'NO':<3} | "
                  f"{max(m['coupling_max_error_rad'].values()):>15.2e} | {m['ik_per_tick_us']['mean_when_run']:>16.0f} | "
                  f"{t['wall_s'] * 1e3:>9.1f} | {t['real_time_factor']:>5.1f} |")


def main() -> None:
    with tempfile.TemporaryDirectory() as tmpdir:
        settings_table(Path(tmpdir))
        timestep_table(Path(tmpdir))
        rates_table(Path(tmpdir))


if __name__ == "__main__":
    main()
