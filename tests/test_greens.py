"""Green's function: Bessel series against the hereditary integral, kernel against real space."""

import itertools

import numpy as np
import pytest
import scipy.integrate
import scipy.special

import spectralrecip as sr
from spectralrecip import bessel, greens
from spectralrecip.material import Material
from spectralrecip.motion import Reciprocating, Sliding
from spectralrecip.reference import hereditary_compliance, hereditary_kernel, hereditary_memory

from .conftest import a0_paper, make_scene

MIRROR_TIE = (
    "bug: greens.near_trail picks its exact pieces with ties at |a_t| = extent + reach or a turning point "
    "at exactly the reach of the current-position window (xi0 a multiple of dx: Gamma 0.5 or 0.2 at 8 cells, "
    "0.25 at 16), decided differently at wt and wt + pi: at wt = 0 the kernels differ by 2e-5..1.3e-4 "
    "of max|K|"
)


def test_harmonic_truncation_bound():
    # beyond harmonic_count(z), |J_k(z)| < 1e-16 (the stated per-wavenumber tolerance)
    for z in [0.0, 0.7, 3.0, 40.0, 333.0, 2500.0, 12000.0]:
        kmax = int(greens.harmonic_count(np.array([z]))[0])
        k = np.arange(kmax + 1, kmax + 400)
        assert np.max(np.abs(scipy.special.jv(k, z))) < 1e-16


@pytest.mark.parametrize("Xi", [0.1, 1.0, 5.0, 40.0])
@pytest.mark.parametrize("wt", [-np.pi / 2, -0.4 * np.pi, -0.2 * np.pi, 0.0, 0.3, 2.5])
def test_bessel_series_equals_hereditary_integral(Xi, wt):
    # z = q_x xi0 up to pi xi0/dx of the paper case at 64 cells (~460), both signs
    z = np.concatenate([[0.0, 1e-3], np.geomspace(0.05, 460.0, 40), -np.geomspace(0.05, 460.0, 9)])
    M = greens.memory_symbol(z, [0.123, wt], [Xi])[0, 1]  # off-grid phase and a second phase
    ref = hereditary_memory(z, wt, Xi)
    assert np.max(np.abs(M - ref) / np.abs(ref)) < 1e-8


def test_bessel_phase_grid_and_direct_agree():
    z = np.linspace(-300, 300, 57)
    wt = -np.pi / 2 + 2 * np.pi * np.arange(16) / 16  # uniform: FFT over k
    M_fft = greens.memory_symbol(z, wt, [5.0])[0]
    M_dir = np.stack([greens.memory_symbol(z, [0.77, w], [5.0])[0, 1] for w in wt])
    assert np.max(np.abs(M_fft - M_dir)) < 1e-12


def test_memory_symbol_limits():
    z = np.linspace(-50, 50, 101)
    wt = [-0.3, 1.1]
    # Xi -> 0: M -> 1 (relaxed response); the elastic part needs no memory at all
    assert np.max(np.abs(greens.memory_symbol(z, wt, [1e-9])[0] - 1.0)) < 1e-6
    # Xi -> infinity: M -> exp(i z sin wt) J_0(z), the cycle average (docs/theory.md §4)
    M = greens.memory_symbol(z, wt, [1e9])[0]
    ref = np.exp(1j * np.outer(np.sin(wt), z)) * scipy.special.j0(z)[None, :]
    assert np.max(np.abs(M - ref)) < 1e-7


def test_operator_is_indefinite_for_paper_material():
    """docs/theory.md §7.3: Re[G] |q| Einf / (2(1-nu^2)) = 1 + (Einf/E0 - 1) Re M is negative in a band of z.

    The reference is the independent quadrature of the hereditary integral (not a number the code
    produced): the Bessel series gives the same minimum at the same z, and it is negative (docs/theory.md
    measured -1.7 near z ~ 10 at wt = -0.2 pi)."""
    z = np.linspace(0.01, 30, 3000)
    v = 1.0 + 10.0 * greens.memory_symbol(z, [-0.2 * np.pi], [5.0])[0, 0].real
    ref = 11.0 * hereditary_compliance(z, -0.2 * np.pi, 11.0, [10.0 / 11.0], [5.0]).real
    assert ref.min() < -1.0  # the quadrature alone: the symbol's real part changes sign
    assert abs(v.min() - ref.min()) < 1e-8
    assert np.argmin(v) == np.argmin(ref)
    assert np.max(np.abs(v - ref)) < 1e-8


# a creep spectrum of three terms with distinct times over two decades (weights C in 1/E units)
SPECTRUM = {"Einf": 11.0, "C": (0.25, 0.4, 0.25), "Xi": (0.05, 0.5, 5.0)}


@pytest.mark.parametrize("wt", [-np.pi / 2, -0.45 * np.pi, -0.2 * np.pi, 0.0, 2.5])
def test_multi_term_memory_symbol_equals_hereditary_integral_per_term(wt):
    """memory_symbol with three distinct tau at once: each term against its own hereditary quadrature."""
    z = np.concatenate([[0.0, 1e-3], np.geomspace(0.05, 460.0, 30), -np.geomspace(0.05, 460.0, 7)])
    M = greens.memory_symbol(z, [0.123, wt], list(SPECTRUM["Xi"]))[:, 1]
    assert M.shape == (3, z.size)
    for j, Xi in enumerate(SPECTRUM["Xi"]):
        ref = hereditary_memory(z, wt, Xi)
        assert np.max(np.abs(M[j] - ref) / np.abs(ref)) < 1e-8, Xi
    # and the compliance symbol of the whole spectrum, by the independent truncated quadrature
    g = 1.0 / SPECTRUM["Einf"] + np.tensordot(SPECTRUM["C"], M, axes=1)
    ref = hereditary_compliance(z, wt, SPECTRUM["Einf"], SPECTRUM["C"], SPECTRUM["Xi"])
    assert np.max(np.abs(g - ref)) < 1e-8 * np.max(np.abs(ref))


@pytest.mark.parametrize("wt", [-0.45 * np.pi, 0.0, 0.3 * np.pi])
def test_multi_term_kernel_is_the_sum_of_its_terms(wt):
    """The kernel of a three-term spectrum minus its glassy part is the sum of the memory parts of three
    one-term materials (the assembly is linear in the spectrum): the trail support (set by the longest
    tau), the panel lengths (by the shortest) and the per-term weights of the near trail are exercised
    with distinct tau. Each assembly is within ~1e-5 of max|K| of the hereditary kernel (docs/theory.md),
    each on its own q-grid: 1e-4 of max|K| for the sum of four."""
    xi0, n, dx = 10.0, (11, 11), 1.0
    mot = Reciprocating(xi0=xi0, omega=1.0)
    E, C, Xi = SPECTRUM["Einf"], SPECTRUM["C"], SPECTRUM["Xi"]
    K3 = greens.KernelAssembler(Material(Einf=E, C=C, tau=Xi, nu=0.5), mot, n, dx, [wt]).kernel(0)
    elastic = greens.KernelAssembler(Material(Einf=E, nu=0.5), mot, n, dx, [wt]).kernel(0)
    parts = [
        greens.KernelAssembler(Material(Einf=E, C=(c,), tau=(x,), nu=0.5), mot, n, dx, [wt]).kernel(0)
        - elastic
        for c, x in zip(C, Xi, strict=True)
    ]
    assert np.max(np.abs(K3 - elastic - sum(parts))) < 1e-4 * np.max(np.abs(K3))
    assert min(np.max(np.abs(q)) for q in parts) > 1e-2 * np.max(np.abs(K3))  # every term matters


@pytest.mark.parametrize(
    ("Gamma", "cells"),
    [
        (0.45, 8),
        (0.22, 16),
        (0.3, 12),
        pytest.param(0.5, 8, marks=pytest.mark.xfail(strict=True, reason=MIRROR_TIE)),
        pytest.param(0.2, 8, marks=pytest.mark.xfail(strict=True, reason=MIRROR_TIE)),
        pytest.param(0.25, 16, marks=pytest.mark.xfail(strict=True, reason=MIRROR_TIE)),
    ],
)
def test_kernel_half_a_cycle_later_is_the_mirror_image(Gamma, cells):
    """G(q_x, wt + pi) = G(-q_x, wt) (docs/theory.md §4): the kernel at wt + pi is the kernel at wt
    mirrored in x, to round-off (the engine's mirrored half cycle relies on it)."""
    a0 = a0_paper()  # the paper's Hertz radius, R = 1 (the scenes' own value: the ties are exact there)
    dx = 2.0 * a0 / cells
    n = 2 * int(np.ceil(1.5 * a0 / dx)) + 1
    mat = Material.standard(1.0, 2.0, 1.0, 0.5)
    wts = [0.0, 0.3, -0.4 * np.pi]
    A = greens.KernelAssembler(
        mat, Reciprocating(xi0=a0 / Gamma, omega=1.0), (n, n), dx, wts + [w + np.pi for w in wts]
    )
    for k in range(len(wts)):
        K, K_half_later = A.kernel(k), A.kernel(k + len(wts))
        assert np.max(np.abs(K_half_later - K[::-1])) < 1e-11 * np.max(np.abs(K)), wts[k]


def test_love_influence_against_quadrature():
    # centre of the cell: int 1/r over the unit square = 4 asinh(1)
    assert greens.love_influence(np.array(0.0), np.array(0.0), 1.0, 1.0, 0.0) * np.pi == pytest.approx(
        4.0 * np.arcsinh(1.0), rel=1e-14
    )
    for x, y in [(0.9, -0.2), (1.0, 0.0), (2.5, 1.5), (-7.0, 3.0)]:
        ref, _ = scipy.integrate.dblquad(
            lambda yy, xx, x=x, y=y: 1.0 / np.hypot(x - xx, y - yy), -0.5, 0.5, -0.5, 0.5, epsabs=1e-11
        )
        val = greens.love_influence(np.array(x), np.array(y), 1.0, 1.0, 0.0) * np.pi
        assert val == pytest.approx(ref, rel=1e-7)


@pytest.mark.parametrize("xi0", [3.0, 10.0, 40.0])
def test_kernel_matches_real_space_hereditary_kernel(xi0):
    """The wavenumber-space assembly against Love's kernel integrated along the past trajectory."""
    mat = Material.standard(1.0, 11.0, 5.0, 0.5)
    wts = [-np.pi / 2, -0.45 * np.pi, -0.4 * np.pi, 0.0, 0.3 * np.pi]
    A = greens.KernelAssembler(mat, Reciprocating(xi0=xi0, omega=1.0), (11, 11), 1.0, wts)
    for i, wt in enumerate(wts):
        ref = hereditary_kernel(
            np.arange(-10, 11), np.arange(11), 1.0, 0.5, 11.0, mat.C[0], xi0, 5.0, wt, panels=1000
        )
        err = A.kernel(i) - ref
        # measured: max 6e-3, rms 6e-4 of max|K| at h = dx/2 (second order in h)
        assert np.max(np.abs(err)) < 1e-2 * np.max(np.abs(ref))
        assert np.sqrt(np.mean(err**2)) < 1e-3 * np.max(np.abs(ref))


def test_kernel_converges_second_order_in_subcells():
    mat = Material.standard(1.0, 11.0, 5.0, 0.5)
    mot = Reciprocating(xi0=10.0, omega=1.0)
    ref = hereditary_kernel(
        np.arange(-10, 11), np.arange(11), 1.0, 0.5, 11.0, mat.C[0], 10.0, 5.0, 0.3 * np.pi
    )
    errs = []
    for u in (2, 4):
        K = greens.KernelAssembler(mat, mot, (11, 11), 1.0, [0.3 * np.pi], subcells=u).kernel(0)
        errs.append(np.sqrt(np.mean((K - ref) ** 2)))
    assert errs[0] / errs[1] > 3.0  # ~4 for second order


def test_elastic_kernel_is_the_cell_average_of_love_and_evaluates_no_harmonic():
    mat = Material.standard(2.0, 2.0, 1.0, 0.3)
    A = greens.KernelAssembler(mat, Reciprocating(1.0, 1.0), (5, 5), 0.1, [0.0, 1.0])
    assert A.harmonics_evaluated == 0
    X, Y = np.meshgrid(np.arange(-4, 5) * 0.1, np.arange(5) * 0.1, indexing="ij")
    np.testing.assert_allclose(A.kernel(1), greens.cell_influence(X, Y, 0.1, 0.1, 0.3) / 2.0, rtol=1e-14)


def test_sliding_kernel_matches_real_space():
    """Steady sliding: K = K_el/Einf + C int exp(-s/(v tau))/(v tau) K_el(d + s) ds."""
    mat = Material.standard(1.0, 11.0, 2.0, 0.5)
    v = 1.5
    A = greens.KernelAssembler(mat, Sliding(v=v), (9, 9), 1.0, [0.0])
    X, Y = np.meshgrid(np.arange(-8, 9) * 1.0, np.arange(9) * 1.0, indexing="ij")
    L = v * 2.0
    s, w = np.polynomial.legendre.leggauss(24)
    edges = np.concatenate([np.arange(0, 60.5, 0.5), [60 * L]])
    ref = greens.cell_influence(X, Y, 1.0, 1.0, 0.5) / 11.0
    for lo, hi in itertools.pairwise(edges):
        nodes = 0.5 * (hi + lo) + 0.5 * (hi - lo) * s
        for a, wi in zip(nodes, 0.5 * (hi - lo) * w, strict=True):
            ref = ref + mat.C[0] * wi * np.exp(-a / L) / L * greens.cell_influence(X + a, Y, 1.0, 1.0, 0.5)
    err = A.kernel(0) - ref
    assert np.max(np.abs(err)) < 3e-3 * np.max(np.abs(ref))


@pytest.mark.parametrize("Xi", [1e-2, 1e-3, 1e-5])
def test_short_memory_kernel(Xi):
    """Xi -> 0: the trail shrinks to the current position (review finding: up to 4.5e-2 before)."""
    mat = Material.standard(1.0, 11.0, Xi, 0.5)
    xi0, wt = 10.0, 0.0
    A = greens.KernelAssembler(mat, Reciprocating(xi0=xi0, omega=1.0), (11, 11), 1.0, [-0.3, wt])
    X, Y = np.meshgrid(np.arange(-10, 11) * 1.0, np.arange(11) * 1.0, indexing="ij")
    # reference: the hereditary integral over the last 40 memory times, graded Gauss panels
    edges = np.concatenate([[0.0], Xi * np.geomspace(1e-4, 40.0, 200)])
    t, w = np.polynomial.legendre.leggauss(8)
    ref = greens.cell_influence(X, Y, 1.0, 1.0, 0.5) / 11.0
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        for psi, wi in zip(0.5 * (hi + lo) + 0.5 * (hi - lo) * t, 0.5 * (hi - lo) * w, strict=True):
            a = xi0 * (np.sin(wt) - np.sin(wt - psi))
            ref = ref + mat.C[0] * wi * np.exp(-psi / Xi) / Xi * greens.cell_influence(
                X + a, Y, 1.0, 1.0, 0.5
            )
    assert np.max(np.abs(A.kernel(1) - ref)) < 1e-3 * ref.max()


@pytest.mark.parametrize("tau", [1e-4, 0.05])
def test_short_memory_sliding_kernel(tau):
    mat = Material.standard(1.0, 11.0, tau, 0.5)
    A = greens.KernelAssembler(mat, Sliding(v=1.0), (9, 9), 1.0, [0.0])
    X, Y = np.meshgrid(np.arange(-8, 9) * 1.0, np.arange(9) * 1.0, indexing="ij")
    relaxed = greens.cell_influence(X, Y, 1.0, 1.0, 0.5) / mat.E0
    assert np.max(np.abs(A.kernel(0) - relaxed)) < 0.1 * tau / 0.05 * relaxed.max() + 1e-3 * relaxed.max()


def test_kernel_with_turning_point_inside_the_domain():
    """A turning point half-way across the offsets (review finding: 1.6e-2 with a 4-cell window)."""
    mat = Material.standard(1.0, 11.0, 0.72, 0.5)
    xi0, wt = 13.2, -0.0671 * np.pi
    A = greens.KernelAssembler(mat, Reciprocating(xi0=xi0, omega=1.0), (11, 11), 1.0, [wt])
    ref = hereditary_kernel(
        np.arange(-10, 11), np.arange(11), 1.0, 0.5, 11.0, mat.C[0], xi0, 0.72, wt, panels=1000
    )
    assert np.max(np.abs(A.kernel(0) - ref)) < 5e-3 * np.max(np.abs(ref))


def test_factorised_measure_spectrum_equals_direct_sum():
    """The BLAS-factorised spectrum of a near-trail piece equals sum_g W_g exp(-i Q a_g)."""
    mat = Material(Einf=11.0, C=(10.0,), tau=(5.0,), nu=0.5)
    A = greens.KernelAssembler(mat, Reciprocating(xi0=1.0, omega=1.0), (25, 25), 0.02, np.array([0.3]))
    rng = np.random.default_rng(3)
    a = rng.uniform(-0.3, 0.3, 700)
    w = rng.standard_normal(700)
    direct = np.exp(-1j * A._Q[..., None] * a) @ w
    assert np.abs(A._measure_spectrum(a, w) - direct).max() < 1e-12 * np.abs(w).sum()


def test_patch_exact_equals_cell_coefficients():
    """The shared-point evaluation of the near-trail patch equals the sum of x-averaged cell coefficients."""
    mat = Material(Einf=11.0, C=(10.0,), tau=(5.0,), nu=0.3)
    dx = 0.02
    A = greens.KernelAssembler(mat, Reciprocating(xi0=1.0, omega=1.0), (25, 25), dx, np.array([0.3]))
    rng = np.random.default_rng(4)
    a, w = rng.uniform(-0.1, 0.1, 50), rng.standard_normal(50)
    ix = np.arange(-7, 9)
    X, Y = np.meshgrid(ix * dx, np.arange(6) * dx, indexing="ij")
    direct = sum(wg * greens.cell_influence(X + ag, Y, dx, dx, 0.3) for ag, wg in zip(a, w, strict=True))
    assert np.abs(A._patch_exact(ix, 5, a, w) - direct).max() < 1e-12 * np.abs(direct).max()


@pytest.mark.parametrize("subcells", [2, 3])
def test_hat_average_on_the_sub_lattice_equals_the_pointwise_one(subcells):
    """The shared-point sub-lattice rows of the hat-averaged coefficient equal ``love_hat_average``."""
    dx, nu = 0.05, 0.3
    h = dx / subcells
    m = (-17, 23)
    X, Y = np.meshgrid(np.arange(m[0], m[1] + 1) * h, np.arange(7) * dx)
    direct = greens.love_hat_average(X, Y, dx, dx, nu, h)
    rows = greens.love_hat_average_rows(m, 7, dx, nu, subcells)
    assert np.abs(rows - direct).max() < 1e-12 * np.abs(direct).max()


def test_quarter_period_exponentials_equal_the_direct_ones():
    """exp(i z sin phi) from its quarter period equals the direct evaluation on all n angles."""
    z = np.array([0.0, 0.7, -3.0, 150.0])
    phi = 2.0 * np.pi * np.arange(64) / 64
    direct = np.exp(1j * np.outer(z, np.sin(phi)))
    assert np.abs(bessel._exp_i_z_sin(z, 64) - direct).max() < 1e-12


def test_memory_symbol_on_a_wavenumber_grid_equals_the_direct_one():
    """With the grid step given (exponentials from anchored products) M equals the direct series."""
    dz = 0.37
    z = np.arange(-3000, 3001) * dz
    wt = np.linspace(-np.pi / 2, 1.5 * np.pi, 16, endpoint=False)
    direct = greens.memory_symbol(z, wt, [5.0])
    assert np.abs(greens.memory_symbol(z, wt, [5.0], dz) - direct).max() < 1e-13


@pytest.mark.parametrize("Xi", [1e-3, 0.1, 5.0, 1e3])
def test_bessel_series_stable_at_large_arguments(Xi):
    """Issue 6: no overflow, underflow or cancellation at z up to 1e4 (thousands of harmonics)."""
    z = np.concatenate([np.geomspace(500.0, 1e4, 8), -np.geomspace(500.0, 1e4, 3)])
    for wt in (-np.pi / 2, -0.4 * np.pi, 0.0, 2.5):
        M = greens.memory_symbol(z, [wt], [Xi])[0, 0]
        ref = hereditary_memory(z, wt, Xi)
        assert np.isfinite(M).all()
        assert np.max(np.abs(M - ref) / np.abs(ref)) < 1e-9  # measured <= 4e-11


def test_kernel_sets_are_shared_within_a_process_and_keyed_on_what_they_depend_on():
    """A second solve of the same kernels (here: the same scene at another load, on a grid fixed by
    n and dx) reuses the first one's set and gives the same loop as with fresh kernels; a change of
    the sub-lattice (a kernel setting) makes a new set."""
    import tomllib

    greens.clear_kernel_sets()
    d = tomllib.loads(make_scene(n_phases=8, cells=12, fields=[]).text)
    a0 = sr.load_scene(d).a0
    d["grid"] = {"n": 19, "dx": a0 / 6}
    d["solver"]["error_estimate"] = False
    first = sr.solve(sr.scene_from_dict(d))
    d["load"]["Fn"] *= 1.1
    again = sr.solve(sr.scene_from_dict(d))
    assert first.attrs["kernels_reused"] == 0 and again.attrs["kernels_reused"] == 1
    greens.clear_kernel_sets()
    fresh = sr.solve(sr.scene_from_dict(d))
    assert fresh.attrs["kernels_reused"] == 0
    np.testing.assert_array_equal(again.mu.values, fresh.mu.values)
    d["solver"]["subcells"] = 4
    finer = sr.solve(sr.scene_from_dict(d))
    assert finer.attrs["kernels_reused"] == 0 and finer.attrs["subcells"] == 4
