"""Just after a reversal the time-parametric field echoes its own frozen shape (docs/theory.md §7.8).

The constant-shape assumption puts the current pressure field at every past position, and the
indenter dwelt longest at the last dead point, a_t behind it: the field meets a copy of itself
shifted by a_t and ripples along x with a wavelength set by a_t, not by the grid. The exact
periodic method, whose past is its own past, has no such ripple. (The phase flagged
``under_resolved`` just after the reversal, Gamma = 0.5 at 32 cells, wt = -0.40625 pi, alternates at
the front for another, unidentified reason: ``benchmarks/reversal_echo.md``, part 2.)
"""

from __future__ import annotations

import numpy as np
import pytest

import spectralrecip as sr
from spectralrecip.motion import Reciprocating
from spectralrecip.reference import hertz

NU, FN = 0.5, 0.014 / (1.0 - 0.5**2)
A0 = hertz(FN, 1.0, 1.0 / (1.0 - NU**2)).a
#: phases after the reversal at -pi/2 on the 64-phase grid: a_t = 1.4, 2.4, 3.8, 5.4 cells at 32 cells
AFTER = np.pi * np.array([-0.40625, -0.375, -0.34375, -0.3125])


def _scene(method: str, phases: dict) -> sr.Scene:
    return sr.load_scene(
        {
            "material": {"E0": 1.0, "Einf": 11.0, "tau": 5.0, "nu": NU},
            "indenter": {"shape": "sphere", "R": 1.0},
            "motion": {"kind": "reciprocating", "xi0": A0 / 0.5, "omega": 1.0},
            "load": {"Fn": FN},
            "phases": phases,
            "grid": {"cells": 32, "half_width": 1.5},
            "solver": {"error_estimate": False, "method": method},
            "output": {"fields": ["pressure"]},
        }
    )


def _profile(p: np.ndarray) -> np.ndarray:
    line = p[:, p.shape[1] // 2]  # along x through the centre row in y
    inside = np.flatnonzero(line > 0)
    return line[inside[0] : inside[-1] + 1]


def _tv_excess(prof: np.ndarray) -> float:
    """Total variation over 2 max p, minus 1: 0 for a profile with a single peak."""
    return float(np.abs(np.diff(np.concatenate([[0.0], prof, [0.0]]))).sum() / (2.0 * prof.max()) - 1.0)


def _peak_spacing(prof: np.ndarray) -> float:
    peaks = np.flatnonzero((prof[1:-1] > prof[:-2]) & (prof[1:-1] >= prof[2:])) + 1
    return float(np.diff(peaks).mean())


def test_turning_distance_is_the_distance_back_to_the_last_dead_point():
    """a_t against a direct search of the past positions for the last sign change of the velocity."""
    mot = Reciprocating(xi0=2.0, omega=1.0)
    for wt in np.linspace(-3.0, 7.0, 41):
        past = np.linspace(wt - 2.0 * np.pi, wt, 200001)
        v = mot.velocity(past)
        dead = past[np.flatnonzero(np.sign(v[1:]) != np.sign(v[:-1]))[-1]]
        assert float(mot.turning_distance(wt)) == pytest.approx(abs(mot.xc(wt) - mot.xc(dead)), abs=1e-4)
    assert float(mot.turning_distance(-np.pi / 2)) == 0.0


@pytest.fixture(scope="module")
def fields():
    with pytest.warns(sr.ConvergenceWarning, match="under_resolved: 1"):
        tp = sr.solve(_scene("timeparametric", {"wt": [float(w) for w in AFTER]}))
    periodic = sr.solve(_scene("periodic", {"n": 64}))
    idx = [int(np.argmin(np.abs(periodic.wt.values - w))) for w in AFTER]
    return tp, periodic.isel(wt=idx)


def test_the_echo_is_the_time_parametric_models_and_scales_with_a_t(fields):
    """At the resolved phases (a_t = 2.4 ... 5.4 cells) the time-parametric profile ripples (TV
    excess above 0.5) with a peak spacing proportional to a_t (the ratio varies by less than 20 %
    while a_t grows 2.2-fold, and the spacing in cells grows with it); the exact periodic method's
    profile at the same phases, on the same grid, has one peak."""
    tp, periodic = fields
    dx = float(tp.attrs["dx"])
    mot = Reciprocating(xi0=A0 / 0.5, omega=1.0)
    ratios, spacings = [], []
    for k in range(1, AFTER.size):
        assert str(tp.status.values[k]) == "converged" and str(periodic.status.values[k]) == "converged"
        prof = _profile(tp.pressure.values[k])
        assert _tv_excess(prof) > 0.5
        assert _tv_excess(_profile(periodic.pressure.values[k])) < 0.05
        a_t = float(mot.turning_distance(AFTER[k])) / dx
        spacings.append(_peak_spacing(prof))
        ratios.append(spacings[-1] / a_t)
    assert max(ratios) / min(ratios) < 1.2
    assert spacings[-1] > spacings[0]


def test_a_flagged_phase_just_after_a_reversal_points_to_the_exact_method(fields):
    """At a_t = 1.4 cells the time-parametric phase alternates on a positive definite operator:
    ``under_resolved``, its message says it is just after a reversal and names the exact method; and
    the exact periodic method's phase there is converged, with no alternation (the claim the message
    makes)."""
    tp, periodic = fields
    assert str(tp.status.values[0]) == "under_resolved"
    message = str(tp.solver_message.values[0])
    assert "a_t = 1.38 cells" in message and "just after a reversal" in message and "periodic" in message
    assert str(periodic.status.values[0]) == "converged"
    assert float(periodic.odd_even.values[0]) < 0.01
