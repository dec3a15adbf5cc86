"""The line contact: a cylinder on a half-plane in plane strain, solved in one dimension (docs/theory.md §13).

A scene whose indenter is a line (``[indenter] shape = "cylinder"``) needs no y: its grid is a row
of n cells along x, its kernels come from the Bessel-series memory symbol in q_x only (the same
``bessel.memory_symbol``, the same trail of ``greens.KernelAssembler``) with the plane-strain cell
coefficients of ``plane_strain.PlaneStrain`` (or, on a layer, ``plane_strain_layer.PlaneStrainLayer``,
§13.6), and its products are 1D padded FFTs. The fields are
(wt, x); the load ``Fn`` and the forces are per unit length of the cylinder.

The pieces are the 2D method's, in one dimension: ``LineKernelAssembler`` (the kernel K(theta) on
the offsets of one row), ``LineConvolver`` (the linear 1D convolution) and ``LineOperator`` (what
``solver.solve_phase`` needs: the product, the bounding-box products, the dense block). The arrays
the solver sees have shape (n, 1), so that its checks run unchanged. ``LineSurface`` gives them to
the time-parametric loop of ``engine`` and to the periodic method's phases (``surface.Surface``,
``coupled.Phases``); the exact march runs on a line's lab row (``line_march.LineLab``).
"""

from __future__ import annotations

import logging
import math
import time

import numpy as np
import scipy.fft as sfft
from numpy.typing import NDArray

from .contact_operator import cell_height, solve_scene_phase
from .frame import IndenterFrame
from .greens import SUBCELLS, KernelAssembler, KernelSet
from .material import Material
from .motion import Motion, Sliding
from .plane_strain import PlaneStrain
from .plane_strain_layer import PlaneStrainLayer
from .scene import Scene
from .solver import Factors, PhaseSolution
from .trail import MEMORY_TOL, PhasePieces

log = logging.getLogger(__name__)

#: phases whose whole trails are computed together (``trail.PhasePieces``; its note on the block size)
WHOLE_CHUNK = 4

FloatArray = NDArray[np.float64]
#: the solids of a line contact: the half-plane, or a layer on a rigid base
LineSolid = PlaneStrain | PlaneStrainLayer


def line_solid(scene: Scene) -> LineSolid:
    """The scene's plane-strain solid: the half-plane, Poisson ratio of the material and reference length
    the cylinder's R (§13.3), or a layer on a rigid base when ``[material] thickness`` is given (§13.6)."""
    m = scene.material
    if m.thickness is None:
        return PlaneStrain(m.nu, reference=scene.indenter.R)
    return PlaneStrainLayer(m.nu, m.thickness, m.base)


class LineKernelAssembler(KernelAssembler):
    """Indenter-frame compliance kernels K(theta) of a line contact, on the x offsets of one row.

    The assembly of ``greens.KernelAssembler`` (the memory symbol M_j(q_x xi0, theta), the trail on
    a sub-lattice, the near trail integrated exactly) with the plane-strain coefficients of
    ``solid`` and a single row y = 0. ``kernel(i)`` has shape (2 n - 1, 1), length per unit pressure.

    Parameters
    ----------
    material, motion :
        The scene's material and motion.
    solid : PlaneStrain or PlaneStrainLayer
        The plane-strain solid (``line_solid``).
    n : int
        Cells of the row (odd, centred on the indenter).
    dx : float
        Cell size, length units.
    wt : array of float
        The phases to assemble, rad.
    trail : {"real", "bessel"}
        How the trail's hat weights are obtained: "real" (default), by Gauss quadrature along the
        path in real space, panels broken at every sub-lattice crossing, i.e. the hereditary form
        (docs/theory.md §3.4, (T16)) deposited exactly on the hats (§13.2); "bessel", from the
        Bessel series M_j(q_x xi0, theta) on the alias-zone q-grid, as in 2D (§6.4, (T30)). The two
        are the same kernel (``tests/test_line.py`` compares them); in 1D the real-space route is
        the cheaper by far (no harmonics: ``harmonics_evaluated`` stays 0).
    """

    def __init__(
        self,
        material: Material,
        motion: Motion,
        solid: LineSolid,
        n: int,
        dx: float,
        wt: FloatArray,
        trail: str = "real",
        subcells: int = SUBCELLS,
    ) -> None:
        if trail not in ("real", "bessel"):
            raise ValueError(f"trail must be 'real' or 'bessel', got {trail!r}")
        self.trail = trail
        self._whole: PhasePieces | None = None
        self.material, self.motion, self.solid = material, motion, solid
        self.nx, self.ny = int(n), 1
        self.dx = float(dx)
        self.wt = np.atleast_1d(np.asarray(wt, dtype=float))
        self.reach = self.nx - 1
        self.harmonics_evaluated = 0
        # a thin layer refines the trail's sub-lattice (``trail_subcells``); the half-plane keeps it
        self.subcells = solid.trail_subcells(self.dx, int(subcells))
        ix = np.arange(-self.reach, self.reach + 1) * self.dx
        self._elastic = solid.cell_x(ix, 0.0, self.dx, self.dx)[:, None]
        self._at_rest = isinstance(motion, Sliding) and motion.v == 0.0
        self.symmetric = material.elastic or self._at_rest
        if not self.symmetric:
            self._setup_trail()

    def _trail_spectra(self) -> NDArray[np.complex128] | None:
        """The Bessel-series spectrum (``trail = "bessel"``), or None: the real-space route needs none."""
        return super()._trail_spectra() if self.trail == "bessel" else None

    def _whole_trail(self, i: int) -> tuple[FloatArray, FloatArray]:
        """Gauss nodes a_g and weights W_g (C_j included) of the whole trail at phase i, kept for the
        phase: ``trail.near_trail`` with a reach that holds all of it (one piece, panels broken at
        every sub-lattice crossing, so that each hat is smooth on every panel), a block of phases at a
        time (``trail.PhasePieces``)."""
        if self._whole is None:
            mot = self.motion
            if isinstance(mot, Sliding):
                whole = mot.v * max(self.material.tau) * np.log(1.0 / MEMORY_TOL) + self.h
            else:
                whole = 2.0 * mot.xi0 + self.h
            self._whole = PhasePieces(mot, self.material, self.wt, self.h, whole, whole, chunk=WHOLE_CHUNK)
        pieces = self._whole(i)
        return np.concatenate([p[0] for p in pieces]), np.concatenate([p[1] for p in pieces])

    def trail_weights(self, i: int, pieces: list | None = None) -> FloatArray:
        """Hat weights of the trail at phase i on the sub-lattice (``KernelAssembler.trail_weights``);
        ``trail = "real"``: the exact deposit of the whole trail's Gauss nodes (``_whole_trail``)."""
        if self.trail == "bessel":
            return super().trail_weights(i, pieces)
        return self._deposit(*self._whole_trail(i), i)

    def _patch_exact(self, ix: NDArray[np.int64], py: int, a_g: FloatArray, W_g: FloatArray) -> FloatArray:
        """sum_g W_g cell_x(ix dx + a_g) of the singular part (the near trail, exact: the closed form (T63)),
        shape (ix.size, 1); a layer's smooth difference is left to the hat quadrature (§13.6)."""
        return self.solid.singular.weighted_cell_x(ix, self.dx, a_g, W_g)[:, None]


class LineConvolver:
    """u = K * p on a row of n cells, by real FFTs on a zero-padded row (linear convolution).

    The kernel is given at the offsets -(n-1) .. n-1, shape (2n - 1, 1) (or (2n - 1,)); the
    pressure and the result have shape (m, 1), m <= n (a shorter row: its first m cells).
    Conventions as ``convolution.Convolver`` (unnormalised forward FFT, 1/N on the inverse). The
    FFTs are numpy's: on rows this short its calls cost less than scipy's (8.3 us against 11.2 us
    for a product on 49 cells), with the same pocketfft and the same numbers (bit for bit).
    """

    def __init__(self, n: int) -> None:
        self.n = int(n)
        self.padded = sfft.next_fast_len(2 * self.n - 1, real=True)
        self.kernel_hat: NDArray[np.complex128] | None = None
        self.calls = 0

    def set_kernel(self, kernel: FloatArray) -> None:
        """Take the kernel at the offsets -(n-1) .. n-1 (zero offset in the middle)."""
        k = np.asarray(kernel, dtype=float).reshape(-1)
        if k.size != 2 * self.n - 1:
            raise ValueError(f"kernel must have {2 * self.n - 1} offsets, got {k.size}")
        wrapped = np.zeros(self.padded)  # offsets 0 .. n-1 first, -(n-1) .. -1 at the end
        wrapped[: self.n] = k[self.n - 1 :]
        wrapped[self.padded - (self.n - 1) :] = k[: self.n - 1]
        self.kernel_hat = np.fft.rfft(wrapped)

    def __call__(self, p: FloatArray) -> FloatArray:
        """u_i = sum_j K(x_i - x_j) p_j on the row, shape (m, 1)."""
        if self.kernel_hat is None:
            raise RuntimeError("LineConvolver: set_kernel() first")
        self.calls += 1
        m = p.shape[0]
        u = np.fft.irfft(np.fft.rfft(p[:, 0], n=self.padded) * self.kernel_hat, n=self.padded)
        return u[:m, None]


class LineOperator:
    """The compliance of one phase on a row of n cells: product, bounding-box products, dense block."""

    def __init__(self, n: int, dx: float) -> None:
        self.n, self.dx = int(n), float(dx)
        #: a cell of the row per unit length of the cylinder, length
        self.dA = self.dx
        self.conv = LineConvolver(self.n)
        self.K: FloatArray | None = None
        self.symmetric = False
        self._boxes: dict[int, LineConvolver] = {}

    def set_kernel(self, K: FloatArray, reach: int, symmetric: bool) -> None:
        """Use the kernel K (offsets -(n-1) .. n-1, ``LineKernelAssembler.kernel``; ``reach`` = n - 1,
        the row has no track profile) for the next solves."""
        self.set_full_kernel(K, symmetric)

    def full(self, K: FloatArray, reach: int) -> FloatArray:
        """The kernel on all the row's offsets: ``LineKernelAssembler.kernel`` itself, shape (2n - 1, 1)."""
        return np.asarray(K, dtype=float).reshape(-1, 1)

    def set_full_kernel(self, K: FloatArray, symmetric: bool) -> None:
        """Use the kernel on the row's offsets -(n-1) .. n-1 for the next products and solves."""
        self.K = np.asarray(K, dtype=float).reshape(-1)
        self.conv.set_kernel(self.K)
        self.symmetric = symmetric
        self._boxes.clear()

    @staticmethod
    def pressure_scale(scene: Scene) -> float:
        """The solver's pressure scale: the Hertz line contact's peak p0 = 2 Fn / (pi b) (eq. (T61))."""
        return 2.0 * scene.Fn / (math.pi * scene.a0)

    def scaled_load(self, Fn: float, pressure_scale: float) -> float:
        """The load per unit length in units of the pressure scale times a cell, Fn / (p_s dx)."""
        return Fn / (pressure_scale * self.dx)

    def restrict(self, shape: tuple[int, int]) -> LineConvolver:
        """The same product on the first ``shape[0]`` cells (a contact set's bounding box)."""
        m = min(self.n, -(-shape[0] // 8) * 8)
        if m not in self._boxes:
            conv = LineConvolver(m)
            c = self.n - 1
            conv.set_kernel(self.K[c - m + 1 : c + m])
            self._boxes[m] = conv
        return self._boxes[m]

    def block(self, active: NDArray[np.bool_]) -> FloatArray:
        """Dense K_II on the contact cells: K(x_i - x_j) gathered from the offsets."""
        i = np.flatnonzero(active[:, 0])
        return self.K[i[:, None] - i[None, :] + (self.n - 1)]

    def solve(
        self,
        scene: Scene,
        h: FloatArray,
        start: tuple[FloatArray | None, float | None],
        tolerance: float,
        factors: Factors | None = None,
    ) -> PhaseSolution:
        """The contact problem of ``scene`` per unit length (load Fn, cell length dx, pressure scale
        p0 = 2 Fn / (pi b), eq. (T61)) on the heights h (n, 1), from ``start`` = (pressure, penetration);
        ``factors``: LU factors kept between solves with the same kernel (the periodic sweeps)."""
        return solve_scene_phase(
            scene,
            self.conv,
            h,
            self.dx,
            start,
            tolerance,
            pressure_scale=self.pressure_scale(scene),
            block=self.block,
            restrict=self.restrict,
            symmetric=self.symmetric,
            factors=factors,
        )


def line_frame(scene: Scene) -> IndenterFrame:
    """The row of cells of a line scene ([grid] with a0 the Hertz half-width b): heights averaged over
    each cell along x (eq. (T34)) and slopes, shape (n, 1); forces per unit length."""
    n, dx = scene.grid.resolve(scene.a0)
    x = (np.arange(n) - (n - 1) // 2) * dx
    X, Y = x[:, None], np.zeros((n, 1))
    ind = scene.stroke_indenter
    return IndenterFrame(
        n, dx, x, cell_height(ind, X, Y, dx), ind.slope_x(X, Y), ind.slope_y(X, Y), width=1.0
    )


class LineSurface:
    """The row of cells of a line scene for the time-parametric loop (``surface.Surface``; ``engine``):
    its frame, the plane-strain kernels, the 1D operator, and the solver's Hertz-like first start."""

    #: a line contact's fields have no y: (wt, x)
    y = None
    #: a single row of cells
    rows = 1

    def __init__(self, scene: Scene, backend: str = "pyfftw") -> None:
        self.scene, self.backend = scene, backend
        self.frame = line_frame(scene)
        self.solid = line_solid(scene)

    def kernels(self, wt: FloatArray, reach: int) -> KernelSet:
        """The kernels at the phases ``wt`` on the row's offsets (``reach`` = n - 1)."""
        t0 = time.perf_counter()
        f, scene = self.frame, self.scene
        assembler = LineKernelAssembler(
            scene.material, scene.motion, self.solid, f.n, f.dx, wt, subcells=scene.solver.subcells
        )
        return KernelSet(assembler, time.perf_counter() - t0)

    def operator(self) -> LineOperator:
        return LineOperator(self.frame.n, self.frame.dx)

    def initial(self, scene: Scene, wt: float) -> tuple[None, None, list]:
        """No nested start on a row: the solver's Hertz-like start from the profile."""
        return None, None, []

    def attrs(self) -> dict[str, float | int | str]:
        return {
            "initial": "hertz (line contact)",
            **line_attrs(self.solid),
            "line_trail": "real space: the trail's hat weights by quadrature along the path (docs/theory.md §13.2)",
        }


def line_attrs(solid: LineSolid) -> dict[str, float | int | str]:
    """The attrs every method's Dataset of a line contact carries: the geometry, the units of the
    forces, the solid and the reference depth of the penetration (docs/theory.md §13.3)."""
    return {
        "geometry": "line",
        "line_contact": "plane strain: Fn, Ft per unit length of the cylinder; a0 is the Hertz half-width b",
        "elastic_solid": solid.describe(),
        **solid.penetration_attrs(),  # a reference depth on a half-plane, absolute on a layer
    }
