"""Parameter sweeps (issue 14): the group rule against the definitions, the sweep's values against
direct solves of the same scenes, bad sweep files, resume after a killed sweep, and a scheduler
and a worker started on the command line."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

import spectralrecip as sr
from spectralrecip import groups
from spectralrecip.sweepfile import make_spec, read_sweep

from .conftest import FN_PAPER

BASE = {
    "material": {"E0": 1.0, "Einf": 11.0, "tau": 5.0, "nu": 0.5},
    "indenter": {"shape": "sphere", "R": 1.0},
    "motion": {"kind": "reciprocating", "xi0": 1.0, "omega": 1.0},
    "load": {"Fn": FN_PAPER},
    "phases": {"n": 8},
    "grid": {"cells": 8, "half_width": 1.5},
}
TINY = """\
mode = "product"
[base.material]
E0 = 1.0
Einf = 11.0
tau = 5.0
nu = 0.5
[base.indenter]
shape = "sphere"
R = 1.0
[base.motion]
kind = "reciprocating"
xi0 = 1.0
omega = 1.0
[base.load]
Fn = 0.018666666666666668
[base.phases]
n = {phases}
[base.grid]
cells = 8
[axes]
Xi = {xi}
Gamma = [0.1, 0.2]
"""
TIMINGS = [
    "case_time",
    "case_cpu_time",
    "solve_time",
]  # the only values that differ between two runs of a sweep


def _cli(*args: str, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "spectralrecip.cli", *args], capture_output=True, text=True, timeout=120, **kw
    )


@pytest.fixture(scope="module")
def client():
    """One in-process worker thread (no process start-up): the sweep's task path, cheaply."""
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        with Client(cluster) as c:
            yield c


# ----------------------------------------------------------------------------- groups
def test_groups_are_converted_by_their_definitions():
    spec = make_spec(
        BASE,
        {"Einf_over_E0": [3.0, 11.0], "Xi": [0.5, 20.0], "load_ratio": [0.01, 0.03], "Gamma": [0.1, 0.3]},
    )
    cases = spec.cases()
    assert len(cases) == 16
    for c in cases:
        s, v = c.scene, c.values
        mat, mot = s.material, s.motion
        assert mat.E0 == pytest.approx(1.0, rel=1e-14) and mot.omega == 1.0 and s.indenter.R == 1.0  # held
        assert mat.Einf / mat.E0 == pytest.approx(v["Einf_over_E0"], rel=1e-13)
        assert float(groups.Xi(mot.omega, mat.tau[0])) == pytest.approx(v["Xi"], rel=1e-14)
        assert s.Fn / (s.indenter.R**2 * mat.reduced(mat.E0)) == pytest.approx(v["load_ratio"], rel=1e-13)
        assert groups.Gamma(s.a0, mot.xi0) == pytest.approx(v["Gamma"], rel=1e-13)
        # the solver's own record of the groups (results._attrs) agrees
        pi = groups.Pi(mat.tau[0], s.a0, mot.omega * mot.xi0)
        assert float(pi) == pytest.approx(v["Xi"] / v["Gamma"], rel=1e-12)
    # without Gamma the load moves a0 and xi0 is held: Gamma ~ load^(1/3)
    c1, c2 = make_spec(BASE, {"load_ratio": [0.01, 0.08]}).cases()
    assert c1.scene.motion.xi0 == c2.scene.motion.xi0 == 1.0
    assert c2.scene.a0 / c1.scene.a0 == pytest.approx(2.0, rel=1e-12)
    # Pi sets xi0 with Xi (tau, omega) and a0 held
    (c,) = make_spec(BASE, {"Pi": [40.0]}).cases()
    assert c.scene.material.tau == (5.0,)
    assert float(groups.Pi(5.0, c.scene.a0, c.scene.motion.xi0 * 1.0)) == pytest.approx(40.0, rel=1e-13)


def test_ranges_zip_and_corners():
    spec = make_spec(
        BASE,
        {
            "Xi": {"start": 0.1, "stop": 10.0, "num": 3, "log": True},
            "load.Fn": {"start": 1, "stop": 2, "num": 4},
        },
        error_estimate="corners",
    )
    np.testing.assert_allclose(spec.axes["Xi"], [0.1, 1.0, 10.0], rtol=1e-14)
    np.testing.assert_allclose(spec.axes["load.Fn"], [1, 4 / 3, 5 / 3, 2], rtol=1e-14)
    cases = spec.cases()
    assert [c.number for c in cases if c.error_estimate] == [0, 3, 8, 11]
    assert not any(c.scene.solver.error_estimate for c in make_spec(BASE, {"Xi": [1.0, 2.0]}).cases())
    z = make_spec(BASE, {"Xi": [1.0, 2.0], "motion.xi0": [1.0, 3.0]}, mode="zip").cases()
    assert [(c.scene.material.tau[0], c.scene.motion.xi0) for c in z] == [(1.0, 1.0), (2.0, 3.0)]


# ----------------------------------------------------------------------------- against direct solves
def test_sweep_values_are_those_of_direct_solves(client, tmp_path):
    base = {**BASE, "grid": {"cells": 16, "half_width": 1.5}}
    axes = {"Xi": [1.0, 5.0, 20.0], "grid.half_width": [0.51, 1.5]}  # 0.51 a0: the contact hits the edge
    ds = sr.sweep(base, axes, client, error_estimate="corners", cache=tmp_path / "c", progress=False)
    assert ds.sizes == {"Xi": 3, "grid.half_width": 2, "wt": 8}
    assert ds["Xi"].attrs["long_name"] == "Xi = omega tau" and ds["grid.half_width"].attrs["units"] == "1"
    assert "[axes]" in ds.attrs["sweep_file"]
    for c in make_spec(base, axes, error_estimate="corners").cases():
        got = ds.isel({"Xi": c.index[0], "grid.half_width": c.index[1]})
        if c.values["grid.half_width"] == 0.51:
            with pytest.raises(sr.ContactEdgeError):
                sr.solve(c.scene)
            assert str(got.case_status.values) == "error" and "ContactEdgeError" in str(
                got.case_message.values
            )
            assert np.isnan(got.mu).all()
            continue
        ref = sr.solve(c.scene)
        assert str(got.case_status.values) == ("ok" if ref.recip.all_converged() else "failed_phases")
        for name in ("mu", "Ft", "penetration", "contact_area", "iterations"):
            np.testing.assert_array_equal(got[name].values, ref[name].values, err_msg=name)
        assert list(got.status.values) == list(ref.status.values.astype(str))
        assert float(got.W) == pytest.approx(ref.recip.dissipated_energy(), rel=1e-14)
        assert float(got.group_Xi) == pytest.approx(ref.attrs["Xi"]) and float(got.a0) == ref.attrs["a0"]
        if c.error_estimate:  # corners only: the same estimate as the scene's own
            np.testing.assert_array_equal(got.mu_error.values, ref.mu_error.values)
        else:
            assert "mu_error" not in ref and np.isnan(got.mu_error).all()
    # the cached cases are reused: the same Dataset without a solve (no client needed)
    again = sr.sweep(base, axes, None, error_estimate="corners", cache=tmp_path / "c", progress=False)
    xr.testing.assert_identical(again, ds)


def test_fields_at_named_phases_and_zip(client, tmp_path):
    wt0 = -0.5 * np.pi
    axes = {"load.Fn": [0.01, 0.03], "Xi": [1.0, 5.0]}
    ds = sr.sweep(BASE, axes, client, mode="zip", fields=["pressure"], field_wt=[wt0], progress=False)
    assert ds["pressure"].dims == ("case", "field_wt", "i", "j") and "displacement" not in ds
    assert ds["load.Fn"].dims == ("case",) and ds["load.Fn"].attrs["units"] == "N"
    for c in make_spec(BASE, axes, mode="zip", fields=["pressure"], field_wt=[wt0]).cases():
        ref = sr.solve(c.scene)
        p = ref["pressure"].sel(wt=wt0).values
        n, nf = p.shape[0], ds.sizes["i"]
        lo = (nf - n) // 2
        got = ds["pressure"].isel(case=c.number, field_wt=0).values
        np.testing.assert_array_equal(got[lo : lo + n, lo : lo + n], p)
        assert np.isnan(got[:lo]).all()
        assert float(ds.dx[c.number]) == ref.attrs["dx"]
    # the final file, NetCDF or zarr, reads back as the Dataset
    from spectralrecip.sweeps import write

    for name in ("map.nc", "map.zarr"):
        write(ds, tmp_path / name)
        back = xr.open_dataset(tmp_path / name, engine="zarr" if name.endswith("zarr") else None).load()
        strings = ["status", "case_status", "case_message"]  # their dtype may come back as <U or StringDType
        xr.testing.assert_equal(back.drop_vars(strings), ds.drop_vars(strings))
        for v in strings:
            assert list(map(str, back[v].values.ravel())) == list(map(str, ds[v].values.ravel()))
        assert (
            back["load.Fn"].attrs == ds["load.Fn"].attrs
            and back.attrs["sweep_file"] == ds.attrs["sweep_file"]
        )


# ----------------------------------------------------------------------------- bad sweep files
@pytest.mark.parametrize(
    ("body", "says"),
    [
        ("[axes]\nXi = [1.0]\n", "needs a base scene"),
        ('base = "nowhere.toml"\n[axes]\nXi = [1.0]\n', "not found"),
        ('base = "s.toml"\n[axes]\nXii = [1.0]\n', "did you mean 'Xi'"),
        ('base = "s.toml"\n[axes]\nGamma = [0.1]\nPi = [3.0]\n', "'Gamma' and 'Pi'"),
        ('base = "s.toml"\n[axes]\nXi = [1.0]\n"material.tau" = [2.0]\n', "both set material.tau"),
        ('base = "s.toml"\nmode = "zip"\n[axes]\nXi = [1.0, 2.0]\nGamma = [0.1]\n', "equal length"),
        ('base = "s.toml"\n[axes]\nXi = {start = 1, stop = 2}\n', "needs start, stop, num"),
        ('base = "s.toml"\n[axes]\n"phases.n" = [8, 16]\n', "cannot be swept"),
        ('base = "s.toml"\n[axes]\nEinf_over_E0 = [0.5]\n', "case 0 (Einf_over_E0 = 0.5)"),
        ('base = "s.toml"\nmod = "zip"\n[axes]\nXi = [1.0]\n', "did you mean 'mode'"),
        ('base = "s.toml"\nfields = ["pressure"]\n[axes]\nXi = [1.0]\n', "need field_wt"),
        ('base = "s.toml"\nerror_estimate = "some"\n[axes]\nXi = [1.0]\n', "error_estimate = 'some'"),
        ('base = "s.toml"\n[axes]\nXi = [1.0\n', "not a valid UTF-8 TOML"),
    ],
)
def test_bad_sweep_file_is_one_line(tmp_path, capsys, body, says):
    from spectralrecip.cli import main

    (tmp_path / "s.toml").write_text(sr.scene_from_dict(BASE).to_toml())
    (tmp_path / "bad.toml").write_text(body)
    assert main(["sweep", str(tmp_path / "bad.toml"), "-o", str(tmp_path / "o.nc")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("spectralrecip: bad input: sweep"), err
    assert says in err
    assert not (tmp_path / "o.nc").exists()


# ----------------------------------------------------------------------------- resume after a kill
@pytest.mark.slow
def test_killed_sweep_resumes_to_the_same_dataset(tmp_path):
    """8 cases on one worker; killed (SIGKILL, with its workers) once 2 case files exist; the same
    command again skips them and gives the Dataset of an uninterrupted run."""
    sweep_file = tmp_path / "map.toml"
    sweep_file.write_text(TINY.format(phases=16, xi="[0.5, 1.0, 5.0, 20.0]"))
    cmd = [
        sys.executable,
        "-m",
        "spectralrecip.cli",
        "sweep",
        str(sweep_file),
        "-o",
        "map.nc",
        "--workers",
        "1",
    ]
    cases = tmp_path / "map_cases"
    proc = subprocess.Popen(cmd, cwd=tmp_path, stderr=subprocess.PIPE, start_new_session=True)
    t0 = time.monotonic()
    while len(list(cases.glob("case*.nc"))) < 2 and time.monotonic() - t0 < 60 and proc.poll() is None:
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=10)
    done = sorted(cases.glob("case*.nc"))
    assert 2 <= len(done) < 8, "the sweep was not killed midway"
    assert not (tmp_path / "map.nc").exists()
    stamps = {p.name: p.stat().st_mtime_ns for p in done}
    r = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert f"{len(done)} of 8 cases already in" in r.stderr
    assert "sweep: 100%" in r.stderr and "8/8" in r.stderr  # the progress bar over the cases, on stderr
    assert {p.name: p.stat().st_mtime_ns for p in done} == stamps  # skipped, not solved again
    resumed = xr.load_dataset(tmp_path / "map.nc")
    fresh_dir = tmp_path / "fresh"
    fresh_dir.mkdir()
    r2 = subprocess.run(cmd, cwd=fresh_dir, capture_output=True, text=True, timeout=120)
    fresh = xr.load_dataset(fresh_dir / "map.nc")
    # exit code 1 when some case has failed phases (as for run), 0 when all are ok
    all_ok = bool((fresh.case_status == "ok").all())
    assert r.returncode == r2.returncode == (0 if all_ok else 1), r.stderr
    assert "error" not in set(fresh.case_status.values.ravel())
    xr.testing.assert_identical(resumed.drop_vars(TIMINGS), fresh.drop_vars(TIMINGS))
    assert resumed.attrs["sweep_file"] == sweep_file.read_text()
    assert resumed.sizes == {"Xi": 4, "Gamma": 2, "wt": 16}


# ----------------------------------------------------------------------------- a scheduler on the command line
@pytest.mark.slow
def test_scheduler_and_worker_started_on_the_command_line(tmp_path):
    dask = Path(sys.executable).parent / "dask"
    prog = [str(dask)] if dask.exists() else [sys.executable, "-m", "dask"]
    info = tmp_path / "scheduler.json"
    procs = []
    try:
        procs.append(
            subprocess.Popen(
                [*prog, "scheduler", "--scheduler-file", str(info), "--port", "0", "--no-dashboard"],
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            )
        )  # fmt: skip
        procs.append(
            subprocess.Popen(
                [*prog, "worker", "--scheduler-file", str(info), "--nworkers", "1", "--nthreads", "1",
                 "--no-dashboard"],
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            )
        )  # fmt: skip
        t0 = time.monotonic()
        while not info.exists() and time.monotonic() - t0 < 30:
            time.sleep(0.1)
        address = json.loads(info.read_text())["address"]
        sweep_file = tmp_path / "tiny.toml"
        sweep_file.write_text(TINY.format(phases=8, xi="[5.0]"))
        r = _cli("sweep", str(sweep_file), "-o", str(tmp_path / "tiny.nc"), "--scheduler", address)
        assert r.returncode == 0, r.stderr
        assert "2 cases (2 ok" in r.stdout
        ds = xr.load_dataset(tmp_path / "tiny.nc")
        for c in read_sweep(sweep_file).cases():
            ref = sr.solve(c.scene)
            np.testing.assert_array_equal(ds.mu.isel(Xi=0, Gamma=c.index[1]).values, ref.mu.values)
    finally:
        for p in procs[::-1]:
            p.terminate()
        for p in procs:
            p.wait(timeout=20)


def test_sweep_file_base_path_is_relative_to_the_sweep_file(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "scene.toml").write_text(sr.scene_from_dict(BASE).to_toml())
    (tmp_path / "sub" / "s.toml").write_text('base = "scene.toml"\n[axes]\n"load.Fn" = [0.01, 0.02]\n')
    spec = read_sweep(tmp_path / "sub" / "s.toml")
    assert [c.scene.Fn for c in spec.cases()] == [0.01, 0.02]
    assert tomllib.loads(spec.text)["base"] == "scene.toml"


def test_string_axis_solver_method(client, tmp_path):
    """The notebook's third axis: the same cases by two methods, written and read back."""
    from spectralrecip.sweeps import write

    axes = {"solver.method": ["timeparametric", "periodic"], "Xi": [5.0]}
    ds = sr.sweep(BASE, axes, client, progress=False)
    write(ds, tmp_path / "m.nc")
    back = xr.load_dataset(tmp_path / "m.nc")
    assert list(back["solver.method"].values) == ["timeparametric", "periodic"]
    for c in make_spec(BASE, axes).cases():
        ref = sr.solve(c.scene)
        assert ref.attrs["solver_method"] == c.values["solver.method"]
        np.testing.assert_array_equal(
            back.mu.sel({"solver.method": c.values["solver.method"]}).isel(Xi=0), ref.mu
        )


def test_a_lost_task_is_recorded_not_cached(client, tmp_path, monkeypatch):
    """A task that fails in dask itself (a lost worker, say) is an error case, not written to the
    cache: the next run solves it."""
    from spectralrecip import sweeps

    def lost(*args):
        raise RuntimeError("worker lost")

    axes = {"Xi": [5.0, 20.0]}
    monkeypatch.setattr(sweeps, "run_case", lost)
    ds = sr.sweep(BASE, axes, client, cache=tmp_path / "c", progress=False)
    assert list(ds.case_status.values) == ["error", "error"]
    assert "task failed: RuntimeError: worker lost" in str(ds.case_message.values[0])
    assert not list((tmp_path / "c").glob("*.nc"))
    monkeypatch.undo()
    ds = sr.sweep(BASE, axes, client, cache=tmp_path / "c", progress=False)
    assert list(ds.case_status.values) == ["ok", "ok"] and len(list((tmp_path / "c").glob("*.nc"))) == 2


def test_the_example_sweep_file_reads():
    root = Path(__file__).resolve().parents[1]
    spec = read_sweep(root / "cases" / "sweeps" / "xi_gamma.toml")
    cases = spec.cases()
    assert spec.shape == (4, 4) and sum(c.error_estimate for c in cases) == 4
    assert cases[0].scene.output.fields == () and not cases[0].scene.output.track  # scalars only
