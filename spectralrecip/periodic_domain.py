"""The time-parametric method on a periodic domain: a periodic surface, one period, no padding.

With ``[grid] periodic = true`` the surface (``rough.PeriodicMap``, ``rough.RoughSurface``) and the
load repeat with the lattice's periods Lx, Ly, and so does the solid's response. The compliance of
docs/theory.md §3.3 (eqs. (T14)-(T15)) is then sampled on the lattice's own wavenumbers
q = 2 pi k / L (§14.1, eq. (T71)) and applied by one circular convolution
(``convolution.PeriodicConvolver``): the memory trail wraps around the period, which is the
physics of a periodic surface (xi0 may exceed the period). The q = 0 mode of a half-space is left
out (§14.2): the mean displacement is the penetration's reference, and the load is the total
normal force Fn over one period (mean pressure Fn / (Lx Ly)). There is no domain edge, so no
``ContactEdgeError``; the contact checks are those of every phase solve (``solver.solve_phase``),
without the stripe test of smooth indenters.

Per phase the Dataset adds the real contact area fraction ``area_fraction`` and the number of
contact patches ``contact_clusters`` (eq. (T76)), NaN where a phase failed.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable

import numpy as np
import scipy.fft
import xarray as xr

from .bessel import harmonic_count, memory_symbol, sliding_symbol
from .contact_operator import solve_scene_phase
from .convolution import PeriodicConvolver
from .material import Material
from .motion import Motion, Reciprocating, Sliding
from .results import PhaseRecord, to_dataset
from .rough import PeriodicMap, clusters
from .scene import Scene
from .solver import PhaseSolution

log = logging.getLogger(__name__)
FloatArray = np.ndarray


def lattice_wavenumbers(shape: tuple[int, int], dx: float) -> tuple[FloatArray, FloatArray]:
    """(q_x, q_y) on the rfft2 half spectrum of an (nx, ny) lattice of cells dx: q = 2 pi k / (n dx),
    shapes (nx, 1) and (1, ny // 2 + 1), 1/length (eq. (T71))."""
    qx = 2.0 * np.pi * np.fft.fftfreq(shape[0], dx)
    qy = 2.0 * np.pi * np.fft.rfftfreq(shape[1], dx)
    return qx[:, None], qy[None, :]


class LatticeSymbol:
    """The compliance K^(q, theta_i) of each phase on the lattice's wavenumbers (docs/theory.md §14.1).

    K^(q, theta) = G1(|q|) [1/Einf + sum_j C_j M_j(q_x xi0, theta)] (eqs. (T14)-(T15)), G1 the elastic
    solid's unit-modulus symbol (``Material.solid.symbol``: a half-space or a layer), M_j the Bessel
    series (``bessel.memory_symbol``) for a reciprocating stroke and 1 / (1 - i q_x v tau_j) for steady
    sliding (eq. (T19)); for an elastic material 1/E0. The q = 0 term is G1(0) where that is finite
    (a layer on a rigid base), else 0 (a half-space: eq. (T73)).

    Parameters
    ----------
    material, motion :
        The scene's material and motion (a stroke along x).
    shape : (int, int)
        Lattice cells (nx, ny).
    dx : float
        Cell size, length.
    wt : array
        Phases omega t, rad.
    """

    def __init__(
        self, material: Material, motion: Motion, shape: tuple[int, int], dx: float, wt: FloatArray
    ) -> None:
        self.shape, self.dx = (int(shape[0]), int(shape[1])), float(dx)
        self.wt = np.atleast_1d(np.asarray(wt, dtype=float))
        qx, qy = lattice_wavenumbers(self.shape, self.dx)
        self.qx = qx
        q = np.hypot(qx, qy)
        with np.errstate(divide="ignore", invalid="ignore"):
            G1 = np.asarray(material.solid.symbol(q), dtype=float)
        G1[0, 0] = G1[0, 0] if np.isfinite(G1[0, 0]) else 0.0  # eq. (T73)
        self.G1 = G1
        self.harmonics_evaluated = 0
        at_rest = isinstance(motion, Sliding) and motion.v == 0.0
        #: the kernel is elastic (symmetric positive definite): no memory
        self.symmetric = material.elastic or at_rest
        C = np.asarray(material.C, dtype=float)
        if material.elastic:
            g = np.full((self.wt.size, self.shape[0]), 1.0 / material.Einf, dtype=complex)
        elif at_rest:
            g = np.full((self.wt.size, self.shape[0]), 1.0 / material.E0, dtype=complex)
        elif isinstance(motion, Sliding):
            M = sliding_symbol(qx.ravel(), motion.v, np.asarray(material.tau))  # (nterms, nx)
            g = np.repeat((1.0 / material.Einf + np.tensordot(C, M, axes=1))[None, :], self.wt.size, axis=0)
        elif isinstance(motion, Reciprocating):
            Xi = motion.omega * np.asarray(material.tau)
            dz = 2.0 * np.pi * motion.xi0 / (self.shape[0] * self.dx)  # z on the lattice: multiples of dz
            M = memory_symbol(qx.ravel() * motion.xi0, self.wt, Xi, dz)  # (nterms, nwt, nx)
            g = 1.0 / material.Einf + np.tensordot(C, M, axes=1)
            self.harmonics_evaluated = int(np.sum(2 * harmonic_count(qx.ravel() * motion.xi0) + 1)) * Xi.size
        else:
            raise ValueError(
                f"a periodic domain needs a reciprocating or sliding motion, got {motion.kind!r}"
            )
        if self.shape[0] % 2 == 0:
            # the Nyquist wavenumber stands for both +-pi/dx: the average of g(q_N) and g(-q_N) =
            # conj g(q_N), i.e. its real part, keeps the kernel real and the mirror symmetry exact
            g[:, self.shape[0] // 2] = g[:, self.shape[0] // 2].real
        #: 1/Einf + sum_j C_j M_j per phase and q_x, shape (nwt, nx): the memory depends on q_x only
        self.g = g

    def symbol(self, i: int) -> np.ndarray:
        """K^(q, theta_i) on the rfft2 half spectrum, shape (nx, ny // 2 + 1), length per pressure x area."""
        return self.G1 * self.g[i][:, None]

    def kernel(self, i: int) -> np.ndarray:
        """The kernel at the lattice offsets (ix mod nx, iy mod ny), length per pressure (eq. (T74))."""
        return scipy.fft.irfft2(self.symbol(i), s=self.shape)


def lattice_block(K: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    """block(active) -> dense K_II of the periodic kernel K (offsets taken modulo the periods)."""
    nx, ny = K.shape

    def block(active: np.ndarray) -> np.ndarray:
        ix, iy = np.nonzero(active)
        return K[np.subtract.outer(ix, ix) % nx, np.subtract.outer(iy, iy) % ny]

    return block


class LatticeOperator:
    """The compliance of one phase on the periodic lattice: circular FFT products and dense blocks."""

    def __init__(self, shape: tuple[int, int], dx: float, threads: int | None = None) -> None:
        self.shape, self.dx = shape, dx
        self.conv = PeriodicConvolver(shape, threads=threads)
        self._qx = lattice_wavenumbers(shape, dx)[0]
        if shape[0] % 2 == 0:  # the Nyquist mode has no odd derivative on the lattice
            self._qx = np.where(np.arange(shape[0])[:, None] == shape[0] // 2, 0.0, self._qx)
        self._kernel: Callable[[], np.ndarray] | None = None
        self.symmetric = False

    def set_phase(self, symbols: LatticeSymbol, i: int) -> None:
        """Use the compliance of phase i for the next solves."""
        self.conv.set_symbol(symbols.symbol(i))
        self._kernel_cache: np.ndarray | None = None
        self._symbols, self._i = symbols, i
        self.symmetric = symbols.symmetric

    def _block(self, active: np.ndarray) -> np.ndarray:
        if self._kernel_cache is None:
            self._kernel_cache = self._symbols.kernel(self._i)
        return lattice_block(self._kernel_cache)(active)

    def slope_of_displacement(self, p: np.ndarray) -> np.ndarray:
        """du/dx of the displacement of p, by the spectral derivative i q_x (dimensionless)."""
        spec = scipy.fft.rfft2(p) * self.conv.kernel_hat * (1j * self._qx)
        return scipy.fft.irfft2(spec, s=self.shape)

    def solve(
        self, scene: Scene, h: np.ndarray, start: tuple[np.ndarray | None, float | None], tolerance: float
    ) -> PhaseSolution:
        """The contact problem of ``scene`` on the height h (length) from ``start`` = (p, delta)."""
        return solve_scene_phase(
            scene,
            self.conv,
            h,
            self.dx * self.dx,
            start,
            tolerance,
            block=self._block,
            restrict=None,
            symmetric=self.symmetric,
            check_stripes=False,
        )


def lattice_coordinates(surface: PeriodicMap) -> tuple[np.ndarray, np.ndarray]:
    """x and y of the lattice cells (length): (i - (n - 1) // 2) dx, the surface's own indexing."""
    (nx, ny), dx = surface.lattice, surface.spacing
    return (np.arange(nx) - (nx - 1) // 2) * dx, (np.arange(ny) - (ny - 1) // 2) * dx


def solve_periodic_domain(
    scene: Scene,
    *,
    threads: int | None = None,
    progress: Callable[[int, int, PhaseSolution], None] | None = None,
) -> tuple[xr.Dataset, list[PhaseRecord]]:
    """Solve a scene with ``[grid] periodic = true`` at all its phases (time-parametric method).

    Every phase is solved (no mirror copies), each started from the last converged phase (the
    first from the solver's start on the profile). Returns the Dataset of ``engine.solve`` with
    ``area_fraction`` and ``contact_clusters`` per phase, and the phases' records (their contact sets,
    for the error estimate); no validity ratio (attrs ``validity_method``).
    """
    t_start = time.perf_counter()
    surface = scene.indenter
    if not isinstance(surface, PeriodicMap):
        raise ValueError("grid: periodic = true needs a periodic surface")
    shape, dx = surface.lattice, surface.spacing
    x, y = lattice_coordinates(surface)
    h = surface.heights
    wt = np.asarray(scene.wt)
    t0 = time.perf_counter()
    symbols = LatticeSymbol(scene.material, scene.motion, shape, dx, wt)
    t_setup = time.perf_counter() - t0
    op = LatticeOperator(shape, dx, threads)
    records: list[PhaseRecord] = []
    p_prev, d_prev = None, None
    for i in range(wt.size):
        t_phase = time.perf_counter()
        op.set_phase(symbols, i)
        sol = op.solve(scene, h, (p_prev, d_prev), scene.solver.tolerance)
        sol.solve_time = time.perf_counter() - t_phase
        # Ft = int p du/dx dA (docs/theory.md §5, eq. (T26)); in contact u = delta - h
        Ft = float(np.sum(sol.pressure * op.slope_of_displacement(sol.pressure)) * dx * dx)
        records.append(PhaseRecord(solution=sol, Ft=Ft))
        if sol.converged:
            p_prev, d_prev = sol.pressure, sol.penetration
        (log.info if sol.status != "converged" else log.debug)(
            "periodic domain, phase %d/%d, wt/pi = %.4f: %s, %d iterations",
            i + 1,
            wt.size,
            wt[i] / np.pi,
            sol.status,
            sol.iterations,
        )
        if progress is not None:
            progress(i, wt.size, sol)
    Lx, Ly = surface.period
    extra: dict[str, float | int | str] = {
        "solver_method": "timeparametric",
        "periodic": 1,
        "period_x": Lx,
        "period_y": Ly,
        "n": shape[0],
        "ny": shape[1],
        "dx": dx,
        "mean_pressure": scene.Fn / (Lx * Ly),
        "a0_meaning": "half the period Lx (a periodic scene has no Hertz radius; Gamma = a0/xi0 and Pi use it)",
        "delta0_meaning": "rms height of the surface (the solver's length scale)",
        "load_meaning": "Fn is the total normal force over one period",
        "rms_height": surface.rms_height(),
        "rms_slope": surface.rms_slope(),
        "tolerance": scene.solver.tolerance,
        "backend": "scipy.fft",
        "harmonics_evaluated": symbols.harmonics_evaluated,
        "kernel_setup_time": t_setup,
        "phases_solved": int(wt.size),
        "phases_mirrored": 0,
        "validity_method": "not computed on a periodic domain",
        "initial": "the last converged phase (the first phase: the solver's start on the profile)",
    }
    ds = to_dataset(scene, x, y, records, extra_attrs=extra)
    _add_patches(ds, records)
    ds.attrs["run_time"] = time.perf_counter() - t_start
    return ds, records


def _add_patches(ds: xr.Dataset, records: list[PhaseRecord]) -> None:
    """area_fraction and contact_clusters (wt): NaN at a phase that did not converge (``converged``)."""
    ok = np.asarray(ds["converged"].values, dtype=bool)
    frac = np.array([r.solution.contact.mean() for r in records])
    count = np.array([clusters(r.solution.contact) for r in records], dtype=float)
    ds["area_fraction"] = (("wt",), np.where(ok, frac, np.nan))
    ds["area_fraction"].attrs.update(
        units="1",
        long_name="real contact area fraction: contact cells / cells of one period (NaN: failed phase)",
    )
    ds["contact_clusters"] = (("wt",), np.where(ok, count, np.nan))
    ds["contact_clusters"].attrs.update(
        units="1",
        long_name="connected contact patches on the periodic lattice, 4-neighbour, merged across the periods "
        "(NaN: failed phase)",
    )
