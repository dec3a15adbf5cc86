"""Stability on stiff and extreme cases (issue 6, part 1), on small grids: every phase is
converged and checked, or names why not; no NaN or inf; no hang. The full sweep is
benchmarks/stability_sweep.py."""

import itertools
import warnings

import numpy as np
import pytest

import spectralrecip as sr
from spectralrecip.solver import STATUSES

from .conftest import FN_PAPER

CASES = list(itertools.product((1.0, 100.0, 1e4), (1e-3, 5.0, 1e3), (0.02, 1.0)))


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
            "solver": {"tolerance": 1e-8, "error_estimate": False, "time_limit": 20.0},
            "output": {"fields": ["pressure", "displacement", "contact"]},
        }
    )


@pytest.mark.parametrize(("ratio", "Xi", "Gamma"), CASES, ids=[f"{r:g}-{x:g}-{g:g}" for r, x, g in CASES])
def test_every_phase_converges_and_is_checked_or_names_why_not(ratio, Xi, Gamma):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("ignore", sr.ValidityWarning)
        warnings.simplefilter("always", sr.ConvergenceWarning)
        ds = sr.solve(_scene(ratio, Xi, Gamma))
    warned = any(issubclass(w.category, sr.ConvergenceWarning) for w in caught)
    assert warned == (not ds.recip.all_converged())  # failed phases are named, and only then
    for name in ds.data_vars:
        if np.issubdtype(ds[name].dtype, np.number):
            assert np.isfinite(ds[name].values).all(), name
    if ratio == 1.0:  # elastic: a symmetric positive definite problem, always solvable
        assert bool(ds.converged.all())
    for i in range(ds.sizes["wt"]):
        status = str(ds.status.values[i])
        assert status in STATUSES
        if bool(ds.converged[i]):
            assert status == "converged"
            assert float(ds.load_error[i]) < 1e-6
            assert float(ds.min_gap[i]) > -1e-7
            assert float(ds.min_pressure[i]) >= -1e-7 * float(ds.pressure[i].max())
            assert float(ds.complementarity[i]) < 1e-5
        else:
            assert status != "converged" and str(ds.solver_message.values[i])
