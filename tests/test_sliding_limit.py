"""The steady-sliding limit of a reciprocating stroke (docs/theory.md §4.4, §3.6) for a 20-term
creep spectrum spanning tau = 1e-4 .. 1e4, by the time-parametric, periodic and march methods.

At mid-stroke (wt = 0: x_c = 0, the speed at its largest, v = xi0 omega) and for Gamma -> 0 at fixed
Pi_j = v tau_j / a0, the memory sees uniform motion and the solution tends to steady sliding at v,
G = G1 / E(-q_x v) (T19). How fast: the trail offsets of the past positions are
x_c(0) - x_c(-s) = xi0 sin(omega s) = v s [1 - (omega s)^2 / 6 + ...], and with the memory weight
exp(-s/tau_j)/tau_j the mean of (omega s)^2 is 2 Xi_j^2 (Xi_j = omega tau_j = Pi_j Gamma). The speed is
extremal at mid-stroke, so there is no first-order term: each term's trail is compressed by a
relative amount of order Xi_j^2 / 3, and the memory of the stroke before the last reversal weighs
exp(-pi/Xi_j), exponentially small. Hence a difference of second order in Gamma, bounded by
Xi_max^2 / 3 times the sensitivity |d ln q / d ln Pi| of a quantity q to a stretch of the trail
(at most about 1 for mu, the penetration and the area of a standard solid). The test checks that
bound at Gamma = 0.2 and 0.1, and that halving Gamma shrinks the difference by more than the
factor 3 (second order: 4; a first-order error would give 2), so that a wrong limit cannot pass.

The speed is chosen with Pi_max = v tau_max / a0 = 2: the slowest terms (tau ~ 1e3 .. 1e4) give the
friction; the faster ones are relaxed (their compliance is in 1/E0). Every Xi_j <= Pi_max Gamma <= 0.4,
so that the march reaches the periodic state in two cycles from rest. Each method is compared with
the steady-sliding solution of its own discretisation where it has one: the march with the
steady-sliding march from rest, the time-parametric method with its sliding kernel (T19, exact
for steady sliding); the periodic method, which has no steady-sliding kind, with the latter (its
kernel K_n is the time-parametric one, §11.2). Measured (16 cells, these scenes;
``benchmarks/sliding_limit.md``): at Gamma = 0.2 / 0.1 / 0.05 mu differs by 2.0e-2 / 3.8e-3 / 9.1e-4
(time-parametric), 1.8e-2 / 3.0e-3 / 4.3e-4 (periodic), 2.0e-2 / 3.5e-3 / 4.2e-4 (march), the
penetration by 1.1e-2 / 1.7e-3 / 4.0e-4, 1.1e-2 / 2.0e-3 / 4.8e-4, 1.1e-2 / 1.9e-3 / 4.6e-4: ratios
4.2 to 8.4 per halving of Gamma. The bound Xi_max^2 / 3 is 5.3e-2 / 1.3e-2 at Gamma = 0.2 / 0.1.
"""

import numpy as np
import pytest

import spectralrecip as sr

CELLS = 16
PI_MAX = 2.0  # v tau_max / a0
TAU = np.logspace(-4, 4, 20)
GAMMAS = (0.2, 0.1)


def _scene(motion: dict, method: str) -> sr.Scene:
    d = {
        "material": {
            "kind": "prony",
            "E0": 1.0,
            "nu": 0.5,
            "relax": [{"E": 0.5, "tau": float(t)} for t in TAU],  # Einf / E0 = 11
        },
        "indenter": {"shape": "sphere", "R": 1.0},
        "motion": motion,
        "load": {"Fn": 0.014 / 0.75},  # Fn / (R^2 E0*) = 0.014, the paper's load
        "grid": {"cells": CELLS, "half_width": 1.5},
        "solver": {"method": method, "error_estimate": False},
        "output": {"fields": [], "track": False},
    }
    if motion["kind"] == "reciprocating":
        # phases uniform from -pi/2 (wt = 0 is one of them): the periodic lattice, the march's reports
        d["phases"] = {"wt": [0.0]} if method == "timeparametric" else {"n": 8}
        if method == "march":
            d["solver"]["start"] = "rest"
    return sr.scene_from_dict(d)


def _a0() -> float:
    return _scene({"kind": "sliding", "v": 1.0}, "timeparametric").a0


def _quantities(ds, wt: float = 0.0) -> np.ndarray:
    i = int(np.argmin(np.abs(ds.wt.values - wt)))
    assert abs(float(ds.wt[i]) - wt) < 1e-12 and bool(ds.converged[i]), ds.status.values
    return np.array([float(ds.mu[i]), float(ds.penetration[i]), float(ds.contact_area[i])])


@pytest.mark.parametrize("method", ["timeparametric", "periodic", "march"])
def test_mid_stroke_tends_to_steady_sliding_at_second_order_in_gamma(method):
    a0 = _a0()
    v = PI_MAX * a0 / TAU.max()
    reference = "march" if method == "march" else "timeparametric"
    steady = _quantities(sr.solve(_scene({"kind": "sliding", "v": v}, reference)))
    assert steady[0] < -0.01  # a real friction, opposing the motion: the slow terms are active
    diffs = []
    for gamma in GAMMAS:
        xi0 = a0 / gamma
        motion = {"kind": "reciprocating", "xi0": xi0, "omega": v / xi0}
        recip = _quantities(sr.solve(_scene(motion, method)))
        rel = np.abs(recip / steady - 1.0)
        bound = (PI_MAX * gamma) ** 2 / 3.0  # Xi_max^2 / 3
        assert np.all(rel <= bound), (method, gamma, rel, bound)
        diffs.append(rel[:2])  # mu and penetration (the area moves by whole cells)
    assert np.all(diffs[1] < diffs[0] / 3.0), (method, diffs)
