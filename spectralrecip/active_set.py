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
reported, never hidden. The linear solves on a set are in ``bordered``.

References
----------
M. Hintermueller, K. Ito, K. Kunisch, The primal-dual active set strategy as a
semismooth Newton method, SIAM J. Optim. 13 (2002) 865, doi:10.1137/S1052623401383558.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from .bordered import (  # noqa: F401  (re-exported: the linear solves' names stay importable here)
    FACTORS_KEPT,
    Factors,
    _bordered_matrix,
    _bordered_solve,
    _dense_bordered,
    _Linear,
    _projected_cg,
)
from .contact_checks import (
    STALL_ITERATIONS,
    PhaseSolution,
    _bounding_box,
    _classify_alternation,
    _definite,
    _finish,
)
from .fischer_burmeister import _after_failure
from .tuning import DENSE_FIRST, DENSE_LIMIT, INEXACT_TOLERANCE  # defaults of [solver] options, LU cap

FloatArray = NDArray[np.float64]
#: a bounding-box convolver factory: shape -> (p -> K p on that box)
Restrict = Callable[[tuple[int, int]], Callable[[FloatArray], FloatArray]]


#: the GMRES products use a convolution on the bounding box of the contact set when
#: that box has at most this fraction of the grid's cells (elastic Hertz at 511^2,
#: contact diameter half the width: 19 ms -> 2.5 ms per product)
LOCAL_FRACTION = 0.6


#: projected CG (symmetric operators) tightens the tolerance by this factor each time the set is
#: stable (1e-4, 1e-6, 1e-8, ...; GMRES goes to the tolerance at once). Measured, elastic Hertz at
#: tolerance 1e-8, CG steps on the finest grid, 141^2 / 281^2 cells the contact nearly fills:
#: nested start 141 -> 66 / 166 -> 69, flat 379 -> 152 / 528 -> 195, Hertz guess 59 -> 44 / 89 -> 53
#: (tolerance at once: the same set to that tolerance again after each late change of the set);
#: penetration and p0 the same to 4 digits of their error against Hertz
INEXACT_STEP = 1e-2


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
    dense_first: int = DENSE_FIRST,
    inexact_tolerance: float = INEXACT_TOLERANCE,
    check_stripes: bool = True,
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
    dense_first : int
        Contact sets of up to this many cells are solved by LU (``[solver] dense_first``,
        default ``tuning.DENSE_FIRST``; 0: Krylov solves on every set, LU only when they stall).
    inexact_tolerance : float
        Linear-solve tolerance while the contact set still moves (inexact Newton; the stable set
        is then solved to ``tolerance``): ``[solver] inexact_tolerance``, default
        ``tuning.INEXACT_TOLERANCE``; 0: every solve to ``tolerance``.
    check_stripes : bool
        A contact broken into stripes counts as spurious (``contact_checks.striped``): true for a
        smooth indenter; false for a rough surface, whose contact is many patches by nature.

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
    best, best_it = np.inf, 0
    # inexact Newton: the contact set is found with loose linear solves, then solved to the tolerance
    # (CG: by steps of INEXACT_STEP, ``inexact_tolerance``)
    linear_tol = max(tolerance, inexact_tolerance)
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
        if violations == 0 and linear_tol > tolerance:  # stable when solved loosely: now more accurately
            best, best_it = np.inf, it
            seen.clear()
            if not lin.direct:  # CG tightens by steps, GMRES at once (its step count: inexact_tolerance)
                linear_tol = max(tolerance, linear_tol * INEXACT_STEP) if symmetric else tolerance
                continue
            # an LU solve is exact on its set: solving it again would give the same p; only the
            # thresholds of a violation tighten
            linear_tol = tolerance
            tensile = active & (p < -linear_tol * max(p.max(), 1e-300))
            penetrating = ~active & (gap < -linear_tol)
            violations = int(tensile.sum() + penetrating.sum())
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
    sol = _finish(
        p,
        delta,
        op,
        hs,
        scales,
        converged,
        message,
        (it, linear_total),
        thresholds,
        t0,
        status,
        check_stripes,
    )
    if sol.status == "oscillatory":
        _classify_alternation(sol, _definite(scaled_block, sol.contact) if scaled_block else (None, None))
    return sol
