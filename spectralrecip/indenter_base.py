"""The indenter protocol and the sphere, the shape the others reuse (``indenter`` re-exports them).

Every indenter gives its height and slopes, whether it is mirror symmetric in x (docs/theory.md
§4.5), and its own length scales: the contact radius a0 that sizes the grid and the penetration
scale delta0 of the solver's checks, both under a load Fn on a half-space of plane-strain modulus E*.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

import numpy as np

#: the height of a flat punch's wall outside its face (in units of the radius): never reached
WALL = 1e3


class Indenter(Protocol):
    """What the solvers need of an indenter (length units throughout)."""

    shape: ClassVar[str]

    @property
    def R(self) -> float:
        """The indenter's radius scale (a sphere's radius; attrs ``R``, the plots' unit)."""
        ...

    @property
    def mirror_symmetric(self) -> bool:
        """h(-x, y) = h(x, y): the reciprocating phase wt + pi is the x-mirror of wt."""
        ...

    def height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray: ...

    def slope_x(self, x: np.ndarray, y: np.ndarray) -> np.ndarray: ...

    def slope_y(self, x: np.ndarray, y: np.ndarray) -> np.ndarray: ...

    def contact_radius(self, Fn: float, Estar: float) -> float:
        """The elastic contact's size under Fn at modulus E* (the grid's a0)."""
        ...

    def penetration_scale(self, Fn: float, Estar: float) -> float:
        """The elastic penetration's scale under Fn at modulus E* (the solver's length scale)."""
        ...

    def to_dict(self) -> dict[str, Any]: ...


def _positive(name: str, value: float, allow_zero: bool = False) -> float:
    v = float(value)
    if not np.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        raise ValueError(
            f"indenter: {name} must be a {'non-negative' if allow_zero else 'positive'} finite length, got {value!r}"
        )
    return v


@dataclass(frozen=True)
class Sphere:
    """Rigid sphere of radius R in the paraboloid approximation h = r^2 / (2 R) (length units)."""

    R: float
    shape: ClassVar[str] = "sphere"
    mirror_symmetric: ClassVar[bool] = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "R", _positive("R", self.R))

    def height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Profile h(x, y) = (x^2 + y^2) / (2 R), length units."""
        return (x**2 + y**2) / (2.0 * self.R)

    def slope_x(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """dh/dx = x / R (used for the friction force Ft = -int p dh/dx dA)."""
        return x / self.R + 0.0 * y

    def slope_y(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """dh/dy = y / R."""
        return y / self.R + 0.0 * x

    def contact_radius(self, Fn: float, Estar: float) -> float:
        """Hertz: a^3 = 3 Fn R / (4 E*)."""
        return float(np.cbrt(3.0 * Fn * self.R / (4.0 * Estar)))

    def penetration_scale(self, Fn: float, Estar: float) -> float:
        """Hertz: delta = a^2 / R."""
        return self.contact_radius(Fn, Estar) ** 2 / self.R

    def to_dict(self) -> dict[str, Any]:
        return {"shape": self.shape, "R": self.R}
