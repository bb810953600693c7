"""The Ray engine of ``handsim sweep --engine ray``: each batch of variants a Ray task.

Ray is the optional ``cluster`` extra (``pip install -e '.[cluster]'``). With ``--address`` the
sweep joins a running cluster (``auto``, or ``host:port``; every node needs handsim installed);
without, it starts a local one for the sweep and stops it after. The variants are validated and
planned here first (a refused one ends the sweep before any task is sent); each task re-plans its
batch's variants (deterministic) and runs them through the same controller as the local engine,
so the rows are the same.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from handsim.errors import HandsimError

__all__ = ["RayEngine"]


def _run_batch(sweep: Any, idx: list[int], threads: int) -> dict[int, dict[str, Any]]:
    """A Ray task: one batch of a sweep's variants, planned and run; its rows by index."""
    from handsim.grasp import GraspBatch
    from handsim.sweep.run import _row
    from handsim.tasks import KINDS

    variants = [KINDS[sweep.scenarios[i].kind].variant(sweep.scenarios[i]) for i in idx]
    outcomes = GraspBatch(variants, threads=threads).run()
    return {i: _row(sweep, i, o) for i, o in zip(idx, outcomes)}


class RayEngine:
    """Batches as Ray tasks, on a running cluster or a local one started for the sweep.

    Args:
        address: "auto" or "host:port" of a running cluster; None starts a local one with all cores.
    """

    def __init__(self, address: str | None) -> None:
        try:
            import ray
        except ImportError:
            raise HandsimError("--engine ray needs Ray, the optional 'cluster' extra: pip install -e '.[cluster]'") from None
        self.ray = ray
        self._started = False
        if not ray.is_initialized():
            kwargs: dict[str, Any] = {"log_to_driver": False, "logging_level": "ERROR", "configure_logging": True}
            try:
                if address:
                    ray.init(address=address, **kwargs)
                else:
                    ray.init(num_cpus=os.cpu_count() or 1, include_dashboard=False, **kwargs)
                    self._started = True
            except (ConnectionError, RuntimeError, ValueError) as exc:
                where = f"the cluster at {address!r}" if address else "a local cluster"
                raise HandsimError(f"--engine ray could not reach {where}: {str(exc).strip().splitlines()[0]}") from exc
        self._task = ray.remote(num_cpus=1)(_run_batch)

    def plan(self, sweep: Any) -> list[Any]:
        from handsim.sweep.run import _Local

        return _Local().plan(sweep)

    def run(self, sweep: Any, variants: Sequence[Any], batches: list[list[int]], check: Callable[[], None],
            within: Callable[[float, int], None] | None = None) -> Iterator[dict[int, dict[str, Any]]]:
        """The batches' rows as their tasks finish (progress by finished batches only)."""
        ray = self.ray
        pending = [self._task.remote(sweep, idx, 1) for idx in batches]  # one core each: the cluster spreads them
        try:
            while pending:
                ready, pending = ray.wait(pending, num_returns=1, timeout=0.2)
                check()
                for ref in ready:
                    yield ray.get(ref)
        finally:
            for ref in pending:  # interrupted: nothing more to compute
                ray.cancel(ref, force=True)

    def close(self) -> None:
        if self._started:
            self.ray.shutdown()
            self._started = False
