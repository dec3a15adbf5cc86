"""The error estimate on a periodic domain ([grid] periodic = true; docs/theory.md §12, §14.7).

The grid part halves the lattice: the coarse surface keeps the Fourier modes below the coarse
Nyquist wavenumber (``PeriodicMap.coarsened``) and its penetration is measured from the fine
surface's lowest point. The time-parametric method's part is the difference from the exact march
on the coarse lattice. Checked against Westergaard's analytic contact width and against the march
on a lattice twice as fine.
"""

from __future__ import annotations

import warnings
from dataclasses import replace

import numpy as np
import pytest

import spectralrecip as sr
from spectralrecip.rough import PeriodicMap

from .test_rough import ESTAR, periodic_scene, westergaard


def _with_estimate(scene: sr.Scene) -> sr.Scene:
    return replace(scene, solver=replace(scene.solver, error_estimate=True))


def test_coarsened_surface_is_the_band_below_the_coarse_nyquist():
    """Modes below the coarse Nyquist wavenumber are sampled exactly at every other lattice point
    (x = 0 kept), modes at or above it are removed, and ``datum`` is the coarse lowest sample in the
    fine surface's frame."""
    n, L = 24, 1.0
    x = (np.arange(n) - (n - 1) // 2) * L / n
    X, Y = np.meshgrid(x, x, indexing="ij")
    kept = 0.02 * np.cos(2 * np.pi * (X - 0.11) / L) + 0.01 * np.sin(2 * np.pi * 5 * Y / L + 0.4)
    lost = 0.004 * np.cos(2 * np.pi * 6 * X / L)  # k = 6 = the Nyquist of the 12-cell coarse lattice
    fine = PeriodicMap(kept + lost, L / n)
    coarse = fine.coarsened()
    assert coarse.lattice == (12, 12) and coarse.spacing == 2 * fine.spacing
    xc = (np.arange(12) - (12 - 1) // 2) * 2 * L / n
    Xc, Yc = np.meshgrid(xc, xc, indexing="ij")
    exact = 0.02 * np.cos(2 * np.pi * (Xc - 0.11) / L) + 0.01 * np.sin(2 * np.pi * 5 * Yc / L + 0.4)
    shifted = exact - (kept + lost).min()  # the fine heights are stored from their lowest sample
    np.testing.assert_allclose(coarse.heights + coarse.datum, shifted, atol=1e-14)
    with pytest.raises(ValueError, match="cannot be halved"):
        PeriodicMap(np.outer(np.arange(5.0), np.ones(4)), 0.1).coarsened()


def test_full_contact_penetration_of_the_coarse_lattice_is_taken_from_the_fine_lowest_point():
    """Westergaard's sinusoid in full contact, its lowest point between two coarse points: the
    penetration depends only on the mean height, so measured from the fine surface's lowest point
    the coarse run agrees with the fine one to the solver's tolerance, although their lowest
    samples differ by ``datum`` (at least 1e-3 of the amplitude here)."""
    lam, delta, n, ny = 1.0, 0.01, 32, 4
    x = (np.arange(n) - (n - 1) // 2 + 1.25) * lam / n  # the lowest sample not on the coarse lattice
    surf = PeriodicMap(delta * (1.0 - np.cos(2.0 * np.pi * x / lam))[:, None] * np.ones(ny), lam / n)
    assert surf.coarsened().datum > 1e-3 * delta
    pbar = 1.5 * np.pi * ESTAR * delta / lam
    ds = sr.solve(_with_estimate(periodic_scene(surf, Fn=pbar * lam * lam * ny / n)))
    assert ds.status.values[0] == "converged"
    assert float(ds.penetration_error_grid[0]) < 1e-6 * float(ds.penetration[0])
    assert float(ds.mu_error_method[0]) == 0.0  # elastic: the time-parametric method is exact


@pytest.mark.parametrize("ratio", [0.2, 0.6])
def test_area_estimate_brackets_westergaards_contact_width(ratio):
    """Partial contact of the sinusoid: the contact width 2a, sin^2(pi a / lam) = pbar / p*, against
    the area's estimate at 32 and 64 cells (measured overestimates 2.6 to 23: the lattice count can
    fall close to the exact width by chance)."""
    lam, delta, ny = 1.0, 0.01, 4
    pstar = np.pi * ESTAR * delta / lam
    a = lam / np.pi * np.arcsin(np.sqrt(ratio))
    for n in (32, 64):
        _, surf = westergaard(n, ny, lam, delta)
        ds = sr.solve(_with_estimate(periodic_scene(surf, Fn=ratio * pstar * lam * lam * ny / n)))
        exact = 2.0 * a * lam * ny / n
        assert float(ds.contact_area_error[0]) >= abs(float(ds.contact_area[0]) - exact)


def _egg_box(n: int, L: float = 1.0, depth: float = 0.01) -> PeriodicMap:
    """A band-limited 2D surface (waves of L and L/2): the same surface on any lattice of >= 8 cells."""
    x = (np.arange(n) - (n - 1) // 2) * L / n
    X, Y = np.meshgrid(x, x, indexing="ij")
    h = 2.0 - np.cos(2 * np.pi * X / L) - np.cos(2 * np.pi * Y / L)
    h += 0.3 * np.cos(4 * np.pi * X / L + 0.7) * np.cos(2 * np.pi * Y / L)
    return PeriodicMap(depth * h, L / n)


@pytest.fixture(scope="module")
def egg_box_runs():
    """The time-parametric loop with its estimate at 16 cells, and the exact march at 32 cells (the
    reference: the same band-limited surface), Xi = 5, xi0 = L, 16 phases."""
    wt = tuple(-0.5 * np.pi + 2.0 * np.pi * np.arange(16) / 16)
    kw = dict(Fn=0.03, Einf=11.0, tau=5.0, xi0=1.0, wt=wt)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the time-parametric loop fails at some phases: flagged, NaN
        tp = sr.solve(_with_estimate(periodic_scene(_egg_box(16), **kw)))
        fine = periodic_scene(_egg_box(32), **kw)
        ref = sr.solve(replace(fine, solver=replace(fine.solver, method="march")))
    return tp, ref


def test_total_estimate_brackets_the_exact_march_on_a_finer_lattice(egg_box_runs):
    """The total estimate (grid + the time-parametric method's difference from the march on the
    coarse lattice) against the true error, the difference from the march on twice the cells: at
    least the true error at 90% or more of the phases with an estimate, a median overestimate under
    10x, and an estimate at more than half of the phases (measured: 11 of 16; 11 of 11 bracketed;
    median overestimates 2.5, 1.2 and 6.0 for mu, the penetration and the area)."""
    tp, ref = egg_box_runs
    assert (ref.status.values == "converged").all()
    lowest = _egg_box(32).datum - _egg_box(16).datum  # the penetration from the same lowest point
    for name in ("mu", "penetration", "contact_area"):
        true = np.abs(tp[name].values - ref[name].values - (lowest if name == "penetration" else 0.0))
        est = tp[f"{name}_error"].values
        given = np.isfinite(est)
        assert given.sum() > 8, name
        assert not given[tp.status.values != "converged"].any(), name  # failed phases: no estimate
        assert np.mean(est[given] >= true[given]) >= 0.9, name
        assert np.median(est[given] / true[given]) < 10.0, name
        assert np.allclose(est[given], (tp[f"{name}_error_grid"] + tp[f"{name}_error_method"]).values[given])
    assert "exact march" in tp.attrs["error_estimate_method"]


def test_the_march_says_when_its_time_step_error_is_not_covered():
    """The march's time-step error is in its grid part only where the coarse run takes longer steps:
    with a short stroke both runs sit on the floor of 16 steps per cycle, and the note says so; with
    a long one the coarse run takes fewer steps."""
    wt = tuple(-0.5 * np.pi + 2.0 * np.pi * np.arange(4) / 4)
    notes = {}
    for xi0 in (0.05, 1.0):
        sc = _with_estimate(periodic_scene(_egg_box(16), Fn=0.03, Einf=11.0, tau=5.0, xi0=xi0, wt=wt))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ds = sr.solve(replace(sc, solver=replace(sc.solver, method="march")))
        notes[xi0] = (int(ds.attrs["steps_per_cycle"]), ds.attrs["error_estimate_method"])
    assert notes[0.05][0] == 16 and "not covered" in notes[0.05][1] and "16 steps" in notes[0.05][1]
    assert notes[1.0][0] > 16 and "longer time steps" in notes[1.0][1]
