"""The history of the periodic method: the creep memory of the other phases (docs/theory.md §11.1, §11.2).

The weights W_nm (eqs. (T46)-(T48)) deposit each source phase's hat on a padded lattice along the
trail, and ``History`` applies the coupling on the shape differences P_m - P_n in wavenumber space.
"""

from __future__ import annotations

import logging
import math

import numpy as np
import scipy.fft as sfft
from numpy.typing import NDArray

from . import greens
from .elastic import HalfSpace
from .trail import term_breaks

log = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]


#: largest move of the trail coordinate per quadrature panel, in cells (Gauss order ``GAUSS_ORDER``)
PANEL_CELLS = 0.25


#: Gauss-Legendre points per panel of the history quadrature
GAUSS_ORDER = 4


# --------------------------------------------------------------------------- history weights
def _history_nodes(
    material, motion, nphases: int, dx: float, offset: float = 0.0
) -> tuple[FloatArray, FloatArray]:  # noqa: ANN001
    """Gauss nodes psi in (0, 2 pi) and weights w(psi) dpsi of the folded creep memory (eq. (T47)).

    Panels break at the hat nodes psi = (k + offset) 2 pi / N (where the hats are kinked: a target
    ``offset`` of a phase interval past a lattice phase, 0 for a lattice phase) and at
    the memory's geometric breakpoints, and are at most ``PANEL_CELLS`` cells of motion,
    a quarter of the longest Xi and one phase interval long, and a quarter of each shorter term's
    Xi where that term lives (``trail.term_breaks``); memory older than
    Xi_max ln(1/MEMORY_TOL) is dropped, as in ``greens``. Weights include C_j.
    """
    C = np.asarray(material.C)
    Xi = motion.omega * np.asarray(material.tau)
    dpsi = 2.0 * np.pi / nphases
    psi_mem = min(2.0 * np.pi, float(Xi.max()) * np.log(1.0 / greens.MEMORY_TOL))  # older: dropped
    longest = min(PANEL_CELLS * dx / motion.xi0, dpsi, 0.25 * float(Xi.max()))
    hats = (
        np.arange(nphases + 1) * dpsi
        if offset == 0.0
        else np.append(0.0, (np.arange(nphases) + offset) * dpsi)
    )
    breaks = np.concatenate(
        [
            hats[hats < psi_mem],
            [psi_mem],
            greens._memory_breaks(float(Xi.min()), psi_mem),
            term_breaks(Xi, longest, psi_mem, fraction=0.25),  # shorter terms: a quarter of their Xi
        ]
    )
    edges = np.unique(breaks)
    fine = [
        np.linspace(a, b, int(np.ceil((b - a) / longest)) + 1)
        for a, b in zip(edges[:-1], edges[1:], strict=True)
    ]
    t, w = np.polynomial.legendre.leggauss(GAUSS_ORDER)
    e = np.unique(np.concatenate(fine))
    mid, half = 0.5 * (e[1:] + e[:-1]), 0.5 * (e[1:] - e[:-1])
    psi = (mid[:, None] + half[:, None] * t).ravel()
    weight = (half[:, None] * w).ravel()
    memory = np.exp(-psi[:, None] / Xi[None, :]) / (Xi * -np.expm1(-2.0 * np.pi / Xi))[None, :]
    return psi, weight * (memory @ C)


def history_deposits(
    material,
    motion,
    wt0: float,
    nphases: int,
    targets: NDArray[np.int64],
    dx: float,
    length: int,  # noqa: ANN001
) -> FloatArray:
    """Trail pieces mu_nm deposited on the cell lattice: d[t, m, j mod length], 1/pressure (eq. (T49)).

    ``d[t, m, j]`` is the weight (compliance, 1/pressure: C_j included) that the past
    pressure of source phase m (hat phi_m) puts at trail offset a = j dx for target
    phase ``targets[t]``; phases theta_k = wt0 + 2 pi k / N. Each quadrature node's
    weight is split linearly between the two lattice points around a (the exact
    hat-function weights of a point mass: the lattice symbol is then the continuous
    one summed over all alias zones with the weights sinc^2(q dx / 2)), and
    between the two hats around theta_n - psi. Offsets wrap modulo ``length``.
    """
    psi, W = _history_nodes(material, motion, nphases, dx)
    out = np.zeros((targets.size, nphases * length))
    for t, n in enumerate(targets):
        _deposit(out[t], psi, W, motion, wt0, nphases, int(n), 0.0, dx, length)
    return out.reshape(targets.size, nphases, length)


def satellite_deposits(
    material,
    motion,
    wt0: float,
    nphases: int,
    theta: FloatArray,
    dx: float,
    length: int,  # noqa: ANN001
) -> FloatArray:
    """``history_deposits`` for target phases ``theta`` (rad) off the lattice wt0 + 2 pi k / N: the
    memory of the lattice's hats seen from a phase between two of them (docs/theory.md §11.5)."""
    dpsi = 2.0 * np.pi / nphases
    out = np.zeros((np.size(theta), nphases * length))
    for t, th in enumerate(np.atleast_1d(theta)):
        pos = float(np.mod(th - wt0, 2.0 * np.pi)) / dpsi
        n = int(np.floor(pos))
        frac = pos - n
        psi, W = _history_nodes(material, motion, nphases, dx, offset=frac)
        _deposit(out[t], psi, W, motion, wt0, nphases, n, frac, dx, length)
    return out.reshape(np.size(theta), nphases, length)


def _deposit(out, psi, W, motion, wt0, nphases, n, frac, dx, length) -> None:  # noqa: ANN001
    """Add to ``out`` (N * length) the deposits of the nodes (psi, W) for the target phase
    wt0 + (n + frac) 2 pi / N: hat weights between the two lattice phases around the target's
    theta - psi, lattice weights between the two cells around its trail offset."""
    dpsi = 2.0 * np.pi / nphases
    back = psi - frac * dpsi if frac else psi  # the angle back from lattice phase n (< 0: after it)
    k = np.floor(back / dpsi).astype(np.int64)
    f = back / dpsi - k
    theta = wt0 + (n + frac) * dpsi if frac else wt0 + n * dpsi
    s = motion.xi0 * (np.sin(theta) - np.sin(theta - psi)) / dx
    j = np.floor(s).astype(np.int64)
    fr = s - j
    m1, m2 = np.mod(n - k, nphases), np.mod(n - k - 1, nphases)
    for m, wm in ((m1, 1.0 - f), (m2, f)):
        for jj, wj in ((j, 1.0 - fr), (j + 1, fr)):
            out += np.bincount(m * length + np.mod(jj, length), W * wm * wj, minlength=out.size)


def _circular_offsets(size: int) -> NDArray[np.int64]:
    """Offsets 0, 1, ..., then negative ones: index i stands for i (i < size/2) or i - size."""
    i = np.arange(size)
    return np.where(i < (size + 1) // 2, i, i - size)


class History:
    """The history term sum_m T_nm * (P_m - P_n) of eq. (T48), in wavenumber space on a padded lattice.

    Parameters
    ----------
    deposits : array (T, N, L)
        ``history_deposits`` for the target phases ``targets`` on a circular lattice of L cells along x.
    targets : array of int (T,)
        The target phases (indices among the N).
    n : int
        Cells of the (centred) contact domain along x (and along y, unless ``ny`` is given).
    dx : float
        Cell size, length.
    nu : float or solid
        The elastic solid of unit modulus (``Material.solid``; a line contact's
        ``plane_strain.PlaneStrain``), or a Poisson ratio for the half-space.
    ly : int
        Circular lattice cells along y (>= 2 ny - 1).
    source : array of int (N,), optional
        ``phases.mirror_sources``: -1 for a solved phase, else the solved phase whose x-mirror
        it is (default: every phase solved). Only the solved phases' pressures are then
        needed: a mirror's transform is exp(-i q_x (n - 1) dx) P^(-q_x) of its source's.
    ny : int, optional
        Cells of the domain along y (default n; 1 for a line contact's row, docs/theory.md §13,
        whose lattice then has ly = 1: the products are 1D along x).

    Notes
    -----
    The product is a linear convolution as long as L >= 2 (n - 1) + (widest trail
    offset range) + 1 and ly >= 2 n - 1 (no wrap-around of any offset in use).
    The elastic part is the solid's x-averaged cell coefficient (``HalfSpace.cell_x``)
    for unit modulus; the deposits carry the compliances C_j. Result in length
    units per unit pressure times pressure: a displacement.
    """

    def __init__(
        self,
        deposits: FloatArray,
        targets: NDArray[np.int64],
        n: int,
        dx: float,
        nu: float | HalfSpace,
        ly: int,
        source: NDArray[np.int64] | None = None,
        ny: int | None = None,
    ) -> None:
        T, N, L = deposits.shape
        self.n, self.L, self.ly, self.dx = n, L, ly, dx
        self.ny = n if ny is None else int(ny)
        self._deposits = deposits
        self._targets = np.asarray(targets)
        source = np.full(N, -1) if source is None else np.asarray(source)
        solved = np.flatnonzero(source < 0)
        self.column = {int(i): c for c, i in enumerate(solved)}  # phase -> column of P_hat
        X = _circular_offsets(L)[:, None] * dx
        Y = _circular_offsets(ly)[None, :] * dx
        self.solid = solid = HalfSpace(float(nu)) if isinstance(nu, int | float) else nu
        self._Khat = sfft.rfft2(solid.cell_x(X, Y, dx, dx))
        k = np.arange(L)
        self._flip = np.mod(-k, L)  # q_x -> -q_x
        self._flip_phase = np.exp(-2j * np.pi * k * (n - 1) / L)
        # correlation along x: the source is shifted by -a (docs/theory.md §11, eq. (T49))
        D = np.conj(sfft.fft(deposits, axis=-1))  # (T, N, L)
        for t, own in enumerate(targets):
            if own >= 0:  # a lattice phase's own hat: implicit (``self_kernel``); a satellite has none
                D[t, own] = 0.0
        self._S = D.sum(axis=1)
        # (target, q_x, row, solved source): row 0 the solved phases at q_x, row 1 their
        # mirrors, evaluated at -q_x and flipped back after the product
        coef = np.zeros((T, L, 2, solved.size), complex)
        for c, i in enumerate(solved):
            coef[:, :, 0, c] = D[:, i]
            for j in np.flatnonzero(source == i):
                coef[:, :, 1, c] += (D[:, j] * self._flip_phase)[:, self._flip]
        self._mirrors = bool(np.any(source >= 0))
        self._coef = coef if self._mirrors else np.ascontiguousarray(coef[:, :, :1])

    def transform(self, p: FloatArray) -> ComplexArray:
        """rfft2 of a domain field zero-padded on the lattice, shape (L, ly // 2 + 1)."""
        return sfft.rfft2(p, s=(self.L, self.ly))

    def mirrored(self, p_hat: ComplexArray) -> ComplexArray:
        """``transform`` of the x-mirror p[::-1] from that of p: exp(-i q_x (n - 1) dx) p^(-q_x)."""
        return self._flip_phase[:, None] * p_hat[self._flip]

    def correction(self, t: int, P_hat: ComplexArray) -> FloatArray:
        """sum_{m != n} T_nm * P_m on the domain for target row t (phase n; eq. (T50)), length units.

        ``P_hat`` holds ``transform`` of the solved phases' pressures, laid out
        (L, solved, ly // 2 + 1) in the order of ``source``'s solved phases. With
        ``self_kernel``, K_n * P_n - self_kernel * P_n + this is eq. (T48).
        """
        r = np.matmul(self._coef[t], P_hat)
        acc = r[:, 0] + r[self._flip, 1] if self._mirrors else r[:, 0]
        return sfft.irfft2(self._Khat * acc, s=(self.L, self.ly))[: self.n, : self.ny]

    def self_kernel(self, t: int) -> FloatArray:
        """sum_{m != n} T_nm as a kernel on the offsets |i| <= n - 1, |j| <= ny - 1, shape (2n - 1, 2ny - 1).

        K_n minus this is the phase's own response, the instant one and that of the hat
        phi_n's intervals (docs/theory.md §11.3): the implicit part of a sweep.
        """
        k = sfft.irfft2(self._Khat * self._S[t][:, None], s=(self.L, self.ly))
        off = np.arange(-(self.n - 1), self.n)
        off_y = np.arange(-(self.ny - 1), self.ny)
        return k[np.ix_(np.mod(off, self.L), np.mod(off_y, self.ly))]

    def own_kernel(self, t: int) -> FloatArray:
        """T_nn, the lattice deposit of target row t's own hat through the elastic cell coefficients, as a
        kernel on the offsets of ``self_kernel`` (t = -1: the elastic coefficients alone, unit modulus;
        docs/theory.md §11.7, eq. (T91)), length per pressure."""
        own = -1 if t < 0 else int(self._targets[t])
        if t < 0:
            khat = np.ones(self.L)
        elif own < 0:  # a satellite has no hat of its own
            khat = np.zeros(self.L)
        else:
            khat = np.conj(sfft.fft(self._deposits[t, own]))
        k = sfft.irfft2(self._Khat * khat[:, None], s=(self.L, self.ly))
        off = np.arange(-(self.n - 1), self.n)
        off_y = np.arange(-(self.ny - 1), self.ny)
        return k[np.ix_(np.mod(off, self.L), np.mod(off_y, self.ly))]

    def track_rows(self, P: FloatArray, kmax: int) -> FloatArray:
        """The elastic displacement along y = 0 of every phase's pressure (``P``: all N phases,
        mirrors included, shape (N, n, n)), at the offsets i dx from the domain's centre that
        ``track`` reads (|i| <= kmax + L // 2 + 1), through the x-averaged cell coefficient, length."""
        n, ic = self.n, (self.n - 1) // 2
        R = kmax + self.L // 2 + 1
        off = np.arange(-(R + ic), R + ic + 1)
        Y = (ic - np.arange(n))[None, :] * self.dx
        rows = self.solid.cell_x(off[:, None] * self.dx, Y, self.dx, self.dx)
        size = sfft.next_fast_len(off.size + n - 1, real=True)
        e = sfft.irfft(
            (sfft.rfft(rows, size, axis=0)[None] * sfft.rfft(P, size, axis=1)).sum(axis=-1), size, axis=1
        )
        # the full convolution's index of x = i dx is i + R + 2 ic
        return e[:, 2 * ic : 2 * ic + 2 * R + 1]

    def track(self, t: int, E: FloatArray, kmax: int, e_target: FloatArray) -> FloatArray:
        """sum_{m != n} T_nm * (P_m - P_n) along y = 0 at the offsets k dx, |k| <= kmax, from the
        domain's centre: the history part of the track profile of target row t (eq. (T48)), length.

        ``E`` is ``track_rows`` of the phases' pressures (for the same kmax), ``e_target`` that of
        the target's own pressure (its row of E for a lattice phase). Evaluated along the one row by
        1D products with the same deposits as ``correction``: u[k] = sum_m sum_j d_nm[j] (e_m -
        e_n)[k + j], on a circular line long enough that nothing wraps (the own hat's term is 0).
        """
        L = self.L
        R = kmax + L // 2 + 1
        dE = E - e_target
        Lt = sfft.next_fast_len(dE.shape[1] + L, real=True)
        d = np.zeros((E.shape[0], Lt))
        d[:, np.mod(_circular_offsets(L), Lt)] = self._deposits[t]
        u = sfft.irfft((np.conj(sfft.rfft(d, axis=1)) * sfft.rfft(dE, Lt, axis=1)).sum(axis=0), Lt)
        return u[np.arange(-kmax, kmax + 1) + R]


def lattice_length(n: int, xi0: float, dx: float) -> int:
    """Circular lattice cells along x for ``History``: >= 2 (n - 1) + 2 (2 xi0 / dx + 2) + 1, FFT-friendly."""
    jmax = int(math.ceil(2.0 * xi0 / dx)) + 2
    return sfft.next_fast_len(2 * (n - 1) + 2 * jmax + 1)
