"""A bounded cache of grasp plans, owned by whoever plans many variants (a sweep)."""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Callable, Hashable

from handsim.grasp.planner import GraspPlan

__all__ = ["PlanCache"]


class PlanCache:
    """Grasp plans by the key of what they depend on (the hand, the perceived object's geometry and
    pose, the grasp table; not its mass, friction or seed), the least recently used dropped
    beyond ``size``: a sweep over masses, frictions or seeds plans each geometry once.

    ``GraspPlan`` is frozen, so a cached plan is shared safely.
    """

    def __init__(self, size: int = 256) -> None:
        if size < 1:
            raise ValueError(f"a plan cache holds at least one plan, got size {size}")
        self.size = size
        self.hits = self.misses = 0
        self._plans: OrderedDict[Hashable, GraspPlan] = OrderedDict()

    def __len__(self) -> int:
        return len(self._plans)

    def get(self, key: Hashable, make: Callable[[], GraspPlan]) -> GraspPlan:
        """The plan for ``key``, made by ``make()`` if it is not held."""
        plan = self._plans.get(key)
        if plan is not None:
            self.hits += 1
            self._plans.move_to_end(key)
            return plan
        self.misses += 1
        plan = make()
        self._plans[key] = plan
        if len(self._plans) > self.size:
            self._plans.popitem(last=False)
        return plan
