"""Padded FFT convolution against an O(N^2) direct sum."""

import numpy as np
import pytest

from spectralrecip.convolution import Convolver


def _direct(K, p):
    nx, ny = p.shape
    u = np.zeros(p.shape)
    for i in range(nx):
        for j in range(ny):
            u[i, j] = np.sum(K[i - np.arange(nx)[:, None] + nx - 1, j - np.arange(ny)[None, :] + ny - 1] * p)
    return u


@pytest.mark.parametrize("shape", [(12, 13), (16, 16), (13, 12), (7, 5)])
@pytest.mark.parametrize("backend", ["pyfftw", "numpy"])
def test_linear_convolution_exact(shape, backend):
    rng = np.random.default_rng(1)
    K = rng.standard_normal((2 * shape[0] - 1, 2 * shape[1] - 1))
    p = rng.standard_normal(shape)
    conv = Convolver(shape, backend=backend)
    conv.set_kernel(K)
    ref = _direct(K, p)
    for _ in range(2):  # repeated calls reuse the plans and buffers
        np.testing.assert_allclose(conv(p), ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())
    conv.set_kernel(2 * K)
    np.testing.assert_allclose(conv(p), 2 * ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())


def test_bad_kernel_shape_and_backend():
    conv = Convolver((4, 4), backend="numpy")
    with pytest.raises(ValueError, match="shape"):
        conv.set_kernel(np.zeros((4, 4)))
    with pytest.raises(ValueError, match="backend"):
        Convolver((4, 4), backend="cupy")
