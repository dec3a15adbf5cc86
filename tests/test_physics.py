"""The contact solution against Hertz, the elastic and steady limits, symmetry and the paper."""

import numpy as np
import pytest

import spectralrecip as sr
from spectralrecip.reference import hertz

from .conftest import (
    ESTAR0,
    FN_PAPER,
    a0_paper,
    assert_contact_solution,
    assert_solution_or_claim,
    make_scene,
    solve_checked,
)


def _hertz_errors(ds, Estar):
    H = hertz(FN_PAPER, 1.0, Estar)
    a = ds.recip.contact_radius().values
    # the cell count is a lattice estimate of the area, good to ~1% only
    assert np.all(np.abs(np.sqrt(ds.contact_area.values / np.pi) / H.a - 1) < 0.01)
    return (
        np.max(np.abs(a / H.a - 1)),
        np.max(np.abs(ds.pressure.max(("x", "y")).values / H.p0 - 1)),
        np.max(np.abs(ds.penetration.values / H.delta - 1)),
    )


@pytest.mark.parametrize(("cells", "tol"), [(32, 1e-2), (64, 3e-3)])
def test_hertz_elastic_material(cells, tol):
    ds = sr.solve(make_scene(Einf=1.0, cells=cells, wt=[-np.pi / 2, 0.0, 0.7]))
    assert ds.attrs["harmonics_evaluated"] == 0
    assert max(_hertz_errors(ds, ESTAR0)) < tol
    # mu = 0 by symmetry; the field is accurate to the solver tolerance, so |mu| <= 10 tol (a0/R),
    # the friction scale (measured 2.7e-12 with tol 1e-10; a symmetry defect would give >= 1e-4)
    tol_solver = ds.attrs["tolerance"]
    assert np.all(np.abs(ds.mu.values) < 10 * tol_solver * ds.attrs["a0"] / ds.attrs["R"])


@pytest.mark.parametrize(("cells", "tol"), [(32, 1e-2), (64, 3e-3)])
def test_hertz_relaxed_limit_small_Xi(cells, tol):
    # Xi -> 0 at the paper's Gamma: Pi = Xi/Gamma = 5e-5, the relaxed (E0) Hertz contact
    ds = sr.solve(make_scene(Xi=1e-5, cells=cells, wt=[-np.pi / 2, -0.3 * np.pi, 0.0]))
    assert ds.attrs["harmonics_evaluated"] > 0
    assert max(_hertz_errors(ds, ESTAR0)) < tol


@pytest.mark.slow  # 17-20 s on 2 idle cores, more under load
def test_large_Xi_tends_to_glassy_hertz_as_Gamma_decreases():
    """Xi -> inf is a glassy contact sitting in the groove of the cycle-averaged load.

    The groove's effect on the contact shape shrinks with Gamma, so contact radius
    and peak pressure approach Einf-Hertz as Gamma -> 0 (docs/theory.md §4).
    """
    Hinf = hertz(FN_PAPER, 1.0, 11.0 * ESTAR0)
    errs = []
    for Gamma in (0.1, 0.05, 0.02):
        ds = sr.solve(make_scene(Xi=1e4, Gamma=Gamma, cells=24, wt=[0.0]))
        a = float(ds.recip.contact_radius()[0])
        p0 = float(ds.pressure[0].max())
        errs.append((abs(a / Hinf.a - 1), abs(p0 / Hinf.p0 - 1)))
        assert bool(ds.converged.all())
    errs = np.array(errs)
    assert np.all(np.diff(errs[:, 1]) < 0), errs  # peak pressure error decreases with Gamma
    assert errs[-1, 1] < 0.05 and errs[-1, 0] < 0.08, errs
    assert errs[0, 1] > 1.5 * errs[-1, 1], errs


def test_mirror_symmetry(paper_cycle):
    ds = paper_cycle
    n = ds.sizes["wt"]
    p = ds.pressure.values
    scale = p.max()
    for i in range(n // 2):
        mirrored = p[i][::-1, :]
        assert np.max(np.abs(p[i + n // 2] - mirrored)) < 1e-7 * scale
    np.testing.assert_allclose(ds.mu.values[n // 2 :], -ds.mu.values[: n // 2], atol=1e-9)
    # and y -> -y
    assert np.max(np.abs(p - p[:, :, ::-1])) < 1e-7 * scale


def test_half_cycle_mirrored_equals_solved(paper_cycle):
    """A full cycle solves half the phases and mirrors the rest; they equal the directly solved ones."""
    ds = sr.solve(make_scene(n_phases=64))
    assert ds.attrs["phases_solved"] == 32 and ds.attrs["phases_mirrored"] == 32
    assert paper_cycle.attrs["phases_solved"] == 64
    assert ds.mirrored.values.tolist() == [False] * 32 + [True] * 32
    scale = float(paper_cycle.pressure.max())
    assert float(np.abs(ds.pressure - paper_cycle.pressure).max()) < 1e-7 * scale
    np.testing.assert_allclose(ds.mu, paper_cycle.mu, atol=1e-9)
    np.testing.assert_allclose(ds.penetration, paper_cycle.penetration, rtol=1e-8)
    assert int(ds.iterations[32:].sum()) == 0


def test_every_phase_converged_with_checks(paper_cycle):
    """Every phase converged, its checks at least as strict as the solver's own (tolerance 1e-10:
    gap >= -10 tol, tension >= -10 tol max p, load error <= 100 tol, complementarity <= 1e3 tol), the
    load measured from the returned field, and at two phases the field is a solution by the independent
    kernel (conftest.assert_contact_solution)."""
    ds = paper_cycle
    tol = ds.attrs["tolerance"]
    assert tol == 1e-10
    assert bool(ds.converged.all())
    assert float(ds.load_error.max()) <= 100 * tol
    pmax = ds.pressure.max(("x", "y")).values / (FN_PAPER / (np.pi * ds.attrs["a0"] ** 2))
    assert np.all(ds.min_pressure.values >= -10 * tol * pmax)
    assert float(ds.min_gap.min()) >= -10 * tol
    assert float(ds.complementarity.max()) <= 100 * tol
    load = ds.pressure.sum(("x", "y")).values * ds.attrs["dx"] ** 2
    np.testing.assert_allclose(load, FN_PAPER, rtol=100 * tol)
    assert float(ds.pressure.min()) >= -10 * tol * float(ds.pressure.max())
    scene = make_scene(n_phases=64, mirror=False)
    for i in (3, 32):  # just after the left reversal, and mid-stroke
        assert_contact_solution(ds, i, scene, tol)


def test_paper_case_friction_loop(paper_cycle, paper_loops):
    """Xi = 5: friction along the velocity just after the dead points (docs/theory.md §7.4); the peak |mu|
    against the exact march: the two agree within ~1% (docs/theory.md §7.4: two
    independent exact lab-frame solvers),
    plus the march's own grid error at 16 cells (its estimate, tested to bracket a finer march)."""
    ds = paper_cycle
    Fv = (ds.Ft * ds.velocity).values
    wt = ds.wt.values
    after_left = (wt > -0.5 * np.pi + 1e-9) & (wt < -0.4 * np.pi)
    assert np.any(Fv[after_left] > 0)
    mid = np.abs(ds.velocity.values) > 0.9 * ds.attrs["xi0"] * ds.attrs["omega"]
    assert np.all(Fv[mid] < 0)
    _, exact = paper_loops
    peak = float(np.abs(exact.mu).max())
    assert np.isfinite(exact.mu_error.values).all()
    assert abs(float(np.abs(ds.mu).max()) - peak) <= 0.01 * peak + float(exact.mu_error.max())
    assert ds.recip.dissipated_energy() > 0


def test_small_Xi_friction_opposes_motion():
    """Paper: for Xi = 0.1 Ft always opposes the velocity. Just after each reversal the 32-cell
    solution alternates cell to cell (status oscillatory, benchmarks/convergence_range.md): checked
    at the converged phases, which must include every phase faster than 0.6 xi0 omega."""
    with pytest.warns(sr.ConvergenceWarning):
        ds = sr.solve(make_scene(Xi=0.1, n_phases=32))
    v = ds.velocity.values
    ok = ds.converged.values
    assert ok[np.abs(v) > 0.6 * ds.attrs["xi0"] * ds.attrs["omega"]].all()
    moving = np.abs(v) > 0.1 * ds.attrs["xi0"] * ds.attrs["omega"]
    assert np.all((ds.Ft.values * v)[moving & ok] <= 0)


def test_steady_sliding_limit():
    """Gamma = 0.02 at mid-stroke equals steady sliding at v = xi0 omega (paper, Appendix B)."""
    Gamma, Pi = 0.02, 1.0
    a0 = a0_paper()
    xi0 = a0 / Gamma
    Xi = Pi * Gamma
    recip = sr.solve(make_scene(Xi=Xi, Gamma=Gamma, wt=[0.0], cells=32))
    slide = sr.solve(make_scene(tau=Xi, sliding_v=xi0 * 1.0, cells=32))
    assert slide.sizes["wt"] == 1
    mu_r, mu_s = float(recip.mu[0]), float(slide.mu[0])
    assert mu_s < -0.01  # a real viscoelastic friction at Pi = 1
    assert abs(mu_r / mu_s - 1) < 0.02
    assert abs(float(recip.contact_area[0] / slide.contact_area[0]) - 1) < 0.02


def test_unit_neutrality_and_split_creep_term():
    """Rescaled units give the same dimensionless loop; a creep term split in two changes nothing."""
    wt = [-0.45 * np.pi, 0.1]
    ref = sr.solve(make_scene(wt=wt, cells=24))
    L, E, T = 5e-3, 2e6, 0.3  # length, modulus and time units
    d = {
        "material": {"E0": 1.0 * E, "Einf": 11.0 * E, "tau": 5.0 * T, "nu": 0.5},
        "indenter": {"shape": "sphere", "R": 1.0 * L},
        "motion": {"kind": "reciprocating", "xi0": 1.0 * L, "omega": 1.0 / T},
        "load": {"Fn": FN_PAPER * E * L**2},
        "phases": {"wt": wt},
        "grid": {"cells": 24},
    }
    scaled = sr.solve(sr.load_scene(d))
    np.testing.assert_allclose(scaled.mu, ref.mu, rtol=1e-7, atol=1e-10)
    np.testing.assert_allclose(scaled.penetration / L, ref.penetration, rtol=1e-7)
    np.testing.assert_allclose(
        scaled.pressure / E, ref.pressure, rtol=1e-6, atol=1e-9 * float(ref.pressure.max())
    )
    C = 1.0 - 1.0 / 11.0
    d = {
        "material": {
            "Einf": 11.0,
            "nu": 0.5,
            "creep": [{"C": 0.3 * C, "tau": 5.0}, {"C": 0.7 * C, "tau": 5.0}],
        },
        "indenter": {"shape": "sphere", "R": 1.0},
        "motion": {"kind": "reciprocating", "xi0": 1.0, "omega": 1.0},
        "load": {"Fn": FN_PAPER},
        "phases": {"wt": wt},
        "grid": {"cells": 24},
    }
    split = sr.solve(sr.load_scene(d))
    np.testing.assert_allclose(split.mu, ref.mu, rtol=1e-7, atol=1e-10)


def test_coarse_short_memory_scenes_run():
    """Coarse grids with a memory shorter than the patch (review finding: an IndexError before)."""
    for scene in (
        make_scene(Xi=1e-3, cells=8, Gamma=0.4, wt=[0.0]),
        make_scene(sliding_v=1.0, tau=1e-4, cells=8),
    ):
        assert bool(sr.solve(scene).converged.all())


def test_relaxed_limit_equals_elastic_solution_on_the_same_grid():
    """Xi -> 0 gives the E0-elastic discrete solution, not just Hertz within the grid error."""
    wt = [-0.3 * np.pi, 0.0]
    visco = sr.solve(make_scene(Xi=1e-5, cells=24, wt=wt))
    elastic = sr.solve(make_scene(Einf=1.0, cells=24, wt=wt))
    scale = float(elastic.pressure.max())
    assert float(np.abs(visco.pressure - elastic.pressure).max()) < 2e-3 * scale
    np.testing.assert_allclose(visco.penetration, elastic.penetration, rtol=1e-3)


def test_hertz_penetration_converges_at_second_order():
    """Elastic Hertz against the analytic penetration, 8 to 64 cells: midpoint cells with exact
    influence coefficients are second order in dx where the pressure is smooth; the square-root edge
    limits a midpoint rule to order 1.5 and, cell by cell, the edge's place in the lattice makes the
    error jump (e.g. 4.8e-4, 3e-5, 6.6e-4 at 8, 10, 12 cells). The error is therefore measured as
    the rms over four loads that move the contact edge across one cell (a ~ Fn^(1/3)); its order,
    fitted over 8, 16, 32, 64 cells, lies in [1.5, 2.5]."""
    cells = np.array([8, 16, 32, 64])
    rms = []
    for c in cells:
        errs = []
        for k in range(4):
            Fn = FN_PAPER * (1.0 + 2.0 * k / (4.0 * c)) ** 3  # the edge moves by k/4 of a cell
            a = hertz(Fn, 1.0, ESTAR0).a
            dx = 2.0 * a0_paper() / c
            scene = sr.load_scene(
                {
                    "material": {"E0": 1.0, "Einf": 1.0, "nu": 0.5},
                    "indenter": {"shape": "sphere", "R": 1.0},
                    "motion": {"kind": "sliding", "v": 0.0},
                    "load": {"Fn": Fn},
                    "grid": {"n": 2 * int(np.ceil(1.5 * a / dx)) + 1, "dx": dx},
                    "solver": {"error_estimate": False},
                    "output": {"fields": []},
                }
            )
            ds = sr.solve(scene)
            assert bool(ds.converged[0])
            errs.append(float(ds.penetration[0]) / hertz(Fn, 1.0, ESTAR0).delta - 1.0)
        rms.append(np.sqrt(np.mean(np.square(errs))))
    order = -np.polyfit(np.log(cells), np.log(rms), 1)[0]
    assert 1.5 <= order <= 2.5, (rms, order)


def test_dissipated_energy_at_small_Xi_is_that_of_steady_sliding():
    """Gamma = 0.1, Pi = 2 (Xi = 0.2): the memory (tau = 0.2/omega) is short against the stroke, so each
    phase slides quasi-steadily at its own speed and W = -closed int Ft dx_c tends to the integral of
    the steady-sliding friction, W_qs = sum over the phases of -Ft_sliding(|v|) |v| dwt/omega (the same
    trapezoidal rule). The speed changes over a memory time by Xi tan(wt): to first order the friction
    lags the speed, which cancels over a stroke (accelerating and decelerating halves); the remainder
    is O(Xi^2); the dead points, where no steady state forms, weigh O(Gamma^(3/2)) in W (the speed and
    the friction vanish together there). Bound: |W/W_qs - 1| <= Xi^2 = 0.04. A different code path
    on both sides: the Bessel-series trail against the sliding symbol 1/(1 + i q v tau)."""
    Gamma, Pi, cells = 0.1, 2.0, 24
    Xi = Pi * Gamma
    recip = sr.solve(make_scene(Xi=Xi, Gamma=Gamma, n_phases=16, cells=cells, fields=[]))
    assert bool(recip.converged.all())
    W = recip.recip.dissipated_energy()
    dwt = 2.0 * np.pi / recip.sizes["wt"]
    sliding = {}
    W_qs = 0.0
    for v in np.abs(recip.velocity.values):
        key = round(float(v), 12)
        if key == 0.0:
            continue
        if key not in sliding:
            slide = sr.solve(make_scene(tau=Xi, sliding_v=float(v), cells=cells, fields=[]))
            assert bool(slide.converged[0]) and float(slide.Ft[0]) < 0
            sliding[key] = float(slide.Ft[0])
        W_qs += -sliding[key] * v * dwt / recip.attrs["omega"]
    assert W > 0
    assert abs(W / W_qs - 1.0) <= Xi**2, (W, W_qs)


def test_three_term_spectrum_is_a_contact_solution_by_the_independent_kernel():
    """A creep spectrum of three terms, tau over two decades: the solution at three phases against the
    displacement recomputed with the independent three-term hereditary kernel (reference.trail_kernel);
    a phase that does not converge has its claim checked (at 16 cells wt = 0.3 pi is 'oscillatory')."""
    d = {
        "material": {
            "Einf": 11.0,
            "nu": 0.5,
            "creep": [{"C": 0.25, "tau": 0.05}, {"C": 0.4, "tau": 0.5}, {"C": 0.25, "tau": 5.0}],
        },
        "indenter": {"shape": "sphere", "R": 1.0},
        "motion": {"kind": "reciprocating", "xi0": 1.0, "omega": 1.0},
        "load": {"Fn": FN_PAPER},
        "phases": {"wt": [-0.45 * np.pi, 0.0, 0.3 * np.pi]},
        "grid": {"cells": 16},
        "solver": {"error_estimate": False},
    }
    scene = sr.load_scene(d)
    ds = solve_checked(scene)
    solved = [assert_solution_or_claim(ds, i, scene, scene.solver.tolerance) for i in range(3)]
    assert sum(solved) >= 2, list(ds.status.values)  # most phases are solutions to check
