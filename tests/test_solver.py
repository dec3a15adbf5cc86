"""The contact solver: its checks are honest on failure; an independent residual check."""

import numpy as np

import spectralrecip as sr
from spectralrecip import greens
from spectralrecip.convolution import Convolver
from spectralrecip.reference import hereditary_kernel
from spectralrecip.solver import solve_phase

from .conftest import make_scene


def _elastic_problem(n=25, dx=0.05):
    x = (np.arange(n) - n // 2) * dx
    X, Y = np.meshgrid(x, x, indexing="ij")
    K = greens.love_influence(
        *np.meshgrid(np.arange(-n + 1, n) * dx, np.arange(-n + 1, n) * dx, indexing="ij"), dx, dx, 0.5
    )
    conv = Convolver((n, n), backend="numpy")
    conv.set_kernel(K / 1.0)
    return conv, (X**2 + Y**2) / 2.0


def test_failed_solve_reports_the_violation():
    """A stopped iteration must not hide penetrating cells in its diagnostics (review finding)."""
    conv, h = _elastic_problem()
    Fn = 0.02
    a = (3 * Fn / (4 / 0.75)) ** (1 / 3)
    tiny = np.zeros(h.shape)
    tiny[12, 12] = 1.0
    sol = solve_phase(
        conv, h, Fn, 0.05**2, Fn / (np.pi * a**2), a**2, max_iterations=1, p_init=tiny, delta_init=0.1
    )
    assert not sol.converged
    assert sol.min_gap < -1e-3  # the penetrating cells are seen
    assert sol.complementarity >= 0


def test_solution_satisfies_an_independent_kernel():
    """Re-check a viscoelastic solution with the real-space hereditary kernel (numpy FFT backend)."""
    scene = make_scene(wt=[-0.4 * np.pi], cells=12, half_width=1.3)
    ds = sr.solve(scene)
    assert bool(ds.converged[0])
    n, dx = ds.attrs["n"], ds.attrs["dx"]
    idx = np.arange(-n + 1, n)
    mat = scene.material
    K = hereditary_kernel(
        idx, np.arange(n), dx, 0.5, mat.Einf, mat.C[0], 1.0, 5.0, float(ds.wt[0]), panels=1500
    )
    conv = Convolver((n, n), backend="numpy")
    conv.set_kernel(np.concatenate([K[:, :0:-1], K], axis=1))
    p = ds.pressure.values[0]
    x2 = ds.x.values[:, None] ** 2 + ds.y.values[None, :] ** 2
    gap = x2 / 2.0 - float(ds.penetration[0]) + conv(p)
    scale = ds.attrs["a0"] ** 2
    # measured: |gap| <= 7e-5 a0^2/R in contact (the penetration is 0.56 a0^2/R)
    assert np.abs(gap[p > 0]).max() < 5e-4 * scale
    assert gap[p <= 0].min() > -1e-4 * scale
