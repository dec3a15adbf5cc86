"""A stroke along any direction of the plane (``[motion] angle``): the solvers work in the stroke's
frame (the indenter turned by the angle, ``indenter.Turned``), and Ft_x, Ft_y are the lab components."""

import tomllib

import numpy as np
import pytest

import spectralrecip as sr

from .conftest import make_scene


def _scene(angle: float = 0.0, indenter: dict | None = None, **kw) -> sr.Scene:
    d = tomllib.loads(make_scene(n_phases=8, cells=12, **kw).text)
    if angle:
        d["motion"]["angle"] = angle
    if indenter is not None:
        d["indenter"] = indenter
    d["solver"]["error_estimate"] = False
    return sr.scene_from_dict(d)


def test_an_isotropic_case_at_30_degrees_is_the_0_degree_case_turned():
    ref, turned = sr.solve(_scene()), sr.solve(_scene(30.0))
    np.testing.assert_allclose(turned.mu.values, ref.mu.values, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(turned.pressure.values, ref.pressure.values, rtol=1e-10, atol=1e-12)
    c, s = np.cos(np.radians(30.0)), np.sin(np.radians(30.0))
    np.testing.assert_allclose(turned.Ft_x.values, c * ref.Ft.values, rtol=1e-9, atol=1e-14)
    np.testing.assert_allclose(turned.Ft_y.values, s * ref.Ft.values, rtol=1e-9, atol=1e-14)
    assert "angle = 30.0" in turned.attrs["scene"]
    assert turned.attrs["phases_mirrored"] == ref.attrs["phases_mirrored"] > 0  # a sphere stays symmetric


def test_an_ellipsoid_at_90_degrees_is_its_axes_swapped():
    """The stroke across the long axis of (Rx, Ry) = (1.6, 0.7) is the stroke along x of (0.7, 1.6);
    it differs from the stroke along the long axis as the semi-axes say: the contact is shorter
    along the stroke, so its trail and its friction differ."""
    ell = {"shape": "ellipsoid", "Rx": 1.6, "Ry": 0.7}
    across = sr.solve(_scene(90.0, ell))
    swapped = sr.solve(_scene(0.0, {"shape": "ellipsoid", "Rx": 0.7, "Ry": 1.6}))
    along = sr.solve(_scene(0.0, ell))
    np.testing.assert_allclose(across.mu.values, swapped.mu.values, rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(across.Ft_y.values, swapped.Ft.values, rtol=1e-8, atol=1e-14)
    assert np.max(np.abs(along.mu.values - across.mu.values)) > 0.05 * np.max(np.abs(along.mu.values))


def test_an_oblique_stroke_on_a_turned_ellipsoid_has_a_transverse_force():
    """Axes at 30 degrees to a stroke along x: the force across the stroke is not zero, the lab
    components keep its magnitude, and no phase is copied (the turned profile is not symmetric)."""
    ds = sr.solve(_scene(45.0, {"shape": "ellipsoid", "Rx": 1.6, "Ry": 0.7, "angle": 75.0}))
    assert ds.attrs["phases_mirrored"] == 0
    Ft_perp = -np.sin(np.radians(45.0)) * ds.Ft_x.values + np.cos(np.radians(45.0)) * ds.Ft_y.values
    assert np.max(np.abs(Ft_perp)) > 0.05 * np.max(np.abs(ds.Ft.values))
    np.testing.assert_allclose(np.hypot(ds.Ft_x, ds.Ft_y), np.hypot(ds.Ft, Ft_perp), rtol=1e-12)


def test_angle_is_checked():
    with pytest.raises(ValueError, match="motion.angle = nan: must be finite"):
        _scene(float("nan"))


def test_a_turned_height_map_keeps_its_symmetry_inside_the_map(tmp_path):
    """A sphere given as a height map smaller than its equivalent sphere's radius, stroked at 30
    degrees: the mirror check stays inside the map, finds the symmetry, and the loop is the 0-degree
    one (the bicubic map of a paraboloid is exact, so turning it changes nothing)."""
    x = np.arange(-0.5, 0.5 + 1e-12, 0.01)
    X, Y = np.meshgrid(x, x, indexing="ij")
    np.save(tmp_path / "m.npy", (X**2 + Y**2) / 2.0)
    ind = {"shape": "map", "file": str(tmp_path / "m.npy"), "spacing": 0.01}
    turned, ref = sr.solve(_scene(30.0, ind)), sr.solve(_scene(0.0, ind))
    assert turned.attrs["phases_mirrored"] == ref.attrs["phases_mirrored"] > 0
    np.testing.assert_allclose(turned.mu.values, ref.mu.values, rtol=1e-8, atol=1e-13)
