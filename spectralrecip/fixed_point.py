"""Acceleration of the fixed-point iterations over a cycle (the march's cycles, the periodic sweeps)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def anderson(history_x: list, history_g: list, x: FloatArray, g: FloatArray) -> FloatArray:
    """One Anderson (type II) update from the residual history g = F(x) - x."""
    if not history_x:
        return x + g
    dX = np.stack([x - hx for hx in history_x], axis=1)
    dG = np.stack([g - hg for hg in history_g], axis=1)
    gamma, *_ = np.linalg.lstsq(dG, g, rcond=None)
    return x + g - (dX + dG) @ gamma
