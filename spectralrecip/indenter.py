"""Rigid indenter profiles h(x, y), measured from the lowest point (positive up)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Sphere:
    """Rigid sphere of radius R in the paraboloid approximation h = r^2 / (2 R).

    Parameters
    ----------
    R : float
        Sphere radius, length units.
    """

    R: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "R", float(self.R))
        if not np.isfinite(self.R) or self.R <= 0:
            raise ValueError(f"indenter: R must be a positive finite length, got {self.R!r}")

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Sphere:
        """Build from a scene's ``[indenter]`` table (``shape = "sphere"``, ``R``)."""
        d = dict(d)
        shape = d.pop("shape", "sphere")
        if shape != "sphere":
            raise ValueError(f"indenter: shape must be 'sphere', got {shape!r}")
        if set(d) != {"R"}:
            raise ValueError(f"indenter: sphere needs exactly the key R, got {sorted(d)}")
        return cls(R=d["R"])

    def height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Profile h(x, y) = (x^2 + y^2) / (2 R), length units."""
        return (x**2 + y**2) / (2.0 * self.R)

    def slope_x(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """dh/dx = x / R (used for the friction force Ft = -int p dh/dx dA)."""
        return x / self.R + 0.0 * y

    def slope_y(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """dh/dy = y / R."""
        return y / self.R + 0.0 * x
