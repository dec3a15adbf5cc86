"""Periodic rough surfaces ([grid] periodic = true): analytic Westergaard solutions, ContactMechanics'
periodic solver, the hereditary memory, the steady-sliding limit, invariances, clusters, bad input."""

from __future__ import annotations

import tomllib
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import spectralrecip as sr
from spectralrecip.material import Material
from spectralrecip.motion import motion_from_dict
from spectralrecip.reference import hereditary_compliance
from spectralrecip.rough import PeriodicMap, RoughSurface, clusters
from spectralrecip.scene import Grid, Scene, Solver

NU = 0.5
E0 = 1.0
ESTAR = E0 / (1.0 - NU**2)


def periodic_scene(
    surface, *, Fn, Einf=E0, tau=5.0, xi0=2.0, wt=(0.0,), sliding_v=None, tol=1e-10, nu=NU, **layer
):
    """A scene on the periodic lattice of ``surface`` (a PeriodicMap); ``layer``: thickness, base."""
    material = (
        {"E0": E0, "Einf": Einf, "nu": nu} if Einf == E0 else {"E0": E0, "Einf": Einf, "tau": tau, "nu": nu}
    )
    material.update(layer)
    motion = (
        {"kind": "sliding", "v": sliding_v}
        if sliding_v is not None
        else {"kind": "reciprocating", "xi0": xi0, "omega": 1.0}
    )
    return Scene(
        material=Material.from_dict(material),
        indenter=surface,
        motion=motion_from_dict(motion),
        Fn=Fn,
        wt=(0.0,) if sliding_v is not None else tuple(wt),
        grid=Grid(periodic=True),
        solver=Solver(tolerance=tol, error_estimate=False),  # the estimate: test_periodic_domain_estimate
    )


def westergaard(n, ny, lam, delta):
    """h = Delta (1 - cos(2 pi x / lam)): the peak (lowest point of the profile) at x = 0."""
    x = (np.arange(n) - (n - 1) // 2) * lam / n
    h = delta * (1.0 - np.cos(2.0 * np.pi * x / lam))[:, None] * np.ones(ny)
    return x, PeriodicMap(h, lam / n)


# ------------------------------------------------------------------ Westergaard (elastic, analytic)
def test_westergaard_full_contact():
    """p = pbar + p* cos(2 pi x / lam), p* = pi E* Delta / lam, for pbar > p* (Johnson §13.2)."""
    lam, delta, n, ny = 1.0, 0.01, 64, 4
    x, surf = westergaard(n, ny, lam, delta)
    pstar = np.pi * ESTAR * delta / lam
    pbar = 1.5 * pstar
    ds = sr.solve(periodic_scene(surf, Fn=pbar * lam * lam * ny / n))
    assert ds.status.values[0] == "converged"
    p = ds.pressure.values[0]
    exact = pbar + pstar * np.cos(2.0 * np.pi * x / lam)
    np.testing.assert_allclose(p, exact[:, None] * np.ones(ny), rtol=0, atol=1e-8 * pstar)
    assert float(ds.area_fraction[0]) == 1.0
    assert float(ds.contact_clusters[0]) == 1.0
    assert abs(float(ds.mu[0])) < 1e-12  # elastic: no friction


@pytest.mark.parametrize("ratio", [0.2, 0.6])
def test_westergaard_partial_contact(ratio):
    """Partial contact: pbar = p* sin^2(pi a / lam), p(x) = 2 pbar cos(pi x/lam) sqrt(sin^2(pi a/lam) -
    sin^2(pi x/lam)) / sin^2(pi a/lam) for |x| < a (Westergaard 1939; Johnson §13.2)."""
    lam, delta, n, ny = 1.0, 0.01, 512, 2
    x, surf = westergaard(n, ny, lam, delta)
    pstar = np.pi * ESTAR * delta / lam
    pbar = ratio * pstar
    a = lam / np.pi * np.arcsin(np.sqrt(ratio))
    ds = sr.solve(periodic_scene(surf, Fn=pbar * lam * lam * ny / n))
    assert ds.status.values[0] == "converged"
    p = ds.pressure.values[0][:, 0]
    s2 = np.sin(np.pi * a / lam) ** 2
    inside = np.abs(x) < a
    exact = np.zeros(n)
    exact[inside] = (
        2.0 * pbar * np.cos(np.pi * x[inside] / lam) * np.sqrt(s2 - np.sin(np.pi * x[inside] / lam) ** 2) / s2
    )
    dx = lam / n
    # the contact width to a cell, the peak pressure to 1e-4, the profile to 1% of the peak (the edges)
    assert abs(float(ds.area_fraction[0]) * lam - 2.0 * a) <= dx
    assert abs(p.max() / exact.max() - 1.0) < 1e-4
    assert np.abs(p - exact).max() < 1e-2 * exact.max()


# ------------------------------------------------------------------ ContactMechanics' periodic solver
@pytest.mark.parametrize("seed, Fn", [(3, 0.02), (7, 0.005)])
def test_elastic_rough_against_contactmechanics(seed, Fn):
    """Same surface, same load: contact area and mean gap to 1% (PeriodicFFTElasticHalfSpace + its
    constrained conjugate gradients, Polonsky-Keer; a test dependency: a missing package fails here,
    it is not skipped)."""
    from ContactMechanics import PeriodicFFTElasticHalfSpace
    from ContactMechanics.Optimization import constrained_conjugate_gradients
    from SurfaceTopography import Topography

    L, n = 1.0, 64
    surf = RoughSurface(L, n, 0.8, rms_slope=0.1, rolloff=0.5, seed=seed)
    ds = sr.solve(periodic_scene(surf, Fn=Fn))
    assert ds.status.values[0] == "converged"
    h = surf.heights
    gap = h - float(ds.penetration[0]) + ds.displacement.values[0]
    substrate = PeriodicFFTElasticHalfSpace((n, n), ESTAR, physical_sizes=(L, L))
    res = constrained_conjugate_gradients(
        substrate,
        Topography(-h, physical_sizes=(L, L)),
        external_force=Fn,
        pentol=1e-10 * surf.rms_height(),
        forcetol=1e-10,
        maxiter=100000,
    )
    assert res.success
    forces = np.asarray(res.jac)
    cm_gap = np.asarray(res.x) + h - res.offset  # CM: displacement - (topography + offset)
    cm_area = float(np.mean(forces > 0))
    assert abs(float(ds.area_fraction[0]) / cm_area - 1.0) < 0.01
    assert abs(gap.mean() / cm_gap.mean() - 1.0) < 0.01
    assert 0.0 < cm_area < 0.5


# ------------------------------------------------------------------ the memory: independent formulations
def test_viscoelastic_full_contact_against_hereditary_integral():
    """A sinusoid in full contact while reciprocating: p = pbar + Delta Re[e^{iqx} / G(q, wt)], G from the
    hereditary integral by quadrature (reference.hereditary_compliance), not the Bessel series."""
    lam, delta, n, ny = 1.0, 0.01, 32, 2
    x, surf = westergaard(n, ny, lam, delta)
    Einf, tau, xi0 = 11.0, 5.0, 0.37
    wt = (-0.4 * np.pi, 0.0, 0.3 * np.pi)
    pbar = 20.0 * np.pi * Einf / (1 - NU**2) * delta / lam  # far above the glassy p*: full contact
    ds = sr.solve(periodic_scene(surf, Fn=pbar * lam * lam * ny / n, Einf=Einf, tau=tau, xi0=xi0, wt=wt))
    assert (ds.status.values == "converged").all()
    q = 2.0 * np.pi / lam
    for k, w in enumerate(wt):
        g = hereditary_compliance(np.array([q * xi0]), w, Einf, [1.0 / E0 - 1.0 / Einf], [tau])[0]
        G = 2.0 * (1.0 - NU**2) / q * g
        # h = Delta - Delta cos(qx): u = delta - h has the mode +Delta cos(qx) = Delta Re e^{iqx}
        exact = pbar + delta * np.real(np.exp(1j * q * x) / G)
        np.testing.assert_allclose(ds.pressure.values[k][:, 0], exact, rtol=0, atol=1e-7 * pbar)
        # Ft = int p du/dx dA over one period
        ft = np.sum(exact * (-delta * q * np.sin(q * x))) * (lam / n) * lam * ny / n
        assert abs(float(ds.Ft[k]) - ft) < 1e-7 * abs(ft) + 1e-14


def test_reciprocating_tends_to_steady_sliding():
    """Short memory (Xi = 0.02) and a long stroke (Gamma -> 0) at mid-stroke: the Bessel-series kernel
    tends to steady sliding at v = xi0 omega (docs/theory.md §4.4); mu and the area agree to 1e-4 (the
    difference falls like Xi^2: 2e-4 at Xi = 0.2, benchmarks/rough_checks.md)."""
    L, n = 1.0, 32
    surf = RoughSurface(L, n, 0.7, rms_slope=0.1, seed=2)
    tau, v = 0.02, 25.0  # Pi = v tau / L = 0.5, xi0 = 25 L
    rec = sr.solve(periodic_scene(surf, Fn=0.02, Einf=11.0, tau=tau, xi0=v, wt=(0.0,)))
    sl = sr.solve(periodic_scene(surf, Fn=0.02, Einf=11.0, tau=tau, sliding_v=v))
    assert rec.status.values[0] == sl.status.values[0] == "converged"
    assert abs(float(rec.mu[0]) / float(sl.mu[0]) - 1.0) < 1e-4
    assert abs(float(rec.area_fraction[0]) / float(sl.area_fraction[0]) - 1.0) < 1e-4
    assert float(sl.mu[0]) < 0.0  # friction opposes the motion along +x


def _exact_full_contact(x, q, delta, pbar, Einf, tau, xi0, wt, chi=1.0):
    """The exact periodic state of a sinusoid in full contact while reciprocating (omega = 1), from the
    relaxation modulus R(t) = E0 + (Einf - E0) e^{-t/tau_R}, tau_R = tau E0/Einf (a standard solid):
    u_lab = e^{-i q x_c(t)} Delta/2 per mode, p_lab = [Einf u_lab(t) - (Einf - E0)/tau_R int e^{-s/tau_R}
    u_lab(t - s) ds] / G1(q), the integral folded over one period by Gauss-Legendre panels; on a layer
    G1 carries the factor ``chi`` = chi(q h) (docs/theory.md (T4a))."""
    tau_r = tau * E0 / Einf
    t, w = np.polynomial.legendre.leggauss(16)
    edges = np.linspace(0.0, 2.0 * np.pi, 201)
    s = (0.5 * (edges[1:] + edges[:-1])[:, None] + 0.5 * np.diff(edges)[:, None] * t).ravel()
    ws = (0.5 * np.diff(edges)[:, None] * w).ravel()
    G1 = 2.0 * (1.0 - NU**2) / q * chi
    history = np.sum(ws * np.exp(-s / tau_r) * np.exp(-1j * q * xi0 * np.sin(wt - s)))
    history /= -np.expm1(-2.0 * np.pi / tau_r)
    F = np.exp(1j * q * xi0 * np.sin(wt)) * (
        Einf * np.exp(-1j * q * xi0 * np.sin(wt)) - (Einf - E0) / tau_r * history
    )
    return pbar + delta * np.real(F / G1 * np.exp(1j * q * x))


def test_march_full_contact_against_relaxation_integral():
    """The exact march on the periodic lattice (docs/theory.md §14.6) against the exact periodic state of a
    sinusoid in full contact, computed from the relaxation modulus (not the creep form the march uses):
    second order in the time step, 2.2e-5 pbar at 128 steps per cycle (benchmarks/rough_checks.md); the
    time-parametric answer is off by 3.5e-2 pbar here (its constant-shape error)."""
    lam, delta, n, ny = 1.0, 0.01, 32, 2
    x, surf = westergaard(n, ny, lam, delta)
    Einf, tau, xi0 = 11.0, 5.0, 0.37
    wt = tuple(-0.5 * np.pi + 2.0 * np.pi * np.arange(8) / 8)
    pbar = 20.0 * np.pi * Einf / (1 - NU**2) * delta / lam
    base = periodic_scene(surf, Fn=pbar * lam * lam * ny / n, Einf=Einf, tau=tau, xi0=xi0, wt=wt)
    errors = []
    for steps in (64, 128):
        ds = sr.solve(replace(base, solver=replace(base.solver, method="march", steps_per_cycle=steps)))
        assert (ds.status.values == "converged").all() and ds.attrs["periodic_converged"] == 1
        exact = [_exact_full_contact(x, 2 * np.pi / lam, delta, pbar, Einf, tau, xi0, w) for w in wt]
        errors.append(
            max(np.abs(ds.pressure.values[k][:, 0] - exact[k]).max() for k in range(len(wt))) / pbar
        )
    assert errors[1] < 5e-5
    assert 3.5 < errors[0] / errors[1] < 4.5  # second order in dt
    tp = sr.solve(base)
    tp_error = max(
        np.abs(
            tp.pressure.values[k][:, 0] - _exact_full_contact(x, 2 * np.pi, delta, pbar, Einf, tau, xi0, w)
        ).max()
        for k, w in enumerate(wt)
    )
    assert tp_error / pbar > 100 * errors[1]  # the reference can tell the methods apart


def test_march_on_rough_surface_statuses():
    """The march on a rough surface: every phase converges (each step is symmetric positive definite),
    the cycle closes, and the outputs are there."""
    surf = RoughSurface(1.0, 16, 0.8, rms_slope=0.1, seed=5)
    sc = periodic_scene(
        surf, Fn=0.02, Einf=11.0, tau=5.0, xi0=0.5, wt=tuple(-0.5 * np.pi + np.pi * np.arange(4) / 2)
    )
    ds = sr.solve(replace(sc, solver=replace(sc.solver, method="march")))
    assert (ds.status.values == "converged").all() and ds.attrs["periodic_converged"] == 1
    assert np.isfinite(ds.area_fraction.values).all() and (ds.contact_clusters.values >= 1).all()
    assert ds.attrs["steps_per_cycle"] % 4 == 0


# ------------------------------------------------------------------ a layer on the periodic domain
@pytest.mark.parametrize("thickness", [0.1, 0.02])
def test_elastic_rough_on_a_bonded_layer_against_contactmechanics(thickness):
    """An elastic rough surface (seed 3, 64 x 64, Fn = 0.02 E0 L^2) on a bonded layer h = 0.1 L and 0.02 L,
    nu = 0.3, against ContactMechanics' PeriodicFFTElasticHalfSpace(thickness=h, poisson=0.3) (Carbone and
    Mangialardi's bonded layer; ContactMechanics has no frictionless base) and its constrained conjugate
    gradients on the same surface and load: area and peak pressure to 0.5%, mean gap to 1%, and the
    penetration (absolute on a layer: K(q = 0) finite, (T73)) to 1e-6."""
    from ContactMechanics import PeriodicFFTElasticHalfSpace
    from ContactMechanics.Optimization import constrained_conjugate_gradients
    from SurfaceTopography import Topography

    L, n, nu, Fn = 1.0, 64, 0.3, 0.02
    surf = RoughSurface(L, n, 0.8, rms_slope=0.1, rolloff=0.5, seed=3)
    ds = sr.solve(periodic_scene(surf, Fn=Fn, nu=nu, thickness=thickness, base="bonded"))
    assert ds.status.values[0] == "converged"
    h = surf.heights
    gap = h - float(ds.penetration[0]) + ds.displacement.values[0]
    substrate = PeriodicFFTElasticHalfSpace(
        (n, n), E0, physical_sizes=(L, L), thickness=thickness, poisson=nu
    )
    res = constrained_conjugate_gradients(
        substrate,
        Topography(-h, physical_sizes=(L, L)),
        external_force=Fn,
        pentol=1e-10 * surf.rms_height(),
        forcetol=1e-10,
        maxiter=100000,
    )
    assert res.success
    forces = np.asarray(res.jac)
    cm_gap = np.asarray(res.x) + h - res.offset
    cm_area = float(np.mean(forces > 0))
    assert abs(float(ds.area_fraction[0]) / cm_area - 1.0) < 0.005
    assert abs(float(ds.pressure.max()) / (forces.max() * n * n / L**2) - 1.0) < 0.005
    assert abs(gap.mean() / cm_gap.mean() - 1.0) < 0.01
    assert float(ds.penetration[0]) == pytest.approx(float(res.offset), rel=1e-6)
    assert 0.05 < cm_area < 0.6


@pytest.mark.parametrize("base", ["bonded", "frictionless"])
def test_viscoelastic_full_contact_on_a_layer_both_methods(base):
    """A sinusoid in full contact on a layer h = 0.1 lam, nu = 0.5 (chi(qh) = 0.097 bonded, 0.31 frictionless),
    reciprocating (Einf/E0 = 11, Xi = 5, xi0 = 0.37 lam): the memory factor is the half-space's and the
    solid's factor chi(qh) multiplies G1 (docs/theory.md §1.6). The time-parametric method against
    p = pbar + Delta Re[e^{iqx} / (chi G(q, wt))] with G from the hereditary integral by quadrature, to
    1e-7 pbar; the exact march (128 steps per cycle) against the exact periodic state from the relaxation
    modulus with the same chi, to 5e-5 pbar (the half-space's bound)."""
    from spectralrecip.layer import chi as layer_chi

    lam, delta, n, ny = 1.0, 0.01, 32, 2
    x, surf = westergaard(n, ny, lam, delta)
    Einf, tau, xi0, h = 11.0, 5.0, 0.37, 0.1
    q = 2.0 * np.pi / lam
    c = float(layer_chi(q * h, NU, base))
    pbar = 20.0 * np.pi * Einf / (1 - NU**2) * delta / lam / c  # far above the glassy p* of the layer
    wt = tuple(-0.5 * np.pi + 2.0 * np.pi * np.arange(8) / 8)
    sc = periodic_scene(
        surf, Fn=pbar * lam * lam * ny / n, Einf=Einf, tau=tau, xi0=xi0, wt=wt, thickness=h, base=base
    )
    tp = sr.solve(sc)
    assert (tp.status.values == "converged").all()
    for k, w in enumerate(wt):
        g = hereditary_compliance(np.array([q * xi0]), w, Einf, [1.0 / E0 - 1.0 / Einf], [tau])[0]
        G = 2.0 * (1.0 - NU**2) / q * g * c
        exact = pbar + delta * np.real(np.exp(1j * q * x) / G)
        np.testing.assert_allclose(tp.pressure.values[k][:, 0], exact, rtol=0, atol=1e-7 * pbar)
    march = sr.solve(replace(sc, solver=replace(sc.solver, method="march", steps_per_cycle=128)))
    assert (march.status.values == "converged").all() and march.attrs["periodic_converged"] == 1
    err = max(
        np.abs(
            march.pressure.values[k][:, 0] - _exact_full_contact(x, q, delta, pbar, Einf, tau, xi0, w, c)
        ).max()
        for k, w in enumerate(wt)
    )
    assert err < 5e-5 * pbar


# ------------------------------------------------------------------ invariances
def _viscoelastic_loop(surface, wt):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return sr.solve(periodic_scene(surface, Fn=0.02, Einf=11.0, tau=5.0, xi0=2.0, wt=wt))


def test_translation_by_whole_cells():
    """Shifting the surface by whole cells shifts the solution by the same cells; mu, area, clusters equal."""
    surf = RoughSurface(1.0, 32, 0.8, rms_slope=0.1, seed=5)
    moved = PeriodicMap(np.roll(surf.heights, (5, -3), axis=(0, 1)), surf.spacing)
    wt = tuple(-0.5 * np.pi + 2.0 * np.pi * np.arange(8) / 8)  # a loop, each phase started from the last
    a, b = _viscoelastic_loop(surf, wt), _viscoelastic_loop(moved, wt)
    np.testing.assert_array_equal(a.status.values, b.status.values)  # a failed phase fails in both
    ok = a.status.values == "converged"
    assert ok.sum() >= 6
    scale = float(a.pressure.max())
    np.testing.assert_allclose(
        np.roll(a.pressure.values[ok], (5, -3), axis=(1, 2)), b.pressure.values[ok], rtol=0, atol=1e-7 * scale
    )
    np.testing.assert_allclose(a.mu.values[ok], b.mu.values[ok], rtol=1e-6, atol=1e-12)
    np.testing.assert_array_equal(a.contact_clusters.values, b.contact_clusters.values)
    assert np.abs(a.mu.values).max() > 1e-3  # a viscoelastic loop, not a trivial one


def test_mirror_of_motion_and_surface():
    """Mirroring the surface in x and the motion (wt -> wt + pi: x_c -> -x_c) mirrors the loop:
    p'(wt + pi, x) = p(wt, -x) and mu'(wt + pi) = -mu(wt) (docs/theory.md §4.5)."""
    surf = RoughSurface(1.0, 32, 0.8, rms_slope=0.1, seed=6)
    n = surf.lattice[0]
    ic = (n - 1) // 2
    mirror = (2 * ic - np.arange(n)) % n  # x_i -> -x_i on the lattice
    flipped = PeriodicMap(surf.heights[mirror], surf.spacing)
    wt = -0.5 * np.pi + 2.0 * np.pi * np.arange(8) / 8
    a, b = _viscoelastic_loop(surf, tuple(wt)), _viscoelastic_loop(flipped, tuple(wt + np.pi))
    np.testing.assert_array_equal(a.status.values, b.status.values)
    ok = a.status.values == "converged"
    assert ok.sum() >= 6
    scale = float(a.pressure.max())
    np.testing.assert_allclose(
        b.pressure.values[ok], a.pressure.values[ok][:, mirror], rtol=0, atol=1e-7 * scale
    )
    np.testing.assert_allclose(b.mu.values[ok], -a.mu.values[ok], rtol=1e-6, atol=1e-12)
    np.testing.assert_allclose(b.area_fraction.values, a.area_fraction.values)  # NaN where failed, in both


# ------------------------------------------------------------------ the surface, the clusters, the Dataset
def test_rough_surface_statistics():
    """The requested rms slope exactly (spectral, eq. (T72)); finite differences on the lattice agree
    within the difference error; no power beyond the short cutoff."""
    surf = RoughSurface(2.0, 128, 0.6, rms_slope=0.2, short_cutoff=2.0 / 16, seed=9)
    assert abs(surf.rms_slope() - 0.2) < 1e-12
    h, dx = surf.heights, surf.spacing
    gx = (np.roll(h, -1, 0) - np.roll(h, 1, 0)) / (2 * dx)
    gy = (np.roll(h, -1, 1) - np.roll(h, 1, 1)) / (2 * dx)
    fd = np.sqrt(np.mean(gx**2 + gy**2))
    assert 0.85 * 0.2 < fd < 0.2  # central differences underestimate short waves (16 cells: ~2.5%)
    spec = np.abs(np.fft.fft2(h))
    q = np.hypot(*np.meshgrid(np.fft.fftfreq(128, dx), np.fft.fftfreq(128, dx), indexing="ij")) * 2 * np.pi
    assert spec[q > 2 * np.pi / (2.0 / 16) * 1.001].max() < 1e-10 * spec.max()
    rh = RoughSurface(2.0, 64, 0.6, rms_height=0.01, seed=9)
    assert abs(np.std(rh.heights) - 0.01) < 1e-15


def test_clusters_merge_across_the_period():
    c = np.zeros((8, 6), bool)
    c[0, 2] = c[7, 2] = True  # one patch cut by x = 0 | L
    c[3, 0] = c[3, 5] = True  # one cut by y = 0 | L
    c[0, 0] = c[7, 5] = True  # corners: diagonal only, two patches with 4-connectivity
    c[5, 3] = True
    assert clusters(c) == 5
    assert clusters(np.zeros((4, 4), bool)) == 0
    assert clusters(np.ones((4, 4), bool)) == 1
    stripe = np.zeros((8, 8), bool)
    stripe[:, 3] = True  # a stripe across the period: one patch
    assert clusters(stripe) == 1


def test_dataset_variables_and_scene_file(tmp_path):
    scene = sr.load_scene(Path(__file__).resolve().parents[1] / "cases" / "rough_periodic.toml")
    assert scene.grid.periodic and isinstance(scene.indenter, RoughSurface)
    small = replace(scene, wt=(0.0, 0.5 * np.pi))
    ds = sr.solve(small)
    for name in ("area_fraction", "contact_clusters", "mu", "mu_error", "mu_error_grid"):
        assert ds[name].attrs["units"] == "1" and ds[name].attrs["long_name"]
    # the estimate's grid part halves the lattice; the march (its method part) needs phases on its
    # steps, which 0 and pi/2 alone are not: that part, and the total, say why they are missing
    assert np.isfinite(ds.mu_error_grid.values).all() and np.isnan(ds.mu_error.values).all()
    assert "not available" in ds.attrs["error_estimate_method"]
    assert ds.attrs["periodic"] == 1 and ds.attrs["period_x"] == 1.0
    assert np.isclose(float(ds.Fn[0]), scene.Fn)  # the load: total force over one period
    ds.drop_vars(["status", "solver_message"]).to_netcdf(tmp_path / "r.nc")
    back = sr.load_scene(tomllib.loads(ds.attrs["scene"]))
    np.testing.assert_array_equal(back.indenter.heights, scene.indenter.heights)


# ------------------------------------------------------------------ bad input
ROUGH = {"shape": "rough", "period": 1.0, "n": 32, "hurst": 0.8, "rms_slope": 0.1}


def _scene(indenter, grid=None, solver=None, output=None):
    d = {
        "material": {"E0": 1.0, "Einf": 11.0, "tau": 5.0, "nu": 0.5},
        "indenter": indenter,
        "motion": {"kind": "reciprocating", "xi0": 2.0, "omega": 1.0},
        "load": {"Fn": 0.02},
        "phases": {"n": 4},
        "grid": {"periodic": True} if grid is None else grid,
    }
    if solver:
        d["solver"] = solver
    if output:
        d["output"] = output
    return d


@pytest.mark.parametrize(
    "d, match",
    [
        (_scene(ROUGH, grid={}), "rough surface is periodic"),
        (_scene({"shape": "sphere", "R": 1.0}), "needs a periodic surface"),
        (_scene(ROUGH, solver={"method": "periodic"}), "exact periodic method does not support"),
        (_scene(ROUGH, grid={"periodic": True, "n": 33, "dx": 0.03}), "give no n or dx"),
        (_scene(ROUGH, output={"track": True}), "track"),
        (_scene({**ROUGH, "rms_height": 0.01}), "exactly one of rms_slope and rms_height"),
        (_scene({k: v for k, v in ROUGH.items() if k != "rms_slope"}), "exactly one of rms_slope"),
        (_scene({**ROUGH, "hurst": 1.2}), "hurst"),
        (_scene({**ROUGH, "short_cutoff": 0.01}), "2 dx <= short_cutoff"),
        (_scene({**ROUGH, "rolloff": 2.0}), "long_cutoff <= period"),
        (_scene({**ROUGH, "n": 4}), "cells per period"),
        (_scene({**ROUGH, "hurts": 0.5}), "did you mean 'hurst'"),
        (_scene({**ROUGH, "period": -1.0}), "period must be a positive"),
    ],
)
def test_bad_periodic_input(d, match):
    with pytest.raises(ValueError, match=match):
        sr.load_scene(d)


def test_march_needs_phases_on_its_steps():
    d = _scene(ROUGH, solver={"method": "march", "steps_per_cycle": 30})
    d["phases"] = {"n": 4}
    with pytest.raises(ValueError, match="reports phases on its steps"):
        sr.load_scene(d)
    d["phases"] = {"wt": [0.0, 0.3]}
    d["solver"] = {"method": "march"}
    with pytest.raises(ValueError, match="reports phases on its steps"):
        sr.load_scene(d)


def test_bad_periodic_map():
    with pytest.raises(ValueError, match="must not be flat"):
        PeriodicMap(np.ones((4, 4)), 0.1)
    with pytest.raises(ValueError, match="2D array"):
        PeriodicMap(np.ones(5), 0.1)
