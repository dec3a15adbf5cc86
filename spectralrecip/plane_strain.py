"""The elastic half-plane in plane strain: the solid of a line contact (docs/theory.md §13).

A cylinder pressed along its length on a half-space loads it uniformly in y: the surface
displacement depends on x alone, and in wavenumber space it is (unit Young's modulus)

    u(q_x) = 2 (1 - nu^2) / |q_x| * p(q_x)                                  (eq. (T60))

the half-space symbol (T4) with |q| = |q_x|. In real space the line load's displacement grows
like -ln|x|: it is defined only up to a constant, the reference depth (§13.3). This module fixes
the constant by a reference length L (the cylinder radius R in a scene): the displacement of a
unit line load is -(2 (1 - nu^2) / pi) ln(|x| / L), zero at the distance L from the load.

``PlaneStrain`` has the members of ``elastic.HalfSpace`` that the kernel assembly uses
(``symbol``, ``cell``, ``cell_x``, ``hat_rows``, ``singular``, ``trail_subcells``, ``describe``),
for a single row y = 0: ``line.LineKernelAssembler`` builds the 1D kernel with them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .influence import _legendre

FloatArray = NDArray[np.float64]


def _ln_antiderivative(X: FloatArray, order: int) -> FloatArray:
    """The ``order``-th antiderivative of ln|X| that vanishes with its derivatives at X = 0 (order 1, 2):
    X ln|X| - X and X^2 ln|X| / 2 - 3 X^2 / 4."""
    if np.ndim(X) == 0 or X.dtype != np.float64 or not np.all(X != 0.0):
        with np.errstate(divide="ignore", invalid="ignore"):
            lnX = np.where(X != 0.0, np.log(np.abs(np.where(X != 0.0, X, 1.0))), 0.0)
        if order == 1:
            return X * lnX - X
        return 0.5 * X * X * lnX - 0.75 * X * X
    # no zero (the near trail's nodes between lattice points): the same operations, in place
    lnX = np.abs(X)
    with np.errstate(divide="ignore", invalid="ignore"):
        np.log(lnX, out=lnX)
    if order == 1:
        lnX *= X
        lnX -= X
        return lnX
    out = 0.5 * X
    out *= X
    out *= lnX
    lnX = np.multiply(0.75, X, out=lnX)
    lnX *= X
    out -= lnX
    return out


@dataclass(frozen=True)
class PlaneStrain:
    """The isotropic elastic half-plane (plane strain) of unit Young's modulus, Poisson ratio ``nu``.

    Parameters
    ----------
    nu : float
        Poisson ratio (dimensionless).
    reference : float
        Reference length L, length units: a unit line load displaces the surface by
        -(2 (1 - nu^2) / pi) ln(|x| / L), zero at |x| = L (docs/theory.md §13.3, eq. (T62)).
    """

    nu: float
    reference: float

    #: short name, for attrs and messages
    kind = "half-plane"

    def __post_init__(self) -> None:
        if not (np.isfinite(self.reference) and self.reference > 0):
            raise ValueError(f"plane strain: reference must be a positive length, got {self.reference!r}")

    @property
    def singular(self) -> PlaneStrain:
        """The part whose near trail is integrated exactly: itself (as for ``HalfSpace``)."""
        return self

    def trail_subcells(self, dx: float, default: int) -> int:
        """Sub-lattice refinement of the memory trail (docs/theory.md §6.4): the default."""
        return default

    def describe(self) -> str:
        """One line for the results' attrs."""
        return f"elastic half-plane, plane strain, nu = {self.nu:g}, reference length {self.reference:g}"

    def penetration_attrs(self) -> dict[str, float | str]:
        """What the reported penetration is measured from (results' attrs): the reference depth (§13.3)."""
        return {
            "reference_length": self.reference,
            "penetration_reference": (
                "the approach relative to the surface points at distance reference_length (= R) from a line "
                "load (the plane-strain displacement -(2(1-nu^2)/(pi E)) F ln(|x|/reference_length))"
            ),
        }

    def symbol(self, q: ArrayLike) -> FloatArray:
        """Ĝ₁(q_x) = 2 (1 - nu^2) / |q_x| (eq. (T60)), length per unit pressure per unit length."""
        q = np.abs(np.asarray(q, dtype=float))
        with np.errstate(divide="ignore"):
            return 2.0 * (1.0 - self.nu**2) / q

    def _scale(self) -> float:
        return 2.0 * (1.0 - self.nu**2) / np.pi

    def cell(self, x: ArrayLike, y: ArrayLike, dx: float, dy: float) -> FloatArray:
        """Displacement at x of unit uniform pressure on the strip [-dx/2, dx/2] (all y), unit modulus:
        -(2 (1 - nu^2)/pi) int ln(|x - s| / L) ds (eq. (T62)); ``y`` and ``dy`` are not used."""
        xi = np.asarray(x, dtype=float) / dx
        F = _ln_antiderivative(xi + 0.5, 1) - _ln_antiderivative(xi - 0.5, 1)
        return -self._scale() * dx * (F + np.log(dx / self.reference))

    def cell_x(self, x: ArrayLike, y: ArrayLike, dx: float, dy: float) -> FloatArray:
        """``cell`` averaged over the target cell [x - dx/2, x + dx/2] (the x-Galerkin projection of
        eq. (T34), closed form (T63)); ``y`` and ``dy`` are not used."""
        xi = np.asarray(x, dtype=float) / dx
        D = (
            _ln_antiderivative(xi + 1.0, 2)
            - 2.0 * _ln_antiderivative(xi, 2)
            + _ln_antiderivative(xi - 1.0, 2)
        )
        return -self._scale() * dx * (D + np.log(dx / self.reference))

    def weighted_cell_x(self, ix: NDArray[np.int64], dx: float, a: FloatArray, W: FloatArray) -> FloatArray:
        """sum_g W_g cell_x(ix dx + a_g) for consecutive offsets ix (cells): the near trail's exact
        quadrature. The second antiderivative is evaluated once per point of the lattice and node
        (neighbouring offsets share their points), and the weighted sum taken before the second
        difference; shape (ix.size,)."""
        k = np.arange(ix[0] - 1, ix[-1] + 2)
        G = _ln_antiderivative(k[:, None] + a[None, :] / dx, 2) @ W
        D = G[2:] - 2.0 * G[1:-1] + G[:-2]
        return -self._scale() * dx * (D + np.log(dx / self.reference) * float(np.sum(W)))

    def hat_rows(self, m: tuple[int, int], ny: int, dx: float, subcells: int, order: int = 8) -> FloatArray:
        """``cell_x`` averaged against the hat of half-width h = dx/subcells (eq. (T31)) on the
        sub-lattice x = m h, m_lo <= m <= m_hi: shape (1, m_hi - m_lo + 1), the single row y = 0
        (``ny`` is not used). Gauss-Legendre on each half of the hat, whose ends are the only
        points where ``cell_x`` is not analytic (x = 0, +-dx are sub-lattice points)."""
        h = dx / subcells
        t, w = _legendre(order)
        s, ws = 0.5 * (t + 1.0), 0.5 * w
        xs = np.arange(m[0], m[1] + 1) * h
        out = np.zeros(xs.size)
        for si, wi in zip(s, ws, strict=True):
            weight = wi * (1.0 - si)  # the hat at the distance si h from its centre
            for side in (-1.0, 1.0):
                out += weight * self.cell_x(xs + side * si * h, 0.0, dx, dx)
        return out[None, :]
