"""The contact area, with the contact's edge located inside its edge cells (docs/theory.md §6.8).

A count of the contact cells puts the edge half a cell beyond the centre of every edge cell, so its
error is of the order of the perimeter times Δx/2, and it jumps by a cell whenever the edge
crosses a cell centre. At the edge of a smooth, non-adhesive contact on a half-space (or a layer
thick against a cell) the pressure vanishes like the square root of the distance d to the edge,
p ≈ C √d, so p² is linear in d across the last cells and its zero, extrapolated from an edge cell
and the contact cell behind it, locates the edge (T103). Where that does not hold (the two cells'
pressures do not decrease towards the edge, the edge cell has no contact cell behind it, or a layer
is so thin that the edge is linear at the scale of a cell) the edge stays half a cell out, as in
the count, with half a cell of uncertainty (the area's share of (T53), (T105)).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .material import Material

__all__ = ["EDGE_LAYER_CELLS", "contact_area", "edge_offsets", "phase_area", "square_root_edge"]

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
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``edge_offsets`` and, per edge cell, the uncertainty of its offset in cells (T105): 1/2 where
    the edge is not located or (T103) put it past the neighbour's centre (clipped: the square-root
    law has failed there), 0 where it is located (its second-order error is left to the grid
    halving of (T53))."""
    c = np.asarray(contact, dtype=bool)
    p = np.asarray(p, dtype=float)
    ahead = _shift(c, -direction, axis, periodic, False)
    behind = _shift(c, direction, axis, periodic, False)
    p1 = _shift(p, direction, axis, periodic, 0.0)
    edge = c & ~ahead
    falls = edge & behind & (p1 > p) & locate
    s = np.full(p.shape, np.nan)
    err = np.full(p.shape, np.nan)
    s[edge], err[edge] = 0.5, 0.5
    q0, q1 = np.square(p[falls]), np.square(p1[falls])
    raw = q0 / (q1 - q0)
    s[falls] = np.clip(raw, 0.0, 1.0)
    err[falls] = np.where(raw <= 1.0, 0.0, 0.5)
    return s, err


def contact_area(
    p: NDArray[np.float64],
    contact: NDArray[np.bool_],
    dx: float,
    dy: float | None = None,
    periodic: bool = False,
    locate: bool = True,
) -> tuple[float, float]:
    """The contact area (length², or a line contact's width when ``dy`` is None), edges inside
    the cells (T104), and its uncertainty from the edges known only to their cell (T105), same units.

    ``p`` and ``contact`` are a phase's pressure and contact mask on the cells, shape (nx, ny), or
    (nx,) / (nx, 1) for a line contact. Along each axis the count's width of every row is corrected
    by (s − 1/2) Δ at each of its ends (``edge_offsets``); in 2D the area is the mean of the rows'
    sum along x and the columns' sum along y, so that no direction is favoured, and each end's
    uncertainty counts half. On a ``periodic`` lattice neighbours wrap; ``locate`` False
    (``square_root_edge``) gives the cell count, with half a cell of uncertainty at every end.
    """
    line = dy is None
    c, q = _shaped(p, contact, line)
    corr = err = 0.0
    for axis in (0,) if line else (0, 1):
        for direction in (1, -1):
            s, ds = _offsets(q, c, axis, direction, periodic, locate)
            corr += float(np.nansum(s - 0.5))
            err += float(np.nansum(ds))
    cell = dx if line else dx * dy
    weight = 1.0 if line else 0.5
    return cell * (c.sum() + weight * corr), cell * weight * err


def phase_area(
    p: NDArray[np.float64],
    contact: NDArray[np.bool_],
    material: Material,
    dx: float,
    dy: float | None = None,
    periodic: bool = False,
) -> tuple[float, float]:
    """``contact_area`` of a phase of a scene's solid: the edges located where the solid's edge is a
    square root at the cell scale (``square_root_edge``), and not on a ``periodic`` lattice (a rough
    surface's patches are a few cells across: there the area is the cell count, as its
    ``area_fraction`` and the packages it is compared with; docs/theory.md §6.8). The one entry
    point of the package's results (the Dataset, the march's lab cells, the command line's table)."""
    locate = square_root_edge(material, dx) and not periodic
    return contact_area(p, contact, dx, dy, periodic, locate)


def _shaped(
    p: NDArray[np.float64], contact: NDArray[np.bool_], line: bool
) -> tuple[NDArray[np.bool_], NDArray[np.float64]]:
    """The contact mask and pressure as arrays, a line contact's as one row (nx,)."""
    c, q = np.asarray(contact, dtype=bool), np.asarray(p, dtype=float)
    return (c.reshape(-1), q.reshape(-1)) if line else (c, q)
