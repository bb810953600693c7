"""What a run can do: the limits a scenario is checked against before anything runs.

Each limit follows from the physics or the machine, and its message says which:

- **Steps**: one simulation takes at most ``MAX_STEPS`` physics steps (at the hand's ~0.05-0.1 ms
  a step here, 10-20 minutes of wall time; a finger's steps are ten times cheaper). A tiny
  timestep, a huge duration or a path of a hundred thousand points ends here, in one line, instead
  of running for hours.
- **Memory**: what a run keeps per control tick (its schedule, its monitor's raw rows) times its
  ticks and simulations must fit in half the machine's memory.
- **Timestep**: at most half the stiffest time constant of the model's contacts and equalities:
  MuJoCo keeps a constraint's time constant at two steps or more, so a longer step would make the
  model's contacts and couplings silently softer than the MJCF says.
- **Mass**: the object's mass within a factor ``MASS_RATIO`` of the model's lightest body each
  way: the constraint solver's conditioning degrades with the mass ratio of the bodies it couples
  (MuJoCo's documentation, Computation: a large mass ratio makes the problem ill-conditioned), and
  beyond it a touch launches a feather or the fingers cannot move a ton; both end in "physics
  diverged" after a long run.
"""

from __future__ import annotations

import os

import mujoco
import numpy as np

from handsim.errors import ScenarioError

__all__ = ["MAX_STEPS", "MEMORY_SHARE", "MASS_RATIO", "physical_memory", "check_steps", "check_memory", "max_timestep",
           "check_timestep", "mass_range"]

MAX_STEPS = 10_000_000
MEMORY_SHARE = 0.5
MASS_RATIO = 1e3


def physical_memory() -> int:
    """This machine's memory [bytes]."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not a POSIX system
        return 8 << 30


def check_steps(steps: float, source: str, what: str) -> None:
    """Refuse a simulation of more than ``MAX_STEPS`` physics steps; ``what`` says where they come from."""
    if not steps <= MAX_STEPS:
        raise ScenarioError(f"{source}: {what} is {steps:.3g} physics steps, more than a run takes "
                            f"({MAX_STEPS:.0e}): shorten it, or lengthen the timestep")


def check_memory(nbytes: float, source: str, what: str) -> None:
    """Refuse a run that would keep more than ``MEMORY_SHARE`` of the machine's memory."""
    limit = MEMORY_SHARE * physical_memory()
    if not nbytes <= limit:
        raise ScenarioError(f"{source}: {what} needs {nbytes / 2**30:.3g} GiB, more than half this machine's memory "
                            f"({limit / 2**30:.3g} GiB): shorten it")


def max_timestep(model: mujoco.MjModel) -> float:
    """Half the stiffest positive time constant of the model's contacts, pairs and equalities [s]."""
    consts = [model.geom_solref[:, 0], model.eq_solref[:, 0], model.pair_solref[:, 0], model.jnt_solref[:, 0]]
    values = np.concatenate([c[c > 0] for c in consts if len(c)]) if any(len(c) for c in consts) else np.array([])
    return float(values.min() / 2) if len(values) else float("inf")


def check_timestep(model: mujoco.MjModel, source: str, given: float | None) -> None:
    """Refuse a timestep (the scenario's, or the model's) above ``max_timestep``."""
    dt = float(model.opt.timestep)
    bound = max_timestep(model)
    if dt > bound * (1 + 1e-9):
        where = f"[scenario] timestep = {given:g} s" if given else f"the model's timestep, {dt:g} s,"
        raise ScenarioError(f"{source}: {where} is longer than half the model's stiffest contact or coupling time "
                            f"constant ({2 * bound:g} s): MuJoCo would soften them silently; use at most {bound:g} s")


def mass_range(model: mujoco.MjModel, exclude: int = -1) -> tuple[float, float]:
    """The object masses [kg] within ``MASS_RATIO`` of the lightest body of the model with mass
    (the body ``exclude``, the object itself, left out)."""
    masses = np.delete(model.body_mass, exclude) if exclude >= 0 else model.body_mass
    lightest = float(masses[masses > 0].min())
    return lightest / MASS_RATIO, lightest * MASS_RATIO
