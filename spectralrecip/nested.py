"""Nested (coarse-to-fine) start of a contact solve: no prior on the pressure's shape.

The phase is solved first on a grid 2^L times coarser, from a flat start (a uniform pressure
over the whole grid; for a viscoelastic scene, from the relaxed elastic contact solved there
from flat), and each solution, interpolated to the next finer grid, starts the solve there; the finest grid's start is the interpolated solution of the grid twice as
coarse (docs/theory.md §6.7). Nothing here knows the indenter's shape: the coarse problems are
the same scene on coarser cells, so the start works for any profile.

The grids are centred odd grids, n = 2 m + 1 cells of size dx with the centre cell on the
origin; the grid twice as coarse has cells 2 dx and m_c = ceil(m / 2), so that it covers at
least the same domain. The two grids do not nest cell by cell (a fine cell at an odd index
straddles two coarse cells), so the interpolation is bilinear between coarse cell centres,
which keeps a flat pressure flat and the load to O(dx^2) (the solver imposes it exactly).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

#: the coarsest grid of the nested start has at least this many cells across the reference
#: contact diameter 2 a0 (coarser grids no longer resolve a contact)
MIN_CELLS = 8
#: relative tolerance of the coarse solves (only a start: the finest grid's solve is to the
#: scene's tolerance)
COARSE_TOLERANCE = 1e-6

#: solve(n, dx, p_init, delta_init, tolerance) -> (pressure, penetration, solved, active-set
#: iterations) on an n x n grid; "solved": the field solves the discrete problem (converged, or
#: under_resolved: a coarse grid resolves less, and its solution is still the best start)
LevelSolve = Callable[[int, float, FloatArray, float | None, float], tuple[FloatArray, float, bool, int]]


def coarse_grids(n: int, dx: float, cells_across: float) -> list[tuple[int, float]]:
    """The grids of the nested start, coarsest first, without the finest (n, dx) itself.

    ``cells_across`` = 2 a0 / dx on the finest grid; grids are halved while the next
    one keeps at least MIN_CELLS cells across 2 a0.
    """
    grids: list[tuple[int, float]] = []
    m, h, across = (n - 1) // 2, dx, cells_across
    while across / 2.0 >= MIN_CELLS and m >= 2:
        m, h, across = -(-m // 2), 2.0 * h, across / 2.0
        grids.append((2 * m + 1, h))
    return grids[::-1]


def prolong(p: FloatArray, n_fine: int) -> FloatArray:
    """Bilinear interpolation of a coarse (n_c x n_c, cells 2 dx) field to the centres of the n_fine x
    n_fine grid of cells dx, both centred on the origin; zero beyond the coarse grid's outer centres."""
    n_c = p.shape[0]
    m_c, m_f = (n_c - 1) // 2, (n_fine - 1) // 2
    coarse = np.arange(-m_c, m_c + 1, dtype=float)  # coarse centres in units of 2 dx
    fine = np.arange(-m_f, m_f + 1) / 2.0

    def along(a: FloatArray, axis: int) -> FloatArray:
        return np.apply_along_axis(lambda v: np.interp(fine, coarse, v, left=0.0, right=0.0), axis, a)

    return along(along(p, 0), 1)


def flat_start(n: int, Fn: float, dA: float) -> FloatArray:
    """A uniform pressure over the whole n x n grid carrying the load Fn."""
    return np.full((n, n), Fn / (n * n * dA))


def nested_start(
    solve: LevelSolve,
    n: int,
    dx: float,
    cells_across: float,
    Fn: float,
    relaxed: LevelSolve | None = None,
) -> tuple[FloatArray, float | None, list[tuple[int, int, bool]]]:
    """The start for the (n, dx) grid: pressure, penetration, and per coarse level (cells per side,
    active-set iterations, solved).

    ``solve`` is called on each coarse grid, coarsest first, from a flat start there and from the
    interpolated coarser solution above it. With ``relaxed`` (a solve of a symmetric positive
    definite problem, e.g. the elastic contact with the relaxed modulus), the coarsest grid is
    solved by it first, from flat, and its solution starts ``solve`` there: an indefinite
    time-parametric operator (docs/theory.md §7.3) can stall from a flat start where a start near
    the contact converges. A level whose solve fails (no solution of its discrete problem) passes
    on its start (the interpolated coarser field) instead of its result. With no coarse grid (too
    few cells), the start is the ``relaxed`` solution on the grid itself, or flat without one.
    """
    grids = coarse_grids(n, dx, cells_across)
    if not grids:
        p = flat_start(n, Fn, dx * dx)
        if relaxed is None:
            return p, None, []
        solved, d, ok, iterations = relaxed(n, dx, p, None, COARSE_TOLERANCE)
        return (solved, d, [(n, iterations, ok)]) if ok else (p, None, [(n, iterations, ok)])
    p = flat_start(grids[0][0], Fn, grids[0][1] ** 2)
    delta: float | None = None
    levels: list[tuple[int, int, bool]] = []
    if relaxed is not None:
        solved, d, ok, iterations = relaxed(grids[0][0], grids[0][1], p, None, COARSE_TOLERANCE)
        levels.append((grids[0][0], iterations, ok))
        if ok:
            p, delta = solved, d
    for k, (n_c, dx_c) in enumerate(grids):
        if k > 0:
            p = np.clip(prolong(p, n_c), 0.0, None)
        solved, d, ok, iterations = solve(n_c, dx_c, p, delta, COARSE_TOLERANCE)
        levels.append((n_c, iterations, ok))
        if ok:
            p, delta = solved, d
    return np.clip(prolong(p, n), 0.0, None), delta, levels
