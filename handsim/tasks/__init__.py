"""The task kinds a scenario can name (``[scenario] kind``): the registry, declared once here.

Each kind is its schema (``handsim.tasks.schemas``, pure data) and the class that runs it, named by
module so that validating a scenario imports no simulation code. The runner and the sweep read
this registry; the tasks never import the runner.
"""

from __future__ import annotations

import functools
import importlib
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from handsim.config.schema import Field, Schema, schema_of
from handsim.tasks.schemas import FingerPathConfig, GraspConfig

__all__ = ["TaskKind", "KINDS", "SCHEMAS"]


@dataclass(frozen=True)
class TaskKind:
    """A kind of task: its name, the tables its scenarios hold, and where its class lives."""

    name: str
    config: type  # its config dataclass: one frozen dataclass per table (handsim.tasks.schemas)
    module: str
    cls: str
    variant_cls: str | None = None  # the class that makes a scenario one simulation of a batch (handsim sweep)

    @functools.cached_property
    def schema(self) -> Schema:
        """The tables its scenarios hold, read from ``config``."""
        return schema_of(self.config)

    @property
    def batched(self) -> bool:
        """Whether its scenarios can run many at once in one batch (``handsim sweep``)."""
        return self.variant_cls is not None

    def build(self, scenario: Any) -> Any:
        """The task for a validated scenario (imports the task's module, MuJoCo with it)."""
        return getattr(importlib.import_module(self.module), self.cls)(scenario)

    def variant(self, scenario: Any) -> Any:
        """The scenario planned as one simulation of a batch."""
        if self.variant_cls is None:
            raise TypeError(f"{self.name} scenarios do not run in batches")
        return getattr(importlib.import_module(self.module), self.variant_cls)(scenario)


KINDS: dict[str, TaskKind] = {k.name: k for k in (
    TaskKind("finger_path", FingerPathConfig, "handsim.tasks.finger_path", "FingerPathTask"),
    TaskKind("grasp", GraspConfig, "handsim.grasp", "GraspTask", variant_cls="GraspVariant"),
)}

#: Each kind's schema: its own tables and the common ones.
SCHEMAS: dict[str, Mapping[str, Mapping[str, Field]]] = {name: k.schema for name, k in KINDS.items()}
