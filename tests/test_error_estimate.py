"""The a posteriori error estimate brackets the true error (issue 5, part 1); the grid convergence order."""

import tomllib

import numpy as np
import pytest

import spectralrecip as sr
from spectralrecip.cli import main
from spectralrecip.reference import hertz

from .conftest import ESTAR0, FN_PAPER, make_scene, solve_checked


@pytest.mark.parametrize("cells", [8, 16, 32])
def test_estimate_brackets_hertz(cells):
    ds = sr.solve(make_scene(Einf=1.0, cells=cells, wt=[0.0]))
    H = hertz(FN_PAPER, 1.0, ESTAR0)
    assert float(ds.penetration_error[0]) >= abs(float(ds.penetration[0]) - H.delta)
    assert float(ds.contact_area_error[0]) >= abs(float(ds.contact_area[0]) - np.pi * H.a**2)
    # and it is an estimate, not a blanket: within 20x of the true penetration error
    assert float(ds.penetration_error[0]) < 20 * abs(float(ds.penetration[0]) - H.delta)


def _paper(cells, estimate=True):
    d = tomllib.loads(make_scene(n_phases=16, cells=cells, fields=[]).text)
    d["solver"]["error_estimate"] = estimate
    return solve_checked(sr.scene_from_dict(d))


@pytest.fixture(scope="module")
def paper_grids():
    """The paper's case over a cycle (16 phases, 8 solved) at 8, 16, 32 cells with the estimate, and
    at 64 cells: the fine reference (its own error, at most |mu_64 - mu_32| for an order >= 1, is
    1/40 of the 8-cell error and 1/6 of the 16-cell one)."""
    return {c: _paper(c, estimate=c < 64) for c in (8, 16, 32, 64)}


def _bracket(ds, ref, name):
    """The grid part of the estimate brackets the difference from a finer run of the same method
    wherever it is given: per phase where both its runs converged (error_estimate.add_error_estimate);
    a phase of this run that failed has none. (The method part, which a finer run of the same method
    does not see, is tested against the march in tests/test_total_error.py.)"""
    true = np.abs(ds[name] - ref[name]).values
    est = ds[f"{name}_error_grid"].values
    given = np.isfinite(est)
    assert not np.any(given & ~ds.converged.values), name
    assert given.sum() >= 0.5 * est.size, (name, ds.attrs["error_estimate"])  # not a vacuous check
    assert np.all(est[given] >= true[given]), (name, est / true)
    return est, true


@pytest.mark.parametrize("cells", [8, 16, 32])
def test_estimate_brackets_a_finer_run_of_the_paper_case(paper_grids, cells):
    """A true non-zero friction (the paper's loop, max|mu| ~ 0.04) against the 64-cell run."""
    ds, ref = paper_grids[cells], paper_grids[64]
    for name in ("mu", "penetration", "contact_area"):
        _bracket(ds, ref, name)
    assert float(np.nanmax(ds.mu_error_grid)) < 20 * float(np.abs(ds.mu - ref.mu).max())


def test_grid_convergence_order_of_the_paper_case(paper_grids):
    """mu and the penetration over the loop converge at second order in dx (README: "second order";
    the scheme is second order: midpoint cells, Love's exact coefficients, cell-averaged targets):
    the order fitted to the max error over the phases at 8, 16, 32 cells against 64 cells lies in
    [1.5, 3.5] (the 64-cell reference biases the 32-cell error low, hence the upper bound). Phases
    not converged at some resolution are left out: only solutions are compared."""
    ref = paper_grids[64]
    cells = np.array([8, 16, 32])
    ok = np.logical_and.reduce([paper_grids[c].converged.values for c in (8, 16, 32, 64)])
    assert ok.sum() >= 12  # most of the loop
    for name in ("mu", "penetration"):
        err = [float(np.abs(paper_grids[c][name] - ref[name]).values[ok].max()) for c in cells]
        order = -np.polyfit(np.log(cells), np.log(err), 1)[0]
        assert 1.5 <= order <= 3.5, (name, err, order)


@pytest.fixture(scope="module")
def sliding_reference():
    """Steady sliding (Pi = 0.9, the exact case of the time-parametric method) at 96 and 64 cells."""
    return {c: sr.solve(make_scene(tau=1.0, sliding_v=0.2, cells=c, fields=[])) for c in (64, 96)}


CROSSING = (
    "bug: with a single phase (steady sliding) the estimate is 1.5 |mu_N - mu_N/2| with no safety where "
    "the two grids happen to agree: at 32 cells 4.7e-6 against a true error of 8.5e-5"
)


@pytest.mark.parametrize(
    "cells", [24, pytest.param(32, marks=pytest.mark.xfail(strict=True, reason=CROSSING))]
)
def test_estimate_brackets_steady_sliding_against_a_fine_run(sliding_reference, cells):
    """A true non-zero friction (mu ~ -0.087) and penetration against 96 cells; the reference's own
    error, below |mu_96 - mu_64|, is checked to be small against the error bracketed (finer runs
    than 32 cells are too close to 96 cells for that; at 16 cells and below the estimate is not
    available: the coarse run at half the cells is flagged 'oscillatory')."""
    ref, ref2 = sliding_reference[96], sliding_reference[64]
    ds = sr.solve(make_scene(tau=1.0, sliding_v=0.2, cells=cells, fields=[]))
    assert float(ds.mu[0]) < -0.05
    for name in ("mu", "penetration"):
        assert abs(float(ref[name][0] - ref2[name][0])) < 0.25 * abs(float(ds[name][0] - ref[name][0])), name
        _bracket(ds, ref, name)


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
