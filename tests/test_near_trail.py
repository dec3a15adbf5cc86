"""The near trail taken a block of phases at a time (``trail.near_trails``, ``trail.PhasePieces``).

A block gives each phase the pieces it gets alone, bit for bit (so the kernels do not depend on how
the phases are grouped), and the pieces are a quadrature of the trail measure: the whole trail of a
phase carries the creep weight sum_j C_j (the memory kernel (1/Xi)/(1 - exp(-2 pi/Xi)) exp(-psi/Xi)
integrates to 1 over a period), at the places a(psi) = xi0 (sin wt - sin(wt - psi)) of the path.
"""

from __future__ import annotations

import numpy as np
import pytest

from spectralrecip.material import Material
from spectralrecip.motion import Reciprocating, Sliding
from spectralrecip.trail import PhasePieces, near_trail, near_trails

PAPER = Material(Einf=11.0, C=(1.0 - 1.0 / 11.0,), tau=(5.0,), nu=0.5)
FOUR = Material(Einf=11.0, C=(0.3, 0.3, 0.2, 0.1), tau=(0.05, 0.7, 5.0, 40.0), nu=0.5)
WT = np.concatenate(
    [np.linspace(-np.pi / 2, 3 * np.pi / 2, 24, endpoint=False), [np.pi / 2, -np.pi / 2, 0.0]]
)


def _same(a, b):
    assert len(a) == len(b)
    for (a1, w1, c1), (a0, w0, c0) in zip(a, b, strict=True):
        assert np.array_equal(a1, a0) and np.array_equal(w1, w0) and c1 == c0


@pytest.mark.parametrize("material", [PAPER, FOUR])
@pytest.mark.parametrize(("xi0", "dx"), [(1.0, 0.0137), (0.3, 0.05)])
def test_a_block_gives_each_phase_its_own_pieces(material, xi0, dx):
    mot, h = Reciprocating(xi0=xi0, omega=1.0), dx / 4
    for reach, extent in ((8 * dx, 48 * dx), (2 * xi0 + h, 2 * xi0 + h), (8 * dx, 5 * dx)):
        block = near_trails(mot, material, WT, h, reach, extent)
        lazy = PhasePieces(mot, material, WT, h, reach, extent, chunk=5)
        for i, w in enumerate(WT):
            alone = near_trail(mot, material, w, h, reach, extent)
            _same(block[i], alone)
            _same(lazy(i), alone)


def test_sliding_pieces_phase_by_phase():
    mot = Sliding(v=0.3)
    _same(
        near_trails(mot, PAPER, np.array([0.0]), 0.01, 0.08, 0.5)[0],
        near_trail(mot, PAPER, 0.0, 0.01, 0.08, 0.5),
    )


@pytest.mark.parametrize("material", [PAPER, FOUR])
def test_the_whole_trail_carries_the_creep_weight_on_the_path(material):
    xi0, h = 1.0, 0.0137 / 4
    mot = Reciprocating(xi0=xi0, omega=1.0)
    whole = 2 * xi0 + h
    for i, pieces in enumerate(near_trails(mot, material, WT, h, whole, whole)):
        a = np.concatenate([p[0] for p in pieces])
        W = np.concatenate([p[1] for p in pieces])
        assert np.sum(W) == pytest.approx(sum(material.C), rel=1e-12)
        assert np.all(np.abs(a - xi0 * np.sin(WT[i])) <= xi0 * (1 + 1e-12))  # on the stroke
