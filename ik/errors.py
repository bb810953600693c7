"""Exceptions raised by the ik package."""

from __future__ import annotations

__all__ = ["IKError", "UnreachableTargetError", "ModelError"]


class IKError(Exception):
    """Base class of every error raised by :mod:`ik`."""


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
