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
#: mean length of the segments above which ``_segment_unique`` sorts them one by one (else in one
#: padded array): the whole trail of a line's phase (thousands of crossings) against the near pieces
LONG_SEGMENTS = 1024
#: Gauss-Legendre nodes per panel of the near trail
GAUSS_ORDER = 8


def trail_support(motion: Motion, material: Material, wt: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Interval [a_lo, a_hi] holding all but MEMORY_TOL of the trail measure, per phase.

    The trail coordinate is a = x_c(t) - x_c(t'), t' <= t (the past positions of
    the centre seen from the current one); creep memory older than
    tau_j ln(1/MEMORY_TOL) is dropped (a full period at most; a memory of a whole cycle gives the
    closed form (T101), docs/theory.md §13.11).
    """
    wt = np.atleast_1d(np.asarray(wt, dtype=float))
    tau_max = max(material.tau)
    span_t = tau_max * np.log(1.0 / MEMORY_TOL)
    if isinstance(motion, Sliding):
        hi = motion.v * span_t
        return np.zeros_like(wt), np.full_like(wt, hi)
    psi_max = min(2.0 * np.pi, motion.omega * span_t)
    if psi_max == 2.0 * np.pi:
        # a whole cycle of memory holds both turning points, and the sampled values below never pass
        # theirs (|sin| <= 1, rounding monotone): the extremes are xi0 (sin wt -+ 1), the same numbers
        return motion.xi0 * (np.sin(wt) - 1.0), motion.xi0 * (np.sin(wt) - -1.0)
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
    nodes, weights, _ = _gauss_panels(edges[:-1], edges[1:], order)
    return nodes, weights


def _gauss_panels(
    lo: FloatArray, hi: FloatArray, order: int = 8
) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
    """Gauss-Legendre nodes and weights on the panels [lo_k, hi_k] (panel by panel, ``order`` each),
    the empty panels (hi <= lo) left out: returns the nodes, the weights and the panels kept."""
    t, w = _legendre(order)
    keep = hi > lo
    lo, hi = lo[keep], hi[keep]
    mid, half = 0.5 * (hi + lo), 0.5 * (hi - lo)
    return (mid[:, None] + half[:, None] * t).ravel(), (half[:, None] * w).ravel(), keep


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
    """Gauss nodes on [lo, hi], panels broken at the given points and at most ``longest`` long
    (``_panels_many`` of the one window)."""
    owner = np.zeros(cross.size, dtype=np.int64)
    nodes, weights, _ = _panels_many(
        cross, owner, np.array([lo], dtype=float), np.array([hi], dtype=float), longest
    )
    return nodes, weights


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
    A reciprocating motion's pieces are those of ``near_trails`` at the single phase.
    """
    if not isinstance(motion, Sliding):
        return near_trails(motion, material, np.array([wt], dtype=float), h, reach, extent)[0]
    C = np.asarray(material.C)
    tau = np.asarray(material.tau)
    horizon = np.log(1.0 / MEMORY_TOL)  # memory older than tau * horizon is dropped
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


def near_trails(
    motion: Motion, material: Material, wt: FloatArray, h: float, reach: float, extent: float
) -> list[list[tuple[FloatArray, FloatArray, float]]]:
    """``near_trail`` at every phase of ``wt`` (rad), per phase its list of pieces.

    For a reciprocating motion the phases are taken together (one array operation for all of them
    where a phase alone takes one; docs/theory.md §6.4): the same operations on the same numbers,
    element by element, so that each phase's nodes and weights are those of the phase alone, bit
    for bit (``tests/test_near_trail.py``); steady sliding, phase by phase.
    """
    wt = np.atleast_1d(np.asarray(wt, dtype=float))
    if isinstance(motion, Sliding):
        return [near_trail(motion, material, w, h, reach, extent) for w in wt]
    return _reciprocating_pieces(motion, material, wt, h, reach, extent)


def _segment_unique(values: FloatArray, seg: NDArray[np.int64]) -> tuple[FloatArray, NDArray[np.int64]]:
    """``numpy.unique`` of each segment (the values with the same ``seg``), flat: the sorted distinct
    values of segment 0, then of segment 1, ..., and their segments. Short segments are the rows of
    one padded array sorted along its rows (one sort call for all of them); long ones are sorted one
    by one (``LONG_SEGMENTS``)."""
    if values.size == 0:
        return values, seg
    counts = np.bincount(seg)
    if values.size > LONG_SEGMENTS * counts.size:  # long segments: one sort each
        parts = [np.unique(values[seg == k]) for k in range(counts.size)]
        return np.concatenate(parts), np.repeat(np.arange(counts.size), [q.size for q in parts])
    order = np.argsort(seg, kind="stable")
    starts = np.cumsum(counts) - counts
    rows = seg[order]
    padded = np.full((counts.size, int(counts.max())), np.inf)
    padded[rows, np.arange(values.size) - starts[rows]] = values[order]
    padded.sort(axis=1)
    keep = np.arange(padded.shape[1])[None, :] < counts[:, None]
    keep[:, 1:] &= padded[:, 1:] != padded[:, :-1]
    return padded[keep], np.broadcast_to(np.arange(counts.size)[:, None], padded.shape)[keep]


def _levels(centre: float, reach: float, h: float) -> FloatArray:
    """The sub-lattice points m h within ``reach`` of ``centre``."""
    m = np.arange(np.ceil((centre - reach) / h), np.floor((centre + reach) / h) + 1)
    return m * h


def _crossings(wt: FloatArray, xi0: float, levels: list[FloatArray]) -> tuple[FloatArray, NDArray[np.int64]]:
    """Per item k, psi in [0, 2 pi) where a(psi) = xi0 (sin wt_k - sin(wt_k - psi)) equals one of
    ``levels[k]``, and the turning points: flat, sorted and distinct per item, with the items."""
    sizes = np.array([lv.size for lv in levels], dtype=np.int64)
    item = np.repeat(np.arange(wt.size), sizes)
    s = np.sin(wt)[item] - np.concatenate(levels) / xi0
    inside = np.abs(s) <= 1.0
    s, item = s[inside], item[inside]
    asin = np.arcsin(s)
    ends = np.arange(wt.size)
    phi = np.concatenate([asin, np.pi - asin, np.full(wt.size, np.pi / 2), np.full(wt.size, -np.pi / 2)])
    item = np.concatenate([item, item, ends, ends])
    return _segment_unique(np.mod(wt[item] - phi, 2.0 * np.pi), item)


def _panels_many(
    cross: FloatArray, owner: NDArray[np.int64], lo: FloatArray, hi: FloatArray, longest: float
) -> tuple[FloatArray, FloatArray, NDArray[np.int64]]:
    """``_panel_nodes`` of many windows at once: window k is [lo_k, hi_k] with the break points
    ``cross[owner == k]``; returns the Gauss nodes, weights and their windows (window by window)."""
    nwin = lo.size
    inside = (cross > lo[owner]) & (cross < hi[owner])
    wins = np.arange(nwin)
    edges, eg = _segment_unique(
        np.concatenate([lo, hi, cross[inside]]), np.concatenate([wins, wins, owner[inside]])
    )
    pair = eg[1:] == eg[:-1]
    a, b, pg = edges[:-1][pair], edges[1:][pair], eg[:-1][pair]
    pieces = np.ceil((b - a) / longest).astype(np.int64)  # equal sub-panels of each panel
    if np.all(pieces == 1):  # the points a + 0 step are the edges themselves
        fine, fg = edges, eg
    else:
        step = (b - a) / pieces
        k = np.arange(pieces.sum()) - np.repeat(np.cumsum(pieces) - pieces, pieces)
        last = np.flatnonzero(np.append(eg[1:] != eg[:-1], True))  # each window's last edge
        # each panel's points a + k step, k < pieces (as numpy.linspace), then the last edge
        fine, fg = _segment_unique(
            np.concatenate([k * np.repeat(step, pieces) + np.repeat(a, pieces), edges[last]]),
            np.concatenate([np.repeat(pg, pieces), eg[last]]),
        )
    pair = fg[1:] == fg[:-1]
    nodes, weights, keep = _gauss_panels(fine[:-1][pair], fine[1:][pair], GAUSS_ORDER)
    return nodes, weights, np.repeat(fg[:-1][pair][keep], GAUSS_ORDER)


def _reciprocating_pieces(
    motion: Motion, material: Material, wt: FloatArray, h: float, reach: float, extent: float
) -> list[list[tuple[FloatArray, FloatArray, float]]]:
    """``near_trails`` of a reciprocating motion: the windows of each phase (the current position,
    the turning points), then the level crossings, panels, nodes and weights of all windows at once."""
    C = np.asarray(material.C)
    tau = np.asarray(material.tau)
    horizon = np.log(1.0 / MEMORY_TOL)  # memory older than tau * horizon is dropped
    xi0, two_pi = motion.xi0, 2.0 * np.pi
    Xi = motion.omega * tau
    psi_mem = min(two_pi, Xi.max() * horizon)
    longest = min(np.pi / 32, Xi.max())  # shorter terms: their own breakpoints (``term_breaks``)
    sin_wt = np.sin(wt)

    def a_of(p: FloatArray, w: FloatArray, s: FloatArray) -> FloatArray:
        return xi0 * (s - np.sin(w - p))

    # the current position: recent past [0, psi1] and end of the previous cycle [psi2, 2 pi]
    cross0, g0 = _crossings(wt, xi0, [_levels(0.0, reach, h)] * wt.size)
    far0 = np.abs(a_of(cross0, wt[g0], sin_wt[g0])) >= reach * (1.0 - 1e-12)
    bounds = np.searchsorted(g0, np.arange(wt.size + 1))
    dpsi = np.arccos(max(-1.0, 1.0 - reach / xi0))
    windows: list[tuple[int, float, float, int, float]] = []  # (phase, lo, hi, crossings, centre)
    turns: list[tuple[int, float]] = []  # the turning points' level crossings: (phase, a_t)
    for i in range(wt.size):
        out_far = cross0[bounds[i] : bounds[i + 1]][far0[bounds[i] : bounds[i + 1]]]
        if out_far.size and out_far.min() < out_far.max():
            taken = [(0.0, out_far.min()), (out_far.max(), two_pi)]
        else:
            taken = [(0.0, two_pi)]
        windows += [(i, lo, hi, -1, 0.0) for lo, hi in taken]
        # turning points away from the current position, within the offsets in use
        for turn, sgn in ((np.pi / 2, 1.0), (-np.pi / 2, -1.0)):
            psi_t = float(np.mod(wt[i] - turn, two_pi))
            a_t = xi0 * (sin_wt[i] - sgn)
            if abs(a_t) > extent + reach or any(lo <= psi_t <= hi for lo, hi in taken):
                continue
            lo, hi = max(0.0, psi_t - dpsi), min(two_pi, psi_t + dpsi)
            for t_lo, t_hi in taken:  # keep the pieces disjoint
                if t_lo <= lo <= t_hi:
                    lo = t_hi
                if t_lo <= hi <= t_hi:
                    hi = t_lo
            if hi > lo:
                windows.append((i, lo, hi, len(turns), a_t))
                turns.append((i, a_t))
                taken.append((lo, hi))
    if turns:
        phase_t = np.array([i for i, _ in turns])
        cross_t, g_t = _crossings(wt[phase_t], xi0, [_levels(a_t, reach, h) for _, a_t in turns])
        bounds_t = np.searchsorted(g_t, np.arange(len(turns) + 1))
    windows = [(i, lo, min(hi, psi_mem), k, c) for i, lo, hi, k, c in windows]  # no older than the memory
    windows = [win for win in windows if win[2] > win[1]]
    out: list[list[tuple[FloatArray, FloatArray, float]]] = [[] for _ in range(wt.size)]
    if not windows:
        return out
    # each window's break points: its level crossings, the memory's and the terms' breakpoints
    extra = np.concatenate([_memory_breaks(Xi.min(), np.inf), term_breaks(Xi, longest, np.inf)])
    cross, owner = [], []
    for k, (i, _, _, t, _) in enumerate(windows):
        c = cross0[bounds[i] : bounds[i + 1]] if t < 0 else cross_t[bounds_t[t] : bounds_t[t + 1]]
        cross += [c, extra]
        owner.append(np.full(c.size + extra.size, k))
    lo = np.array([win[1] for win in windows], dtype=float)
    hi = np.array([win[2] for win in windows], dtype=float)
    psi, w, node_win = _panels_many(
        np.concatenate(cross),
        np.concatenate(owner),
        lo,
        hi,
        longest,
    )
    phase = np.array([win[0] for win in windows], dtype=np.int64)[node_win]
    a_all = a_of(psi, wt[phase], sin_wt[phase])
    memory = np.exp(-psi[:, None] / Xi[None, :]) / (Xi * -np.expm1(-two_pi / Xi))[None, :]
    cuts = np.searchsorted(node_win, np.arange(len(windows) + 1))
    for k, (i, _, _, _, centre) in enumerate(windows):
        s, e = cuts[k], cuts[k + 1]
        out[i].append((a_all[s:e].copy(), w[s:e] * (memory[s:e].copy() @ C), centre))
    return out


#: phases whose near-trail pieces are computed together (``PhasePieces``). Measured once on the shared
#: machine, the 32 solved phases of the paper's loop at 32 cells: the near pieces 2.0 ms in blocks of
#: 16 against 7.0 ms phase by phase; a line's whole trail (thousands of nodes a phase) gains nothing
#: from blocks (11.3 ms in blocks of 4, 12.5 ms in blocks of 16, against 11.0 ms phase by phase)
PHASE_CHUNK = 16


class PhasePieces:
    """``near_trails`` of a run's phases ``wt`` (rad), taken on demand ``chunk`` phases at a time
    (the block of the phase asked for); the last block is kept. ``pieces(i)``: phase i's."""

    def __init__(
        self,
        motion: Motion,
        material: Material,
        wt: FloatArray,
        h: float,
        reach: float,
        extent: float,
        chunk: int = PHASE_CHUNK,
    ) -> None:
        self.motion, self.material = motion, material
        self.wt = np.atleast_1d(np.asarray(wt, dtype=float))
        self.h, self.reach, self.extent = h, reach, extent
        self.chunk = int(chunk)
        self._first = -1
        self._block: list[list[tuple[FloatArray, FloatArray, float]]] = []

    def __call__(self, i: int) -> list[tuple[FloatArray, FloatArray, float]]:
        if not self._first <= i < self._first + len(self._block):
            self._first = (i // self.chunk) * self.chunk
            self._block = near_trails(
                self.motion,
                self.material,
                self.wt[self._first : self._first + self.chunk],
                self.h,
                self.reach,
                self.extent,
            )
        return self._block[i - self._first]
