"""The assembled time-parametric kernel keeps the sign of its continuous symbol (docs/theory.md §6.6).

The bound ``greens.symbol_lower_bound`` follows from the continuous symbol
alone (the Bessel series, itself checked against the hereditary quadrature in
test_greens); the block's eigenvalues come from the real-space assembly. The
point-collocation kernel used before broke the bound (Xi = 0.1, 32 cells,
wt = -0.4375 pi: lambda_min = -9.3e-4 against L = -7.1e-4; benchmarks/kernel_sign.md).
"""

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.sparse.linalg import eigsh

import spectralrecip as sr
from spectralrecip import greens
from spectralrecip.contact_operator import dense_block as _block
from spectralrecip.contact_operator import full_kernel as _full_kernel
from spectralrecip.greens import KernelAssembler, symbol_lower_bound

from .conftest import make_scene

XI = [0.01, 0.03, 0.1, 0.3, 1.0]
WT64 = -np.pi / 2 + 2 * np.pi * np.arange(64) / 64
HALF = WT64[WT64 < np.pi / 2 - 1e-12]  # the others are mirror images


def test_cell_influence_is_the_target_cell_average_of_love():
    """The closed form of the x-averaged coefficient against adaptive quadrature of Love's."""
    for x, y in [(0.0, 0.0), (0.3, 0.0), (1.0, 0.0), (0.5, 0.5), (2.7, 1.0), (-1.3, 0.2), (0.0, 2.0)]:
        ref = quad(
            lambda s, x=x, y=y: float(greens.love_influence(np.array(x + s), np.array(y), 1.0, 1.0, 0.3)),
            -0.5,
            0.5,
            limit=200,
            epsabs=1e-14,
            epsrel=1e-12,
        )[0]
        assert float(greens.cell_influence(np.array(x), np.array(y), 1.0, 1.0, 0.3)) == pytest.approx(
            ref, rel=1e-10, abs=1e-13
        )


def _disc_block_eigenvalues(Xi, cells, wt):
    scene = make_scene(Xi=Xi, cells=cells)
    a0 = scene.a0
    n, dx = scene.grid.resolve(a0)
    x = (np.arange(n) - (n - 1) // 2) * dx
    X, Y = np.meshgrid(x, x, indexing="ij")
    disc = X**2 + Y**2 <= (1.1 * a0) ** 2
    A = KernelAssembler(scene.material, scene.motion, (n, n), dx, wt)
    bounds = symbol_lower_bound(scene.material, scene.motion, wt, dx)
    out = []
    for i, L in enumerate(bounds):
        S = _block(_full_kernel(A.kernel(i), n - 1, n), n)(disc)
        S = 0.5 * (S + S.T)
        if S.shape[0] <= 1500:
            lam = np.linalg.eigvalsh(S)
            out.append((lam[0], lam[-1], L))
            continue
        # large blocks: lambda_min >= L - 1e-4 lambda_max iff S - (L - 1e-4 lambda_max) I is PD
        hi = float(eigsh(S, k=1, which="LA", tol=1e-6, return_eigenvectors=False)[0])
        try:
            np.linalg.cholesky(S - (L - 1e-4 * hi) * np.eye(S.shape[0]))
            out.append((L - 1e-4 * hi, hi, L))  # lambda_min is at least this
        except np.linalg.LinAlgError:
            out.append((-np.inf, hi, L))
    return out


@pytest.mark.slow
@pytest.mark.parametrize(("Xi", "cells"), [(Xi, 16) for Xi in XI] + [(0.1, 32), (1.0, 32)])
def test_block_eigenvalues_respect_the_symbol_bound(Xi, cells):
    """lambda_min of the block's symmetric part on a 1.1 a0 disc >= L - 1e-4 lambda_max: at every phase of
    64 on 16 cells, every fourth on 32 (every phase, Xi and grid: benchmarks/kernel_sign.py).

    1e-4 of lambda_max covers the assembly's own error (trail quadrature and alias
    zones: 7e-6 of max|K| against the brute-force hereditary kernel).
    """
    wt = HALF if cells == 16 else HALF[::4]
    for w, (lo, hi, L) in zip(wt, _disc_block_eigenvalues(Xi, cells, wt), strict=True):
        assert lo >= L - 1e-4 * hi, f"wt = {w / np.pi:+.4f} pi: lambda_min {lo:.3e} < bound {L:.3e}"


@pytest.mark.slow
def test_block_eigenvalues_respect_the_symbol_bound_at_64_cells():
    """64 cells, Xi = 0.1, wt = -0.4375 pi (the issue's phase, where the bound is negative)."""
    for Xi in (0.1,):
        wt = WT64[[2]]
        for w, (lo, hi, L) in zip(wt, _disc_block_eigenvalues(Xi, 64, wt), strict=True):
            assert lo >= L - 1e-4 * hi, f"Xi {Xi}, wt = {w / np.pi:+.4f} pi: {lo:.3e} < {L:.3e}"


def test_bound_is_zero_where_the_symbol_is_positive():
    """Elastic-like limit: at mid-stroke with a long memory Re g > 0 everywhere, L = 0, and negative just
    after a reversal for the paper's material (the fold of the trail, docs/theory.md §7.5)."""
    scene = make_scene(Xi=0.1, cells=32)
    n, dx = scene.grid.resolve(scene.a0)
    assert symbol_lower_bound(scene.material, scene.motion, 0.0, dx)[0] == 0.0
    assert symbol_lower_bound(scene.material, scene.motion, -0.4375 * np.pi, dx)[0] < 0.0


def _alternating_sum(contact):
    """max over lines in x and y of |sum_i (-1)^i c_i|: at most 1 for a line that crosses the contact once,
    2 across a notch, and half the run's length for a contact alternating cell by cell (1010...)."""
    c = contact.astype(float)
    sign = (-1.0) ** np.arange(c.shape[0])
    return max(float(np.abs(sign @ c).max()), float(np.abs(c @ sign[: c.shape[1]]).max()))


@pytest.mark.slow
@pytest.mark.parametrize(("cells", "Xis"), [(16, XI), (32, [0.1])])
def test_no_converged_contact_alternates(cells, Xis):
    """No phase reported converged has a contact that alternates (odd-even), at 64 phases (the whole
    range at 32 and 64 cells: benchmarks/convergence_range.py)."""
    for Xi in Xis:
        ds = sr.solve(make_scene(Xi=Xi, cells=cells, n_phases=64, fields=("contact", "pressure")))
        for i in np.flatnonzero(ds["converged"].values):
            alt = _alternating_sum(ds["contact"].values[i])
            assert alt <= 2, f"Xi {Xi}, wt = {float(ds.wt[i]) / np.pi:+.4f} pi: alternating sum {alt}"
