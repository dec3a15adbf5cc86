"""The outcome of a contact solve at one phase: its statuses, the solution and its checks.

Every solution is checked from its returned field alone (a fresh operator application): the
load, the least pressure, the least gap out of contact, the complementarity, the linear residual
on the contact set, and the cell-to-cell alternation (odd-even modes, stripes) that solves the
discrete equations but not the physics; an alternating solution on a contact set where the
operator is positive definite is ``under_resolved`` (docs/theory.md §7.5, §7.6).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

FloatArray = NDArray[np.float64]

#: active-set iterations without fewer violating cells than the best so far: stagnation
STALL_ITERATIONS = 15


#: largest contact set whose symmetric part is diagnosed by a dense eigenvalue solve (and
#: largest region of the Fischer-Burmeister fallback)
DIAGNOSE_LIMIT = 2500


#: largest contact set whose operator is tested for definiteness (Cholesky of the dense symmetric
#: part, 0.8 GB at this size) when a solution alternates (``_definite``)
DEFINITE_LIMIT = 10000


#: a least relative eigenvalue below -INDEFINITE_MARGIN counts as indefinite (not round-off)
INDEFINITE_MARGIN = 1e-10


#: largest accepted cell-to-cell alternating amplitude of the pressure inside the contact,
#: relative to max p (``odd_even_amplitude``): the discrete equations allow the grid-scale mode,
#: the physics does not (measured values: benchmarks/convergence_range.md)
ODD_EVEN_LIMIT = 0.05


#: cells next to the contact edge left out of the odd-even measure: a steep edge rings there in
#: every discretisation (the exact march at Einf/E0 = 1000 on 12 cells: 0.27 at the edge)
EDGE_CELLS = 2


#: a contact counts as broken into stripes (``contact_gaps``) with this many gaps on one line, or
#: with two or more gaps on this share of the lines crossing it. Measured: two pinched lobes (the
#: paper's case, wt = -0.34 pi) 2 gaps on 5% of the lines; stripes (Xi = 0.3, 16 cells) 2 gaps on
#: 60%; the spurious contact of Xi = 0.1, 32 cells, wt = -0.4375 pi, 14 gaps
STRIPE_GAPS = 3


STRIPE_SHARE = 0.25


#: ... and on at least this many lines (a contact a few cells wide, e.g. the glassy contact of the
#: march at Einf/E0 = 1e3 on 12 cells, has 2 such lines of 6)
STRIPE_LINES = 4


#: outcomes of a phase solve (PhaseSolution.status, the Dataset's ``status``)
STATUSES = {
    "converged": "contact set stable and the checks passed",
    "max_iterations": "no stable contact set within [solver] max_iterations",
    "stagnation": f"no fewer violating cells in {STALL_ITERATIONS} active-set iterations",
    "cycling": "the active set returned to an earlier set (no unique solution found)",
    "linear_solve_failed": "the linear system on a contact set could not be solved (GMRES and LU)",
    "time_limit": "the phase exceeded [solver] time_limit seconds",
    "empty_contact": "the contact set became empty",
    "checks_failed": "the iteration stopped but a check failed (gap, pressure, load, complementarity)",
    "oscillatory": "the discrete equations are solved but the solution alternates cell to cell "
    f"(odd-even amplitude > {ODD_EVEN_LIMIT:g} of max p inside the contact, or a contact in stripes), "
    "and the operator on the contact set is not positive definite (or too large to test): a spurious "
    "grid-scale mode, not a solution of the physics; refine the grid or use the march",
    "under_resolved": "the solution alternates cell to cell as for 'oscillatory', but the operator on the "
    "contact set is positive definite: the discrete problem is well posed and the alternation is the "
    "grid's rendering of a leading-edge pressure layer thinner than a cell (docs/theory.md §7.6) or, "
    "just after a reversal, of a feature of the front whose cause is not identified (§7.8); not a "
    "resolved solution: refine the grid (just after a reversal, or use method = \"periodic\")",
    "not_positive_definite": "CG met a direction of non-positive curvature",
    "indefinite": "no solution found, and the operator on the last contact set is not positive "
    "definite, so a solution need not exist or be unique: use the exact march",
    "periodic_not_reached": "march or periodic: the periodic state was not reached within [solver] max_cycles",
    "history_failed": "periodic: another phase of the coupled cycle failed, so this phase's history "
    "(the memory of the other phases) is not a solution",
    "step_failed": "march: a contact solve between the reported phases failed in the last cycle",
}


#: statuses whose field solves the discrete problem (for a start or a reference, not an answer:
#: an under_resolved field is still a failed phase)
SOLVED = ("converged", "under_resolved")


@dataclass
class PhaseSolution:
    """Solution and diagnostics of the contact problem at one phase.

    ``status`` names the outcome: "converged", or why not (see ``STATUSES``).
    ``load_error`` is |sum p dA - Fn| / Fn; ``min_pressure`` is in units of the
    mean Hertz pressure Fn/(pi a0^2); ``min_gap`` (over the cells out of
    contact) and ``complementarity`` (sum p |g| dA / (Fn a0^2/R)) in units of
    the Hertz penetration scale a0^2/R, as is ``linear_residual``, max |gap| over
    the contact cells: the residual of the linear equations u = delta - h there,
    from a fresh operator application (``_finish``).
    """

    pressure: FloatArray
    displacement: FloatArray
    gap: FloatArray
    contact: NDArray[np.bool_]
    penetration: float
    converged: bool
    iterations: int
    linear_iterations: int
    load_error: float
    min_pressure: float
    min_gap: float
    complementarity: float
    solve_time: float
    message: str
    status: str = "converged"
    odd_even: float = 0.0
    linear_residual: float = 0.0


def _alternation(P: FloatArray) -> FloatArray:
    """Cell-to-cell alternating amplitude along axis 0 where P zigzags at three cells in a row.

    |P[i-1] - 2 P[i] + P[i+1]| / 4 where P rises, falls, rises and falls over five
    cells (or the reverse: the grid's shortest wavelength), the least of the three
    extrema's values, so that a kink or a resolved double peak (one dip between two
    maxima) does not count; 0 elsewhere.
    """
    out = np.zeros(P.shape)
    d = np.diff(P, axis=0)
    zig = d[:-1] * d[1:] < 0.0  # a local extremum at cell i + 1
    a = np.where(zig, 0.25 * np.abs(d[1:] - d[:-1]), 0.0)
    run = np.minimum(np.minimum(a[:-2], a[1:-1]), a[2:])  # extrema at i + 1, i + 2, i + 3
    out[2:-2] = run
    return out


def odd_even_amplitude(p: FloatArray) -> float:
    """Largest cell-to-cell alternating component of the pressure inside the contact, relative to max p.

    Measured along x and y (``_alternation``) at the cells at least ``EDGE_CELLS``
    from the edge of the contact: a steep contact edge (a glassy leading edge, or a
    sub-cell boundary layer) rings over a cell or two in every discretisation, the
    exact march included; a pattern that runs through the contact is the grid's
    shortest mode, not the physics.
    """
    top = float(np.max(p)) if p.size else 0.0
    if top <= 0.0:
        return 0.0
    if p.ndim == 2 and p.shape[1] == 1:  # a single row (a line contact): eroded along x only
        interior = _eroded_row(p[:, 0] > 0, EDGE_CELLS)[:, None]
    else:
        interior = ndimage.binary_erosion(p > 0, iterations=EDGE_CELLS)
    amp = np.maximum(_alternation(p), _alternation(p.T).T)
    return float(amp[interior].max()) / top if interior.any() else 0.0


def _eroded_row(c: NDArray[np.bool_], cells: int) -> NDArray[np.bool_]:
    """The cells of a row with every cell within ``cells`` of them in the set (outside the row: not):
    ``ndimage.binary_erosion`` of the row ``cells`` times, by a running count."""
    count = np.concatenate([[0], np.cumsum(np.concatenate([np.zeros(cells, int), c, np.zeros(cells, int)]))])
    return count[2 * cells + 1 :] - count[: -2 * cells - 1] == 2 * cells + 1


def contact_gaps(contact: NDArray[np.bool_]) -> tuple[int, int, float]:
    """Gaps inside the contact along lines in x and y: the most on one line, and (in the direction
    where they are most) the number and the fraction of the lines crossing the contact with two or more.

    A smooth indenter's contact crosses a line once, or twice where two lobes meet; where
    the outline is pinched and concave a few lines cross it three times. A contact broken
    into stripes or a checkerboard (1010..., 110011...) has many gaps on most lines.
    """
    c = np.asarray(contact, dtype=bool)
    most, lines, share = 0, 0, 0.0
    for C in (c, c.T):
        runs = np.sum(C[1:] & ~C[:-1], axis=0) + C[0]  # runs of contact along axis 0, per line
        crossing = runs > 0
        if not crossing.any():
            continue
        gaps = runs[crossing] - 1
        most = max(most, int(gaps.max()))
        if np.sum(gaps >= 2) > lines:
            lines, share = int(np.sum(gaps >= 2)), float(np.mean(gaps >= 2))
    return most, lines, share


def striped(contact: NDArray[np.bool_]) -> bool:
    """The contact is broken into stripes: ``STRIPE_GAPS`` gaps on a line, or two or more gaps on
    at least ``STRIPE_LINES`` lines making ``STRIPE_SHARE`` of those crossing it."""
    return _striped(*contact_gaps(contact))


def _striped(most: int, lines: int, share: float) -> bool:
    return most >= STRIPE_GAPS or (lines >= STRIPE_LINES and share >= STRIPE_SHARE)


def _bounding_box(active: NDArray[np.bool_], margin: int = 0) -> tuple[slice, slice]:
    """Slices of the bounding box of a non-empty set, grown by ``margin`` cells (clipped to the grid)."""
    rows, cols = np.flatnonzero(active.any(axis=1)), np.flatnonzero(active.any(axis=0))
    return (
        slice(max(0, int(rows[0]) - margin), min(active.shape[0], int(rows[-1]) + margin + 1)),
        slice(max(0, int(cols[0]) - margin), min(active.shape[1], int(cols[-1]) + margin + 1)),
    )


def _finish(
    p: FloatArray,
    delta: float,
    op: Callable[[FloatArray], FloatArray],
    hs: FloatArray,
    scales: tuple[float, float, float, float],
    converged: bool,
    message: str,
    iterations: tuple[int, int],
    thresholds: tuple[float, float, float, float],
    t0: float,
    status: str,
    check_stripes: bool = True,
) -> PhaseSolution:
    """The solution with its checks, from the returned field alone (a fresh operator application).

    ``status`` is the iteration's reason for stopping when it did not converge; the
    result's status is "converged" if the checks pass, "checks_failed" if the
    iteration converged but a check failed, else ``status``.

    ``scales`` = (pressure_scale, length_scale, dA, Fn); ``thresholds`` are the
    largest accepted (negative gap, relative tensile pressure, load error,
    complementarity): a converged iteration that fails one is reported as not converged.
    ``check_stripes``: a contact broken into stripes (``striped``) also fails (smooth indenters).
    """
    pressure_scale, length_scale, dA, Fn = scales
    load = Fn / (pressure_scale * dA)
    u = op(p)
    gap = hs - delta + u
    contact = p > 0
    pressure = p * pressure_scale
    outside = ~contact
    min_gap = float(gap[outside].min()) if outside.any() else float("inf")
    min_p = float(p.min())
    load_error = float(abs(pressure.sum() * dA - Fn) / Fn)
    comp = float(np.sum(np.abs(p) * np.abs(gap)) / load)
    residual = float(np.abs(gap[contact]).max()) if contact.any() else 0.0
    failed_checks = False
    if converged:
        gap_tol, p_tol, load_tol, comp_tol = thresholds
        failed = []
        if min_gap < -gap_tol:
            failed.append(f"min gap {min_gap:.2e}")
        if min_p < -p_tol * max(p.max(), 1e-300):
            failed.append(f"min pressure {min_p:.2e}")
        if load_error > load_tol:
            failed.append(f"load error {load_error:.2e}")
        if comp > comp_tol:
            failed.append(f"complementarity {comp:.2e}")
        if failed:
            converged, failed_checks = False, True
            message = "iteration stopped but checks failed: " + ", ".join(failed)
    odd_even, gaps = odd_even_amplitude(p), contact_gaps(contact)
    holes, _, share = gaps
    oscillatory = converged and (odd_even > ODD_EVEN_LIMIT or (check_stripes and _striped(*gaps)))
    if oscillatory:
        converged = False
        message = (
            f"{message}; but the solution alternates cell to cell (odd-even amplitude {odd_even:.2g} of "
            f"max p inside the contact, limit {ODD_EVEN_LIMIT:g}; up to {holes} gaps inside the contact "
            f"on a line, 2 or more on {share:.0%} of the lines): "
            "it solves the discrete equations, not the physics. Refine the grid (for the time-parametric "
            "method, also compare with the exact periodic method or the march)"
        )
    return PhaseSolution(
        pressure=pressure,
        displacement=u * length_scale,
        gap=gap * length_scale,
        contact=contact,
        penetration=delta * length_scale,
        converged=converged,
        iterations=iterations[0],
        linear_iterations=iterations[1],
        load_error=load_error,
        min_pressure=min_p,
        min_gap=min_gap,
        complementarity=comp,
        solve_time=time.perf_counter() - t0,
        message=message,
        status=_status(converged, failed_checks, oscillatory, status),
        odd_even=odd_even,
        linear_residual=residual,
    )


def _status(converged: bool, failed_checks: bool, oscillatory: bool, status: str) -> str:
    """The one status rule: converged, or the first reason it is not."""
    if converged:
        return "converged"
    if failed_checks:
        return "checks_failed"
    return "oscillatory" if oscillatory else status


def _definite(
    block: Callable[[NDArray[np.bool_]], FloatArray], active: NDArray[np.bool_]
) -> tuple[bool | None, float | None]:
    """Is the symmetric part of K_II positive definite? (answer or None if too large, least relative
    eigenvalue where the set is small enough for a dense eigenvalue solve, else None).

    Up to DIAGNOSE_LIMIT cells by the eigenvalues (definite: least >= -INDEFINITE_MARGIN of the
    largest, as in ``_after_failure``), up to DEFINITE_LIMIT by a Cholesky factorisation of the symmetric
    part shifted by INDEFINITE_MARGIN times a bound on its largest eigenvalue (the largest row sum).
    """
    n = int(active.sum())
    if n == 0 or n > DEFINITE_LIMIT:
        return None, None
    if n <= DIAGNOSE_LIMIT:
        lam = _symmetric_part_min(block, active)
        return (lam >= -INDEFINITE_MARGIN, lam) if lam is not None else (None, None)
    S = block(active)
    S += S.T.copy()  # twice the symmetric part (the scale does not matter)
    S[np.diag_indices(n)] += INDEFINITE_MARGIN * float(np.abs(S).sum(axis=1).max())
    try:
        np.linalg.cholesky(S)
    except np.linalg.LinAlgError:
        return False, None
    return True, None


def _classify_alternation(sol: PhaseSolution, definite: tuple[bool | None, float | None]) -> None:
    """An alternating solution is 'under_resolved' where the operator on its contact set is positive
    definite (a unique solution of a well-posed discrete problem that the grid does not resolve), and
    stays 'oscillatory' (a spurious mode of an indefinite operator) where it is not or cannot be tested.
    """
    answer, lam = definite
    if lam is not None:
        sol.message += f"; least eigenvalue of the operator's symmetric part on the contact set: {lam:.2g} of the largest"
    if answer is True:
        sol.status = "under_resolved"
        sol.message += (
            "; that operator is positive definite, so this is the unique solution of the discrete problem: "
            "a leading-edge pressure layer thinner than a cell, rendered as alternation (docs/theory.md "
            "§7.6). Refine the grid"
        )
    elif answer is None:
        sol.message += f"; the contact set ({int(sol.contact.sum())} cells) is too large to test the operator"


def _symmetric_part_min(
    block: Callable[[NDArray[np.bool_]], FloatArray], active: NDArray[np.bool_]
) -> float | None:
    """Least eigenvalue of (K_II + K_II^T)/2 relative to the largest, or None if the set is too large."""
    if not active.any() or active.sum() > DIAGNOSE_LIMIT:
        return None
    K = block(active)
    lam = np.linalg.eigvalsh(0.5 * (K + K.T))
    return float(lam[0] / np.abs(lam).max())
