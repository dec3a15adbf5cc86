"""A posteriori check of the constant-shape assumption (paper, Appendix A; docs/theory.md §7.4).

The time-parametric method assumes that, in the indenter's frame, the pressure
does not change over a memory time: sigma(x, t) = sigma_s(x - xi0 sin(omega t)).
The neglected term is the rate of change of the pressure in the indenter's
frame, d sigma_s/dt, against the convective term v . grad sigma that the
method keeps. Appendix A estimates their ratio as (1/2 pi) a0/|xi0| = Gamma/(2 pi)
away from the dead points. Here the ratio is measured from the solution itself:

    validity_ratio(wt) = || omega d sigma_s / d(wt) ||_2 / || v d sigma_s/dx ||_2,

the phase derivative by central differences between neighbouring solved
phases (in the indenter frame), the x-derivative by central differences on the
grid, both norms over the grid. It is large near the dead points (v -> 0) by
construction: the method's error is largest just after them (measured against
the exact march: docs/theory.md §7.4). Where no phase lies within ``MAX_PHASE_STEP``
of a phase the ratio cannot be measured and the a priori estimate
Gamma/(2 pi |cos wt|) is used instead (attribute ``validity_method``).
"""

from __future__ import annotations

import math
import warnings
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from .motion import Reciprocating

if TYPE_CHECKING:
    import xarray as xr

    from .scene import Scene

FloatArray = NDArray[np.float64]

#: largest phase spacing (rad) for the finite-difference phase derivative
MAX_PHASE_STEP = np.pi / 8
#: ratios are capped here (the convective term vanishes at a dead point)
RATIO_CAP = 1e6
#: the assumption is doubtful where the ratio exceeds this ...
DOUBTFUL_RATIO = 0.1
#: ... over more than this fraction of the phases (the dead points alone always exceed it;
#: calibrated on the measured modelling error: Gamma = 0.02 passes (fraction 0.06, error 4.5%
#: of max|mu|), Gamma = 0.1 does not (0.19, error 35%))
DOUBTFUL_FRACTION = 0.1


class ValidityWarning(UserWarning):
    """The constant-shape assumption of the time-parametric method is doubtful for this scene."""


def warning_text(ratio: FloatArray, Gamma: float) -> str:
    """The warning's message, with the numbers."""
    ratio = np.asarray(ratio)
    frac = float(np.mean(ratio > DOUBTFUL_RATIO))
    return (
        f"constant-shape assumption doubtful: validity_ratio > {DOUBTFUL_RATIO:g} at {frac:.0%} of the "
        f"phases (median {float(np.median(ratio)):.2g}; Gamma/(2 pi) = {Gamma / (2.0 * np.pi):.3g}); "
        'the time-parametric loop may differ much from the exact one: compare with [solver] method = "periodic" (exact; or "march")'
    )


def _neighbours(wt: FloatArray) -> tuple[NDArray[np.int64], NDArray[np.int64], FloatArray]:
    """For each phase, the previous and next phase on the cycle and the phase distance between them."""
    order = np.argsort(np.mod(wt, 2.0 * np.pi))
    rank = np.empty_like(order)
    rank[order] = np.arange(wt.size)
    prev = order[(rank - 1) % wt.size]
    nxt = order[(rank + 1) % wt.size]
    span = np.mod(wt[nxt] - wt[prev], 2.0 * np.pi)
    if wt.size == 2:
        span = np.full(2, 2.0 * np.pi)
    return prev, nxt, span


def validity_ratio(
    wt: FloatArray, pressure: FloatArray, dx: float, xi0: float, Gamma: float
) -> tuple[FloatArray, str]:
    """The ratio per phase, and how it was obtained ("measured", "a priori" or "mixed").

    ``pressure`` has shape (n_wt, nx, ny) in the indenter frame (any units);
    ``xi0`` in length units, ``dx`` the cell size. omega cancels out.
    """
    wt = np.asarray(wt, dtype=float)
    velocity = xi0 * np.cos(wt)  # v / omega
    with np.errstate(divide="ignore", invalid="ignore"):
        a_priori = Gamma / (2.0 * np.pi * np.abs(np.cos(wt)))
    ratio = np.array(a_priori)
    measured = np.zeros(wt.size, dtype=bool)
    if wt.size >= 3:
        prev, nxt, span = _neighbours(wt)
        for i in range(wt.size):
            if span[i] > 2.0 * MAX_PHASE_STEP:
                continue
            d_wt = (pressure[nxt[i]] - pressure[prev[i]]) / span[i]
            d_x = np.gradient(pressure[i], dx, axis=0)
            conv = np.linalg.norm(velocity[i] * d_x)
            ratio[i] = np.linalg.norm(d_wt) / conv if conv > 0 else np.inf
            measured[i] = True
    ratio = np.minimum(np.nan_to_num(ratio, nan=RATIO_CAP, posinf=RATIO_CAP), RATIO_CAP)
    method = "measured" if measured.all() else ("a priori" if not measured.any() else "mixed")
    return ratio, method


def doubtful(ratio: FloatArray) -> bool:
    """True when the ratio exceeds DOUBTFUL_RATIO over more than DOUBTFUL_FRACTION of the phases."""
    return bool(np.mean(np.asarray(ratio) > DOUBTFUL_RATIO) > DOUBTFUL_FRACTION)


def add_validity(ds: xr.Dataset, scene: Scene, records: list, dx: float, stacklevel: int = 4) -> None:
    """validity_ratio (wt) and Gamma/(2 pi) in ``ds``; a ValidityWarning when the assumption is doubtful
    (``records``: the phases' ``results.PhaseRecord``; ``stacklevel`` of the warning)."""
    mot = scene.motion
    if scene.material.elastic:  # no memory: the time-parametric solution is exact
        Gamma = float(ds.attrs.get("Gamma", 0.0))
        ratio, method = np.zeros(ds.sizes["wt"]), "elastic (exact)"
    elif isinstance(mot, Reciprocating):
        Gamma = float(ds.attrs["Gamma"])
        pressure = np.stack([r.solution.pressure for r in records])
        ratio, method = validity_ratio(ds.wt.values, pressure, dx, mot.xi0, Gamma)
    else:  # steady sliding: the pressure does not change in the indenter frame, exactly
        Gamma, ratio, method = 0.0, np.zeros(ds.sizes["wt"]), "steady sliding (exact)"
    ds["validity_ratio"] = (
        ("wt",),
        ratio,
        {
            "units": "1",
            "long_name": "|d sigma/dt| / |v . grad sigma| in the indenter frame (constant-shape check)",
        },
    )
    ds.attrs["Gamma_over_2pi"] = Gamma / (2.0 * math.pi)
    ds.attrs["validity_method"] = method
    ds.attrs["validity_doubtful"] = int(doubtful(ratio))
    if ds.attrs["validity_doubtful"]:
        warnings.warn(warning_text(ratio, Gamma), ValidityWarning, stacklevel=stacklevel)
