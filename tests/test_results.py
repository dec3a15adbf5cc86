"""Dataset contract, NetCDF round trip, the track profile and the command line."""

import numpy as np
import pytest
import xarray as xr

import spectralrecip as sr
from spectralrecip.cli import main

from .conftest import make_scene

PER_PHASE = [
    "Fn",
    "Ft",
    "mu",
    "penetration",
    "contact_area",
    "xc",
    "velocity",
    "converged",
    "load_error",
    "complementarity",
    "iterations",
    "solve_time",
    "min_pressure",
    "min_gap",
    "status",
]
ATTRS = [
    "E0",
    "Einf",
    "tau",
    "nu",
    "R",
    "xi0",
    "omega",
    "Fn",
    "a0",
    "Gamma",
    "Xi",
    "Pi",
    "scene",
    "spectralrecip_version",
]


def test_dataset_contract(paper_cycle):
    ds = paper_cycle
    for name in ("pressure", "displacement", "contact"):
        assert ds[name].dims == ("wt", "x", "y")
    for name in PER_PHASE:
        assert ds[name].dims == ("wt",)
    for name in list(ds.variables):
        if name != "solver_message":
            assert "units" in ds[name].attrs and "long_name" in ds[name].attrs, name
    for key in ATTRS:
        assert key in ds.attrs, key
    assert ds.attrs["Gamma"] == pytest.approx(ds.attrs["a0"] / ds.attrs["xi0"])
    assert ds.attrs["Pi"] == pytest.approx(ds.attrs["Xi"] / ds.attrs["Gamma"])
    np.testing.assert_allclose(ds.xc, ds.attrs["xi0"] * np.sin(ds.wt))
    assert ds.contact.dtype == bool
    # contact is where p > 0, and the gap closes there: u = delta - h, both averaged over the cell
    # along x (docs/theory.md 6.6): for h = r^2/2 (R = 1) the average adds dx^2/24
    x2 = ds.x**2 + ds.y**2 + ds.attrs["dx"] ** 2 / 12
    gap = x2 / 2 - ds.penetration + ds.displacement
    assert float(np.abs(gap.where(ds.contact)).max()) < 1e-8 * float(ds.penetration.max())


def test_netcdf_round_trip(paper_cycle, tmp_path):
    path = tmp_path / "out.nc"
    paper_cycle.to_netcdf(path, engine="netcdf4")
    with xr.open_dataset(path, engine="netcdf4") as back:
        xr.testing.assert_identical(paper_cycle, back.load())


def test_fields_kept_only_when_asked_and_track():
    scene = make_scene(wt=[-np.pi / 2, 0.0], fields=["pressure"], track=True, cells=24)
    ds = sr.solve(scene)
    assert "displacement" not in ds and "contact" not in ds and "pressure" in ds
    tr = ds.track_displacement
    assert tr.dims == ("wt", "X")
    xi0 = ds.attrs["xi0"]
    assert float(ds.X.min()) < -xi0 and float(ds.X.max()) > xi0
    # Fig. 1 at mid-stroke: three peaks, under the indenter and near both dead points
    mid = tr.sel(wt=0.0).values
    X = ds.X.values / xi0
    peaks = [X[j] for j in range(1, X.size - 1) if mid[j] > mid[j - 1] and mid[j] >= mid[j + 1]]
    assert len(peaks) == 3, peaks
    assert peaks[0] < -0.8 and abs(peaks[1]) < 0.05 and peaks[2] > 0.8
    # the track equals the indenter-frame displacement at the indenter (xc = 0 at wt = 0)
    full = sr.solve(make_scene(wt=[0.0], cells=24))
    u0 = float(full.displacement.sel(wt=0.0, x=0.0, y=0.0))
    # (the longer kernel of the track run treats more turning points exactly: 5e-9 apart)
    assert float(tr.sel(wt=0.0).interp(X=0.0)) == pytest.approx(u0, rel=1e-7)


def test_cli_run_and_show(tmp_path, capsys):
    scene = tmp_path / "s.toml"
    scene.write_text(make_scene(wt=[-np.pi / 2, 0.0], cells=16).text)
    out = tmp_path / "o.nc"
    assert main(["run", str(scene), "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "mu" in text and "converged" in text and out.exists()
    assert not list(tmp_path.glob(".o.nc.*"))  # no temporary left behind
    assert main(["show", str(out)]) == 0
    assert "scene" in capsys.readouterr().out


def test_cli_bad_input_exit_code(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(
        "[material]\nE0 = -1\nEinf = 1\ntau = 1\n[indenter]\nR = 1\n[motion]\nxi0 = 1\nomega = 1\n[load]\nFn = 1\n"
    )
    assert main(["run", str(bad), "-o", str(tmp_path / "x.nc")]) == 2
    err = capsys.readouterr().err
    assert "E0" in err and "Traceback" not in err
    assert not (tmp_path / "x.nc").exists()


def test_contact_reaching_edge_is_an_error():
    with pytest.raises(sr.ContactEdgeError, match="half_width"):
        sr.solve(make_scene(Einf=1.0, wt=[0.0], half_width=0.8, cells=16))


def test_non_convergence_is_flagged_and_exit_code_1(tmp_path, capsys):
    # one active-set iteration cannot settle the contact just after the dead point
    scene = make_scene(wt=[-0.45 * np.pi], cells=16)
    assert "max_iterations" not in scene.text
    text = scene.text.replace("[solver]\n", "[solver]\nmax_iterations = 1\n")
    path = tmp_path / "s.toml"
    path.write_text(text)
    with pytest.warns(sr.ConvergenceWarning, match="max_iterations"):
        ds = sr.solve(sr.load_scene(path))
    assert not bool(ds.converged[0])
    assert "iterations" in str(ds.solver_message.values[0])
    out = tmp_path / "o.nc"
    assert main(["run", str(path), "-o", str(out)]) == 1
    assert "did not converge" in capsys.readouterr().err
    assert out.exists()  # the flagged result is kept for inspection


def test_failed_run_does_not_clobber_existing_output(tmp_path, capsys):
    path = tmp_path / "edge.toml"
    path.write_text(make_scene(Einf=1.0, wt=[0.0], half_width=0.8, cells=16).text)
    out = tmp_path / "edge.nc"
    out.write_bytes(b"previous result")
    assert main(["run", str(path), "-o", str(out)]) == 1
    assert "domain edge" in capsys.readouterr().err
    assert out.read_bytes() == b"previous result"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["edge.nc", "edge.toml"]
