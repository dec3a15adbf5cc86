"""Two fast paths of the trail set-up (issue 15, the line's cost; docs/theory.md §13.5, §6.4), each
against a slower independent formulation of the same numbers.

- ``trail.trail_support`` takes the extremes xi0 (sin wt -+ 1) in closed form when the memory spans a
  whole cycle: checked against a dense sampling of the path a(psi) = xi0 (sin wt - sin(wt - psi)).
- ``TrailLattice._deposit`` sums the hat weights with one ``numpy.bincount``: checked against two
  passes of ``numpy.add.at`` (left hats, then right), bit for bit.
"""

from __future__ import annotations

import numpy as np
import pytest

from spectralrecip.material import Material
from spectralrecip.motion import Reciprocating
from spectralrecip.trail import trail_support
from spectralrecip.trail_lattice import TrailLattice


@pytest.mark.parametrize("xi0, omega, tau", [(1.0, 1.0, 5.0), (0.37, 3.0, 0.4), (12.5, 0.2, 50.0)])
def test_support_of_a_full_cycle_is_the_path_extremes(xi0, omega, tau):
    wt = np.concatenate([np.linspace(-np.pi, 3 * np.pi, 257), [np.pi / 2, -np.pi / 2, 0.0]])
    lo, hi = trail_support(Reciprocating(xi0=xi0, omega=omega), Material(Einf=11.0, C=(0.9,), tau=(tau,)), wt)
    psi = np.linspace(0.0, 2.0 * np.pi, 20001)
    a = xi0 * (np.sin(wt)[:, None] - np.sin(wt[:, None] - psi[None, :]))
    assert np.all(lo <= a.min(axis=1)) and np.all(hi >= a.max(axis=1))
    # attained: the dense path comes within its sampling error (xi0 (dpsi)^2 / 2) of both ends
    tol = xi0 * (psi[1] ** 2)
    assert np.all(a.min(axis=1) - lo <= tol) and np.all(hi - a.max(axis=1) <= tol)


def test_support_of_a_short_memory_stays_inside_the_cycle():
    """Memory much shorter than a cycle: the sampled branch, narrower than xi0 (sin wt -+ 1)."""
    mot, mat = Reciprocating(xi0=1.0, omega=1.0), Material(Einf=11.0, C=(0.9,), tau=(0.01,))
    wt = np.linspace(-np.pi, np.pi, 33)
    lo, hi = trail_support(mot, mat, wt)
    assert np.all(hi - lo < 0.5)
    assert np.all(lo <= 0.0) and np.all(hi >= 0.0)  # the present position a = 0 is in the trail


def test_deposit_is_two_passes_of_add_at_bit_for_bit():
    rng = np.random.default_rng(7)
    lattice = TrailLattice()
    for _ in range(50):
        lattice.ns, lattice.h = int(rng.integers(8, 2000)), float(rng.uniform(1e-3, 1.0))
        lattice.centre = np.array([int(rng.integers(-50, 50))])
        n = int(rng.integers(1, 5000))
        a = (rng.uniform(1.0, lattice.ns - 2.0, n) + lattice.centre[0] - lattice.ns // 2) * lattice.h
        W = rng.standard_normal(n) * 10.0 ** rng.uniform(-6, 6, n)
        f = a / lattice.h - (lattice.centre[0] - lattice.ns // 2)
        j = np.floor(f).astype(np.int64)
        ref = np.zeros(lattice.ns)
        np.add.at(ref, j, W * (1.0 - (f - j)))
        np.add.at(ref, j + 1, W * (f - j))
        out = lattice._deposit(a, W, 0)
        assert out.shape == ref.shape and np.array_equal(out, ref)
