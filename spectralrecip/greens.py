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
from .relaxation_form import LATTICE_SPAN, MEMORY_FORMS, RELAXATION_ZONES, RelaxationForm
from .trail import (  # noqa: F401  (re-exported: the trail in real space, §6.4)
    MEMORY_TOL,
    PhasePieces,
    _gauss,
    _memory_breaks,
    _panel_nodes,
    near_trail,
    trail_support,
)
from .trail_lattice import (  # noqa: F401  (re-exported: the trail's hat weights on the sub-lattice, §6.4)
    MAX_TRAIL_POINTS,
    ZONES,
    TrailLattice,
    _odd_fast_len,
    _powers,
)
from .tuning import SUBCELLS  # the default sub-lattice refinement of the trail, h = dx / SUBCELLS

log = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]

#: half-width (cells) of the near trail, integrated exactly in real space
NEAR_CELLS = 8
#: radius (cells) of the patch of offsets where the near trail is corrected
PATCH_CELLS = 12


# --------------------------------------------------------------------------- kernel assembly
class KernelAssembler(TrailLattice, RelaxationForm):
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
    form : {"creep", "relaxation"}
        The memory kernel's form (``[solver] memory_form``): the creep trail projected on the
        sub-lattice (§6.4), or the relaxation trail projected on the cells and inverted there
        (``relaxation_form``, §7.7), at the phases whose continuous symbol is positive and those
        in ``relax_at`` (the creep form at the others).
    relax_at : tuple of float
        Phases (rad, among ``wt``) built in the relaxation form even where their continuous symbol is
        not positive (``engine``: those the creep form left ``under_resolved``).

    Notes
    -----
    ``kernel(i)`` returns K at offsets (i_x dx, j_y dx) for i_x in [-reach, reach],
    j_y in [0, n[1] - 1] (the kernel is even in y), in units of length/pressure.
    ``harmonics_evaluated`` counts the Bessel terms evaluated (0 for an elastic
    material).
    """

    #: the memory kernel's form (``MEMORY_FORMS``; subclasses with their own set-up have the creep form)
    form: str = "creep"
    #: the near trail's pieces of the phases (``_pieces``), made on first use
    _near: PhasePieces | None = None

    def __init__(
        self,
        material: Material,
        motion: Motion,
        n: tuple[int, int],
        dx: float,
        wt: FloatArray,
        reach: int | None = None,
        subcells: int = SUBCELLS,
        form: str = "creep",
        relax_at: tuple[float, ...] = (),
    ) -> None:
        if form not in MEMORY_FORMS:
            raise ValueError(f"memory form must be one of {MEMORY_FORMS}, got {form!r}")
        self.form = form
        self.relax_at = tuple(float(w) for w in relax_at)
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
            self._setup_trail() if form == "creep" else self._setup_relaxation()

    def _pieces(self, i: int) -> list:
        """The near trail's pieces at phase i (``trail.near_trail``), taken a block of phases at a time."""
        if self._near is None:
            self._near = PhasePieces(
                self.motion, self.material, self.wt, self.h, NEAR_CELLS * self.dx, self.reach * self.dx
            )
        return self._near(i)

    def kernel(self, i: int) -> FloatArray:
        """Kernel K(theta_i) at offsets (ix, jy), ix in [-reach, reach], jy in [0, ny-1]."""
        if self._at_rest:
            return self._elastic / self.material.E0
        K = self._elastic / self.material.Einf
        if self.material.elastic:
            return K
        if self.form == "relaxation" and self.relaxation_phases[i]:
            return self._relaxation_kernel(i)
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
        near = self._K_sub_near[: py + 1]
        # the windows of length dep.size along x: ``sliding_window_view``'s view, without its checks
        rows = np.lib.stride_tricks.as_strided(
            near,
            shape=(near.shape[0], near.shape[1] - dep.size + 1, dep.size),
            strides=(near.strides[0], near.strides[1], near.strides[1]),
            writeable=False,
        )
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
    form: str = "creep",
    relax_at: tuple[float, ...] = (),
) -> KernelSet:
    """The kernel set of these arguments (``KernelAssembler``), shared within the process."""
    wt = np.atleast_1d(np.asarray(wt, dtype=float))
    key = (
        material,
        motion,
        tuple(n),
        float(dx),
        wt.tobytes(),
        reach,
        subcells,
        form,
        tuple(float(w) for w in relax_at),
        ZONES,
        _trail.MEMORY_TOL,
        RELAXATION_ZONES,
        LATTICE_SPAN,
    )
    if key in _KERNEL_SETS:
        found = _KERNEL_SETS.pop(key)  # most recently used last
        _KERNEL_SETS[key] = found
        found.reused = True
        return found
    t0 = time.perf_counter()
    made = KernelSet(
        KernelAssembler(
            material, motion, n, dx, wt, reach=reach, subcells=subcells, form=form, relax_at=relax_at
        ),
        0.0,
    )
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
