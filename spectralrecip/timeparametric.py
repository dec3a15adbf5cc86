"""The time-parametric loop (docs/theory.md §3.1, §4.5, §6) and the choice of its memory kernel's
form (``[solver] memory_form``, §7.7): ``solve_in_form`` runs ``solve_timeparametric`` on the scene's
kind of surface, in the creep form, and with ``"auto"`` again in the relaxation form where the creep
form left phases ``under_resolved``.
"""

from __future__ import annotations

import logging
import time
import warnings
from collections.abc import Callable
from dataclasses import replace

import numpy as np
import xarray as xr

from . import validity
from .failures import ContactEdgeError, failed_mask
from .frame import TrackLine
from .material import Material
from .motion import Reciprocating, Sliding
from .phases import mirror_sources, mirrored_record
from .results import PhaseRecord, record_scene, to_dataset
from .scene import Scene
from .solver import PhaseSolution
from .surface import Surface, surface_of

log = logging.getLogger("spectralrecip.engine")

Progress = Callable[[int, int, PhaseSolution], None] | None


#: a_t (cells) up to which an under_resolved phase is called "just after a reversal" in its message:
#: the flagged phases there (a_t = 1.2 to 1.4 cells at 32 cells) are solved by the exact method
#: (docs/theory.md §7.8, benchmarks/reversal_echo.md)
REVERSAL_CELLS = 2.0


def alternation_note(material: Material, motion: Reciprocating | Sliding, wt: float, dx: float) -> str:
    """What is known about an ``under_resolved`` phase, for its message: the leading-edge relaxation
    length |v| tau_R (fastest relaxation time) in cells (docs/theory.md §7.6), the distance a_t back
    to the last dead point in cells, and, just after a reversal, that the exact method solves such
    phases (§7.8)."""
    tau_R = material.relaxation_times()
    notes = []
    if tau_R:
        ell = abs(float(motion.velocity(wt))) * min(tau_R)
        notes.append(f"here |v| tau_R = {ell / dx:.2g} cells, tau_R = {min(tau_R):.3g} the fastest relaxation time")
    if isinstance(motion, Reciprocating):
        a_t = float(motion.turning_distance(wt)) / dx
        notes.append(f"the last dead point is a_t = {a_t:.3g} cells behind")
        if 0.0 < a_t <= REVERSAL_CELLS:
            notes.append(
                "just after a reversal, where the time-parametric loop can alternate at the front although "
                'the layer is resolved (docs/theory.md §7.8): the exact method = "periodic" solves such phases'
            )
    return f" ({'; '.join(notes)})" if notes else ""


def solve_in_form(
    scene: Scene,
    backend: str,
    threads: int | None,
    progress: Progress,
    _solutions: list | None,
    relax_at: tuple[float, ...] = (),
) -> tuple[xr.Dataset, list[PhaseRecord], Scene, tuple[float, ...]]:
    """The time-parametric loop in the scene's memory form (docs/theory.md §7.7).

    ``memory_form = "auto"``: the creep form, and, if that left phases ``under_resolved`` on a
    half-space grid (not a line contact or a layer), the whole scene again in the relaxation form,
    those phases forced into it (``relax_at``); the relaxation run is kept if fewer of its phases
    failed, else the creep run (the more accurate where the layer is resolved). The warnings of the
    run kept are the ones given; a relaxation run whose contact reaches the domain edge leaves the
    creep run. ``"relaxation"``: that form, with the phases ``relax_at`` forced (the error estimate's
    coarse runs of an "auto" run that switched). Returns the Dataset, its records, the scene in the
    form used, and the forced phases.
    """
    kept = [] if _solutions is not None else None
    forced = relax_at if scene.solver.memory_form == "relaxation" else ()
    creep, caught = _recorded(
        lambda: solve_timeparametric(
            scene, surface_of(scene, backend, threads, forced), backend, progress, kept
        )
    )
    (ds, records), used, note = creep, scene, f"{scene.solver.memory_form} (set)"
    layer = np.asarray(ds["status"].values).astype(str) == "under_resolved"
    if scene.solver.memory_form == "auto":
        note = "creep"
        if layer.any() and not (scene.line or scene.material.thickness is not None):
            forced = tuple(float(w) for w in np.asarray(scene.wt)[layer])
            ds, records, used, kept, caught, note = _try_relaxation(
                scene, (ds, records, kept, caught), forced, backend, threads, progress, _solutions
            )
    for w in caught:  # the kept run's warnings, at the caller of ``engine.solve`` (here, solve, its wrapper)
        warnings.warn(w.message, w.category, stacklevel=4)
    if _solutions is not None:
        _solutions.extend(kept)
    if used.solver.memory_form == "auto":  # the estimate's coarse runs in this run's form, not their own
        used = replace(used, solver=replace(used.solver, memory_form="creep"))
    ds.attrs["memory_form"] = used.solver.kernel_form
    ds.attrs["memory_form_choice"] = note
    if note.startswith("relaxation ("):  # the scene as given: the form is the run's own choice
        record_scene(ds.attrs, scene)
    return ds, records, used, (forced if used.solver.kernel_form == "relaxation" else ())


def _recorded(run: Callable[[], tuple]) -> tuple[tuple, list]:
    """``run()`` and the warnings it raised (recorded, not shown)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = run()
    return out, list(caught)


def _try_relaxation(
    scene: Scene,
    creep: tuple,
    forced: tuple[float, ...],
    backend: str,
    threads: int | None,
    progress: Progress,
    _solutions: list | None,
) -> tuple:
    """The relaxation-form run of an "auto" scene, kept if fewer of its phases failed."""
    ds, records, kept, caught = creep
    bad = int(failed_mask(ds).sum())
    other = replace(scene, solver=replace(scene.solver, memory_form="relaxation"))
    log.info("%d phases under_resolved in the creep form: the relaxation form", len(forced))
    kept_r = [] if _solutions is not None else None
    try:
        (ds_r, records_r), caught_r = _recorded(
            lambda: solve_timeparametric(
                other, surface_of(other, backend, threads, forced), backend, progress, kept_r
            )
        )
    except ContactEdgeError as exc:
        why = f"the relaxation form was tried and its contact reached the edge ({exc})"
        return ds, records, scene, kept, caught, f"creep ({len(forced)} phases under_resolved; {why})"
    bad_r = int(failed_mask(ds_r).sum())
    if bad_r < bad:
        note = f"relaxation ({len(forced)} phases under_resolved in the creep form)"
        return ds_r, records_r, other, kept_r, caught_r, note
    why = f"the relaxation form was tried and left {bad_r} phases failed, no fewer"
    return ds, records, scene, kept, caught, f"creep ({len(forced)} phases under_resolved; {why})"


def solve_timeparametric(
    scene: Scene,
    surface: Surface,
    backend: str,
    progress: Callable[[int, int, PhaseSolution], None] | None,
    _solutions: list | None,
) -> tuple[xr.Dataset, list[PhaseRecord]]:
    """The time-parametric loop on any kind of surface (``surface.Surface``): kernels of the solved
    phases, each phase's contact solve started from the last converged one, its checks and forces,
    the mirrored phases copied (docs/theory.md §3.1, §4.5, §6). Returns the Dataset and the phases'
    records (their solutions, for the error estimate)."""
    mat, mot = scene.material, scene.motion
    frame = surface.frame
    n, dx, x, h = frame.n, frame.dx, frame.x, frame.height
    wt = np.asarray(scene.wt)
    source = mirror_sources(wt, scene.mirrored)
    to_solve = np.flatnonzero(source < 0)
    line = TrackLine.of(scene, n, dx) if scene.output.track else None
    reach = n - 1 if line is None else line.reach
    assembler = surface.kernels(wt[to_solve], reach)
    t_setup = assembler.setup_time
    log.info(
        "time-parametric solve: %d phases (%d solved, %d mirrored), %d cells along x, dx = %.4g (%.3g cells "
        "across 2 a0); kernel set-up %.2f s",
        wt.size,
        to_solve.size,
        wt.size - to_solve.size,
        n,
        dx,
        2.0 * scene.a0 / dx,
        t_setup,
    )
    op = surface.operator()
    records: list[PhaseRecord | None] = [None] * wt.size
    p_prev, d_prev = None, None
    t_start_guess, levels = 0.0, []
    for k, i in enumerate(to_solve):
        t_phase = time.perf_counter()
        start = (p_prev, d_prev)
        if p_prev is None:  # no converged phase yet: this phase's own start (the surface's, [solver] initial)
            p0, d0, levels = surface.initial(scene, float(wt[i]))
            start, t_start_guess = (p0, d0), t_start_guess + time.perf_counter() - t_phase
            if levels:
                log.info("nested start at wt/pi = %.4f: %d coarse grids", wt[i] / np.pi, len(levels))
        K_half = assembler.kernel(k)
        op.set_kernel(K_half, reach, assembler.symmetric)
        sol = op.solve(scene, h, start, scene.solver.tolerance)
        sol.solve_time = time.perf_counter() - t_phase
        if sol.status == "under_resolved":
            sol.message += alternation_note(mat, mot, float(wt[i]), dx)
        frame.check_edge(sol, f"wt = {wt[i]:.4f} rad", scene.grid.half_width)
        Ft, Ft_perp = frame.forces(sol.pressure)  # Ft = int p du/dx dA, u = delta - h in contact
        track = None if line is None else line.lab(line.row(K_half, sol.pressure), mot.xc(wt[i]))
        records[i] = PhaseRecord(solution=sol, Ft=Ft, track=track, Ft_perp=Ft_perp)
        (log.info if sol.status != "converged" else log.debug)(
            "phase %d/%d, wt/pi = %.4f: %s, %d active-set iterations, %d linear, %.3f s",
            k + 1,
            to_solve.size,
            wt[i] / np.pi,
            sol.status,
            sol.iterations,
            sol.linear_iterations,
            sol.solve_time,
        )
        if sol.converged:
            p_prev, d_prev = sol.pressure, sol.penetration
        if progress is not None:
            progress(k, to_solve.size, sol)
    if _solutions is not None:  # before the mirrors: they are records of their own
        _solutions.append((wt[to_solve], [records[i].solution for i in to_solve]))
    for j in np.flatnonzero(source >= 0):
        records[j] = mirrored_record(records[source[j]], float(wt[source[j]]))
    extra = {
        **frame.attrs(scene, "timeparametric", backend),
        "harmonics_evaluated": assembler.harmonics_evaluated,
        "phases_solved": int(to_solve.size),
        "phases_mirrored": int(wt.size - to_solve.size),
        "kernel_setup_time": t_setup,
        "kernels_reused": int(assembler.reused),
        "initial_time": t_start_guess,
        "initial_levels": "; ".join(
            f"{n_c} x {n_c}: {it} active-set iterations{'' if ok else ' (not solved)'}"
            for n_c, it, ok in levels
        )
        or "none",
        **surface.attrs(),
    }
    built = getattr(assembler, "assembler", None)
    if scene.solver.kernel_form == "relaxation" and hasattr(built, "relaxation_phases"):  # theory §7.7
        positive, forms = built.positive_phases, built.relaxation_phases
        extra["memory_form_phases"] = (
            f"relaxation at {int(forms.sum())} of {forms.size} solved phases ({int(positive.sum())} where the "
            f"continuous symbol is positive, {int((forms & ~positive).sum())} forced: under_resolved in the "
            "creep form); the creep form at the others"
        )
    if isinstance(mot, Reciprocating):
        extra["track_margin"] = 0.0 if line is None else line.margin
    ds = to_dataset(scene, x, surface.y, records, X=None if line is None else line.X, extra_attrs=extra)
    validity.add_validity(ds, scene, records, dx)  # recorded and given again by solve_in_form
    return ds, records
