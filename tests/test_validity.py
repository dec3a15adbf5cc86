"""The constant-shape check (issue 6, part 2): validity_ratio from the solution, Gamma/(2 pi), warnings."""

import warnings

import numpy as np
import pytest

import spectralrecip as sr
from spectralrecip.cli import main
from spectralrecip.validity import ValidityWarning, validity_ratio

from .conftest import make_scene


def _solve(**kw):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ds = sr.solve(make_scene(n_phases=32, cells=12, fields=["pressure"], **kw))
    return ds, [w for w in caught if issubclass(w.category, ValidityWarning)]


def test_indicator_small_for_small_gamma_and_large_for_gamma_one():
    small, w_small = _solve(Gamma=0.02)
    large, w_large = _solve(Gamma=1.0)
    moving = np.abs(np.cos(small.wt.values)) > 0.5
    assert float(small.validity_ratio.values[moving].max()) < 0.02  # Appendix A: ~Gamma/(2 pi) = 0.003
    assert float(np.median(large.validity_ratio)) > 0.2
    assert not w_small and not small.attrs["validity_doubtful"]
    assert len(w_large) == 1 and large.attrs["validity_doubtful"] == 1
    assert "Gamma/(2 pi) = 0.159" in str(w_large[0].message)
    assert large.attrs["Gamma_over_2pi"] == pytest.approx(1.0 / (2 * np.pi), rel=1e-3)
    assert large.attrs["validity_method"] == "measured"
    for ds in (small, large):
        assert np.isfinite(ds.validity_ratio.values).all()
        assert ds.validity_ratio.dims == ("wt",)


def test_ratio_of_a_rigidly_translated_pressure_is_zero_and_of_a_growing_one_is_not():
    """Independent of the solver: a pressure that keeps its shape in the indenter frame gives 0."""
    wt = np.linspace(-np.pi, np.pi, 32, endpoint=False)
    x = np.linspace(-1, 1, 41)
    shape = np.clip(1 - x[:, None] ** 2 - x[None, :] ** 2, 0, None) ** 0.5
    steady = np.repeat(shape[None], wt.size, axis=0)
    r0, method = validity_ratio(wt, steady, x[1] - x[0], 5.0, 0.2)
    assert method == "measured" and np.abs(r0[np.abs(np.cos(wt)) > 0.1]).max() < 1e-12
    growing = steady * (1.5 + np.sin(wt))[:, None, None]
    r1, _ = validity_ratio(wt, growing, x[1] - x[0], 5.0, 0.2)
    assert np.median(r1) > 0.01


def test_elastic_scenes_are_exact_and_do_not_warn():
    ds, caught = _solve(Einf=1.0, Gamma=0.5)
    assert not caught and float(ds.validity_ratio.max()) == 0.0
    assert ds.attrs["validity_method"].startswith("elastic")


def test_sparse_phases_use_the_a_priori_estimate_and_sliding_is_exact():
    ds = sr.solve(make_scene(wt=[0.0], cells=12, Gamma=0.1))
    assert ds.attrs["validity_method"] == "a priori"
    assert float(ds.validity_ratio[0]) == pytest.approx(0.1 / (2 * np.pi), rel=1e-3)
    sl = sr.solve(make_scene(tau=1.0, sliding_v=0.2, cells=12))
    assert float(sl.validity_ratio[0]) == 0.0 and sl.attrs["validity_method"].startswith("steady")


def test_cli_prints_the_validity_warning(tmp_path, capsys):
    scene = make_scene(n_phases=16, cells=10, Gamma=1.0, fields=[])
    path = tmp_path / "g1.toml"
    path.write_text(scene.text)
    main(["run", str(path), "-o", str(tmp_path / "g1.nc")])
    assert "constant-shape assumption doubtful" in capsys.readouterr().err  # warnings go to stderr
