"""Linear (isolated, non-periodic) 2D convolution by zero-padded real FFTs.

Conventions
-----------
The grid has n = (nx, ny) cells; a kernel is given at the lattice offsets
(ix, iy), ix in [-(nx-1), nx-1], iy in [-(ny-1), ny-1], as an array of shape
(2nx-1, 2ny-1) whose centre element is the zero offset. The padded grid has at
least (2nx-1, 2ny-1) points (Hockney's doubling), rounded up to sizes with small
prime factors (a prime size such as 2*97 makes FFTW ~25x slower): the pressure
sits in the first (nx, ny) block, zeros elsewhere, the kernel is wrapped
(negative offsets at the end), so that the circular convolution on the padded
grid equals the linear one on the first block exactly. FFTs are unnormalised forward, 1/N on the inverse (FFTW's
and numpy's convention), real-to-complex along both axes with the half
spectrum on the last axis. This module knows nothing of the physics: the
kernel is just an array.
"""

from __future__ import annotations

import logging
import os
import pickle
import tempfile
from pathlib import Path

import numpy as np
import scipy.fft
from numpy.typing import NDArray

log = logging.getLogger(__name__)

BACKENDS = ("pyfftw", "numpy")


def _wisdom_file() -> Path:
    root = os.environ.get("SPECTRALRECIP_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME", os.path.expanduser("~/.cache")), "spectralrecip"
    )
    return Path(root) / "fftw_wisdom.pickle"


def compute_threads(threads: int | None) -> int:
    """Threads for the FFTs and the dense linear algebra of a run: ``threads``, or pyfftw's default
    (``pyfftw.config.NUM_THREADS``, env PYFFTW_NUM_THREADS; 1 unless set)."""
    if threads is not None:
        return max(1, int(threads))
    try:
        import pyfftw

        return max(1, int(pyfftw.config.NUM_THREADS))
    except ImportError:
        return 1


#: (padded shape, threads, planner effort) already planned in this process
_planned: set[tuple[tuple[int, int], int, str]] = set()
#: the wisdom as last loaded or saved by this process (None: not loaded yet)
_wisdom_seen: tuple[bytes, ...] | None = None


def _load_wisdom() -> None:
    """Import the cached FFTW wisdom, once per process."""
    global _wisdom_seen
    if _wisdom_seen is not None:
        return
    import pyfftw

    path = _wisdom_file()
    try:
        with path.open("rb") as f:
            pyfftw.import_wisdom(pickle.load(f))
    except FileNotFoundError:
        pass
    except Exception as exc:  # noqa: BLE001 - a corrupt cache must not stop a run
        log.warning("ignoring unreadable FFTW wisdom %s: %s", path, exc)
    _wisdom_seen = tuple(pyfftw.export_wisdom())


def _save_wisdom() -> None:
    """Write the wisdom if planning added to it: to a file of this process, then renamed over the
    cache (atomic on POSIX), so that parallel workers never read a half-written file."""
    global _wisdom_seen
    import pyfftw

    wisdom = tuple(pyfftw.export_wisdom())
    if wisdom == _wisdom_seen:
        return
    _wisdom_seen = wisdom
    path = _wisdom_file()
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        # a unique name (not just the pid): workers on several hosts may share the cache folder
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        with os.fdopen(fd, "wb") as f:
            pickle.dump(wisdom, f)
        Path(tmp).replace(path)
    except OSError as exc:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)
        log.info("could not save FFTW wisdom to %s: %s", path, exc)


class Convolver:
    """u = K * p on an (nx, ny) grid, by FFTs on the (2nx, 2ny) padded grid.

    Parameters
    ----------
    shape : (int, int)
        Cells (nx, ny) of the physical grid.
    backend : {"pyfftw", "numpy"}
        FFT library. pyfftw plans once here, on aligned buffers, with cached
        wisdom; numpy is for cross-checks and benchmarks.
    threads : int, optional
        FFTW threads (default ``pyfftw.config.NUM_THREADS``, env PYFFTW_NUM_THREADS).
    planner_effort : str, optional
        FFTW planner effort (default ``pyfftw.config.PLANNER_EFFORT``, env
        PYFFTW_PLANNER_EFFORT); wisdom is kept in ``~/.cache/spectralrecip``
        (or ``$SPECTRALRECIP_CACHE``).

    Examples
    --------
    >>> conv = Convolver((3, 2), backend="numpy")
    >>> K = np.zeros((5, 3)); K[2, 1] = 2.0   # 2 x identity
    >>> conv.set_kernel(K)
    >>> round(float(conv(np.ones((3, 2)))[0, 0]), 12)
    2.0
    """

    def __init__(
        self,
        shape: tuple[int, int],
        backend: str = "pyfftw",
        threads: int | None = None,
        planner_effort: str | None = None,
    ) -> None:
        if backend not in BACKENDS:
            raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
        self.shape = (int(shape[0]), int(shape[1]))
        self.padded_shape = (
            scipy.fft.next_fast_len(2 * self.shape[0] - 1, real=True),
            scipy.fft.next_fast_len(2 * self.shape[1] - 1, real=True),
        )
        self.backend = backend
        self.kernel_hat: NDArray[np.complex128] | None = None
        self.calls = 0
        if backend == "pyfftw":
            self._plan(threads, planner_effort)

    def _plan(self, threads: int | None, planner_effort: str | None) -> None:
        import pyfftw
        import pyfftw.builders

        threads = pyfftw.config.NUM_THREADS if threads is None else int(threads)
        effort = pyfftw.config.PLANNER_EFFORT if planner_effort is None else planner_effort
        _load_wisdom()
        key = (self.padded_shape, threads, effort)
        nspec = (self.padded_shape[0], self.padded_shape[1] // 2 + 1)
        # planning may clobber the buffers: fill them only afterwards
        real = pyfftw.empty_aligned(self.padded_shape, dtype="float64")
        self._forward = pyfftw.builders.rfft2(real, threads=threads, planner_effort=effort, avoid_copy=True)
        self._forward.input_array[...] = 0.0
        # the product's transforms, pruned: only the nx rows that hold the pressure are transformed
        # along y (the other rows are zero), and only the nx rows kept of the result are transformed
        # back; each pass writes into the next one's buffer (no copies). About 1.2x faster per
        # product than the full rfft2/irfft2 pair, at every size from 50^2 to 2048^2 (FFTW_ESTIMATE)
        nx, ny = self.shape
        flags = (effort,)
        self._rows = pyfftw.empty_aligned((nx, self.padded_shape[1]), dtype="float64")
        self._spec = pyfftw.zeros_aligned(nspec, dtype="complex128")  # rows nx.. stay zero
        self._prod = pyfftw.empty_aligned(nspec, dtype="complex128")
        self._out = pyfftw.empty_aligned((nx, self.padded_shape[1]), dtype="float64")
        fft = pyfftw.FFTW
        self._rows_fwd = fft(self._rows, self._spec[:nx], axes=(1,), flags=flags, threads=threads)
        self._cols_fwd = fft(self._spec, self._prod, axes=(0,), flags=flags, threads=threads)
        self._cols_inv = fft(
            self._prod, self._prod, axes=(0,), direction="FFTW_BACKWARD", flags=flags, threads=threads
        )
        self._rows_inv = fft(
            self._prod[:nx], self._out, axes=(1,), direction="FFTW_BACKWARD", flags=flags, threads=threads
        )
        self._rows[...] = 0.0  # the padding columns stay zero
        if key not in _planned:  # a shape planned before in this process added no wisdom
            _planned.add(key)
            _save_wisdom()

    def _rfft2(self, a: NDArray[np.float64]) -> NDArray[np.complex128]:
        if self.backend == "numpy":
            return np.fft.rfft2(a)
        self._forward.input_array[...] = a
        return self._forward().copy()

    def set_kernel(self, kernel: NDArray[np.float64]) -> None:
        """Take a kernel at offsets, shape (2nx-1, 2ny-1), zero offset at the centre."""
        nx, ny = self.shape
        kernel = np.asarray(kernel, dtype=float)
        if kernel.shape != (2 * nx - 1, 2 * ny - 1):
            raise ValueError(f"kernel must have shape {(2 * nx - 1, 2 * ny - 1)}, got {kernel.shape}")
        wrapped = np.zeros(self.padded_shape)
        wrapped[: 2 * nx - 1, : 2 * ny - 1] = kernel
        # move the zero offset to index (0, 0); negative offsets wrap to the end
        wrapped = np.roll(wrapped, (-(nx - 1), -(ny - 1)), axis=(0, 1))
        self.kernel_hat = self._rfft2(wrapped)
        if self.backend == "pyfftw":
            self._forward.input_array[...] = 0.0
            # the inverse's 1/N folded in: the pruned passes are unnormalised
            self._kernel_scaled = self.kernel_hat * (1.0 / (self.padded_shape[0] * self.padded_shape[1]))

    def __call__(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        """Linear convolution u_i = sum_j K(x_i - x_j) p_j on the physical grid."""
        if self.kernel_hat is None:
            raise RuntimeError("Convolver: set_kernel() first")
        nx, ny = self.shape
        self.calls += 1
        if self.backend == "numpy":
            padded = np.zeros(self.padded_shape)
            padded[:nx, :ny] = p
            return np.fft.irfft2(np.fft.rfft2(padded) * self.kernel_hat, s=self.padded_shape)[:nx, :ny]
        self._rows[:, :ny] = p  # the padding stays zero
        self._rows_fwd.execute()
        self._cols_fwd.execute()
        np.multiply(self._prod, self._kernel_scaled, out=self._prod)
        self._cols_inv.execute()
        self._rows_inv.execute()  # c2r: overwrites _prod, rewritten by the next product
        return self._out[:, :ny].copy()


class PeriodicConvolver:
    """u = K (*) p on a periodic (nx, ny) lattice: one circular convolution, no padding.

    The kernel is given by its symbol on the lattice's wavenumbers q = 2 pi k / L (the rfft2 half
    spectrum, shape (nx, ny // 2 + 1)): u = irfft2(K^ rfft2(p)), the 1/N on the inverse (numpy's and
    FFTW's convention), so that K^ is the DFT of the kernel at the lattice offsets (docs/theory.md
    §14.1). Periodic images are the physics here, not an error: the surface and the load repeat.
    FFTs by ``scipy.fft`` with ``threads`` workers.

    Examples
    --------
    >>> conv = PeriodicConvolver((4, 4))
    >>> conv.set_symbol(np.full((4, 3), 2.0))   # 2 x identity
    >>> round(float(conv(np.ones((4, 4)))[3, 3]), 12)
    2.0
    """

    def __init__(self, shape: tuple[int, int], threads: int | None = None) -> None:
        self.shape = (int(shape[0]), int(shape[1]))
        self.workers = compute_threads(threads)
        self.kernel_hat: NDArray[np.complex128] | None = None
        self.calls = 0

    def set_symbol(self, kernel_hat: NDArray[np.complex128]) -> None:
        """Take the symbol K^ on the rfft2 half spectrum, shape (nx, ny // 2 + 1)."""
        want = (self.shape[0], self.shape[1] // 2 + 1)
        if np.shape(kernel_hat) != want:
            raise ValueError(f"symbol must have shape {want}, got {np.shape(kernel_hat)}")
        self.kernel_hat = np.asarray(kernel_hat, dtype=complex)

    def __call__(self, p: NDArray[np.float64]) -> NDArray[np.float64]:
        """Circular convolution u_i = sum_j K(x_i - x_j mod L) p_j on the lattice."""
        if self.kernel_hat is None:
            raise RuntimeError("PeriodicConvolver: set_symbol() first")
        self.calls += 1
        spec = scipy.fft.rfft2(p, workers=self.workers)
        return scipy.fft.irfft2(spec * self.kernel_hat, s=self.shape, workers=self.workers)
