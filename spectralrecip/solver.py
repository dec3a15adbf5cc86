"""Frictionless normal contact at one phase under load control (paper, eq. 1).

Find p >= 0 and the penetration delta such that, with the gap
g = h - delta + K p,

    p >= 0,  g >= 0,  p g = 0,  sum(p) dA = Fn.

K is any linear compliance operator (a callable p -> u). The reciprocating
operator is neither symmetric nor positive definite (docs/theory.md §7.3), so the
conjugate-gradient method of Polonsky and Keer is not valid; this module uses
a primal-dual active-set (semismooth Newton) iteration: on the current contact
set I it solves the bordered non-symmetric system

    [K_II  -1] [p_I  ]   [-h_I]
    [dA^T   0] [delta] = [ Fn ]

by GMRES (projected CG when the operator is symmetric positive definite, LU for
small sets), then moves into I the cells that penetrate and out of I the cells
with tensile pressure, until I no longer changes. When that iteration stagnates
or cycles, the operator's symmetric part on the last set decides: positive
definite, Fischer-Burmeister Newton solves the phase; not, the phase is reported
"indefinite". Every result carries its own checks (load error, min pressure,
min gap, complementarity), a converged flag and a status; a failed iteration is
reported, never hidden.

References
----------
M. Hintermueller, K. Ito, K. Kunisch, The primal-dual active set strategy as a
semismooth Newton method, SIAM J. Optim. 13 (2002) 865, doi:10.1137/S1052623401383558.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import scipy.sparse.linalg as spla
from numpy.typing import NDArray
from scipy import ndimage

FloatArray = NDArray[np.float64]

#: largest contact set (cells) for the dense fallback of a stalled GMRES solve
DENSE_LIMIT = 6000
#: contact sets up to this size are solved directly (LU beats ~100 GMRES steps there;
#: measured with the bounding-box products, paper loop, 64 phases: at 32 cells 0.44 s
#: (400) vs 0.45 s (800) vs 0.69 s (GMRES only); at 64 cells LU for 400..800-cell sets
#: was slower: 2.4 s (800) vs 1.5 s (GMRES only, as 400 there))
DENSE_FIRST = 400
#: the GMRES products use a convolution on the bounding box of the contact set when
#: that box has at most this fraction of the grid's cells (elastic Hertz at 511^2,
#: contact diameter half the width: 19 ms -> 2.5 ms per product)
LOCAL_FRACTION = 0.6

#: linear-solve tolerance while the contact set is still moving (inexact Newton; the last solve
#: on the stable set is to the full tolerance). Measured, paper loop at 64 cells, 64 phases:
#: GMRES steps 3127 -> 2039, solve time 2.1 s -> 1.6 s, mu and penetration equal to 10 digits
INEXACT_TOLERANCE = 1e-4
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
#: cells added around the last contact set for the Fischer-Burmeister fallback
FB_MARGIN = 4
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
    "grid's rendering of a leading-edge pressure layer thinner than a cell (docs/theory.md §7.6); "
    "not a resolved solution: refine the grid",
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

Restrict = Callable[[tuple[int, int]], Callable[[FloatArray], FloatArray]]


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
    interior = ndimage.binary_erosion(p > 0, iterations=EDGE_CELLS)
    amp = np.maximum(_alternation(p), _alternation(p.T).T)
    return float(amp[interior].max()) / top if interior.any() else 0.0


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


#: LU factors kept per operator by a ``Factors`` cache (the most recently used contact sets)
FACTORS_KEPT = 4


class Factors:
    """LU factors of the bordered matrix on the contact sets met, for one fixed operator.

    A caller that solves the same operator again and again (the periodic method's
    sweeps, docs/theory.md §11.3) passes one to ``solve_phase``: a contact set met
    before is then solved by back substitution instead of a new factorisation.
    The block of a translation-invariant kernel depends only on the set's shape,
    which is the key.
    """

    def __init__(self) -> None:
        self._store: dict[tuple, tuple] = {}

    def solve(
        self, key: tuple, build: Callable[[], FloatArray], b: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """x with A x = b for the matrix of ``key`` (built by ``build()`` once); returns (x, A)."""
        import scipy.linalg

        if key not in self._store:
            A = build()
            self._store[key] = (A, scipy.linalg.lu_factor(A, check_finite=False))
            while len(self._store) > FACTORS_KEPT:
                self._store.pop(next(iter(self._store)))
        else:
            self._store[key] = self._store.pop(key)  # most recent last
        A, lu = self._store[key]
        return scipy.linalg.lu_solve(lu, b, check_finite=False), A


def _bordered_matrix(block: FloatArray, load: float) -> FloatArray:
    n = block.shape[0]
    A = np.zeros((n + 1, n + 1))
    A[:n, :n] = block
    A[:n, n] = -1.0
    A[n, :n] = 1.0 / load
    return A


def _dense_bordered(
    block: FloatArray | Callable[[], FloatArray],
    h_act: FloatArray,
    load: float,
    tolerance: float,
    factors: tuple[Factors, tuple] | None = None,
) -> tuple[FloatArray, float, bool]:
    """Direct (LU) solve of the bordered system given the dense block K_II (scaled units).

    With ``factors`` = (cache, key), ``block`` is a callable building K_II, called
    only when the cache does not hold the key's factors.
    """
    n = h_act.size
    b = np.concatenate([-h_act, [1.0]])
    if factors is not None:
        cache, key = factors
        x, A = cache.solve(key, lambda: _bordered_matrix(block(), load), b)
        if not np.all(np.isfinite(x)):
            return np.zeros(n), 0.0, False
    else:
        A = _bordered_matrix(block, load)
        try:
            x = np.linalg.solve(A, b)
        except np.linalg.LinAlgError:
            return np.zeros(n), 0.0, False
    ok = bool(np.linalg.norm(A @ x - b) <= max(tolerance, 1e-12) * 10.0 * np.linalg.norm(b))
    return x[:n], float(x[n]), ok


def _projected_cg(
    matvec: Callable[[FloatArray], FloatArray],
    h_act: FloatArray,
    load: float,
    x0: FloatArray,
    tolerance: float,
    max_linear: int,
) -> tuple[FloatArray, float, int, str]:
    """The bordered system for a symmetric positive definite K_II: CG on sum(p) = load.

    Minimises p.K p / 2 + h.p on the affine plane sum(p) = load: the residual is
    projected on that plane (its mean removed), the Lagrange multiplier is the
    penetration, delta = mean(K p + h). One product per iteration, no basis kept.
    Returns p, delta, iterations and "" or the failure ("max_linear", "curvature").
    """
    p = x0[:-1].copy()
    p = p * (load / p.sum()) if p.sum() > 0 else np.full(p.size, load / p.size)
    Kp = matvec(p)
    r = -h_act - Kp
    r -= r.mean()
    bnorm = float(np.sqrt(np.dot(h_act, h_act) + 1.0))
    rr = float(np.dot(r, r))
    d = r.copy()
    for it in range(1, max_linear + 1):
        if np.sqrt(rr) <= tolerance * bnorm:
            return p, float(np.mean(Kp + h_act)), it - 1, ""
        Kd = matvec(d)
        curvature = float(np.dot(d, Kd))
        if curvature <= 0.0:  # not positive definite on this set
            return p, 0.0, it, "curvature"
        alpha = rr / curvature
        p += alpha * d
        Kp += alpha * Kd
        Kd -= Kd.mean()
        r -= alpha * Kd
        rr, rr_old = float(np.dot(r, r)), rr
        d = r + (rr / rr_old) * d
    return p, 0.0, max_linear, "max_linear"


class _Linear(NamedTuple):
    """Result of a bordered solve: p_I, delta, Krylov iterations, solved?, and what happened."""

    p: FloatArray
    delta: float
    iterations: int
    ok: bool
    stalled: bool = False  # the Krylov method stalled (LU may still have solved the set)
    failure: str = ""  # why the set is not solved: "curvature" (CG), "max_linear", "stalled"


def _bordered_solve(
    apply: Callable[[FloatArray], FloatArray],
    active: NDArray[np.bool_],
    h: FloatArray,
    load: float,
    x0: FloatArray,
    tolerance: float,
    max_linear: int,
    block: Callable[[NDArray[np.bool_]], FloatArray] | None = None,
    symmetric: bool = False,
    dense_first: int = DENSE_FIRST,
    factors: Factors | None = None,
) -> _Linear:
    """Solve the bordered system on the active set (scaled units).

    Small sets (``dense_first``) by a direct LU solve of the dense block; otherwise
    projected CG for a symmetric positive definite operator, GMRES for any other;
    if that stalls (an ill-conditioned contact set of the indefinite operator)
    and a dense block is available, LU.
    """
    n = int(active.sum())
    if block is not None and n <= dense_first:
        if factors is not None:
            key = (active.shape, np.packbits(active).tobytes())
            p_act, delta, ok = _dense_bordered(
                lambda: block(active), h[active], load, tolerance, (factors, key)
            )
        else:
            p_act, delta, ok = _dense_bordered(block(active), h[active], load, tolerance)
        if ok:
            return _Linear(p_act, delta, 0, True)
    full = np.zeros(active.shape)

    def product(x: FloatArray) -> FloatArray:
        full[...] = 0.0
        full[active] = x
        return apply(full)[active]

    if symmetric:
        p_act, delta, count, failure = _projected_cg(product, h[active], load, x0, tolerance, max_linear)
    else:

        def matvec(x: FloatArray) -> FloatArray:
            return np.concatenate([product(x[:n]) - x[n], [x[:n].sum() / load]])

        calls = [0]

        def callback(_: float) -> None:
            calls[0] += 1

        x, info = spla.gmres(
            spla.LinearOperator((n + 1, n + 1), matvec=matvec, dtype=float),
            np.concatenate([-h[active], [1.0]]),
            x0=x0,
            rtol=tolerance,
            atol=0.0,
            restart=min(n + 1, 200),
            maxiter=max(1, max_linear // min(n + 1, 200)),
            callback=callback,
            callback_type="pr_norm",
        )
        p_act, delta, count, failure = x[:n], float(x[n]), calls[0], "" if info == 0 else "stalled"
    if not failure:
        return _Linear(p_act, delta, count, True)
    if block is not None and n <= DENSE_LIMIT:
        p_lu, delta_lu, ok = _dense_bordered(block(active), h[active], load, tolerance)
        return _Linear(p_lu, delta_lu, count, ok, stalled=True, failure="" if ok else failure)
    return _Linear(p_act, delta, count, False, stalled=True, failure=failure)


def _local(
    op: Callable[[FloatArray], FloatArray],
    restrict: Restrict | None,
    active: NDArray[np.bool_],
    pressure_scale: float,
    length_scale: float,
) -> tuple[tuple[slice, slice], Callable[[FloatArray], FloatArray]]:
    """The operator on the bounding box of the contact set (products there need only that box).

    ``restrict(shape)`` returns the same convolution on a grid of that shape (the
    kernel cropped to its offsets). Used when the box is small enough to pay off.
    """
    full = (slice(None), slice(None))
    if restrict is None:
        return full, op
    sub = _bounding_box(active)
    shape = (sub[0].stop - sub[0].start, sub[1].stop - sub[1].start)
    if shape[0] * shape[1] > LOCAL_FRACTION * active.size:
        return full, op
    box = restrict(shape)

    def local(ps: FloatArray) -> FloatArray:
        return box(ps * pressure_scale) / length_scale

    return sub, local


def _bounding_box(active: NDArray[np.bool_], margin: int = 0) -> tuple[slice, slice]:
    """Slices of the bounding box of a non-empty set, grown by ``margin`` cells (clipped to the grid)."""
    rows, cols = np.flatnonzero(active.any(axis=1)), np.flatnonzero(active.any(axis=0))
    return (
        slice(max(0, int(rows[0]) - margin), min(active.shape[0], int(rows[-1]) + margin + 1)),
        slice(max(0, int(cols[0]) - margin), min(active.shape[1], int(cols[-1]) + margin + 1)),
    )


def _scaled(
    apply: Callable[[FloatArray], FloatArray],
    h: FloatArray,
    Fn: float,
    dA: float,
    pressure_scale: float,
    length_scale: float,
) -> tuple[FloatArray, float, Callable[[FloatArray], FloatArray]]:
    """The problem in scaled units: profile h / length_scale, the load as a sum of scaled pressures, the operator."""

    def op(ps: FloatArray) -> FloatArray:
        return apply(ps * pressure_scale) / length_scale

    return h / length_scale, Fn / (pressure_scale * dA), op


def _hertz_start(hs: FloatArray) -> FloatArray:
    """Hertz-like initial pressure: h / (a0^2/R) < 1/2 is r < a0 for a sphere (scaled units)."""
    p = np.where(hs < 0.5, np.sqrt(np.clip(1.0 - 2.0 * hs, 0.0, None)), 0.0)
    return p if p.any() else (hs <= hs.min()).astype(float)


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
) -> PhaseSolution:
    """The solution with its checks, from the returned field alone (a fresh operator application).

    ``status`` is the iteration's reason for stopping when it did not converge; the
    result's status is "converged" if the checks pass, "checks_failed" if the
    iteration converged but a check failed, else ``status``.

    ``scales`` = (pressure_scale, length_scale, dA, Fn); ``thresholds`` are the
    largest accepted (negative gap, relative tensile pressure, load error,
    complementarity): a converged iteration that fails one is reported as not converged.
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
    oscillatory = converged and (odd_even > ODD_EVEN_LIMIT or _striped(*gaps))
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


def solve_phase(
    apply: Callable[[FloatArray], FloatArray],
    h: FloatArray,
    Fn: float,
    dA: float,
    pressure_scale: float,
    length_scale: float,
    *,
    tolerance: float = 1e-10,
    max_iterations: int = 100,
    max_linear: int = 2000,
    p_init: FloatArray | None = None,
    delta_init: float | None = None,
    block: Callable[[NDArray[np.bool_]], FloatArray] | None = None,
    restrict: Restrict | None = None,
    symmetric: bool = False,
    time_limit: float | None = None,
    factors: Factors | None = None,
) -> PhaseSolution:
    """Solve the load-controlled contact problem for one compliance operator.

    Parameters
    ----------
    apply : callable
        u = apply(p): surface displacement (length) from cell pressures (pressure).
    h : array
        Indenter profile at the cell centres, length units.
    Fn : float
        Normal load, force units.
    dA : float
        Cell area, length^2.
    pressure_scale, length_scale : float
        Scales for the internal unknowns and for the reported checks: the mean
        Hertz pressure Fn/(pi a0^2) and the Hertz penetration a0^2/R.
    tolerance : float
        Relative residual of the linear solves, and the threshold (relative to
        max p, and to length_scale) below which a tensile pressure or a
        negative gap counts as zero.
    max_iterations : int
        Active-set iterations before giving up.
    p_init, delta_init :
        Warm start (e.g. the neighbouring phase).
    block : callable, optional
        block(active) -> dense K_II (length/pressure) on a contact set, used for
        small sets and when GMRES stalls.
    restrict : callable, optional
        restrict(shape) -> the same operator on a grid of that shape (length /
        pressure): the GMRES products then run on the bounding box of the
        contact set, the full grid being needed only for the gaps.
    symmetric : bool
        The operator is symmetric positive definite (elastic): the linear solves
        use projected CG instead of GMRES.
    time_limit : float, optional
        Seconds after which the active-set iteration stops (status "time_limit").
    factors : Factors, optional
        LU factors of earlier solves with the same operator and ``block``: the small
        sets solved directly reuse them (the same solution, without refactorising).

    Besides ``max_iterations`` the iteration stops on a repeated active set
    ("cycling") and when ``STALL_ITERATIONS`` iterations bring no fewer violating
    cells than the best so far ("stagnation"): the time-parametric operator of a
    stiff material has phases with no solution (docs/theory.md §7.3), which an
    iteration cap alone would turn into minutes of work for nothing. Once GMRES
    stalls on a phase, its later sets are solved by LU.
    """
    t0 = time.perf_counter()
    hs, load, op = _scaled(apply, h, Fn, dA, pressure_scale, length_scale)
    scaled_block = None
    if block is not None:

        def scaled_block(act: NDArray[np.bool_]) -> FloatArray:
            return block(act) * (pressure_scale / length_scale)

    if p_init is not None and np.any(p_init > 0):
        p = p_init / pressure_scale
        active = p > 0
        delta = (delta_init if delta_init is not None else 0.0) / length_scale
    else:
        p = _hertz_start(hs)
        active = p > 0
        delta = 1.0
    seen: set[bytes] = set()
    solved = active.copy()
    converged, message, status, linear_total, it = False, "", "max_iterations", 0, 0
    dense_first, best, best_it = DENSE_FIRST, np.inf, 0
    # inexact Newton: the contact set is found with loose linear solves, then solved to the tolerance
    # (GMRES only: CG from the Hertz-like start needs the same steps either way, measured at 511^2)
    linear_tol = tolerance if symmetric else max(tolerance, INEXACT_TOLERANCE)
    for it in range(1, max_iterations + 1):
        x0 = np.concatenate([p[active], [delta]])
        box, op_box = _local(op, restrict, active, pressure_scale, length_scale)
        lin = _bordered_solve(
            op_box,
            active[box],
            hs[box],
            load,
            x0,
            linear_tol,
            max_linear,
            scaled_block,
            symmetric,
            dense_first,
            factors,
        )
        if lin.stalled:  # the Krylov method stalled on this operator: LU for the rest of the phase
            dense_first = DENSE_LIMIT
        linear_total += lin.iterations
        delta = lin.delta
        p = np.zeros(hs.shape)
        p[active] = lin.p
        gap = hs - delta + op(p)
        solved = active.copy()
        if not lin.ok:
            status = "not_positive_definite" if lin.failure == "curvature" else "linear_solve_failed"
            method = "CG" if symmetric else "GMRES"
            message = (
                f"linear solve failed ({method}, then LU if small enough) on {active.sum()} contact cells"
            )
            break
        tensile = active & (p < -linear_tol * max(p.max(), 1e-300))
        penetrating = ~active & (gap < -linear_tol)
        violations = int(tensile.sum() + penetrating.sum())
        if violations == 0 and linear_tol > tolerance:  # stable when solved loosely: now to full accuracy
            linear_tol, best, best_it = tolerance, np.inf, it
            seen.clear()
            continue
        if violations == 0:
            converged, status, message = True, "converged", "contact set stable"
            break
        active = (active & ~tensile) | penetrating
        if not active.any():
            status, message = "empty_contact", "contact set became empty"
            break
        key = np.packbits(active).tobytes()
        if key in seen:
            status, message = "cycling", f"active set cycles after {it} iterations (no unique solution found)"
            break
        seen.add(key)
        if violations < best:
            best, best_it = violations, it
        elif it - best_it >= STALL_ITERATIONS:
            status = "stagnation"
            message = f"stagnation: no fewer than {best} violating cells in {STALL_ITERATIONS} iterations"
            break
        if time_limit is not None and time.perf_counter() - t0 > time_limit:
            status, message = "time_limit", f"time limit {time_limit:g} s reached after {it} iterations"
            break
    else:
        message = f"no stable contact set after {max_iterations} iterations"
    thresholds = (
        10.0 * tolerance,
        10.0 * tolerance,
        max(100.0 * tolerance, 1e-12),
        max(1e3 * tolerance, 1e-9),
    )
    if not converged and status in ("stagnation", "cycling", "max_iterations") and scaled_block is not None:
        p, delta, converged, status, message = _after_failure(
            scaled_block, hs, load, solved, p, delta, tolerance, status, message
        )
    scales = (pressure_scale, length_scale, dA, Fn)
    sol = _finish(p, delta, op, hs, scales, converged, message, (it, linear_total), thresholds, t0, status)
    if sol.status == "oscillatory":
        _classify_alternation(sol, _definite(scaled_block, sol.contact) if scaled_block else (None, None))
    return sol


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


def _after_failure(
    block: Callable[[NDArray[np.bool_]], FloatArray],
    hs: FloatArray,
    load: float,
    solved: NDArray[np.bool_],
    p: FloatArray,
    delta: float,
    tolerance: float,
    status: str,
    message: str,
) -> tuple[FloatArray, float, bool, str, str]:
    """After a failed active-set iteration: solve again, or say why there may be no solution.

    On the last contact set solved, the least eigenvalue of the operator's
    symmetric part decides. Positive definite: the solution exists and is unique,
    and a stagnating or cycling iteration is followed by Fischer-Burmeister Newton
    (globally convergent there; not after the user's iteration cap). Not positive
    definite: status "indefinite". Returns p, delta, converged, status, message.
    """
    lam = _symmetric_part_min(block, solved)
    if lam is None:
        return p, delta, False, status, message
    if lam < -INDEFINITE_MARGIN:
        message += (
            f"; the operator on the last contact set solved ({int(solved.sum())} cells) is not positive "
            f"definite (least eigenvalue of its symmetric part {lam:.2g} of the largest): a solution need "
            'not exist or be unique (README, "Stiff and extreme cases"); the exact march '
            '([solver] method = "march") has no such defect'
        )
        return p, delta, False, "indefinite", message
    region = np.zeros(solved.shape, dtype=bool)
    region[_bounding_box(solved, FB_MARGIN)] = True
    if status == "max_iterations" or region.sum() > DIAGNOSE_LIMIT:
        return p, delta, False, status, message
    fb = _fischer_burmeister(block, hs, load, region, p, delta, tolerance)
    if fb is None:
        return p, delta, False, status, message
    p, delta, n_fb = fb
    message += f"; then solved by Fischer-Burmeister Newton ({n_fb} iterations, operator positive definite)"
    return p, delta, True, "converged", message


def _fischer_burmeister(
    block: Callable[[NDArray[np.bool_]], FloatArray],
    hs: FloatArray,
    load: float,
    region: NDArray[np.bool_],
    p: FloatArray,
    delta: float,
    tolerance: float,
    max_iterations: int = 100,
) -> tuple[FloatArray, float, int] | None:
    """The complementarity problem on a region as Phi = 0 with phi(a, b) = a + b - sqrt(a^2 + b^2).

    Newton's method with an Armijo line search on |Phi|^2 / 2 (dense, scaled units):
    globally convergent for a positive definite operator, unlike the active-set
    iteration. Cells outside the region are held out of contact (checked after).
    Returns (p, delta, iterations) or None if it does not converge.

    Reference: A. Fischer, A special Newton-type optimization method,
    Optimization 24 (1992) 269, doi:10.1080/02331939208843795.
    """
    K = block(region)
    h = hs[region]
    x = np.append(np.clip(p[region], 0.0, None), delta)
    m = h.size

    def residual(x: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        g = h - x[m] + K @ x[:m]
        phi = x[:m] + g - np.hypot(x[:m], g)
        return np.append(phi, (x[:m].sum() - load) / load), x[:m], g

    F, a, g = residual(x)
    for it in range(1, max_iterations + 1):
        if np.abs(F).max() < tolerance:
            # the active set of the complementarity solution: in contact where the pressure exceeds
            # the gap; elsewhere x holds pressures of the order of the tolerance, which as "p > 0"
            # would scatter spurious contact cells (holes and stripes) around the contact
            out = np.zeros(hs.shape)
            out[region] = np.where(a > g, np.clip(a, 0.0, None), 0.0)
            return out, float(x[m]), it - 1
        r = np.hypot(a, g)
        safe = r > 1e-300
        da = np.where(safe, 1.0 - a / np.where(safe, r, 1.0), 1.0 - 1.0 / np.sqrt(2.0))
        db = np.where(safe, 1.0 - g / np.where(safe, r, 1.0), 1.0 - 1.0 / np.sqrt(2.0))
        J = np.zeros((m + 1, m + 1))
        J[:m, :m] = db[:, None] * K
        J[np.arange(m), np.arange(m)] += da
        J[:m, m] = -db
        J[m, :m] = 1.0 / load
        try:
            step = np.linalg.solve(J, -F)
        except np.linalg.LinAlgError:
            return None
        merit, t = 0.5 * float(F @ F), 1.0
        while t > 1e-10:
            F_new, a_new, g_new = residual(x + t * step)
            if 0.5 * float(F_new @ F_new) <= (1.0 - 1e-4 * t) * merit:
                break
            t *= 0.5
        else:
            return None
        x = x + t * step
        F, a, g = F_new, a_new, g_new
    return None


def _symmetric_part_min(
    block: Callable[[NDArray[np.bool_]], FloatArray], active: NDArray[np.bool_]
) -> float | None:
    """Least eigenvalue of (K_II + K_II^T)/2 relative to the largest, or None if the set is too large."""
    if not active.any() or active.sum() > DIAGNOSE_LIMIT:
        return None
    K = block(active)
    lam = np.linalg.eigvalsh(0.5 * (K + K.T))
    return float(lam[0] / np.abs(lam).max())


def solve_phase_spd(
    apply: Callable[[FloatArray], FloatArray],
    h: FloatArray,
    Fn: float,
    dA: float,
    pressure_scale: float,
    length_scale: float,
    *,
    tolerance: float = 1e-10,
    max_iterations: int = 2000,
    p_init: FloatArray | None = None,
) -> PhaseSolution:
    """Load-controlled contact for a symmetric positive definite operator: Polonsky and Keer's CG.

    Valid only for a symmetric positive definite compliance (an elastic step of
    the exact time march), not for the time-parametric operator. Converged when
    the relative pressure change of an iteration, sum |dp| dA / Fn, is below
    ``tolerance`` and the same checks as ``solve_phase`` pass.

    References
    ----------
    I. A. Polonsky, L. M. Keer, A numerical method for solving rough contact
    problems based on the multi-level multi-summation and conjugate gradient
    techniques, Wear 231 (1999) 206, doi:10.1016/S0043-1648(99)00113-1.
    """
    t0 = time.perf_counter()
    hs, load, op = _scaled(apply, h, Fn, dA, pressure_scale, length_scale)
    if p_init is not None and np.any(p_init > 0):
        p = np.clip(p_init / pressure_scale, 0.0, None)
    else:
        p = _hertz_start(hs)
    p *= load / p.sum()
    t = np.zeros(hs.shape)
    G_old, conj, converged, it, message = 1.0, False, False, 0, ""
    for it in range(1, max_iterations + 1):  # noqa: B007 - it is reported
        on = p > 0
        g = op(p) + hs
        g = g - g[on].mean()
        G = float(np.sum(g[on] ** 2))
        t = np.where(on, g + (G / G_old) * t if conj else g, 0.0)
        G_old = G
        r = op(t)
        r = r - r[on].mean()
        denom = float(np.sum(r[on] * t[on]))
        tau = float(np.sum(g[on] * t[on])) / denom if denom != 0 else 0.0
        p_old = p.copy()
        p = p - tau * t
        p[p < 0] = 0.0
        overlap = (p == 0) & (g < 0)
        conj = not overlap.any()
        p[overlap] -= tau * g[overlap]
        p *= load / p.sum()
        change = float(np.abs(p - p_old).sum() / load)
        if change < tolerance:
            converged, message = True, f"CG converged (change {change:.1e})"
            break
    else:
        message = f"CG did not converge in {max_iterations} iterations"
    status = "converged" if converged else "max_iterations"
    on = p > 0
    delta = float((op(p) + hs)[on].mean()) if on.any() else 0.0
    # the CG tolerance bounds the pressure change: the gaps are checked more loosely
    thresholds = (1e3 * tolerance, np.inf, 1e-12, 1e4 * tolerance + 1e-9)
    scales = (pressure_scale, length_scale, dA, Fn)
    sol = _finish(p, delta, op, hs, scales, converged, message, (it, it), thresholds, t0, status)
    if sol.status == "oscillatory":  # the operator is symmetric positive definite by construction
        _classify_alternation(sol, (True, None))
    return sol
