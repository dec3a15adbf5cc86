"""The phases of a cycle: uniform sets and the uniform lattice that holds a scene's phases.

The periodic method (docs/theory.md §11) interpolates the pressure between uniform
phases; these helpers decide whether a scene's phases are uniform and, when not,
which of them lie on the method's uniform lattice.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from .failures import failed_mask
from .results import PhaseRecord
from .scene import PHASE_TOLERANCE, Solver

FloatArray = NDArray[np.float64]


def uniform_phases(wt: FloatArray) -> bool:
    """True when the phases are theta_0 + 2 pi k / N, k = 0..N-1 (N >= 4), within PHASE_TOLERANCE."""
    wt = np.asarray(wt, dtype=float)
    if wt.size < 4:
        return False
    grid = wt[0] + 2.0 * np.pi * np.arange(wt.size) / wt.size
    return bool(np.all(np.abs(wt - grid) <= PHASE_TOLERANCE))


#: the automatic lattice of a scene whose phases are not uniform: this many phases over the cycle
LATTICE_MIN = 64


def phase_lattice(wt: FloatArray, requested: int | None = None) -> tuple[FloatArray, NDArray[np.int64]]:
    """The periodic method's own phases, theta_0 + 2 pi k / N, and where the scene's phases lie on them.

    ``requested`` (``[solver] periodic_phases``) sets N; by default the scene's phases
    themselves when they are uniform over the cycle, else N = LATTICE_MIN from the first scene
    phase. Returns the lattice (rad) and, per scene phase, its index on the lattice (within
    PHASE_TOLERANCE), or -1 for a phase between lattice phases (a satellite, solved after the
    lattice from its memory: docs/theory.md §11.5).
    """
    wt = np.asarray(wt, dtype=float)
    if requested is None and uniform_phases(wt):
        return wt.copy(), np.arange(wt.size)
    N = LATTICE_MIN if requested is None else int(requested)
    frac = (wt - wt[0]) / (2.0 * np.pi)
    k = np.rint(frac * N)
    on = np.abs(frac * N - k) * 2.0 * np.pi / N <= PHASE_TOLERANCE
    return wt[0] + 2.0 * np.pi * np.arange(N) / N, np.where(on, np.mod(k, N), -1).astype(np.int64)


#: the automatic lattice is not refined beyond this many phases (``refined_lattice``): the history's
#: cost grows as N^2 and 512 phases move the indenter 0.012 xi0 per phase
LATTICE_MAX = 512


def refined_lattice(ds, solver: Solver) -> int | None:  # noqa: ANN001
    """The periodic method's next lattice, twice the one of ``ds``, or None (docs/theory.md §11.4).

    Refine when the lattice is automatic (``solver.periodic_phases`` unset), every phase of ``ds``
    converged (or is ``under_resolved``), and the largest estimate of the phase-interpolation error (``mu_error_method``:
    Richardson's twice the difference against twice as many phases on the coarse grid; phases
    failed in a run of the estimate have none, NaN, and are left out) exceeds
    ``solver.phase_tolerance`` times max |mu|, and twice the lattice is at most ``LATTICE_MAX``.
    """
    N = int(ds.attrs["periodic_phases"])
    if solver.periodic_phases is not None or 2 * N > LATTICE_MAX or "mu_error_method" not in ds:
        return None
    if _failed(ds).any():
        return None
    return 2 * N if phase_error(ds) > solver.phase_tolerance else None  # NaN (no estimate): False


def stiff_lattice(ds, solver: Solver) -> int | None:  # noqa: ANN001
    """Twice the lattice of ``ds``, or None: a run in the lattice form of a stiff solid (docs/theory.md
    §11.7) whose own kernel left phases ``oscillatory`` or ``indefinite`` (a phase's own hat is too
    long for its glassy instant response), the lattice automatic and 2N at most ``LATTICE_MAX``."""
    N = int(ds.attrs["periodic_phases"])
    if not str(ds.attrs.get("periodic_form", "")).startswith("lattice"):
        return None
    if solver.periodic_phases is not None or 2 * N > LATTICE_MAX:
        return None
    status = np.asarray(ds["status"].values).astype(str)
    return 2 * N if np.isin(status, ("oscillatory", "indefinite")).any() else None


def phase_error(ds) -> float:  # noqa: ANN001
    """The largest estimated phase-interpolation error of mu over max |mu| (NaN phases left out)."""
    err = np.asarray(ds["mu_error_method"].values)
    if not np.isfinite(err).any():
        return float("nan")
    return float(np.nanmax(err)) / float(np.max(np.abs(ds["mu"].values)))


def _failed(ds) -> np.ndarray:  # noqa: ANN001
    """Phases that failed, an ``under_resolved`` one not counted: its field is the unique solution of
    its discrete problem (docs/theory.md §7.6), and the phase spacing is not what it lacks."""
    return failed_mask(ds) & (np.asarray(ds["status"].values).astype(str) != "under_resolved")


def mirror_sources(wt: np.ndarray, enabled: bool) -> np.ndarray:
    """For each phase, the index of an earlier solved phase at wt - pi (mod 2 pi, within
    ``scene.PHASE_TOLERANCE`` rad), or -1.

    With a symmetric indenter, G(q_x, wt + pi) = G(-q_x, wt) (docs/theory.md §4.5, eq. (T22)),
    so p(x, y, wt + pi) = p(-x, y, wt): the phase need not be solved again.
    """
    src = np.full(wt.size, -1, dtype=np.int64)
    if not enabled:
        return src
    solved = np.zeros(wt.size, dtype=bool)
    for j, w in enumerate(wt):
        earlier = np.flatnonzero(solved[:j])
        near = np.abs(np.angle(np.exp(1j * (w - np.pi - wt[earlier])))) <= PHASE_TOLERANCE
        if near.any():
            src[j] = earlier[np.argmax(near)]  # the first solved phase that matches
        else:
            solved[j] = True
    return src


def mirrored_record(record: PhaseRecord, wt_source: float) -> PhaseRecord:
    """The record of the phase half a cycle later: fields mirrored in x, Ft reversed."""
    s = record.solution
    sol = replace(
        s,
        pressure=s.pressure[::-1].copy(),
        displacement=s.displacement[::-1].copy(),
        gap=s.gap[::-1].copy(),
        contact=s.contact[::-1].copy(),
        iterations=0,
        linear_iterations=0,
        solve_time=0.0,
        message=f"mirrored from wt = {wt_source:.12g} ({s.message})",
    )
    track = None if record.track is None else record.track[::-1].copy()
    return PhaseRecord(solution=sol, Ft=-record.Ft, track=track, mirrored=True, Ft_perp=record.Ft_perp)
