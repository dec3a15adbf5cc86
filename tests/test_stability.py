"""Stability on stiff and extreme cases (issue 6, part 1), on small grids: no NaN or inf, no hang;
every phase where a solution must exist converges, and is a solution by an independent check; a phase
that does not converge is what its status claims. The full sweep is benchmarks/stability_sweep.py."""

import itertools
import warnings

import numpy as np
import pytest

import spectralrecip as sr
from spectralrecip.solver import STATUSES

from .conftest import FN_PAPER, assert_contact_solution, assert_indefinite_claim, symbol_minimum

CASES = list(itertools.product((1.0, 100.0, 1e4), (1e-3, 5.0, 1e3), (0.02, 1.0)))
TOLERANCE = 1e-8


def _scene(ratio, Xi, Gamma):
    a0 = sr.hertz(FN_PAPER, 1.0, 1.0 / 0.75).a
    return sr.load_scene(
        {
            "material": {"E0": 1.0, "Einf": ratio, "tau": Xi, "nu": 0.5},
            "indenter": {"shape": "sphere", "R": 1.0},
            "motion": {"kind": "reciprocating", "xi0": a0 / Gamma, "omega": 1.0},
            "load": {"Fn": FN_PAPER},
            "phases": {"n": 4},
            "grid": {"cells": 8, "half_width": 1.5},
            "solver": {"tolerance": TOLERANCE, "error_estimate": False, "time_limit": 20.0},
            "output": {"fields": ["pressure", "displacement", "contact"]},
        }
    )


@pytest.mark.parametrize(("ratio", "Xi", "Gamma"), CASES, ids=[f"{r:g}-{x:g}-{g:g}" for r, x, g in CASES])
def test_phases_converge_where_a_solution_exists_and_failures_are_what_they_claim(ratio, Xi, Gamma):
    """Where the compliance symbol's real part is positive at every wavenumber (elastic, or a memory much
    shorter than a cell's transit, Xi = 1e-3), the operator is positive definite (docs/theory.md §6.6:
    the x-averaged kernel's symmetric part is bounded below by the symbol's), so each phase is a linear
    complementarity problem with a P-matrix: for every penetration a unique pressure, continuous in the
    penetration, 0 for a small one and unbounded for a large one, so that the load is met: a solution
    exists and must be found. Otherwise (Re g < 0 in bands: Xi >= 5) a phase converges, checked
    independently, or is 'indefinite', which is checked independently too."""
    scene = _scene(ratio, Xi, Gamma)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("ignore", sr.ValidityWarning)
        warnings.simplefilter("always", sr.ConvergenceWarning)
        ds = sr.solve(scene)
    warned = any(issubclass(w.category, sr.ConvergenceWarning) for w in caught)
    assert warned == (not ds.recip.all_converged())  # failed phases are named, and only then
    for name in ds.data_vars:
        if np.issubdtype(ds[name].dtype, np.number):
            assert np.isfinite(ds[name].values).all(), name
    dx = float(ds.attrs["dx"])
    symbol = {}  # g(z, wt + pi) = g(-z, wt): one minimum per wt mod pi
    for i in range(ds.sizes["wt"]):
        status = str(ds.status.values[i])
        assert status in STATUSES
        if ratio != 1.0:
            key = round(float(np.mod(ds.wt[i], np.pi)), 9)
            if key not in symbol:
                symbol[key] = symbol_minimum(scene, float(ds.wt[i]), dx)
        must_converge = ratio == 1.0 or symbol[key] > 0.0
        if must_converge:
            assert bool(ds.converged[i]), (float(ds.wt[i]), status, str(ds.solver_message.values[i]))
        if bool(ds.converged[i]):
            assert status == "converged"
            assert_contact_solution(ds, i, scene, TOLERANCE)
        else:
            assert_indefinite_claim(ds, i, scene)
