"""Invariants on random valid scenes (issue 6, part 4), small grids, property-based (hypothesis).

No example is discarded: a phase converges and is then a contact solution by an independent check
(``conftest.assert_contact_solution``: the load and the displacement recomputed from the returned
pressure with an independent kernel), or it reports why not, and that claim is checked
independently (``conftest.assert_failure_claim``)."""

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import spectralrecip as sr

from .conftest import FN_PAPER, assert_contact_solution, assert_solution_or_claim, solve_checked

# derandomized: the same examples on every run (CI must not be flaky); raise max_examples locally to explore
SETTINGS = settings(
    max_examples=6, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
ratio = st.floats(1.0, 100.0)
Xi = st.floats(-2.0, 2.0).map(lambda e: 10.0**e)
Gamma = st.floats(0.05, 0.5)
phase = st.floats(-np.pi, np.pi)
TOLERANCE = 1e-10


def _solve(ratio, Xi, Gamma, wt, Fn=FN_PAPER, cells=8, motion=None):
    a0 = sr.hertz(Fn, 1.0, 1.0 / 0.75).a
    scene = sr.load_scene(
        {
            "material": {"E0": 1.0, "Einf": ratio, "tau": Xi, "nu": 0.5},
            "indenter": {"shape": "sphere", "R": 1.0},
            "motion": motion or {"kind": "reciprocating", "xi0": a0 / Gamma, "omega": 1.0},
            "load": {"Fn": Fn},
            **({} if motion else {"phases": {"wt": [float(w) for w in np.atleast_1d(wt)]}}),
            "grid": {"cells": cells, "half_width": 1.5},
            # the creep form: the residual bound of assert_contact_solution is that of a scheme consistent
            # with the independent kernel at second order; the relaxation form ("auto" takes it where the
            # creep form is under_resolved) trades that for monotonicity, first order in the layer
            # (docs/theory.md §7.7), and exceeds the bound at 8 cells (1.9x at Einf/E0 = 4, Xi = 0.1)
            "solver": {
                "tolerance": TOLERANCE,
                "error_estimate": False,
                "mirror": False,
                "memory_form": "creep",
            },
            "output": {"fields": ["pressure"]},
        }
    )
    return scene, solve_checked(scene)


def _solution_or_its_claim(scene, ds, i):
    return assert_solution_or_claim(ds, i, scene, TOLERANCE)


@SETTINGS
@given(ratio, Xi, Gamma, phase)
def test_a_phase_is_a_solution_or_says_why_not(r, xi, g, wt):
    scene, ds = _solve(r, xi, g, wt)
    _solution_or_its_claim(scene, ds, 0)


@SETTINGS
@given(ratio, Xi, Gamma, phase)
def test_mirror_symmetry_half_a_cycle_later(r, xi, g, wt):
    """G(q_x, wt + pi) = G(-q_x, wt): the same problem mirrored, with the same outcome."""
    scene, ds = _solve(r, xi, g, [wt, wt + np.pi])
    assert ds.status.values[0] == ds.status.values[1]
    if not (_solution_or_its_claim(scene, ds, 0) & _solution_or_its_claim(scene, ds, 1)):
        return  # both failed, and both failures were checked
    p, q = ds.pressure.values
    assert np.abs(p - q[::-1]).max() < 1e-6 * p.max()
    assert abs(float(ds.mu[0]) + float(ds.mu[1])) < 1e-6 * max(abs(float(ds.mu[0])), 1e-3)


@SETTINGS
@given(Xi, Gamma, phase)
def test_einf_near_e0_is_the_elastic_contact(xi, g, wt):
    """Einf = E0 (1 + 1e-6): the viscoelastic kernel path (Bessel series, trail) gives the static
    elastic contact to ~1e-6, at every phase, speed and relaxation time."""
    scene, moving = _solve(1.0 + 1e-6, xi, g, wt)
    _, static = _solve(1.0, 1.0, 0.1, 0.0, motion={"kind": "sliding", "v": 0.0})
    assert moving.attrs["harmonics_evaluated"] > 0  # not the elastic shortcut
    assert bool(moving.converged[0]) and bool(static.converged[0])  # positive definite: a solution exists
    p, q = moving.pressure.values[0], static.pressure.values[0]
    assert np.abs(p - q).max() < 1e-5 * q.max()
    assert abs(float(moving.mu[0])) < 1e-6
    assert_contact_solution(moving, 0, scene, TOLERANCE)


@SETTINGS
@given(ratio, Xi, Gamma, phase, st.floats(1.2, 3.0))
def test_penetration_increases_with_load(r, xi, g, wt, factor):
    scene_lo, lo = _solve(r, xi, g, wt)
    # the same motion (xi0) under a larger load
    a0 = sr.hertz(FN_PAPER, 1.0, 1.0 / 0.75).a
    scene_hi, hi = _solve(
        r, xi, g * factor ** (1.0 / 3.0), wt, Fn=FN_PAPER * factor, cells=8 * factor ** (1.0 / 3.0)
    )
    assert abs(hi.attrs["xi0"] - lo.attrs["xi0"]) < 1e-12 * a0 / g  # the same stroke
    assert abs(hi.attrs["dx"] - lo.attrs["dx"]) < 1e-12 * hi.attrs["dx"]  # the same lattice
    if not (_solution_or_its_claim(scene_lo, lo, 0) & _solution_or_its_claim(scene_hi, hi, 0)):
        return  # a failure, checked: no pair of solutions to compare
    assert float(hi.penetration[0]) > float(lo.penetration[0])
    # the contact set cannot shrink; the area's edges are located inside the cells (docs/theory.md
    # §6.8), so it cannot shrink by more than the uncertainty of its unlocated edges (T105)
    assert (hi.pressure.values[0] > 0).sum() >= (lo.pressure.values[0] > 0).sum()
    slack = float(hi.contact_area_edge_error[0] + lo.contact_area_edge_error[0])
    assert float(hi.contact_area[0]) >= float(lo.contact_area[0]) - slack
