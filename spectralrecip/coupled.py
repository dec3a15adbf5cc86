"""The coupled phases of one cycle for the periodic method (docs/theory.md §11.2, §11.3).

``Phases`` holds the per-phase contact problems (each phase's kernel, solver, warm starts and
records), ``Cycle`` the pressures of all phases of the cycle and their transforms, and one
Gauss-Seidel sweep over them; ``periodic`` iterates the sweeps to the fixed point.
"""

from __future__ import annotations

import copy
import time
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from .frame import IndenterFrame, TrackLine
from .history import History
from .solver import (
    LOCAL_FRACTION,
    Factors,
    PhaseSolution,
    _bounding_box,
    _dense_bordered,
    _finish,
)
from .surface import Surface

FloatArray = NDArray[np.float64]


class Direct(NamedTuple):
    """A phase solved directly on its last contact set (``Phases.quick``), checks still to come."""

    pressure: FloatArray  # pressure units
    delta: float  # scaled (length_scale)
    history: FloatArray  # the history displacement it was solved with, length


class Phases:
    """The per-phase contact problems: kernels K_n, solver, warm starts, records.

    The cells, kernels and operator are the scene's kind of surface (``surface.Surface``: the
    isolated n x n grid, or a line contact's row of n cells, docs/theory.md §13)."""

    def __init__(self, surface: Surface, wt_solved: FloatArray, backend: str) -> None:
        scene = surface.scene
        self.scene, self.surface = scene, surface
        self.frame = surface.frame
        self.n, self.dx, self.backend = self.frame.n, self.frame.dx, backend
        n, dx = self.n, self.dx
        self.x, self.h = self.frame.x, self.frame.height
        self.line = TrackLine.of(scene, n, dx) if scene.output.track else None
        self.reach = n - 1 if self.line is None else self.line.reach
        t0 = time.perf_counter()
        self.assembler = surface.kernels(wt_solved, self.reach)
        self.op = surface.operator()
        self.K_full = [self.op.full(self.assembler.kernel(k), self.reach) for k in range(wt_solved.size)]
        self.kernel_time = time.perf_counter() - t0
        self.pressure_scale = self.op.pressure_scale(scene)
        self.length_scale = scene.penetration_scale
        self.last: list[PhaseSolution | None] = [None] * wt_solved.size
        self.solve_time = np.zeros(wt_solved.size)
        self.factors = [Factors() for _ in range(wt_solved.size)]  # K_n is fixed over the sweeps
        self.quick_count = 0
        self.touched = [False] * wt_solved.size

    def use_kernels(self, kernels: list[FloatArray]) -> None:
        """Solve with these kernels from now on (the sweeps' own-phase kernels), new LU factors."""
        self.K_full = kernels
        self.factors = [Factors() for _ in kernels]

    def quick(self, k: int, history: FloatArray) -> Direct | None:
        """Solved-phase k on its last contact set, if that set is still the solution.

        One direct solve of the bordered system on the last converged set (its LU factors
        kept over the sweeps, shared with ``solve``), accepted when no cell of it is
        tensile and no cell outside penetrates (the thresholds of ``solve_phase``); None
        otherwise. ``finish`` adds the checks of ``solve_phase``.
        """
        prev = self.last[k]
        if prev is None or not prev.converged:
            return None
        t0 = time.perf_counter()
        active = prev.contact
        ps, ls = self.pressure_scale, self.length_scale
        hs = (self.h + history) / ls
        load = self.op.scaled_load(self.scene.Fn, ps)
        op = self.op
        op.set_full_kernel(self.K_full[k], self.assembler.symmetric)
        block = op.block
        # the key of solve_phase's own direct solves (the set on its bounding box): shared factors
        box = _bounding_box(active)
        if (box[0].stop - box[0].start) * (box[1].stop - box[1].start) > LOCAL_FRACTION * active.size:
            box = (slice(None), slice(None))
        act = active[box]
        key = (act.shape, np.packbits(act).tobytes())
        p_act, delta, ok = _dense_bordered(
            lambda: block(act) * (ps / ls),
            hs[active],
            load,
            self.scene.solver.tolerance,
            (self.factors[k], key),
        )
        self.solve_time[k] += time.perf_counter() - t0
        if not ok:
            return None
        t0 = time.perf_counter()
        p = np.zeros(hs.shape)
        p[active] = p_act
        gap = hs - delta + op.conv(p * ps) / ls
        tol = self.scene.solver.tolerance
        self.solve_time[k] += time.perf_counter() - t0
        if np.any(p_act < -tol * max(p_act.max(), 1e-300)) or np.any(gap[~active] < -tol):
            return None
        self.quick_count += 1
        return Direct(p * ps, float(delta), history)

    def finish(self, k: int, d: Direct) -> PhaseSolution:
        """The checks of ``solve_phase`` on a direct solution (load, pressure, gaps,
        complementarity, odd-even), as a PhaseSolution with the total displacement."""
        t0 = time.perf_counter()
        ps, ls, tol = self.pressure_scale, self.length_scale, self.scene.solver.tolerance
        self.op.set_full_kernel(self.K_full[k], self.assembler.symmetric)
        conv = self.op.conv

        def op(p_scaled: FloatArray) -> FloatArray:
            return conv(p_scaled * ps) / ls

        thresholds = (10.0 * tol, 10.0 * tol, max(100.0 * tol, 1e-12), max(1e3 * tol, 1e-9))
        sol = _finish(
            d.pressure / ps,
            d.delta,
            op,
            (self.h + d.history) / ls,
            (ps, ls, self.op.dA, self.scene.Fn),
            True,
            "contact set stable (direct solve on the contact set of the sweep before)",
            (1, 0),
            thresholds,
            t0,
            "converged",
        )
        sol.displacement = sol.displacement + d.history
        self.solve_time[k] += time.perf_counter() - t0
        sol.solve_time = float(self.solve_time[k])
        self._edge(k, sol)
        return sol

    def _edge(self, k: int, sol: PhaseSolution) -> None:
        """ContactEdgeError if a converged contact reaches the domain edge."""
        self.frame.check_edge(sol, f"solved phase {k}", self.scene.grid.half_width)

    def solve(
        self, k: int, history: FloatArray, final: bool = True, start: PhaseSolution | None = None
    ) -> PhaseSolution:
        """Solve solved-phase k with the known history displacement added to the height.

        A converged contact that reaches the domain edge raises ``ContactEdgeError`` in a
        ``final`` solve; in an intermediate sweep (a history not yet converged) the phase
        is marked not converged instead and the sweeps go on. ``start``: the warm start when
        the phase has no solution of its own yet (default: the phase before, if converged).
        """
        t0 = time.perf_counter()
        self.op.set_full_kernel(self.K_full[k], self.assembler.symmetric)
        prev = self.last[k]
        if prev is None:
            prev = start
        if prev is None and k > 0 and self.last[k - 1] is not None and self.last[k - 1].converged:
            prev = self.last[k - 1]  # the first sweep: warm start from the phase before, as engine.solve
        sol = self.op.solve(
            self.scene,
            self.h + history,
            (None, None) if prev is None else (prev.pressure, prev.penetration),
            self.scene.solver.tolerance,
            factors=self.factors[k],
        )
        sol.displacement = sol.displacement + history
        self.solve_time[k] += time.perf_counter() - t0
        sol.solve_time = float(self.solve_time[k])
        touches = IndenterFrame.touches_edge(sol.contact)
        self.touched[k] = bool(sol.converged and touches)
        if final:
            self._edge(k, sol)
        elif self.touched[k]:  # not yet the answer: the sweeps go on; ``_final`` raises if it is
            sol.converged, sol.status = False, "checks_failed"
            sol.message = "the contact reached the domain edge in an intermediate sweep"
        if sol.converged or self.last[k] is None:
            self.last[k] = sol
        return sol


class Cycle:
    """The coupled phases: the pressures of all N phases (mirrors included) and their transforms."""

    def __init__(self, phases: Phases, history: History | None, source: NDArray[np.int64]) -> None:
        self.phases, self.history, self.source = phases, history, source
        #: the sweeps' own kernels (``lattice_form.OwnKernels``), set by ``periodic._iterate``
        self.own = None
        self.solved = np.flatnonzero(source < 0)
        N = source.size
        self.P = np.zeros((N, *phases.h.shape))
        self.P_hat = (
            None if history is None else np.zeros((history.L, self.solved.size, history.ly // 2 + 1), complex)
        )

    def set_pressure(self, k: int, p: FloatArray) -> None:
        """Pressure of solved row k, and of the phases mirrored from it (x -> -x)."""
        i = int(self.solved[k])
        self.P[i] = p
        if self.history is not None:
            self.P_hat[:, k] = self.history.transform(p)
        for j in np.flatnonzero(self.source == i):
            self.P[j] = p[::-1]

    def adopt(self, sols: list[PhaseSolution]) -> list[PhaseSolution]:
        """Take time-parametric solutions of the solved phases (the same kernels, grid and solver
        options: the error estimate's coarse run) as the start sweep's, instead of solving it."""
        ph = self.phases
        own = []
        for k, given in enumerate(sols):
            sol = copy.copy(given)  # the sweeps and the final checks set flags on their solutions
            touches = IndenterFrame.touches_edge(sol.contact)
            ph.touched[k] = bool(sol.converged and touches)
            ph._edge(k, sol)  # as the start sweep's final solve (the run given has checked it too)
            if sol.converged or ph.last[k] is None:
                ph.last[k] = sol
            own.append(sol)
            self.set_pressure(k, sol.pressure)
        return own

    def sweep(self, x: FloatArray | None) -> tuple[list, float]:
        """One Gauss-Seidel sweep in time order from the solved pressures x (None: the
        time-parametric solve, no history); returns per phase a PhaseSolution (solved by
        ``solve_phase``) or a ``Direct`` (``Phases.quick``), and the history time (s)."""
        if x is not None:
            for k, p in enumerate(x.reshape(self.solved.size, *self.phases.h.shape)):
                self.set_pressure(k, p)
        sols, t_hist = [], 0.0
        for k in range(self.solved.size):
            t0 = time.perf_counter()
            corr = np.zeros_like(self.phases.h)
            if x is not None and self.history is not None:
                corr = self.history.correction(k, self.P_hat)
            t_hist += time.perf_counter() - t0
            sol = None if x is None else self.phases.quick(k, corr)
            if sol is None:
                # the time-parametric sweep is the answer only without memory; with memory it is
                # the start, and a contact at the edge there is not yet an error
                sol = self.phases.solve(k, corr, final=x is None and self.history is None)
            sols.append(sol)
            self.set_pressure(k, sol.pressure)
        return sols, t_hist
