"""The contact area, with the contact's edge located inside its edge cells (docs/theory.md §6.8).

A count of the contact cells puts the edge half a cell beyond the centre of every edge cell, so its
error is of the order of the perimeter times Δx/2, and it jumps by a cell whenever the edge
crosses a cell centre. At the edge of a smooth, non-adhesive contact on a half-space (or a layer
thick against a cell) the pressure vanishes like the square root of the distance d to the edge,
p ≈ C √d, so p² is linear in d across the last cells and its zero, extrapolated from an edge cell
and the contact cell behind it, locates the edge (T103). Where that does not hold (the two cells'
pressures do not decrease towards the edge, the edge cell has no contact cell behind it, or a layer
is so thin that the edge is linear at the scale of a cell) the edge stays half a cell out, as in
the count, and counts as unlocated (``unlocated_edges``, the area's share of (T53)).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .material import Material

__all__ = ["EDGE_LAYER_CELLS", "contact_area", "edge_offsets", "square_root_edge", "unlocated_edges"]

#: a layer thinner than this many cells has a linear edge at the cell scale (Winkler-like, §1.6):
#: its edges are not located inside the cells
EDGE_LAYER_CELLS = 4.0


def square_root_edge(material: Material, dx: float) -> bool:
    """Is the pressure's edge a square root at the scale of a cell dx (length)? Yes on a half-space
    (or half-plane) and on a layer at least ``EDGE_LAYER_CELLS`` cells thick (docs/theory.md §6.8)."""
    h = material.thickness
    return h is None or h >= EDGE_LAYER_CELLS * dx


def _shift(a: NDArray, step: int, axis: int, periodic: bool, fill: float | bool) -> NDArray:
    """``a`` moved by ``step`` cells along ``axis``: b[i] = a[i - step], wrapped on a periodic
    lattice, else filled with ``fill`` at the border."""
    if periodic:
        return np.roll(a, step, axis=axis)
    out = np.full_like(a, fill)
    src = [slice(None)] * a.ndim
    dst = [slice(None)] * a.ndim
    if step > 0:
        src[axis], dst[axis] = slice(None, -step), slice(step, None)
    else:
        src[axis], dst[axis] = slice(-step, None), slice(None, step)
    out[tuple(dst)] = a[tuple(src)]
    return out


def edge_offsets(
    p: NDArray[np.float64],
    contact: NDArray[np.bool_],
    axis: int,
    direction: int,
    periodic: bool = False,
    locate: bool = True,
) -> NDArray[np.float64]:
    """Per cell: where the contact's edge lies beyond the cell's centre towards ``direction`` (±1)
    along ``axis``, in cells, for the contact cells whose neighbour on that side is out of contact;
    NaN for all other cells.

    With p_0 at the edge cell and p_1 at the contact cell behind it (−``direction``), the zero of
    p² extrapolated linearly is s = p_0² / (p_1² − p_0²) cells beyond the edge cell's centre
    (T103), clipped to [0, 1] (the neighbour's centre is out of contact). Where p_1 ≤ p_0, where
    there is no contact cell behind, or with ``locate`` False (``square_root_edge``), s = 1/2: the
    count's edge.
    """
    return _offsets(p, contact, axis, direction, periodic, locate)[0]


def _offsets(
    p: NDArray[np.float64],
    contact: NDArray[np.bool_],
    axis: int,
    direction: int,
    periodic: bool,
    locate: bool,
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """``edge_offsets`` and the mask of the edge cells whose edge it located (the others: 1/2)."""
    c = np.asarray(contact, dtype=bool)
    p = np.asarray(p, dtype=float)
    ahead = _shift(c, -direction, axis, periodic, False)
    behind = _shift(c, direction, axis, periodic, False)
    p1 = _shift(p, direction, axis, periodic, 0.0)
    edge = c & ~ahead
    falls = edge & behind & (p1 > p) & locate
    s = np.full(p.shape, np.nan)
    s[edge] = 0.5
    q0, q1 = np.square(p[falls]), np.square(p1[falls])
    s[falls] = np.clip(q0 / (q1 - q0), 0.0, 1.0)
    return s, falls


def contact_area(
    p: NDArray[np.float64],
    contact: NDArray[np.bool_],
    dx: float,
    dy: float | None = None,
    periodic: bool = False,
    locate: bool = True,
) -> float:
    """The contact area (length², or a line contact's width when ``dy`` is None), edges inside
    the cells (T104).

    ``p`` and ``contact`` are a phase's pressure and contact mask on the cells, shape (nx, ny), or
    (nx,) / (nx, 1) for a line contact. Along each axis the count's width of every row is corrected
    by (s − 1/2) Δ at each of its ends (``edge_offsets``); in 2D the area is the mean of the rows'
    sum along x and the columns' sum along y, so that no direction is favoured. On a ``periodic``
    lattice neighbours wrap; ``locate`` False gives the cell count.
    """
    c, p = _shaped(p, contact, dy is None)
    axes = (0,) if dy is None else (0, 1)
    corr = [np.nansum(edge_offsets(p, c, axis, d, periodic, locate) - 0.5) for axis in axes for d in (1, -1)]
    if dy is None:
        return float(dx * (c.sum() + sum(corr)))
    return float(dx * dy * (c.sum() + 0.5 * sum(corr)))


def unlocated_edges(
    p: NDArray[np.float64],
    contact: NDArray[np.bool_],
    line: bool = False,
    periodic: bool = False,
    locate: bool = True,
) -> float:
    """The contact area's uncertainty from the edges that (T103) did not locate, in cells (of area
    Δx Δy, or of width Δx for a line): half a cell for each such end of a row, and in 2D a quarter,
    since (T104) averages the two directions (docs/theory.md §12, (T53))."""
    c, p = _shaped(p, contact, line)
    n = 0
    for axis in (0,) if line else (0, 1):
        for direction in (1, -1):
            s, located = _offsets(p, c, axis, direction, periodic, locate)
            n += int(np.count_nonzero(~np.isnan(s) & ~located))
    return (0.5 if line else 0.25) * n


def _shaped(
    p: NDArray[np.float64], contact: NDArray[np.bool_], line: bool
) -> tuple[NDArray[np.bool_], NDArray[np.float64]]:
    c, q = np.asarray(contact, dtype=bool), np.asarray(p, dtype=float)
    return (c.reshape(-1), q.reshape(-1)) if line else (c, q)
