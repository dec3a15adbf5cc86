"""The total a posteriori error of a result: its discretisation part and its method's modelling part.

Every solve (``[solver] error_estimate = true``, the default) gets, per phase, for
mu, the penetration and the contact area (docs/theory.md §12):

- ``<name>_error_grid``, the discretisation error: the difference against the same
  scene by the same method on cells twice as large (time steps twice as long for the
  march), half its rms over the phases where the two grids happen to cross, the
  solver's residual and round-off, and for the area its edges' uncertainty
  ``contact_area_edge_error`` (half a cell per end of a row known only to its cell, §6.8,
  (T105); a line contact: half a cell's width, docs/theory.md §13.10; on
  a periodic domain the coarse lattice carries the surface's waves longer than two of its
  cells: shorter ones are lost there, and their loss is counted in this part);
- ``<name>_error_method``, the method's modelling error:

  * time-parametric (constant shape at each phase): the difference between the
    time-parametric and the exact periodic solution (``method = "periodic"``) on the
    coarse grid, where both solved (the difference is set by the memory, not the
    grid: its largest value changes by 0.5% from 16 to 32 cells in the paper's case);
    zero where the method is exact (an elastic solid, steady sliding); on a periodic domain
    (a rough surface, §14) the exact reference is the march on the coarse lattice; a line
    contact takes it on its own row (there its method error changes with the cells near the
    reversals, and the periodic run costs about two loops: docs/theory.md §13.10, (T100));
  * periodic: the phase-interpolation error, twice the difference against twice as many
    phases on the coarse grid (Richardson's estimate of the coarser run's error for a
    first-order interpolation, an upper bound for the measured orders 1 to 2);

  both taken at each phase as the largest of the phase and its two neighbours in
  phase (a difference that changes sign between two phases still has an error there);
  * march: none beyond the grid part, whose coarse run also halves the steps
    (unless ``steps_per_cycle`` is fixed: then the time-step error is not covered);

- ``<name>_error``, the total: the sum of the two parts.

A part that cannot be estimated (the coarse grid too coarse, a scene outside the
periodic method's scope, a phase failed in either run) is NaN, and so is the total
there: the attrs ``error_estimate_grid`` and ``error_estimate_method`` say why.
"""

from __future__ import annotations

import logging
import warnings
from collections.abc import Callable
from dataclasses import replace

import numpy as np
import xarray as xr

from . import validity
from .failures import ContactEdgeError, ConvergenceWarning, ResolutionWarning, failed_mask
from .motion import Sliding
from .phases import uniform_phases
from .scene import Scene
from .units import combine

log = logging.getLogger(__name__)

#: the quantities that carry an error estimate
NAMES = ("mu", "penetration", "contact_area")
#: what each method's modelling error is called, in the CLI and the long names (the march has
#: none of its own: its time step is halved with the cells, in the grid part)
METHOD_PART = {
    "timeparametric": "time-parametric approximation",
    "periodic": "phase interpolation",
}

#: the cycle tolerance of the periodic run that estimates a time-parametric run's modelling error
#: (its sweeps stop when the pressures change by less than this of max p: 1e-3 moves mu by ~1e-8
#: in the paper's case at 16 cells, against a modelling error of 1.8e-2)
ESTIMATE_CYCLE_TOLERANCE = 1e-3

#: solve(scene) as the run being estimated (its backend and threads); with an attribute
#: ``shares_sweep`` true, also solve(scene, _solutions=...) and solve(scene, _start=...) (``engine.solve``)
Rerun = Callable[..., xr.Dataset]


def add_error_estimate(ds: xr.Dataset, scene: Scene, rerun: Rerun) -> None:
    """Add ``<name>_error`` (total), ``<name>_error_grid`` and ``<name>_error_method`` to ``ds``.

    ``rerun`` solves a scene (the same backend and threads as ``ds``). Units: those of the quantity (1, length, length^2).
    """
    method = str(ds.attrs.get("solver_method", scene.solver.method))
    coarse_scene = _coarse(scene)
    # a time-parametric coarse run keeps its solutions: the periodic run of the method part starts from
    # them instead of solving the same time-parametric sweep again (same grid, kernels and options)
    kept: list = []
    coarse, grid_note = (
        _run(coarse_scene, rerun, _solutions=kept)
        if method == "timeparametric" and getattr(rerun, "shares_sweep", False)
        else _run(coarse_scene, rerun)
    )
    if coarse is not None and scene.grid.periodic:
        grid_note += "; the coarse lattice keeps the surface's waves longer than two of its cells"
    grid = _grid_part(ds, _in_this_frame(coarse, coarse_scene, scene))
    start = kept[0] if kept else None
    model, model_note = _method_part(ds, scene, (coarse_scene, coarse), method, rerun, start)
    units = {"mu": "1", "penetration": scene.units.length, "contact_area": combine((scene.units.length, 2))}
    units = {
        name: ds[name].attrs.get("units", unit) for name, unit in units.items()
    }  # a line's width: length
    what = f"{METHOD_PART[method]} error" if method in METHOD_PART else "time-step error (in the grid part)"
    for name in NAMES:
        total = grid[name] + model[name]
        ds[f"{name}_error_grid"] = (
            ("wt",),
            grid[name],
            {"units": units[name], "long_name": f"discretisation error of {name} (grid halving + residual)"},
        )
        ds[f"{name}_error_method"] = (
            ("wt",),
            model[name],
            {"units": units[name], "long_name": f"{what} of {name} ({method} method)"},
        )
        ds[f"{name}_error"] = (
            ("wt",),
            total,
            {"units": units[name], "long_name": f"total estimated error of {name} (grid + {what})"},
        )
    given = np.isfinite(ds["mu_error"].values)
    note = "total = grid + method"
    if not given.all():
        note += (
            f"; {int((~given).sum())} of {given.size} phases have no estimate (NaN: the phase failed in "
            "this run or in a run of the estimate)"
        )
    ds.attrs["error_estimate"] = f"{note} (grid: {grid_note}; method: {model_note})"
    ds.attrs["error_estimate_grid"] = grid_note
    ds.attrs["error_estimate_method"] = model_note
    log.info("error estimate: %s; grid: %s; method: %s", note, grid_note, model_note)


def _coarse(scene: Scene) -> Scene | str:
    """The same scene on cells twice as large, with no fields or estimate (or why there is none).
    On a periodic domain the surface is the lattice: its coarse lattice keeps the surface's Fourier
    modes below its Nyquist wavenumber (``PeriodicMap.coarsened``)."""
    try:
        cells = (
            {"indenter": scene.indenter.coarsened()}
            if scene.grid.periodic
            else {"grid": scene.grid.coarsened()}
        )
        return _bare(replace(scene, **cells))
    except ValueError as exc:  # e.g. too few cells to halve
        return f"not available: {exc}"


def _bare(scene: Scene) -> Scene:
    """The same scene with no fields, track or estimate: a run of the estimate on the scene's own grid."""
    return replace(
        scene,
        solver=replace(scene.solver, error_estimate=False),
        output=replace(scene.output, fields=(), track=False, field_wt=None),
        text="",
    )


def _in_this_frame(coarse: xr.Dataset | None, coarse_scene: Scene | str, scene: Scene) -> xr.Dataset | None:
    """The coarse run with its penetration measured from this surface's lowest point: a periodic
    domain's coarse surface is measured from its own (``PeriodicMap.coarsened``)."""
    if coarse is None or not scene.grid.periodic or isinstance(coarse_scene, str):
        return coarse
    return coarse.assign(penetration=coarse["penetration"] + coarse_scene.indenter.datum)


def _run(scene: Scene | str, rerun: Rerun, **kw) -> tuple[xr.Dataset | None, str]:  # noqa: ANN003
    """``rerun(scene, **kw)`` with its warnings silenced (the caller's run has warned), or None and why."""
    if isinstance(scene, str):
        return None, scene
    note = "difference against cells twice as large + half its rms + residual + round-off"
    try:
        with warnings.catch_warnings():  # failed phases: NaN and the note
            warnings.simplefilter("ignore", validity.ValidityWarning)
            warnings.simplefilter("ignore", ConvergenceWarning)
            warnings.simplefilter("ignore", ResolutionWarning)  # the coarse grid: the caller's run has warned
            return rerun(scene, **kw), note
    except (ContactEdgeError, ValueError, np.linalg.LinAlgError) as exc:
        return None, f"not available: {exc}"


def _difference(a: xr.Dataset, b: xr.Dataset | None, name: str, guard: str = "rms") -> np.ndarray:
    """|a - b| per phase where both solved (NaN elsewhere), guarded against crossings.

    A phase where the two runs happen to cross still has an error. ``guard = "rms"``
    adds half the rms over the phases (the grid part: its difference has no phase
    structure to lean on); ``"neighbours"`` takes the largest difference of the phase
    and its neighbours in phase (the method part: a smooth function of the phase that
    changes sign between phases; the cycle wraps when the phases cover it uniformly).
    """
    diff = np.full(a.sizes["wt"], np.nan)
    if b is None:
        return diff
    ok = ~failed_mask(a) & ~failed_mask(b)
    diff[ok] = np.abs(a[name].values - b[name].values)[ok]
    if guard == "rms":
        return diff + (0.5 * np.sqrt(np.mean(diff[ok] ** 2)) if ok.any() else np.nan)
    wraps = uniform_phases(np.asarray(a["wt"].values))
    padded = np.concatenate([diff[-1:] if wraps else [np.nan], diff, diff[:1] if wraps else [np.nan]])
    with warnings.catch_warnings():  # all-NaN neighbourhoods stay NaN
        warnings.simplefilter("ignore", RuntimeWarning)
        near = np.nanmax(np.stack([padded[:-2], padded[1:-1], padded[2:]]), axis=0)
    return np.where(ok, near, np.nan)


def _grid_part(ds: xr.Dataset, coarse: xr.Dataset | None) -> dict[str, np.ndarray]:
    """The discretisation error per quantity (docstring of the module).

    The residual: the contact cells' largest |gap| plus the complementarity, both in
    units of the penetration scale delta0 (a0^2/R for a sphere: ``linear_residual``,
    ``complementarity``), is a penetration error
    of that size, and a relative error of its ratio to the penetration for mu and the
    area. Round-off: 1e-14 of the quantity's scale (delta0/a0 for mu, the edge slope).
    """
    scale = float(ds.attrs["delta0"])
    resid = (ds["linear_residual"].values + ds["complementarity"].values) * scale
    rel = resid / np.maximum(np.abs(ds["penetration"].values), 1e-300)
    out = {}
    for name in NAMES:
        value = np.abs(ds[name].values)
        est = _difference(ds, coarse, name) + (resid if name == "penetration" else rel * value)
        out[name] = est + 1e-14 * (scale / float(ds.attrs["a0"]) if name == "mu" else value)
    out["contact_area"] = out["contact_area"] + ds["contact_area_edge_error"].values  # docs/theory.md §6.8
    return out


def _method_part(
    ds: xr.Dataset,
    scene: Scene,
    coarse: tuple[Scene | str, xr.Dataset | None],
    method: str,
    rerun: Rerun,
    start: tuple | None = None,
) -> tuple[dict[str, np.ndarray], str]:
    """The modelling error per quantity and its note (docstring of the module); ``start``: the coarse
    time-parametric run's (wt, solutions), the periodic run's start sweep."""
    nan = {name: np.full(ds.sizes["wt"], np.nan) for name in NAMES}
    if method == "march":
        return {name: np.zeros(ds.sizes["wt"]) for name in NAMES}, _march_steps_note(ds, coarse[1])
    if method == "timeparametric" and (scene.material.elastic or isinstance(scene.motion, Sliding)):
        return {name: np.zeros(ds.sizes["wt"]) for name in NAMES}, (
            "none: the time-parametric method is exact for an elastic solid and for steady sliding"
        )
    coarse_scene, coarse_ds = coarse
    if method == "timeparametric" and ds.attrs.get("geometry") == "line":
        # a row: the exact periodic run on the row itself, where the method error is asked for
        # (it changes with the cells near the reversals, docs/theory.md §13.10, (T100))
        coarse_scene, coarse_ds, start = _bare(scene), ds, None
    if coarse_ds is None or isinstance(coarse_scene, str):
        return nan, "not available: no coarse-grid run"
    try:
        other, words = _reference(scene, coarse_scene, coarse_ds, method)
    except ValueError as exc:  # the scene checks refuse the reference for this scene
        return nan, f"not available: {exc}"
    run, note = _run(other, rerun, _start=start) if start is not None else _run(other, rerun)
    if run is None:
        return nan, note
    # the periodic run has the coarser phases of the two: Richardson's estimate of its error is twice
    # the difference for a first-order interpolation (an upper bound for the measured orders 1 to 2)
    factor = 2.0 if method == "periodic" else 1.0
    guarded = {name: factor * _difference(coarse_ds, run, name, guard="neighbours") for name in NAMES}
    return guarded, words + ", the largest of each phase and its two neighbours"


def _march_steps_note(ds: xr.Dataset, coarse_ds: xr.Dataset | None) -> str:
    """The march's method part is in its grid part only where the coarse run took longer steps."""
    steps = ds.attrs.get("steps_per_cycle")
    coarse_steps = None if coarse_ds is None else coarse_ds.attrs.get("steps_per_cycle")
    if steps is not None and coarse_steps is not None and int(coarse_steps) >= int(steps):
        return (
            f"the time-step error is not covered (the coarse run took {int(coarse_steps)} steps per cycle, "
            f"this one {int(steps)}: steps_per_cycle fixed, or the step count's floor)"
        )
    return "none beyond the grid part (its coarse run also takes longer time steps)"


def _reference(scene: Scene, coarse_scene: Scene, coarse_ds: xr.Dataset, method: str) -> tuple[Scene, str]:
    """The method part's reference run on the coarse grid, and what it is (ValueError where the
    scene checks, which run when the reference scene is built, refuse it: e.g. the march on a
    periodic domain, whose phases must fall on its steps)."""
    if method == "periodic":
        lattice = 2 * int(coarse_ds.attrs["periodic_phases"])
        other = replace(coarse_scene, solver=replace(coarse_scene.solver, periodic_phases=lattice))
        return other, f"twice the difference against {lattice} phases (spacing halved) on the coarse grid"
    if scene.grid.periodic:  # the exact method on a periodic domain is the march (§14.6)
        other = replace(coarse_scene, solver=replace(coarse_scene.solver, method="march"))
        return other, "difference from the exact march (method = 'march') on the coarse lattice"
    # an estimate needs two digits: the periodic fixed point to 10x the default cycle tolerance
    # (the exact method in its own kernel form: the relaxation form is the time-parametric one's)
    opts = replace(
        coarse_scene.solver, method="periodic", cycle_tolerance=ESTIMATE_CYCLE_TOLERANCE, memory_form="auto"
    )
    where = "this row" if coarse_scene.grid == scene.grid else "the coarse grid"
    return replace(coarse_scene, solver=opts), (
        f"difference from the exact periodic solution (method = 'periodic') on {where}"
    )
