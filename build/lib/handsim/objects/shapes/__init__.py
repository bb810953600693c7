"""The shapes an ``[object]`` may have, one module each; every module here is imported and its
shape registered by name, so that adding a shape is adding a file."""

from __future__ import annotations

import importlib
import pkgutil

from handsim.objects.geometry import MeshSection, Section
from handsim.objects.shapes.base import REGISTRY, Shape

for _m in pkgutil.iter_modules(__path__):
    if _m.name != "base":
        importlib.import_module(f"{__name__}.{_m.name}")

#: The shape classes by name, in a fixed order.
SHAPES: dict[str, type[Shape]] = dict(sorted(REGISTRY.items()))

__all__ = ["SHAPES", "Shape", "Section", "MeshSection"]
