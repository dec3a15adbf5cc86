"""The periodic method on a stiff solid (docs/theory.md §11.7): the lattice form against the exact
lab march, and what a stiff solid's periodic run must satisfy whatever its grid."""

import dataclasses
import warnings

import numpy as np
import pytest

import spectralrecip as sr
from spectralrecip import lattice_form

from .conftest import assert_track_is_the_row, make_scene, solve_checked


def _periodic(scene: sr.Scene, **solver) -> sr.Scene:
    opts = dict(method="periodic", error_estimate=False, **solver)
    return dataclasses.replace(scene, solver=dataclasses.replace(scene.solver, **opts))


def _errors(ds, ref):
    """max |dmu| / max |mu_ref|, max relative penetration, mean relative contact area."""
    area = np.abs(ds.contact_area.values / ref.contact_area.values - 1)
    pen = np.abs(ds.penetration.values / ref.penetration.values - 1)
    return (
        float(np.max(np.abs(ds.mu.values - ref.mu.values)) / np.max(np.abs(ref.mu.values))),
        float(pen.max()),
        float(area.mean()),
    )


@pytest.mark.slow
def test_lattice_form_on_the_paper_case_meets_the_issue_tolerances(paper_march_32, monkeypatch):
    """The lattice form (T93) forced on the paper's case (Einf/E0 = 11, where its own kernel is
    resolved) against the exact lab march on the same grid, 32 cells, 64 phases: the tolerances of
    issue 11 (mu within 1% of max|mu|, penetration 0.2%, contact area 2% on average), as
    test_periodic.py asks of the split form. The run starts from the relaxed contact, not from the
    time-parametric sweep."""
    monkeypatch.setattr(lattice_form, "DEFECT_LIMIT", -1.0)
    per = solve_checked(_periodic(make_scene(n_phases=64, cells=32, fields=())))
    assert per.attrs["periodic_start"] == "relaxed" and per.attrs["periodic_form"].startswith("lattice")
    assert per["converged"].all() and paper_march_32["converged"].all()
    dmu, pen, area = _errors(per, paper_march_32)
    assert dmu < 0.01, dmu
    assert pen < 2e-3, pen
    assert area < 0.02, area


@pytest.mark.parametrize("Einf", [1e3, 1e4])
def test_a_stiff_periodic_run_is_a_converged_cycle(Einf):
    """Einf/E0 = 1e3 and 1e4, 20 cells, 32 phases: the cycle takes the lattice form (its lattice
    defect (T97) is above the threshold), reaches the fixed point, every phase solves its discrete
    problem (converged, or under_resolved: the glassy leading-edge layer is below a cell, §7.6),
    none ``history_failed``, in a few sweeps (without the lattice form: history_failed, oscillatory
    and indefinite phases after 30 sweeps at 32 cells)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sr.ResolutionWarning)  # a glassy contact a few cells across
        warnings.simplefilter("ignore", sr.ConvergenceWarning)  # the under_resolved phases
        ds = sr.solve(_periodic(make_scene(Einf=Einf, n_phases=32, cells=20, fields=())))
    assert ds.attrs["periodic_form"].startswith("lattice")
    assert ds.attrs["lattice_defect"] > lattice_form.DEFECT_LIMIT
    assert int(ds.attrs["periodic_converged"]) == 1
    status = set(np.asarray(ds["status"].values, str))
    assert status <= {"converged", "under_resolved"}, status
    assert (np.asarray(ds["status"].values, str) == "converged").sum() >= 16
    assert ds.attrs["sweeps"] <= 20


def test_the_paper_case_keeps_the_split_form():
    """Einf/E0 = 11: the lattice defect (T97) is far below its threshold, so the periodic method keeps
    the split of (T50) and the time-parametric start."""
    ds = sr.solve(_periodic(make_scene(n_phases=16, cells=12, fields=())))
    assert ds.attrs["periodic_form"] == "split" and ds.attrs["periodic_start"] == "timeparametric"
    assert ds.attrs["lattice_defect"] < 0.5 * lattice_form.DEFECT_LIMIT


def test_a_stiff_run_with_soft_phases_asks_for_twice_the_phases():
    """``phases.stiff_lattice``: a lattice-form run with an ``oscillatory`` or ``indefinite`` phase and
    an automatic lattice asks for 2N phases (up to LATTICE_MAX); a split-form run, one whose phases
    solved (``under_resolved`` included), or a lattice set by ``periodic_phases`` does not."""
    import xarray as xr

    from spectralrecip.phases import LATTICE_MAX, stiff_lattice

    def run(form, status, N=64):
        return xr.Dataset(
            {"status": ("wt", np.array(status))}, attrs={"periodic_form": form, "periodic_phases": N}
        )

    auto = make_scene(n_phases=8, cells=12).solver
    fixed = dataclasses.replace(auto, periodic_phases=64)
    soft = ["converged", "oscillatory", "history_failed"]
    assert stiff_lattice(run("lattice (stiff solid)", soft), auto) == 128
    assert stiff_lattice(run("lattice (stiff solid)", ["indefinite", "converged"]), auto) == 128
    assert stiff_lattice(run("lattice (stiff solid)", ["under_resolved", "converged"]), auto) is None
    assert stiff_lattice(run("split", soft), auto) is None
    assert stiff_lattice(run("lattice (stiff solid)", soft), fixed) is None
    assert stiff_lattice(run("lattice (stiff solid)", soft, N=LATTICE_MAX), auto) is None


def test_a_stiff_track_is_the_displacement_field_on_its_row():
    """In the lattice form (T93) the track (1D products along y = 0, ``OwnKernels.track``) is the
    y = 0 row of the displacement field (the 2D products of the sweeps) inside the domain, at the
    mid-stroke phases (xc = 0: no interpolation between lab points), to the cycle tolerance, as
    test_periodic.py asks of the split form. The split form's track would differ by D_n * P_n (T91)."""
    scene = make_scene(Einf=1e3, n_phases=32, cells=20, track=True, fields=("displacement",))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sr.ResolutionWarning)
        warnings.simplefilter("ignore", sr.ConvergenceWarning)
        ds = sr.solve(_periodic(scene))
    assert ds.attrs["periodic_form"].startswith("lattice")
    assert_track_is_the_row(ds, scene)


def test_a_stiff_satellite_next_to_a_lattice_phase_is_that_phase():
    """In the lattice form a satellite (docs/theory.md §11.5) has the own kernel K_el/Einf and sees
    every lattice hat through the history, so 1e-6 rad after lattice phase 16 of 64 (mid-stroke) it
    gives that phase's answer (mu and penetration within 1e-5 relative, against a change of order
    1e-6 over 1e-6 rad); with the split form's own kernel there, K_theta - sum_m T_*m, it need not."""
    w0 = -0.5 * np.pi
    runs = []
    for eps in (0.0, 1e-6):
        scene = make_scene(Einf=1e3, wt=[w0, w0 + 2 * np.pi * 16 / 64 + eps], cells=20, fields=())
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", sr.ResolutionWarning)
            warnings.simplefilter("ignore", sr.ConvergenceWarning)
            runs.append(sr.solve(_periodic(scene)))
    a, b = runs
    assert a.attrs["satellite_phases"] == 0 and b.attrs["satellite_phases"] == 1
    assert b.attrs["periodic_form"].startswith("lattice")
    assert str(b.status.values[1]) == "converged", str(b.status.values[1])
    np.testing.assert_allclose(b.mu.values, a.mu.values, rtol=1e-5)
    np.testing.assert_allclose(b.penetration.values, a.penetration.values, rtol=1e-5)


def _march(scene: sr.Scene) -> sr.Scene:
    return dataclasses.replace(scene, solver=dataclasses.replace(scene.solver, method="march", error_estimate=False))


def test_stiff_lattice_form_approaches_the_march_with_the_grid():
    """Einf/E0 = 100 (the lattice form chosen: lattice defect (T97) above 0.4 at both grids), 64 phases: the
    periodic method against the exact lab march on the same grid at 16 and 24 cells. The two differ
    by O(dx) (indenter-frame against lab cells), so the differences of mu and of the penetration
    shrink at least as fast as dx^(1/2) from 16 to 24 cells (measured before this test was written:
    7.8% -> 5.0% of max|mu|, 0.40% -> 0.18% in penetration)."""
    diffs = []
    for cells in (16, 24):
        base = make_scene(Einf=100.0, n_phases=64, cells=cells, fields=())
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            per = sr.solve(_periodic(base))
            ref = sr.solve(_march(base))
        assert per.attrs["periodic_form"].startswith("lattice")
        ok = (per.status.values == "converged") & (ref.status.values == "converged")
        assert ok.sum() >= 60, (per.status.values, ref.status.values)
        mu = float(np.abs(per.mu.values - ref.mu.values)[ok].max() / np.abs(ref.mu.values[ok]).max())
        pen = float(np.abs(per.penetration.values / ref.penetration.values - 1.0)[ok].max())
        diffs.append((mu, pen))
    factor = (16 / 24) ** 0.5
    assert diffs[1][0] < factor * diffs[0][0] and diffs[1][1] < factor * diffs[0][1], diffs


def test_the_estimate_and_a_refined_lattice_keep_the_runs_form(monkeypatch):
    """A periodic run's error estimate (its coarse-grid run, the twice-as-many-phases run) and a
    refined lattice take the own-kernel form the run chose, though the lattice defect (T97) of those
    runs falls on the other side of the threshold (Einf/E0 = 50, 16 cells, 64 phases: 0.31 on the run's
    grid, 0.42 on the coarse grid)."""
    forms = []
    built = lattice_form.OwnKernels.__init__

    def spy(self, K_full, history, Einf, form=None):  # noqa: ANN001
        built(self, K_full, history, Einf, form)
        forms.append((self.lattice_form, float(np.max(self.defect))))

    monkeypatch.setattr(lattice_form.OwnKernels, "__init__", spy)
    base = make_scene(Einf=50.0, n_phases=64, cells=16, fields=())
    scene = dataclasses.replace(base, solver=dataclasses.replace(base.solver, method="periodic", error_estimate=True))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sr.solve(scene)
    assert len(forms) >= 3
    assert forms[0][1] < lattice_form.DEFECT_LIMIT and not forms[0][0]  # the run: the split form
    assert any(m > lattice_form.DEFECT_LIMIT for _, m in forms[1:])  # its own choice would differ
    assert not any(f for f, _ in forms), forms
