"""The exact methods for a line contact on a layer (issue 15, item 1; docs/theory.md §13.6, §13.9).

The march (``method = "march"``) and the exact periodic method (``method = "periodic"``) of a cylinder
on a layer bonded or frictionless on a rigid base. Independent references: Johnson's Winkler limit of
a thin compressible layer in closed form (elastic), the line's time-parametric solution on the layer
(elastic: exact there, and checked against its own references in tests/test_line_layer.py), the
half-plane's exact methods with the thick layer's rigid shift of the penetration computed from the
layer's log constant by adaptive quadrature (not from the package's table), the march against the
periodic method (two formulations of the same periodic state, on lab and indenter-frame cells), and
the mirror symmetry of the marched cycle.
"""

from __future__ import annotations

import math
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import spectralrecip as sr
from tests.test_line_layer import FN, R, _b, _log_constant, line_scene

CASE = Path(__file__).resolve().parents[1] / "cases" / "line_layer.toml"


def _with(scene: sr.Scene, **solver) -> sr.Scene:
    d = tomllib.loads(scene.text)
    d["solver"].update(solver)
    return sr.scene_from_dict(d)


def _solve(scene: sr.Scene) -> xr.Dataset:
    with warnings.catch_warnings():
        # the validity warning of a time-parametric loop and the resolution warning of a coarse grid
        # (16 cells: the layer's glassy contact spans 4 cells at some phases): the statuses and the
        # numbers are what is compared
        warnings.simplefilter("ignore", sr.ValidityWarning)
        warnings.simplefilter("ignore", sr.ResolutionWarning)
        return sr.solve(scene)


def _absolute(ds: xr.Dataset) -> None:
    """A layer's penetration is finite and absolute, and the Dataset says so (no reference depth)."""
    assert ds.attrs["penetration_reference"].startswith("absolute")
    assert "reference_length" not in ds.attrs
    assert ds.attrs["geometry"] == "line" and ds.pressure.dims == ("wt", "x")


# -- elastic: Johnson's thin-layer limit and the time-parametric solution -------------------------


@pytest.mark.parametrize("base", ["bonded", "frictionless"])
def test_elastic_exact_methods_on_a_thin_layer_are_the_winkler_limit(base):
    """Elastic, nu = 0.3, h = b/20, 256 cells across 2b, at wt = 0 (x_c on a lab cell) and pi/2 (x_c
    between lab cells): Johnson's Winkler foundation p = k (delta - x^2/2R) (a^3 = 3 Fn R/(2k),
    delta = a^2/2R, p0 = k delta, eq. (T68)) to 2e-3 in the penetration and p0 (its deviation is first
    order in h/a: measured 9.4e-4 and 1.5e-3 bonded, 7.5e-5 and 9.4e-5 frictionless), by the march and the
    periodic method; and both equal the line's time-parametric solution on the layer (the same cells:
    the periodic method to 1e-9, the march on its lab row to 1e-4 in the penetration and 1e-3 of p0
    where the indenter sits between lab cells, to 1e-9 where it sits on one)."""
    nu, h = 0.3, 0.05 * _b()
    k = (1 - nu) / ((1 + nu) * (1 - 2 * nu) * h) if base == "bonded" else 1.0 / ((1 - nu**2) * h)
    a = (3.0 * FN * R / (2.0 * k)) ** (1.0 / 3.0)
    delta = a * a / (2.0 * R)
    scene = line_scene(nu=nu, cells=256, half_width=1.0, thickness=h, base=base, wt=(0.0, 0.5 * np.pi))
    tp = _solve(scene)
    for ds, (pen_tol, p0_tol) in (
        (_solve(_with(scene, method="march", steps_per_cycle=4)), (1e-4, 1e-3)),
        (_solve(_with(scene, method="periodic")), (1e-9, 1e-9)),
    ):
        assert bool(ds.converged.all()), ds.status.values
        _absolute(ds)
        np.testing.assert_allclose(ds.Fn, FN, rtol=1e-8)
        np.testing.assert_allclose(ds.penetration, delta, rtol=2e-3)
        np.testing.assert_allclose(ds.pressure.max("x"), k * delta, rtol=2e-3)
        np.testing.assert_allclose(ds.penetration, tp.penetration, rtol=pen_tol)
        np.testing.assert_allclose(ds.pressure.max("x"), tp.pressure.max("x"), rtol=p0_tol)
        # wt = 0: x_c = 0 is a lab cell, so the march's frame field is its lab field
        np.testing.assert_allclose(
            ds.pressure[0], tp.pressure[0], rtol=0, atol=1e-9 * float(tp.pressure.max())
        )
        assert float(np.abs(ds.mu).max()) < 1e-3  # elastic: no friction but the march's lattice's


# -- thick layer: the half-plane's exact methods ----------------------------------------------------


def paper_line(cells: int, method: str, **material) -> sr.Scene:
    """The paper's case on a line (Einf/E0 = 11, Xi = 5, Gamma = 0.22, 64 phases; cases/line_layer.toml's
    material without its thickness unless given) by ``method`` on ``cells`` cells across 2b."""
    d = tomllib.loads(CASE.read_text())
    for key in ("thickness", "base"):
        d["material"].pop(key)
    d["material"].update(material)
    d["grid"]["cells"] = cells
    d["solver"]["method"] = method
    return sr.scene_from_dict(d)


def _thick_against_half_plane(ly: xr.Dataset, hp: xr.Dataset, h: float) -> tuple[float, float]:
    """(max|mu - mu_hp| / max|mu_hp|, max relative penetration difference from the half-plane's plus the
    rigid shift (2(1 - nu^2) Fn / (pi E0)) ln(L_eff / R), L_eff = h e^{d(0)}, §13.6 and §13.3: the
    constant of every offset carries the relaxed compliance 1/E0, the trail's total weight)."""
    assert bool(ly.converged.all()) and bool(hp.converged.all())
    _absolute(ly)
    L_eff = h * math.exp(_log_constant(0.5, "bonded"))
    shift = 2.0 * (1.0 - 0.25) * FN / math.pi * math.log(L_eff / R)  # E0 = 1
    mu = float(np.abs(ly.mu - hp.mu).max()) / float(np.abs(hp.mu).max())
    pen = float(np.abs(ly.penetration / (hp.penetration + shift) - 1.0).max())
    return mu, pen


def test_thick_layer_march_is_the_half_plane_march():
    """The paper's viscoelastic loop, 16 cells, bonded, h = 200 b (the trail, 2 xi0, within 0.05 h): the
    march on the layer against the half-plane's march (``line_march``) on the same grid, mu within 2e-3
    of max|mu| (measured 4.6e-4) and the penetration, with the rigid shift, within 1e-3 (2.0e-4)."""
    hp = _solve(paper_line(16, "march"))
    h = 200.0 * _b()
    mu, pen = _thick_against_half_plane(_solve(paper_line(16, "march", thickness=h)), hp, h)
    assert mu < 2e-3 and pen < 1e-3, (mu, pen)


def test_thick_layer_periodic_method_tends_to_the_half_plane_at_second_order():
    """The same loop by the periodic method, h = 50, 200, 1000 b: mu within 2e-3 of max|mu| and the
    shifted penetration within 1e-3 of the half-plane's periodic method from 200 b on (measured 5.1e-4,
    2.0e-4 at 200 b), the differences falling at least 8 times from 50 b to 200 b (the layer's kernel
    is the half-plane's up to O((x/h)^2) over the trail; measured 16 and 26)."""
    hp = _solve(paper_line(16, "periodic"))
    dev = []
    for ratio in (50.0, 200.0, 1000.0):
        h = ratio * _b()
        dev.append(_thick_against_half_plane(_solve(paper_line(16, "periodic", thickness=h)), hp, h))
    (mu50, pen50), (mu200, pen200), (mu1000, pen1000) = dev
    assert max(mu200, mu1000) < 2e-3 and max(pen200, pen1000) < 1e-3, dev
    assert mu200 < mu50 / 8 and pen200 < pen50 / 8, dev


# -- viscoelastic layer: the periodic method against the march, the mirror ------------------------


def case(cells: int, method: str, base: str, **solver) -> sr.Scene:
    """cases/line_layer.toml (the paper's loop on a coating h = b), the base ``base``."""
    d = tomllib.loads(CASE.read_text())
    d["material"]["base"] = base
    d["grid"]["cells"] = cells
    d["solver"].update(method=method, **solver)
    return sr.scene_from_dict(d)


@pytest.fixture(scope="module", params=["bonded", "frictionless"])
def layer_runs(request):
    """The march and the periodic method on cases/line_layer.toml at 16 and 32 cells, 64 phases."""
    base = request.param
    runs = {(c, m): _solve(case(c, m, base)) for c in (16, 32) for m in ("march", "periodic")}
    return base, runs


def _periodic_against_march(pe: xr.Dataset, ex: xr.Dataset) -> tuple[float, float]:
    """(max|mu difference| / max|mu_march|, max relative penetration difference) over the phases."""
    for ds in (pe, ex):
        assert bool(ds.converged.all()), ds.status.values
        _absolute(ds)
    assert pe.attrs["periodic_converged"] == 1 and ex.attrs["periodic_converged"] == 1
    np.testing.assert_allclose(pe.wt.values, ex.wt.values)
    mu = float(np.abs(pe.mu - ex.mu).max()) / float(np.abs(ex.mu).max())
    return mu, float(np.abs(pe.penetration / ex.penetration - 1.0).max())


def test_layer_periodic_method_approaches_the_march(layer_runs):
    """h = b, Xi = 5, 64 phases: the periodic method against the march on the same grid. The two differ
    by O(dx) (the indenter-frame and lab cells), so the mu and penetration differences are at least
    halved from 16 to 32 cells (measured, benchmarks/line_layer_methods.md: mu 8.4% -> 2.6% of max|mu|
    bonded, 7.0% -> 2.7% frictionless; the contact is 0.78 b wide, fewer cells than on the half-plane,
    which is at 0.99% at 32 cells; no absolute bound is asserted: none was set before measuring). The
    periodic method is not the time-parametric loop: its sweeps change it."""
    base, runs = layer_runs
    mu16, pen16 = _periodic_against_march(runs[16, "periodic"], runs[16, "march"])
    mu32, pen32 = _periodic_against_march(runs[32, "periodic"], runs[32, "march"])
    assert mu32 < 0.5 * mu16 and pen32 < 0.5 * pen16, (mu16, mu32, pen16, pen32)
    assert runs[32, "periodic"].attrs["sweeps"] > 1


def test_layer_march_periodic_state_is_mirror_symmetric(layer_runs):
    """p(wt + pi, x) = p(wt, -x), mu(wt + pi) = -mu(wt), delta(wt + pi) = delta(wt) (docs/theory.md §4.5),
    both halves marched (32 cells): the pressure to 1e-3 of max p, mu within 4 (b/R) cycle_change and
    the penetration within 4 cycle_change delta (the bounds of tests/test_line_march.py)."""
    _, runs = layer_runs
    ex = runs[32, "march"]
    change = float(ex.attrs["cycle_change"])
    k = ex.sizes["wt"] // 2
    assert np.allclose(ex.wt.values[k:] - ex.wt.values[:k], np.pi)
    p = ex.pressure.values
    assert np.abs(p[k:] - p[:k, ::-1]).max() < 1e-3 * p.max()
    mu, delta = ex.mu.values, ex.penetration.values
    assert np.abs(mu[k:] + mu[:k]).max() <= 4.0 * (ex.attrs["a0"] / R) * change
    assert np.abs(delta[k:] - delta[:k]).max() <= 4.0 * change * delta.max()


def test_layer_periodic_method_without_the_mirror_copy_is_mirror_symmetric():
    """The periodic method with every phase solved (mirror = false), 16 cells, bonded: the symmetry is
    not imposed (each phase its own problem), and the sweeps stop at a relative change sweep_change
    (3.1e-5 here) from the fixed point, so the mirror images agree within sweep_change of max p and of
    max|mu| (measured 2.1e-6 for both), the penetration within sweep_change of max delta (1.9e-7)."""
    ds = _solve(case(16, "periodic", "bonded", mirror=False))
    assert bool(ds.converged.all()) and ds.attrs["sweeps"] > 1
    change = float(ds.attrs["sweep_change"])
    assert 0.0 < change < ds.attrs["cycle_tolerance"]
    k = ds.sizes["wt"] // 2
    p, mu, delta = ds.pressure.values, ds.mu.values, ds.penetration.values
    assert np.abs(p[k:] - p[:k, ::-1]).max() < change * p.max()
    assert np.abs(mu[k:] + mu[:k]).max() < change * np.abs(mu).max()
    assert np.abs(delta[k:] - delta[:k]).max() < change * delta.max()
