"""Analytic and independent reference solutions (used by the tests and notebooks)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .elastic import HalfSpace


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
    end: float = 2.0 * np.pi,
    solid: HalfSpace | None = None,
) -> NDArray:
    """Sphere-frame kernel at lattice offsets from the hereditary integral in real space.

    K(d) = K_el(d)/Einf + C int w(psi) K_el(d_x + xi0 [sin theta - sin(theta - psi)], d_y) dpsi

    with w(psi) = exp(-psi/Xi) / (Xi (1 - exp(-2 pi/Xi))) the folded creep memory
    and K_el the cell coefficient of the time-parametric kernel (Love's, averaged
    over the target cell along x: ``HalfSpace.cell_x`` of ``solid``, default the half-space of
    Poisson ratio nu) at the shifted points:
    an independent evaluation of what ``greens.KernelAssembler`` assembles in
    wavenumber space. One creep term; uniform Gauss panels over the memory [0, end] (older memory
    is dropped: give end = 45 Xi for a short memory, whose exp(-psi/Xi) is below 3e-20 beyond).
    """
    X, Y = np.meshgrid(np.asarray(ix) * dx, np.asarray(iy) * dx, indexing="ij")
    psi, w = _gauss_panels(min(end, 2.0 * np.pi), panels)  # memory older than ``end`` dropped
    weight = w * np.exp(-psi / Xi) / Xi / (-np.expm1(-2.0 * np.pi / Xi))
    shift = xi0 * (np.sin(wt) - np.sin(wt - psi))
    solid = HalfSpace(nu) if solid is None else solid
    K = solid.cell_x(X, Y, dx, dx) / Einf
    # Love's half-space is evaluated for a block of shifts at once (elementwise, the same numbers as one
    # shift at a time); the sum keeps its order, so the result is the same to the last bit
    block = max(1, 2**16 // X.size) if type(solid) is HalfSpace else 1
    for k in range(0, shift.size, block):
        cells = solid.cell_x(X + shift[k : k + block, None, None], Y, dx, dx)
        for c, wgt in zip(cells, weight[k : k + block], strict=True):
            K = K + C * wgt * c
    return K


# --------------------------------------------------------------------------- several creep terms
def _corner_function(X: NDArray, Y: NDArray) -> NDArray:
    """F(X, Y) = X asinh(Y/|X|) + Y asinh(X/|Y|), with d2F/dXdY = 1/sqrt(X^2 + Y^2) (0 on the axes)."""
    ax, ay = np.abs(X), np.abs(Y)
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = np.where(ax > 0.0, X * np.arcsinh(Y / np.where(ax > 0.0, ax, 1.0)), 0.0)
        t2 = np.where(ay > 0.0, Y * np.arcsinh(X / np.where(ay > 0.0, ay, 1.0)), 0.0)
    return t1 + t2


def _weights(Xi: NDArray, C: NDArray, psi: NDArray) -> NDArray:
    """Folded creep memory sum_j C_j exp(-psi/Xi_j) / (Xi_j (1 - exp(-2 pi/Xi_j))) at psi."""
    out = np.zeros(psi.shape)
    for c, x in zip(C, Xi, strict=True):
        out = out + c * np.exp(-psi / x) / (x * -np.expm1(-2.0 * np.pi / x))
    return out


def _trail_nodes(
    wt: float, xi0: float, Xi: NDArray, step: float, order: int
) -> tuple[NDArray, NDArray, NDArray]:
    """Gauss nodes psi on [0, psi_end] with panels broken where the trail a(psi) crosses a multiple of step.

    a(psi) = xi0 (sin wt - sin(wt - psi)); memory older than 45 Xi_max (weight < 3e-20) is
    dropped. Panels are also broken at the turning points and geometrically near psi = 0
    (where each exp(-psi/Xi_j) varies fastest), and are at most Xi_min / 2 long.
    Returns (psi, quadrature weights, a(psi)).
    """
    end = min(2.0 * np.pi, 45.0 * float(np.max(Xi)))
    lo = xi0 * (np.sin(wt) - 1.0)
    hi = xi0 * (np.sin(wt) + 1.0)
    levels = np.arange(np.floor(lo / step), np.ceil(hi / step) + 1) * step
    s = np.sin(wt) - levels / xi0
    s = s[np.abs(s) <= 1.0]
    phi = np.concatenate([np.arcsin(s), np.pi - np.arcsin(s), [0.5 * np.pi, -0.5 * np.pi]])
    breaks = [np.mod(wt - phi, 2.0 * np.pi), [0.0, end]]
    for x in Xi:
        breaks.append(x * 2.0 ** -np.arange(0, 40))
    edges = np.unique(np.concatenate(breaks))
    edges = edges[(edges >= 0.0) & (edges <= end)]
    longest = 0.5 * float(np.min(Xi))
    fine = [
        np.linspace(a, b, int(np.ceil((b - a) / longest)) + 1)
        for a, b in zip(edges[:-1], edges[1:], strict=True)
    ]
    edges = np.unique(np.concatenate(fine))
    t, w = np.polynomial.legendre.leggauss(order)
    mid, half = 0.5 * (edges[1:] + edges[:-1]), 0.5 * np.diff(edges)
    psi = (mid[:, None] + half[:, None] * t[None, :]).ravel()
    wq = (half[:, None] * w[None, :]).ravel()
    return psi, wq, xi0 * (np.sin(wt) - np.sin(wt - psi))


def trail_kernel(
    ix: NDArray,
    iy: NDArray,
    dx: float,
    nu: float,
    Einf: float,
    C,  # noqa: ANN001 - float or sequence
    Xi,  # noqa: ANN001 - float or sequence
    xi0: float,
    wt: float,
    order: int = 8,
) -> NDArray:
    """Sphere-frame kernel at lattice offsets (ix dx, iy dx), several creep terms, from the hereditary
    integral in real space, collocated at the target cell's centre.

    K(d) = K_el(d)/Einf + sum_j C_j int_0^{2 pi} w_j(psi) K_el(d_x + a(psi), d_y) dpsi,
    a(psi) = xi0 [sin wt - sin(wt - psi)], w_j = exp(-psi/Xi_j) / (Xi_j (1 - exp(-2 pi/Xi_j))),

    K_el being Love's influence of a uniform unit pressure on a dx x dx source cell at the
    point d (Johnson eq. 3.25, unit modulus). Independent of ``greens``: the corner function
    is evaluated here, at the shared cell edges, and the memory integral is Gauss-Legendre
    quadrature over psi on panels broken wherever a source-cell edge crosses the offsets
    (a(psi) a multiple of dx/2), so the integrand is smooth on every panel.
    Units: length/pressure.
    """
    C = np.atleast_1d(np.asarray(C, dtype=float))
    Xi = np.atleast_1d(np.asarray(Xi, dtype=float))
    ix, iy = np.asarray(ix), np.asarray(iy)
    xe = (np.arange(ix.min(), ix.max() + 2) - 0.5) * dx  # x edges: offset i spans xe[i], xe[i + 1]
    ye = (np.arange(iy.min(), iy.max() + 2) - 0.5) * dx
    H = _corner_function(xe[:, None], ye[None, :]) / Einf
    if not np.any(C > 0.0):  # elastic: no memory trail
        a, W = np.zeros(0), np.zeros(0)
    else:
        psi, wq, a = _trail_nodes(wt, xi0, Xi, 0.5 * dx, order)
        W = wq * _weights(Xi, C, psi)
    chunk = max(1, 4_000_000 // (xe.size * ye.size))
    for k in range(0, a.size, chunk):
        ak, Wk = a[k : k + chunk], W[k : k + chunk]
        H = H + np.tensordot(
            Wk, _corner_function((xe[None, :] + ak[:, None])[..., None], ye[None, None, :]), 1
        )
    # love_influence(x, y) = (1 - nu^2)/pi [F(x + dx/2, y + dx/2) - F(x + dx/2, y - dx/2) - ...]
    S = H[1:, 1:] - H[1:, :-1] - H[:-1, 1:] + H[:-1, :-1]
    K = (1.0 - nu**2) / np.pi * S
    return K[np.ix_(ix - ix.min(), iy - iy.min())]


def hereditary_compliance(z: NDArray, wt: float, Einf: float, C, Xi) -> NDArray:  # noqa: ANN001
    """g(z, wt) = 1/Einf + sum_j C_j M_j(z, wt), each M_j by quadrature of the folded hereditary integral.

    M_j = (1/Xi_j) / (1 - exp(-2 pi/Xi_j)) int exp(-psi/Xi_j) exp(i z [sin wt - sin(wt - psi)]) dpsi
    over psi in [0, min(2 pi, 45 Xi_j)] (the rest weighs < 3e-20), 16-point Gauss-Legendre panels
    short enough for both the exponential and the oscillation (|z| dpsi <= 2). The compliance
    symbol of docs/theory.md §3.3 without the factor 2 (1 - nu^2)/|q|: Re g < 0 is where the
    operator's symmetric part is not positive.
    """
    z = np.atleast_1d(np.asarray(z, dtype=float))
    C = np.atleast_1d(np.asarray(C, dtype=float))
    Xi = np.atleast_1d(np.asarray(Xi, dtype=float))
    out = np.full(z.shape, 1.0 / Einf, dtype=complex)
    t, w = np.polynomial.legendre.leggauss(16)
    for c, x in zip(C, Xi, strict=True):
        end = min(2.0 * np.pi, 45.0 * x)
        panels = int(np.ceil(end / min(0.5 * x, 2.0 / max(float(np.max(np.abs(z))), 1.0)))) + 1
        edges = np.linspace(0.0, end, panels + 1)
        mid, half = 0.5 * (edges[1:] + edges[:-1]), 0.5 * np.diff(edges)
        psi = (mid[:, None] + half[:, None] * t[None, :]).ravel()
        weight = (half[:, None] * w[None, :]).ravel() * np.exp(-psi / x) / (x * -np.expm1(-2.0 * np.pi / x))
        phase = np.sin(wt) - np.sin(wt - psi)
        step = max(1, 2_000_000 // psi.size)
        for k in range(0, z.size, step):
            out[k : k + step] += c * (np.exp(1j * np.outer(z[k : k + step], phase)) @ weight)
    return out


# --------------------------------------------------------------------------- a layer on a rigid base
def layer_compliance_bvp(q: float, h: float, nu: float, base: str) -> float:
    """Surface displacement per unit pressure of the mode cos(q x) on a layer of thickness h on a rigid
    base, unit Young's modulus, from the plane-strain equations solved directly (length/pressure).

    Independent of ``layer.chi``: the displacement-traction state (U_x, U_z, T_x, T_z) of the mode
    obeys a linear system of first-order equations in depth z (Navier's equations with Lamé's
    constants), integrated through the layer by a matrix exponential; the surface carries the
    pressure without shear, and the base holds U_x = U_z = 0 ("bonded") or U_z = T_x = 0
    ("frictionless"). The half-space's value is 2 (1 - nu^2)/q; nu < 0.5.
    """
    from scipy.linalg import expm

    mu = 1.0 / (2.0 * (1.0 + nu))
    lam = nu / ((1.0 + nu) * (1.0 - 2.0 * nu))
    m = lam + 2.0 * mu
    A = np.zeros((4, 4))
    A[0, 2], A[0, 1] = 1.0 / mu, -q  # U_x' = T_x/mu - q U_z
    A[1, 3], A[1, 0] = 1.0 / m, lam * q / m  # U_z' = (T_z + lam q U_x)/(lam + 2 mu)
    A[2, 0], A[2, 3] = m * q * q - lam**2 * q * q / m, -q * lam / m  # T_x' = -q sigma_xx
    A[3, 2] = q  # T_z' = q T_x
    P = expm(A * h)
    rows = [0, 1] if base == "bonded" else [1, 2]
    # state at the surface: (U_x, U_z, 0, -1) (unit pressure: sigma_zz = -1)
    U = np.linalg.solve(P[np.ix_(rows, [0, 1])], P[rows, 3])
    return float(U[1])
