"""Analytic and independent reference solutions (used by the tests and notebooks)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .greens import cell_influence


@dataclass(frozen=True)
class Hertz:
    """Hertz solution for a rigid sphere on an elastic half-space.

    Attributes: contact radius ``a``, peak pressure ``p0``, penetration ``delta``.
    """

    a: float
    p0: float
    delta: float


def hertz(Fn: float, R: float, Estar: float) -> Hertz:
    """Hertz contact of a rigid sphere (radius R) pressed by Fn on a half-space of modulus E*.

    a^3 = 3 Fn R / (4 E*), p0 = 3 Fn / (2 pi a^2), delta = a^2 / R (Johnson, eq. 4.23).
    """
    a = float(np.cbrt(3.0 * Fn * R / (4.0 * Estar)))
    return Hertz(a=a, p0=3.0 * Fn / (2.0 * np.pi * a**2), delta=a**2 / R)


def _gauss_panels(length: float, panels: int, order: int = 16) -> tuple[np.ndarray, np.ndarray]:
    x, w = np.polynomial.legendre.leggauss(order)
    edges = np.linspace(0.0, length, panels + 1)
    half = 0.5 * np.diff(edges)
    mid = 0.5 * (edges[1:] + edges[:-1])
    nodes = (mid[:, None] + half[:, None] * x[None, :]).ravel()
    weights = (half[:, None] * w[None, :]).ravel()
    return nodes, weights


def hereditary_memory(z: NDArray, wt: float, Xi: float, panels: int | None = None) -> NDArray:
    """M(z, theta) from the hereditary integral over one folded period (docs/theory.md eq. (T16)).

    M = (1/Xi) / (1 - exp(-2 pi / Xi)) int_0^{2 pi} exp(-psi/Xi) exp(i z [sin theta - sin(theta - psi)]) dpsi

    Evaluated by composite Gauss-Legendre quadrature: an independent check of
    the Bessel series in ``greens.memory_symbol``.
    """
    z = np.atleast_1d(np.asarray(z, dtype=float))
    if panels is None:
        panels = int(max(64, 4 * np.max(np.abs(z)) + 64))
    psi, w = _gauss_panels(2.0 * np.pi, panels)
    weight = w * np.exp(-psi / Xi) / Xi / (-np.expm1(-2.0 * np.pi / Xi))
    phase = np.sin(wt) - np.sin(wt - psi)
    return np.exp(1j * np.outer(z, phase)) @ weight


def hereditary_kernel(
    ix: NDArray,
    iy: NDArray,
    dx: float,
    nu: float,
    Einf: float,
    C: float,
    xi0: float,
    Xi: float,
    wt: float,
    panels: int = 4000,
) -> NDArray:
    """Sphere-frame kernel at lattice offsets from the hereditary integral in real space.

    K(d) = K_el(d)/Einf + C int w(psi) K_el(d_x + xi0 [sin theta - sin(theta - psi)], d_y) dpsi

    with w(psi) = exp(-psi/Xi) / (Xi (1 - exp(-2 pi/Xi))) the folded creep memory
    and K_el the cell coefficient of the time-parametric kernel (Love's, averaged
    over the target cell along x: ``greens.cell_influence``) at the shifted points:
    an independent evaluation of what ``greens.KernelAssembler`` assembles in
    wavenumber space. One creep term.
    """
    X, Y = np.meshgrid(np.asarray(ix) * dx, np.asarray(iy) * dx, indexing="ij")
    psi, w = _gauss_panels(2.0 * np.pi, panels)
    weight = w * np.exp(-psi / Xi) / Xi / (-np.expm1(-2.0 * np.pi / Xi))
    shift = xi0 * (np.sin(wt) - np.sin(wt - psi))
    K = cell_influence(X, Y, dx, dx, nu) / Einf
    for s, wgt in zip(shift, weight, strict=True):
        K = K + C * wgt * cell_influence(X + s, Y, dx, dx, nu)
    return K
