"""The total error estimate (grid + method, spectralrecip/error_estimate.py) against the exact lab march.

The march on the same grid is an independent formulation (lab frame, hereditary state, docs/theory.md
§8): |time-parametric - march| is the time-parametric method's true modelling error on that grid.
The total estimate must cover it at 90% or more of the estimated phases and not overestimate it
by more than 10x (in the rms and the max over the phases: the total also carries the grid part,
which the same-grid march does not see, so at mid-stroke, where the time-parametric answer is
nearly exact, a per-phase ratio is unbounded by construction).
"""

import dataclasses

import numpy as np
import pytest

import spectralrecip as sr
from spectralrecip.cli import main
from spectralrecip.phases import phase_lattice

from .conftest import make_scene, solve_checked, with_march

NAMES = ("mu", "penetration", "contact_area")


def _solver(scene: sr.Scene, **solver) -> sr.Scene:
    return dataclasses.replace(scene, solver=dataclasses.replace(scene.solver, **solver))


def _covers(ds, ref, name):
    """(share of estimated phases covered, rms ratio, max ratio, share of phases estimated)."""
    true = np.abs(ds[name].values - ref[name].values)
    est = ds[f"{name}_error"].values
    ok = np.isfinite(est) & ~ref.recip.failed_phases().values
    return (
        float(np.mean(est[ok] >= true[ok])),
        float(np.sqrt(np.mean(est[ok] ** 2) / np.mean(true[ok] ** 2))),
        float(est[ok].max() / true[ok].max()),
        float(ok.mean()),
    )


def _assert_total_covers(ds, march):
    for name in NAMES:
        covered, rms, peak, given = _covers(ds, march, name)
        assert given >= 0.85, (name, given, ds.attrs["error_estimate"])
        assert covered >= 0.9, (name, covered)
        assert rms <= 10.0 and peak <= 10.0, (name, rms, peak)


@pytest.mark.slow
def test_total_error_covers_the_time_parametric_error_paper_case(paper_march_32):
    """The paper's case on its grid: the time-parametric loop is off by ~43% of max|mu| after the
    reversals (docs/theory.md §7.4); the total estimate says so, and its method part carries it."""
    ds = solve_checked(make_scene(n_phases=64, cells=32, fields=()))
    march = paper_march_32
    assert march.converged.all()
    _assert_total_covers(ds, march)
    true = np.abs(ds.mu.values - march.mu.values)
    assert true.max() > 0.3 * np.abs(march.mu.values).max()  # a large error to estimate
    assert np.nanmax(ds.mu_error_method.values) > 10 * np.nanmax(ds.mu_error_grid.values)


@pytest.mark.slow
def test_total_error_covers_the_time_parametric_error_long_stroke():
    """Gamma = 0.05 (a stroke 4.4 times the paper's), 16 cells, 64 phases: a smaller error."""
    scene = make_scene(n_phases=64, cells=16, fields=(), Gamma=0.05)
    ds = solve_checked(scene)
    march = solve_checked(_solver(with_march(scene), error_estimate=False))
    _assert_total_covers(ds, march)


@pytest.mark.slow
def test_total_error_of_the_periodic_method_covers_its_difference_from_the_march(paper_march_32):
    """The periodic method's total (grid + phase interpolation) covers its distance to the march as
    the time-parametric one does; its method part is the phase-halving difference, far below the
    time-parametric one."""
    scene = make_scene(n_phases=64, cells=32, fields=())
    per = solve_checked(_solver(scene, method="periodic"))
    assert per.attrs["error_estimate_method"].startswith("twice the difference against 128 phases")
    _assert_total_covers(per, paper_march_32)
    assert np.nanmax(per.mu_error_method.values) < 0.05 * np.abs(per.mu.values).max()


def test_method_part_is_zero_where_the_time_parametric_method_is_exact():
    """An elastic solid and steady sliding: the time-parametric solution is the exact one."""
    elastic = sr.solve(make_scene(Einf=1.0, n_phases=4, cells=12, fields=()))
    sliding = sr.solve(make_scene(tau=1.0, sliding_v=0.2, cells=12, fields=()))
    for ds in (elastic, sliding):
        for name in NAMES:
            assert np.all(ds[f"{name}_error_method"].values == 0.0)
            assert np.array_equal(ds[f"{name}_error"].values, ds[f"{name}_error_grid"].values)
        assert "exact" in ds.attrs["error_estimate_method"]


def test_method_part_at_phases_off_the_lattice():
    """Phases 1 rad apart lie on no uniform lattice: the coarse periodic run solves them as satellites
    of its 64-phase lattice (docs/theory.md §11.5), so the method part is given at both."""
    ds = sr.solve(make_scene(wt=[0.0, 1.0], cells=12, fields=[]))
    assert np.isfinite(ds.mu_error_method.values).all() and np.isfinite(ds.mu_error.values).all()
    assert np.all(ds.mu_error.values >= ds.mu_error_grid.values)


def test_method_part_not_available_is_nan_and_said():
    """A coarse periodic run that cannot be made (here: it raises, as a scene outside its scope
    would): no method part, so no total; the attrs and the CLI line say why, and the grid part is
    still given."""
    from spectralrecip import engine
    from spectralrecip.error_estimate import add_error_estimate

    scene = make_scene(n_phases=4, cells=12, fields=[])
    ds = sr.solve(dataclasses.replace(scene, solver=dataclasses.replace(scene.solver, error_estimate=False)))
    plain = engine._rerun("numpy", None)

    def rerun(s: sr.Scene, **kw):
        if s.solver.method == "periodic":
            raise ValueError("solver: method = 'periodic' cannot run this scene")
        return plain(s, **kw)

    add_error_estimate(ds, scene, rerun)
    assert np.isnan(ds.mu_error.values).all() and np.isnan(ds.mu_error_method.values).all()
    assert np.isfinite(ds.mu_error_grid.values).all()
    assert "cannot run this scene" in ds.attrs["error_estimate_method"]
    from spectralrecip.cli import _error_line

    assert "not available" in _error_line(ds)


def test_cli_prints_both_parts_in_words(tmp_path, capsys):
    scene = make_scene(n_phases=16, cells=16, fields=[])
    path = tmp_path / "s.toml"
    path.write_text(scene.to_toml())
    assert main(["run", str(path), "-o", str(tmp_path / "s.nc")]) == 0
    out = capsys.readouterr().out
    line = next(x for x in out.splitlines() if x.startswith("mu error ~"))
    assert "grid ~" in line and "time-parametric approximation ~" in line and "of max|mu|" in line
    assert 'use [solver] method = "periodic"' in line
    periodic = tmp_path / "p.toml"
    periodic.write_text(scene.to_toml().replace('method = "timeparametric"', 'method = "periodic"'))
    assert main(["run", str(periodic), "-o", str(tmp_path / "p.nc")]) == 0
    line = next(x for x in capsys.readouterr().out.splitlines() if x.startswith("mu error ~"))
    assert "phase interpolation ~" in line and "use [solver]" not in line


def test_every_variable_has_a_long_name():
    ds = sr.solve(make_scene(n_phases=4, cells=12))
    for name in ds.variables:
        assert ds[name].attrs.get("long_name"), name


def test_linear_residual_is_measured_from_the_returned_fields():
    """max |u - (delta - h)| over the contact cells, from the stored displacement and the cell-averaged
    paraboloid (x^2 + y^2)/(2R) + dx^2/(24 R) (averaged over the cell along x, as the displacement:
    docs/theory.md §6), in units of a0^2/R: equal to the stored value."""
    ds = sr.solve(make_scene(Einf=1.0, wt=[0.0], cells=16))
    R, a0, dx = float(ds.attrs["R"]), float(ds.attrs["a0"]), float(ds.attrs["dx"])
    X, Y = np.meshgrid(ds.x.values, ds.y.values, indexing="ij")
    h = (X**2 + Y**2) / (2 * R) + dx**2 / (24 * R)
    c = ds.contact.values[0]
    gap = h - float(ds.penetration[0]) + ds.displacement.values[0]
    measured = np.abs(gap[c]).max() / (a0**2 / R)
    assert measured == pytest.approx(float(ds.linear_residual[0]), rel=1e-6, abs=1e-13)
    assert float(ds.linear_residual[0]) < 1e-8  # a solved system


def test_periodic_reports_at_scene_phases_on_its_own_lattice():
    """Scene phases that are not uniform but lie on the 64-phase lattice: the periodic method solves
    on that lattice and reports the same values as the uniform 64-phase run at those phases."""
    base = make_scene(n_phases=64, cells=12, fields=())
    k = np.array([0, 3, 7, 20, 41])
    full = sr.solve(_solver(base, method="periodic", error_estimate=False))
    picked = make_scene(wt=full.wt.values[k], cells=12, fields=())
    part = sr.solve(_solver(picked, method="periodic", error_estimate=False))
    assert part.attrs["periodic_phases"] == 64
    for name in NAMES:
        np.testing.assert_allclose(part[name].values, full[name].values[k], rtol=1e-9, atol=1e-15)


def test_phase_lattice_holds_the_scene_phases_or_marks_satellites():
    wt = np.pi * np.array([-0.5, -0.4, -0.38, -0.36, -0.28])  # the phases of the paper's Fig. 2
    lattice, index = phase_lattice(wt)
    assert lattice.size == 64 and np.allclose(lattice[0], wt[0])
    on = index >= 0
    assert on.tolist() == [True, False, False, False, False]  # -0.28 is not -0.5 + 7 (2/64) = -0.28125
    assert np.allclose(lattice[index[on]], wt[on], atol=1e-12)
    lattice, index = phase_lattice(wt, 100)  # all five on the 100-phase lattice
    assert (index >= 0).all() and np.allclose(lattice[index], wt, atol=1e-12)
    uniform = -0.5 * np.pi + 2 * np.pi * np.arange(16) / 16
    lattice, index = phase_lattice(uniform)
    assert lattice.size == 16 and index.tolist() == list(range(16))
