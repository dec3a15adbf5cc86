"""The exact lab-frame march on a periodic domain (``[solver] method = "march"``, ``[grid] periodic = true``).

The march of docs/theory.md §8 written per Fourier mode of the periodic lattice (§14.6). In the
lab frame the surface pressure is p_lab(X, t) = P(X - x_c(t), t), P the pressure in the indenter
frame, so p^_lab(q, t) = e^{-i q_x x_c} P^(q, t): on a periodic lattice a sub-cell move of the
indenter is an exact phase factor, and the lab and indenter grids are the same lattice. The creep
law u = G1 [p/Einf + sum_j C_j w_j], with the internal variables
w_j(q, t) = (1/tau_j) int_{-inf}^t e^{-(t - t')/tau_j} p^_lab(q, t') dt', is integrated exactly over a
step dt with p^_lab linear in time (eq. (T77)):

    w_j^n = E_j w_j^{n-1} + a_j p^_lab^{n-1} + b_j p^_lab^n,
    E_j = e^{-r_j}, a_j = (1 - E_j)/r_j - E_j, b_j = 1 - (1 - E_j)/r_j, r_j = dt/tau_j,

so that each step is an elastic contact problem with the compliance c_eff G1, c_eff = 1/Einf +
sum_j C_j b_j (symmetric positive definite), plus the known history displacement
G1 e^{i q_x x_c} sum_j C_j (E_j w_j^{n-1} + a_j p^_lab^{n-1}) in the indenter frame. The periodic
steady state is the fixed point of the map "state at the start of a cycle -> state one cycle later",
found by Anderson-accelerated cycles from the relaxed state at the first phase.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable

import numpy as np
import scipy.fft
import xarray as xr

from .contact_operator import solve_scene_phase
from .convolution import PeriodicConvolver
from .fixed_point import anderson
from .march import StepFailure, _failed_steps_message, _mark_converged_phases
from .motion import Reciprocating
from .periodic_domain import (
    LatticeSymbol,
    _add_patches,
    lattice_block,
    lattice_coordinates,
    lattice_wavenumbers,
)
from .results import PhaseRecord, to_dataset
from .rough import PeriodicMap
from .scene import PHASE_TOLERANCE, Scene
from .solver import PhaseSolution

log = logging.getLogger(__name__)


def default_steps(scene: Scene) -> int:
    """Steps per cycle: the indenter moves at most ``[solver] step_cells`` cells per step
    (ceil(2 pi xi0 / (step_cells dx)), at least 16), rounded up to a multiple of the scene's phases
    (which lie on the step lattice)."""
    surface = scene.indenter
    steps = max(16, math.ceil(2.0 * math.pi * scene.motion.xi0 / (scene.solver.step_cells * surface.spacing)))
    m = len(scene.wt)
    return m * math.ceil(steps / m)


class _Stepper:
    """One periodic domain's march: the lattice symbol, the step coefficients and the state."""

    def __init__(self, scene: Scene, steps: int, threads: int | None) -> None:
        mat, mot = scene.material, scene.motion
        surface: PeriodicMap = scene.indenter
        self.scene, self.shape, self.dx = scene, surface.lattice, surface.spacing
        self.h = surface.heights
        # the solid's unit-modulus symbol with the q = 0 rule of eq. (T73)
        self.G1 = LatticeSymbol(mat, mot, self.shape, self.dx, np.zeros(1)).G1
        qx = lattice_wavenumbers(self.shape, self.dx)[0]
        self.nyquist = self.shape[0] % 2 == 0
        self.qx = qx
        self.qx_odd = (
            np.where(np.arange(self.shape[0])[:, None] == self.shape[0] // 2, 0.0, qx) if self.nyquist else qx
        )
        dt = 2.0 * math.pi / (mot.omega * steps)
        tau, C = np.asarray(mat.tau, float), np.asarray(mat.C, float)
        r = dt / tau
        self.E = np.exp(-r)
        self.a = -np.expm1(-r) / r - self.E
        self.b = 1.0 + np.expm1(-r) / r
        self.C = C
        self.c_eff = 1.0 / mat.Einf + float(np.sum(C * self.b))
        self.workers = threads
        nyh = self.shape[1] // 2 + 1
        self.w = np.zeros((C.size, self.shape[0], nyh), dtype=complex)
        self.p_prev = np.zeros((self.shape[0], nyh), dtype=complex)
        self.conv = PeriodicConvolver(self.shape, threads=threads)
        self.conv.set_symbol(self.c_eff * self.G1 + 0j)
        self._kernel = None
        self.start: tuple[np.ndarray | None, float | None] = (None, None)

    def shift(self, xc: float) -> np.ndarray:
        """e^{i q_x x_c} (the Nyquist row by its real part, cos(q_N x_c): a real shift there)."""
        s = np.exp(1j * self.qx * xc)
        if self.nyquist:
            s[self.shape[0] // 2] = s[self.shape[0] // 2].real
        return s

    def _block(self, active: np.ndarray) -> np.ndarray:
        if self._kernel is None:
            self._kernel = scipy.fft.irfft2(self.c_eff * self.G1, s=self.shape)
        return lattice_block(self._kernel)(active)

    def state(self) -> np.ndarray:
        z = np.concatenate([self.w.ravel(), self.p_prev.ravel()])
        return np.concatenate([z.real, z.imag])

    def state_mask(self) -> np.ndarray:
        """Entries of ``state`` other than the q = 0 mode (fixed by the load, it measures no change)."""
        w = np.ones(self.w.shape, dtype=bool)
        w[:, 0, 0] = False
        p = np.ones(self.p_prev.shape, dtype=bool)
        p[0, 0] = False
        z = np.concatenate([w.ravel(), p.ravel()])
        return np.concatenate([z, z])

    def set_state(self, x: np.ndarray) -> None:
        half = x.size // 2
        z = x[:half] + 1j * x[half:]
        k = self.w.size
        self.w = z[:k].reshape(self.w.shape)
        self.p_prev = z[k:].reshape(self.p_prev.shape)

    def relax_at(self, xc: float, tolerance: float) -> PhaseSolution:
        """The relaxed state at the indenter position xc: the elastic contact with E0, held for ever."""
        mat = self.scene.material
        conv = PeriodicConvolver(self.shape, threads=self.workers)
        conv.set_symbol(self.G1 / mat.E0 + 0j)
        sol = self._solve(conv, self.h, (None, None), tolerance, symmetric=True)
        p_lab = np.conj(self.shift(xc)) * scipy.fft.rfft2(sol.pressure)
        self.w[...] = p_lab[None]
        self.p_prev = p_lab
        self.start = (sol.pressure, sol.penetration)
        return sol

    def _solve(self, conv, h, start, tolerance, symmetric=True) -> PhaseSolution:  # noqa: ANN001
        return solve_scene_phase(
            self.scene,
            conv,
            h,
            self.dx * self.dx,
            start,
            tolerance,
            block=self._block if conv is self.conv else None,
            symmetric=symmetric,
            check_stripes=False,
        )

    def step(self, xc: float, tolerance: float) -> tuple[PhaseSolution, float]:
        """One step to the indenter position xc: the contact solve, then the state update; (solution, Ft)."""
        S = self.shift(xc)
        H = (
            np.tensordot(self.C, self.E[:, None, None] * self.w, axes=1)
            + np.sum(self.C * self.a) * self.p_prev
        )
        u_hist = scipy.fft.irfft2(self.G1 * S * H, s=self.shape)
        sol = self._solve(self.conv, self.h + u_hist, self.start, tolerance)
        P = scipy.fft.rfft2(sol.pressure)
        u_total = sol.displacement + u_hist
        slope = scipy.fft.irfft2(
            1j * self.qx_odd * (self.c_eff * self.G1 * P + self.G1 * S * H), s=self.shape
        )
        Ft = float(np.sum(sol.pressure * slope) * self.dx * self.dx)  # eq. (T75) with the history
        sol.displacement = u_total
        p_lab = np.conj(S) * P
        self.w = (
            self.E[:, None, None] * self.w
            + self.a[:, None, None] * self.p_prev[None]
            + self.b[:, None, None] * p_lab[None]
        )
        self.p_prev = p_lab
        if sol.converged:
            self.start = (sol.pressure, sol.penetration)
        return sol, Ft


def march_periodic_domain(
    scene: Scene,
    *,
    threads: int | None = None,
    progress: Callable[[int, int, float], None] | None = None,
) -> tuple[xr.Dataset, list[PhaseRecord]]:
    """The periodic steady state of the exact march on a periodic domain (docs/theory.md §14.6).

    Steps per cycle: ``[solver] steps_per_cycle`` or ``default_steps``; cycles until the relative
    change of the displacement over a cycle, as a distance to the fixed point, is below
    ``[solver] cycle_tolerance`` (at most ``max_cycles``). Returns the Dataset of
    ``solve_periodic_domain`` at the scene's phases of the last cycle, with the march's statuses
    (``step_failed``, ``periodic_not_reached``), and those phases' records.
    """
    t0 = time.perf_counter()
    opts, mot = scene.solver, scene.motion
    if not isinstance(mot, Reciprocating):
        raise ValueError("the march on a periodic domain needs a reciprocating motion")
    steps = opts.steps_per_cycle or default_steps(scene)
    wt = np.asarray(scene.wt)
    theta0 = float(wt[0])
    grid = theta0 + 2.0 * np.pi * np.arange(1, steps + 1) / steps
    out = theta0 + np.mod(wt - theta0, 2.0 * np.pi)
    out[out - theta0 <= PHASE_TOLERANCE] += 2.0 * np.pi
    at = np.abs(out[:, None] - grid[None, :]).argmin(axis=1)
    if np.any(np.abs(out - grid[at]) > PHASE_TOLERANCE):
        raise ValueError(
            f"solver: the march on a periodic domain reports phases on its steps: {steps} steps per cycle "
            f"from wt = {theta0:.6g} do not hold every phase (use uniform [phases] n and steps_per_cycle a multiple of it)"
        )
    st = _Stepper(scene, steps, threads)
    st.relax_at(float(mot.xc(theta0)), opts.tolerance)
    x_state = st.state()
    hist_x: list = []
    hist_g: list = []
    change, rho, prev, cycles = np.inf, 0.0, None, 0
    reported: dict[int, tuple[PhaseSolution, float]] = {}
    failures: list[StepFailure] = []
    mask = st.state_mask()
    keep = set(at.tolist())  # only the reported steps' fields are kept
    for cycles in range(1, opts.max_cycles + 1):
        st.set_state(x_state)
        reported, failures = {}, []
        for k, theta in enumerate(grid):
            sol, Ft = st.step(float(mot.xc(theta)), opts.tolerance)
            if not sol.converged:
                failures.append(
                    StepFailure(k + 1, steps, f"wt/pi = {theta / np.pi:.4f}", sol.status, sol.message)
                )
            if k in keep:
                reported[k] = (sol, Ft)
        fx = st.state()
        g = fx - x_state
        # the change of the state over the cycle, as a distance to the fixed point (as ``march.march``)
        d = float(np.max(np.abs(fx - x_state)[mask])) / max(float(np.max(np.abs(fx[mask]))), 1e-300)
        if prev is not None and prev > 0:
            rho = min(max(d / prev, 0.0), 0.95)
        prev = d
        change = d / (1.0 - rho)
        log.info("periodic-domain march, cycle %d: change %.3e", cycles, change)
        if progress is not None:
            progress(cycles, opts.max_cycles, change)
        if change < opts.cycle_tolerance:
            break
        hist_x.append(x_state.copy())
        hist_g.append(g.copy())
        x_state = anderson(hist_x[:-1][-5:], hist_g[:-1][-5:], x_state, g)
    records = [PhaseRecord(solution=reported[int(i)][0], Ft=reported[int(i)][1]) for i in at]
    surface = scene.indenter
    x, y = lattice_coordinates(surface)
    Lx, Ly = surface.period
    extra: dict[str, float | int | str] = {
        "solver_method": "march",
        "periodic": 1,
        "period_x": Lx,
        "period_y": Ly,
        "n": surface.lattice[0],
        "ny": surface.lattice[1],
        "dx": surface.spacing,
        "mean_pressure": scene.Fn / (Lx * Ly),
        "a0_meaning": "half the period Lx (a periodic scene has no Hertz radius; Gamma = a0/xi0 and Pi use it)",
        "load_meaning": "Fn is the total normal force over one period",
        "rms_height": surface.rms_height(),
        "rms_slope": surface.rms_slope(),
        "tolerance": opts.tolerance,
        "steps_per_cycle": int(steps),
        "cycles": int(cycles),
        "cycle_change": float(change),
        "cycle_tolerance": opts.cycle_tolerance,
        "periodic_converged": int(change < opts.cycle_tolerance),
    }
    ds = to_dataset(scene, x, y, records, extra_attrs=extra)
    ds.attrs["method"] = (
        "exact lab-frame time marching on a periodic lattice (internal variables), periodic state"
    )
    if failures:
        _mark_converged_phases(ds, "step_failed", _failed_steps_message(failures, "in the last cycle"))
    if not change < opts.cycle_tolerance:
        _mark_converged_phases(
            ds, "periodic_not_reached", f"periodic state not reached in {cycles} cycles (change {change:.2e})"
        )
    _add_patches(ds, records)
    ds.attrs["run_time"] = time.perf_counter() - t0
    return ds, records
