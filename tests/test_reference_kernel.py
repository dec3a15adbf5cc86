"""``reference.hereditary_kernel`` evaluates Love's cell coefficients for blocks of memory shifts at once
(a speed-up of the tests' independent kernel): it must equal, to the last bit, the plain sum over the
shifts one at a time, K = K_el(d)/Einf + sum_g C w_g K_el(d + s_g), written out here."""

import numpy as np
import pytest

from spectralrecip.elastic import HalfSpace
from spectralrecip.reference import _gauss_panels, hereditary_kernel


def _one_shift_at_a_time(ix, iy, dx, nu, Einf, C, xi0, Xi, wt, panels, end=2.0 * np.pi):
    X, Y = np.meshgrid(np.asarray(ix) * dx, np.asarray(iy) * dx, indexing="ij")
    psi, w = _gauss_panels(min(end, 2.0 * np.pi), panels)
    weight = w * np.exp(-psi / Xi) / Xi / (-np.expm1(-2.0 * np.pi / Xi))
    shift = xi0 * (np.sin(wt) - np.sin(wt - psi))
    solid = HalfSpace(nu)
    K = solid.cell_x(X, Y, dx, dx) / Einf
    for s, wgt in zip(shift, weight, strict=True):
        K = K + C * wgt * solid.cell_x(X + s, Y, dx, dx)
    return K


@pytest.mark.parametrize(
    ("ix", "iy", "panels", "end"),
    [
        (np.arange(-10, 11), np.arange(11), 40, 2.0 * np.pi),  # 640 shifts: blocks of 283, the last partial
        (np.arange(-40, 41), np.arange(30), 8, 0.5),  # 128 shifts: blocks of 26, a short memory
    ],
)
def test_blocked_shifts_equal_the_one_shift_loop_exactly(ix, iy, panels, end):
    args = (ix, iy, 0.7, 0.5, 11.0, 10.0 / 11.0, 3.0, 5.0, -0.45 * np.pi)
    got = hereditary_kernel(*args, panels=panels, end=end)
    ref = _one_shift_at_a_time(*args, panels=panels, end=end)
    assert got.shape == (ix.size, iy.size)
    assert np.array_equal(got, ref), np.max(np.abs(got - ref))
