"""The phases of a cycle: uniform sets and the uniform lattice that holds a scene's phases.

The periodic method (docs/theory.md §11) interpolates the pressure between uniform
phases; these helpers decide whether a scene's phases are uniform and, when not,
which uniform lattice holds them all.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .scene import PHASE_TOLERANCE

FloatArray = NDArray[np.float64]


def uniform_phases(wt: FloatArray) -> bool:
    """True when the phases are theta_0 + 2 pi k / N, k = 0..N-1 (N >= 4), within PHASE_TOLERANCE."""
    wt = np.asarray(wt, dtype=float)
    if wt.size < 4:
        return False
    grid = wt[0] + 2.0 * np.pi * np.arange(wt.size) / wt.size
    return bool(np.all(np.abs(wt - grid) <= PHASE_TOLERANCE))


#: the automatic phase set: at least this many phases over the cycle ...
LATTICE_MIN = 64
#: ... and at most this many (scene phases on no coarser uniform lattice: set ``periodic_phases``)
LATTICE_MAX = 720


def phase_lattice(wt: FloatArray, requested: int | None = None) -> tuple[FloatArray, NDArray[np.int64]]:
    """The periodic method's own phases, theta_0 + 2 pi k / N, and where the scene's phases lie on them.

    ``requested`` (``[solver] periodic_phases``) sets N; by default the scene's phases
    themselves when they are uniform over the cycle, else the least even N >= LATTICE_MIN
    (up to LATTICE_MAX) whose lattice from the first phase holds every scene phase within
    PHASE_TOLERANCE. Returns the lattice (rad) and the index of each scene phase on it.
    Raises ValueError when no such lattice exists (or ``requested`` does not hold the phases).
    """
    wt = np.asarray(wt, dtype=float)
    if requested is None and uniform_phases(wt):
        return wt.copy(), np.arange(wt.size)
    frac = (wt - wt[0]) / (2.0 * np.pi)
    for N in [requested] if requested is not None else range(LATTICE_MIN, LATTICE_MAX + 1, 2):
        k = np.rint(frac * N)
        if np.all(np.abs(frac * N - k) * 2.0 * np.pi / N <= PHASE_TOLERANCE):
            return wt[0] + 2.0 * np.pi * np.arange(N) / N, np.mod(k, N).astype(np.int64)
    where = (
        f"{requested} uniform phases"
        if requested is not None
        else f"any uniform lattice of at most {LATTICE_MAX}"
    )
    raise ValueError(
        f"solver: method = 'periodic' solves on uniform phases, and the scene's phases lie on {where} "
        "phases from the first one: set [solver] periodic_phases = N (or [phases] n = N)"
    )
