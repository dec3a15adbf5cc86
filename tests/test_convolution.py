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


def test_fftw_wisdom_is_read_once_and_written_only_when_it_grew(tmp_path, monkeypatch):
    """Many convolvers in one process (a sweep's worker): the wisdom file is read once, and written
    (atomically, by rename) only after a plan for a shape new to the process; the file then holds
    the process's wisdom."""
    import pickle

    import pyfftw

    from spectralrecip import convolution

    monkeypatch.setenv("SPECTRALRECIP_CACHE", str(tmp_path))
    path = tmp_path / "fftw_wisdom.pickle"

    def new_process() -> None:  # FFTW's own wisdom lives in the process: forget it too
        pyfftw.forget_wisdom()
        monkeypatch.setattr(convolution, "_wisdom_seen", None)
        monkeypatch.setattr(convolution, "_planned", set())

    new_process()
    convolution.Convolver((6, 5))  # writes the file
    assert path.exists()
    new_process()
    reads, renames = [], []
    real_import, real_replace = pyfftw.import_wisdom, type(path).replace
    monkeypatch.setattr(pyfftw, "import_wisdom", lambda w: reads.append(1) or real_import(w))
    monkeypatch.setattr(
        type(path), "replace", lambda self, target: renames.append(1) or real_replace(self, target)
    )
    for shape in [(6, 5), (6, 5), (6, 5)]:
        convolution.Convolver(shape)
    assert len(reads) == 1 and renames == []  # read once; nothing new to write
    convolution.Convolver((9, 7))
    convolution.Convolver((9, 7))
    assert len(reads) == 1 and len(renames) <= 1  # a new shape: written at most once
    assert not list(tmp_path.glob("*.tmp"))
    with path.open("rb") as f:
        assert tuple(pickle.load(f)) == convolution._wisdom_seen
