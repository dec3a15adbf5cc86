"""A layer of finite thickness on a rigid base (issue 15, item 1; docs/theory.md §1.6).

Independent references: the plane-strain equations of the layer solved directly (the symbol), the
sum rule of the real-space coefficients (the symbol at q = 0), the half-space (h -> infinity, with
the first-order rigid shift of the penetration from a separate quadrature), Johnson's thin-layer
(Winkler) limit, ContactMechanics' periodic layered half-space, and the exact lab-frame march.
"""

from __future__ import annotations

import copy
import warnings

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.special import j0

import spectralrecip as sr
from spectralrecip import greens
from spectralrecip.layer import Layer, chi, chi_minus_one, difference_profile
from spectralrecip.material import Material
from spectralrecip.motion import Reciprocating
from spectralrecip.reference import hereditary_kernel, layer_compliance_bvp

from .conftest import FN_PAPER, a0_paper, make_scene, solve_checked, with_march


def _elastic(cells: int, nu: float = 0.5, half_width: float = 1.5, **layer) -> sr.Scene:
    d = {
        "material": {"E0": 1.0, "Einf": 1.0, "nu": nu, **layer},
        "indenter": {"shape": "sphere", "R": 1.0},
        "motion": {"kind": "reciprocating", "xi0": 1.0, "omega": 1.0},
        "load": {"Fn": FN_PAPER},
        "phases": {"wt": [0.0]},
        "grid": {"cells": cells, "half_width": half_width},
        "output": {"fields": ["pressure"], "track": False},
        "solver": {"tolerance": 1e-12, "error_estimate": False},
    }
    return sr.load_scene(d)


def _with_layer(scene: sr.Scene, **layer) -> sr.Scene:
    import tomllib

    d = tomllib.loads(scene.text)
    d["material"].update(layer)
    return sr.scene_from_dict(d)


def _mirror_plate_compliance(q: float, h: float, nu: float) -> float:
    """Surface displacement per unit pressure of the mode cos(q x) on a free plate of thickness 2h loaded
    alike on both faces (unit modulus): by symmetry its mid-plane has u_z = 0 and no shear, the frictionless
    base (docs/theory.md §1.6). Airy stress function phi = cos(qx) (A cosh qz + B qz sinh qz), the
    boundary conditions at z = h solved numerically for A, B, and u_z(h) by quadrature of the plane-strain
    strain eps_zz = (1 - nu^2)(sigma_zz - nu/(1 - nu) sigma_xx) over 0 < z < h. Independent of ``chi``
    and of ``layer_compliance_bvp``."""
    t = q * h
    # f'(h) = 0 and q^2 f(h) = 1 (sigma_xz = 0, sigma_zz = -cos(qx) at the top face)
    M = np.array([[np.sinh(t), np.sinh(t) + t * np.cosh(t)], [q * q * np.cosh(t), q * q * t * np.sinh(t)]])
    A, B = np.linalg.solve(M, np.array([0.0, 1.0]))

    def eps_zz(z: float) -> float:
        f = A * np.cosh(q * z) + B * q * z * np.sinh(q * z)
        f2 = A * q * q * np.cosh(q * z) + B * q * q * (2.0 * np.cosh(q * z) + q * z * np.sinh(q * z))
        return (1.0 - nu**2) * (-q * q * f - nu / (1.0 - nu) * f2)  # sigma_zz = -q^2 f, sigma_xx = f''

    return -quad(eps_zz, 0.0, h, epsabs=0.0, epsrel=1e-13, limit=200)[0]


@pytest.mark.parametrize("nu", [0.0, 0.3, 0.5])
def test_frictionless_base_against_the_mirror_plate(nu):
    """The frictionless base's symbol (T4c) against the symmetrically loaded free plate of thickness 2h
    (Airy stress function, ``_mirror_plate_compliance``) from q h = 0.02 to 6, to 1e-10; and its closed-form
    limits: the thin layer's Winkler compliance (1 - nu^2) h (stiffness E/((1 - nu^2) h)) as q h -> 0, with
    the next term -2 (1 - nu^2) h (q h)^4 / 90, and the half-space's 2 (1 - nu^2)/q for q h >> 1."""
    h = 0.7
    layer = Layer(nu, h, "frictionless")
    for t in (0.02, 0.3, 1.0, 2.5, 6.0):
        q = t / h
        assert float(layer.symbol(q)) == pytest.approx(_mirror_plate_compliance(q, h, nu), rel=1e-10)
    assert float(layer.symbol(0.0)) == pytest.approx((1 - nu**2) * h, rel=1e-14)
    t = 0.05
    thin = 2 * (1 - nu**2) * h * (0.5 - t**4 / 90)
    assert float(layer.symbol(t / h)) == pytest.approx(thin, rel=1e-9)
    q = 30.0 / h
    assert float(layer.symbol(q)) == pytest.approx(2 * (1 - nu**2) / q, rel=1e-15)


@pytest.mark.parametrize("base", ["bonded", "frictionless"])
@pytest.mark.parametrize("nu", [0.0, 0.3, 0.49])
def test_layer_function_against_the_plane_strain_equations(base, nu):
    """chi(qh) of eqs. (T4b), (T4c) against the layer's Navier equations integrated through its depth."""
    for t in (0.02, 0.3, 1.0, 3.0, 6.0):
        ref = layer_compliance_bvp(t, 1.0, nu, base) / (2.0 * (1.0 - nu**2) / t)
        assert float(chi(t, nu, base)) == pytest.approx(ref, rel=1e-9)
    t = np.array([0.1, 5.0, 30.0, 400.0])  # chi - 1 in its cancellation-free form, also where cosh overflows
    with np.errstate(over="ignore", invalid="ignore"):
        if base == "bonded":
            k = 3 - 4 * nu
            direct = (k * np.sinh(2 * t) - 2 * t) / (k * np.cosh(2 * t) + 2 * t**2 + (1 + k * k) / 2) - 1
        else:
            direct = (np.cosh(2 * t) - 1) / (np.sinh(2 * t) + 2 * t) - 1
    got = chi_minus_one(t, nu, base)
    np.testing.assert_allclose(got[:2], direct[:2], rtol=1e-10)
    assert np.all(np.isfinite(got)) and abs(got[-1]) < 1e-300


@pytest.mark.parametrize("base", ["bonded", "frictionless"])
def test_difference_profile_against_direct_quadrature(base):
    """The tabulated d(rho) = int (chi - 1) J0(t rho) dt (eq. (T4d)) against scipy's adaptive quadrature."""
    nu = 0.3
    for rho in (0.0, 0.137, 1.0, 2.71, 7.5):
        ref = quad(lambda t, r=rho: float(chi_minus_one(t, nu, base)) * j0(t * r), 0, 60, limit=400)[0]
        assert float(difference_profile(rho, nu, base)) == pytest.approx(ref, abs=1e-9)


@pytest.mark.parametrize("base", ["bonded", "frictionless"])
@pytest.mark.parametrize("h", [0.03, 0.3])
def test_layer_coefficients_sum_to_the_symbol_at_zero(base, h):
    """A uniform unit pressure on every cell displaces the layer by its symbol at q = 0, (1+nu)(1-2nu)h/(1-nu)
    (bonded) or (1-nu^2) h (frictionless): the sum of the coefficients over all offsets, collocated and
    x-averaged (the layer's kernel decays exponentially, so the offsets within 45 h hold all of it)."""
    nu, dx = 0.3, 0.1
    solid = Layer(nu, h, base)
    n = int(45 * h / dx) + 3
    X, Y = np.meshgrid(np.arange(-n, n + 1) * dx, np.arange(-n, n + 1) * dx, indexing="ij")
    exact = (1 + nu) * (1 - 2 * nu) * h / (1 - nu) if base == "bonded" else (1 - nu**2) * h
    assert float(solid.symbol(0.0)) == pytest.approx(exact, rel=1e-12)
    assert solid.cell(X, Y, dx, dx).sum() == pytest.approx(exact, rel=1e-9)
    assert solid.cell_x(X, Y, dx, dx).sum() == pytest.approx(exact, rel=1e-9)


@pytest.mark.slow
def test_layer_kernel_with_memory_against_the_real_space_hereditary_kernel():
    """The assembled time-parametric kernel of a layer (memory trail, near-trail patches) against the
    layer's cell coefficient integrated along the past trajectory (``reference.hereditary_kernel``):
    the tolerances of the half-space's test (tests/test_greens.py)."""
    layer = {"thickness": 2.0, "base": "bonded"}
    mat = Material(Einf=11.0, C=(1.0 - 1.0 / 11.0,), tau=(5.0,), nu=0.5, **layer)
    solid = mat.solid
    wts = [-0.45 * np.pi, 0.3 * np.pi]  # just after a reversal (turning point within the domain), mid-stroke
    A = greens.KernelAssembler(mat, Reciprocating(xi0=3.0, omega=1.0), (11, 11), 1.0, wts)
    for i, wt in enumerate(wts):
        ref = hereditary_kernel(
            np.arange(-10, 11),
            np.arange(11),
            1.0,
            0.5,
            11.0,
            mat.C[0],
            3.0,
            5.0,
            wt,
            panels=1000,
            solid=solid,
        )
        err = A.kernel(i) - ref
        assert np.max(np.abs(err)) < 1e-2 * np.max(np.abs(ref))
        assert np.sqrt(np.mean(err**2)) < 1e-3 * np.max(np.abs(ref))


def _first_order_shift(Fn: float, nu: float, h: float, E0: float = 1.0) -> float:
    """Fn D(0) / E0: the uniform part of the difference kernel, D(0) = (1-nu^2)/(pi h) int (chi - 1) dt,
    lowers every displacement equally (a rigid shift of the penetration, the pressure unchanged)."""
    d0 = quad(lambda t: float(chi_minus_one(t, nu, "bonded")), 0, np.inf)[0]
    return Fn * (1.0 - nu**2) / (np.pi * h) * d0 / E0


def test_thick_layer_is_the_half_space_elastic():
    """h = 50 a0: p0 and the area within 0.1% of the half-space; the penetration within 0.1% of the
    half-space's lowered by the first-order rigid shift (1.5% here); h = 1000 a0: within 0.1% as it is."""
    a0 = a0_paper()
    hs = sr.solve(_elastic(32))
    for h, shifted in ((50 * a0, True), (1000 * a0, False)):
        ly = sr.solve(_elastic(32, thickness=h))
        assert float(ly.pressure.max()) == pytest.approx(float(hs.pressure.max()), rel=1e-3)
        assert float(ly.contact_area[0]) == pytest.approx(float(hs.contact_area[0]), rel=1e-3)
        ref = float(hs.penetration[0]) + (_first_order_shift(FN_PAPER, 0.5, h) if shifted else 0.0)
        assert float(ly.penetration[0]) == pytest.approx(ref, rel=1e-3)
    assert "not the layer's contact" in ly.attrs["elastic_solid"]


def test_thick_layer_viscoelastic_loop_is_the_half_space():
    """The paper's loop (32 cells, 16 phases) on a layer h = 50 a0: mu within 0.1% of max|mu|, area and
    peak pressure within 0.1% at every phase, penetration within 0.1% after the first-order shift."""
    scene = make_scene(n_phases=16, cells=32, fields=("pressure",))
    hs = solve_checked(scene)
    h = 50 * a0_paper()
    ly = solve_checked(_with_layer(scene, thickness=h))
    assert np.max(np.abs(ly.mu - hs.mu).values) < 1e-3 * float(np.abs(hs.mu).max())
    np.testing.assert_allclose(ly.contact_area.values, hs.contact_area.values, rtol=1e-3)
    peak = ("x", "y")
    np.testing.assert_allclose(ly.pressure.max(peak).values, hs.pressure.max(peak).values, rtol=1e-3)
    shift = _first_order_shift(FN_PAPER, 0.5, h)
    np.testing.assert_allclose(ly.penetration.values, hs.penetration.values + shift, rtol=1e-3)


@pytest.mark.parametrize("base", ["bonded", "frictionless"])
def test_thin_compressible_layer_tends_to_the_winkler_limit(base):
    """Johnson's thin layer: p = k u with k = E (1-nu)/((1+nu)(1-2nu) h) (bonded, uniaxial strain) or
    k = E/((1-nu^2) h) (frictionless, plane strain per Fourier mode), whose sphere contact has
    delta = sqrt(Fn/(pi k R)), a^2 = 2 R delta, p0 = k delta. nu = 0.3, 128 cells across 2 a0 (Hertz):
    the penetration's deviation falls by at least 1.5 each time h halves (first order in h/a), and at
    h = a0/40 the penetration and p0 are within 0.1%, the area within 2%."""
    nu, R = 0.3, 1.0
    a0 = a0_paper()
    dev = []
    for ratio in (0.1, 0.05, 0.025):
        h = ratio * a0
        k = (1 - nu) / ((1 + nu) * (1 - 2 * nu) * h) if base == "bonded" else 1.0 / ((1 - nu**2) * h)
        delta = np.sqrt(FN_PAPER / (np.pi * k * R))
        ds = sr.solve(_elastic(128, nu=nu, half_width=1.0, thickness=h, base=base))
        assert bool(ds.converged.all())
        dev.append(
            (
                float(ds.penetration[0]) / delta - 1,
                float(ds.pressure.max()) / (k * delta) - 1,
                float(ds.contact_area[0]) / (2 * np.pi * R * delta) - 1,
            )
        )
    pen = [abs(d[0]) for d in dev]
    assert pen[0] > 1.5 * pen[1] > 2.25 * pen[2], dev
    assert pen[2] < 1e-3 and abs(dev[2][1]) < 1e-3 and abs(dev[2][2]) < 0.02, dev


def test_bonded_layer_against_contactmechanics_periodic():
    """An elastic sphere on a bonded layer h = a0, nu = 0.3, 32 cells across 2 a0, against ContactMechanics'
    PeriodicFFTElasticHalfSpace(thickness=h) on a period of 16 a0 (the layer's kernel is below 1e-8 of its
    peak at 14 h, so the periodic images do not count): area and peak pressure within 0.5%."""
    from ContactMechanics import PeriodicFFTElasticHalfSpace
    from ContactMechanics.Systems import NonSmoothContactSystem
    from SurfaceTopography import Topography

    nu, R = 0.3, 1.0
    a0 = a0_paper()
    ours = sr.solve(_elastic(32, nu=nu, thickness=a0))
    dx = a0 / 16
    n = 256
    L = n * dx
    x = (np.arange(n) - n // 2) * dx
    heights = -(x[:, None] ** 2 + x[None, :] ** 2) / (2 * R)
    substrate = PeriodicFFTElasticHalfSpace((n, n), 1.0, physical_sizes=(L, L), thickness=a0, poisson=nu)
    system = NonSmoothContactSystem(substrate, Topography(heights, physical_sizes=(L, L)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = system.minimize_proxy(
            external_force=FN_PAPER, pentol=1e-12 * a0**2 / R, forcetol=1e-12, maxiter=100000
        )
    assert res.success
    p = np.abs(np.asarray(res.jac)) / dx**2
    area_cm, p0_cm = float((p > 0).sum() * dx * dx), float(p.max())
    # like for like: ContactMechanics counts the cells in contact; our contact_area locates the edges
    # inside the cells (docs/theory.md §6.8), so the count of our cells with p > 0 is compared
    area_ours = float((ours.pressure.values[0] > 0).sum()) * float(ours.attrs["dx"]) ** 2
    assert area_ours == pytest.approx(area_cm, rel=5e-3)
    assert float(ours.pressure.max()) == pytest.approx(p0_cm, rel=5e-3)


@pytest.mark.slow
@pytest.mark.parametrize("base", ["bonded", "frictionless"])
def test_layer_loop_three_methods(base):
    """A coating h = a0 under the paper's loop, 16 cells, 16 phases: the periodic loop is at most a
    quarter of the time-parametric loop's distance from the exact march (the half-space's test,
    tests/test_periodic.py), and all three solve every phase."""
    scene = _with_layer(make_scene(n_phases=16, cells=16, fields=()), thickness=a0_paper(), base=base)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        tp = sr.solve(scene)
    import dataclasses

    per = solve_checked(
        dataclasses.replace(
            scene, solver=dataclasses.replace(scene.solver, method="periodic", error_estimate=False)
        )
    )
    march = solve_checked(with_march(scene, error_estimate=False))
    assert tp.converged.all() and per.converged.all() and march.converged.all()
    scale = float(np.abs(march.mu).max())
    e_tp = float(np.max(np.abs(tp.mu - march.mu))) / scale
    e_per = float(np.max(np.abs(per.mu - march.mu))) / scale
    assert e_per < 0.25 * e_tp, (e_per, e_tp)
    assert march.attrs["thickness"] == pytest.approx(a0_paper())


def test_layer_scene_round_trips_and_bad_layers():
    scene = _elastic(8, thickness=0.3, base="frictionless")
    again = sr.load_scene(__import__("tomllib").loads(scene.to_toml()))
    assert again.material == scene.material and again.material.solid == Layer(0.5, 0.3, "frictionless")
    base = {
        "material": {"E0": 1.0, "Einf": 11.0, "tau": 5.0, "nu": 0.5},
        "indenter": {"shape": "sphere", "R": 1.0},
        "motion": {"kind": "reciprocating", "xi0": 1.0, "omega": 1.0},
        "load": {"Fn": 0.0186},
        "grid": {"cells": 8},
    }
    for layer, words in (
        ({"thickness": 0.0}, ["thickness = 0.0", "positive"]),
        ({"thickness": -1.0}, ["thickness = -1.0", "positive"]),
        ({"thickness": 0.2, "base": "glued"}, ["base = 'glued'", "'bonded' or 'frictionless'"]),
        ({"base": "bonded"}, ["base", "without a thickness"]),
        ({"thickness": "thin"}, ["material.thickness", "'thin'", "must be a number"]),
    ):
        d = copy.deepcopy(base)
        d["material"].update(layer)
        with pytest.raises(ValueError) as info:
            sr.load_scene(d)
        message = str(info.value)
        assert "\n" not in message
        for w in words:
            assert w in message, (w, message)


def test_layer_case_is_a_coating_of_one_contact_radius():
    from pathlib import Path

    scene = sr.load_scene(Path(__file__).resolve().parents[1] / "cases" / "layer_bonded.toml")
    assert scene.material.solid == Layer(0.5, scene.material.thickness, "bonded")
    assert scene.material.thickness == pytest.approx(scene.a0, rel=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("h", [1.0, 0.5])
def test_thin_layer_kernel_with_memory_refines_the_trail(h):
    """A layer of one and of half a cell: the trail's sub-lattice is refined (``Layer.trail_subcells``: the
    sub-cell no longer than h/4), and the memory kernel keeps the half-space's bounds (tests/test_greens.py)
    against the real-space hereditary kernel. The reference splits the integrand: the half-space part with
    the fine panels of that test, the smooth difference kernel's part (the layer's minus the half-space's
    on the same nodes) with fewer."""
    mat = Material(Einf=11.0, C=(1.0 - 1.0 / 11.0,), tau=(5.0,), nu=0.5, thickness=h)
    wt = -0.45 * np.pi
    A = greens.KernelAssembler(mat, Reciprocating(xi0=3.0, omega=1.0), (11, 11), 1.0, [wt])
    assert A.subcells == (4 if h == 1.0 else 8)
    ix, iy = np.arange(-10, 11), np.arange(11)
    args = (ix, iy, 1.0, 0.5, 11.0, mat.C[0], 3.0, 5.0, wt)
    ref = hereditary_kernel(*args, panels=1000)
    ref += hereditary_kernel(*args, panels=100, solid=mat.solid) - hereditary_kernel(*args, panels=100)
    err = A.kernel(0) - ref
    assert np.max(np.abs(err)) < 1e-2 * np.max(np.abs(ref))
    assert np.sqrt(np.mean(err**2)) < 1e-3 * np.max(np.abs(ref))
