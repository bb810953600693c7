"""Exceptions raised by the ik package."""

from __future__ import annotations

__all__ = ["IKError", "InputError", "UnreachableTargetError", "ModelError", "FingerNotFoundError"]


class IKError(Exception):
    """Base class of every error raised by :mod:`ik`."""


class InputError(IKError, ValueError):
    """Targets, fingers or solver parameters that are not what the call allows (shapes, NaN,
    ranges); the message says what is allowed."""


class UnreachableTargetError(IKError, ValueError):
    """A target lies outside the finger's workspace (distance or joint limits).

    Attributes:
        index: index of the first offending target in the batch.
        target: the offending target (x, y) [m].
    """

    def __init__(self, message: str, index: int, target: tuple[float, float]) -> None:
        super().__init__(message)
        self.index = index
        self.target = target


class ModelError(IKError, ValueError):
    """An MJCF model does not describe a coupled planar three-joint finger."""


class FingerNotFoundError(ModelError):
    """A model has no finger of the name asked for (or, asked for none, has several).

    Attributes:
        source: the model file (or a label for it).
        finger: the name asked for; None for the single finger of a one-finger model.
        available: the fingers the model has ('' for a single finger's joints mcp/pip/dip).
    """

    def __init__(self, source: str, finger: str | None, available: list[str]) -> None:
        listed = ", ".join(repr(n) if n else "None (joints mcp/pip/dip)" for n in available) or "none"
        what = f"no finger {finger!r}" if finger else "several fingers, and none was named"
        super().__init__(f"{source}: {what}; fingers are: {listed}")
        self.source, self.finger, self.available = source, finger, list(available)
