"""Periodic surfaces: a periodic height map and a self-affine rough surface, and contact clusters.

A periodic surface is its own lattice: heights h[i, j] on cells of size ``spacing`` (length), the
period being the lattice (nx spacing by ny spacing). With ``[grid] periodic = true`` this lattice is
the contact domain (docs/theory.md §14). The heights are the indenter's profile, as for every
indenter of the package: measured from the lowest sample, positive away from the solid, so the
lowest points touch first (a measured topography z of a counter-face, peaks up, is h = max z - z).

- ``PeriodicMap``: a given array (``[indenter] shape = "map"`` with ``[grid] periodic = true``);
- ``RoughSurface``: a random self-affine surface with the isotropic spectrum of eq. (T70)
  (``[indenter] shape = "rough"``);
- ``clusters``: the number of connected contact patches on the periodic lattice.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

FloatArray = NDArray[np.float64]


def _wavenumbers(shape: tuple[int, int], spacing: float) -> tuple[FloatArray, FloatArray]:
    """(q_x, q_y) of the full 2D FFT of a lattice (1/length): q = 2 pi k / L, eq. (T71)."""
    qx = 2.0 * np.pi * np.fft.fftfreq(shape[0], spacing)
    qy = 2.0 * np.pi * np.fft.fftfreq(shape[1], spacing)
    return qx[:, None] + 0.0 * qy[None, :], 0.0 * qx[:, None] + qy[None, :]


class PeriodicMap:
    """A periodic surface given on its lattice: h[i, j] at x = (i - ic) spacing, y = (j - jc) spacing,
    ic = (nx - 1) // 2, jc = (ny - 1) // 2, periods nx spacing and ny spacing (length units).

    Parameters
    ----------
    heights : array (nx, ny)
        Indenter profile, length units (shifted so that its lowest sample is 0).
    spacing : float
        Lattice spacing dx, length units.
    file : str
        Where the heights came from (recorded in the scene), or "".
    """

    shape: ClassVar[str] = "map"
    periodic: ClassVar[bool] = True

    def __init__(self, heights: np.ndarray, spacing: float, file: str = "") -> None:
        h = np.asarray(heights, dtype=float)
        if h.ndim != 2 or min(h.shape) < 2 or not np.all(np.isfinite(h)):
            raise ValueError(
                f"indenter: a periodic height map must be a 2D array of finite numbers, at least 2 x 2, got shape {h.shape}"
            )
        if not (np.isfinite(spacing) and spacing > 0):
            raise ValueError(f"indenter: spacing must be a positive finite length, got {spacing!r}")
        if np.ptp(h) == 0:
            raise ValueError("indenter: a periodic height map must not be flat (its contact is undetermined)")
        #: the lowest sample of the heights as given: they are stored relative to it, and the
        #: penetration is measured from it (length)
        self.datum = float(h.min())
        self.heights = h - self.datum
        self.spacing = float(spacing)
        self.file = file

    @property
    def lattice(self) -> tuple[int, int]:
        """Cells (nx, ny) of one period."""
        return self.heights.shape  # type: ignore[return-value]

    @property
    def period(self) -> tuple[float, float]:
        """Periods (Lx, Ly), length units."""
        return self.heights.shape[0] * self.spacing, self.heights.shape[1] * self.spacing

    @property
    def R(self) -> float:
        """The length unit of plots and attrs: the period Lx (a periodic surface has no radius)."""
        return self.period[0]

    @property
    def mirror_symmetric(self) -> bool:
        """Not used on a periodic domain (every phase is solved): False."""
        return False

    def height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """h at the lattice points (x, y) (length), taken modulo the periods; other points: ValueError."""
        i, j = self._index(x, y)
        return self.heights[i, j]

    def _index(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        nx, ny = self.heights.shape
        fi = np.asarray(x, float) / self.spacing + (nx - 1) // 2
        fj = np.asarray(y, float) / self.spacing + (ny - 1) // 2
        i, j = np.rint(fi), np.rint(fj)
        if np.any(np.abs(fi - i) > 1e-6) or np.any(np.abs(fj - j) > 1e-6):
            raise ValueError("indenter: a periodic map is known at its lattice points only")
        return np.mod(i.astype(np.int64), nx), np.mod(j.astype(np.int64), ny)

    def slope_x(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """dh/dx by the spectral derivative on the lattice (dimensionless)."""
        return self._spectral_slope(0)[self._index(x, y)]

    def slope_y(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """dh/dy by the spectral derivative on the lattice (dimensionless)."""
        return self._spectral_slope(1)[self._index(x, y)]

    def _spectral_slope(self, axis: int) -> FloatArray:
        q = _wavenumbers(self.heights.shape, self.spacing)[axis]
        n = self.heights.shape[axis]
        if n % 2 == 0:  # the Nyquist mode has no odd derivative on the lattice
            q = np.where(np.isclose(np.abs(q), np.pi / self.spacing), 0.0, q)
        return np.fft.ifft2(1j * q * np.fft.fft2(self.heights)).real

    def coarsened(self) -> PeriodicMap:
        """The same surface on the lattice of cells twice as large (the error estimate's coarse run,
        docs/theory.md §12): the Fourier modes of h below the coarse lattice's Nyquist wavenumber,
        sampled at every other lattice point (the points keep their positions). Where h has shorter
        waves, the coarse surface lacks them. Its ``datum`` is its lowest sample in the frame of this
        surface's heights: a coarse penetration plus that datum is a penetration in this frame."""
        nx, ny = self.heights.shape
        if nx % 2 or ny % 2 or min(nx, ny) < 4:
            raise ValueError(
                f"grid: a periodic lattice of {nx} x {ny} cells cannot be halved (even sizes of at least 4 needed)"
            )
        H = np.fft.fft2(self.heights)
        kx = np.fft.fftfreq(nx, 1.0 / nx)[:, None]
        ky = np.fft.fftfreq(ny, 1.0 / ny)[None, :]
        H[(np.abs(kx) >= nx / 4) | (np.abs(ky) >= ny / 4)] = 0.0  # at or above the coarse Nyquist
        ic, jc = (nx - 1) // 2, (ny - 1) // 2  # the point x = 0: it is the coarse lattice's centre,
        # (nx/2 - 1) // 2 = ic // 2 for even nx, once the sampling starts at ic's parity
        coarse = np.roll(np.fft.ifft2(H).real, (-(ic % 2), -(jc % 2)), axis=(0, 1))[::2, ::2]
        if np.ptp(coarse) <= 1e-12 * max(np.ptp(self.heights), 1e-300):
            raise ValueError(
                f"grid: the coarse lattice ({nx // 2} x {ny // 2}) keeps no wave of this surface (all its "
                "waves are two coarse cells or shorter)"
            )
        return PeriodicMap(coarse, 2.0 * self.spacing, self.file)

    def rms_height(self) -> float:
        """Root mean square of h - mean(h), length units."""
        return float(np.std(self.heights))

    def rms_slope(self) -> float:
        """sqrt(mean |grad h|^2) from the spectrum (dimensionless), eq. (T72)."""
        qx, qy = _wavenumbers(self.heights.shape, self.spacing)
        power = np.abs(np.fft.fft2(self.heights)) ** 2 / self.heights.size**2
        return float(np.sqrt(np.sum((qx**2 + qy**2) * power)))

    def contact_radius(self, Fn: float, Estar: float) -> float:
        """The length scale a0 of a periodic scene: half the period Lx (no Hertz contact here)."""
        return 0.5 * self.period[0]

    def penetration_scale(self, Fn: float, Estar: float) -> float:
        """The solver's length scale: the rms height (length)."""
        return max(self.rms_height(), 1e-300)

    def to_dict(self) -> dict[str, Any]:
        return {"shape": self.shape, "file": self.file, "spacing": self.spacing}


#: the keys of ``[indenter] shape = "rough"`` (required, optional)
ROUGH_KEYS = (
    ("period", "n", "hurst"),
    ("rms_slope", "rms_height", "rolloff", "long_cutoff", "short_cutoff", "seed"),
)


class RoughSurface(PeriodicMap):
    """A random self-affine periodic surface on an n x n lattice of period L (length units).

    The isotropic power spectrum (eq. (T70)) is flat from the long cutoff 2 pi / long_cutoff to
    the rolloff 2 pi / rolloff, falls as q^(-2 (1 + H)) from there to the short cutoff
    2 pi / short_cutoff, and is zero outside; the Fourier phases are uniform random (numpy's
    ``default_rng(seed)``), the amplitudes sqrt(C(q)). The surface is then scaled to the given
    rms height or rms slope, measured on the lattice (eq. (T72)).

    Parameters
    ----------
    period : float
        Period L in x and y, length.
    n : int
        Cells per period (dx = L / n).
    hurst : float
        Hurst exponent H, 0 < H < 1.
    rms_slope, rms_height : float
        Exactly one: the rms slope (dimensionless) or the rms height (length).
    rolloff, long_cutoff, short_cutoff : float
        Wavelengths, length: long_cutoff >= rolloff > short_cutoff >= 2 dx; long_cutoff <= L.
        Defaults: long_cutoff = rolloff = L, short_cutoff = 4 dx.
    seed : int
        Seed of the random phases.
    """

    shape: ClassVar[str] = "rough"

    def __init__(
        self,
        period: float,
        n: int,
        hurst: float,
        rms_slope: float | None = None,
        rms_height: float | None = None,
        rolloff: float | None = None,
        long_cutoff: float | None = None,
        short_cutoff: float | None = None,
        seed: int = 0,
    ) -> None:
        if not (isinstance(n, int | np.integer) and n >= 8):
            raise ValueError(f"indenter: rough n (cells per period) must be an integer >= 8, got {n!r}")
        if not (np.isfinite(period) and period > 0):
            raise ValueError(f"indenter: rough period must be a positive finite length, got {period!r}")
        if not (0.0 < hurst < 1.0):
            raise ValueError(f"indenter: hurst must lie in (0, 1), got {hurst!r}")
        if (rms_slope is None) == (rms_height is None):
            raise ValueError("indenter: a rough surface needs exactly one of rms_slope and rms_height")
        scale = rms_slope if rms_slope is not None else rms_height
        if not (np.isfinite(scale) and scale > 0):
            raise ValueError(f"indenter: rms_slope / rms_height must be positive and finite, got {scale!r}")
        dx = period / n
        long_cutoff = period if long_cutoff is None else float(long_cutoff)
        rolloff = long_cutoff if rolloff is None else float(rolloff)
        short_cutoff = 4.0 * dx if short_cutoff is None else float(short_cutoff)
        if not (2.0 * dx * (1 - 1e-12) <= short_cutoff < rolloff <= long_cutoff <= period * (1 + 1e-12)):
            raise ValueError(
                "indenter: rough wavelengths must satisfy 2 dx <= short_cutoff < rolloff <= long_cutoff <= period, "
                f"got dx = {dx:.4g}, short_cutoff = {short_cutoff:.4g}, rolloff = {rolloff:.4g}, "
                f"long_cutoff = {long_cutoff:.4g}, period = {period:.4g}"
            )
        if int(seed) != seed:
            raise ValueError(f"indenter: seed must be an integer, got {seed!r}")
        self.params = {
            "period": float(period),
            "n": int(n),
            "hurst": float(hurst),
            "rolloff": rolloff,
            "long_cutoff": long_cutoff,
            "short_cutoff": short_cutoff,
            "seed": int(seed),
        }
        self.params["rms_slope" if rms_slope is not None else "rms_height"] = float(scale)
        heights = self_affine(int(n), dx, hurst, (long_cutoff, rolloff, short_cutoff), int(seed))
        unit = PeriodicMap(heights, dx)
        factor = scale / (unit.rms_slope() if rms_slope is not None else unit.rms_height())
        super().__init__(heights * factor, dx)

    def to_dict(self) -> dict[str, Any]:
        return {"shape": self.shape, **self.params}


def self_affine(
    n: int, dx: float, hurst: float, wavelengths: tuple[float, float, float], seed: int
) -> FloatArray:
    """A random self-affine field on the n x n lattice of cells dx (unscaled), eq. (T70).

    ``wavelengths`` = (long_cutoff, rolloff, short_cutoff), length. The spectrum is sampled at
    q = 2 pi k / (n dx); the field is real (Hermitian spectrum, by ``irfft2``).
    """
    q_long, q_roll, q_short = (2.0 * np.pi / w for w in wavelengths)
    qx = 2.0 * np.pi * np.fft.fftfreq(n, dx)
    qy = 2.0 * np.pi * np.fft.rfftfreq(n, dx)
    q = np.hypot(qx[:, None], qy[None, :])
    tiny = 1e-9 * q_long
    band = (q >= q_long - tiny) & (q <= q_short + tiny)
    amplitude = np.where(band, np.minimum(1.0, (np.maximum(q, tiny) / q_roll)) ** (-(1.0 + hurst)), 0.0)
    rng = np.random.default_rng(seed)
    phase = np.exp(2j * np.pi * rng.random(amplitude.shape))
    spectrum = amplitude * phase
    spectrum[0, 0] = 0.0
    return np.fft.irfft2(spectrum, s=(n, n))


def clusters(contact: NDArray[np.bool_]) -> int:
    """Connected contact patches on the periodic lattice (4-neighbour connectivity), eq. (T76).

    ``scipy.ndimage.label`` on the lattice, then the labels that touch across the edges
    x = 0 | x = L and y = 0 | y = L merged (union-find): a patch cut by the period is one patch.
    """
    c = np.asarray(contact, dtype=bool)
    labels, count = ndimage.label(c)
    if count == 0:
        return 0
    parent = np.arange(count + 1)

    def find(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for a_edge, b_edge in ((labels[0, :], labels[-1, :]), (labels[:, 0], labels[:, -1])):
        for a, b in zip(a_edge, b_edge, strict=True):
            if a and b:
                ra, rb = find(int(a)), find(int(b))
                if ra != rb:
                    parent[ra] = rb
    return len({find(k) for k in range(1, count + 1)})
