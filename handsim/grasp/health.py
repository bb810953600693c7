"""The physics' health, per simulation of a batch: what ends a simulation as diverged, and why.

After every tick: MuJoCo resets a simulation whose acceleration blows up (its clock restarts), a
non-finite state, or a contact deeper than the divergence bound (``Simulation.max_penetration``);
one cheap test of the whole batch first, per simulation only when it fails. At the end of every
phase: MuJoCo's warnings, which a batch exposes only in a simulation's whole MjData (any is a
failure, as in a plain ``mj_step`` loop).
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import mujoco.batch
import numpy as np

__all__ = ["Health"]


class Health:
    """The reasons, by simulation, that the physics of a batch failed.

    Args:
        bounds: (n,) each simulation's divergence bound on a contact's penetration [m].
        timestep: the physics step [s]; ``steps``: physics steps per control tick.
    """

    def __init__(self, bounds: np.ndarray, timestep: float, steps: int) -> None:
        self.bounds = np.asarray(bounds, dtype=float)
        self.bound_min = float(self.bounds.min())
        self.timestep, self.tick_s = timestep, steps * timestep
        self.failed: dict[int, str] = {}
        self.expected = np.zeros(len(self.bounds))  # (n,) each simulation's clock as it should be [s]

    def start(self, clocks: np.ndarray) -> None:
        self.failed = {}
        self.expected = np.array(clocks, dtype=float)

    def stepped(self, ids: np.ndarray | slice, errors: dict[int, str]) -> None:
        """The simulations ``ids`` took a tick; ``errors``: MuJoCo's error, by simulation, of those
        whose step raised one (``mujoco.batch.Batch.error``)."""
        for i, message in errors.items():
            t = self.expected[i]
            self.failed[int(i)] = f"physics diverged at t = {t:.4f}..{t + self.tick_s:.4f} s: MuJoCo error ({message})"
        self.expected[ids] += self.tick_s

    def check(self, sims: np.ndarray, ids: np.ndarray | slice, clock: np.ndarray, q: np.ndarray, v: np.ndarray,
              touching: np.ndarray, depth: np.ndarray) -> list[int]:
        """After a tick of ``sims`` (their rows ``ids`` of the batch's arrays): their clocks (k,)
        [s], qpos and qvel, whether anything touches (k,) and the deepest contact (k,) [m].
        Returns those of ``sims`` that have failed (their reasons in ``failed``)."""
        expected = self.expected[ids]
        sound = (np.abs(clock - expected).max() <= 0.5 * self.timestep and np.isfinite(q).all()
                 and np.isfinite(v).all() and depth.max() <= self.bound_min)
        if not self.failed and sound:
            return []
        self._diagnose(sims, clock - expected, q, v, touching, depth, self.bounds[ids], expected)
        return [int(i) for i in sims if int(i) in self.failed]

    def _diagnose(self, sims: np.ndarray, clock_error: np.ndarray, q: np.ndarray, v: np.ndarray, touching: np.ndarray,
                  depth: np.ndarray, bound: np.ndarray, t_end: np.ndarray) -> None:
        reset = np.abs(clock_error) > 1e-6  # a reset restarts the clock: off by at least a step
        finite = np.isfinite(q).all(axis=1) & np.isfinite(v).all(axis=1)
        deep = np.where(touching, depth, 0.0)
        for j in np.flatnonzero(reset | ~finite | (deep > bound)):
            i = int(sims[j])
            if i in self.failed:
                continue
            when = f"t = {t_end[j] - self.tick_s:.4f}..{t_end[j]:.4f} s"
            if reset[j]:
                self.failed[i] = f"physics diverged at {when}: MuJoCo warning mjWARN_BADQACC (it reset the simulation)"
            elif not finite[j]:
                self.failed[i] = f"physics diverged at {when}: non-finite state"
            else:
                self.failed[i] = (f"physics diverged at {when}: a contact penetrates {deep[j] * 1e3:.1f} mm "
                                  f"(bound {bound[j] * 1e3:.0f} mm)")

    def phase_end(self, batch: mujoco.batch.Batch, sims: Sequence[int] | np.ndarray, phases: Sequence[str],
                  scratch: mujoco.MjData, clocks: np.ndarray) -> list[int]:
        """MuJoCo's warnings of simulations ending a phase (``phases``, by name) at ``clocks`` [s];
        returns those that failed now."""
        out = []
        for i, phase, t in zip(sims, phases, clocks):
            counts = batch.get_data(int(i), scratch).warning.number
            if counts.any() and int(i) not in self.failed:
                names = ", ".join(mujoco.mjtWarning(w).name for w in np.flatnonzero(counts))
                self.failed[int(i)] = f"physics diverged by t = {t:.4f} s (in the {phase} phase): MuJoCo warning {names}"
                out.append(int(i))
        return out
