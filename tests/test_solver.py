"""The contact solver: its checks are honest on failure; an independent residual check."""

from dataclasses import replace

import numpy as np
import pytest

import spectralrecip as sr
from spectralrecip import greens
from spectralrecip.contact_operator import BoxConvolvers
from spectralrecip.convolution import Convolver
from spectralrecip.reference import hereditary_kernel
from spectralrecip.solver import solve_phase

from .conftest import FN_PAPER, make_scene


def _elastic_problem(n=25, dx=0.05):
    x = (np.arange(n) - n // 2) * dx
    X, Y = np.meshgrid(x, x, indexing="ij")
    K = greens.love_influence(
        *np.meshgrid(np.arange(-n + 1, n) * dx, np.arange(-n + 1, n) * dx, indexing="ij"), dx, dx, 0.5
    )
    conv = Convolver((n, n), backend="numpy")
    conv.set_kernel(K / 1.0)
    return conv, (X**2 + Y**2) / 2.0


def test_failed_solve_reports_the_violation():
    """A stopped iteration must not hide penetrating cells in its diagnostics (review finding)."""
    conv, h = _elastic_problem()
    Fn = 0.02
    a = (3 * Fn / (4 / 0.75)) ** (1 / 3)
    tiny = np.zeros(h.shape)
    tiny[12, 12] = 1.0
    sol = solve_phase(
        conv, h, Fn, 0.05**2, Fn / (np.pi * a**2), a**2, max_iterations=1, p_init=tiny, delta_init=0.1
    )
    assert not sol.converged
    assert sol.min_gap < -1e-3  # the penetrating cells are seen
    assert sol.complementarity >= 0


def test_solution_satisfies_an_independent_kernel():
    """Re-check a viscoelastic solution with the real-space hereditary kernel (numpy FFT backend)."""
    scene = make_scene(wt=[-0.4 * np.pi], cells=16, half_width=1.3)
    ds = sr.solve(scene)
    assert bool(ds.converged[0])
    n, dx = ds.attrs["n"], ds.attrs["dx"]
    idx = np.arange(-n + 1, n)
    mat = scene.material
    K = hereditary_kernel(
        idx, np.arange(n), dx, 0.5, mat.Einf, mat.C[0], 1.0, 5.0, float(ds.wt[0]), panels=1500
    )
    conv = Convolver((n, n), backend="numpy")
    conv.set_kernel(np.concatenate([K[:, :0:-1], K], axis=1))
    p = ds.pressure.values[0]
    # the height averaged over each cell along x, as the displacement (docs/theory.md §6.6): + dx^2/24
    x2 = ds.x.values[:, None] ** 2 + ds.y.values[None, :] ** 2 + dx**2 / 12
    gap = x2 / 2.0 - float(ds.penetration[0]) + conv(p)
    scale = ds.attrs["a0"] ** 2
    # measured: |gap| <= 7e-5 a0^2/R in contact (the penetration is 0.56 a0^2/R)
    assert np.abs(gap[p > 0]).max() < 5e-4 * scale
    assert gap[p <= 0].min() > -1e-4 * scale


def _hertz_solve(n, **kw):
    """Elastic Hertz on n x n cells (contact diameter about half the width), with solver options."""
    dx = 4.0 * 0.2 / n
    conv, h = _elastic_problem(n, dx)
    Fn = 0.02
    a = (3 * Fn / (4 / 0.75)) ** (1 / 3)
    return solve_phase(conv, h, Fn, dx * dx, Fn / (np.pi * a**2), a**2, tolerance=1e-11, **kw)


def test_projected_cg_equals_gmres_on_the_elastic_operator():
    """Projected CG (symmetric operators) and GMRES solve the same bordered system on a large set."""
    a = _hertz_solve(61)
    b = _hertz_solve(61, symmetric=True)
    assert a.converged and b.converged
    assert int(a.contact.sum()) > 900  # a large set (no dense block is given: no LU either way)
    scale = a.pressure.max()
    assert np.abs(a.pressure - b.pressure).max() < 1e-8 * scale
    assert abs(a.penetration - b.penetration) < 1e-9 * a.penetration
    assert b.linear_iterations < a.linear_iterations * 1.5  # one product per iteration, no more


def test_products_on_the_contact_box_change_nothing():
    """Restricting the products to the contact set's bounding box gives the full-grid solution."""
    n = 61
    dx = 4.0 * 0.2 / n
    conv, _ = _elastic_problem(n, dx)
    K = greens.love_influence(
        *np.meshgrid(np.arange(-n + 1, n) * dx, np.arange(-n + 1, n) * dx, indexing="ij"), dx, dx, 0.5
    )
    boxes = BoxConvolvers(n, "numpy", None)
    boxes.set_kernel(K)
    shapes = []

    def restrict(shape):
        shapes.append(shape)
        return boxes(shape)

    full = _hertz_solve(n, symmetric=True)
    local = _hertz_solve(n, symmetric=True, restrict=restrict)
    assert shapes and max(s[0] for s in shapes) < n  # the box was used
    assert np.abs(full.pressure - local.pressure).max() < 1e-10 * full.pressure.max()
    # the box convolution itself, at an odd box size (rounded up inside), against the full grid
    rng = np.random.default_rng(1)
    p = np.zeros((n, n))
    p[10:31, 5:28] = rng.random((21, 23))
    assert np.allclose(boxes((21, 23))(p[10:31, 5:28]), conv(p)[10:31, 5:28], rtol=0, atol=1e-13)


def _stiff_scene(**solver):
    import tomllib

    d = tomllib.loads(make_scene(Einf=1000.0, wt=[-0.375 * np.pi, 0.0], cells=16, fields=["contact"]).text)
    d["solver"].update(error_estimate=False, **solver)
    return sr.scene_from_dict(d)


def test_phase_without_solution_stops_with_a_named_status():
    """Einf/E0 = 1000 just after a reversal: no solution of the time-parametric problem
    (docs/theory.md §7.3); the solver says so quickly instead of exhausting its caps."""
    with pytest.warns(sr.ConvergenceWarning, match="indefinite"):
        ds = sr.solve(_stiff_scene())
    assert not bool(ds.converged[0]) and bool(ds.converged[1])
    assert ds.status.values[0] == "indefinite" and ds.status.values[1] == "converged"
    assert "not positive definite" in str(ds.solver_message.values[0]) and "march" in str(
        ds.solver_message.values[0]
    )
    assert int(ds.iterations[0]) < 100  # stopped before the iteration cap (measured: 16)
    assert np.isfinite(ds.mu.values).all() and np.isfinite(ds.penetration.values).all()
    # the returned field visibly violates the contact conditions (it is not a solution)
    assert float(ds.min_gap[0]) < -1e-7 or float(ds.min_pressure[0]) < -1e-7 * float(ds.pressure[0].max())


def test_the_march_solves_the_stiff_cases_the_time_parametric_method_cannot():
    """docs/theory.md §7.3: each step of the exact march is an SPD elastic problem, Einf/E0 = 1e3 and 1e4."""
    import tomllib

    for Einf in (1e3, 1e4):
        d = tomllib.loads(make_scene(Einf=Einf, n_phases=8, cells=12, fields=[]).text)
        d["solver"].update(method="march", error_estimate=False)
        ds = sr.solve(sr.scene_from_dict(d))
        assert bool(ds.converged.all()) and set(ds.status.values) == {"converged"}
        assert float(np.abs(ds.mu).max()) < 0.1  # a physical friction (the failed phases give ~10..100)


def test_time_limit_stops_a_phase():
    with pytest.warns(sr.ConvergenceWarning, match="time_limit"):
        ds = sr.solve(_stiff_scene(time_limit=1e-6))
    assert ds.status.values[0] == "time_limit" and not bool(ds.converged[0])
    assert "time limit" in str(ds.solver_message.values[0])


def test_cg_out_of_iterations_is_not_called_indefinite():
    """Review finding: CG stopping at its iteration cap on an SPD operator is a failed linear solve."""
    sol = _hertz_solve(61, symmetric=True, max_linear=3)
    assert not sol.converged and sol.status == "linear_solve_failed"


def test_inexact_active_set_search_gives_the_exact_answer():
    """Loose GMRES while the set moves, then the full tolerance: the same solution as exact solves."""
    scene = make_scene(wt=[-0.45 * np.pi, 0.0], cells=20, fields=["pressure"])
    gmres = replace(scene.solver, dense_first=0)  # GMRES on every set
    loose = sr.solve(replace(scene, solver=gmres))
    exact = sr.solve(replace(scene, solver=replace(gmres, inexact_tolerance=0.0)))
    assert bool(loose.converged.all()) and bool(exact.converged.all())
    assert int(loose.linear_iterations.sum()) < int(exact.linear_iterations.sum())
    scale = float(exact.pressure.max())
    assert float(np.abs(loose.pressure - exact.pressure).max()) < 1e-7 * scale
    np.testing.assert_allclose(loose.penetration, exact.penetration, rtol=1e-8)


def test_stagnating_phase_with_a_positive_definite_operator_is_solved():
    """Einf/E0 = 1000, Xi = 0.1, Gamma = 0.02, mid-stroke: from the Hertz-like start the active-set
    iteration stagnates although the operator on the set is positive definite (a unique solution);
    Fischer-Burmeister Newton finds it. The same solution is reached by the active-set iteration
    alone from the nested start (another route), and it is a clean contact: the FB pressures of the
    order of the tolerance outside it are not reported as contact cells (they used to scatter
    holes around the front, which the stripe check then flagged)."""
    a0 = sr.hertz(8 * FN_PAPER, 1.0, 1.0 / 0.75).a
    a_ref = sr.hertz(FN_PAPER, 1.0, 1.0 / 0.75).a
    runs = {}
    for start in ("hertz", "nested"):
        scene = sr.load_scene(
            {
                "material": {"E0": 1.0, "Einf": 1000.0, "tau": 0.1, "nu": 0.5},
                "indenter": {"shape": "sphere", "R": 1.0},
                "motion": {"kind": "reciprocating", "xi0": a0 / 0.02, "omega": 1.0},
                "load": {"Fn": 8 * FN_PAPER},
                "phases": {"wt": [0.0]},
                "grid": {"n": 33, "dx": a_ref / 4},
                "solver": {"tolerance": 1e-8, "error_estimate": False, "initial": start},
                "output": {"fields": ["pressure"]},
            }
        )
        runs[start] = sr.solve(scene)
        assert runs[start].status.values[0] == "converged", runs[start].solver_message.values[0]
    ds = runs["hertz"]
    assert "Fischer-Burmeister" in str(ds.solver_message.values[0])
    assert "Fischer-Burmeister" not in str(runs["nested"].solver_message.values[0])
    p = ds.pressure.values[0]
    scale = float(p.max())
    assert float(np.abs(runs["nested"].pressure.values[0] - p).max()) < 1e-9 * scale
    np.testing.assert_array_equal(p > 0, runs["nested"].pressure.values[0] > 0)
    assert p.min() >= 0 and abs(p.sum() * ds.attrs["dx"] ** 2 / (8 * FN_PAPER) - 1) < 1e-8
    assert float(ds.min_gap[0]) > -1e-7 and float(ds.complementarity[0]) < 1e-5
