"""The memory trail's hat weights on a sub-lattice, from its Bessel-series spectrum (docs/theory.md §6.4).

``TrailLattice`` is the part of ``greens.KernelAssembler`` that turns the memory symbol sum_j C_j M_j
(``bessel``) into the hat-function weights of the trail on the sub-lattice h = dx / subcells: the
periodic q-grid with ``ZONES`` alias zones on each side, one inverse FFT per phase, and the exact
deposits of the near-trail pieces that replace their zone-truncated spectra. The assembler supplies
``material``, ``motion``, ``wt``, ``dx``, ``subcells``, ``reach``, ``ny`` and ``solid``.
"""

from __future__ import annotations

import logging

import numpy as np
import scipy.fft as sfft
from numpy.typing import NDArray

from .bessel import harmonic_count, memory_symbol, sliding_symbol
from .motion import Sliding
from .trail import trail_support

log = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]

#: alias zones summed on each side when turning M_j into trail weights
ZONES = 2
#: largest trail, in sub-cells, that the assembly accepts (memory bound)
MAX_TRAIL_POINTS = 2**20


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


class TrailLattice:
    """The trail's hat weights on the sub-lattice (mixin of ``greens.KernelAssembler``)."""

    # -- elastic scenes need none of what follows
    def _setup_trail(self) -> None:
        mat, mot = self.material, self.motion
        h = self.dx / self.subcells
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
        m_lo = -self.reach * self.subcells + int(centre.min()) - self.ns // 2 - 1
        m_hi = self.reach * self.subcells + int(centre.max()) + self.ns // 2 + 1
        self._m_lo = m_lo
        # rows: y offsets; columns: sub-lattice x
        K_sub = self.solid.hat_rows((m_lo, m_hi), self.ny, self.dx, self.subcells)
        self._K_sub = K_sub
        # the hat quadrature that the near-trail patches replace: that of the singular (half-space) part
        singular = self.solid.singular
        self._K_sub_near = (
            K_sub
            if singular is self.solid
            else singular.hat_rows((m_lo, m_hi), self.ny, self.dx, self.subcells)
        )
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
            # Q = 2 pi K / (ns h) for integers K: z on the step 2 pi xi0 / (ns h)
            dz = 2.0 * np.pi * mot.xi0 / (self.ns * self.h)
            M = memory_symbol(-Qf * mot.xi0, self.wt, Xi, dz)  # (nterms, nwt, nq)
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
        # one bincount in the order of two passes of np.add.at (left hats, then right): the same sums
        return np.bincount(
            np.concatenate([j, j + 1]), np.concatenate([W_g * (1.0 - frac), W_g * frac]), minlength=self.ns
        )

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
