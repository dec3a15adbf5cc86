"""The checks a Scene runs whenever it is built (``Scene.__post_init__``): one-line ``ValueError``s.

From a file, from Python or by ``dataclasses.replace``, a scene gets the same checks and messages:
the types of its parts, its load and phases, the options that need a given motion, method or
geometry (a line contact, a periodic domain), and an explicit grid's resolution.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .indenter import Cylinder, Ellipsoid, HeightMap, Punch, Sphere
from .material import Material
from .motion import Reciprocating, Sliding, Trajectory
from .rough import PeriodicMap, RoughSurface
from .scene_tables import PHASE_TOLERANCE, Grid, Output, Solver, Units, _same_phase
from .validate import check_value

if TYPE_CHECKING:
    from .scene import Scene


def check_scene(scene: Scene) -> None:
    """Every check of a scene, in order (raises ValueError naming the table and key)."""
    _check_types(scene)
    _check_load(scene)
    _check_phases(scene)
    _check_combinations(scene)
    _check_explicit_grid(scene)


def _check_types(scene: Scene) -> None:
    """Each part of the right class, and numbers where numbers belong."""
    parts = {
        "material": (scene.material, Material),
        "indenter": (scene.indenter, Sphere | Ellipsoid | Punch | HeightMap | Cylinder | PeriodicMap),
        "motion": (scene.motion, Reciprocating | Sliding | Trajectory),
        "grid": (scene.grid, Grid),
        "solver": (scene.solver, Solver),
        "output": (scene.output, Output),
        "units": (scene.units, Units),
        "text": (scene.text, str),
    }
    for name, (value, cls) in parts.items():
        if not isinstance(value, cls):
            allowed = getattr(cls, "__name__", None) or " or ".join(c.__name__ for c in cls.__args__)
            raise ValueError(f"scene: {name} must be a {allowed}, got {type(value).__name__} {value!r}")
    check_value("load.Fn", scene.Fn, "number")
    check_value("phases.wt", scene.wt, "number|numbers")
    if scene.Fn_values or scene.Fn_t:
        check_value("load.Fn", scene.Fn_values, "numbers")
        check_value("load.t", scene.Fn_t, "numbers")


def _check_load(scene: Scene) -> None:
    """A positive load; a varying one by the march, within the period, with Fn its mean."""
    if not np.isfinite(scene.Fn) or scene.Fn <= 0:
        raise ValueError(f"load: Fn must be a positive force, got {scene.Fn!r}")
    if not (scene.Fn_values or scene.Fn_t):
        return
    object.__setattr__(scene, "Fn_t", tuple(float(v) for v in scene.Fn_t))
    object.__setattr__(scene, "Fn_values", tuple(float(v) for v in scene.Fn_values))
    tv, fv = np.asarray(scene.Fn_t), np.asarray(scene.Fn_values)
    if tv.size != fv.size or tv.size < 2 or np.any(np.diff(tv) <= 0) or tv[0] < 0:
        raise ValueError("load: a varying load needs increasing times t >= 0 and as many Fn values")
    if np.any(~np.isfinite(fv)) or np.any(fv <= 0):
        raise ValueError("load: every Fn value must be a positive force")
    if scene.solver.method != "march":
        raise ValueError(
            'load: a load varying in time is solved by the exact march: [solver] method = "march"'
        )
    period = scene._period()
    if period is not None and tv[-1] >= period * (1.0 - 1e-12):
        raise ValueError(f"load: the load times t must lie in [0, period = {period:.6g}) of the motion")
    mean = float(np.mean(fv))
    if not math.isclose(scene.Fn, mean, rel_tol=1e-12):
        raise ValueError(
            f"load: with a load varying in time Fn is the mean of the Fn values, {mean!r}, got {scene.Fn!r}"
        )


def _check_phases(scene: Scene) -> None:
    """Finite phases (a single state for steady sliding); field_wt among them."""
    wt = tuple(float(w) for w in np.atleast_1d(scene.wt))
    if not wt or not all(np.isfinite(wt)):
        raise ValueError(f"phases: wt must be a non-empty list of finite phases, got {scene.wt!r}")
    object.__setattr__(scene, "wt", wt)
    if isinstance(scene.motion, Sliding) and len(wt) != 1:
        raise ValueError("phases: steady sliding has a single state; give no [phases]")
    if scene.output.field_wt is not None:
        missing = [w for w in scene.output.field_wt if not _same_phase(np.asarray(wt), w).any()]
        if missing:
            raise ValueError(f"output: field_wt {missing} are not among the scene's phases")


def _check_combinations(scene: Scene) -> None:
    """Options that need a given motion or method."""
    _check_periodic(scene)
    if scene.output.track and isinstance(scene.motion, Sliding):
        raise ValueError("output: track needs a reciprocating motion or a path")
    if isinstance(scene.motion, Trajectory) and scene.solver.method != "march":
        raise ValueError('motion: a path is solved by the exact march only: set [solver] method = "march"')
    if scene.solver.memory_form == "relaxation" and (
        scene.solver.method != "timeparametric"
        or scene.line
        or scene.grid.periodic
        or scene.material.thickness is not None
    ):
        raise ValueError(
            'solver: memory_form = "relaxation" is built for the time-parametric method on an isolated '
            'half-space grid (not a line contact, a layer or a periodic domain) only; use "auto" or "creep"'
        )
    if scene.line:
        _check_line(scene)


def _check_line(scene: Scene) -> None:
    """What a line contact (a cylinder, docs/theory.md §13) supports so far: the three methods (on a
    half-plane or a layer, §13.6, §13.9), a stroke along x, the error estimate (§13.10), no track
    profile."""
    if isinstance(scene.motion, Trajectory) or getattr(scene.motion, "angle", 0.0):
        raise ValueError("motion: a line contact moves along x, across the cylinder's axis: no angle or path")
    if scene.output.track:
        raise ValueError('output: track is not available for a line contact (shape = "cylinder") yet')


def _check_periodic(scene: Scene) -> None:
    """A periodic domain needs a periodic surface, and the reverse; what it does not support."""
    periodic_surface = isinstance(scene.indenter, PeriodicMap)
    if isinstance(scene.indenter, RoughSurface) and not scene.grid.periodic:
        raise ValueError("indenter: a rough surface is periodic: set [grid] periodic = true")
    if not scene.grid.periodic:
        return
    if not periodic_surface:
        raise ValueError(
            f'grid: periodic = true needs a periodic surface ([indenter] shape = "rough" or "map"), '
            f"got shape {scene.indenter.shape!r}"
        )
    if scene.solver.method == "periodic":
        raise ValueError(
            "grid: periodic = true is solved by the time-parametric method or the march: set [solver] "
            'method = "timeparametric" or "march" (the exact periodic method does not support it yet)'
        )
    if scene.solver.method == "march":
        _check_periodic_march(scene)
    if scene.output.track:
        raise ValueError("output: track is not available on a periodic domain (periodic = true)")
    if getattr(scene.motion, "angle", 0.0):
        raise ValueError(
            "motion: angle must be 0 on a periodic domain (the stroke runs along the lattice's x)"
        )


def _check_periodic_march(scene: Scene) -> None:
    """The march on a periodic domain: a reciprocating stroke, uniform phases on its steps."""
    if not isinstance(scene.motion, Reciprocating):
        raise ValueError("motion: the march on a periodic domain needs a reciprocating motion")
    wt = np.asarray(scene.wt)
    m = wt.size
    offsets = np.sort(np.mod(wt - wt[0], 2.0 * np.pi))
    uniform = np.allclose(offsets, 2.0 * np.pi * np.arange(m) / m, rtol=0, atol=PHASE_TOLERANCE)
    steps = scene.solver.steps_per_cycle
    if not uniform or (steps is not None and steps % m):
        raise ValueError(
            "solver: the march on a periodic domain reports phases on its steps: give uniform "
            "[phases] n and steps_per_cycle a multiple of it"
        )


def _check_explicit_grid(scene: Scene) -> None:
    """An explicit grid (n, dx) must resolve and hold the E0-Hertz contact, as a cells grid must."""
    g = scene.grid
    if g.n is None or g.periodic:
        return
    a0 = scene.a0
    cells, half = 2.0 * a0 / g.dx, (g.n // 2) * g.dx / a0
    if cells < g.minimum:
        raise ValueError(
            f"grid: dx = {g.dx!r} gives {cells:.3g} cells across the contact diameter 2 a0 = {2 * a0:.4g}; "
            f"at least {g.minimum:g} are needed"
        )
    if half <= 0.5:
        raise ValueError(
            f"grid: n = {g.n!r}, dx = {g.dx!r} give a domain half-width of {half:.3g} a0; more than 0.5 a0 "
            "is needed (the contact reaches ~a0 at the dead points)"
        )
