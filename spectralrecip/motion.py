"""Prescribed motion of the indenter centre (paper, Sec. III)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Reciprocating:
    """Sinusoidal reciprocating motion x_c(t) = xi0 sin(omega t) along +x.

    Parameters
    ----------
    xi0 : float
        Stroke amplitude |xi_0|, length units.
    omega : float
        Angular frequency omega, rad per time unit.
    """

    xi0: float
    omega: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "xi0", float(self.xi0))
        object.__setattr__(self, "omega", float(self.omega))
        if not np.isfinite(self.xi0) or self.xi0 <= 0:
            raise ValueError(f"motion: xi0 must be a positive finite length, got {self.xi0!r}")
        if not np.isfinite(self.omega) or self.omega <= 0:
            raise ValueError(f"motion: omega must be a positive finite frequency, got {self.omega!r}")

    kind = "reciprocating"

    def xc(self, wt: np.ndarray | float) -> np.ndarray:
        """Centre position x_c = xi0 sin(wt), length units."""
        return self.xi0 * np.sin(wt)

    def velocity(self, wt: np.ndarray | float) -> np.ndarray:
        """Centre velocity v = xi0 omega cos(wt), length per time unit."""
        return self.xi0 * self.omega * np.cos(wt)


@dataclass(frozen=True)
class Sliding:
    """Steady sliding at constant speed v along +x (paper, Appendix B).

    Parameters
    ----------
    v : float
        Sliding speed, length per time unit (>= 0).
    """

    v: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "v", float(self.v))
        if not np.isfinite(self.v) or self.v < 0:
            raise ValueError(f"motion: sliding speed v must be finite and >= 0, got {self.v!r}")

    kind = "sliding"

    def xc(self, wt: np.ndarray | float) -> np.ndarray:
        """Centre position in the co-moving frame (always 0)."""
        return np.zeros_like(np.asarray(wt, dtype=float))

    def velocity(self, wt: np.ndarray | float) -> np.ndarray:
        """Constant velocity v."""
        return np.full_like(np.asarray(wt, dtype=float), self.v)


Motion = Reciprocating | Sliding


def motion_from_dict(d: dict[str, Any]) -> Motion:
    """Build a motion from a scene's ``[motion]`` table."""
    d = dict(d)
    kind = d.pop("kind", "reciprocating")
    if kind == "reciprocating":
        if set(d) != {"xi0", "omega"}:
            raise ValueError(f"motion: reciprocating needs exactly xi0 and omega, got {sorted(d)}")
        return Reciprocating(**d)
    if kind == "sliding":
        if set(d) != {"v"}:
            raise ValueError(f"motion: sliding needs exactly v, got {sorted(d)}")
        return Sliding(**d)
    raise ValueError(f"motion: kind must be 'reciprocating' or 'sliding', got {kind!r}")
