"""The exact periodic steady state in the indenter frame, phase-coupled (docs/theory.md §11).

The hereditary law in the indenter frame, with the pressure interpolated in time
between N uniform phases theta_m by periodic hat functions phi_m, gives at phase n
(docs/theory.md §11, eqs. (T46)-(T47))

    u_n = K_el * P_n / Einf + sum_m T_nm * P_m,
    T_nm = K_el * mu_nm,   mu_nm(a) = int_0^{2 pi} w(psi) phi_m(theta_n - psi) delta(a - a_n(psi)) dpsi,

with a_n(psi) = xi0 (sin theta_n - sin(theta_n - psi)) the trail coordinate, w the
creep memory folded over one period (sum_j C_j exp(-psi/Xi_j) / (Xi_j (1 - exp(-2 pi/Xi_j)))).
The sum over m of mu_nm is the time-parametric trail of phase n, so with the
time-parametric kernel K_n (``greens.KernelAssembler``, exact near the trail)

    u_n = K_n * P_n + sum_m T_nm * (P_m - P_n)                                    (T48)

and the second term, acting on the shape differences only, is evaluated in
wavenumber space on a padded lattice (``History``). The coupled phases are solved by
block Gauss-Seidel in time order (each phase an active-set solve with K_n and the
known history), accelerated by Anderson mixing on the vector of all solved phases,
started from the time-parametric solution; the mirror symmetry halves the unknowns.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import replace

import numpy as np
import scipy.fft as sfft
import xarray as xr
from numpy.typing import NDArray

from .coupled import Cycle, Direct, Phases
from .fixed_point import StallWatch, anderson
from .history import History, history_deposits, lattice_length, satellite_deposits
from .lattice_form import OwnKernels, relaxed_pressure
from .motion import Reciprocating
from .phases import mirror_sources, mirrored_record, phase_lattice
from .results import PhaseRecord, to_dataset
from .scene import Scene
from .solver import SOLVED, PhaseSolution
from .surface import surface_of

log = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]

#: depth of the Anderson mixing over the Gauss-Seidel sweeps
ANDERSON_DEPTH = 5
#: the lattice form's budget for all its sweeps: this many relaxed start solves per solved phase, and at
#: least SWEEP_BUDGET_FLOOR seconds (a small grid's sweeps are mostly the history products) (T98); it
#: stops only a run in which a phase keeps failing sweep after sweep (``StallWatch.stop``)
SWEEP_BUDGET_FACTOR = 50.0
SWEEP_BUDGET_FLOOR = 30.0


def _check_scene(scene: Scene) -> None:
    """The periodic method's scope: reciprocating motion and a constant load."""
    if not isinstance(scene.motion, Reciprocating):
        raise ValueError(f"solver: method = 'periodic' needs reciprocating motion, got {scene.motion.kind!r}")
    if scene.Fn_values:
        raise ValueError(
            "solver: method = 'periodic' needs a constant load (use the march for a varying one)"
        )


def _iterate(cycle: Cycle, opts, progress, start=None, form=None) -> tuple[list[PhaseSolution], dict]:  # noqa: ANN001
    """Anderson-accelerated Gauss-Seidel sweeps to the coupled fixed point (docs/theory.md §11.3, eq. (T50)),
    started from the time-parametric sweep, solved here or ``start`` (its solutions, already solved)."""
    ph, hist = cycle.phases, cycle.history
    t0 = time.perf_counter()
    own = None if hist is None else OwnKernels(ph.K_full, hist, ph.scene.material.Einf, form)
    cycle.own = own
    t_own = time.perf_counter() - t0
    t0 = time.perf_counter()
    lattice = own is not None and own.lattice_form
    if lattice:  # a stiff solid: the lattice form (T93) from the relaxed start, docs/theory.md §11.7
        x = np.concatenate([relaxed_pressure(ph, hist).ravel()] * cycle.solved.size)
        t_relaxed = time.perf_counter() - t0
        watch = StallWatch(
            budget=max(SWEEP_BUDGET_FLOOR, SWEEP_BUDGET_FACTOR * cycle.solved.size * t_relaxed)
        )
    else:
        sols = cycle.adopt(start) if start is not None else cycle.sweep(None)[0]
    stats = {
        "timeparametric_time": time.perf_counter() - t0,
        "history_time": t_own,
        "sweeps": 0,
        "change": 0.0,
    }
    stats["lattice_form"] = lattice
    stats["mismatch"] = 0.0 if own is None else float(np.max(own.mismatch, initial=0.0))
    stats["defect"] = 0.0 if own is None else float(np.max(own.defect, initial=0.0))
    if hist is None:  # elastic: no memory, the phases are independent
        return sols, stats
    ph.use_kernels(own.kernels())
    if not lattice:
        x = np.concatenate([p.ravel() for p in _start(sols)])
    hist_x: list = []
    hist_g: list = []
    change = math.inf
    t_sweeps = time.perf_counter()
    for sweep in range(1, opts.max_cycles + 1):
        sols, t_hist = cycle.sweep(x)
        stats["history_time"] += t_hist
        fx = _pressures(sols)
        g = fx - x
        change = float(np.max(np.abs(g))) / max(float(np.max(np.abs(fx))), 1e-300)
        stats["sweeps"], stats["change"] = sweep, change
        log.info("periodic sweep %d: change %.3e", sweep, change)
        if progress is not None:
            progress(sweep, opts.max_cycles, change)
        if change < opts.cycle_tolerance:
            break
        failed = {k for k, s in enumerate(sols) if isinstance(s, PhaseSolution) and s.status not in SOLVED}
        if lattice and (why := watch.stop(sweep, failed, change, time.perf_counter() - t_sweeps)):
            stats["stop"] = why  # (T98): give up, docs/theory.md §11.7
            break
        hist_x.append(x.copy())
        hist_g.append(g.copy())
        x = anderson(hist_x[:-1][-ANDERSON_DEPTH:], hist_g[:-1][-ANDERSON_DEPTH:], x, g)
    stats["converged"] = change < opts.cycle_tolerance
    sols = [_final(ph, k, s) for k, s in enumerate(sols)]
    stats["total_time"] = time.perf_counter() - t0
    return sols, stats


def _final(phases: Phases, k: int, sol: PhaseSolution | Direct) -> PhaseSolution:
    """The reported solution of the last sweep: a direct one checked (``Phases.finish``), a
    contact at the domain edge raised (``ContactEdgeError``)."""
    if isinstance(sol, Direct):
        return phases.finish(k, sol)
    if phases.touched[k]:
        sol.converged = True
        phases._edge(k, sol)
    return sol


def _start(sols: list[PhaseSolution]) -> list[FloatArray]:
    """The starting pressures: the time-parametric ones, a failed phase's replaced by the
    nearest converged phase's (in time order; unchanged if none converged)."""
    ok = [k for k, s in enumerate(sols) if s.converged]
    if not ok:
        return [s.pressure for s in sols]
    return [
        s.pressure if s.converged else sols[min(ok, key=lambda j: abs(j - k))].pressure
        for k, s in enumerate(sols)
    ]


def _pressures(sols: list) -> FloatArray:
    """The solved phases' pressures as one vector (PhaseSolution or Direct)."""
    return np.concatenate([s.pressure.ravel() for s in sols])


def _finalise_status(
    records: list[PhaseRecord],
    fixed_point: bool,
    sweeps: int,
    change: float,
    upstream: list[PhaseRecord] | None = None,
    why: str = "",
) -> None:
    """Flag the phases: a failed own solve keeps its status; if another phase has no solution
    of its discrete problem (a status outside ``SOLVED``), the history is not a solution
    ("history_failed"); if the fixed point was not reached, "periodic_not_reached".

    An ``under_resolved`` phase stays flagged itself, but its field is the unique solution of
    its discrete problem, so the memory it leaves in the other phases is that of the discrete
    coupled problem: those phases are not flagged for it (docs/theory.md §11.3). ``upstream``: the
    phases whose memory these phases see, when not themselves (the lattice, for satellites); ``why``:
    why the sweeps stopped early (``StallWatch.stop``), added to every phase's message."""
    failed = [r for r in (records if upstream is None else upstream) if r.solution.status not in SOLVED]
    for r in records:
        s = r.solution
        if why:
            s.message = f"{s.message}; {why}" if s.message else why
        if not s.converged:
            continue
        if failed:
            s.converged, s.status = False, "history_failed"
            s.message = (
                f"{len(failed)} phases of the cycle failed, so this phase's history is not a solution"
                + (f"; {why}" if why else "")
            )
        elif not fixed_point:
            s.converged, s.status = False, "periodic_not_reached"
            s.message = f"periodic fixed point not reached in {sweeps} sweeps (change {change:.2e})"


def solve_periodic(
    scene: Scene,
    *,
    backend: str = "pyfftw",
    threads: int | None = None,
    progress: Callable[[int, int, float], None] | None = None,
    start: tuple[NDArray[np.float64], list[PhaseSolution]] | None = None,
    form: str | None = None,
) -> xr.Dataset:
    """Exact periodic steady state of a reciprocating scene at its phases (docs/theory.md §11).

    Parameters
    ----------
    scene : Scene
        Reciprocating motion, constant load, phases uniform over one cycle. Uses
        ``[solver] max_cycles`` (most sweeps) and ``cycle_tolerance`` (stop when the
        pressures change by less than this, relative to max p, over a sweep).
    backend, threads :
        As ``engine.solve``.
    progress : callable, optional
        Called as progress(sweep, max_cycles, change) after each sweep.
    start : (wt, solutions), optional
        The time-parametric solutions of this scene's solved phases at ``wt``, on the same grid
        with the same kernels and solver options (the error estimate's coarse time-parametric
        run): the start sweep then takes them instead of solving them again. Ignored unless
        ``wt`` is exactly the lattice's solved phases.
    form : "lattice", "split" or None
        The own kernels' form (docs/theory.md §11.7): None chooses by the lattice defect (T97); a form is
        given where a run must keep that of the run it belongs to (``engine._solve_periodic``).

    Returns
    -------
    xarray.Dataset
        As ``engine.solve``, attrs ``solver_method = "periodic"``, ``sweeps``,
        ``sweep_change``, ``periodic_converged``, the times of the parts (s), the own-kernel form
        (``periodic_form``, ``lattice_defect`` of (T97), ``own_kernel_mismatch`` of (T92)) and
        ``periodic_stop`` (why the sweeps ended: docs/theory.md §11.7, eq. (T98)).
    """
    _check_scene(scene)
    t_start = time.perf_counter()
    mat, mot = scene.material, scene.motion
    surface = surface_of(scene, backend, threads)  # the n x n grid, or a line contact's row of n cells
    n, dx, rows = surface.frame.n, surface.frame.dx, surface.rows
    wt_scene = np.asarray(scene.wt, dtype=float)
    wt, report = phase_lattice(wt_scene, scene.solver.periodic_phases)
    source = mirror_sources(wt, scene.mirrored)
    solved = np.flatnonzero(source < 0)
    phases = Phases(surface, wt[solved], backend)
    history, t_dep = None, 0.0
    if not mat.elastic:
        t0 = time.perf_counter()
        L = lattice_length(n, mot.xi0, dx)
        dep = history_deposits(mat, mot, float(wt[0]), wt.size, solved, dx, L)
        ly = sfft.next_fast_len(2 * rows - 1, real=True)
        history = History(dep, solved, n, dx, surface.solid, ly, source, ny=rows)
        t_dep = time.perf_counter() - t0
    cycle = Cycle(phases, history, source)
    given = None
    if (
        start is not None
        and np.array_equal(np.asarray(start[0]), wt[solved])
        and len(start[1]) == solved.size
    ):
        given = start[1]
    sols, stats = _iterate(cycle, scene.solver, progress, given, form)
    stats["start_reused"] = given is not None and not stats["lattice_form"]
    records: list[PhaseRecord | None] = [None] * wt.size
    # the lattice phases' elastic rows along y = 0, once for the tracks of the lattice and satellites
    rows = None if phases.line is None or history is None else history.track_rows(cycle.P, phases.line.kmax)
    tracks = _tracks(phases, cycle, report[report >= 0], wt, rows)
    for k, i in enumerate(solved):
        Ft, Ft_perp = phases.frame.forces(sols[k].pressure)
        records[i] = PhaseRecord(solution=sols[k], Ft=Ft, track=tracks.get(k), Ft_perp=Ft_perp)
    lattice = [records[i] for i in solved]
    failed = [r for r in lattice if r.solution.status not in SOLVED]  # before the flags below
    fixed = (stats.get("converged", True), stats["sweeps"], stats["change"], None, stats.get("stop", ""))
    _finalise_status(lattice, *fixed)
    for j in np.flatnonzero(source >= 0):
        records[j] = mirrored_record(records[source[j]], float(wt[source[j]]))
    t0 = time.perf_counter()
    off = wt_scene[report < 0]
    flag = lambda recs: _finalise_status(recs, *fixed[:3], upstream=failed, why=fixed[4])  # noqa: E731
    satellites = _satellites(phases, cycle, wt, off, (backend, threads), flag, rows) if off.size else []
    extra = _attrs(scene, phases, stats, t_dep, solved.size, wt.size, history)
    extra.update(satellite_phases=int(off.size), satellite_time=time.perf_counter() - t0)
    x, line = phases.x, phases.line
    X = None if line is None else line.X
    it = iter(satellites)
    out = [records[i] if i >= 0 else next(it) for i in report]
    ds = to_dataset(scene, x, surface.y, out, X=X, extra_attrs=extra)
    ds.attrs["method"] = "exact periodic state in the indenter frame, phase-coupled (docs/theory.md §11)"
    ds.attrs["run_time"] = time.perf_counter() - t_start
    return ds


def _satellites(
    phases: Phases,
    cycle: Cycle,
    wt: FloatArray,
    theta: FloatArray,
    engine: tuple[str, int | None],
    flag: Callable[[list[PhaseRecord]], None],
    E: FloatArray | None = None,
) -> list[PhaseRecord]:
    """The scene's phases ``theta`` off the lattice ``wt``, each solved once the lattice has converged:
    its own time-parametric kernel on its pressure plus the memory of the lattice's hats on the shape
    differences (eq. (T48) with no hat of its own; docs/theory.md §11.5). ``engine``: (backend,
    threads); ``E``: the lattice's ``History.track_rows`` (with a track profile); ``flag`` sets the statuses that follow from the lattice's, on the solved satellites
    before their x-mirrors are copied. Records in ``theta``'s order."""
    backend, threads = engine
    scene = phases.scene
    mat, mot = scene.material, scene.motion
    src = mirror_sources(theta, scene.mirrored)
    todo = np.flatnonzero(src < 0)
    sp = Phases(phases.surface, theta[todo], backend)
    hist = None
    if cycle.history is not None:
        h = cycle.history
        dep = satellite_deposits(mat, mot, float(wt[0]), wt.size, theta[todo], phases.dx, h.L)
        hist = History(dep, np.full(todo.size, -1), phases.n, phases.dx, h.solid, h.ly, cycle.source, ny=h.ny)
        split = [K - hist.self_kernel(k) for k, K in enumerate(sp.K_full)]
        sp.use_kernels(split if cycle.own is None else cycle.own.satellite(todo.size, split, hist))
    line = phases.line
    records: list[PhaseRecord | None] = [None] * theta.size
    for k, i in enumerate(todo):
        start = _lattice_start(cycle, int(np.argmin(np.abs(np.angle(np.exp(1j * (wt - theta[i])))))))
        corr = np.zeros_like(sp.h) if hist is None else hist.correction(k, cycle.P_hat)
        sol = sp.solve(k, corr, final=True, start=start)
        track = None
        if line is not None:
            e_own = None if hist is None else hist.track_rows(sol.pressure[None], line.kmax)[0]
            if cycle.own is not None and cycle.own.lattice_form:  # eq. (T93), docs/theory.md §11.7
                u = cycle.own.track(hist, k, E, line.kmax, e_own)
            else:
                u = line.row(sp.assembler.kernel(k), sol.pressure)
                if hist is not None:
                    u = u + hist.track(k, E, line.kmax, e_own)
            track = line.lab(u, float(mot.xc(theta[i])))
        Ft, Ft_perp = sp.frame.forces(sol.pressure)
        records[i] = PhaseRecord(solution=sol, Ft=Ft, track=track, Ft_perp=Ft_perp)
    flag([records[i] for i in todo])
    for j in np.flatnonzero(src >= 0):
        records[j] = mirrored_record(records[src[j]], float(theta[src[j]]))
    return records


def _lattice_start(cycle: Cycle, near: int) -> PhaseSolution | None:
    """The solution of lattice phase ``near`` as a start (a mirrored phase's: its source's, x-mirrored)."""
    source = int(cycle.source[near])
    row = np.flatnonzero(cycle.solved == (near if source < 0 else source))
    sol = cycle.phases.last[int(row[0])] if row.size else None
    if sol is None or source < 0:
        return sol
    return replace(sol, pressure=sol.pressure[::-1].copy(), contact=sol.contact[::-1].copy())


def _tracks(
    phases: Phases, cycle: Cycle, report: NDArray[np.int64], wt: FloatArray, E: FloatArray | None
) -> dict[int, FloatArray]:
    """The track profiles (lab positions, length) of the solved phases that the report needs (itself
    or as a mirror's source), by solved row: each phase's own kernel on its pressure plus the
    history on the shape differences (eq. (T48)), along y = 0 (``TrackLine``, ``History.track``)."""
    line = phases.line
    if line is None:
        return {}
    source = cycle.source
    rows = {int(np.flatnonzero(cycle.solved == (i if source[i] < 0 else source[i]))[0]) for i in report}
    out = {}
    for k in sorted(rows):
        i = int(cycle.solved[k])
        if cycle.own is not None and cycle.own.lattice_form:  # eq. (T93), docs/theory.md §11.7
            out[k] = line.lab(
                cycle.own.track(cycle.history, k, E, line.kmax, E[i]), float(phases.scene.motion.xc(wt[i]))
            )
            continue
        u = line.row(phases.assembler.kernel(k), cycle.P[i])
        if E is not None:
            u = u + cycle.history.track(k, E, line.kmax, E[i])
        out[k] = line.lab(u, float(phases.scene.motion.xc(wt[i])))
    return out


def _attrs(scene, phases, stats, t_dep, nsolved, nwt, history) -> dict:  # noqa: ANN001
    """The run's numerical settings and the time of its parts (s); a line contact's own attrs."""
    own = {k: v for k, v in phases.surface.attrs().items() if k != "initial"}
    return {
        **phases.frame.attrs(scene, "periodic", phases.backend),
        **own,
        "phases_solved": int(nsolved),
        "phases_mirrored": int(nwt - nsolved),
        "periodic_phases": int(nwt),
        "kernel_setup_time": phases.kernel_time,
        "history_setup_time": t_dep,
        "timeparametric_sweep_time": stats["timeparametric_time"],
        "timeparametric_sweep_reused": int(stats["start_reused"]),
        "history_time": stats["history_time"],
        "sweeps": int(stats["sweeps"]),
        "sweep_change": float(stats["change"]),
        "cycle_tolerance": scene.solver.cycle_tolerance,
        "periodic_converged": int(stats.get("converged", True)),
        "periodic_stop": stats.get("stop", "converged" if stats.get("converged", True) else "max_cycles"),
        "quick_solves": int(phases.quick_count),
        "periodic_form": "lattice (stiff solid, docs/theory.md §11.7)" if stats["lattice_form"] else "split",
        "periodic_start": "relaxed" if stats["lattice_form"] else "timeparametric",
        "own_kernel_mismatch": stats["mismatch"],
        "lattice_defect": stats["defect"],
        "history_lattice": "none (elastic)" if history is None else f"{history.L} x {history.ly}",
        "track_margin": 0.0 if phases.line is None else phases.line.margin,
    }
