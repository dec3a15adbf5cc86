"""A measured or designed surface as an indenter: a height map read from a file (docs/theory.md §2.4)."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from .indenter_base import Sphere, _positive


class HeightMap:
    """A measured or designed surface, h[i, j] at x = (i - (nx-1)/2) spacing, y = (j - (ny-1)/2) spacing
    (length units), measured from its lowest sample and interpolated by a bicubic spline (exact for
    profiles up to cubic, e.g. a sphere's paraboloid). The grid is sized from the equivalent sphere
    of a least-squares paraboloid fitted to the map; a map whose fit has no positive curvature
    cannot size a grid (ValueError). Heights asked for outside the map raise ValueError."""

    shape: ClassVar[str] = "map"

    def __init__(self, heights: np.ndarray, spacing: float, file: str = "") -> None:
        from scipy.interpolate import RectBivariateSpline

        h = np.asarray(heights, dtype=float)
        if h.ndim != 2 or min(h.shape) < 4 or not np.all(np.isfinite(h)):
            raise ValueError(
                f"indenter: a height map must be a 2D array of finite numbers, at least 4 x 4, got shape {h.shape}"
            )
        self.spacing, self.file = _positive("spacing", spacing), file
        self.heights = h - h.min()
        nx, ny = h.shape
        self.x = (np.arange(nx) - (nx - 1) / 2) * self.spacing
        self.y = (np.arange(ny) - (ny - 1) / 2) * self.spacing
        self._spline = RectBivariateSpline(self.x, self.y, self.heights, kx=3, ky=3, s=0)
        X, Y = np.meshgrid(self.x, self.y, indexing="ij")
        A = np.stack([np.ones(X.size), X.ravel(), Y.ravel(), (X**2 + Y**2).ravel()], axis=1)
        curvature = np.linalg.lstsq(A, self.heights.ravel(), rcond=None)[0][3]
        if not curvature > 0:
            raise ValueError(
                "indenter: the height map has no positive mean curvature, so no contact radius to size "
                "the grid from: give a map that rises away from its contact"
            )
        self._R = 1.0 / (2.0 * curvature)
        self.mirror_symmetric = bool(
            np.allclose(self.heights[::-1], self.heights, rtol=0, atol=1e-12 * float(np.ptp(h)))
        )

    @property
    def extent(self) -> float:
        """The half-width of the square the map covers around its centre, length units."""
        return float(min(self.x[-1], self.y[-1]))

    @property
    def R(self) -> float:
        """The equivalent sphere's radius: 1/(2 c) for the fitted paraboloid c (x^2 + y^2)."""
        return self._R

    def _inside(self, x: np.ndarray, y: np.ndarray) -> None:
        if np.any(np.abs(x) > self.x[-1] + 1e-9 * self.spacing) or np.any(
            np.abs(y) > self.y[-1] + 1e-9 * self.spacing
        ):
            raise ValueError(
                f"indenter: the domain reaches beyond the height map (|x| <= {self.x[-1]:.4g}, |y| <= "
                f"{self.y[-1]:.4g}): give a larger map or a smaller [grid] half_width"
            )

    def height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        x, y = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float))
        self._inside(x, y)
        return self._spline.ev(x, y)

    def slope_x(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        x, y = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float))
        self._inside(x, y)
        return self._spline.ev(x, y, dx=1)

    def slope_y(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        x, y = np.broadcast_arrays(np.asarray(x, float), np.asarray(y, float))
        self._inside(x, y)
        return self._spline.ev(x, y, dy=1)

    def contact_radius(self, Fn: float, Estar: float) -> float:
        """Hertz for the equivalent sphere R."""
        return Sphere(self.R).contact_radius(Fn, Estar)

    def penetration_scale(self, Fn: float, Estar: float) -> float:
        return Sphere(self.R).penetration_scale(Fn, Estar)

    def to_dict(self) -> dict[str, Any]:
        return {"shape": self.shape, "file": self.file, "spacing": self.spacing}

    @classmethod
    def from_file(cls, file: str, spacing: float) -> HeightMap:
        """Read ``file``: a ``.npy`` array, or NetCDF (its variable ``height``, else its only variable)."""
        return cls(cls.read(file), spacing, file=str(file))

    @staticmethod
    def read(file: str) -> np.ndarray:
        """The array of ``file``: a ``.npy`` array, or NetCDF (its variable ``height``, else its only one)."""
        try:
            if str(file).endswith(".npy"):
                h = np.load(file, allow_pickle=False)
            else:
                import xarray as xr

                with xr.open_dataset(file) as ds:
                    names = ["height"] if "height" in ds else list(ds.data_vars)
                    if len(names) != 1:
                        raise ValueError(
                            f"indenter: {file}: needs a variable 'height' (found {list(ds.data_vars)})"
                        )
                    h = ds[names[0]].values
        except (OSError, ValueError) as exc:
            if str(exc).startswith("indenter:"):
                raise
            raise ValueError(f"indenter: cannot read the height map {file!r} ({exc})") from exc
        return h
