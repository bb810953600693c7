"""Time to first result: whole processes against the bare cost of their imports, and the cost of
one exact IK call.

Each command's process wall time is the median of alternated runs (command, baseline, command,
...), so that drifts of this machine's speed hit both alike:

- the paper scenario, ``handsim run scenarios/paper_curve.toml``, against
  ``python -c "import mujoco, rerun, numpy"`` (goal: <= 1.5x);
- ``handsim ik 0.08 0.04``, against ``python -c "import mujoco, numpy"`` (goal: <= 1.3x).

Then ``solve_exact`` on one target (goal: <= 60 us; the scalar path for a few rows) and per target
on 10 000 rows, each beside the vectorised path on the same input.

    python benchmarks/bench_startup.py [--runs 15]
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import timeit
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PY = sys.executable
HANDSIM = [PY, "-m", "handsim"]


def wall(cmd: list[str], env: dict[str, str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env, cwd=ROOT)
    return time.perf_counter() - t0


def alternate(cmd: list[str] | None, make_cmd, baseline: list[str], runs: int, env: dict[str, str]) -> tuple[float, float]:
    """Medians [s] of the command's and the baseline's wall times over alternated runs."""
    ours, base = [], []
    wall(baseline, env)  # warm the file cache for both
    wall(cmd or make_cmd(), env)
    for _ in range(runs):
        ours.append(wall(cmd or make_cmd(), env))
        base.append(wall(baseline, env))
    return statistics.median(ours), statistics.median(base)


def table(header: list[str], rows: list[list[str]]) -> None:
    """Print a Markdown table, text left-aligned and numbers right-aligned."""
    widths = [max(len(r[i]) for r in [header, *rows]) for i in range(len(header))]

    def cell(text: str, i: int) -> str:
        return text.rjust(widths[i]) if text[:1].isdigit() else text.ljust(widths[i])

    print("| " + " | ".join(h.ljust(w) for h, w in zip(header, widths)) + " |")
    print("|" + "|".join("-" * (w + 2) for w in widths) + "|")
    for r in rows:
        print("| " + " | ".join(cell(c, i) for i, c in enumerate(r)) + " |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=15, help="alternated runs per command (default: %(default)s)")
    args = parser.parse_args()
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "MUJOCO_GL")}  # headless

    tmp = Path(tempfile.mkdtemp())
    counter = iter(range(10**6))

    def paper_run() -> list[str]:
        return [*HANDSIM, "run", "scenarios/paper_curve.toml", "--out", str(tmp / f"run{next(counter)}")]

    try:
        run_s, base_run = alternate(None, paper_run, [PY, "-c", "import mujoco, rerun, numpy"], args.runs, env)
        ik_s, base_ik = alternate([*HANDSIM, "ik", "0.08", "0.04"], None, [PY, "-c", "import mujoco, numpy"], args.runs, env)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    sys.path.insert(0, str(ROOT))
    from ik import Finger, solve_exact
    from ik.exact import ExactIK, check_targets, coupled_theta, tip_error

    finger = Finger.from_mjcf(ROOT / "models" / "finger" / "scene.xml")

    def vectorised(targets: np.ndarray) -> None:  # the path every call took before the scalar one
        t, fa, theta12, _ = check_targets(finger, targets)
        coupled_theta(fa, theta12), tip_error(fa, theta12, t)

    one = [[0.08, 0.04]]
    rng = np.random.default_rng(0)
    lim = finger.coupled_limits
    rows = finger.tip(rng.uniform(lim[:, 0], lim[:, 1], size=(10_000, 2)))
    n = 5000
    one_us = min(timeit.repeat(lambda: solve_exact(finger, one), number=n, repeat=5)) / n * 1e6
    one_vec_us = min(timeit.repeat(lambda: vectorised(np.array(one)), number=n, repeat=5)) / n * 1e6
    rows_us = min(timeit.repeat(lambda: ExactIK(finger).solve(rows), number=10, repeat=5)) / 10 / len(rows) * 1e6
    rows_vec_us = min(timeit.repeat(lambda: vectorised(rows), number=10, repeat=5)) / 10 / len(rows) * 1e6

    print(f"Time to first result, headless; medians of {args.runs} alternated runs each (wall of the whole process)")
    table(["command", "wall [s]", "baseline", "wall [s]", "ratio", "goal"], [
        ["handsim run scenarios/paper_curve.toml", f"{run_s:.3f}", 'python -c "import mujoco, rerun, numpy"',
         f"{base_run:.3f}", f"{run_s / base_run:.2f}", "<= 1.5"],
        ["handsim ik 0.08 0.04", f"{ik_s:.3f}", 'python -c "import mujoco, numpy"', f"{base_ik:.3f}",
         f"{ik_s / base_ik:.2f}", "<= 1.3"],
    ])
    print()
    print("solve_exact on the paper finger; best of 5 repeats")
    table(["call", "µs per target", "vectorised path, same input [µs]", "ratio", "goal"], [
        ["one target", f"{one_us:.1f}", f"{one_vec_us:.1f}", f"{one_us / one_vec_us:.2f}", "<= 60 µs"],
        ["10 000 targets, per target", f"{rows_us:.2f}", f"{rows_vec_us:.2f}", f"{rows_us / rows_vec_us:.2f}", "as before"],
    ])
    print(f"run_vs_imports: {run_s / base_run:.2f}")
    print(f"ik_vs_imports: {ik_s / base_ik:.2f}")


if __name__ == "__main__":
    main()
