"""The error estimate of a line contact (issue 15; spectralrecip/error_estimate.py, docs/theory.md §13.10).

Judges independent of the estimate: the Hertz line contact in closed form (its half-width, and its
penetration for the stated reference length L = R, eq. (T64)), and the exact lab-frame march of the
line (``line_march``, another formulation: lab frame, hereditary state) on a grid twice as fine, so
that |result - march| holds both the grid error and the time-parametric modelling error. As in 2D
(tests/test_total_error.py), the total must cover the true error at 90% or more of the phases and
not overestimate it by more than 10x (rms and max over the phases).
"""

from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path

import numpy as np
import pytest

import spectralrecip as sr
from spectralrecip.cli import main
from spectralrecip.line_reference import hertz_line

from .conftest import solve_checked

CASE = Path(__file__).resolve().parents[1] / "cases" / "line_cylinder.toml"
NAMES = ("mu", "penetration", "contact_area")


def _line(cells: float, phases: dict, method: str = "timeparametric", estimate: bool = True, **material):
    d = tomllib.loads(CASE.read_text())
    d["material"].update(material)
    if d["material"]["Einf"] == d["material"]["E0"]:
        d["material"].pop("tau")
    d["grid"]["cells"] = cells
    d["phases"] = phases
    d["solver"] = {"error_estimate": estimate, "method": method}
    return sr.scene_from_dict(d)


@pytest.mark.parametrize("cells", [8, 16, 32])
def test_line_estimate_brackets_hertz_line(cells):
    """Elastic (Einf = E0): the estimate covers the error of the half-width (the contact width 2 b) and
    of the penetration relative to the reference depth at the distance R from a line load, against the
    closed form for that same reference (T64); within 10x of it; no method part (exact here)."""
    ds = sr.solve(_line(cells, {"wt": [0.0]}, Einf=1.0))
    H = hertz_line(float(ds.attrs["Fn"]), 1.0, 1.0 / (1.0 - 0.25), float(ds.attrs["reference_length"]))
    true_delta = abs(float(ds.penetration[0]) - H.delta)
    true_width = abs(float(ds.contact_area[0]) - 2.0 * H.b)
    assert true_delta < float(ds.penetration_error[0]) < 10 * true_delta
    assert true_width < float(ds.contact_area_error[0]) < 10 * true_width
    assert float(ds.mu_error_method[0]) == 0.0 and ds.attrs["error_estimate_method"].startswith("none:")
    assert ds.contact_area_error.attrs["units"] == ds.contact_area.attrs["units"] == "R"  # a width


@pytest.fixture(scope="module")
def line_march_32():
    """The exact march of the paper's material and motion on a line, 32 cells, 32 phases."""
    ds = solve_checked(_line(32, {"n": 32}, method="march", estimate=False))
    assert ds.converged.all()
    return ds


def _covers(ds, ref, name):
    """(share of phases covered, rms ratio, max ratio, share of phases with an estimate)."""
    true = np.abs(ds[name].values - ref[name].values)
    est = ds[f"{name}_error"].values
    ok = np.isfinite(est)
    return (
        float(np.mean(est[ok] >= true[ok])),
        float(np.sqrt(np.mean(est[ok] ** 2) / np.mean(true[ok] ** 2))),
        float(est[ok].max() / true[ok].max()),
        float(ok.mean()),
    )


def _assert_total_covers(ds, ref):
    for name in NAMES:
        covered, rms, peak, given = _covers(ds, ref, name)
        assert given >= 0.85, (name, given, ds.attrs["error_estimate"])
        assert covered >= 0.9, (name, covered)
        assert rms <= 10.0 and peak <= 10.0, (name, rms, peak)


def test_line_total_error_covers_the_time_parametric_error(line_march_32):
    """The time-parametric loop on 16 cells against the march on 32: after the reversals the loop is
    off by more than a third of max|mu| (the frozen shape, docs/theory.md §7.4); the total estimate
    (grid part: 8 cells; method part: the exact periodic method on 8 cells) covers that, and its
    method part carries it."""
    ds = solve_checked(_line(16, {"n": 32}))
    _assert_total_covers(ds, line_march_32)
    true = np.abs(ds.mu.values - line_march_32.mu.values)
    assert true.max() > 0.3 * np.abs(line_march_32.mu.values).max()  # a large error to estimate
    assert np.nanmax(ds.mu_error_method.values) > np.nanmax(ds.mu_error_grid.values)  # measured 3.4x
    for name in NAMES:  # the names and long names of the 2D estimate
        assert ds[f"{name}_error"].attrs["long_name"].startswith(f"total estimated error of {name}")
        assert ds[f"{name}_error_grid"].attrs["long_name"].startswith(f"discretisation error of {name}")
        assert (
            ds[f"{name}_error_method"]
            .attrs["long_name"]
            .startswith(f"time-parametric approximation error of {name}")
        )


def test_line_total_error_of_the_periodic_method_covers_its_difference_from_the_march(line_march_32):
    """The exact periodic method on a line: grid part + phase interpolation cover its distance to the
    finer march; the method part is far below the time-parametric one."""
    ds = solve_checked(_line(16, {"n": 32}, method="periodic"))
    assert ds.attrs["error_estimate_method"].startswith("twice the difference against")
    _assert_total_covers(ds, line_march_32)
    tp = solve_checked(_line(16, {"n": 32}))
    assert np.nanmax(ds.mu_error_method.values) < 0.1 * np.nanmax(tp.mu_error_method.values)


def test_line_estimate_is_printed(tmp_path, capsys):
    """The CLI prints a line contact's estimate with its parts, as in 2D."""
    scene = _line(16, {"n": 8})
    path = tmp_path / "line.toml"
    path.write_text(scene.to_toml())
    assert main(["run", str(path), "-o", str(tmp_path / "line.nc")]) == 0
    out = capsys.readouterr().out
    for name in ("mu", "penetration", "contact area"):
        assert f"{name} error ~" in out
    assert "time-parametric approximation ~" in out
    off = dataclasses.replace(scene, solver=dataclasses.replace(scene.solver, error_estimate=False))
    assert "mu_error" not in sr.solve(off)
