"""A scene computes only what it needs; the package imports light; the CLI plots."""

import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

import spectralrecip as sr
from spectralrecip.cli import main

from .conftest import make_scene


def test_import_is_light():
    code = "import sys, spectralrecip; print(sorted(m for m in ('matplotlib', 'tqdm') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_only_the_asked_phases_and_fields():
    wt = [-0.5 * np.pi, -0.3 * np.pi, 0.2]
    scene = make_scene(wt=wt, cells=16, fields=["pressure"])
    scene = sr.scene_from_dict(
        {
            **__import__("tomllib").loads(scene.text),
            "output": {"fields": ["pressure", "contact"], "field_wt": [wt[1]]},
        }
    )
    ds = sr.solve(scene)
    np.testing.assert_allclose(ds.wt, wt)
    assert ds.field_kept.values.tolist() == [False, True, False]
    assert np.isnan(ds.pressure.values[[0, 2]]).all() and not ds.contact.values[[0, 2]].any()
    assert np.isfinite(ds.pressure.values[1]).all() and ds.contact.values[1].any()
    assert np.isfinite(ds.mu).all()  # scalars at every phase
    assert "track_displacement" not in ds and "displacement" not in ds
    with pytest.raises(ValueError, match="field_wt"):
        sr.scene_from_dict({**__import__("tomllib").loads(scene.text), "output": {"field_wt": [0.123]}})


def test_grid_is_sized_from_the_scene():
    small = make_scene(wt=[0.0], cells=16)
    big = make_scene(wt=[0.0], cells=16, Xi=5.0)
    n1, dx1 = small.grid.resolve(small.a0)
    # a heavier load: a larger Hertz radius, the same number of cells across it
    d = __import__("tomllib").loads(big.text)
    d["load"]["Fn"] *= 8.0
    heavy = sr.scene_from_dict(d)
    n2, dx2 = heavy.grid.resolve(heavy.a0)
    assert n1 == n2 and dx2 == pytest.approx(2.0 * dx1)


def test_cli_plot_and_cells_override(tmp_path, capsys):
    scene = tmp_path / "fig.toml"
    # phases that converge at 14 cells (-0.4 pi alternates there: status oscillatory)
    scene.write_text(make_scene(wt=[-0.5 * np.pi, 0.0], cells=12, track=True).text)
    out = tmp_path / "out"
    assert main(["run", str(scene), "-o", str(out), "--plot", str(tmp_path / "figs"), "--cells", "14"]) == 0
    ds = xr.load_dataset(out / "fig.nc")
    assert ds.attrs["cells"] == pytest.approx(14.0)
    assert "cells = 14" in ds.attrs["scene"]
    pngs = sorted(p.name for p in (tmp_path / "figs").glob("*.png"))
    assert pngs == ["fig_pressure.png", "fig_track.png"]
    assert main(["plot", str(out / "fig.nc"), "-o", str(tmp_path / "again")]) == 0
    assert (tmp_path / "again" / "fig_track.png").exists()
    assert main(["plot", str(tmp_path / "missing.nc")]) == 2
    assert main(["info", str(out / "fig.nc")]) == 0
    capsys.readouterr()


def test_cli_bad_grid_override_is_bad_input(tmp_path, capsys):
    d = __import__("tomllib").loads(make_scene(wt=[0.0]).text)
    d["grid"] = {"n": 61, "dx": 0.01}
    path = tmp_path / "g.toml"
    path.write_text(sr.scene.to_toml(d))
    assert main(["run", str(path), "--cells", "20", "-o", str(tmp_path / "g.nc")]) == 2
    assert "--cells" in capsys.readouterr().err
