"""The periodic method's lattice form on a stiff solid (docs/theory.md §11.7, eqs. (T91)-(T93)).

The sweeps of §11.3 solve phase n with its own kernel K_n - sum_{m != n} T_nm: the time-parametric
kernel K_n (exact near trail, ``greens.KernelAssembler``) less the lattice deposits of the other
phases' hats (``history.History``). The two represent the same trail differently; their difference

    D_n = K_n - A_n - sum_{m != n} T_nm,    A_n = K_el / Einf + T_nn                      (T91)

(A_n: the instant response and the phase's own hat, on the lattice) is small against K_n, but it
lands whole in the own kernel. On a stiff solid A_n is itself small and D_n a third of it or more
(32 cells, Einf/E0 = 1e3, Xi = 5: 0.3 to 0.45), and the own kernel is indefinite on contact sets.
The part of the trail the lattice cannot hold, D_n, is set by the memory and the cell; it does not
depend on the phase count (the hats sum to one), while the own hat in A_n shrinks like 1/N. So the
form is chosen against the instant response alone (eq. (T97)):

    max_n max |D_n| / max |K_el / Einf| > DEFECT_LIMIT,                                     (T97)

and then the whole cycle is solved in the lattice form, every phase with the lattice trail alone,

    A_n * P_n + sum_{m != n} T_nm * P_m = u_n,                                              (T93)

(T46) with every piece of the memory deposited on the lattice (eq. (T49)), started from the
relaxed (E0) contact at every phase. Below the threshold nothing changes.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from .history import History

if TYPE_CHECKING:
    from .coupled import Phases

FloatArray = NDArray[np.float64]

#: the lattice defect D_n (T91) relative to the instant response K_el/Einf above which a cycle takes
#: the lattice form (T97). Measured (docs/theory.md §11.7): at most 0.065 at Einf/E0 = 11 for Xi >= 5
#: and every Gamma benchmarked, 0.15 at Xi = 1, 0.45 to 0.53 at Xi = 0.03 to 0.1 (16 to 48 cells, 32 to
#: 256 phases); 0.44 at Einf/E0 = 100 (32 cells), 0.62 (16 cells); 3.3 to 6.3 at 1e3 (16 to 48 cells)
DEFECT_LIMIT = 0.4


class OwnKernels:
    """The sweeps' own-phase kernels of a cycle: the split of (T50), or the lattice form (T93).

    Parameters
    ----------
    K_full : list of arrays (2n - 1, 2ny - 1)
        The solved phases' time-parametric kernels K_n on all offsets (``Phases.K_full``), length
        per pressure.
    history : History
        The lattice deposits of the cycle (targets: the solved phases).
    Einf : float
        The glassy modulus, pressure units.
    form : "lattice", "split" or None
        The form to take; None: by the criterion (T97).
    """

    def __init__(
        self, K_full: list[FloatArray], history: History, Einf: float, form: str | None = None
    ) -> None:
        self.history, self.Einf = history, Einf
        K_el = history.own_kernel(-1)
        self.split: list[FloatArray] = []
        self.lattice: list[FloatArray] = []
        #: max |D_n| / max |A_n| per phase (T91), (T92): a diagnostic
        self.mismatch = np.zeros(len(K_full))
        #: max |D_n| / max |K_el / Einf| per phase (T97): the form's criterion
        self.defect = np.zeros(len(K_full))
        instant = float(np.max(np.abs(K_el))) / Einf
        for k, K in enumerate(K_full):
            S = history.self_kernel(k)
            A = K_el / Einf + history.own_kernel(k)
            self.split.append(K - S)
            self.lattice.append(A)
            D = float(np.max(np.abs(K - A - S)))
            self.mismatch[k] = D / float(np.max(np.abs(A)))
            self.defect[k] = D / instant
        #: whether the cycle is solved in the lattice form: by (T97), or ``form`` ("lattice" or "split")
        #: where a run must keep the form of the run it belongs to (the error estimate's runs, a refined
        #: lattice: ``engine._solve_periodic``)
        self.lattice_form = (
            bool(np.max(self.defect, initial=0.0) > DEFECT_LIMIT) if form is None else form == "lattice"
        )
        if self.lattice_form:  # keep only the kernels the sweeps use (one (2n-1) x (2ny-1) array per phase)
            self.split = []
        else:
            self.lattice = []

    def kernels(self) -> list[FloatArray]:
        """The own kernels of the sweeps: A_n in the lattice form (T93), else K_n - sum_{m != n} T_nm."""
        return self.lattice if self.lattice_form else self.split

    def satellite(self, count: int, split: list[FloatArray], history: History) -> list[FloatArray]:
        """The own kernels of ``count`` satellites (§11.5): K_el / Einf in the lattice form (a
        satellite has no hat of its own), else the given split K_theta - sum_m T_*m."""
        if not self.lattice_form:
            return split
        return [history.own_kernel(-1) / self.Einf] * count

    def track(self, history: History, t: int, E: FloatArray, kmax: int, e_own: FloatArray) -> FloatArray:
        """The lattice form's displacement along y = 0 of target row t of ``history`` (a lattice phase
        or a satellite), at the offsets k dx, |k| <= kmax (docs/theory.md §11.6, eq. (T93)): the
        instant response K_el/Einf of its own elastic row ``e_own`` (``History.track_rows``) plus
        the memory of every hat, its own included, on the rows ``E``; length."""
        R = kmax + history.L // 2 + 1
        return e_own[R - kmax : R + kmax + 1] / self.Einf + history.track(t, E, kmax, np.zeros_like(e_own))


def relaxed_pressure(phases: Phases, history: History) -> FloatArray:
    """The elastic contact with the relaxed modulus E0 (the lattice's cell coefficients), pressure
    units: the start of every phase on a stiff solid (docs/theory.md §11.7), the march's own start."""
    scene = phases.scene
    phases.op.set_full_kernel(history.own_kernel(-1) / scene.material.E0, False)
    sol = phases.op.solve(scene, phases.h, (None, None), scene.solver.tolerance)
    return sol.pressure
