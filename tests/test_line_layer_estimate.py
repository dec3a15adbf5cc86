"""The error estimate of a line contact on a frictionless layer (issue 15; docs/theory.md §13.10, (T100)).

The judge is the exact lab-frame march of the line (``line_march``: another formulation, lab frame,
hereditary state) on twice the cells. On the frictionless layer of ``cases/line_layer.toml`` the
time-parametric method's own error changes with the cells near the reversals, which is why a line
takes the method part on its own row (§13.10); the first test checks that change against the
exact periodic method, the second that the total now covers the true error as in 2D (>= 90% of the
phases, at most 10x in rms and max).
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest

import spectralrecip as sr

from .conftest import solve_checked

CASE = Path(__file__).resolve().parents[1] / "cases" / "line_layer.toml"
NAMES = ("mu", "penetration", "contact_area")
PHASES = {"n": 32}


def _layer(cells: int, method: str = "timeparametric", estimate: bool = False) -> sr.Scene:
    d = tomllib.loads(CASE.read_text())
    d["material"]["base"] = "frictionless"
    d["grid"]["cells"] = cells
    d["phases"] = PHASES
    d["solver"] = {"error_estimate": estimate, "method": method}
    return sr.scene_from_dict(d)


@pytest.fixture(scope="module")
def march_32():
    ds = solve_checked(_layer(32, method="march"))
    assert ds.converged.all()
    return ds


def test_the_method_error_changes_with_the_cells_at_the_reversal():
    """|time-parametric - exact periodic| of the penetration at wt = -pi/2 (a reversal) grows from 8 to
    16 cells by more than the time-parametric run's own grid difference: a method part taken on the
    coarse row, plus that grid difference, cannot hold the fine row's method error there."""
    runs = {
        (c, m): solve_checked(_layer(c, method=m)) for c in (8, 16) for m in ("timeparametric", "periodic")
    }
    assert all(bool(ds.converged.all()) for ds in runs.values())
    i = int(np.argmin(np.abs(runs[8, "periodic"].wt.values + np.pi / 2)))
    pen = {k: float(ds.penetration.values[i]) for k, ds in runs.items()}
    method = {c: abs(pen[c, "timeparametric"] - pen[c, "periodic"]) for c in (8, 16)}
    grid = abs(pen[16, "timeparametric"] - pen[8, "timeparametric"])
    assert method[16] - method[8] > grid, (method, grid)


def test_frictionless_layer_total_covers_the_march_on_twice_the_cells(march_32):
    ds = solve_checked(_layer(16, estimate=True))
    for name in NAMES:
        true = np.abs(ds[name].values - march_32[name].values)
        est = ds[f"{name}_error"].values
        ok = np.isfinite(est)
        assert ok.mean() >= 0.9, (name, ds.attrs["error_estimate"])
        assert np.mean(est[ok] >= true[ok]) >= 0.9, name
        rms = np.sqrt(np.mean(est[ok] ** 2) / np.mean(true[ok] ** 2))
        assert rms <= 10.0 and est[ok].max() <= 10.0 * true[ok].max(), (name, rms)
    assert "on this row" in ds.attrs["error_estimate_method"]
