"""Indenters behind the protocol (spectralrecip/indenter.py): ellipsoid and flat punch against their
analytic elastic solutions, and an asymmetric indenter whose second half-cycle is solved, not copied."""

import tomllib

import numpy as np
import pytest
from scipy.integrate import dblquad

import spectralrecip as sr
from spectralrecip.indenter import hertz_elliptical, indenter_from_dict

from .conftest import ESTAR0, FN_PAPER, make_scene


def _scene(indenter: dict, Einf: float = 1.0, cells: float = 32, **kw) -> sr.Scene:
    d = tomllib.loads(make_scene(Einf=Einf, cells=cells, **kw).text)
    d["indenter"] = indenter
    d["solver"]["error_estimate"] = False
    return sr.scene_from_dict(d)


def test_elliptical_hertz_solves_the_contact_problem_it_states():
    """An independent check of ``hertz_elliptical``: the Boussinesq integral of its ellipsoidal
    pressure, u = (1/(pi E*)) int p / r dA, by adaptive quadrature in polar coordinates around the
    point, equals delta - h at three points inside the ellipse; and the load integrates to Fn."""
    Rx, Ry, Fn, E = 2.0, 0.5, 0.02, 1.5
    a, b, p0, delta = hertz_elliptical(Fn, Rx, Ry, E)
    assert a > b  # the major axis lies along the flatter direction

    def u(x0, y0):
        def rho_max(t):  # the ellipse boundary from (x0, y0) along direction t
            c, s = np.cos(t), np.sin(t)
            A, B, C = (
                (c / a) ** 2 + (s / b) ** 2,
                2 * (x0 * c / a**2 + y0 * s / b**2),
                (x0 / a) ** 2 + (y0 / b) ** 2 - 1,
            )
            return (-B + np.sqrt(B * B - 4 * A * C)) / (2 * A)

        def f(rho, t):  # p / r * r drho dt
            x, y = x0 + rho * np.cos(t), y0 + rho * np.sin(t)
            return p0 * np.sqrt(max(1 - (x / a) ** 2 - (y / b) ** 2, 0.0))

        return dblquad(f, 0, 2 * np.pi, 0, rho_max, epsabs=1e-12, epsrel=1e-10)[0] / (np.pi * E)

    for x0, y0 in [(0.0, 0.0), (0.5 * a, 0.0), (0.3 * a, 0.6 * b)]:
        assert u(x0, y0) == pytest.approx(delta - x0**2 / (2 * Rx) - y0**2 / (2 * Ry), rel=1e-7)
    assert 2 * np.pi * a * b * p0 / 3 == pytest.approx(Fn, rel=1e-14)
    # nearly round: sqrt(a b) is the Hertz radius of the equivalent sphere sqrt(Rx Ry) to second
    # order in the ellipticity (Greenwood 1985): within 1e-4 for Ry/Rx = 1.01
    a1, b1, _, _ = hertz_elliptical(Fn, 1.0, 1.01, E)
    assert np.sqrt(a1 * b1) == pytest.approx(np.cbrt(3 * Fn * np.sqrt(1.01) / (4 * E)), rel=1e-4)
    assert b1 > a1  # the major axis along y, the flatter direction


def _ellipse_fit(ds):
    """Semi-axes and peak pressure of the solved field, from a least-squares fit of
    p^2 = p0^2 (1 - x^2/a^2 - y^2/b^2) over the contact cells with all four neighbours in contact."""
    p, c = ds.pressure.values[0], ds.contact.values[0]
    inner = c.copy()
    inner[1:-1, 1:-1] &= c[:-2, 1:-1] & c[2:, 1:-1] & c[1:-1, :-2] & c[1:-1, 2:]
    X, Y = np.meshgrid(ds.x.values, ds.y.values, indexing="ij")
    A = np.stack([np.ones(inner.sum()), X[inner] ** 2, Y[inner] ** 2], axis=1)
    c0, cx, cy = np.linalg.lstsq(A, p[inner] ** 2, rcond=None)[0]
    return np.sqrt(-c0 / cx), np.sqrt(-c0 / cy), np.sqrt(c0)


@pytest.mark.slow
def test_ellipsoid_is_elliptical_hertz_at_64_cells():
    """Rx/Ry = 4 elastic: semi-axes, p0 and penetration within 0.5% of elliptical Hertz (Johnson)."""
    Rx, Ry = 2.0, 0.5
    ds = sr.solve(_scene({"shape": "ellipsoid", "Rx": Rx, "Ry": Ry}, cells=64, wt=[0.0], half_width=1.3))
    ax, ay, p0, delta = hertz_elliptical(FN_PAPER, Rx, Ry, ESTAR0)
    fx, fy, fp0 = _ellipse_fit(ds)
    assert fx == pytest.approx(ax, rel=5e-3) and fy == pytest.approx(ay, rel=5e-3)
    assert fp0 == pytest.approx(p0, rel=5e-3)
    assert float(ds.penetration[0]) == pytest.approx(delta, rel=5e-3)
    assert float(ds.attrs["a0"]) == pytest.approx(ax)


def test_ellipsoid_with_equal_radii_is_the_sphere():
    sphere = sr.solve(_scene({"shape": "sphere", "R": 1.0}, Einf=11.0, n_phases=4, cells=12))
    ell = sr.solve(_scene({"shape": "ellipsoid", "Rx": 1.0, "Ry": 1.0}, Einf=11.0, n_phases=4, cells=12))
    np.testing.assert_allclose(ell.mu.values, sphere.mu.values, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(ell.penetration.values, sphere.penetration.values, rtol=1e-12)


def test_flat_punch_converges_to_sneddon():
    """A sharp-edged flat punch, elastic: F = 2 a E* delta (Sneddon). The cells whose x-average
    (docs/theory.md §6.6) straddles the wall are out of contact, so the discrete face is smaller by
    O(dx) and the penetration converges at first order: the error falls from 32 to 64 cells across
    2a (by half, asymptotically; less than three quarters asked), and the Richardson extrapolation
    2 delta_64 - delta_32, which removes the first-order term, is within 0.5% of Sneddon. The
    contact is the face, less that rim."""
    a = 0.2
    want = FN_PAPER / (2 * a * ESTAR0)
    delta = {}
    for cells in (32, 64):
        ds = sr.solve(_scene({"shape": "punch", "a": a}, cells=cells, wt=[0.0], half_width=1.3))
        delta[cells] = float(ds.penetration[0])
        r = np.hypot(*np.meshgrid(ds.x.values, ds.y.values, indexing="ij"))
        c = ds.contact.values[0]
        assert not c[r > a].any() and c[r < a - ds.attrs["dx"]].all()
    e32, e64 = delta[32] / want - 1, delta[64] / want - 1
    assert 0 < e64 < 0.75 * e32 < 0.03
    assert abs((2 * delta[64] - delta[32]) / want - 1) < 5e-3


def test_rounded_punch_tends_to_sneddon_as_the_edge_shrinks():
    a, want = 0.2, FN_PAPER / (2 * 0.2 * ESTAR0)
    err = []
    for edge in (0.4, 0.1):
        ds = sr.solve(_scene({"shape": "punch", "a": a, "edge": edge}, cells=32, wt=[0.0], half_width=1.6))
        err.append(abs(float(ds.penetration[0]) / want - 1))
    assert err[1] < err[0] < 0.2


def test_asymmetric_indenter_solves_its_second_half_cycle():
    """An ellipsoid turned by 30 degrees is not mirror symmetric in x: no phase is copied. It is
    symmetric under (x, y) -> (-x, -y), so the solved phase wt + pi is the point mirror of wt and
    mu(wt + pi) = -mu(wt), to the solver's tolerance: a check of the solved half."""
    ind = {"shape": "ellipsoid", "Rx": 1.6, "Ry": 0.7, "angle": 30.0}
    assert not indenter_from_dict(ind).mirror_symmetric
    assert indenter_from_dict({**ind, "angle": 90.0}).mirror_symmetric
    ds = sr.solve(_scene(ind, Einf=11.0, n_phases=8, cells=12))
    assert ds.attrs["phases_mirrored"] == 0 and not ds.mirrored.values.any()
    assert ds.recip.all_converged()
    half = ds.sizes["wt"] // 2
    np.testing.assert_allclose(ds.mu.values[half:], -ds.mu.values[:half], rtol=1e-6, atol=1e-9)
    p = ds.pressure.values
    np.testing.assert_allclose(p[half:], p[:half, ::-1, ::-1], atol=1e-6 * p.max())
    assert not np.allclose(p[half:], p[:half, ::-1, :], atol=1e-3 * p.max())  # not the x-mirror


def test_bad_indenters_get_one_line_errors():
    with pytest.raises(ValueError, match="shape must be one of"):
        indenter_from_dict({"shape": "cone", "R": 1.0})
    with pytest.raises(ValueError, match="ellipsoid needs Rx, Ry"):
        indenter_from_dict({"shape": "ellipsoid", "Rx": 1.0})
    with pytest.raises(ValueError, match="a must be a positive"):
        indenter_from_dict({"shape": "punch", "a": -1.0})
    with pytest.raises(ValueError, match=r"sphere needs R .*got \['R', 'Rx'\]"):
        indenter_from_dict({"shape": "sphere", "R": 1.0, "Rx": 2.0})


def _sphere_map(tmp_path, R=1.0, spacing=0.01, half=0.6, name="sphere.npy"):
    x = np.arange(-half, half + 1e-12, spacing)
    X, Y = np.meshgrid(x, x, indexing="ij")
    np.save(tmp_path / name, (X**2 + Y**2) / (2 * R))
    return tmp_path / name


def test_a_sphere_given_as_a_height_map_reproduces_the_sphere(tmp_path):
    """The bicubic spline of the map is exact for the paraboloid, and the fitted equivalent sphere
    is R itself: the same grid, the same loop, to round-off."""
    path = _sphere_map(tmp_path)
    as_map = sr.solve(
        _scene({"shape": "map", "file": str(path), "spacing": 0.01}, Einf=11.0, n_phases=4, cells=12)
    )
    sphere = sr.solve(_scene({"shape": "sphere", "R": 1.0}, Einf=11.0, n_phases=4, cells=12))
    assert as_map.attrs["R"] == pytest.approx(1.0, rel=1e-10)
    assert as_map.attrs["phases_mirrored"] == sphere.attrs["phases_mirrored"] > 0
    for name in ("mu", "penetration", "contact_area"):
        np.testing.assert_allclose(as_map[name].values, sphere[name].values, rtol=1e-8, atol=1e-14)


def test_a_height_map_is_read_beside_its_scene_and_checked(tmp_path):
    _sphere_map(tmp_path, name="m.npy")
    d = tomllib.loads(make_scene(Einf=1.0, wt=[0.0], cells=12).text)
    d["indenter"] = {"shape": "map", "file": "m.npy", "spacing": 0.01}
    (tmp_path / "s.toml").write_text(sr.scene.to_toml(d))
    assert sr.load_scene(tmp_path / "s.toml").indenter.R == pytest.approx(1.0)
    x = np.linspace(-1, 1, 21)
    X, Y = np.meshgrid(x, x, indexing="ij")
    np.save(tmp_path / "tilted.npy", (X**2 + Y**2) / 2 + 0.3 * X**3)  # not symmetric in x
    assert not indenter_from_dict(
        {"shape": "map", "file": str(tmp_path / "tilted.npy"), "spacing": 0.1}
    ).mirror_symmetric
    np.save(tmp_path / "flat.npy", np.zeros((8, 8)))
    with pytest.raises(ValueError, match="no positive mean curvature"):
        indenter_from_dict({"shape": "map", "file": str(tmp_path / "flat.npy"), "spacing": 0.1})
    with pytest.raises(ValueError, match="cannot read the height map"):
        indenter_from_dict({"shape": "map", "file": str(tmp_path / "none.npy"), "spacing": 0.1})
    small = indenter_from_dict({"shape": "map", "file": str(tmp_path / "m.npy"), "spacing": 0.001})
    with pytest.raises(ValueError, match="beyond the height map"):
        small.height(np.array([0.5]), np.array([0.0]))
