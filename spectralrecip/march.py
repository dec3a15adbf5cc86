"""Exact lab-frame time marching: the reference for the time-parametric method.

The hereditary law (paper, eq. 2) u(x, t) = int J(t - s) d/ds [G * p](x, s) ds
with the creep function J(t) = 1/Einf + sum_j C_j (1 - exp(-t/tau_j)) is written
with internal variables r_j(x, t) = int (1 - exp(-(t-s)/tau_j)) d sigma(x, s),
where sigma = G * p is the elastic displacement (unit modulus) of the current
pressure. They obey tau_j dr_j/dt = sigma - r_j; over a step of length Dt with
sigma linear in time the exact update is

    r_j^{n+1} = e_j r_j^n + (1 - e_j) sigma^n + b_j (sigma^{n+1} - sigma^n),
    e_j = exp(-Dt/tau_j),  b_j = 1 - (tau_j/Dt)(1 - e_j),

so that u^{n+1} = c_eff sigma^{n+1} + u_hist with c_eff = 1/Einf + sum_j C_j b_j:
each step is an elastic contact problem (symmetric positive definite operator)
with a known history displacement u_hist = sum_j C_j [e_j r_j^n + (1 - e_j - b_j) sigma^n].

The lab grid covers the whole path; the contact is solved on a window of the
time-parametric domain's size around the indenter, and sigma is updated on the
whole lab grid by one padded FFT convolution per step (isolated half-space).
The periodic steady state is the fixed point of the map "state at the start of
a cycle -> state one cycle later", found by Anderson-accelerated sweeps.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import xarray as xr
from numpy.typing import NDArray

from .contact_area import phase_area
from .fixed_point import anderson
from .frame import IndenterFrame
from .marcher import Marcher, march_grid
from .motion import Sliding, Trajectory
from .results import PhaseRecord, to_dataset
from .scene import PHASE_TOLERANCE, Scene
from .solver import PhaseSolution

log = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]

#: steady sliding is marched for this many (longest) creep times
SLIDING_TAUS = 25.0
#: most steps of a steady-sliding march
MAX_SLIDING_STEPS = 200_000


@dataclass(frozen=True)
class StepFailure:
    """A contact solve of the march that did not converge.

    ``step`` counts the solves of the reported cycle (or of the steady-sliding
    march) from 1 to ``steps``; ``when`` is the phase (rad) or time of its end.
    """

    step: int
    steps: int
    when: str
    status: str
    message: str

    def describe(self) -> str:
        """One line naming the step, its phase or time, its status and the solver's message."""
        return f"step {self.step} of {self.steps} ({self.when}) failed: {self.status} ({self.message})"


def _step_status(sol: PhaseSolution) -> str:
    """The status a step reports: its own, or "step_failed" if it failed without naming why."""
    if sol.converged or sol.status != "converged":
        return sol.status
    return "step_failed"


def _failed_steps_message(failures: list[StepFailure], where: str) -> str:
    """The message of the phases that converged themselves when other steps failed."""
    more = f" (and {len(failures) - 1} more failed steps)" if len(failures) > 1 else ""
    return f"a contact solve {where} did not converge: {failures[0].describe()}{more}"


def _mark_converged_phases(ds: xr.Dataset, status: str, message: str) -> None:
    """Phases whose own solve converged get ``status`` and ``message`` and converged = False.

    A phase whose own solve failed keeps its own status and message.
    """
    ok = np.asarray(ds["converged"].values, dtype=bool)
    for name, value in (("converged", False), ("status", status), ("solver_message", message)):
        values = ds[name].values.copy()
        values[ok] = value
        ds[name].values = values


def march(
    scene: Scene,
    *,
    steps_per_cycle: int | None = None,
    max_cycles: int = 30,
    cycle_tolerance: float = 1e-4,
    start: str = "periodic",
    progress: Callable[[int, int, float], None] | None = None,
    backend: str = "pyfftw",
    threads: int | None = None,
) -> xr.Dataset:
    """Exact time-marching solution of a reciprocating (or steady sliding) scene.

    Parameters
    ----------
    scene : Scene
        Its phases ``wt`` are where the final cycle is reported.
    steps_per_cycle : int, optional
        Time steps per period (default: the indenter moves at most
        ``[solver] step_cells`` cells per step, ``tuning.STEP_CELLS`` by default; rounded up to a
        multiple of the phases).
    max_cycles : int
        Most cycles (sweeps) marched.
    cycle_tolerance : float
        Stop when the history state at the start of the cycle changes by less
        than this (relative, max norm) between sweeps.
    start : {"periodic", "rest"}
        "periodic": Anderson-accelerated fixed point of the cycle map;
        "rest": plain marching cycle after cycle from the undeformed state
        (the start-up transient), until the same tolerance is met.
    progress : callable, optional
        Called as progress(k, max_cycles, change) after each cycle k (change: relative,
        as ``cycle_tolerance``); for steady sliding, progress(k, steps + 1, nan) after each step.
    backend, threads :
        The FFT library and threads of the lab and window convolutions (``engine.solve``).
    """
    t0 = time.perf_counter()
    mot = scene.motion
    if isinstance(mot, Sliding):
        return _march_sliding(scene, steps_per_cycle, progress, backend, threads)
    if start not in ("periodic", "rest"):
        raise ValueError(f"march: start must be 'periodic' or 'rest', got {start!r}")
    wt = np.asarray(scene.wt)
    n, dx = march_grid(scene)
    if steps_per_cycle is None:
        speed = float(np.max(_speed(mot, np.linspace(0.0, 2.0 * np.pi, 2049)))) / mot.omega
        steps_per_cycle = max(16, int(math.ceil(2.0 * math.pi * speed / (scene.solver.step_cells * dx))))
        on_grid = wt[0] + 2.0 * np.pi * np.arange(wt.size) / wt.size
        uniform = wt.size > 1 and bool(np.all(np.abs(wt - on_grid) <= PHASE_TOLERANCE))
        if uniform:  # the reported phases fall on the steps
            steps_per_cycle = wt.size * int(math.ceil(steps_per_cycle / wt.size))
    # uniform steps in t; the reported phases are inserted as step ends
    theta0 = float(wt[0])
    grid = theta0 + 2.0 * np.pi * np.arange(1, steps_per_cycle + 1) / steps_per_cycle
    out_theta = theta0 + np.mod(wt - theta0, 2.0 * np.pi)
    # the first phase (and any phase the same as it) is reported at the cycle's end
    out_theta[out_theta - theta0 <= PHASE_TOLERANCE] += 2.0 * np.pi
    near = np.abs(out_theta[:, None] - grid[None, :]).argmin(axis=1)  # snap to the steps
    snap = np.abs(out_theta - grid[near]) <= PHASE_TOLERANCE
    out_theta[snap] = grid[near[snap]]
    thetas = np.unique(np.concatenate([grid, out_theta]))
    marcher = Marcher(scene, backend=backend, threads=threads)
    omega = mot.omega
    mu_hist, pen_hist, area_hist, t_hist = [], [], [], []
    hist_x: list = []
    hist_g: list = []
    sweeps, change, records, failures = 0, np.inf, None, []
    rho = float(np.exp(-2.0 * np.pi / (omega * max(scene.material.tau)))) if scene.material.tau else 0.0
    prev_change = None
    x_state = marcher.state()
    for sweeps in range(1, max_cycles + 1):
        marcher.set_state(x_state)
        u_start = marcher.displacement()
        records, failures = _one_cycle(
            marcher, mot, thetas, out_theta, theta0, omega, n, (mu_hist, pen_hist, area_hist, t_hist), sweeps
        )
        fx = marcher.state()
        g = fx - x_state
        # the change of the displacement over the cycle, as a distance to the fixed point: a step
        # of a map contracting by rho is (1 - rho) times the distance (rho measured, or exp(-T/tau))
        u_end = marcher.displacement()
        step = float(np.max(np.abs(u_end - u_start))) / max(float(np.max(np.abs(u_end))), 1e-300)
        if prev_change is not None and prev_change > 0:
            rho = min(max(step / prev_change, 0.0), 0.95)
        prev_change = step
        change = step / (1.0 - rho)
        log.info("sweep %d: change %.3e (contraction %.2f)", sweeps, change, rho)
        if progress is not None:
            progress(sweeps, max_cycles, change)
        if change < cycle_tolerance:
            break
        if start == "rest":
            x_state = fx
        else:
            hist_x.append(x_state.copy())
            hist_g.append(g.copy())
            x_new = anderson(hist_x[:-1][-5:], hist_g[:-1][-5:], x_state, g)
            x_state = x_new
    recs = list(records)
    x = (np.arange(n) - n // 2) * dx
    extra = {
        **IndenterFrame.of(scene, n, dx, centre=n // 2).attrs(scene, "march", backend, kernel=False),
        **marcher.lab.attrs(),
        "steps_per_cycle": int(steps_per_cycle),
        "cycles": int(sweeps),
        "cycle_change": change,
        "cycle_tolerance": cycle_tolerance,
        "start": start,
        "periodic_converged": int(change < cycle_tolerance),
    }
    ds = to_dataset(
        scene,
        x,
        marcher.lab.frame_y(x),
        recs,
        X=marcher.lab.x if scene.output.track else None,
        extra_attrs=extra,
    )
    ds.attrs["method"] = "exact lab-frame time marching (internal variables), periodic state"
    ds = _with_history(ds, scene, t_hist, mu_hist, pen_hist, area_hist)
    if isinstance(mot, Trajectory):
        ds["yc"] = (("wt",), mot.yc(wt), {"units": scene.units.length, "long_name": "indenter centre y_c"})
    if failures:  # takes precedence over periodic_not_reached, as each phase has one status
        _mark_converged_phases(ds, "step_failed", _failed_steps_message(failures, "in the last cycle"))
    if not (change < cycle_tolerance):
        _mark_converged_phases(
            ds, "periodic_not_reached", f"periodic state not reached in {sweeps} cycles (change {change:.2e})"
        )
    ds.attrs["run_time"] = time.perf_counter() - t0
    return ds


def _speed(mot, wt: FloatArray) -> FloatArray:  # noqa: ANN001
    """Speed of the centre (both components for a path), length per time."""
    if isinstance(mot, Trajectory):
        return mot.speed(wt)
    return np.abs(mot.velocity(wt))


def _with_history(ds: xr.Dataset, scene: Scene, t, mu, penetration, area) -> xr.Dataset:  # noqa: ANN001
    """Add the scalars of every step on a time dimension t."""
    ds = ds.assign_coords(
        t=("t", np.asarray(t), {"units": scene.units.time, "long_name": "time of the march"})
    )
    for name, values, unit, long in (
        ("mu_history", mu, "1", "Ft / Fn at every step of the march"),
        ("penetration_history", penetration, scene.units.length, "penetration at every step"),
        # the units of the Dataset's own contact_area: an area, or a line contact's width (a length)
        ("contact_area_history", area, ds["contact_area"].attrs["units"], "contact area at every step"),
    ):
        ds[name] = (("t",), np.asarray(values), {"units": unit, "long_name": long})
    return ds


def _one_cycle(marcher, mot, thetas, out_theta, theta0, omega, n, hist, sweep):  # noqa: ANN001, ANN202
    """March one period; returns the records at the output phases and the steps that failed."""
    mu_hist, pen_hist, area_hist, t_hist = hist
    records: list[PhaseRecord | None] = [None] * out_theta.size
    prev = theta0
    failures: list[StepFailure] = []
    for step, th in enumerate(thetas, start=1):
        dt = (th - prev) / omega
        xc = float(mot.xc(th))
        yc = float(mot.yc(th)) if isinstance(mot, Trajectory) else 0.0
        t_start = time.perf_counter()
        t_now = th / omega
        Fn_now = float(marcher.scene.load(t_now))
        sol, (ix0, iy0), Ft = marcher.step(xc, dt, yc, Fn_now)
        if not sol.converged:
            failures.append(
                StepFailure(step, thetas.size, f"wt = {th:.4g} rad", _step_status(sol), sol.message)
            )
        prev = th
        t_hist.append((sweep - 1) * 2.0 * np.pi / omega + (th - theta0) / omega)
        mu_hist.append(Ft / Fn_now)
        pen_hist.append(sol.penetration)
        area_hist.append(_lab_area(marcher, sol)[0])
        hits = np.flatnonzero(np.abs(out_theta - th) <= PHASE_TOLERANCE)
        for k in hits:
            records[k] = _record(marcher, sol, Ft, xc, yc, time.perf_counter() - t_start)
    return records, failures


def _lab_area(marcher: Marcher, sol: PhaseSolution) -> tuple[float, float]:
    """The contact area of a step on the lab cells and its uncertainty from the location of its
    edges (docs/theory.md §6.8; a line's width)."""
    lab = marcher.lab
    dy = None if marcher.scene.line else lab.dA / lab.dx
    return phase_area(sol.pressure, sol.contact, marcher.scene.material, lab.dx, dy)


def _record(
    marcher: Marcher, sol: PhaseSolution, Ft: float, xc: float, yc: float, dt_wall: float
) -> PhaseRecord:
    """The indenter-frame record of a lab-frame step (fields interpolated to the indenter lattice)."""
    lab = marcher.lab
    ix0, iy0 = lab.window(xc, yc)
    cut = (slice(ix0, ix0 + lab.window_shape[0]), slice(iy0, iy0 + lab.window_shape[1]))
    full_p = np.zeros((lab.nx, lab.ny))
    full_p[cut] = sol.pressure
    p = lab.to_frame(full_p, xc, yc)
    u_lab = marcher.displacement()
    u = lab.to_frame(u_lab, xc, yc)
    full_c = np.zeros((lab.nx, lab.ny))
    full_c[cut] = sol.contact
    contact = lab.to_frame(full_c, xc, yc) >= 0.5  # nearest lab cell, not a widened p > 0
    gap = lab.frame_height() - sol.penetration + u
    field = PhaseSolution(
        pressure=p,
        displacement=u,
        gap=gap,
        contact=contact,
        penetration=sol.penetration,
        converged=sol.converged,
        iterations=sol.iterations,
        linear_iterations=sol.linear_iterations,
        load_error=sol.load_error,
        min_pressure=sol.min_pressure,
        min_gap=sol.min_gap,
        complementarity=sol.complementarity,
        solve_time=dt_wall,
        message=sol.message,
        status=_step_status(sol),
        odd_even=sol.odd_even,
        linear_residual=sol.linear_residual,
    )
    track = None
    if marcher.scene.output.track:
        track = u_lab[:, lab.ny // 2].copy()
    # load and area from the lab-grid solution itself, not from the interpolated field
    area, area_error = _lab_area(marcher, sol)
    return PhaseRecord(
        solution=field,
        Ft=Ft,
        Ft_perp=marcher.Ft_y,
        track=track,
        Fn=float(sol.pressure.sum() * lab.dA),
        contact_area=area,
        area_edge_error=area_error,
    )


def _march_sliding(
    scene: Scene,
    steps: int | None,
    progress: Callable[[int, int, float], None] | None = None,
    backend: str = "pyfftw",
    threads: int | None = None,
) -> xr.Dataset:
    """Steady sliding: march from rest at constant speed until the memory has faded.

    The march lasts ``SLIDING_TAUS`` times the longest creep time (the transient
    decays like exp(-t/tau)); the indenter moves at most ``[solver] step_cells`` cells per
    step (or ``steps`` steps in all).
    """
    t0 = time.perf_counter()
    mot = scene.motion
    n, dx = march_grid(scene)
    t_end = SLIDING_TAUS * max(scene.material.tau) if scene.material.tau else 0.0
    if steps is None:
        steps = max(1, int(math.ceil(mot.v * t_end / (scene.solver.step_cells * dx))))
    if steps > MAX_SLIDING_STEPS:
        raise ValueError(
            f"march: steady sliding would need {steps} steps (v tau is {mot.v * max(scene.material.tau):.3g}, "
            f"dx {dx:.3g}); the time-parametric sliding kind is exact for steady sliding"
        )
    marcher = Marcher(scene, t_end=t_end, backend=backend, threads=threads)
    ts = np.linspace(0.0, t_end, steps + 1)
    mu_hist, pen_hist, area_hist = [], [], []
    sol, Ft = None, 0.0
    failures: list[StepFailure] = []
    for k, t in enumerate(ts):
        dt = t - ts[k - 1] if k else 0.0
        Fn_now = float(scene.load(t))
        sol, _, Ft = marcher.step(float(mot.v * t), dt, 0.0, Fn_now)
        if not sol.converged:
            unit = scene.units.time
            failures.append(
                StepFailure(k + 1, ts.size, f"t = {t:.4g} {unit}", _step_status(sol), sol.message)
            )
        mu_hist.append(Ft / Fn_now)
        pen_hist.append(sol.penetration)
        area_hist.append(_lab_area(marcher, sol)[0])
        if progress is not None:
            progress(k + 1, ts.size, math.nan)
    rec = _record(marcher, sol, Ft, float(mot.v * ts[-1]), 0.0, 0.0)
    x = (np.arange(n) - n // 2) * dx
    extra = {
        **IndenterFrame.of(scene, n, dx, centre=n // 2).attrs(scene, "march", backend, kernel=False),
        **marcher.lab.attrs(),
        "steps": int(steps),
        "march_time": t_end,
    }
    ds = to_dataset(scene, x, marcher.lab.frame_y(x), [rec], extra_attrs=extra)
    ds.attrs["method"] = "exact lab-frame time marching (internal variables), from rest"
    ds = _with_history(ds, scene, ts, mu_hist, pen_hist, area_hist)
    if failures:
        _mark_converged_phases(ds, "step_failed", _failed_steps_message(failures, "of the march from rest"))
    ds.attrs["run_time"] = time.perf_counter() - t0
    return ds
