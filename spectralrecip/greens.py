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
   trail on a sub-lattice h = dx / ``subcells`` follow by one inverse FFT.
3. The elastic part K_el is the exact influence coefficient of a uniform-pressure
   cell (Love's rectangle solution) on an isolated half-space: no periodic images
   of its 1/r tail. The memory kernel is the correlation of the trail weights
   with K_el sampled on the sub-lattice, done by FFT along x.

The result is the kernel K(theta) on the lattice offsets of the contact domain,
for a linear (padded) convolution in ``convolution.py``. The pieces live in
``bessel`` (step 1), ``influence`` (the cell coefficients of step 3) and ``trail``
(the trail's support and its near pieces); their names are re-exported here.

References
----------
C. Putignano, G. Carbone, D. Dini, Theory of reciprocating contact for
viscoelastic solids, Phys. Rev. E 93, 043003 (2016), doi:10.1103/PhysRevE.93.043003.
K. L. Johnson, Contact Mechanics (1985), eq. 3.25 (uniform pressure on a rectangle).
"""

from __future__ import annotations

import logging
import time

import numpy as np
import scipy.fft as sfft
from numpy.typing import NDArray

from . import trail as _trail
from .bessel import (  # noqa: F401  (re-exported: the Bessel series, docs/theory.md §6.5)
    harmonic_count,
    memory_symbol,
    sliding_symbol,
    symbol_lower_bound,
)
from .influence import (  # noqa: F401  (re-exported: the elastic coefficients, §6.2)
    _corner_x,
    _corner_x_shifted,
    _legendre,
    cell_influence,
    love_hat_average,
    love_hat_average_rows,
    love_influence,
)
from .material import Material
from .motion import Motion, Sliding
from .trail import (  # noqa: F401  (re-exported: the trail in real space, §6.4)
    MEMORY_TOL,
    _gauss,
    _memory_breaks,
    _panel_nodes,
    near_trail,
    trail_support,
)
from .tuning import SUBCELLS  # the default sub-lattice refinement of the trail, h = dx / SUBCELLS

log = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]

#: alias zones summed on each side when turning M_j into trail weights
ZONES = 2
#: largest trail, in sub-cells, that the assembly accepts (memory bound)
MAX_TRAIL_POINTS = 2**20
#: half-width (cells) of the near trail, integrated exactly in real space
NEAR_CELLS = 8
#: radius (cells) of the patch of offsets where the near trail is corrected
PATCH_CELLS = 12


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
    subcells : int
        Sub-lattice refinement of the trail quadrature, h = dx / subcells (``[solver] subcells``,
        default ``tuning.SUBCELLS``; docs/theory.md §6.4).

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
        subcells: int = SUBCELLS,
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
        self.solid = material.solid
        #: sub-lattice refinement of the trail: ``subcells`` (``[solver] subcells``), or finer for a
        #: thin layer (``Layer.trail_subcells``: the sub-cell no longer than h/4)
        self.subcells = (
            subcells if self.solid.singular is self.solid else self.solid.trail_subcells(self.dx, subcells)
        )
        self._elastic = self.solid.cell_x(X, Y, self.dx, self.dx)
        # steady sliding at v = 0 is the relaxed elastic contact: no trail
        self._at_rest = isinstance(motion, Sliding) and motion.v == 0.0
        #: the kernel is the elastic one (symmetric positive definite): no memory trail
        self.symmetric = material.elastic or self._at_rest
        if not self.symmetric:
            self._setup_trail()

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
        cols = np.arange(-self.reach, self.reach + 1) * self.subcells + s0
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
        return (1.0 - self.solid.singular.nu**2) / (np.pi * dx) * (D[:, 1:] - D[:, :-1])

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
        start = ix * self.subcells + first - self._m_lo
        if start.min() < 0 or start.max() + dep.size > self._K_sub_near.shape[1]:
            raise RuntimeError("internal: near-trail patch outside the sub-lattice kernel")
        rows = np.lib.stride_tricks.sliding_window_view(self._K_sub_near[: py + 1], dep.size, axis=1)
        return (rows[:, start] @ dep).T


#: kernel sets kept per process (the error estimate's runs, a sweep worker's cases), and the most
#: memory they may take together (bytes); a set larger than that is not kept
KERNEL_CACHE_SETS = 6
KERNEL_CACHE_BYTES = 256 * 2**20


class KernelSet:
    """The kernels K(theta_i) of a ``KernelAssembler``, each computed once and kept.

    ``kernel_set`` returns the same set to every run of a process with the same material, motion,
    grid, phases, reach and kernel settings (``subcells``, ``ZONES``, ``MEMORY_TOL``): the coarse
    runs of an error estimate (time-parametric and periodic share theirs), or sweep cases that
    differ only in the load, the indenter or the solver's tolerances on a grid fixed by
    ``[grid] n, dx``. ``reused`` says whether this set was built by an earlier run.
    """

    def __init__(self, assembler: KernelAssembler, setup_time: float) -> None:
        self.assembler = assembler
        self.setup_time = setup_time
        self.symmetric = assembler.symmetric
        self.reused = False
        self._kernels: dict[int, FloatArray] = {}

    @property
    def harmonics_evaluated(self) -> int:
        return self.assembler.harmonics_evaluated

    def kernel(self, i: int) -> FloatArray:
        """K(theta_i) (``KernelAssembler.kernel``), computed on first use; do not modify it."""
        if i not in self._kernels:
            self._kernels[i] = self.assembler.kernel(i)
            self._kernels[i].flags.writeable = False
        return self._kernels[i]

    def nbytes(self) -> int:
        return sum(k.nbytes for k in self._kernels.values())


_KERNEL_SETS: dict[tuple, KernelSet] = {}


def kernel_set(
    material: Material,
    motion: Motion,
    n: tuple[int, int],
    dx: float,
    wt: FloatArray,
    reach: int | None = None,
    subcells: int = SUBCELLS,
) -> KernelSet:
    """The kernel set of these arguments (``KernelAssembler``), shared within the process."""
    wt = np.atleast_1d(np.asarray(wt, dtype=float))
    key = (material, motion, tuple(n), float(dx), wt.tobytes(), reach, subcells, ZONES, _trail.MEMORY_TOL)
    if key in _KERNEL_SETS:
        found = _KERNEL_SETS.pop(key)  # most recently used last
        _KERNEL_SETS[key] = found
        found.reused = True
        return found
    t0 = time.perf_counter()
    made = KernelSet(KernelAssembler(material, motion, n, dx, wt, reach=reach, subcells=subcells), 0.0)
    made.setup_time = time.perf_counter() - t0
    _KERNEL_SETS[key] = made
    while len(_KERNEL_SETS) > KERNEL_CACHE_SETS or (
        len(_KERNEL_SETS) > 1 and sum(s.nbytes() for s in _KERNEL_SETS.values()) > KERNEL_CACHE_BYTES
    ):
        _KERNEL_SETS.pop(next(iter(_KERNEL_SETS)))
    return made


def clear_kernel_sets() -> None:
    """Forget the kept kernel sets (a benchmark's cold runs; memory)."""
    _KERNEL_SETS.clear()
