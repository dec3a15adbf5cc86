"""Shared scene builders: the paper's case, rescaled as the tests need."""

from __future__ import annotations

import numpy as np
import pytest

import spectralrecip as sr

NU = 0.5
ESTAR0 = 1.0 / (1.0 - NU**2)  # E0 = 1
FN_PAPER = 0.014 * ESTAR0  # Fn / (R^2 E0*) = 0.014 with R = 1


def a0_paper() -> float:
    return float(np.cbrt(3.0 * FN_PAPER / (4.0 * ESTAR0)))


def make_scene(
    *,
    Einf: float = 11.0,
    Xi: float = 5.0,
    Gamma: float | None = None,
    xi0: float = 1.0,
    wt=None,
    n_phases: int | None = None,
    cells: float = 32,
    half_width: float = 1.5,
    sliding_v: float | None = None,
    tau: float | None = None,
    track: bool = False,
    fields=("pressure", "displacement", "contact"),
    mirror: bool = True,
) -> sr.Scene:
    """The paper's case (E0 = 1, R = 1, omega = 1) with the given changes."""
    if Gamma is not None:
        xi0 = a0_paper() / Gamma
    material = {"E0": 1.0, "Einf": Einf, "tau": Xi if tau is None else tau, "nu": NU}
    if sliding_v is not None:
        motion = {"kind": "sliding", "v": sliding_v}
    else:
        motion = {"kind": "reciprocating", "xi0": xi0, "omega": 1.0}
    d = {
        "material": material,
        "indenter": {"shape": "sphere", "R": 1.0},
        "motion": motion,
        "load": {"Fn": FN_PAPER},
        "grid": {"cells": cells, "half_width": half_width},
        "output": {"fields": list(fields), "track": track},
        "solver": {"mirror": mirror},
    }
    if sliding_v is None:
        if wt is not None:
            d["phases"] = {"wt": [float(w) for w in np.atleast_1d(wt)]}
        else:
            d["phases"] = {"n": n_phases or 64}
    return sr.load_scene(d)


@pytest.fixture(scope="session")
def paper_cycle():
    """The paper's case over a full cycle (64 phases, every one solved) at 32 cells, once per session."""
    return sr.solve(make_scene(n_phases=64, mirror=False))
