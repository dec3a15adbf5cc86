"""Prescribed motion of the indenter centre (paper, Sec. III)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np


def _angle(value: float) -> float:
    """A stroke direction in degrees, checked finite."""
    v = float(value)
    if not np.isfinite(v):
        raise ValueError(f"motion: angle must be a finite number of degrees, got {value!r}")
    return v


@dataclass(frozen=True)
class Reciprocating:
    """Sinusoidal reciprocating motion x_c(t) = xi0 sin(omega t) along +x.

    Parameters
    ----------
    xi0 : float
        Stroke amplitude |xi_0|, length units.
    omega : float
        Angular frequency omega, rad per time unit.
    angle : float
        Direction of the stroke in the plane, degrees from +x (the solvers work in the stroke's
        frame: x along the stroke).
    """

    xi0: float
    omega: float
    angle: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "xi0", float(self.xi0))
        object.__setattr__(self, "omega", float(self.omega))
        object.__setattr__(self, "angle", _angle(self.angle))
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

    def turning_distance(self, wt: np.ndarray | float) -> np.ndarray:
        """Distance a_t from the centre back to the last dead point, xi0 (1 + sin wt) on the stroke
        along +x and xi0 (1 - sin wt) on the way back, length units (docs/theory.md §7.5, §7.8);
        0 at a dead point itself."""
        s, c = np.sin(wt), np.cos(wt)
        return np.where(np.abs(c) < 1e-12, 0.0, self.xi0 * (1.0 + np.where(c > 0, s, -s)))


@dataclass(frozen=True)
class Sliding:
    """Steady sliding at constant speed v along +x (paper, Appendix B).

    Parameters
    ----------
    v : float
        Sliding speed, length per time unit (>= 0).
    angle : float
        Direction of sliding, degrees from +x (as for ``Reciprocating``).
    """

    v: float
    angle: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "v", float(self.v))
        object.__setattr__(self, "angle", _angle(self.angle))
        if not np.isfinite(self.v) or self.v < 0:
            raise ValueError(f"motion: sliding speed v must be finite and >= 0, got {self.v!r}")

    kind = "sliding"

    def xc(self, wt: np.ndarray | float) -> np.ndarray:
        """Centre position in the co-moving frame (always 0)."""
        return np.zeros_like(np.asarray(wt, dtype=float))

    def velocity(self, wt: np.ndarray | float) -> np.ndarray:
        """Constant velocity v."""
        return np.full_like(np.asarray(wt, dtype=float), self.v)


@dataclass(frozen=True)
class Trajectory:
    """A periodic path of the indenter centre given by samples over one period (exact march only).

    Scene keys: ``kind = "path"``, ``period``, ``t``, ``xc`` and optionally ``yc``.

    Parameters
    ----------
    period : float
        Period T of the path, time units; the phase is wt = 2 pi t / T.
    times : tuple of float
        Sample times in [0, T), increasing.
    x, y : tuple of float
        Centre positions at those times, length units (linear in between, periodic).
    """

    period: float
    times: tuple[float, ...]
    x: tuple[float, ...]
    y: tuple[float, ...] = ()

    kind = "path"

    def __post_init__(self) -> None:
        t = tuple(float(v) for v in self.times)
        x = tuple(float(v) for v in self.x)
        y = tuple(float(v) for v in self.y) or tuple(0.0 for _ in t)
        object.__setattr__(self, "times", t)
        object.__setattr__(self, "x", x)
        object.__setattr__(self, "y", y)
        if not np.isfinite(self.period) or self.period <= 0:
            raise ValueError(f"motion: period must be a positive time, got {self.period!r}")
        if len(t) < 3 or len(x) != len(t) or len(y) != len(t):
            raise ValueError("motion: a path needs at least 3 samples, and t, xc (and yc) of the same length")
        ta = np.asarray(t)
        if np.any(np.diff(ta) <= 0) or ta[0] < 0 or ta[-1] >= self.period:
            raise ValueError("motion: path times t must increase within [0, period)")
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
            raise ValueError("motion: path positions must be finite")

    @classmethod
    def from_function(cls, f, period: float, samples: int = 512) -> Trajectory:  # noqa: ANN001
        """Sample a periodic path (x, y) = f(t) at ``samples`` times over one period."""
        t = np.arange(samples) * period / samples
        xy = [f(ti) for ti in t]
        x = [float(np.atleast_1d(v)[0]) for v in xy]
        y = [float(np.atleast_1d(v)[1]) if np.size(v) > 1 else 0.0 for v in xy]
        return cls(period=period, times=tuple(t), x=tuple(x), y=tuple(y))

    @property
    def omega(self) -> float:
        """Angular frequency 2 pi / T of the path."""
        return 2.0 * np.pi / self.period

    @property
    def xi0(self) -> float:
        """Half the largest extent of the path (its 'amplitude'), length units."""
        return 0.5 * max(np.ptp(self.x), np.ptp(self.y), 1e-300)

    def _interp(self, values: tuple[float, ...], wt: np.ndarray | float) -> np.ndarray:
        tt = np.mod(np.asarray(wt, dtype=float) / self.omega, self.period)
        ts = np.concatenate([self.times, [self.times[0] + self.period]])
        vs = np.concatenate([values, [values[0]]])
        return np.interp(tt, ts, vs)

    def xc(self, wt: np.ndarray | float) -> np.ndarray:
        """x_c at phase wt."""
        return self._interp(self.x, wt)

    def yc(self, wt: np.ndarray | float) -> np.ndarray:
        """y_c at phase wt."""
        return self._interp(self.y, wt)

    def _rate(self, f, wt: np.ndarray | float) -> np.ndarray:  # noqa: ANN001
        d = 1e-6 * 2.0 * np.pi
        return (f(np.asarray(wt) + d) - f(np.asarray(wt) - d)) / (2.0 * d / self.omega)

    def velocity(self, wt: np.ndarray | float) -> np.ndarray:
        """x-velocity at phase wt (central difference of the path)."""
        return self._rate(self.xc, wt)

    def speed(self, wt: np.ndarray | float) -> np.ndarray:
        """Speed |(dx_c/dt, dy_c/dt)| at phase wt."""
        return np.hypot(self._rate(self.xc, wt), self._rate(self.yc, wt))


Motion = Reciprocating | Sliding | Trajectory


def motion_from_dict(d: dict[str, Any]) -> Motion:
    """Build a motion from a scene's ``[motion]`` table."""
    d = dict(d)
    kind = d.pop("kind", "reciprocating")
    if kind == "reciprocating":
        if not {"xi0", "omega"} <= set(d) <= {"xi0", "omega", "angle"}:
            raise ValueError(
                f"motion: reciprocating needs xi0 and omega (and optionally angle), got {sorted(d)}"
            )
        return Reciprocating(**d)
    if kind == "sliding":
        if not {"v"} <= set(d) <= {"v", "angle"}:
            raise ValueError(f"motion: sliding needs v (and optionally angle), got {sorted(d)}")
        return Sliding(**d)
    if kind == "path":
        if not {"period", "t", "xc"} <= set(d) <= {"period", "t", "xc", "yc"}:
            raise ValueError(f"motion: a path needs period, t, xc (and optionally yc), got {sorted(d)}")
        return Trajectory(period=d["period"], times=d["t"], x=d["xc"], y=d.get("yc", ()))
    raise ValueError(f"motion: kind must be 'reciprocating', 'sliding' or 'path', got {kind!r}")
