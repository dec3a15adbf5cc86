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

import spectralrecip as sr
from spectralrecip import greens
from spectralrecip.engine import _block, _full_kernel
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
    out = []
    for i, w in enumerate(wt):
        B = _block(_full_kernel(A.kernel(i), n - 1, n), n)(disc)
        lam = np.linalg.eigvalsh(0.5 * (B + B.T))
        out.append((lam[0], lam[-1], symbol_lower_bound(scene.material, scene.motion, w, dx)))
    return out


@pytest.mark.slow
@pytest.mark.parametrize("cells", [16, 32])
@pytest.mark.parametrize("Xi", XI)
def test_block_eigenvalues_respect_the_symbol_bound(Xi, cells):
    """At every phase of 64: lambda_min of the block's symmetric part on a 1.1 a0 disc >= L - 1e-4 lambda_max.

    1e-4 of lambda_max covers the assembly's own error (trail quadrature and alias
    zones: 7e-6 of max|K| against the brute-force hereditary kernel).
    """
    for w, (lo, hi, L) in zip(HALF, _disc_block_eigenvalues(Xi, cells, HALF), strict=True):
        assert lo >= L - 1e-4 * hi, f"wt = {w / np.pi:+.4f} pi: lambda_min {lo:.3e} < bound {L:.3e}"


@pytest.mark.slow
def test_block_eigenvalues_respect_the_symbol_bound_at_64_cells():
    """64 cells, the phases just after the reversal where the bound is tightest, Xi = 0.1 and 1."""
    for Xi in (0.1, 1.0):
        wt = WT64[[1, 2, 3]]
        for w, (lo, hi, L) in zip(wt, _disc_block_eigenvalues(Xi, 64, wt), strict=True):
            assert lo >= L - 1e-4 * hi, f"Xi {Xi}, wt = {w / np.pi:+.4f} pi: {lo:.3e} < {L:.3e}"


def test_bound_is_zero_where_the_symbol_is_positive():
    """Elastic-like limit: at mid-stroke with a long memory Re g > 0 everywhere, L = 0, and negative just
    after a reversal for the paper's material (the fold of the trail, docs/theory.md §7.5)."""
    scene = make_scene(Xi=0.1, cells=32)
    n, dx = scene.grid.resolve(scene.a0)
    assert symbol_lower_bound(scene.material, scene.motion, 0.0, dx) == 0.0
    assert symbol_lower_bound(scene.material, scene.motion, -0.4375 * np.pi, dx) < 0.0


def _interior_holes(contact):
    """Cells out of contact with contact on both sides along x or along y (a 1010 pattern)."""
    c = contact.astype(bool)
    hx = ~c[1:-1, :] & c[:-2, :] & c[2:, :]
    hy = ~c[:, 1:-1] & c[:, :-2] & c[:, 2:]
    return int(hx.sum() + hy.sum())


@pytest.mark.slow
@pytest.mark.parametrize("cells", [16, 32])
def test_no_converged_contact_alternates(cells):
    """No phase reported converged has a contact with interior holes (odd-even), over Xi 0.01..1 at 64 phases."""
    for Xi in XI:
        ds = sr.solve(make_scene(Xi=Xi, cells=cells, n_phases=64, fields=("contact", "pressure")))
        for i in np.flatnonzero(ds["converged"].values):
            holes = _interior_holes(ds["contact"].values[i])
            assert holes == 0, f"Xi {Xi}, wt = {float(ds.wt[i]) / np.pi:+.4f} pi: {holes} interior holes"
