"""The contact solver at one phase, in five modules (this one re-exports their public names).

- ``active_set``: the primal-dual active-set (semismooth Newton) solve under load control,
  ``solve_phase``;
- ``bordered``: its linear solves on a contact set (GMRES, projected CG, LU with ``Factors``);
- ``fischer_burmeister``: after a failed iteration, Fischer-Burmeister Newton where the operator
  is positive definite, else the diagnosis "indefinite";
- ``contact_checks``: ``PhaseSolution``, the statuses and the checks of a returned field;
- ``spd_step``: the march's symmetric positive definite step, ``solve_phase_spd``.
"""

from .active_set import (
    DENSE_FIRST,
    DENSE_LIMIT,
    INEXACT_TOLERANCE,
    LOCAL_FRACTION,
    Factors,
    _dense_bordered,
    solve_phase,
)
from .contact_checks import (
    DEFINITE_LIMIT,
    DIAGNOSE_LIMIT,
    ODD_EVEN_LIMIT,
    SOLVED,
    STALL_ITERATIONS,
    STATUSES,
    PhaseSolution,
    _bounding_box,
    _finish,
    contact_gaps,
    odd_even_amplitude,
    striped,
)
from .spd_step import solve_phase_spd

__all__ = [
    "DEFINITE_LIMIT",
    "DENSE_FIRST",
    "DENSE_LIMIT",
    "DIAGNOSE_LIMIT",
    "INEXACT_TOLERANCE",
    "LOCAL_FRACTION",
    "ODD_EVEN_LIMIT",
    "SOLVED",
    "STALL_ITERATIONS",
    "STATUSES",
    "Factors",
    "PhaseSolution",
    "_bounding_box",
    "_dense_bordered",
    "_finish",
    "contact_gaps",
    "odd_even_amplitude",
    "solve_phase",
    "solve_phase_spd",
    "striped",
]
