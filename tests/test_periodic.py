"""The exact periodic method (``[solver] method = "periodic"``, docs/theory.md §11) against
independent formulations: the exact lab march, Hertz, the relaxed limit, steady sliding, and the
hereditary integral for the history weights."""

import dataclasses
import warnings

import numpy as np
import pytest

import spectralrecip as sr
from spectralrecip.history import History, history_deposits, lattice_length
from spectralrecip.reference import hereditary_compliance, hertz

from .conftest import (
    ESTAR0,
    FN_PAPER,
    a0_paper,
    assert_contact_solution,
    assert_track_is_the_row,
    make_scene,
    solve_checked,
    with_march,
)


def _with(scene: sr.Scene, **solver) -> sr.Scene:
    return dataclasses.replace(scene, solver=dataclasses.replace(scene.solver, **solver))


def _periodic(scene: sr.Scene, **solver) -> sr.Scene:
    return _with(scene, method="periodic", **solver)


def test_method_periodic_is_selected_by_the_scene_file():
    scene = make_scene(n_phases=8, cells=12)
    text = scene.to_toml().replace('method = "timeparametric"', 'method = "periodic"')
    assert 'method = "periodic"' in text
    loaded = sr.load_scene(__import__("tomllib").loads(text))
    assert loaded.solver.method == "periodic"
    ds = solve_checked(_with(loaded, error_estimate=False))
    assert ds.attrs["solver_method"] == "periodic"
    assert set(ds["status"].values) == {"converged"}
    with pytest.raises(ValueError, match="'periodic'"):
        _with(scene, method="periodical")


def test_periodic_scope_is_checked():
    with pytest.raises(ValueError, match="reciprocating"):
        sr.solve(_periodic(make_scene(sliding_v=1.0, cells=12)))


def test_an_under_resolved_phase_does_not_fail_the_others():
    """Einf/E0 = 1000 at 20 cells (in the lattice form of a stiff solid, docs/theory.md §11.7; at 16
    cells that form leaves no phase under_resolved): the glassy leading-edge layer is thinner than a
    cell at four phases (``under_resolved``: the operator on their contact set is positive definite, so their
    field is the unique discrete solution, docs/theory.md §7.6). The coupled cycle is still a
    solution of the discrete problem: the other phases converge, none is ``history_failed``."""
    ds = sr.solve(_periodic(make_scene(Einf=1000.0, n_phases=32, cells=20, fields=()), error_estimate=False))
    status = set(ds["status"].values)
    assert "under_resolved" in status and "converged" in status
    assert status <= {"under_resolved", "converged"}, status
    assert int(ds.attrs["periodic_converged"]) == 1


def test_a_satellite_next_to_a_lattice_phase_is_that_phase():
    """Memory seen from between lattice phases (``history.satellite_deposits``, docs/theory.md §11.5):
    a satellite 1e-6 rad after lattice phase 5 of 64 gives that lattice phase's answer, continuously
    (mu and penetration within 1e-5 relative, against a change of order 1e-6 over 1e-6 rad)."""
    w0 = -0.5 * np.pi
    on = make_scene(wt=[w0, w0 + 2 * np.pi * 5 / 64], cells=12, fields=())
    off = make_scene(wt=[w0, w0 + 2 * np.pi * 5 / 64 + 1e-6], cells=12, fields=())
    a = solve_checked(_periodic(on, error_estimate=False))
    b = solve_checked(_periodic(off, error_estimate=False))
    assert a.attrs["satellite_phases"] == 0 and b.attrs["satellite_phases"] == 1
    np.testing.assert_allclose(b.mu.values, a.mu.values, rtol=1e-5)
    np.testing.assert_allclose(b.penetration.values, a.penetration.values, rtol=1e-5)


def test_mirrored_satellites_share_the_lattice_status():
    """One sweep cannot reach the fixed point: every phase says so, a satellite's x-mirror (0.3 + pi,
    copied from the satellite at 0.3) included."""
    scene = _periodic(make_scene(wt=[0.0, 0.3, 0.3 + np.pi, 1.0], cells=12, fields=()), max_cycles=1)
    with pytest.warns(sr.ConvergenceWarning, match="periodic_not_reached"):
        ds = sr.solve(_with(scene, error_estimate=False))
    assert ds.attrs["satellite_phases"] == 3
    assert set(ds["status"].values) == {"periodic_not_reached"}


def test_periodic_elastic_satellites_are_hertz():
    """Scene phases off the 64-phase lattice (satellites, docs/theory.md §11.5) of an elastic solid:
    no memory, so each is the elastic contact, Hertz (as ``test_periodic_elastic_is_hertz``)."""
    ds = solve_checked(
        _periodic(make_scene(Einf=1.0, wt=[0.0, 0.3, 1.0, 2.0], cells=16), error_estimate=False)
    )
    assert ds.attrs["satellite_phases"] == 3 and ds.attrs["periodic_phases"] == 64
    H = hertz(FN_PAPER, 1.0, ESTAR0)
    tol = 2e-2  # the grid error at 16 cells, as test_periodic_elastic_is_hertz
    assert np.max(np.abs(ds.penetration.values / H.delta - 1)) < tol
    assert np.max(np.abs(ds.recip.contact_radius().values / H.a - 1)) < tol
    assert np.max(np.abs(ds.pressure.max(("x", "y")).values / H.p0 - 1)) < tol


@pytest.mark.parametrize(("Xi", "wt"), [(5.0, -0.45 * np.pi), (0.3, 0.2 * np.pi)])
def test_history_weights_sum_to_the_hereditary_symbol(Xi, wt):
    """Rows of W sum to M(q_x xi0, theta_n) (docs/theory.md §11, eq. (T48)): the lattice deposits of all
    source hats, transformed, against the hereditary quadrature of ``reference`` (independent), times the
    lattice weight sinc^2(q dx / 2) of the deposits, for |q dx| <= 0.5 (where the other alias zones
    weigh < 1e-3 of the symbol)."""
    scene = make_scene(Xi=Xi, n_phases=32, cells=16)
    mat, mot = scene.material, scene.motion
    n, dx = scene.grid.resolve(scene.a0)
    N = 32
    wt0 = wt - 7 * 2.0 * np.pi / N
    L = lattice_length(n, mot.xi0, dx)
    d = history_deposits(mat, mot, wt0, N, np.array([7]), dx, L)[0]
    assert d.sum() == pytest.approx(sum(mat.C), rel=1e-12)  # the memory's total weight: M(0) = 1
    k = np.arange(1, int(0.5 * L / (2 * np.pi)) + 1)
    q = 2.0 * np.pi * k / (L * dx)
    j = np.where(np.arange(L) < L // 2, np.arange(L), np.arange(L) - L)
    lattice = (d.sum(axis=0)[None, :] * np.exp(-1j * q[:, None] * j[None, :] * dx)).sum(axis=1)
    Xis = mot.omega * np.asarray(mat.tau)
    # mu^(q) = M(-q): the trail seen from the indenter (docs/theory.md §3)
    exact = (hereditary_compliance(-q * mot.xi0, wt, mat.Einf, mat.C, Xis) - 1.0 / mat.Einf) * np.sinc(
        q * dx / (2.0 * np.pi)
    ) ** 2
    err = np.max(np.abs(lattice - exact)) / sum(mat.C)
    assert err < 2e-3, err


def _history(mirror: bool):
    scene = make_scene(n_phases=16, cells=12)
    mat, mot = scene.material, scene.motion
    n, dx = scene.grid.resolve(scene.a0)
    L = lattice_length(n, mot.xi0, dx)
    targets = np.arange(8)
    source = np.concatenate([np.full(8, -1), np.arange(8)]) if mirror else None
    dep = history_deposits(mat, mot, -np.pi / 2, 16, targets, dx, L)
    return History(dep, targets, n, dx, mat.nu, 2 * n, source), n, dx, sum(mat.C)


def test_history_of_equal_phases_is_the_self_kernel():
    """With every phase's pressure equal, the history of the other phases is their kernel's product
    (eq. (T48): the splitting K_n = own part + others keeps the coupled problem unchanged), computed
    here by a direct convolution; and the mirrored transform is that of the mirrored field."""
    import scipy.signal

    hist, n, dx, C = _history(mirror=False)
    rng = np.random.default_rng(1)
    p = rng.random((n, n))
    P_hat = np.repeat(hist.transform(p)[:, None], 16, axis=1)
    u = hist.correction(3, P_hat)
    direct = scipy.signal.fftconvolve(p, hist.self_kernel(3))[n - 1 : 2 * n - 1, n - 1 : 2 * n - 1]
    assert np.max(np.abs(u - direct)) < 1e-10 * np.max(np.abs(u))
    assert np.max(np.abs(u)) > 0.1 * C * dx * p.sum() / n  # not trivially zero
    assert np.allclose(
        hist.mirrored(hist.transform(p)), hist.transform(p[::-1]), rtol=0, atol=1e-12 * p.sum()
    )


def test_history_with_mirrored_phases_is_that_of_the_mirrored_fields():
    """Phases 8..15 the x-mirrors of 0..7: the history from the solved phases' transforms alone
    equals the one from all 16 fields given explicitly."""
    full, n, _, _ = _history(mirror=False)
    half, _, _, _ = _history(mirror=True)
    rng = np.random.default_rng(2)
    p = rng.random((8, n, n))
    P_full = np.stack([full.transform(q) for q in [*p, *p[:, ::-1]]], axis=1)
    P_half = np.stack([half.transform(q) for q in p], axis=1)
    for t in (0, 5):
        a, b = full.correction(t, P_full), half.correction(t, P_half)
        assert np.max(np.abs(a - b)) < 1e-12 * np.max(np.abs(a))


@pytest.mark.parametrize("cells", [16, 32])
def test_periodic_elastic_is_hertz(cells):
    """Einf = E0: no memory, every phase is the elastic contact (Hertz within the grid error)."""
    ds = solve_checked(_periodic(make_scene(Einf=1.0, n_phases=8, cells=cells), error_estimate=False))
    H = hertz(FN_PAPER, 1.0, ESTAR0)
    tol = {16: 2e-2, 32: 1e-2}[cells]
    assert np.max(np.abs(ds.penetration.values / H.delta - 1)) < tol
    assert np.max(np.abs(ds.recip.contact_radius().values / H.a - 1)) < tol
    assert np.max(np.abs(ds.pressure.max(("x", "y")).values / H.p0 - 1)) < tol
    assert np.all(np.abs(ds.mu.values) < 10 * ds.attrs["tolerance"] * ds.attrs["a0"] / ds.attrs["R"])


def test_periodic_small_Xi_is_relaxed_elastic():
    """Xi -> 0: the E0-elastic contact at every phase, and a contact solution by the independent kernel.

    Pi = Xi/Gamma = 5e-5: the viscoelastic friction is of order Pi a0/R (steady sliding at small Pi),
    the bound below allows ten times that."""
    scene = make_scene(Xi=1e-5, n_phases=16, cells=16)
    ds = solve_checked(_periodic(scene, error_estimate=False))
    el = sr.solve(_with(make_scene(Einf=1.0, n_phases=16, cells=16), error_estimate=False))
    assert np.max(np.abs(ds.penetration.values / el.penetration.values - 1)) < 1e-3
    Pi = 1e-5 / (a0_paper() / 1.0)
    assert np.max(np.abs(ds.mu.values)) < 10.0 * Pi * a0_paper()
    for i in (0, 5):
        assert_contact_solution(ds, i, scene, ds.attrs["tolerance"])


def test_periodic_failed_fixed_point_is_flagged():
    """One sweep cannot meet the tolerance: every phase says so, and the energy is not computed."""
    scene = _periodic(make_scene(n_phases=16, cells=12), max_cycles=1, error_estimate=False)
    with pytest.warns(sr.ConvergenceWarning, match="periodic_not_reached"):
        ds = sr.solve(scene)
    assert set(ds["status"].values) == {"periodic_not_reached"}
    assert not ds["converged"].values.any()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sr.ConvergenceWarning)
        assert np.isnan(ds.recip.dissipated_energy())


def _errors(ds, ref):
    """max |dmu| / max |mu_ref|, max relative penetration, mean and max relative contact area."""
    mu, mu_r = ds.mu.values, ref.mu.values
    area = np.abs(ds.contact_area.values / ref.contact_area.values - 1)
    pen = np.abs(ds.penetration.values / ref.penetration.values - 1)
    return (
        float(np.max(np.abs(mu - mu_r)) / np.max(np.abs(mu_r))),
        float(pen.max()),
        float(area.mean()),
        area.max(),
    )


@pytest.mark.slow
def test_periodic_against_the_march_shrinks_with_the_phase_spacing(paper_loops):
    """Paper case at 16 cells: the periodic loop is far closer to the exact lab march than the
    time-parametric loop (at most a quarter of its error), and closer with 32 phases than with 16."""
    tp, march16 = paper_loops
    scene16 = make_scene(n_phases=16, cells=16, fields=())
    per16 = solve_checked(_periodic(scene16, error_estimate=False))
    scene32 = make_scene(n_phases=32, cells=16, fields=())
    per32 = solve_checked(_periodic(scene32, error_estimate=False))
    march32 = solve_checked(_with(with_march(scene32), error_estimate=False))
    assert per16["converged"].all() and per32["converged"].all()
    e_tp = _errors(tp, march16)[0]
    e16, e32 = _errors(per16, march16)[0], _errors(per32, march32)[0]
    assert e16 < 0.25 * e_tp, (e16, e_tp)
    assert e32 < e16, (e32, e16)
    assert per32.attrs["sweeps"] <= 10


@pytest.mark.slow
def test_periodic_paper_case_32_cells_64_phases_against_the_march(paper_march_32):
    """The paper's case on the paper's grid (issue 11): mu within 1% of max|mu| at every phase,
    penetration within 0.2%, contact area within 2% on average over the phases (a lattice count:
    the indenter-frame and lab cells differ by a few cells of ~200, see docs/theory.md §11.3)."""
    scene = make_scene(n_phases=64, cells=32, fields=())
    per = solve_checked(_periodic(scene, error_estimate=False))
    march = paper_march_32
    assert per["converged"].all() and march["converged"].all()
    dmu, pen, area_mean, _ = _errors(per, march)
    assert dmu < 0.01, dmu
    assert pen < 2e-3, pen
    assert area_mean < 0.02, area_mean


@pytest.mark.parametrize("Xi", [1.0, pytest.param(20.0, marks=pytest.mark.slow)])
def test_periodic_against_the_march_at_other_memories(Xi):
    """Xi = 1 (the time-parametric loop's worst case) and Xi = 20, 16 cells, 32 phases: at most a
    quarter of the time-parametric error against the march."""
    scene = make_scene(Xi=Xi, n_phases=32, cells=16, fields=())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the time-parametric loop's validity and odd-even warnings
        tp = sr.solve(_with(scene, error_estimate=False))
    per = solve_checked(_periodic(scene, error_estimate=False))
    march = solve_checked(_with(with_march(scene), error_estimate=False))
    assert per["converged"].all()
    ok = ~tp.recip.failed_phases().values
    e_tp = _errors(tp.isel(wt=ok), march.isel(wt=ok))[0]
    e_per = _errors(per, march)[0]
    assert e_per < 0.25 * e_tp, (e_per, e_tp)


def test_periodic_mid_stroke_is_steady_sliding():
    """Gamma = 0.02 at mid-stroke (Pi = 1) equals steady sliding at v = xi0 omega, as for the
    time-parametric method (tests/test_physics.py::test_steady_sliding_limit, the same tolerances)."""
    Gamma, Pi = 0.02, 1.0
    xi0 = a0_paper() / Gamma
    Xi = Pi * Gamma
    recip = solve_checked(
        _periodic(make_scene(Xi=Xi, Gamma=Gamma, n_phases=16, cells=16), error_estimate=False)
    )
    slide = sr.solve(_with(make_scene(tau=Xi, sliding_v=xi0 * 1.0, cells=16), error_estimate=False))
    i = int(np.argmin(np.abs(recip.wt.values)))
    assert recip.wt.values[i] == pytest.approx(0.0, abs=1e-12)
    mu_r, mu_s = float(recip.mu[i]), float(slide.mu[0])
    assert mu_s < -0.01
    assert abs(mu_r / mu_s - 1) < 0.02
    assert abs(float(recip.contact_area[i] / slide.contact_area[0]) - 1) < 0.02


def test_the_cli_runs_a_periodic_scene_and_shows_its_sweeps(tmp_path, capsys):
    import tomllib

    from spectralrecip.cli import main

    d = tomllib.loads(make_scene(n_phases=8, cells=10, fields=[]).text)
    d["solver"].update(method="periodic", error_estimate=False)
    path = tmp_path / "p.toml"
    path.write_text(sr.scene.to_toml(d))
    assert main(["run", str(path), "-o", str(tmp_path / "p.nc")]) == 0
    _, err = capsys.readouterr()
    assert "p: periodic sweep 1 (of at most 30): change" in err
    import xarray as xr

    with xr.open_dataset(tmp_path / "p.nc") as ds:
        assert ds.attrs["solver_method"] == "periodic"
        assert set(np.asarray(ds["status"].values, str)) == {"converged"}


def test_periodic_carries_the_grid_error_estimate():
    """The default error estimate (grid halving) runs the coarse grid by the same method."""
    ds = solve_checked(_periodic(make_scene(n_phases=8, cells=16, fields=())))
    assert ds.attrs["solver_method"] == "periodic"
    for name in ("mu_error", "penetration_error", "contact_area_error"):
        assert np.all(np.isfinite(ds[name].values)) and np.all(ds[name].values > 0)


#: the phases of the paper's Fig. 1 (omega t / pi): 7 of the 8 lie off the 64-phase lattice
FIG1_PHASES = np.pi * np.array([-0.5, -0.36, -0.19, -0.11, -0.02, 0.15, 0.3, 0.45])


@pytest.mark.slow
def test_periodic_satellites_and_track_against_the_march():
    """The paper's Fig. 1 phases (satellites of the 64-phase lattice, solved from its memory,
    docs/theory.md §11.5) with the track profile, against the exact lab march on the same grid.

    - mu within 1% of max|mu| and penetration within 0.2% at 24 cells (the issue's accuracy);
    - the contact area (a lattice count: indenter-frame against lab cells) closer at 24 cells
      than at 16, on average over the phases;
    - the track (surface displacement along y = 0, lab frame): its largest difference shrinks at
      least at first order from 16 to 24 cells and is below 1% of max|u| at 24, while the
      time-parametric track (frozen shape) is off by more than 5 times that at 16 cells."""
    track, area = [], []
    for cells in (16, 24):
        scene = make_scene(wt=FIG1_PHASES, cells=cells, fields=(), track=True)
        per = solve_checked(_periodic(scene, error_estimate=False))
        march = solve_checked(_with(with_march(scene), error_estimate=False))
        assert per.attrs["satellite_phases"] == 7
        assert per["converged"].all() and march["converged"].all()
        dmu, pen, area_mean, _ = _errors(per, march)
        area.append(area_mean)
        ref = march.track_displacement
        scale = float(np.abs(ref).max())
        track.append(float(np.abs(per.track_displacement - ref).max()) / scale)
        if cells == 16:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # the time-parametric loop's validity warnings
                tp = sr.solve(_with(scene, error_estimate=False))
            e_tp = float(np.abs(tp.track_displacement - ref).max()) / scale
    assert dmu < 0.01, dmu
    assert pen < 2e-3, pen
    assert area[1] < area[0], area
    assert track[1] < track[0] * 16 / 24, track
    assert track[1] < 0.01, track
    assert e_tp > 5 * track[0], (e_tp, track)


def test_periodic_track_is_the_displacement_field_on_its_row():
    """Inside the domain the track (1D history products, ``History.track``) is the y = 0 row of the
    displacement field (2D products, ``History.correction``), at the phases whose centre sits on a
    lattice point (mid-stroke, xc = 0: no interpolation between lab points). The field's history is
    that of the last Gauss-Seidel sweep (newer pressures for the earlier phases), the track's that of
    the final pressures, so they agree to the cycle tolerance, not to round-off."""
    scene = make_scene(n_phases=16, cells=12, track=True)
    ds = solve_checked(_periodic(scene, error_estimate=False))
    assert_track_is_the_row(ds, scene)
