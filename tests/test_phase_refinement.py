"""The periodic method's automatic lattice: doubled while its estimated phase error is too large."""

from __future__ import annotations

import dataclasses
import tomllib
import warnings

import numpy as np
import pytest
import xarray as xr

import spectralrecip as sr
from spectralrecip.phases import LATTICE_MAX, refined_lattice
from spectralrecip.scene import Solver

from .conftest import make_scene


def _ds(mu, err, N=64, status=None) -> xr.Dataset:
    """A periodic result as ``refined_lattice`` reads it."""
    mu = np.asarray(mu, dtype=float)
    status = np.array(["converged"] * mu.size if status is None else status)
    return xr.Dataset(
        {
            "mu": ("wt", mu),
            "mu_error_method": ("wt", np.asarray(err, dtype=float)),
            "converged": ("wt", status == "converged"),
            "status": ("wt", status),
        },
        attrs={"periodic_phases": N},
    )


def test_the_lattice_doubles_only_above_the_phase_tolerance():
    solver = Solver(method="periodic", phase_tolerance=0.015)
    mu = [0.1, -0.2, 0.05]
    assert refined_lattice(_ds(mu, [0.0, 0.0031, 0.0]), solver) == 128  # 1.55% of max |mu| = 0.2
    assert refined_lattice(_ds(mu, [0.0, 0.0029, 0.0]), solver) is None  # 1.45%
    # phases without an estimate (NaN: failed in a run of the estimate) are left out, not all of them
    assert refined_lattice(_ds(mu, [np.nan, 0.0031, 0.0]), solver) == 128
    assert refined_lattice(_ds(mu, [np.nan] * 3), solver) is None
    # a failed phase of the run itself: its trouble is not the phase spacing
    failed = ["converged", "indefinite", "converged"]
    assert refined_lattice(_ds(mu, [0.0, 0.01, 0.0], status=failed), solver) is None
    # a lattice the user set is kept, and the lattice never exceeds LATTICE_MAX
    assert refined_lattice(_ds(mu, [0.0, 0.01, 0.0]), dataclasses.replace(solver, periodic_phases=64)) is None
    assert refined_lattice(_ds(mu, [0.0, 0.01, 0.0], N=LATTICE_MAX), solver) is None


def test_phase_tolerance_is_checked():
    with pytest.raises(ValueError, match="phase_tolerance must lie in"):
        Solver(phase_tolerance=0.0)


@pytest.mark.slow
def test_the_automatic_lattice_reports_the_refined_solution():
    """Gamma = 0.1 at 16 cells: the estimated phase error of 64 phases (about 1.9% of max |mu|, from
    the 8-cell grid) exceeds the default 1.5%, so the run refines to 128 phases. Its mu is that of a
    128-phase run, and closer to a 256-phase run than the 64-phase one is (second order in the
    spacing, docs/theory.md §11.4: a quarter of the difference; checked at half)."""
    scene = make_scene(Gamma=0.1, n_phases=64, cells=16, fields=())
    scene = dataclasses.replace(scene, solver=dataclasses.replace(scene.solver, method="periodic"))

    def fixed(N: int) -> xr.Dataset:
        return sr.solve(
            dataclasses.replace(
                scene, solver=dataclasses.replace(scene.solver, periodic_phases=N, error_estimate=False)
            )
        )

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sr.ValidityWarning)
        auto = sr.solve(scene)
        mu64, mu128, mu256 = (fixed(N).mu.values for N in (64, 128, 256))
    assert auto.attrs["periodic_lattices"] == "64 -> 128"
    assert auto.attrs["periodic_phases"] == 128
    np.testing.assert_allclose(auto.mu.values, mu128, rtol=0, atol=1e-12)
    scale = np.max(np.abs(mu256))
    assert np.max(np.abs(mu128 - mu256)) < 0.5 * np.max(np.abs(mu64 - mu256))
    assert np.max(np.abs(mu64 - mu128)) > 0.005 * scale  # the refinement matters here
    # the estimate is that of the refined run, and below the tolerance there
    assert np.nanmax(auto.mu_error_method.values) <= 0.015 * np.max(np.abs(auto.mu.values))
    # the file records the scene as given, not the run's own lattice
    assert "periodic_phases" not in tomllib.loads(auto.attrs["scene"])["solver"]


@pytest.mark.slow
def test_a_loose_phase_tolerance_keeps_the_scene_lattice():
    scene = make_scene(Gamma=0.1, n_phases=64, cells=16, fields=())
    scene = dataclasses.replace(
        scene, solver=dataclasses.replace(scene.solver, method="periodic", phase_tolerance=0.5)
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sr.ValidityWarning)
        ds = sr.solve(scene)
    assert ds.attrs["periodic_lattices"] == "64"
    assert ds.attrs["periodic_phases"] == 64


def test_an_under_resolved_phase_does_not_stop_the_refinement():
    solver = Solver(method="periodic", phase_tolerance=0.015)
    status = ["converged", "under_resolved", "converged"]
    assert refined_lattice(_ds([0.1, -0.2, 0.05], [0.0, np.nan, 0.01], status=status), solver) == 128


@pytest.mark.slow
def test_a_refined_run_keeps_the_scene_file_text(tmp_path):
    """A scene read from a file keeps its text in the result (attrs ``scene_file_text``) whether or not
    the periodic lattice was refined, and the result says whether the tolerance was met."""
    scene = make_scene(Gamma=0.1, n_phases=64, cells=16, fields=())
    d = tomllib.loads(scene.text)
    d["solver"].update(method="periodic")
    text = sr.scene.to_toml(d) + "# a comment the file carries\n"
    path = tmp_path / "refined.toml"
    path.write_text(text)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sr.ValidityWarning)
        ds = sr.solve(sr.load_scene(path))
    assert ds.attrs["periodic_lattices"] == "64 -> 128"
    assert ds.attrs["scene_file_text"] == text
    assert ds.attrs["phase_tolerance_met"] == "yes"


def test_a_rejected_finer_lattice_is_the_reason_given():
    """When a finer lattice was tried and not kept (it had more failed phases), the tolerance note
    says so, not that the largest lattice was reached (a note read from a run's own attrs)."""
    from spectralrecip.engine import _tolerance_note

    wt = np.linspace(0.0, 2.0 * np.pi, 8, endpoint=False)
    ds = xr.Dataset(
        {
            "mu": ("wt", np.full(8, 0.1)),
            "mu_error_method": ("wt", np.full(8, 0.05)),
            "status": ("wt", np.array(["converged"] * 8)),
            "converged": ("wt", np.ones(8, bool)),
        },
        coords={"wt": wt},
        attrs={"periodic_phases": 8},
    )
    assert "the largest lattice" in _tolerance_note(ds, Solver())
    ds.attrs["periodic_refinement"] = "16 phases tried: 2 phases failed there; the 8-phase result is kept"
    note = _tolerance_note(ds, Solver())
    assert note.startswith("no: estimate 0.5 of max |mu| at 8 phases") and "finer lattice had more failed" in note
