"""Fingertip paths: the paper's human-like grasping curve, eq. (10)."""

from __future__ import annotations

import numpy as np

__all__ = ["paper_curve", "PAPER_CURVE"]

#: Coefficients (a, b, c) of eq. (10): y_f = a x_f² + b x_f + c [m].
PAPER_CURVE: tuple[float, float, float] = (-13.53, 0.86, 0.06)


def paper_curve(n: int = 21, x_start: float = 0.100, x_end: float = 0.0,
                coefficients: tuple[float, float, float] = PAPER_CURVE) -> np.ndarray:
    """(n, 2) points of eq. (10) from ``x_start`` to ``x_end`` [m], in the finger plane."""
    if n < 2:
        raise ValueError(f"a curve needs at least 2 points, got {n}")
    a, b, c = coefficients
    x = np.linspace(x_start, x_end, n)
    return np.stack([x, a * x * x + b * x + c], axis=-1)
