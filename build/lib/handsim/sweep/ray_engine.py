"""The Ray engine of ``handsim sweep --engine ray``: each window of variants a Ray task.

Ray is the optional ``cluster`` extra (``pip install '.[cluster]'``). With ``--address`` the sweep
joins a running cluster (``auto``, or ``host:port``; every node needs handsim installed, and
``pip install .`` gives it the models too); without, it starts a local one for the sweep and stops
it after. Each task plans its window's variants (deterministic) and runs them through the same
controller as the local engine (``handsim.sweep.engines``), so the rows are the same. At most
twice the cluster's CPUs of tasks are in flight: memory stays bounded however long the sweep.
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Callable, Iterable, Iterator
from typing import Any

from handsim.errors import HandsimError
from handsim.sweep.engines import plan_window, run_window, windows
from handsim.sweep.spec import Sweep

__all__ = ["RayEngine"]


def _run_window(sweep: Sweep, idx: list[int], threads: int) -> dict[int, dict[str, Any]]:
    """A Ray task: one window of a sweep's variants, planned and run; its rows by index."""
    return run_window(sweep, plan_window(sweep, idx, sweep.task_kind.planning_cache()), threads)


class RayEngine:
    """Windows as Ray tasks, on a running cluster or a local one started for the sweep.

    Args:
        address: "auto" or "host:port" of a running cluster; None starts a local one with all cores.
    """

    def __init__(self, address: str | None) -> None:
        try:
            import ray
        except ImportError:
            raise HandsimError("--engine ray needs Ray, the optional 'cluster' extra: pip install '.[cluster]'") from None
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
        self._task = ray.remote(num_cpus=1)(_run_window)
        self._in_flight = 2 * max(1, int(ray.cluster_resources().get("CPU", 1)))

    def start(self, sweep: Sweep, todo: Iterable[int], check: Callable[[], None],
              progress: Callable[[int, float, str], None]) -> None:
        """The first window is planned here too, and dropped: a refused variant there is refused
        before the sweep writes anything (the tasks plan their windows again)."""
        self.sweep, self.check, self.progress = sweep, check, progress
        first = list(itertools.islice(todo, sweep.batch))
        plan_window(sweep, first, sweep.task_kind.planning_cache(), check)
        self._source = windows(itertools.chain(first, todo), sweep.batch)

    def run(self) -> Iterator[dict[int, dict[str, Any]]]:
        """The windows' rows as their tasks finish (progress by finished windows only)."""
        ray, sweep, check, progress, source = self.ray, self.sweep, self.check, self.progress, self._source
        pending: list[Any] = []
        done = 0
        try:
            while True:
                while len(pending) < self._in_flight:
                    idx = next(source, None)
                    if idx is None:
                        break
                    pending.append(self._task.remote(sweep, idx, 1))  # one core each: the cluster spreads them
                if not pending:
                    return
                ready, pending = ray.wait(pending, num_returns=1, timeout=0.2)
                check()
                for ref in ready:
                    rows = self._get(ref)
                    done += len(rows)
                    progress(done, 0.0, "")
                    yield rows
        finally:
            for ref in pending:  # interrupted: nothing more to compute
                ray.cancel(ref, force=True)

    def _get(self, ref: Any) -> dict[int, dict[str, Any]]:
        try:
            return self.ray.get(ref)
        except self.ray.exceptions.RayTaskError as exc:  # a refused variant: its own one-line error
            cause = getattr(exc, "cause", None)
            if isinstance(cause, HandsimError):
                raise cause from None
            raise

    def close(self) -> None:
        if self._started:
            self.ray.shutdown()
            self._started = False
