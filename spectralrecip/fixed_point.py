"""Acceleration of the fixed-point iterations over a cycle (the march's cycles, the periodic sweeps)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def anderson(history_x: list, history_g: list, x: FloatArray, g: FloatArray) -> FloatArray:
    """One Anderson (type II) update from the residual history g = F(x) - x."""
    if not history_x:
        return x + g
    dX = np.stack([x - hx for hx in history_x], axis=1)
    dG = np.stack([g - hg for hg in history_g], axis=1)
    gamma, *_ = np.linalg.lstsq(dG, g, rcond=None)
    return x + g - (dX + dG) @ gamma


#: consecutive sweeps a phase's own solve may fail, with no new least sweep change, before the
#: lattice form's sweeps give up (docs/theory.md §11.7, eq. (T98))
STALL_SWEEPS = 2


class StallWatch:
    """Whether the sweeps to a fixed point should give up (docs/theory.md §11.7, eq. (T98)).

    Stalled after a sweep when some phase's own solve has failed in each of the last ``sweeps``
    sweeps and that sweep's change is not below the least change of the sweeps before it: the
    failed phase keeps the others' history from being a solution, and the iteration is not
    getting closer. Over budget when the sweeps so far took more than ``budget`` seconds and some
    phase's own solve has failed in each of the last ``sweeps`` sweeps, even while the change still
    falls: the wall clock stops only a run that keeps failing, never one whose failures are
    transient."""

    def __init__(self, sweeps: int = STALL_SWEEPS, budget: float = np.inf) -> None:
        self.sweeps, self.budget = sweeps, budget
        self.runs: dict[int, int] = {}  # phase -> consecutive sweeps its own solve failed
        self.least = np.inf

    def stalled(self, failed: set[int], change: float) -> list[int]:
        """The phases that failed in ``sweeps`` consecutive sweeps if the sweeps have stalled, else []."""
        self.runs = {k: self.runs.get(k, 0) + 1 for k in failed}
        progress = change < self.least
        self.least = min(self.least, change)
        stuck = sorted(k for k, n in self.runs.items() if n >= self.sweeps)
        return [] if progress else stuck

    def stop(self, sweep: int, failed: set[int], change: float, elapsed: float) -> str:
        """Why the sweeps give up after sweep ``sweep`` (``elapsed`` s so far), and what to do; '' to go on."""
        advice = "on a stiff solid the glassy contact is a few cells across: refine the grid, or use method = 'march'"
        if stuck := self.stalled(failed, change):
            return (
                f"periodic sweeps stalled after {sweep}: solved phases {stuck} failed their own solve in "
                f"consecutive sweeps with no new least change; {advice}"
            )
        repeated = any(n >= self.sweeps for n in self.runs.values())  # a phase failing sweep after sweep
        if elapsed > self.budget and repeated:  # the wall clock: only where the sweeps keep failing anyway
            return (
                f"periodic sweeps over their cost budget after {sweep} ({elapsed:.3g} s > {self.budget:.3g} s, "
                f"change {change:.2e}, {len(failed)} phases failed their own solve); {advice}"
            )
        return ""
