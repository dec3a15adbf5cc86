"""The line contact: a cylinder on a half-plane in plane strain (issue 15, item 2; docs/theory.md §13).

Independent references: the Hertz line contact in closed form (half-width, peak pressure, and the
penetration for the stated reference length), the plane-strain cell coefficients against direct
quadrature, the 1D convolution against a direct sum, steady rolling on a standard linear solid by a
separate nodal discretisation (``line_reference.steady_rolling``; Hunter's solution is checked in
``tests/test_line_hunter.py``), the
relaxed (Xi -> 0) and elastic limits, and the mirror symmetry of the loop.
"""

from __future__ import annotations

import tomllib

import numpy as np
import pytest
import xarray as xr
from scipy.integrate import quad

import spectralrecip as sr
from spectralrecip.line import LineConvolver, LineKernelAssembler, line_solid
from spectralrecip.line_reference import hertz_line, steady_rolling
from spectralrecip.plane_strain import PlaneStrain

FN, R = 0.05, 1.0  # load per unit length, radius: b/R = 0.218 with E0* = 4/3 (the paper's a0/R)
ESTAR0 = 1.0 / (1.0 - 0.25)


def line_scene(E0=1.0, Einf=1.0, tau=5.0, cells=64, wt=None, motion=None, **solver) -> sr.Scene:
    material = {"E0": E0, "Einf": Einf, "nu": 0.5}
    if Einf != E0:
        material["tau"] = tau
    d = {
        "material": material,
        "indenter": {"shape": "cylinder", "R": R},
        "motion": motion or {"kind": "reciprocating", "xi0": 1.0, "omega": 1.0},
        "load": {"Fn": FN},
        "grid": {"cells": cells, "half_width": 1.5},
        "solver": {"error_estimate": False, **solver},
    }
    if wt is not None:
        d["phases"] = {"wt": list(wt)}
    return sr.scene_from_dict(d)


def _cell_ends(ds: xr.Dataset) -> np.ndarray:
    """Per phase, the contact's ends from its cells: the outer faces of the first and last contact cells."""
    x = ds.x.values
    dx = x[1] - x[0]
    out = []
    for c in ds.contact.values:
        on = x[c]
        out.append((on[0] - 0.5 * dx, on[-1] + 0.5 * dx))
    return np.array(out)


def test_plane_strain_cell_coefficients_against_quadrature():
    """cell_x (eq. (T63)) = the line-load displacement -(2 (1 - nu^2)/pi) ln(|u|/L) averaged over source
    and target cells, i.e. against the triangle (dx - |u - x|)+ / dx (adaptive quadrature)."""
    solid, dx, L = PlaneStrain(0.3, reference=2.0), 0.1, 2.0
    c = 2.0 * (1.0 - 0.3**2) / np.pi
    for x in (0.0, 0.1, 0.25, 1.3, -0.7):
        ref, _ = quad(
            lambda u, x=x: (dx - abs(u - x)) / dx * (-c * np.log(abs(u) / L)) if u != 0 else 0.0,
            x - dx,
            x + dx,
            points=[x, 0.0] if abs(x) < dx else [x],
            epsabs=1e-14,
            epsrel=1e-12,
            limit=200,
        )
        assert float(solid.cell_x(x, 0.0, dx, dx)) == pytest.approx(ref, rel=1e-9, abs=1e-13)


def test_line_convolver_equals_direct_sum():
    rng = np.random.default_rng(3)
    for n in (7, 12, 13):
        K = rng.standard_normal(2 * n - 1)
        p = rng.standard_normal((n, 1))
        conv = LineConvolver(n)
        conv.set_kernel(K[:, None])
        direct = np.array([sum(K[i - j + n - 1] * p[j, 0] for j in range(n)) for i in range(n)])
        np.testing.assert_allclose(conv(p)[:, 0], direct, rtol=1e-12, atol=1e-12)


def test_the_line_scene_computes_no_y():
    """(wt, x) fields, forces per unit length, a one-row kernel, the reference depth stated in attrs."""
    scene = line_scene(Einf=11.0, cells=16, wt=[0.0, 0.5])
    ds = sr.solve(scene)
    assert ds.pressure.dims == ("wt", "x") and "y" not in ds.dims
    assert ds.Fn.attrs["units"] == "N/m" and ds.contact_area.attrs["units"] == "m"
    assert ds.attrs["geometry"] == "line" and ds.attrs["reference_length"] == R
    assert "reference_length" in ds.attrs["penetration_reference"]
    n = ds.sizes["x"]
    a = LineKernelAssembler(scene.material, scene.motion, line_solid(scene), n, float(ds.attrs["dx"]), [0.0])
    assert a.kernel(0).shape == (2 * n - 1, 1)


def test_line_dataset_round_trips(tmp_path):
    ds = sr.solve(line_scene(cells=16, wt=[0.0]))
    path = tmp_path / "line.nc"
    ds.to_netcdf(path)
    with xr.open_dataset(path) as back:
        np.testing.assert_array_equal(back.pressure.values, ds.pressure.values)
        assert back.pressure.dims == ("wt", "x")


def test_hertz_line_contact_at_every_phase():
    """Elastic material, reciprocating: Hertz at every phase (64 cells across 2b): b and p0 to 0.2%,
    the penetration against (T64) for the reference length R to 0.2%, mu = 0 by symmetry."""
    ds = sr.solve(line_scene(cells=64, wt=[-np.pi / 2, -0.3, 0.0, 1.1, np.pi / 2]))
    H = hertz_line(FN, R, ESTAR0, reference=R)
    assert bool(ds.converged.all()) and ds.attrs["harmonics_evaluated"] == 0
    np.testing.assert_allclose(ds.recip.contact_edges().values, H.b, rtol=2e-3)
    np.testing.assert_allclose(ds.pressure.max("x").values, H.p0, rtol=2e-3)
    np.testing.assert_allclose(ds.penetration.values, H.delta, rtol=2e-3)
    assert np.all(np.abs(ds.mu.values) < 1e-8)


def test_penetration_for_the_reference_length_at_two_radii():
    """The penetration is measured from the reference depth at the distance L = R (§13.3): against
    (T64), delta = (2 Fn / (pi E*)) (ln(2 R / b) + 1/2), for R = 1 and 2 (32 cells), to 0.2%."""
    d = tomllib.loads(line_scene(cells=32, wt=[0.0]).text)
    for radius in (1.0, 2.0):
        d["indenter"]["R"] = radius
        ds = sr.solve(sr.scene_from_dict(d))
        H = hertz_line(FN, radius, ESTAR0, reference=radius)
        assert float(ds.penetration[0]) == pytest.approx(H.delta, rel=2e-3)


def test_relaxed_limit_small_Xi():
    """Xi -> 0 (tau = 1e-5, the paper's material): the relaxed Hertz line contact with E0, to 0.2%."""
    ds = sr.solve(line_scene(Einf=11.0, tau=1e-5, cells=64, wt=[-np.pi / 2, -0.3 * np.pi, 0.0]))
    H = hertz_line(FN, R, ESTAR0, reference=R)
    assert bool(ds.converged.all())
    np.testing.assert_allclose(ds.recip.contact_edges().values, H.b, rtol=2e-3)
    np.testing.assert_allclose(ds.pressure.max("x").values, H.p0, rtol=2e-3)
    np.testing.assert_allclose(ds.penetration.values, H.delta, rtol=2e-3)


def test_mirror_symmetry_of_the_loop():
    """Solved independently (no mirror copy): p(wt + pi, x) = p(wt, -x) and Ft(wt + pi) = -Ft(wt)
    (docs/theory.md §4.5), for the paper's material at Xi = 5."""
    wt = np.array([-0.4, 0.3, 1.2])
    ds = sr.solve(line_scene(Einf=11.0, cells=32, wt=np.concatenate([wt, wt + np.pi]), mirror=False))
    assert ds.attrs["phases_mirrored"] == 0 and bool(ds.converged.all())
    p = ds.pressure.values
    scale = float(p.max())
    for k in range(wt.size):
        assert np.abs(p[k + wt.size] - p[k][::-1]).max() < 1e-8 * scale
        assert float(ds.Ft[k + wt.size]) == pytest.approx(-float(ds.Ft[k]), rel=1e-7, abs=1e-12)


@pytest.mark.parametrize("v", [0.05, 0.3, 1.0])
def test_steady_rolling_against_an_independent_solution(v):
    """Steady rolling on a standard linear solid (Einf/E0 = 11, tau = 1; v tau / b = 0.23, 1.4, 4.6):
    mu to 2% and the contact's ends to 2% of b (64 cells across 2b; the ends from the contact cells,
    within half a cell, 1.6% of b) against ``steady_rolling`` (801 nodes; not Hunter's closed form)."""
    scene = line_scene(Einf=11.0, tau=1.0, cells=64, motion={"kind": "sliding", "v": v})
    ds = sr.solve(scene)
    ref = steady_rolling(FN, R, 1.0, 11.0, 1.0, v, nodes=801)
    b = scene.a0
    assert bool(ds.converged.all())
    assert float(ds.mu[0]) == pytest.approx(ref.mu, rel=0.02)
    np.testing.assert_allclose(_cell_ends(ds)[0], ref.ends, atol=0.02 * b)
    assert float(ds.mu[0]) < 0  # friction opposes the motion along +x


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"output": {"track": True}}, "track"),
        ({"motion": {"angle": 30.0}}, "angle"),
    ],
)
def test_line_scene_refuses_what_it_does_not_support(change, match):
    d = tomllib.loads(line_scene(Einf=11.0, cells=16, wt=[0.0]).text)
    for table, values in change.items():
        d.setdefault(table, {}).update(values)
    with pytest.raises(ValueError, match=match):
        sr.scene_from_dict(d)


def test_cylinder_needs_a_positive_radius():
    d = tomllib.loads(line_scene(cells=16, wt=[0.0]).text)
    d["indenter"]["R"] = -1.0
    with pytest.raises(ValueError, match="R must be a positive"):
        sr.scene_from_dict(d)


def test_mid_stroke_of_a_long_stroke_is_steady_rolling():
    """The reciprocating kernel (Bessel series in q_x) at mid-stroke, Gamma = b/xi0 = 0.1 and
    v tau = 0.3 (Xi = 0.14): the memory is short against the stroke, so the phase wt = 0 rolls
    steadily at v = xi0 omega (docs/theory.md §4.4): mu against ``steady_rolling`` to 1% at 32 cells
    (the speed changes by O(Xi^2) over a memory time)."""
    b = line_scene(cells=16, wt=[0.0]).a0
    xi0, ell = 10.0 * b, 0.3
    motion = {"kind": "reciprocating", "xi0": xi0, "omega": 1.0}
    ds = sr.solve(line_scene(Einf=11.0, tau=ell / xi0, cells=32, wt=[0.0], motion=motion))
    ref = steady_rolling(FN, R, 1.0, 11.0, ell / xi0, xi0, nodes=801)
    assert bool(ds.converged.all())
    assert float(ds.mu[0]) == pytest.approx(ref.mu, rel=0.01)


def test_real_space_trail_equals_the_bessel_series():
    """The 1D kernel with the trail's hat weights from real-space quadrature along the path (the
    hereditary form, the default) and from the Bessel series on the alias-zone q-grid (as in 2D):
    the paper's material at Xi = 5, 16 cells, 8 phases; they agree to 1e-4 of max |K_mem| (measured
    1.8e-5 at 32 cells)."""
    d = tomllib.loads(line_scene(Einf=11.0, cells=16).text)
    scene = sr.scene_from_dict(d)
    n, dx = scene.grid.resolve(scene.a0)
    wt = np.linspace(-np.pi / 2, np.pi / 2, 8, endpoint=False)
    real = LineKernelAssembler(scene.material, scene.motion, line_solid(scene), n, dx, wt)
    bessel = LineKernelAssembler(scene.material, scene.motion, line_solid(scene), n, dx, wt, trail="bessel")
    assert bessel.harmonics_evaluated > 0 and real.harmonics_evaluated == 0
    elastic = real._elastic / scene.material.Einf
    for i in range(wt.size):
        Kb = bessel.kernel(i)
        assert np.abs(real.kernel(i) - Kb).max() < 1e-4 * np.abs(Kb - elastic).max()


def test_reference_length_shifts_the_kernel_by_the_relaxed_constant():
    """Changing the reference length L adds the same constant to every offset of the kernel, with the
    relaxed compliance (the trail's total weight is sum C_j, M_j(0) = 1; §13.3):
    -(2 (1 - nu^2)/pi) dx ln(L1/L2) / E0, at every phase of the paper's material."""
    scene = line_scene(Einf=11.0, cells=16)
    n, dx = scene.grid.resolve(scene.a0)
    wt = np.array([-1.2, 0.0, 0.9])
    K1 = LineKernelAssembler(scene.material, scene.motion, PlaneStrain(0.5, 1.0), n, dx, wt)
    K2 = LineKernelAssembler(scene.material, scene.motion, PlaneStrain(0.5, 3.0), n, dx, wt)
    shift = -2.0 * 0.75 / np.pi * dx * np.log(1.0 / 3.0) / scene.material.E0
    for i in range(wt.size):
        np.testing.assert_allclose(K2.kernel(i) - K1.kernel(i), shift, rtol=1e-9)


def test_the_line_scene_runs_from_the_command_line(tmp_path):
    """cases/line_cylinder.toml end to end (16 cells): a (wt, x) file and the hysteresis figure
    (no pressure map: it needs (x, y) fields)."""
    from pathlib import Path

    from spectralrecip.cli import main

    scene = Path(__file__).resolve().parents[1] / "cases" / "line_cylinder.toml"
    out = tmp_path / "line.nc"
    assert main(["run", str(scene), "-o", str(out), "--cells", "16", "--plot", str(tmp_path / "figs")]) == 0
    with xr.open_dataset(out) as ds:
        assert ds.pressure.dims == ("wt", "x") and ds.sizes["wt"] == 64
        assert bool((ds.status == "converged").all())
    assert sorted(p.name for p in (tmp_path / "figs").glob("*.png")) == ["line_hysteresis.png"]
