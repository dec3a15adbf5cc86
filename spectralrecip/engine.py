"""The time-parametric engine: scene -> kernels -> contact solve per phase -> Dataset."""

from __future__ import annotations

import functools
import logging
import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np
import xarray as xr
from threadpoolctl import threadpool_limits

from .convolution import compute_threads
from .error_estimate import add_error_estimate
from .failures import failed_mask, warn_if_coarse, warn_if_failed
from .march import march
from .periodic import solve_periodic
from .periodic_domain import solve_periodic_domain
from .periodic_march import march_periodic_domain
from .phases import LATTICE_MAX, phase_error, refined_lattice, stiff_lattice
from .results import record_scene
from .scene import Scene
from .solver import PhaseSolution
from .surface import Surface, initial_pressure, surface_of  # noqa: F401  (initial_pressure: re-exported)
from .timeparametric import solve_in_form

log = logging.getLogger(__name__)


def _threads_together(func: Callable[..., xr.Dataset]) -> Callable[..., xr.Dataset]:
    """Run ``func`` with the BLAS threads (dense LU, eigenvalues, Cholesky) set to the FFT threads
    (``convolution.compute_threads``): left to itself OpenBLAS starts one thread per core inside every
    dense solve, which on a machine already busy made a 400-cell LU 100x slower (measured: 0.28 s
    against 2.8 ms with one thread, 2 cores, load 5)."""

    @functools.wraps(func)  # one frame more between the caller and the warnings: their stacklevels count it
    def wrapper(*args: Any, threads: int | None = None, **kw: Any) -> xr.Dataset:
        with threadpool_limits(limits=compute_threads(threads), user_api="blas"):
            return func(*args, threads=threads, **kw)

    return wrapper


@_threads_together
def solve(
    scene: Scene,
    *,
    backend: str = "pyfftw",
    threads: int | None = None,
    progress: Callable[[int, int, PhaseSolution], None] | None = None,
    _solutions: list | None = None,
    _start: tuple[np.ndarray, list[PhaseSolution]] | None = None,
    _relax_at: tuple[float, ...] = (),
    _periodic_form: str | None = None,
) -> xr.Dataset:
    """Solve a scene at all its phases and return the results as an xarray.Dataset.

    ``[solver] method = "march"`` selects the exact time march (``march.march``),
    ``"periodic"`` the exact periodic state in the indenter frame (``periodic.solve_periodic``,
    docs/theory.md §11; with the error estimate on, its lattice is doubled while the estimated
    phase-interpolation error exceeds ``[solver] phase_tolerance``, §11.4; ``progress`` then starts
    again for each lattice) instead of the time-parametric method, whose one loop runs on the
    scene's kind of surface (``surface.surface_of``: the isolated grid or a line contact's row). A
    periodic domain (``[grid] periodic``) is solved on its lattice (``periodic_domain``, the march
    ``periodic_march``; docs/theory.md §14). Only what the scene asks for is computed: its phases
    (with ``[solver] mirror``, a phase half a cycle after a solved one is its mirror image, not
    solved again), no harmonics for an elastic material, the track profile only with ``[output] track``.

    Parameters
    ----------
    scene : Scene
        From ``load_scene``.
    backend : {"pyfftw", "numpy"}
        FFT library of the contact convolution.
    threads : int, optional
        Threads of the FFTs (FFTW) and of the dense linear algebra (BLAS, set together through
        threadpoolctl); default pyfftw's (1 unless PYFFTW_NUM_THREADS is set).
    progress : callable, optional
        Called as progress(i, n, solution) after each solved phase (n = phases to solve);
        for the march, progress(k, max_cycles, change) after each cycle k, ``change`` the
        relative change of the history state over that cycle (``march.march``).

    Raises
    ------
    ContactEdgeError
        If the contact reaches the edge of the domain at some phase.

    Warns
    -----
    ConvergenceWarning
        If some phases failed (``status`` other than "converged"), naming them (wt/pi and status).

    Notes
    -----
    ``_solutions`` and ``_start`` are the error estimate's (internal): a time-parametric run appends
    (solved phases' wt, their PhaseSolutions) to ``_solutions``; a periodic run takes such a pair as
    ``_start`` instead of solving its own time-parametric start sweep (``periodic.solve_periodic``);
    ``_relax_at``, the phases an "auto" run forced into the relaxation form, for its coarse runs
    (``timeparametric.solve_in_form``); ``_periodic_form``, the own kernels' form of a periodic run
    (docs/theory.md §11.7), for its estimate's runs.
    """
    t_start = time.perf_counter()
    rerun = _rerun(backend, threads)
    if scene.grid.periodic:  # a periodic surface on its own lattice (docs/theory.md §14)
        march_it = scene.solver.method == "march"
        domain = march_periodic_domain if march_it else solve_periodic_domain
        ds, records = domain(scene, threads=threads, progress=progress)
        label = "march, periodic domain" if march_it else "periodic domain"
        if scene.solver.error_estimate:  # the coarse lattice: the surface's band below its Nyquist
            add_error_estimate(ds, scene, rerun)
    elif scene.solver.method == "periodic":
        ds, label = (
            _solve_periodic(
                scene, backend=backend, threads=threads, progress=progress, start=_start, form=_periodic_form
            ),
            "periodic",
        )
    elif scene.solver.method == "march":
        ds, label = _solve_march(scene, rerun, backend=backend, threads=threads, progress=progress), "march"
    else:
        ds, records, used, forced = solve_in_form(scene, backend, threads, progress, _solutions, _relax_at)
        label = "line contact" if scene.line else ""
        if scene.solver.error_estimate:  # its coarse runs in the form used here, the same phases forced
            add_error_estimate(ds, used, _rerun(backend, threads, forced) if forced else rerun)
    ds.attrs["run_time"] = time.perf_counter() - t_start
    log.info("solved %d phases in %.2f s", ds.sizes["wt"], ds.attrs["run_time"])
    what = f"solve ({label})" if label else "solve"
    warn_if_failed(ds, what, stacklevel=3)
    if not scene.grid.periodic:  # a rough contact is many patches: its size is no resolution test
        warn_if_coarse(ds, what, stacklevel=3)
    return ds


def _solve_march(scene: Scene, rerun: Callable[..., xr.Dataset], **kw: Any) -> xr.Dataset:
    """``[solver] method = "march"``: ``march.march`` with the scene's options, then the error estimate."""
    opts = scene.solver
    ds = march(
        scene,
        steps_per_cycle=opts.steps_per_cycle,
        max_cycles=opts.max_cycles,
        cycle_tolerance=opts.cycle_tolerance,
        start=opts.start,
        **kw,
    )
    if opts.error_estimate:
        add_error_estimate(ds, scene, rerun)
    return ds


def _solve_periodic(scene: Scene, **kw: Any) -> xr.Dataset:
    """``[solver] method = "periodic"``: ``periodic.solve_periodic``, then the error estimate; with the
    estimate and no ``periodic_phases`` set, the lattice doubled while the estimated phase-interpolation
    error of mu exceeds ``phase_tolerance`` of max |mu| (``phases.refined_lattice``, docs/theory.md §11.4).
    The own kernels' form the first run chose (§11.7) is kept by the refined lattices and by the
    estimate's runs, so that no difference the estimate takes spans the two forms."""
    ds = solve_periodic(scene, **kw)
    kw["form"] = "lattice" if str(ds.attrs["periodic_form"]).startswith("lattice") else "split"
    rerun = _rerun(kw["backend"], kw["threads"], periodic_form=kw["form"])
    steps = [int(ds.attrs["periodic_phases"])]
    given = scene
    ds, scene = _stiff_refined(ds, scene, steps, kw)
    if not scene.solver.error_estimate:
        ds.attrs["periodic_lattices"] = " -> ".join(map(str, steps))
        ds.attrs["phase_tolerance_met"] = "not estimated (error_estimate = false)"
        if scene is not given:
            record_scene(ds.attrs, given)
        return ds
    rerun = _memoised(rerun)
    add_error_estimate(ds, scene, rerun)
    while (lattice := refined_lattice(ds, given.solver)) is not None:
        finer = replace(scene, solver=replace(scene.solver, periodic_phases=lattice))
        log.info("periodic: phase error above phase_tolerance, lattice %d -> %d phases", steps[-1], lattice)
        refined = solve_periodic(finer, **kw)
        add_error_estimate(refined, finer, rerun)
        steps.append(lattice)
        if failed_mask(refined).sum() > failed_mask(ds).sum():  # keep the lattice whose phases solved
            ds.attrs["periodic_refinement"] = (
                f"{lattice} phases tried: {int(failed_mask(refined).sum())} phases failed there; "
                f"the {steps[-2]}-phase result is kept"
            )
            break
        ds = refined
    ds.attrs["periodic_lattices"] = " -> ".join(map(str, steps))
    ds.attrs["phase_tolerance_met"] = _tolerance_note(ds, given.solver)
    record_scene(ds.attrs, given)
    return ds


def _stiff_refined(
    ds: xr.Dataset, scene: Scene, steps: list[int], kw: dict[str, Any]
) -> tuple[xr.Dataset, Scene]:
    """A stiff solid's lattice-form run repeated on twice the phases while its own kernel leaves
    phases ``oscillatory`` or ``indefinite`` (``phases.stiff_lattice``, docs/theory.md §11.7); the
    run with fewer failed phases kept, and the scene it was solved with (its lattice set)."""
    opts = scene.solver  # the lattice automatic, as given
    while (lattice := stiff_lattice(ds, opts)) is not None:
        finer = replace(scene, solver=replace(scene.solver, periodic_phases=lattice))
        log.info("periodic: stiff solid, own kernel too soft at %d phases: %d phases", steps[-1], lattice)
        refined = solve_periodic(finer, **kw)
        steps.append(lattice)
        if failed_mask(refined).sum() >= failed_mask(ds).sum():
            ds.attrs["periodic_refinement"] = (
                f"{lattice} phases tried (stiff solid): {int(failed_mask(refined).sum())} phases failed "
                f"there; the {steps[-2]}-phase result is kept"
            )
            break
        ds, scene = refined, finer
    return ds, scene


def _tolerance_note(ds: xr.Dataset, solver: Any) -> str:
    """Whether the kept lattice meets ``phase_tolerance``: "yes", or why not (its estimate)."""
    err = phase_error(ds)
    if solver.periodic_phases is not None:
        return f"not sought: periodic_phases set (estimate {err:.3g} of max |mu|)"
    if not np.isfinite(err):
        return "unknown: no phase has an estimate"
    if err <= solver.phase_tolerance:
        return "yes"
    if failed_mask(ds).any():
        why = "a failed phase"
    elif "periodic_refinement" in ds.attrs:  # a finer lattice was tried and not kept
        why = "a finer lattice had more failed phases: periodic_refinement"
    else:
        why = f"the largest lattice, {LATTICE_MAX} phases"
    return f"no: estimate {err:.3g} of max |mu| at {int(ds.attrs['periodic_phases'])} phases ({why})"


def _rerun(
    backend: str, threads: int | None, relax_at: tuple[float, ...] = (), periodic_form: str | None = None
) -> Callable[..., xr.Dataset]:
    """``solve`` with this run's backend and threads (the error estimate's runs), which takes the
    estimate's internal ``_solutions`` and ``_start`` (``shares_sweep``); with ``relax_at``, the phases
    forced into the relaxation form (a time-parametric run's in that form; ignored by the others);
    with ``periodic_form``, the periodic method's own-kernel form (a periodic run's; §11.7)."""
    rerun = functools.partial(
        solve, backend=backend, threads=threads, _relax_at=relax_at, _periodic_form=periodic_form
    )
    rerun.shares_sweep = True
    return rerun


def _memoised(rerun: Callable[..., xr.Dataset]) -> Callable[..., xr.Dataset]:
    """``rerun`` that solves each scene once (plain reruns, keyed by the scene's values): a refined
    periodic lattice's grid part is the previous estimate's run at twice the phases."""
    done: dict[str, xr.Dataset] = {}

    def solve_once(scene: Scene, **kw: Any) -> xr.Dataset:
        if kw:
            return rerun(scene, **kw)
        key = scene.to_toml()
        if key not in done:
            done[key] = rerun(scene)
        return done[key]

    solve_once.shares_sweep = getattr(rerun, "shares_sweep", False)
    return solve_once
