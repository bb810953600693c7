"""IK benchmark: every solver on the same targets of the paper's finger, measured in one run.

    python benchmarks/bench_ik.py [--targets 10000] [--seed 0]

Solvers: "neural" back-propagates the plain fingertip error (the paper's scheme as written),
"neural-m" the modified error (the minimum-norm Gauss-Newton direction, see ik/neural.py).
Prints one table: µs per target, the ratio to the per-target DLS loop, mean iterations, % solved
and max fingertip error; then the neural IK's dynamic learning rate against fixed rates, and the
goals of issue 3. Per-target rows (a Python loop of one-target solves) run on the first targets of
the same set; the exact solver's row is the speed limit. Every solve() first validates its targets
against the exact workspace (NaN, distance, MCP range): the "exact per target" row is that check
alone, the fixed cost of any one-target call.
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # the repository: its packages, benchmarks included

import numpy as np  # noqa: E402

from handsim.curves import paper_curve  # noqa: E402
from handsim.paths import MODELS_DIR, PAPER_FINGER_SCENE  # noqa: E402
from ik import DLSIK, Finger, IKResult, NeuralIK, solve_exact  # noqa: E402


def sample_targets(finger: Finger, n: int, seed: int) -> np.ndarray:
    lim = finger.coupled_limits
    return finger.tip(np.random.default_rng(seed).uniform(lim[:, 0], lim[:, 1], size=(n, 2)))


REPEATS = 3  # each row's time is the best of this many runs (the machine's timings vary by ~±20%)


def timed(fn: Callable[[], IKResult], repeats: int = REPEATS) -> tuple[IKResult, float]:
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = fn()
        best = min(best, time.perf_counter() - t0)
    return res, best


def loop(solve: Callable[[np.ndarray], IKResult], targets: np.ndarray) -> IKResult:
    parts = [solve(t[None]) for t in targets]
    return IKResult(
        np.concatenate([p.theta for p in parts]),
        np.concatenate([p.error for p in parts]),
        np.concatenate([p.iterations for p in parts]),
        np.concatenate([p.converged for p in parts]),
        parts[0].solver,
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--targets", type=int, default=10000)
    ap.add_argument("--per-target", type=int, default=1000, help="targets for the per-target loops")
    ap.add_argument("--mink-targets", type=int, default=300)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()

    finger = Finger.from_mjcf(PAPER_FINGER_SCENE)
    tol = 5e-4
    targets = sample_targets(finger, args.targets, args.seed)
    few = targets[: args.per_target]
    curve = paper_curve(21)

    rows: list[tuple[str, str, int, float, IKResult]] = []

    def add(name: str, mode: str, fn: Callable[[], IKResult], n: int) -> IKResult:
        fn_res, dt = timed(fn)
        rows.append((name, mode, n, dt / n * 1e6, fn_res))
        return fn_res

    solve_exact(finger, targets[:10])  # warm caches
    add("exact", "batched", lambda: solve_exact(finger, targets), len(targets))
    add("exact", "per target", lambda: loop(lambda t: solve_exact(finger, t), few), len(few))
    add("neural", "batched cold", lambda: NeuralIK(finger, tol, seed=0).solve(targets), len(targets))
    add("neural", "per target cold", lambda: loop(NeuralIK(finger, tol, seed=0).solve, few), len(few))
    warm = add("neural", "warm along eq. (10)", lambda: NeuralIK(finger, tol, seed=0).solve_path(curve), len(curve))
    add("neural-m", "batched cold", lambda: NeuralIK(finger, tol, seed=0, error="modified").solve(targets), len(targets))
    add("neural-m", "per target cold", lambda: loop(NeuralIK(finger, tol, seed=0, error="modified").solve, few), len(few))
    add("neural-m", "warm along eq. (10)",
        lambda: NeuralIK(finger, tol, seed=0, error="modified").solve_path(curve), len(curve))
    add("dls", "batched", lambda: DLSIK(finger, tol).solve(targets), len(targets))
    add("dls", "per target", lambda: loop(DLSIK(finger, tol).solve, few), len(few))
    try:
        from benchmarks.mink_ik import MinkIK

        mink_solver = MinkIK(PAPER_FINGER_SCENE, tolerance=tol)
        add("mink", "per target", lambda: mink_solver.solve(targets[: args.mink_targets]), args.mink_targets)
    except ImportError as exc:
        print(f"(mink row skipped: {exc})")

    ref = next(r for r in rows if r[0] == "dls" and r[1] == "per target")[3]
    print(f"\nIK on the paper finger, tolerance {tol * 1e3:.1f} mm, {platform.processor() or platform.machine()}, "
          f"numpy {np.__version__}; best of {REPEATS} runs; ratio = µs per target / DLS per-target loop")
    print(f"| {'solver':<9}| {'mode':<20}| {'targets':>7} | {'µs/target':>9} | {'ratio':>6} | {'mean iter':>9} | "
          f"{'solved':>7} | {'max err [mm]':>12} |")
    print(f"|{'-' * 10}|{'-' * 21}|{'-' * 9}|{'-' * 11}|{'-' * 8}|{'-' * 11}|{'-' * 9}|{'-' * 14}|")
    for name, mode, n, us, res in rows:
        print(f"| {name:<9}| {mode:<20}| {n:>7} | {us:>9.1f} | {us / ref:>6.3f} | {res.iterations.mean():>9.1f} | "
              f"{100 * res.converged.mean():>6.1f}% | {res.error.max() * 1e3:>12.4f} |")

    # Dynamic learning rate against fixed ones, on the same first targets.
    sub = targets[:1000]
    print(f"\nLearning rate, neural batched cold on the first {len(sub)} targets (cap 2000 iterations)")
    print(f"| {'learning rate':<22}| {'µs/target':>9} | {'mean iter':>9} | {'max iter':>8} | {'solved':>7} |")
    print(f"|{'-' * 23}|{'-' * 11}|{'-' * 11}|{'-' * 10}|{'-' * 9}|")
    rates: list[str | float] = ["dynamic", 10.0, 30.0, 100.0, 300.0]
    for lr in rates:
        def solve(lr: str | float = lr) -> IKResult:
            return NeuralIK(finger, tol, seed=0, learning_rate=lr).solve(sub)

        res, dt = timed(solve)
        label = "dynamic (β, σ, P, Q)" if lr == "dynamic" else f"fixed η = {lr:g}"
        print(f"| {label:<22}| {dt / len(sub) * 1e6:>9.1f} | {res.iterations.mean():>9.1f} | {res.iterations.max():>8d} | "
              f"{100 * res.converged.mean():>6.1f}% |")

    cold = next(r for r in rows if r[0] == "neural" and r[1] == "batched cold")
    print("\nGoals (issue 3)")
    print(f"  batched cold ≤ 50 µs/target:            {cold[3]:.1f} µs  {'met' if cold[3] <= 50 else 'NOT met'}")
    print(f"  batched cold ≤ 0.5 × DLS per-target:    {cold[3] / ref:.3f}  {'met' if cold[3] <= 0.5 * ref else 'NOT met'}")
    print(f"  warm along eq. (10) ≤ 15 iter/target:   {warm.iterations.mean():.1f}  "
          f"{'met' if warm.iterations.mean() <= 15 else 'NOT met'}")
    print(f"  100% solved:                            {'met' if all(r[4].converged.all() for r in rows) else 'NOT met'}")
    tracking()


def tracking(ticks: int = 80, repeats: int = 5) -> None:
    """The grasp's control loop in isolation: the hand's five fingers tracked together, one call of
    ``track`` per tick, along smooth joint-space paths (targets from their FK), warm from tick 0."""
    hand = MODELS_DIR / "hand" / "hand.xml"
    fingers = [Finger.from_mjcf(hand, name) for name in ("index", "middle", "ring", "little", "thumb")]
    s = np.linspace(0.0, 1.0, ticks + 1)[:, None]
    paths = []
    for f in fingers:  # from a tenth to two thirds of each joint range: a closing finger
        lim = f.coupled_limits
        theta = lim[:, 0] + (0.1 + 0.57 * (3 * s**2 - 2 * s**3)) * (lim[:, 1] - lim[:, 0])  # (T+1, 2)
        paths.append(f.tip(theta))
    targets = np.stack(paths, axis=1)  # (T+1, 5, 2)
    best, iters, solved = float("inf"), np.zeros(0, dtype=int), True
    for _ in range(repeats):
        solver = NeuralIK(fingers, error="modified")
        solver.warm_up(targets[0])  # the cold start, as the grasp does in setup
        t0 = time.perf_counter()
        results = [solver.track(t) for t in targets[1:]]
        best = min(best, time.perf_counter() - t0)
        iters = np.array([r.iterations.max() for r in results])
        solved = solved and all(r.converged.all() for r in results)
    step = np.linalg.norm(np.diff(targets, axis=0), axis=2).max()
    print(f"\nTracking the hand's five fingers, {ticks} ticks of up to {step * 1e3:.1f} mm per finger (best of {repeats})")
    print(f"  neural-m track(): {best / ticks * 1e6:.0f} µs per tick; ticks by learning iterations (0, 1, ...): "
          f"{np.bincount(iters).tolist()}; all solved: {'yes' if solved else 'NO'}")


if __name__ == "__main__":
    main()
