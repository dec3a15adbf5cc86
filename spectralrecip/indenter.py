"""Rigid indenter profiles h(x, y), measured from the lowest point (positive up), behind one protocol.

Every indenter gives its height and slopes, whether it is mirror symmetric in x (so that the
phase half a cycle later may be copied, docs/theory.md §4.5), and its own length scales: the
contact radius a0 that sizes the grid and the penetration scale delta0 of the solver's checks,
both under a load Fn on a half-space of plane-strain modulus E*. A new shape is one new class
with these members, registered in ``SHAPES``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from scipy.optimize import brentq
from scipy.special import ellipe, ellipk

from .height_map import HeightMap
from .indenter_base import WALL, Indenter, Sphere, _positive  # noqa: F401  (re-exported)
from .rough import ROUGH_KEYS, PeriodicMap, RoughSurface


@dataclass(frozen=True)
class Ellipsoid:
    """Rigid ellipsoid in the paraboloid approximation, h = x'^2/(2 Rx) + y'^2/(2 Ry), with its axes
    (x', y') turned by ``angle`` degrees from (x, y) (length units). Mirror symmetric in x only when
    the axes are along x and y (angle a multiple of 90)."""

    Rx: float
    Ry: float
    angle: float = 0.0
    shape: ClassVar[str] = "ellipsoid"

    def __post_init__(self) -> None:
        object.__setattr__(self, "Rx", _positive("Rx", self.Rx))
        object.__setattr__(self, "Ry", _positive("Ry", self.Ry))
        if not np.isfinite(self.angle):
            raise ValueError(f"indenter: angle must be a finite number of degrees, got {self.angle!r}")
        object.__setattr__(self, "angle", float(self.angle))

    @property
    def R(self) -> float:
        """The equivalent radius sqrt(Rx Ry)."""
        return math.sqrt(self.Rx * self.Ry)

    @property
    def mirror_symmetric(self) -> bool:
        return math.isclose(math.sin(2.0 * math.radians(self.angle)), 0.0, abs_tol=1e-12)

    def _rotated(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        c, s = math.cos(math.radians(self.angle)), math.sin(math.radians(self.angle))
        return c * x + s * y, -s * x + c * y

    def height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        u, v = self._rotated(x, y)
        return u**2 / (2.0 * self.Rx) + v**2 / (2.0 * self.Ry)

    def slope_x(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        u, v = self._rotated(x, y)
        c, s = math.cos(math.radians(self.angle)), math.sin(math.radians(self.angle))
        return c * u / self.Rx - s * v / self.Ry

    def slope_y(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        u, v = self._rotated(x, y)
        c, s = math.cos(math.radians(self.angle)), math.sin(math.radians(self.angle))
        return s * u / self.Rx + c * v / self.Ry

    def contact_radius(self, Fn: float, Estar: float) -> float:
        """The major semi-axis of the elliptical Hertz contact (``hertz_elliptical``)."""
        return max(hertz_elliptical(Fn, self.Rx, self.Ry, Estar)[:2])

    def penetration_scale(self, Fn: float, Estar: float) -> float:
        """The elliptical Hertz penetration."""
        return hertz_elliptical(Fn, self.Rx, self.Ry, Estar)[3]

    def to_dict(self) -> dict[str, Any]:
        return {"shape": self.shape, "Rx": self.Rx, "Ry": self.Ry, "angle": self.angle}


@dataclass(frozen=True)
class Punch:
    """Rigid flat punch of radius ``a``, its edge rounded with radius ``edge`` (0: a sharp edge),
    h = 0 for r <= a, (r - a)^2 / (2 edge) beyond (a sharp edge: a wall WALL a high), length units.
    Its friction in this formulation comes from the rounded edge alone (Ft = -int p dh/dx dA)."""

    a: float
    edge: float = 0.0
    shape: ClassVar[str] = "punch"
    mirror_symmetric: ClassVar[bool] = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "a", _positive("a", self.a))
        object.__setattr__(self, "edge", _positive("edge", self.edge, allow_zero=True))

    @property
    def R(self) -> float:
        """The punch radius a."""
        return self.a

    def height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        r = np.hypot(x, y)
        out = np.clip(r - self.a, 0.0, None)
        if self.edge > 0:
            return out**2 / (2.0 * self.edge)
        return np.where(r > self.a, WALL * self.a, 0.0)

    def _radial_slope(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        r = np.hypot(x, y)
        if self.edge == 0:
            return np.zeros_like(r)
        return np.clip(r - self.a, 0.0, None) / self.edge / np.where(r > 0, r, 1.0)

    def slope_x(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return self._radial_slope(x, y) * x

    def slope_y(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return self._radial_slope(x, y) * y

    def contact_radius(self, Fn: float, Estar: float) -> float:
        """The face radius a (the contact grows into a rounded edge by a fraction of it)."""
        return self.a

    def penetration_scale(self, Fn: float, Estar: float) -> float:
        """Sneddon's flat punch: delta = Fn / (2 a E*)."""
        return Fn / (2.0 * self.a * Estar)

    def to_dict(self) -> dict[str, Any]:
        return {"shape": self.shape, "a": self.a, "edge": self.edge}


@dataclass(frozen=True)
class Cylinder:
    """Rigid cylinder of radius R, its axis along y, in the parabolic approximation h = x^2 / (2 R)
    (length units): a line contact (plane strain, docs/theory.md §13). Its load ``Fn`` is a force
    per unit length of the cylinder, and its contact size is the Hertz line half-width b."""

    R: float
    shape: ClassVar[str] = "cylinder"
    mirror_symmetric: ClassVar[bool] = True
    #: a line contact: the scene is one-dimensional (x only)
    line: ClassVar[bool] = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "R", _positive("R", self.R))

    def height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Profile h(x) = x^2 / (2 R), length units (independent of y)."""
        return x**2 / (2.0 * self.R) + 0.0 * y

    def slope_x(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """dh/dx = x / R (the friction force per unit length, Ft = -int p dh/dx dx)."""
        return x / self.R + 0.0 * y

    def slope_y(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """dh/dy = 0."""
        return 0.0 * (x + y)

    def contact_radius(self, Fn: float, Estar: float) -> float:
        """Hertz line contact half-width b = sqrt(4 F' R / (pi E*)), F' = Fn per unit length (eq. (T61))."""
        return math.sqrt(4.0 * Fn * self.R / (math.pi * Estar))

    def penetration_scale(self, Fn: float, Estar: float) -> float:
        """The scale b^2 / R of the penetration (a line contact's penetration itself depends on the
        reference depth, docs/theory.md §13.3)."""
        return self.contact_radius(Fn, Estar) ** 2 / self.R

    def to_dict(self) -> dict[str, Any]:
        return {"shape": self.shape, "R": self.R}


@dataclass(frozen=True)
class Turned:
    """An indenter seen in a frame turned by ``angle`` degrees: the height at (x, y) of this frame
    is the base's at the point (x cos a - y sin a, x sin a + y cos a), so that a stroke along this
    frame's x runs along the direction ``angle`` of the base's. Same length scales as the base."""

    base: Indenter
    angle: float
    shape: ClassVar[str] = "turned"

    @property
    def R(self) -> float:
        return self.base.R

    @property
    def mirror_symmetric(self) -> bool:
        """Checked on the turned profile at a ring of points (exact symmetries give equality to
        round-off): h(-x, y) = h(x, y)."""
        t = np.linspace(0.0, 2.0 * np.pi, 37)[:-1]
        reach = min(self.R, 0.99 * getattr(self.base, "extent", np.inf))  # inside a height map
        r = reach * np.array([0.1, 0.5, 1.0])[:, None]
        x, y = r * np.cos(t), r * np.sin(t)
        try:
            h, h_mirror = self.height(x, y), self.height(-x, y)
        except ValueError:  # points beyond a height map: not shown symmetric, so solved, not copied
            return False
        return bool(np.allclose(h_mirror, h, rtol=1e-12, atol=1e-12 * float(np.abs(h).max())))

    def _base_point(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        c, s = math.cos(math.radians(self.angle)), math.sin(math.radians(self.angle))
        return c * x - s * y, s * x + c * y

    def height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return self.base.height(*self._base_point(x, y))

    def slope_x(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        c, s = math.cos(math.radians(self.angle)), math.sin(math.radians(self.angle))
        X, Y = self._base_point(x, y)
        return c * self.base.slope_x(X, Y) + s * self.base.slope_y(X, Y)

    def slope_y(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        c, s = math.cos(math.radians(self.angle)), math.sin(math.radians(self.angle))
        X, Y = self._base_point(x, y)
        return -s * self.base.slope_x(X, Y) + c * self.base.slope_y(X, Y)

    def contact_radius(self, Fn: float, Estar: float) -> float:
        return self.base.contact_radius(Fn, Estar)

    def penetration_scale(self, Fn: float, Estar: float) -> float:
        return self.base.penetration_scale(Fn, Estar)

    def to_dict(self) -> dict[str, Any]:
        return self.base.to_dict()


#: the shapes of ``[indenter] shape``, each with its keys (required, optional)
SHAPES: dict[str, tuple[type | None, tuple[str, ...], tuple[str, ...]]] = {
    "sphere": (Sphere, ("R",), ()),
    "cylinder": (Cylinder, ("R",), ()),
    "ellipsoid": (Ellipsoid, ("Rx", "Ry"), ("angle",)),
    "punch": (Punch, ("a",), ("edge",)),
    "map": (None, ("file", "spacing"), ()),
    "rough": (None, ROUGH_KEYS[0], ROUGH_KEYS[1]),
}


def indenter_from_dict(d: dict[str, Any], periodic: bool = False) -> Indenter:
    """Build an indenter from a scene's ``[indenter]`` table (``shape``, default "sphere", and its keys);
    ``periodic`` (``[grid] periodic``): a map is a periodic lattice (``rough.PeriodicMap``)."""
    d = dict(d)
    shape = d.pop("shape", "sphere")
    if shape not in SHAPES:
        raise ValueError(f"indenter: shape must be one of {', '.join(map(repr, SHAPES))}, got {shape!r}")
    cls, required, optional = SHAPES[shape]
    missing = [k for k in required if k not in d]
    extra = sorted(set(d) - set(required) - set(optional))
    if missing or extra:
        allowed = ", ".join(required + optional)
        raise ValueError(
            f"indenter: {shape} needs {', '.join(required)} (optional: {', '.join(optional) or 'none'}); "
            f"got {sorted(d)} (allowed: {allowed})"
        )
    if shape == "map":
        if periodic:
            return PeriodicMap(HeightMap.read(d["file"]), d["spacing"], file=str(d["file"]))
        return HeightMap.from_file(d["file"], d["spacing"])
    if shape == "rough":
        return RoughSurface(**d)
    return cls(**d)


def hertz_elliptical(Fn: float, Rx: float, Ry: float, Estar: float) -> tuple[float, float, float, float]:
    """Elliptical Hertz contact of h = x^2/(2 Rx) + y^2/(2 Ry) under Fn on a half-space of modulus E*.

    Returns (a_x, a_y, p0, delta): the semi-axes along x and y, the peak pressure and the
    penetration. With A = 1/(2 R_major), B = 1/(2 R_minor) (A <= B; the major semi-axis a lies
    along the flatter direction), k = b/a and e^2 = 1 - k^2, the ellipsoidal pressure
    p0 sqrt(1 - x^2/a^2 - y^2/b^2) displaces the surface by (L - M x^2 - N y^2)/E* with
    L = p0 b K(e), M = p0 b (K - E)/(e^2 a^2), N = p0 b ((a/b)^2 E - K)/(e^2 a^2) (Johnson,
    Contact Mechanics, §3.7 and §4.2), so that B/A = N/M fixes k, A = M/E* and
    Fn = 2 pi a b p0 / 3 fix a, and delta = L/E*. K, E: complete elliptic integrals of modulus e.
    """
    if math.isclose(Rx, Ry, rel_tol=1e-12):
        a = float(np.cbrt(3.0 * Fn * Rx / (4.0 * Estar)))
        return a, a, 3.0 * Fn / (2.0 * math.pi * a * a), a * a / Rx
    A, B = 1.0 / (2.0 * max(Rx, Ry)), 1.0 / (2.0 * min(Rx, Ry))

    def ratio(k: float) -> float:
        m = 1.0 - k * k  # scipy's parameter m = e^2
        K, E = ellipk(m), ellipe(m)
        return (E / k**2 - K) / (K - E) - B / A

    k = brentq(ratio, 1e-6, 1.0 - 1e-12, xtol=1e-15, rtol=1e-14)
    m = 1.0 - k * k
    K, E = ellipk(m), ellipe(m)
    a = float(np.cbrt(3.0 * Fn * (K - E) / (2.0 * math.pi * m * A * Estar)))
    b = k * a
    p0 = 3.0 * Fn / (2.0 * math.pi * a * b)
    delta = p0 * b * K / Estar
    return (a, b, p0, delta) if Rx >= Ry else (b, a, p0, delta)
