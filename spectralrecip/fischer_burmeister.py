"""After a failed active-set iteration: Fischer-Burmeister Newton where the operator is positive
definite, else the diagnosis "indefinite" (docs/theory.md §7.3).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from .contact_checks import DIAGNOSE_LIMIT, INDEFINITE_MARGIN, _bounding_box, _symmetric_part_min

FloatArray = NDArray[np.float64]


#: cells added around the last contact set for the Fischer-Burmeister fallback
FB_MARGIN = 4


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
