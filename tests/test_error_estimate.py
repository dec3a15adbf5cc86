"""The a posteriori error estimate brackets the true error (issue 5, part 1)."""

import numpy as np
import pytest

import spectralrecip as sr
from spectralrecip.cli import main
from spectralrecip.reference import hertz

from .conftest import ESTAR0, FN_PAPER, make_scene


@pytest.mark.parametrize("cells", [8, 16, 32])
def test_estimate_brackets_hertz(cells):
    ds = sr.solve(make_scene(Einf=1.0, cells=cells, wt=[0.0]))
    H = hertz(FN_PAPER, 1.0, ESTAR0)
    assert float(ds.penetration_error[0]) >= abs(float(ds.penetration[0]) - H.delta)
    assert float(ds.contact_area_error[0]) >= abs(float(ds.contact_area[0]) - np.pi * H.a**2)
    assert float(ds.mu_error[0]) >= abs(float(ds.mu[0]))  # the exact mu is 0
    # and it is an estimate, not a blanket: within 20x of the true penetration error
    assert float(ds.penetration_error[0]) < 20 * abs(float(ds.penetration[0]) - H.delta)


def test_estimate_brackets_a_finer_run_of_the_paper_case():
    ref = sr.solve(make_scene(n_phases=16, cells=64, fields=[], mirror=True))
    ds = sr.solve(make_scene(n_phases=16, cells=16, fields=[]))
    # the coarse (8-cell) run alternates at a phase after each reversal: no estimate there, NaN
    has = np.isfinite(ds["mu_error"].values)
    assert has.sum() >= 14
    for name in ("mu", "penetration", "contact_area"):
        true = np.abs(ds[name] - ref[name]).values
        assert np.all(ds[f"{name}_error"].values[has] >= true[has]), name
    assert float(ds.mu_error.max()) < 20 * float(np.abs(ds.mu - ref.mu).max())


def test_estimate_can_be_switched_off_and_is_printed(tmp_path, capsys):
    scene = make_scene(wt=[0.0], cells=12)
    path = tmp_path / "s.toml"
    path.write_text(scene.text)
    assert main(["run", str(path), "-o", str(tmp_path / "s.nc")]) == 0
    assert "mu error ~" in capsys.readouterr().out
    off = sr.load_scene({**__import__("tomllib").loads(scene.text), "solver": {"error_estimate": False}})
    assert "mu_error" not in sr.solve(off)


def test_estimate_on_grids_too_coarse_to_halve_and_explicit_grids(monkeypatch):
    def too_coarse(self):
        raise ValueError("grid: too coarse to halve")

    monkeypatch.setattr(sr.scene.Grid, "coarsened", too_coarse)
    ds = sr.solve(make_scene(Einf=1.0, cells=8, wt=[0.0], half_width=1.6))
    assert np.isnan(ds.mu_error.values).all() and "not available" in ds.attrs["error_estimate"]
    monkeypatch.undo()
    d = __import__("tomllib").loads(make_scene(Einf=1.0, wt=[0.0]).text)
    a0 = sr.load_scene(d).a0
    d["grid"] = {"n": 19, "dx": a0 / 8}
    ds = sr.solve(sr.scene_from_dict(d))
    assert np.isfinite(ds.penetration_error.values).all()
