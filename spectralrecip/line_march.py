"""The exact lab-frame march of a line contact: its lab grid, a row of cells (docs/theory.md §8, §13.7).

A cylinder on a half-plane or a layer needs no y in the march either. ``LineLab`` is the line
contact's kind of ``march_lab.MarchLab``: the lab row of cells dx covering the stroke plus the
window's half-width on each side, the contact window of n cells about the lattice point nearest the
indenter, and the linear 1D convolutions (``line.LineConvolver``) with the plane-strain cell
coefficients of the line's own discretisation, the x-Galerkin form, with the heights averaged over
each cell (T34), as the line's time-parametric loop. The coefficients are the scene's plane-strain
solid's ``cell_x`` (``line.line_solid``: the one place the solid is chosen): the half-plane's (T63)
(``plane_strain.PlaneStrain``, reference length R, §13.3), or on a layer (``[material] thickness``)
the half-plane's with reference length h plus the smooth difference (T67)
(``plane_strain_layer.PlaneStrainLayer``, §13.6, §13.9). Both symbols, Σ_k Ĝ₁(q_k) sinc²(q_k dx/2)
over the alias zones with Ĝ₁ of (T60) or (T66), are positive, so each step of the march is a
symmetric positive definite elastic problem (§8, (T42)), solved by the same projected conjugate
gradients. The internal variables and the cycle map are ``marcher.Marcher``'s, unchanged: arrays of
shape (nx, 1) on the lab row and (n, 1) on the window.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .contact_operator import cell_height
from .line import LineConvolver, line_attrs, line_solid
from .march_lab import lab_extent, widened_grid
from .scene import Scene

FloatArray = NDArray[np.float64]


class LineLab:
    """The lab row of a line scene for the march: cells dx (length), the window of n cells, the 1D
    convolutions with the plane-strain solid's x-averaged cell coefficients (unit modulus; the
    half-plane's eq. (T63), or a layer's (T63) with L = h plus (T67), ``line.line_solid``).

    Parameters
    ----------
    scene : Scene
        A line scene (``[indenter] shape = "cylinder"``), reciprocating or steady sliding.
    t_end : float, optional
        Steady sliding only: the duration of the march, time units (sets the row's length).
    backend, threads :
        Not used (the 1D products are scipy FFTs); kept for the interface.
    """

    #: the Hertz line half-width grows like Fn^(1/2) (eq. (T61))
    load_exponent = 0.5

    def __init__(
        self, scene: Scene, t_end: float | None = None, backend: str = "pyfftw", threads: int | None = None
    ) -> None:
        self.scene = scene
        n, dx = widened_grid(scene, self.load_exponent)
        x, _, _ = lab_extent(scene, n, dx, t_end)
        self.nx, self.ny, self.dx, self.x, self.y, self.n = x.size, 1, dx, x, np.zeros(1), n
        self.dA = dx  # a cell of the row per unit length of the cylinder
        self.window_shape = (n, 1)
        self.solid = line_solid(scene)
        self.window_conv = _RowMatrix(self._offsets(n))
        self.lab_conv = LineConvolver(x.size)
        self.lab_conv.set_kernel(self._offsets(x.size))
        # the line solver's pressure scale, the Hertz peak p0 = 2 F' / (pi b) (eq. (T61), ``LineOperator``)
        self.pressure_scale = 2.0 * scene.Fn / (math.pi * scene.a0)

    def _offsets(self, m: int) -> FloatArray:
        """The solid's x-averaged strip coefficient (T63) (plus (T67) on a layer), unit modulus, at the
        offsets -(m-1) .. m-1 cells."""
        return self.solid.cell_x(np.arange(-m + 1, m) * self.dx, 0.0, self.dx, self.dx)

    def window(self, xc: float, yc: float = 0.0) -> tuple[int, int]:
        """Start index (ix0, 0) of the window centred on the lattice point nearest xc."""
        i = int(np.rint((xc - self.x[0]) / self.dx))
        return i - self.n // 2, 0

    def profile(
        self, ix0: int, iy0: int, xc: float, yc: float
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
        """(xs, ys, h, dh/dx, dh/dy) of the window: h averaged over each cell (eq. (T34)), the slopes at
        the cell centres (for Ft, eq. (T26)), shape (n, 1)."""
        ind = self.scene.stroke_indenter
        xs = self.x[ix0 : ix0 + self.n] - xc
        X, Y = xs[:, None], np.zeros((self.n, 1))
        return xs, np.zeros(1), cell_height(ind, X, Y, self.dx), ind.slope_x(X, Y), ind.slope_y(X, Y)

    def reaches_edge(self, contact: NDArray[np.bool_]) -> bool:
        """A contact cell at either end of the window (a row has edges along x only)."""
        return bool(contact[[0, -1], :].any())

    def first_start(self, c_eff: float, xs: FloatArray, ys: FloatArray, Fn: float) -> None:
        """No nested start on a row: the solver's Hertz-like start from the profile (as the
        time-parametric loop of a line, attr ``initial``)."""
        return None

    def to_frame(self, field: FloatArray, xc: float, yc: float) -> FloatArray:
        """Linear interpolation of the lab row to the indenter-frame cells (k dx + xc), shape (n, 1)."""
        k = (np.arange(self.n) - self.n // 2) * self.dx
        f = (k + xc - self.x[0]) / self.dx
        f = np.where(np.abs(f - np.rint(f)) < 1e-9, np.rint(f), f)  # on the lattice: no sliver of a neighbour
        i0 = np.floor(f).astype(np.int64)
        w = (f - i0)[:, None]
        return (1.0 - w) * field[i0] + w * field[i0 + 1]

    def frame_height(self) -> FloatArray:
        """h averaged over the indenter-frame cells (eq. (T34)), shape (n, 1)."""
        X = ((np.arange(self.n) - self.n // 2) * self.dx)[:, None]
        return cell_height(self.scene.stroke_indenter, X, np.zeros_like(X), self.dx)

    def frame_y(self, x: FloatArray) -> None:
        """A line contact's fields are (wt, x)."""
        return None

    def attrs(self) -> dict[str, float | int | str]:
        """The line contact's attrs (``line.line_attrs``) and the march's start on a row."""
        return {**line_attrs(self.solid), "initial": "hertz (line contact)"}


class _RowMatrix:
    """u = K * p on the window's row as a dense Toeplitz product (a row of tens of cells: a matrix
    product costs less than two FFTs); the same linear convolution as ``line.LineConvolver``."""

    def __init__(self, offsets: FloatArray) -> None:
        n = (offsets.size + 1) // 2
        i = np.arange(n)
        self.matrix = offsets[i[:, None] - i[None, :] + n - 1]

    def __call__(self, p: FloatArray) -> FloatArray:
        """u_i = sum_j K(x_i - x_j) p_j, shape (n, 1)."""
        return self.matrix @ p
