"""Elastic influence coefficients of uniform-pressure cells (docs/theory.md §6.2, §6.4, §6.6).

Love's rectangle solution (Johnson 1985, eq. 3.25) on an isolated half-space, its average along
x over the target cell (Galerkin in x, collocation in y) and that average against the
sub-lattice hat function, all for unit modulus (multiply by a compliance 1/E). Used by
``greens.KernelAssembler``; re-exported there.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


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
