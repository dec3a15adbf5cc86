"""The bordered linear system of one contact set (docs/theory.md §7.3), for ``active_set``.

On the contact set I, with the load as a constraint,

    [K_II  -1] [p_I  ]   [-h_I]
    [dA^T   0] [delta] = [ Fn ]

is solved by a dense LU factorisation for small sets (kept per set by ``Factors``), by projected
conjugate gradients when K is symmetric positive definite, else by GMRES, with LU as the
fallback of a stalled Krylov solve.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np
import scipy.sparse.linalg as spla
from numpy.typing import NDArray

from .tuning import DENSE_FIRST, DENSE_LIMIT

FloatArray = NDArray[np.float64]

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
    direct: bool = False  # solved by LU: exact on the set, whatever the tolerance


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
            return _Linear(p_act, delta, 0, True, direct=True)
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
        return _Linear(p_lu, delta_lu, count, ok, stalled=True, failure="" if ok else failure, direct=ok)
    return _Linear(p_act, delta, count, False, stalled=True, failure=failure)
