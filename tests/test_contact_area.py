"""The contact area with its edges inside the cells (docs/theory.md §6.8, (T103)-(T104)): against
analytic areas, lattice-offset invariance, its fallbacks to the count, and between two lattices."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import spectralrecip as sr
from spectralrecip.contact_area import EDGE_LAYER_CELLS, contact_area, square_root_edge
from spectralrecip.material import Material
from spectralrecip.reference import hertz

from .conftest import ESTAR0, FN_PAPER, make_scene, solve_checked


def _area(*args, **kw) -> float:
    return contact_area(*args, **kw)[0]


def _uncertainty(p, c, dx=1.0, dy=1.0, **kw) -> float:
    """The edges' uncertainty in cells."""
    return contact_area(p, c, dx, dy, **kw)[1] / (dx * (dy if dy is not None else 1.0))


def _hertz_field(n: int, dx: float, a: float, shift: tuple[float, float] = (0.0, 0.0)):
    """p = sqrt(a^2 - r^2) sampled at the centres of an n x n lattice, centre offset by ``shift`` cells."""
    x = (np.arange(n) - n // 2 + shift[0]) * dx
    y = (np.arange(n) - n // 2 + shift[1]) * dx
    r2 = x[:, None] ** 2 + y[None, :] ** 2
    p = np.sqrt(np.clip(a**2 - r2, 0.0, None))
    return p, p > 0


def test_square_root_field_gives_the_disc_area_at_any_lattice_offset():
    """A sampled square-root pressure over a disc, at five lattice offsets: (T104) is closer to pi a^2
    than the count at every resolution, and converges faster than first order (the count's): along a
    row p^2 = c - x^2 is not linear, so (T103) is off by d (d + dx) / (x_0 + x_b) <= dx^2 / a per row
    end there: second order."""
    a = 1.0
    exact = np.pi * a**2
    worst = {}
    for cells in (16, 32, 64):
        dx = 2.0 / cells
        sub, count = [], []
        for shift in [(0.0, 0.0), (0.25, 0.0), (0.5, 0.5), (0.13, 0.37), (0.71, 0.29)]:
            p, c = _hertz_field(cells + 9, dx, a, shift)
            sub.append(abs(_area(p, c, dx, dx) / exact - 1))
            count.append(abs(c.sum() * dx * dx / exact - 1))
        assert max(sub) < max(count), (cells, sub, count)
        worst[cells] = max(sub)
    assert worst[64] < worst[16] / 4**1.5, worst


def test_square_root_row_gives_the_width():
    """A line contact's row p = sqrt(b^2 - x^2): the width 2b within the bound of (T103) on sampled
    values, d (d + dx) / (x_0 + x_b) <= dx^2 / b per end, at every offset."""
    b, dx = 1.0, 2.0 / 32
    for shift in (0.0, 0.2, 0.5, 0.77):
        x = (np.arange(50) - 25 + shift) * dx
        p = np.sqrt(np.clip(b**2 - x**2, 0.0, None))
        assert abs(_area(p, p > 0, dx) - 2 * b) <= 2 * dx**2 / b


def test_no_direction_is_favoured():
    """(T104) averages rows and columns: the transposed field has the same area, at an offset where the
    rows alone and the columns alone differ."""
    p, c = _hertz_field(41, 2.0 / 32, 1.0, (0.25, 0.0))
    assert _area(p.T, c.T, 1.0, 1.0) == pytest.approx(_area(p, c, 1.0, 1.0), rel=1e-13)


def test_an_edge_past_the_neighbour_is_known_only_to_its_cell():
    """(T105): an extrapolated edge past the neighbour's centre (p^2 not falling like a root: a step) is
    clipped there and counted as unlocated; a root edge inside its cell is not."""
    dx = 1.0
    step = np.array([0.0, 1.0, 1.0, 0.99, 0.0])  # p0^2 / (p1^2 - p0^2) = 49 cells: clipped
    width, err = contact_area(step, step > 0, dx)
    assert err == pytest.approx(0.5 + 0.5)  # both ends: the left one has p rising to the edge
    root = np.sqrt(np.clip(1.0 - ((np.arange(9) - 4 + 0.3) * 0.25) ** 2, 0.0, None))
    assert contact_area(root, root > 0, 0.25)[1] == 0.0


def test_periodic_lattice_wraps_the_edges():
    """A patch cut by the lattice's border has the area of the same patch inside it, with ``periodic``;
    without it the border rows' edges are not located."""
    a, dx, n = 0.3, 0.05, 40
    p, c = _hertz_field(n, dx, a, (0.3, 0.1))
    rolled_p, rolled_c = np.roll(p, n // 2, axis=0), np.roll(c, n // 2, axis=0)
    inside = _area(p, c, dx, dx)
    assert _area(rolled_p, rolled_c, dx, dx, periodic=True) == pytest.approx(inside, rel=1e-12)
    assert _uncertainty(rolled_p, rolled_c, periodic=True) == pytest.approx(_uncertainty(p, c), rel=1e-12)
    assert _uncertainty(rolled_p, rolled_c) > _uncertainty(p, c)


def test_fallbacks_are_the_count_and_are_counted_as_unlocated():
    """A one-cell patch, a pressure rising to the edge (a flat punch) and ``locate`` False: the count,
    and half a cell per unlocated row end in the uncertainty (a quarter in 2D)."""
    dx = 0.1
    one = np.zeros((7, 7))
    one[3, 3] = 1.0
    assert _area(one, one > 0, dx, dx) == pytest.approx(dx * dx)
    assert _uncertainty(one, one > 0) == pytest.approx(1.0)  # 4 ends x 1/2, half of it in 2D
    x = (np.arange(21) - 10) * dx
    punch = np.where(np.abs(x) < 0.55, 1.0 / np.sqrt(np.clip(0.56**2 - x**2, 1e-12, None)), 0.0)
    assert _area(punch, punch > 0, dx) == pytest.approx((punch > 0).sum() * dx)
    assert _uncertainty(punch, punch > 0, dy=None) == pytest.approx(1.0)  # 2 ends x 1/2
    p, c = _hertz_field(41, dx, 1.0)
    assert _area(p, c, dx, dx, locate=False) == pytest.approx(c.sum() * dx * dx)


def test_a_thin_layer_edge_is_not_located():
    """The edge law is a square root on a half-space and on a layer thick against a cell only."""
    assert square_root_edge(Material(Einf=1.0), 0.01)
    thick = Material(Einf=1.0, nu=0.3, thickness=EDGE_LAYER_CELLS * 0.01)
    assert square_root_edge(thick, 0.01)
    assert not square_root_edge(thick, 0.011)


@pytest.mark.parametrize("cells", [32, 64])
def test_hertz_area_within_0p2_percent(cells):
    """The solved elastic contact (nu = 0.5, Fn/(R^2 E0*) = 0.014): contact_area against pi a^2 within
    0.2% (the cell count is off by +0.6% and +0.75% there)."""
    scene = make_scene(Einf=1.0, wt=[0.0], cells=cells, fields=("pressure", "contact"))
    ds = sr.solve(dataclasses.replace(scene, solver=dataclasses.replace(scene.solver, error_estimate=False)))
    exact = np.pi * hertz(FN_PAPER, 1.0, ESTAR0).a ** 2
    assert abs(float(ds.contact_area[0]) / exact - 1) < 2e-3
    dx = float(ds.attrs["dx"])
    assert float(ds.contact_area[0]) != pytest.approx(ds.contact.values[0].sum() * dx * dx, rel=1e-6)


@pytest.mark.slow
def test_periodic_method_area_within_2_percent_of_the_march(paper_march_32):
    """Issue 11's area check: the paper's case, 32 cells, 64 phases, the periodic method (indenter-frame
    cells) against the lab march (lab cells): contact_area within 2% at every phase."""
    scene = make_scene(n_phases=64, cells=32, fields=())
    per = solve_checked(
        dataclasses.replace(
            scene, solver=dataclasses.replace(scene.solver, method="periodic", error_estimate=False)
        )
    )
    ok = per.converged.values & paper_march_32.converged.values
    assert ok.all()
    diff = np.abs(per.contact_area.values / paper_march_32.contact_area.values - 1)
    assert diff.max() < 0.02, diff.max()
