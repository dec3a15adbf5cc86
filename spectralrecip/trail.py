"""The creep-memory trail in real space: its support and the near-trail quadrature (docs/theory.md §6.4).

The trail coordinate is a = x_c(t) - x_c(t'), t' <= t. ``trail_support`` bounds it per phase;
``near_trail`` gives Gauss nodes and weights (C_j included) of the pieces of the trail that sit on
the peak of the elastic kernel (the current position and the turning points), integrated exactly
by ``greens.KernelAssembler``. Re-exported by ``greens``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .influence import _legendre
from .material import Material
from .motion import Motion, Sliding

FloatArray = NDArray[np.float64]

#: relative weight below which the tail of the creep memory is dropped
MEMORY_TOL = 1e-14


def trail_support(motion: Motion, material: Material, wt: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Interval [a_lo, a_hi] holding all but MEMORY_TOL of the trail measure, per phase.

    The trail coordinate is a = x_c(t) - x_c(t'), t' <= t (the past positions of
    the centre seen from the current one); creep memory older than
    tau_j ln(1/MEMORY_TOL) is dropped (a full period at most).
    """
    wt = np.atleast_1d(np.asarray(wt, dtype=float))
    tau_max = max(material.tau)
    span_t = tau_max * np.log(1.0 / MEMORY_TOL)
    if isinstance(motion, Sliding):
        hi = motion.v * span_t
        return np.zeros_like(wt), np.full_like(wt, hi)
    psi_max = min(2.0 * np.pi, motion.omega * span_t)
    psi = np.linspace(0.0, psi_max, 4097)
    a = motion.xi0 * (np.sin(wt)[:, None] - np.sin(wt[:, None] - psi[None, :]))
    lo, hi = a.min(axis=1), a.max(axis=1)
    # the extremes of sin at the turning points inside the window
    for turn, sgn in ((np.pi / 2, 1.0), (-np.pi / 2, -1.0)):
        # theta - psi = turn (mod 2 pi) with 0 <= psi <= psi_max
        p = np.mod(wt - turn, 2.0 * np.pi)
        inside = p <= psi_max
        val = motion.xi0 * (np.sin(wt) - sgn)
        lo = np.where(inside, np.minimum(lo, val), lo)
        hi = np.where(inside, np.maximum(hi, val), hi)
    return lo, hi


def _gauss(edges: FloatArray, order: int = 8) -> tuple[FloatArray, FloatArray]:
    """Composite Gauss-Legendre nodes and weights on the panels given by sorted edges."""
    t, w = _legendre(order)
    lo, hi = edges[:-1], edges[1:]
    keep = hi > lo
    lo, hi = lo[keep], hi[keep]
    mid, half = 0.5 * (hi + lo), 0.5 * (hi - lo)
    return (mid[:, None] + half[:, None] * t).ravel(), (half[:, None] * w).ravel()


def _level_crossings(wt: float, xi0: float, levels: FloatArray) -> FloatArray:
    """psi in [0, 2 pi) where a(psi) = xi0 (sin wt - sin(wt - psi)) equals a level, and the turning points."""
    s = np.sin(wt) - levels / xi0
    s = s[np.abs(s) <= 1.0]
    phi = np.concatenate([np.arcsin(s), np.pi - np.arcsin(s), [np.pi / 2, -np.pi / 2]])
    return np.unique(np.mod(wt - phi, 2.0 * np.pi))


def _memory_breaks(scale: float, upto: float) -> FloatArray:
    """Geometric breakpoints scale * 2^-k near 0, to resolve exp(-s/scale) from its start."""
    b = scale * 2.0 ** -np.arange(1, 13)
    return b[b < upto]


def term_breaks(scales: FloatArray, longest: float, upto: float, fraction: float = 1.0) -> FloatArray:
    """Breakpoints k fraction s_j (k = 1, 2, ...) for each memory scale s_j shorter than ``longest``/
    ``fraction``, while exp(-psi/s_j) is above MEMORY_TOL and below ``upto``: panels as short as each
    term needs where it lives, so that their number grows linearly with the terms instead of the
    shortest term setting the length of every panel of the memory."""
    horizon = np.log(1.0 / MEMORY_TOL)
    out = [
        np.arange(1, int(np.ceil(horizon / fraction)) + 1) * fraction * s
        for s in np.unique(np.asarray(scales, dtype=float))
        if fraction * s < longest
    ]
    b = np.concatenate(out) if out else np.zeros(0)
    return b[b < upto]


def _panel_nodes(cross: FloatArray, lo: float, hi: float, longest: float) -> tuple[FloatArray, FloatArray]:
    """Gauss nodes on [lo, hi], panels broken at the given points and at most ``longest`` long."""
    edges = np.unique(np.concatenate([[lo, hi], cross[(cross > lo) & (cross < hi)]]))
    a = edges[:-1]
    pieces = np.ceil((edges[1:] - a) / longest).astype(np.int64)  # equal sub-panels of each panel
    step = (edges[1:] - a) / pieces
    k = np.arange(pieces.sum()) - np.repeat(np.cumsum(pieces) - pieces, pieces)
    # each panel's points a + k step, k < pieces (as numpy.linspace), then the last edge
    fine = np.append(k * np.repeat(step, pieces) + np.repeat(a, pieces), edges[-1])
    return _gauss(np.unique(fine))


def near_trail(
    motion: Motion, material: Material, wt: float, h: float, reach: float, extent: float
) -> list[tuple[FloatArray, FloatArray, float]]:
    """Pieces of the trail integrated exactly in real space: [(a_g, W_g, a_centre), ...].

    Two kinds of places put a non-smooth trail density right on top of the
    sharp peak of K_el(d + a) for some lattice offset d (a = -d):
    the current position a = 0, where the density jumps (recent past on one
    side, the previous cycle on the other), and the turning points, where it
    has an inverse square-root singularity. Each piece is the part of the
    trail within ``reach`` of such a place (turning points only if
    |a_t| <= extent + reach). Panels break wherever a(psi) crosses a sub-lattice
    point m h, so both the hat functions and K_el(d + a) (kinked at the cell
    edges, odd multiples of h) are smooth on every panel. Weights include C_j.
    """
    C = np.asarray(material.C)
    tau = np.asarray(material.tau)
    horizon = np.log(1.0 / MEMORY_TOL)  # memory older than tau * horizon is dropped
    if isinstance(motion, Sliding):
        t_end = min(reach / motion.v, tau.max() * horizon)
        cross = np.concatenate(
            [
                np.arange(0.0, reach + h / 2, h) / motion.v,
                _memory_breaks(tau.min(), t_end),
                term_breaks(tau, tau.max(), t_end),
            ]
        )
        t, w = _panel_nodes(cross, 0.0, t_end, tau.max())
        weight = w * ((np.exp(-t[:, None] / tau[None, :]) / tau[None, :]) @ C)
        return [(motion.v * t, weight, 0.0)]
    xi0, two_pi = motion.xi0, 2.0 * np.pi
    Xi = motion.omega * tau
    psi_mem = min(two_pi, Xi.max() * horizon)
    longest = min(np.pi / 32, Xi.max())  # shorter terms: their own breakpoints (``term_breaks``)

    def a_of(p: FloatArray) -> FloatArray:
        return xi0 * (np.sin(wt) - np.sin(wt - p))

    def levels(centre: float) -> FloatArray:
        m = np.arange(np.ceil((centre - reach) / h), np.floor((centre + reach) / h) + 1)
        return m * h

    # the current position: recent past [0, psi1] and end of the previous cycle [psi2, 2 pi]
    cross0 = _level_crossings(wt, xi0, levels(0.0))
    out_far = cross0[np.abs(a_of(cross0)) >= reach * (1.0 - 1e-12)]
    if out_far.size and out_far.min() < out_far.max():
        windows = [((0.0, out_far.min()), cross0, 0.0), ((out_far.max(), two_pi), cross0, 0.0)]
        taken = [(0.0, out_far.min()), (out_far.max(), two_pi)]
    else:
        windows, taken = [((0.0, two_pi), cross0, 0.0)], [(0.0, two_pi)]
    # turning points away from the current position, within the offsets in use
    dpsi = np.arccos(max(-1.0, 1.0 - reach / xi0))
    for turn, sgn in ((np.pi / 2, 1.0), (-np.pi / 2, -1.0)):
        psi_t = float(np.mod(wt - turn, two_pi))
        a_t = xi0 * (np.sin(wt) - sgn)
        if abs(a_t) > extent + reach or any(lo <= psi_t <= hi for lo, hi in taken):
            continue
        lo, hi = max(0.0, psi_t - dpsi), min(two_pi, psi_t + dpsi)
        for t_lo, t_hi in taken:  # keep the pieces disjoint
            if t_lo <= lo <= t_hi:
                lo = t_hi
            if t_lo <= hi <= t_hi:
                hi = t_lo
        if hi > lo:
            windows.append(((lo, hi), _level_crossings(wt, xi0, levels(a_t)), a_t))
            taken.append((lo, hi))
    pieces = []
    for (lo, hi), cross, centre in windows:
        hi = min(hi, psi_mem)  # no older than the memory
        if hi <= lo:
            continue
        breaks = [cross, _memory_breaks(Xi.min(), hi), term_breaks(Xi, longest, hi)]
        psi, w = _panel_nodes(np.concatenate(breaks), lo, hi, longest)
        memory = np.exp(-psi[:, None] / Xi[None, :]) / (Xi * -np.expm1(-two_pi / Xi))[None, :]
        pieces.append((a_of(psi), w * (memory @ C), centre))
    return pieces
