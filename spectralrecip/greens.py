"""Reciprocating viscoelastic Green's function in wavenumber space (paper, eqs. 3-9).

Conventions: f(q) = int f(x) exp(-i q x) dx; the surface displacement u is
positive into the solid; the kernel is in the frame of the indenter.

At phase theta = omega t the sphere-frame compliance is (docs/theory.md §3.3, eqs. (T14)-(T15))

    G(q, theta) = 2 (1 - nu^2) / |q| * [1/Einf + sum_j C_j M_j(q_x xi0, theta)]
    M_j(z, theta) = exp(i z sin theta) sum_k J_k(z) exp(-i k theta) / (1 - i k Xi_j)

which is the paper's eq. (9), G = sum_k A_k e^{ik omega t} / E(k omega), with the
elastic 1/Einf part summed in closed form by the Jacobi-Anger identity. For
steady sliding at speed v, M_j = 1 / (1 - i q_x v tau_j).

M_j depends on q_x only. In real space it is a 1D measure mu_j(a) along x (the
"trail": where the indenter was, relative to where it is now, weighted by the
creep memory; mu_j^(q) = M_j(-q)), and the memory kernel is
``K_mem(d) = int mu(a) K_el(d_x + a, d_y) da``. Assembly:

1. M_j is evaluated in wavenumber space from its Bessel series, all orders at
   once (an FFT over the angle gives every J_k(z)), truncated per wavenumber at
   |k| <= |z| + 12 |z|^(1/3) + 15, beyond which |J_k(z)| < 1e-16 (measured;
   ``tests/test_greens.py``), and for all phases at once (a second FFT over k).
2. From M_j on a periodic q-grid (period > the trail's support, so the trail
   never wraps) with ``ZONES`` alias zones, the hat-function weights of the
   trail on a sub-lattice h = dx / ``SUBCELLS`` follow by one inverse FFT.
3. The elastic part K_el is the exact influence coefficient of a uniform-pressure
   cell (Love's rectangle solution) on an isolated half-space: no periodic images
   of its 1/r tail. The memory kernel is the correlation of the trail weights
   with K_el sampled on the sub-lattice, done by FFT along x.

The result is the kernel K(theta) on the lattice offsets of the contact domain,
for a linear (padded) convolution in ``convolution.py``.

References
----------
C. Putignano, G. Carbone, D. Dini, Theory of reciprocating contact for
viscoelastic solids, Phys. Rev. E 93, 043003 (2016), doi:10.1103/PhysRevE.93.043003.
K. L. Johnson, Contact Mechanics (1985), eq. 3.25 (uniform pressure on a rectangle).
"""

from __future__ import annotations

import logging
from functools import lru_cache

import numpy as np
import scipy.fft as sfft
from numpy.typing import NDArray

from .material import Material
from .motion import Motion, Sliding

log = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]

#: sub-lattice refinement of the trail quadrature (h = dx / SUBCELLS)
SUBCELLS = 2
#: alias zones summed on each side when turning M_j into trail weights
ZONES = 2
#: relative weight below which the tail of the creep memory is dropped
MEMORY_TOL = 1e-14
#: largest trail, in sub-cells, that the assembly accepts (memory bound)
MAX_TRAIL_POINTS = 2**20
#: half-width (cells) of the near trail, integrated exactly in real space
NEAR_CELLS = 8
#: radius (cells) of the patch of offsets where the near trail is corrected
PATCH_CELLS = 12


# --------------------------------------------------------------------------- elastic part
@lru_cache(maxsize=8)
def _legendre(order: int) -> tuple[FloatArray, FloatArray]:
    """Gauss-Legendre nodes and weights on (-1, 1), computed once per order (read-only)."""
    t, w = np.polynomial.legendre.leggauss(order)
    t.flags.writeable = w.flags.writeable = False
    return t, w


def _corner(X: FloatArray, Y: FloatArray) -> FloatArray:
    """Antiderivative F with d2F/dXdY = 1/sqrt(X^2 + Y^2): X asinh(Y/|X|) + Y asinh(X/|Y|)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = np.where(X != 0.0, X * np.arcsinh(Y / np.abs(X)), 0.0)
        t2 = np.where(Y != 0.0, Y * np.arcsinh(X / np.abs(Y)), 0.0)
    return t1 + t2


def love_influence(x: FloatArray, y: FloatArray, dx: float, dy: float, nu: float) -> FloatArray:
    """Displacement at (x, y) from unit uniform pressure on a cell, for unit modulus E = 1.

    u = (1 - nu^2) / pi * int_cell dA' / |x - x'| (Johnson eq. 3.25), the cell
    being [-dx/2, dx/2] x [-dy/2, dy/2]. Multiply by a compliance 1/E.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    a, b = 0.5 * dx, 0.5 * dy
    s = _corner(x + a, y + b) - _corner(x + a, y - b) - _corner(x - a, y + b) + _corner(x - a, y - b)
    return (1.0 - nu**2) / np.pi * s


def _corner_x(X: FloatArray, Y: FloatArray) -> FloatArray:
    """G = int F dX for the corner function F of ``_corner``:
    X^2/2 asinh(Y/|X|) + X Y asinh(X/|Y|) - Y sqrt(X^2 + Y^2)/2 (continuous, even in X)."""
    r = np.hypot(X, Y)
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = np.where(X != 0.0, 0.5 * X**2 * np.arcsinh(Y / np.abs(X)), 0.0)
        t2 = np.where(Y != 0.0, X * Y * np.arcsinh(X / np.abs(Y)), 0.0)
    return t1 + t2 - 0.5 * Y * r


def _corner_x_shifted(Xa: FloatArray, W: FloatArray, Y: FloatArray) -> FloatArray:
    """sum_g W_g [G(X_g, Y) + X_g^2/2 ln|X_g|] for Y > 0, G the function of ``_corner_x``, shape (ny, nx).

    Xa is |X| of shape (nx, ng) (nodes g last), W of shape (ng,), Y of shape (ny,).
    With r = sqrt(X^2 + Y^2) and asinh(u) = ln(u + sqrt(1 + u^2)) (docs/theory.md §6.4, eq. (T31a)),

        G + X^2/2 ln|X| = X^2/2 ln(Y + r) + |X| Y [ln(|X| + r) - ln Y] - Y r/2,

    three transcendental evaluations per point (r, two logarithms), none of ln|X|; the added
    term does not depend on Y, so any difference in Y of G equals that of this sum. The
    weighted sums over the nodes are taken before the terms are combined, on blocks of about
    ``2**15`` points (small temporaries stay in cache).
    """
    X2 = Xa * Xa
    out = np.zeros((Y.size, Xa.shape[0]))
    cols = max(1, 2**15 // max(1, Xa.shape[0]))
    rows = max(1, 2**15 // (Xa.shape[0] * min(cols, Xa.shape[1])))
    for g in range(0, Xa.shape[1], cols):
        xa, x2, w = Xa[:, g : g + cols], X2[:, g : g + cols], W[g : g + cols]
        wx2, wx = 0.5 * w * x2, w * xa
        for s in range(0, Y.size, rows):
            y = Y[s : s + rows, None, None]
            r = np.sqrt(x2 + y * y)  # (rows, nx, cols)
            block = np.einsum("yxg,xg->yx", np.log(y + r), wx2)
            block += y[:, :, 0] * (np.einsum("yxg,xg->yx", np.log(xa + r), wx) - 0.5 * (r @ w))
            block -= (y * np.log(y))[:, :, 0] * wx.sum(axis=1)[None, :]
            out[s : s + rows] += block
    return out


def cell_influence(x: FloatArray, y: FloatArray, dx: float, dy: float, nu: float) -> FloatArray:
    """Love's influence averaged over the target cell along x, for unit modulus E = 1.

    (1/dx) int_{-dx/2}^{dx/2} love_influence(x + s, y) ds: the displacement of
    a target cell averaged along x (Galerkin in x), sampled at its centre line
    in y (collocation in y), from unit uniform pressure on a source cell
    (docs/theory.md §6.6, eq. (T34)). With this projection the discrete symbol of
    any kernel 1/E(q_x) applied to cells is a sum over alias zones of the
    continuous symbol with non-negative weights sinc^2(q_x dx/2) (q_y zones:
    the elastic collocation sum, positive), so its real part keeps the sign of
    the continuous one: no spurious odd-even mode where a short memory trail
    shifts the source by a fraction of a cell. Closed form from the second
    antiderivative of 1/r (``_corner_x``).
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    b = 0.5 * dy

    def second_difference(Y: FloatArray) -> FloatArray:
        return _corner_x(x + dx, Y) - 2.0 * _corner_x(x, Y) + _corner_x(x - dx, Y)

    return (1.0 - nu**2) / (np.pi * dx) * (second_difference(y + b) - second_difference(y - b))


def love_hat_average(
    x: FloatArray, y: FloatArray, dx: float, dy: float, nu: float, h: float, order: int = 8
) -> FloatArray:
    """The cell influence (``cell_influence``) averaged against the hat function of half-width h at x.

    (1/h) int hat((x' - x)/h) K(x', y) dx'. The x-averaged coefficient K is
    kinked only at x' = 0 and +-dx (on the source row); with
    h = dx / (even number) these are sub-lattice points, so K is analytic on
    each half of every hat and Gauss-Legendre of the given order is accurate
    there. Paired with hat-function trail weights this makes the trail
    quadrature exact for a trail density that is linear on the sub-lattice,
    whatever the kinks of K.
    """
    t, w = _legendre(order)
    s = 0.5 * (t + 1.0)  # nodes on (0, 1)
    ws = 0.5 * w
    out = np.zeros(np.broadcast(np.asarray(x), np.asarray(y)).shape)
    for si, wi in zip(s, ws, strict=True):
        weight = wi * (1.0 - si)  # hat value at distance si*h from the centre
        for side in (-1.0, 1.0):
            out = out + weight * cell_influence(x + side * si * h, y, dx, dy, nu)
    return out


def love_hat_average_rows(
    m: tuple[int, int], ny: int, dx: float, nu: float, subcells: int, order: int = 8
) -> FloatArray:
    """``love_hat_average`` on the sub-lattice x = m h (m_lo <= m <= m_hi, h = dx / subcells)
    and the rows y = j dx, j < ny (square cells), shape (ny, m_hi - m_lo + 1).

    The same sum of Gauss nodes, with the second corner function G (``_corner_x``) evaluated
    once per node on the points of the sub-lattice and the cell edges (j -+ 1/2) dx, which the
    neighbouring offsets share (the points x +- dx are sub-lattice points), instead of six
    times per offset: the second difference in x and the first in y are then slices.
    """
    h = dx / subcells
    t, w = _legendre(order)
    s = 0.5 * (t + 1.0)
    ws = 0.5 * w
    xs = np.arange(m[0] - subcells, m[1] + subcells + 1) * h  # one cell beyond each end
    ye = (np.arange(ny + 1) - 0.5) * dx
    c = 2 * subcells
    out = np.zeros((ny, m[1] - m[0] + 1))
    for si, wi in zip(s, ws, strict=True):
        weight = wi * (1.0 - si)  # hat value at distance si*h from the centre
        for side in (-1.0, 1.0):
            G = _corner_x((xs + side * si * h)[None, :], ye[:, None])
            D = G[:, c:] - 2.0 * G[:, subcells:-subcells] + G[:, :-c]
            out = out + weight * ((1.0 - nu**2) / (np.pi * dx) * (D[1:] - D[:-1]))
    return out


# --------------------------------------------------------------------------- Bessel series
def harmonic_count(z: FloatArray) -> NDArray[np.int64]:
    """Highest harmonic |k| kept at argument z: |J_k(z)| < 1e-16 beyond it."""
    az = np.abs(np.asarray(z, dtype=float))
    return np.ceil(az + 12.0 * np.cbrt(az) + 15.0).astype(np.int64)


def _angle_points(kmax: NDArray[np.int64]) -> NDArray[np.int64]:
    """Number of angle samples: a power of two >= 2 kmax + 2 (no aliasing of J_k) and >= 64."""
    n = np.maximum(2 * kmax + 2, 64)
    return (2 ** np.ceil(np.log2(n))).astype(np.int64)


def memory_symbol(z: FloatArray, wt: FloatArray, Xi: FloatArray) -> NDArray[np.complex128]:
    """Reciprocating memory symbol M_j(z, wt) from its Bessel series.

    M_j(z, theta) = exp(i z sin theta) sum_k J_k(z) exp(-i k theta) / (1 - i k Xi_j)

    Parameters
    ----------
    z : array of float
        z = q_x xi0 (dimensionless wavenumber).
    wt : array of float
        Phases theta = omega t, rad.
    Xi : array of float
        omega tau_j of each creep term.

    Returns
    -------
    complex array, shape (len(Xi), len(wt), len(z)). M_j(0, theta) = 1.

    Notes
    -----
    Since J_k(-z) = (-1)^k J_k(z), M(-z, theta) = M(z, theta + pi): the series is
    evaluated only for the distinct |z|, at the phases wt and wt + pi.
    """
    z = np.asarray(z, dtype=float).ravel()
    wt = np.atleast_1d(np.asarray(wt, dtype=float))
    zabs, inverse = np.unique(np.abs(z), return_inverse=True)
    both = _memory_symbol_nonneg(zabs, np.concatenate([wt, wt + np.pi]), Xi)
    out = both[:, : wt.size, inverse]
    neg = z < 0
    out[:, :, neg] = both[:, wt.size :, inverse[neg]]
    return out


def _exp_i_z_sin(z: FloatArray, n: int) -> NDArray[np.complex128]:
    """exp(i z sin phi_m) at phi_m = 2 pi m / n (n a multiple of 4), shape (z.size, n).

    Only the quarter m <= n/4 is evaluated: sin(pi - phi) = sin(phi) gives m <= n/2, and
    sin(phi + pi) = -sin(phi) the second half as the complex conjugate.
    """
    q = n // 4
    out = np.empty((z.size, n), dtype=complex)
    out[:, : q + 1] = np.exp(1j * np.outer(z, np.sin(2.0 * np.pi * np.arange(q + 1) / n)))
    out[:, q + 1 : 2 * q + 1] = out[:, q - 1 :: -1]
    out[:, 2 * q + 1 :] = np.conj(out[:, 1 : 2 * q])
    return out


def _memory_symbol_nonneg(z: FloatArray, wt: FloatArray, Xi: FloatArray) -> NDArray[np.complex128]:
    """M_j(z, wt) for z >= 0: all J_k by one FFT over the angle, all phases by one FFT over k
    (folded to the phase grid's period: docs/theory.md §6.5)."""
    z = np.asarray(z, dtype=float).ravel()
    wt = np.atleast_1d(np.asarray(wt, dtype=float))
    Xi = np.atleast_1d(np.asarray(Xi, dtype=float))
    out = np.empty((Xi.size, wt.size, z.size), dtype=complex)
    npoints = _angle_points(harmonic_count(z))
    theta0 = wt[0]
    for n in np.unique(npoints):
        n = int(n)
        sel = np.flatnonzero(npoints == n)
        k = np.fft.fftfreq(n, 1.0 / n)
        pos = (wt - theta0) * n / (2.0 * np.pi)
        on_grid = np.abs(pos - np.rint(pos)) < 1e-9 * n
        grid_index = np.rint(pos[on_grid]).astype(np.int64) % n
        # the grid phases are multiples of `step` angle samples: the FFT over k needs only
        # the n / step sums of c_k over k = r (mod n / step)
        step = int(np.gcd.reduce(np.append(grid_index, n)))
        off_phase = np.exp(-1j * np.outer(k, wt[~on_grid]))
        chunk = max(1, 2**21 // n)
        for start in range(0, sel.size, chunk):
            idx = sel[start : start + chunk]
            zc = z[idx]
            # all J_k(z) at once: Fourier coefficients of exp(i z sin phi)
            Jk = sfft.fft(_exp_i_z_sin(zc, n), axis=1) / n
            shift = np.exp(1j * np.outer(zc, np.sin(wt)))  # exp(i z sin theta)
            for j, xi in enumerate(Xi):
                c = Jk * (np.exp(-1j * k * theta0) / (1.0 - 1j * k * xi))
                # all phases on theta0 + 2 pi m / n at once: a second (folded) FFT over k
                S = np.empty((idx.size, wt.size), dtype=complex)
                folded = c.reshape(idx.size, step, n // step).sum(axis=1)
                S[:, on_grid] = sfft.fft(folded, axis=1)[:, grid_index // step]
                if off_phase.shape[1]:
                    S[:, ~on_grid] = (c * np.exp(1j * k * theta0)) @ off_phase
                out[j, :, idx] = S * shift  # advanced indexing puts idx first
    return out


def sliding_symbol(q: FloatArray, v: float, tau: FloatArray) -> NDArray[np.complex128]:
    """Steady-sliding memory symbol M_j(q) = 1 / (1 - i q v tau_j), shape (len(tau), len(q))."""
    q = np.asarray(q, dtype=float).ravel()
    tau = np.atleast_1d(np.asarray(tau, dtype=float))
    return 1.0 / (1.0 - 1j * v * np.outer(tau, q))


def symbol_lower_bound(material: Material, motion: Motion, wt: FloatArray | float, dx: float) -> FloatArray:
    """Least eigenvalue that the continuous symbol allows for the assembled kernel's symmetric part.

    L = 2 (1 - nu^2) min_k min(0, Re g(k, wt)) / |k|, g = 1/Einf + sum_j C_j M_j(k xi0, wt)
    (docs/theory.md §6.6, eq. (T36a)), in length/pressure, per phase, over |k| <= 8 pi/dx on
    4000 points each side: the real part of the discrete symbol of the x-Galerkin,
    y-collocation kernel (``cell_influence``) is an average of Re g(k) 2 (1 - nu^2)/|k| over
    the alias zones of k with weights in [0, 1] (summing to 1), so every block of the kernel
    on a set of cells has its symmetric part's eigenvalues >= L. L = 0 where Re g >= 0 at
    every k. Reciprocating motion; all phases from one Bessel-series evaluation.
    """
    wt = np.atleast_1d(np.asarray(wt, dtype=float))
    k = np.linspace(0.0, 8.0 * np.pi / dx, 4001)[1:]
    k = np.concatenate([-k[::-1], k])
    Xi = motion.omega * np.asarray(material.tau)
    M = memory_symbol(k * motion.xi0, wt, Xi)  # (terms, phases, k)
    g = 1.0 / material.Einf + np.tensordot(np.asarray(material.C), M.real, axes=1)
    return 2.0 * (1.0 - material.nu**2) * np.min(np.minimum(g, 0.0) / np.abs(k), axis=1)


# --------------------------------------------------------------------------- trail support
def trail_support(motion: Motion, material: Material, wt: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Interval [a_lo, a_hi] holding all but MEMORY_TOL of the trail measure, per phase.

    The trail coordinate is a = x_c(t) - x_c(t'), t' <= t (the past positions of
    the centre seen from the current one); creep memory older than
    tau_j ln(1/MEMORY_TOL) is dropped (a full period at most).
    """
    wt = np.atleast_1d(np.asarray(wt, dtype=float))
    tau_max = max(material.tau)
    span_t = tau_max * np.log(1.0 / MEMORY_TOL)
    if isinstance(motion, Sliding):
        hi = motion.v * span_t
        return np.zeros_like(wt), np.full_like(wt, hi)
    psi_max = min(2.0 * np.pi, motion.omega * span_t)
    psi = np.linspace(0.0, psi_max, 4097)
    a = motion.xi0 * (np.sin(wt)[:, None] - np.sin(wt[:, None] - psi[None, :]))
    lo, hi = a.min(axis=1), a.max(axis=1)
    # the extremes of sin at the turning points inside the window
    for turn, sgn in ((np.pi / 2, 1.0), (-np.pi / 2, -1.0)):
        # theta - psi = turn (mod 2 pi) with 0 <= psi <= psi_max
        p = np.mod(wt - turn, 2.0 * np.pi)
        inside = p <= psi_max
        val = motion.xi0 * (np.sin(wt) - sgn)
        lo = np.where(inside, np.minimum(lo, val), lo)
        hi = np.where(inside, np.maximum(hi, val), hi)
    return lo, hi


def _gauss(edges: FloatArray, order: int = 8) -> tuple[FloatArray, FloatArray]:
    """Composite Gauss-Legendre nodes and weights on the panels given by sorted edges."""
    t, w = _legendre(order)
    lo, hi = edges[:-1], edges[1:]
    keep = hi > lo
    lo, hi = lo[keep], hi[keep]
    mid, half = 0.5 * (hi + lo), 0.5 * (hi - lo)
    return (mid[:, None] + half[:, None] * t).ravel(), (half[:, None] * w).ravel()


def _level_crossings(wt: float, xi0: float, levels: FloatArray) -> FloatArray:
    """psi in [0, 2 pi) where a(psi) = xi0 (sin wt - sin(wt - psi)) equals a level, and the turning points."""
    s = np.sin(wt) - levels / xi0
    s = s[np.abs(s) <= 1.0]
    phi = np.concatenate([np.arcsin(s), np.pi - np.arcsin(s), [np.pi / 2, -np.pi / 2]])
    return np.unique(np.mod(wt - phi, 2.0 * np.pi))


def _memory_breaks(scale: float, upto: float) -> FloatArray:
    """Geometric breakpoints scale * 2^-k near 0, to resolve exp(-s/scale) from its start."""
    b = scale * 2.0 ** -np.arange(1, 13)
    return b[b < upto]


def _panel_nodes(cross: FloatArray, lo: float, hi: float, longest: float) -> tuple[FloatArray, FloatArray]:
    """Gauss nodes on [lo, hi], panels broken at the given points and at most ``longest`` long."""
    edges = np.unique(np.concatenate([[lo, hi], cross[(cross > lo) & (cross < hi)]]))
    a = edges[:-1]
    pieces = np.ceil((edges[1:] - a) / longest).astype(np.int64)  # equal sub-panels of each panel
    step = (edges[1:] - a) / pieces
    k = np.arange(pieces.sum()) - np.repeat(np.cumsum(pieces) - pieces, pieces)
    # each panel's points a + k step, k < pieces (as numpy.linspace), then the last edge
    fine = np.append(k * np.repeat(step, pieces) + np.repeat(a, pieces), edges[-1])
    return _gauss(np.unique(fine))


def near_trail(
    motion: Motion, material: Material, wt: float, h: float, reach: float, extent: float
) -> list[tuple[FloatArray, FloatArray, float]]:
    """Pieces of the trail integrated exactly in real space: [(a_g, W_g, a_centre), ...].

    Two kinds of places put a non-smooth trail density right on top of the
    sharp peak of K_el(d + a) for some lattice offset d (a = -d):
    the current position a = 0, where the density jumps (recent past on one
    side, the previous cycle on the other), and the turning points, where it
    has an inverse square-root singularity. Each piece is the part of the
    trail within ``reach`` of such a place (turning points only if
    |a_t| <= extent + reach). Panels break wherever a(psi) crosses a sub-lattice
    point m h, so both the hat functions and K_el(d + a) (kinked at the cell
    edges, odd multiples of h) are smooth on every panel. Weights include C_j.
    """
    C = np.asarray(material.C)
    tau = np.asarray(material.tau)
    horizon = np.log(1.0 / MEMORY_TOL)  # memory older than tau * horizon is dropped
    if isinstance(motion, Sliding):
        t_end = min(reach / motion.v, tau.max() * horizon)
        cross = np.concatenate(
            [np.arange(0.0, reach + h / 2, h) / motion.v, _memory_breaks(tau.min(), t_end)]
        )
        t, w = _panel_nodes(cross, 0.0, t_end, tau.min())
        weight = w * ((np.exp(-t[:, None] / tau[None, :]) / tau[None, :]) @ C)
        return [(motion.v * t, weight, 0.0)]
    xi0, two_pi = motion.xi0, 2.0 * np.pi
    Xi = motion.omega * tau
    psi_mem = min(two_pi, Xi.max() * horizon)
    longest = min(np.pi / 32, Xi.min())

    def a_of(p: FloatArray) -> FloatArray:
        return xi0 * (np.sin(wt) - np.sin(wt - p))

    def levels(centre: float) -> FloatArray:
        m = np.arange(np.ceil((centre - reach) / h), np.floor((centre + reach) / h) + 1)
        return m * h

    # the current position: recent past [0, psi1] and end of the previous cycle [psi2, 2 pi]
    cross0 = _level_crossings(wt, xi0, levels(0.0))
    out_far = cross0[np.abs(a_of(cross0)) >= reach * (1.0 - 1e-12)]
    if out_far.size and out_far.min() < out_far.max():
        windows = [((0.0, out_far.min()), cross0, 0.0), ((out_far.max(), two_pi), cross0, 0.0)]
        taken = [(0.0, out_far.min()), (out_far.max(), two_pi)]
    else:
        windows, taken = [((0.0, two_pi), cross0, 0.0)], [(0.0, two_pi)]
    # turning points away from the current position, within the offsets in use
    dpsi = np.arccos(max(-1.0, 1.0 - reach / xi0))
    for turn, sgn in ((np.pi / 2, 1.0), (-np.pi / 2, -1.0)):
        psi_t = float(np.mod(wt - turn, two_pi))
        a_t = xi0 * (np.sin(wt) - sgn)
        if abs(a_t) > extent + reach or any(lo <= psi_t <= hi for lo, hi in taken):
            continue
        lo, hi = max(0.0, psi_t - dpsi), min(two_pi, psi_t + dpsi)
        for t_lo, t_hi in taken:  # keep the pieces disjoint
            if t_lo <= lo <= t_hi:
                lo = t_hi
            if t_lo <= hi <= t_hi:
                hi = t_lo
        if hi > lo:
            windows.append(((lo, hi), _level_crossings(wt, xi0, levels(a_t)), a_t))
            taken.append((lo, hi))
    pieces = []
    for (lo, hi), cross, centre in windows:
        hi = min(hi, psi_mem)  # no older than the memory
        if hi <= lo:
            continue
        psi, w = _panel_nodes(np.concatenate([cross, _memory_breaks(Xi.min(), hi)]), lo, hi, longest)
        memory = np.exp(-psi[:, None] / Xi[None, :]) / (Xi * -np.expm1(-two_pi / Xi))[None, :]
        pieces.append((a_of(psi), w * (memory @ C), centre))
    return pieces


def _powers(u: NDArray[np.complex128], n: int) -> NDArray[np.complex128]:
    """u^0, u^1, .., u^(n-1) along a new last axis, by running products."""
    out = np.empty((*u.shape, n), dtype=complex)
    out[..., 0] = 1.0
    out[..., 1:] = u[..., None]
    return np.cumprod(out, axis=-1, out=out)


def _odd_fast_len(n: int) -> int:
    """Smallest odd 3-5-7-smooth integer >= n: an odd period keeps the q-grid (and its
    alias zones) symmetric, q <-> -q, so that mirror-image phases get mirror-image kernels."""
    m = max(3, n | 1)
    while True:
        r = m
        for f in (3, 5, 7):
            while r % f == 0:
                r //= f
        if r == 1:
            return m
        m += 2


# --------------------------------------------------------------------------- kernel assembly
class KernelAssembler:
    """Sphere-frame compliance kernels K(theta) on lattice offsets, one per phase.

    Parameters
    ----------
    material, motion :
        The scene's material and motion.
    n : (int, int)
        Cells of the contact domain along x and y (odd, centred on the indenter).
    dx : float
        Cell size (square cells), length units.
    wt : array of float
        All phases of the run, rad (the Bessel series is evaluated for all at once).
    reach : int, optional
        Largest |x| offset in cells for which the kernel is wanted (default
        n[0] - 1, the contact domain; larger for the lab-frame track profile).

    Notes
    -----
    ``kernel(i)`` returns K at offsets (i_x dx, j_y dx) for i_x in [-reach, reach],
    j_y in [0, n[1] - 1] (the kernel is even in y), in units of length/pressure.
    ``harmonics_evaluated`` counts the Bessel terms evaluated (0 for an elastic
    material).
    """

    def __init__(
        self,
        material: Material,
        motion: Motion,
        n: tuple[int, int],
        dx: float,
        wt: FloatArray,
        reach: int | None = None,
    ) -> None:
        self.material = material
        self.motion = motion
        self.nx, self.ny = n
        self.dx = float(dx)
        self.wt = np.atleast_1d(np.asarray(wt, dtype=float))
        self.reach = self.nx - 1 if reach is None else int(reach)
        self.harmonics_evaluated = 0
        ix = np.arange(-self.reach, self.reach + 1) * self.dx
        iy = np.arange(self.ny) * self.dx
        X, Y = np.meshgrid(ix, iy, indexing="ij")
        self._elastic = cell_influence(X, Y, self.dx, self.dx, material.nu)
        # steady sliding at v = 0 is the relaxed elastic contact: no trail
        self._at_rest = isinstance(motion, Sliding) and motion.v == 0.0
        #: the kernel is the elastic one (symmetric positive definite): no memory trail
        self.symmetric = material.elastic or self._at_rest
        if not self.symmetric:
            self._setup_trail()

    # -- elastic scenes need none of what follows
    def _setup_trail(self) -> None:
        mat, mot = self.material, self.motion
        h = self.dx / SUBCELLS
        self.h = h
        lo, hi = trail_support(mot, mat, self.wt)
        centre = np.rint(0.5 * (lo + hi) / h).astype(np.int64)  # trail centre, in h
        span = float(np.max(hi - lo)) / h + 8.0
        if span > MAX_TRAIL_POINTS:
            raise ValueError(
                f"the creep memory trail spans {span:.3g} sub-cells (> {MAX_TRAIL_POINTS:g}): "
                "the memory outlasts too long a path at this resolution; use fewer cells "
                "or a shorter tau"
            )
        self.ns = _odd_fast_len(int(np.ceil(span)))
        self.centre = centre
        # periodic q-grid of period ns*h, with alias zones q + 2 pi m / h
        qk = 2.0 * np.pi * np.fft.fftfreq(self.ns, h)
        zones = np.arange(-ZONES, ZONES + 1)
        Q = qk[:, None] + 2.0 * np.pi * zones[None, :] / h  # (ns, nzones)
        hat = h * np.sinc(Q * h / (2.0 * np.pi)) ** 2  # FT of the hat function of width 2h
        self._Q, self._hat, self._qk = Q, hat, qk
        # Q = 2 pi K / (ns h) with the consecutive integers K = k + m ns
        k = np.rint(np.fft.fftfreq(self.ns, 1.0 / self.ns)).astype(np.int64)
        self._K = k[:, None] + self.ns * zones[None, :]
        # sub-lattice elastic kernel rows covering every d + a needed
        m_lo = -self.reach * SUBCELLS + int(centre.min()) - self.ns // 2 - 1
        m_hi = self.reach * SUBCELLS + int(centre.max()) + self.ns // 2 + 1
        self._m_lo = m_lo
        # rows: y offsets; columns: sub-lattice x
        K_sub = love_hat_average_rows((m_lo, m_hi), self.ny, self.dx, mat.nu, SUBCELLS)
        self._K_sub = K_sub
        self._lf = sfft.next_fast_len(K_sub.shape[1] + self.ns, real=True)
        self._Kf = sfft.rfft(K_sub, n=self._lf, axis=1)
        self._trail_hat = self._trail_spectra()
        log.debug("trail: ns=%d, h=%g, sub-lattice %d points", self.ns, h, K_sub.shape[1])

    def _trail_spectra(self) -> NDArray[np.complex128]:
        """sum_j C_j mu_j^(Q) on the alias-zone q-grid, shape (nwt, ns, nzones)."""
        mat, mot = self.material, self.motion
        C = np.asarray(mat.C)
        Qf = self._Q.ravel()
        if isinstance(mot, Sliding):
            # mu^(q) = M(-q)
            M = sliding_symbol(-Qf, mot.v, np.asarray(mat.tau))  # (nterms, nq)
            spec = np.tensordot(C, M, axes=1)[None, :]
            spec = np.repeat(spec, self.wt.size, axis=0)
        else:
            Xi = mot.omega * np.asarray(mat.tau)
            self.harmonics_evaluated = int(np.sum(2 * harmonic_count(Qf * mot.xi0) + 1)) * Xi.size
            M = memory_symbol(-Qf * mot.xi0, self.wt, Xi)  # (nterms, nwt, nq)
            spec = np.tensordot(C, M, axes=1)
        return spec.reshape(self.wt.size, *self._Q.shape)

    def _hat_from_spectrum(self, spectrum: NDArray[np.complex128], i: int) -> FloatArray:
        """Hat weights on a_n = (centre + n - ns//2) h from mu^ on the alias-zone q-grid (ns, nzones)."""
        c = self.centre[i] * self.h
        # the measure centred on c: nu^(q) = exp(i q c) mu^(q); hat weights by one inverse FFT
        what = np.sum(spectrum * self._hat, axis=1) * np.exp(1j * self._qk * c)
        return np.fft.fftshift(sfft.ifft(what).real / self.h)

    def _deposit(self, a_g: FloatArray, W_g: FloatArray, i: int) -> FloatArray:
        """Exact hat weights of a discrete measure sum_g W_g delta(a - a_g) on the same sub-lattice."""
        f = a_g / self.h - (self.centre[i] - self.ns // 2)
        j = np.floor(f).astype(np.int64)
        frac = f - j
        if j.min() < 0 or j.max() + 1 >= self.ns:
            raise RuntimeError("internal: a near-trail piece lies outside the trail window")
        out = np.zeros(self.ns)
        np.add.at(out, j, W_g * (1.0 - frac))
        np.add.at(out, j + 1, W_g * frac)
        return out

    def trail_weights(self, i: int, pieces: list | None = None) -> FloatArray:
        """Hat-function weights sum_j C_j w_j,n of the trail at phase i, on a_n = (centre + n - ns//2) h.

        From the Bessel-series spectrum with ZONES alias zones; the near-trail pieces
        (if given) enter with their exact deposits instead, so that the zone
        truncation error of a concentrated (delta-like) piece does not remain.
        """
        W = self._hat_from_spectrum(self._trail_hat[i], i)
        for a_g, W_g, _ in pieces or ():
            spec = self._measure_spectrum(a_g, W_g)
            W += self._deposit(a_g, W_g, i) - self._hat_from_spectrum(spec, i)
        return W

    def _measure_spectrum(self, a_g: FloatArray, W_g: FloatArray) -> NDArray[np.complex128]:
        """mu^(Q) = sum_g W_g exp(-i Q a_g) on the alias-zone q-grid, shape (ns, nzones).

        Q = 2 pi K / (ns h) for the consecutive integers K = k + m ns (k the FFT
        frequency index, m the zone). With K = K0 + B b + r the exponential
        factorises, exp(-i Q a) = u^K0 (u^B)^b u^r (u = exp(-2 pi i a / (ns h))):
        the sum is one complex matrix product of (b, g) by (g, r). u^K0, u and u^B
        are direct exponentials, their powers running products (``_powers``: about
        sqrt(5 ns) products each, relative error ~ sqrt(5 ns) 1e-16).
        """
        ns, K = self.ns, self._K
        K0, total = int(K.min()), int(K.max() - K.min() + 1)
        B = int(np.ceil(np.sqrt(total)))
        nb = -(-total // B)
        out = np.zeros(nb * B, dtype=complex)
        theta = -2.0 * np.pi / (ns * self.h)
        chunk = 4096
        for s in range(0, a_g.size, chunk):
            a, w = a_g[s : s + chunk], W_g[s : s + chunk]
            left = (w * np.exp(1j * theta * K0 * a))[:, None] * _powers(np.exp(1j * theta * B * a), nb)
            out += (left.T @ _powers(np.exp(1j * theta * a), B)).ravel()
        return out[K - K0]

    def _pieces(self, i: int) -> list:
        return near_trail(
            self.motion, self.material, self.wt[i], self.h, NEAR_CELLS * self.dx, self.reach * self.dx
        )

    def kernel(self, i: int) -> FloatArray:
        """Kernel K(theta_i) at offsets (ix, jy), ix in [-reach, reach], jy in [0, ny-1]."""
        if self._at_rest:
            return self._elastic / self.material.E0
        K = self._elastic / self.material.Einf
        if self.material.elastic:
            return K
        pieces = self._pieces(i)
        W = self.trail_weights(i, pieces)
        Wf = sfft.rfft(W, n=self._lf)
        r = sfft.irfft(np.conj(Wf)[None, :] * self._Kf, n=self._lf, axis=1)
        s0 = int(self.centre[i]) - self.ns // 2 - self._m_lo
        cols = np.arange(-self.reach, self.reach + 1) * SUBCELLS + s0
        K = K + r[:, cols].T
        self._correct_near(K, pieces)
        return K

    def _patch_exact(self, ix: NDArray[np.int64], py: int, a_g: FloatArray, W_g: FloatArray) -> FloatArray:
        """sum_g W_g K(ix dx + a_g, iy dx) for iy = 0..py (unit modulus), shape (ix.size, py + 1).

        K is the x-averaged cell coefficient (``cell_influence``): a second
        difference along x (points ix dx, spacing dx) and a first difference
        along y (the cell edges (iy -+ 1/2) dx) of the second corner function G.
        Neighbouring offsets share their points, so G is evaluated once per point
        and node, and the weighted sum over the nodes is taken before the
        differences; G comes shifted by X^2/2 ln|X| (``_corner_x_shifted``), which
        the difference in y removes. G is odd in Y, so the lowest edge, -dx/2, is
        the mirror of +dx/2: its shifted value is -H(dx/2) + sum_g W_g X^2 ln|X|.
        """
        dx = self.dx
        xp = np.arange(ix[0] - 1, ix[-1] + 2) * dx  # x points of the second differences
        ye = (np.arange(1, py + 2) - 0.5) * dx  # the cell edges above y = 0
        Xa = np.abs(xp[:, None] + a_g[None, :])  # (x points, nodes)
        H = _corner_x_shifted(Xa, W_g, ye)  # (edges, x points)
        lnX = np.log(np.where(Xa > 0.0, Xa, 1.0))  # X^2 ln|X| -> 0 at X = 0
        lowest = -H[0] + (Xa * Xa * lnX) @ W_g
        H = np.vstack([lowest, H]).T  # (x points, edges from -dx/2)
        D = H[2:] - 2.0 * H[1:-1] + H[:-2]
        return (1.0 - self.material.nu**2) / (np.pi * dx) * (D[:, 1:] - D[:, :-1])

    def _correct_near(self, K: FloatArray, pieces: list) -> None:
        """On patches of offsets, replace the hat quadrature of the near trail by exact quadrature."""
        for a_g, W_g, centre in pieces:
            if a_g.size == 0:
                continue
            ic = -int(np.rint(centre / self.dx))
            half = NEAR_CELLS + PATCH_CELLS
            ix = np.arange(max(-self.reach, ic - half), min(self.reach, ic + half) + 1)
            if ix.size == 0:
                continue
            py = min(self.ny - 1, PATCH_CELLS)
            exact = self._patch_exact(ix, py, a_g, W_g)
            K[ix + self.reach, : py + 1] += exact - self._patch_hat(ix, py, a_g, W_g)

    def _patch_hat(self, ix: NDArray[np.int64], py: int, a_g: FloatArray, W_g: FloatArray) -> FloatArray:
        """The hat quadrature (T31) of a near-trail piece on the patch, shape (ix.size, py + 1).

        The piece's exact hat weights on the sub-lattice (its deposit, sub-lattice points
        m_first ..) correlated with the hat-averaged coefficient rows: one window of the rows
        per offset.
        """
        f = a_g / self.h
        m0 = np.floor(f).astype(np.int64)
        frac = f - m0
        first = int(m0.min())
        dep = np.bincount(m0 - first, W_g * (1.0 - frac), minlength=int(m0.max()) - first + 2)
        dep[1:] += np.bincount(m0 - first, W_g * frac, minlength=dep.size - 1)
        start = ix * SUBCELLS + first - self._m_lo
        if start.min() < 0 or start.max() + dep.size > self._K_sub.shape[1]:
            raise RuntimeError("internal: near-trail patch outside the sub-lattice kernel")
        rows = np.lib.stride_tricks.sliding_window_view(self._K_sub[: py + 1], dep.size, axis=1)
        return (rows[:, start] @ dep).T
