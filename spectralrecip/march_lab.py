"""The march's lab grid, one class per kind (docs/theory.md §8): the interface and its shared pieces.

``MarchLab`` is what the lab-frame march (``marcher.Marcher``) asks of a kind of lab grid: its
cells, the contact window, the convolutions with the solid's cell coefficients, the indenter's
profile on the window, the first step's start and the interpolation back to the indenter frame.
The kinds are ``marcher.HalfSpaceLab`` (an isolated half-space or layer, 2D) and
``line_march.LineLab`` (a line contact's row, docs/theory.md §13).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from .motion import Reciprocating, Trajectory
from .scene import Scene

FloatArray = NDArray[np.float64]


class MarchLab(Protocol):
    """What the march needs of a kind of lab grid (docs/theory.md §8): one class per kind.

    ``HalfSpaceLab`` (the nx x ny lab grid of an isolated half-space or layer, Love's coefficients,
    2D padded FFTs) and ``line_march.LineLab`` (a line contact's row of lab cells, the plane-strain
    coefficients of a half-plane or a layer, a dense window product and a 1D FFT on the row; §13.7,
    §13.9). Fields are arrays of shape (nx, ny) on the lab grid and
    ``window_shape`` on the contact window; ``lab_of`` picks the kind from the scene.
    """

    nx: int
    ny: int
    dx: float
    #: the cell area (length^2), or a row cell's length for a line contact (forces per unit length)
    dA: float
    x: FloatArray
    y: FloatArray
    #: window cells along x (odd)
    n: int
    window_shape: tuple[int, int]
    #: the solver's pressure scale (the sphere's mean Hertz pressure, a line's Hertz peak p0; pressure)
    pressure_scale: float
    #: u = K * p on the window and on the whole lab grid (unit modulus)
    window_conv: Callable[[FloatArray], FloatArray]
    lab_conv: Callable[[FloatArray], FloatArray]

    def window(self, xc: float, yc: float = 0.0) -> tuple[int, int]: ...

    def profile(
        self, ix0: int, iy0: int, xc: float, yc: float
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
        """(xs, ys, height, slope_x, slope_y) of the window at (ix0, iy0), the indenter at (xc, yc)."""
        ...

    def reaches_edge(self, contact: NDArray[np.bool_]) -> bool: ...

    def first_start(self, c_eff: float, xs: FloatArray, ys: FloatArray, Fn: float) -> FloatArray | None: ...

    def to_frame(self, field: FloatArray, xc: float, yc: float) -> FloatArray:
        """A lab field sampled at the indenter-frame lattice (the window's cells about the centre)."""
        ...

    def frame_height(self) -> FloatArray:
        """The indenter's height on the indenter-frame lattice (for the recorded gap)."""
        ...

    def frame_y(self, x: FloatArray) -> FloatArray | None:
        """The y coordinates of the recorded fields (None: a line contact's (wt, x) fields)."""
        ...

    def attrs(self) -> dict[str, float | int | str]:
        """The kind's own attrs of the Dataset."""
        ...


def lab_extent(scene: Scene, n: int, dx: float, t_end: float | None) -> tuple[FloatArray, float, float]:
    """The lab cell centres x = i dx covering the path plus the window's half-width on each side, and
    the path's extent (ylo, yhi) across the stroke."""
    mot = scene.motion
    W = (n // 2) * dx
    ylo = yhi = 0.0
    if isinstance(mot, Reciprocating):
        lo, hi = -mot.xi0, mot.xi0
    elif isinstance(mot, Trajectory):
        lo, hi, ylo, yhi = min(mot.x), max(mot.x), min(mot.y), max(mot.y)
    else:
        lo, hi = 0.0, mot.v * float(t_end)
    i_lo, i_hi = int(math.floor((lo - W) / dx)) - 1, int(math.ceil((hi + W) / dx)) + 1
    return np.arange(i_lo, i_hi + 1) * dx, ylo, yhi


def widened_grid(scene: Scene, exponent: float) -> tuple[int, float]:
    """Window cells n (odd) and dx: the scene's grid, widened for the largest load of a varying one
    (the elastic contact's size grows like Fn^exponent)."""
    n, dx = scene.grid.resolve(scene.a0)
    if scene.Fn_values:
        grow = (max(scene.Fn_values) / scene.Fn) ** exponent
        n = 2 * int(math.ceil(grow * (n // 2))) + 1
    return n, dx
