"""Scene files (TOML) and their validation: everything a run needs, checked once.

A scene has the tables ``[material]``, ``[indenter]``, ``[motion]``, ``[load]``
and optionally ``[phases]``, ``[grid]``, ``[solver]``, ``[output]``, ``[units]``;
the keys are the Python names (see ``cases/putignano2016.toml``). Units are the
user's own consistent set, recorded as given in ``[units]``.
"""

from __future__ import annotations

import math
import numbers
import tomllib
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from .indenter import Cylinder, Ellipsoid, HeightMap, Indenter, Punch, Sphere, Turned, indenter_from_dict
from .material import Material
from .motion import Motion, Reciprocating, Sliding, Trajectory, motion_from_dict
from .rough import PeriodicMap, RoughSurface
from .tuning import DENSE_FIRST, DENSE_LIMIT, INEXACT_TOLERANCE, STEP_CELLS, SUBCELLS
from .validate import check_scene_dict, check_table, check_value

FIELDS = ("pressure", "displacement", "contact")
DEFAULT_SCENE = "putignano2016.toml"
#: two phases closer than this (rad) are the same phase, everywhere: ``[output] field_wt``
#: against the scene's phases, a phase and the one half a cycle earlier (``phases.mirror_sources``),
#: the march's reported phases against its time steps
PHASE_TOLERANCE = 1e-9
#: ``[solver] method``: the time-parametric loop, the exact lab march, the exact periodic state
#: in the indenter frame (docs/theory.md §11)
METHODS = ("timeparametric", "march", "periodic")
#: the ``[solver]`` tuning options (their defaults and measurements: ``spectralrecip.tuning``)
TUNING = ("step_cells", "subcells", "dense_first", "inexact_tolerance")


def _same_phase(a: np.ndarray | float, b: np.ndarray | float) -> np.ndarray:
    """Elementwise: are the phases a and b (rad, not reduced mod 2 pi) the same, within PHASE_TOLERANCE?"""
    return np.abs(np.asarray(a) - np.asarray(b)) <= PHASE_TOLERANCE


@dataclass(frozen=True)
class Grid:
    """Contact domain: ``cells`` across the Hertz diameter 2 a0 and ``half_width`` in a0, or ``n`` and ``dx``;
    or, with ``periodic``, the lattice of a periodic surface (one period, no padding: docs/theory.md §14)."""

    cells: float = 32.0
    half_width: float = 1.5
    n: int | None = None
    dx: float | None = None
    #: fewest cells across 2 a0 accepted (MIN_CELLS; the error estimate's coarse grid goes lower)
    minimum: float = field(default=8.0, repr=False, compare=False)
    periodic: bool = False

    def __post_init__(self) -> None:
        check_table("grid", {"cells": self.cells, "half_width": self.half_width, "n": self.n, "dx": self.dx})
        check_table("grid", {"periodic": self.periodic})
        if self.periodic and (self.n is not None or self.dx is not None):
            raise ValueError(
                "grid: with periodic = true the grid is the periodic surface's lattice: give no n or dx "
                "(the rough surface's n and period, or the map's shape and spacing, set it)"
            )
        if self.n is not None or self.dx is not None:
            if self.n is None or self.dx is None:
                raise ValueError("grid: give both n and dx, or neither")
            if int(self.n) != self.n or self.n < 3 or self.n % 2 == 0:
                raise ValueError(f"grid: n must be an odd integer >= 3 (centred grid), got {self.n!r}")
            if not np.isfinite(self.dx) or self.dx <= 0:
                raise ValueError(f"grid: dx must be a positive length, got {self.dx!r}")
        if not np.isfinite(self.cells) or self.cells < self.minimum:
            raise ValueError(
                f"grid: cells = {self.cells!r}: at least {self.minimum:g} cells across the contact "
                "diameter 2 a0 are needed (16 for ~1% in mu, 32 for ~0.2%: README, error against run time)"
            )
        if not np.isfinite(self.half_width) or self.half_width <= 0.5:
            raise ValueError(f"grid: half_width (in a0) must be > 0.5, got {self.half_width!r}")

    def coarsened(self) -> Grid:
        """The same domain with cells twice as large (for the error estimate)."""
        if self.n is not None and self.dx is not None:
            return replace(self, n=2 * math.ceil((self.n // 2) / 2) + 1, dx=2.0 * self.dx, minimum=2.0)
        return replace(self, cells=self.cells / 2.0, minimum=2.0)

    def resolve(self, a0: float) -> tuple[int, float]:
        """Odd cell count n (per side) and cell size dx for Hertz radius a0."""
        if self.n is not None and self.dx is not None:
            return int(self.n), float(self.dx)
        dx = 2.0 * a0 / self.cells
        return 2 * math.ceil(self.half_width * a0 / dx) + 1, dx


@dataclass(frozen=True)
class Solver:
    """Contact solver options: linear-solve tolerance, active-set iteration and time caps (s per phase).

    The numerical tuning options (``spectralrecip.tuning``, each default with its measurement):
    ``step_cells`` (the march's largest move per step, cells), ``subcells`` (the time-parametric
    trail's sub-lattice, h = dx / subcells), ``dense_first`` (contact sets of up to this many cells
    solved by LU) and ``inexact_tolerance`` (linear-solve tolerance while the contact set moves).
    """

    tolerance: float = 1e-10
    max_iterations: int = 100
    mirror: bool = True
    method: str = "timeparametric"
    steps_per_cycle: int | None = None
    max_cycles: int = 30
    cycle_tolerance: float = 1e-4
    start: str = "periodic"
    error_estimate: bool = True
    time_limit: float = 300.0
    initial: str = "nested"
    periodic_phases: int | None = None
    phase_tolerance: float = 0.015
    step_cells: float = STEP_CELLS
    subcells: int = SUBCELLS
    dense_first: int = DENSE_FIRST
    inexact_tolerance: float = INEXACT_TOLERANCE

    def __post_init__(self) -> None:
        check_table("solver", {key: getattr(self, key) for key in self.__dataclass_fields__})
        self._check_tuning()
        if isinstance(self.time_limit, bool | np.bool_) or not (
            isinstance(self.time_limit, numbers.Real) and 0 < self.time_limit < math.inf
        ):
            raise ValueError(
                f"solver: time_limit must be a positive number of seconds, got {self.time_limit!r}"
            )
        if not isinstance(self.error_estimate, bool):
            raise ValueError(f"solver: error_estimate must be true or false, got {self.error_estimate!r}")
        if self.method not in METHODS:
            raise ValueError(
                f"solver: method must be 'timeparametric', 'march' or 'periodic', got {self.method!r}"
            )
        if self.initial not in ("nested", "hertz", "flat"):
            raise ValueError(f"solver: initial must be 'nested', 'hertz' or 'flat', got {self.initial!r}")
        if self.start not in ("periodic", "rest"):
            raise ValueError(f"solver: start must be 'periodic' or 'rest', got {self.start!r}")
        if self.steps_per_cycle is not None and (
            int(self.steps_per_cycle) != self.steps_per_cycle or self.steps_per_cycle < 4
        ):
            raise ValueError(f"solver: steps_per_cycle must be an integer >= 4, got {self.steps_per_cycle!r}")
        if self.periodic_phases is not None and (
            int(self.periodic_phases) != self.periodic_phases or self.periodic_phases < 4
        ):
            raise ValueError(f"solver: periodic_phases must be an integer >= 4, got {self.periodic_phases!r}")
        if not (0 < self.phase_tolerance < 1):
            raise ValueError(f"solver: phase_tolerance must lie in (0, 1), got {self.phase_tolerance!r}")
        if int(self.max_cycles) != self.max_cycles or self.max_cycles < 1:
            raise ValueError(f"solver: max_cycles must be a positive integer, got {self.max_cycles!r}")
        if not (0 < self.cycle_tolerance < 1):
            raise ValueError(f"solver: cycle_tolerance must lie in (0, 1), got {self.cycle_tolerance!r}")
        if not isinstance(self.mirror, bool):
            raise ValueError(f"solver: mirror must be true or false, got {self.mirror!r}")
        if not (0 < self.tolerance < 1e-2):
            raise ValueError(f"solver: tolerance must lie in (0, 1e-2), got {self.tolerance!r}")
        if int(self.max_iterations) != self.max_iterations or self.max_iterations < 1:
            raise ValueError(
                f"solver: max_iterations must be a positive integer, got {self.max_iterations!r}"
            )

    def _check_tuning(self) -> None:
        if not (0 < self.step_cells <= 8):
            raise ValueError(f"solver: step_cells must lie in (0, 8] cells, got {self.step_cells!r}")
        if int(self.subcells) != self.subcells or not (1 <= self.subcells <= 64):
            raise ValueError(f"solver: subcells must be an integer in [1, 64], got {self.subcells!r}")
        if int(self.dense_first) != self.dense_first or not (0 <= self.dense_first <= DENSE_LIMIT):
            raise ValueError(
                f"solver: dense_first must be an integer in [0, {DENSE_LIMIT}] cells, got {self.dense_first!r}"
            )
        if not (0 <= self.inexact_tolerance < 1):
            raise ValueError(f"solver: inexact_tolerance must lie in [0, 1), got {self.inexact_tolerance!r}")


@dataclass(frozen=True)
class Output:
    """Which (wt, x, y) fields to keep and at which phases, and whether to compute the track profile.

    ``field_wt`` (rad) lists the phases whose fields are kept (default: all);
    at the other phases the fields are NaN (contact False) and ``field_kept`` is False.
    """

    fields: tuple[str, ...] = FIELDS
    track: bool = False
    field_wt: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        check_table("output", {"fields": self.fields, "track": self.track, "field_wt": self.field_wt})
        object.__setattr__(self, "fields", tuple(self.fields))
        if self.field_wt is not None:
            fw = tuple(float(w) for w in np.atleast_1d(self.field_wt))
            if not all(np.isfinite(fw)):
                raise ValueError(f"output: field_wt must be finite phases, got {self.field_wt!r}")
            object.__setattr__(self, "field_wt", fw)
        bad = [f for f in self.fields if f not in FIELDS]
        if bad:
            raise ValueError(f"output: unknown fields {bad}; choose from {list(FIELDS)}")
        if not isinstance(self.track, bool):
            raise ValueError(f"output: track must be true or false, got {self.track!r}")  # noqa: TRY004


@dataclass(frozen=True)
class Units:
    """Names of the user's units (recorded, never converted)."""

    length: str = "m"
    force: str = "N"
    time: str = "s"

    def __post_init__(self) -> None:
        check_table("units", {"length": self.length, "force": self.force, "time": self.time})

    @property
    def pressure(self) -> str:
        """Pressure unit, force / length^2."""
        return f"{self.force}/{self.length}^2"


@dataclass(frozen=True)
class Scene:
    """A validated scene: physics, phases, numerics and outputs of one run.

    Every check runs whenever a Scene is built, from a file, from Python or by
    ``dataclasses.replace`` (the way to derive scenes for a parameter study), with
    the same one-line ``ValueError`` messages as for a scene file.

    ``Fn`` is the normal load (force units; with a load varying in time, ``Fn_t``
    and ``Fn_values``, it is the mean of the values, the reference load that sets
    a0); ``wt`` are the phases omega t (rad). ``text`` is the TOML the scene was
    read from, verbatim, or, for a scene built in Python, its values written as
    TOML at construction. ``dataclasses.replace`` carries ``text`` over unchanged,
    so it need not describe a derived scene: ``to_toml()`` always does (it is what
    a Dataset records under ``attrs["scene"]``) and ``source_text()`` gives ``text``
    only while it still describes the scene.
    """

    material: Material
    indenter: Indenter
    motion: Motion
    Fn: float
    wt: tuple[float, ...]
    Fn_t: tuple[float, ...] = ()
    Fn_values: tuple[float, ...] = ()
    grid: Grid = field(default_factory=Grid)
    solver: Solver = field(default_factory=Solver)
    output: Output = field(default_factory=Output)
    units: Units = field(default_factory=Units)
    text: str = ""

    def __post_init__(self) -> None:
        self._check_types()
        self._check_load()
        self._check_phases()
        self._check_combinations()
        self._check_explicit_grid()
        if not self.text:
            object.__setattr__(self, "text", self.to_toml())

    def _check_types(self) -> None:
        """Each part of the right class, and numbers where numbers belong."""
        parts = {
            "material": (self.material, Material),
            "indenter": (self.indenter, Sphere | Ellipsoid | Punch | HeightMap | Cylinder | PeriodicMap),
            "motion": (self.motion, Reciprocating | Sliding | Trajectory),
            "grid": (self.grid, Grid),
            "solver": (self.solver, Solver),
            "output": (self.output, Output),
            "units": (self.units, Units),
            "text": (self.text, str),
        }
        for name, (value, cls) in parts.items():
            if not isinstance(value, cls):
                allowed = getattr(cls, "__name__", None) or " or ".join(c.__name__ for c in cls.__args__)
                raise ValueError(f"scene: {name} must be a {allowed}, got {type(value).__name__} {value!r}")
        check_value("load.Fn", self.Fn, "number")
        check_value("phases.wt", self.wt, "number|numbers")
        if self.Fn_values or self.Fn_t:
            check_value("load.Fn", self.Fn_values, "numbers")
            check_value("load.t", self.Fn_t, "numbers")

    def _check_load(self) -> None:
        """A positive load; a varying one by the march, within the period, with Fn its mean."""
        if not np.isfinite(self.Fn) or self.Fn <= 0:
            raise ValueError(f"load: Fn must be a positive force, got {self.Fn!r}")
        if not (self.Fn_values or self.Fn_t):
            return
        object.__setattr__(self, "Fn_t", tuple(float(v) for v in self.Fn_t))
        object.__setattr__(self, "Fn_values", tuple(float(v) for v in self.Fn_values))
        tv, fv = np.asarray(self.Fn_t), np.asarray(self.Fn_values)
        if tv.size != fv.size or tv.size < 2 or np.any(np.diff(tv) <= 0) or tv[0] < 0:
            raise ValueError("load: a varying load needs increasing times t >= 0 and as many Fn values")
        if np.any(~np.isfinite(fv)) or np.any(fv <= 0):
            raise ValueError("load: every Fn value must be a positive force")
        if self.solver.method != "march":
            raise ValueError(
                'load: a load varying in time is solved by the exact march: [solver] method = "march"'
            )
        period = self._period()
        if period is not None and tv[-1] >= period * (1.0 - 1e-12):
            raise ValueError(f"load: the load times t must lie in [0, period = {period:.6g}) of the motion")
        mean = float(np.mean(fv))
        if not math.isclose(self.Fn, mean, rel_tol=1e-12):
            raise ValueError(
                f"load: with a load varying in time Fn is the mean of the Fn values, {mean!r}, got {self.Fn!r}"
            )

    def _check_phases(self) -> None:
        """Finite phases (a single state for steady sliding); field_wt among them."""
        wt = tuple(float(w) for w in np.atleast_1d(self.wt))
        if not wt or not all(np.isfinite(wt)):
            raise ValueError(f"phases: wt must be a non-empty list of finite phases, got {self.wt!r}")
        object.__setattr__(self, "wt", wt)
        if isinstance(self.motion, Sliding) and len(wt) != 1:
            raise ValueError("phases: steady sliding has a single state; give no [phases]")
        if self.output.field_wt is not None:
            missing = [w for w in self.output.field_wt if not _same_phase(np.asarray(wt), w).any()]
            if missing:
                raise ValueError(f"output: field_wt {missing} are not among the scene's phases")

    def _check_combinations(self) -> None:
        """Options that need a given motion or method."""
        self._check_periodic()
        if self.output.track and isinstance(self.motion, Sliding):
            raise ValueError("output: track needs a reciprocating motion or a path")
        if isinstance(self.motion, Trajectory) and self.solver.method != "march":
            raise ValueError(
                'motion: a path is solved by the exact march only: set [solver] method = "march"'
            )
        if self.line:
            self._check_line()

    def _check_line(self) -> None:
        """What a line contact (a cylinder, docs/theory.md §13) supports so far: the time-parametric
        method, a stroke along x on a half-plane, no track profile and no error estimate."""
        if self.solver.method != "timeparametric":
            raise ValueError(
                f"solver: method = {self.solver.method!r} does not support a line contact (shape = "
                '"cylinder") yet; use method = "timeparametric"'
            )
        if self.material.thickness is not None:
            raise ValueError(
                'material: a line contact (shape = "cylinder") on a layer (thickness) is not supported yet'
            )
        if isinstance(self.motion, Trajectory) or getattr(self.motion, "angle", 0.0):
            raise ValueError(
                "motion: a line contact moves along x, across the cylinder's axis: no angle or path"
            )
        if self.output.track:
            raise ValueError('output: track is not available for a line contact (shape = "cylinder") yet')
        if self.solver.error_estimate:
            raise ValueError(
                'solver: the error estimate is not available for a line contact (shape = "cylinder") yet; '
                "set [solver] error_estimate = false"
            )

    def _check_periodic(self) -> None:
        """A periodic domain needs a periodic surface, and the reverse; what it does not support."""
        periodic_surface = isinstance(self.indenter, PeriodicMap)
        if isinstance(self.indenter, RoughSurface) and not self.grid.periodic:
            raise ValueError("indenter: a rough surface is periodic: set [grid] periodic = true")
        if not self.grid.periodic:
            return
        if not periodic_surface:
            raise ValueError(
                f'grid: periodic = true needs a periodic surface ([indenter] shape = "rough" or "map"), '
                f"got shape {self.indenter.shape!r}"
            )
        if self.solver.method == "periodic":
            raise ValueError(
                "grid: periodic = true is solved by the time-parametric method or the march: set [solver] "
                'method = "timeparametric" or "march" (the exact periodic method does not support it yet)'
            )
        if self.solver.method == "march":
            self._check_periodic_march()
        if self.output.track:
            raise ValueError("output: track is not available on a periodic domain (periodic = true)")
        if getattr(self.motion, "angle", 0.0):
            raise ValueError(
                "motion: angle must be 0 on a periodic domain (the stroke runs along the lattice's x)"
            )

    def _check_periodic_march(self) -> None:
        """The march on a periodic domain: a reciprocating stroke, uniform phases on its steps."""
        if not isinstance(self.motion, Reciprocating):
            raise ValueError("motion: the march on a periodic domain needs a reciprocating motion")
        wt = np.asarray(self.wt)
        m = wt.size
        offsets = np.sort(np.mod(wt - wt[0], 2.0 * np.pi))
        uniform = np.allclose(offsets, 2.0 * np.pi * np.arange(m) / m, rtol=0, atol=PHASE_TOLERANCE)
        steps = self.solver.steps_per_cycle
        if not uniform or (steps is not None and steps % m):
            raise ValueError(
                "solver: the march on a periodic domain reports phases on its steps: give uniform "
                "[phases] n and steps_per_cycle a multiple of it"
            )

    def _check_explicit_grid(self) -> None:
        """An explicit grid (n, dx) must resolve and hold the E0-Hertz contact, as a cells grid must."""
        g = self.grid
        if g.n is None or g.periodic:
            return
        a0 = self.a0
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

    def to_toml(self) -> str:
        """The scene written from its own values as TOML text (what ``scene_from_dict`` reads back)."""
        return to_toml(self.to_dict())

    def source_text(self) -> str | None:
        """``text`` verbatim (comments and all) if it was read from a source and still describes
        this scene's values; None for a scene built in Python (its ``text`` is ``to_toml()``) and
        for one derived by ``dataclasses.replace`` with values its text does not have."""
        if self.text == self.to_toml():
            return None
        try:
            read = scene_from_dict(tomllib.loads(self.text))
        except ValueError:  # also tomllib.TOMLDecodeError
            return None
        return self.text if read.to_dict() == self.to_dict() else None

    def to_dict(self) -> dict[str, Any]:
        """The scene as a dict of TOML tables (what ``scene_from_dict`` reads back)."""
        mat, mot = self.material, self.motion
        if len(mat.C) == 1:
            material: dict[str, Any] = {"E0": mat.E0, "Einf": mat.Einf, "tau": mat.tau[0], "nu": mat.nu}
        elif not mat.C:
            material = {"E0": mat.Einf, "Einf": mat.Einf, "nu": mat.nu}
        else:
            material = {"Einf": mat.Einf, "nu": mat.nu}
            material["creep"] = [{"C": c, "tau": t} for c, t in zip(mat.C, mat.tau, strict=True)]
        if mat.thickness is not None:
            material.update(thickness=mat.thickness, base=mat.base)
        if isinstance(mot, Reciprocating):
            motion: dict[str, Any] = {"kind": "reciprocating", "xi0": mot.xi0, "omega": mot.omega}
            if mot.angle:
                motion["angle"] = mot.angle
        elif isinstance(mot, Trajectory):
            motion = {
                "kind": "path",
                "period": mot.period,
                "t": list(mot.times),
                "xc": list(mot.x),
                "yc": list(mot.y),
            }
        else:
            motion = {"kind": "sliding", "v": mot.v}
            if mot.angle:
                motion["angle"] = mot.angle
        grid: dict[str, Any] = {"cells": self.grid.cells, "half_width": self.grid.half_width}
        if self.grid.n is not None:
            grid = {"n": self.grid.n, "dx": self.grid.dx}
        if self.grid.periodic:
            grid = {"periodic": True}
        d: dict[str, Any] = {
            "material": material,
            "indenter": self.indenter.to_dict(),
            "motion": motion,
            "load": {"Fn": list(self.Fn_values), "t": list(self.Fn_t)} if self.Fn_values else {"Fn": self.Fn},
        }
        if not isinstance(mot, Sliding):
            d["phases"] = {"wt": list(self.wt)}
        d.update(
            grid=grid,
            solver={
                "tolerance": self.solver.tolerance,
                "max_iterations": self.solver.max_iterations,
                "mirror": self.solver.mirror,
                "method": self.solver.method,
                "max_cycles": self.solver.max_cycles,
                "cycle_tolerance": self.solver.cycle_tolerance,
                "start": self.solver.start,
                "error_estimate": self.solver.error_estimate,
                "time_limit": self.solver.time_limit,
                "initial": self.solver.initial,
                "phase_tolerance": self.solver.phase_tolerance,
            },
            output={"fields": list(self.output.fields), "track": self.output.track},
            units={"length": self.units.length, "force": self.units.force, "time": self.units.time},
        )
        if self.output.field_wt is not None:
            d["output"]["field_wt"] = list(self.output.field_wt)
        if self.solver.steps_per_cycle is not None:
            d["solver"]["steps_per_cycle"] = self.solver.steps_per_cycle
        if self.solver.periodic_phases is not None:
            d["solver"]["periodic_phases"] = self.solver.periodic_phases
        for key in TUNING:  # only where not the default (a default scene's text stays as it was)
            if getattr(self.solver, key) != Solver.__dataclass_fields__[key].default:
                d["solver"][key] = getattr(self.solver, key)
        return d

    def kept_fields(self) -> np.ndarray:
        """Per phase: are the (wt, x, y) fields kept?"""
        wt = np.asarray(self.wt)
        if self.output.field_wt is None:
            return np.ones(wt.size, dtype=bool)
        return np.array([_same_phase(np.asarray(self.output.field_wt), w).any() for w in wt])

    def _period(self) -> float | None:
        if isinstance(self.motion, Trajectory):
            return self.motion.period
        if isinstance(self.motion, Reciprocating):
            return 2.0 * np.pi / self.motion.omega
        return None

    def load(self, t: np.ndarray | float) -> np.ndarray:
        """Normal load Fn(t), force units: constant, or the samples interpolated (periodic
        over the motion's period when it has one, else held beyond the last sample)."""
        if not self.Fn_values:
            return np.full(np.shape(t), self.Fn)
        tv, fv = np.asarray(self.Fn_t), np.asarray(self.Fn_values)
        period = self._period()
        if period is not None:
            return np.interp(np.mod(t, period), tv, fv, period=period)
        return np.interp(t, tv, fv)

    @property
    def a0(self) -> float:
        """The indenter's elastic contact radius with the relaxed modulus E0* (Hertz for a sphere,
        the Hertz half-width b for a cylinder), length units: the unit of the grid."""
        return self.indenter.contact_radius(self.Fn, self.material.reduced(self.material.E0))

    @property
    def line(self) -> bool:
        """Is the scene a line contact (a cylinder: one-dimensional, plane strain, docs/theory.md §13)?"""
        return isinstance(self.indenter, Cylinder)

    @property
    def stroke_indenter(self) -> Indenter:
        """The indenter in the stroke's frame (x along ``[motion] angle``), which the solvers use:
        the scene's indenter turned by that angle (itself when the angle is 0 or the motion a path)."""
        angle = getattr(self.motion, "angle", 0.0)
        return Turned(self.indenter, angle) if angle else self.indenter

    @property
    def mirrored(self) -> bool:
        """Is the phase wt + pi the x-mirror of wt (docs/theory.md §4.5)? ``[solver] mirror``, a
        reciprocating stroke along x and a mirror-symmetric indenter."""
        return (
            self.solver.mirror
            and isinstance(self.motion, Reciprocating)
            and self.stroke_indenter.mirror_symmetric
        )

    @property
    def penetration_scale(self) -> float:
        """The indenter's elastic penetration with the relaxed modulus E0* (a0^2/R for a sphere),
        length units: the solver's length scale."""
        return self.indenter.penetration_scale(self.Fn, self.material.reduced(self.material.E0))


def _phases(d: dict[str, Any] | None, motion: Motion) -> tuple[float, ...]:
    if isinstance(motion, Sliding):
        if d:
            raise ValueError("phases: steady sliding has a single state; give no [phases]")
        return (0.0,)
    d = dict(d or {"n": 64})
    if set(d) == {"wt"}:
        return tuple(d["wt"])
    if set(d) == {"n"}:
        n = d["n"]
        if int(n) != n or n < 1:
            raise ValueError(f"phases: n must be a positive integer, got {n!r}")
        return tuple(-0.5 * np.pi + 2.0 * np.pi * np.arange(int(n)) / int(n))
    raise ValueError(f"phases: give either wt = [..] or n = .., got keys {sorted(d)}")


def _table(cls: type, d: dict[str, Any] | None) -> Any:
    """A table's dataclass (its keys were checked against validate.SCHEMA)."""
    return cls(**dict(d or {}))


def scene_from_dict(d: dict[str, Any], text: str | None = None) -> Scene:
    """Build a Scene from a dict with the TOML tables (``text``: the source, kept verbatim)."""
    check_scene_dict(d)
    load = dict(d["load"])
    if set(load) not in ({"Fn"}, {"Fn", "t"}):
        raise ValueError(f"load: needs Fn (a force), or Fn and t (samples in time), got {sorted(load)}")
    Fn_t: tuple = ()
    Fn_values: tuple = ()
    if "t" in load:
        if not isinstance(load["Fn"], list) or not isinstance(load["t"], list):
            raise ValueError("load: with t, Fn must be a list of forces at those times")
        Fn_t, Fn_values = tuple(load["t"]), tuple(load["Fn"])
        load["Fn"] = float(np.mean(Fn_values))  # the reference load (a0, scales)
    motion = motion_from_dict(d["motion"])
    return Scene(
        material=Material.from_dict(d["material"]),
        indenter=indenter_from_dict(d["indenter"], periodic=(d.get("grid") or {}).get("periodic") is True),
        motion=motion,
        Fn=float(load["Fn"]),
        Fn_t=Fn_t,
        Fn_values=Fn_values,
        wt=_phases(d.get("phases"), motion),
        grid=_table(Grid, d.get("grid")),
        solver=_table(Solver, d.get("solver")),
        output=_table(Output, d.get("output")),
        units=_table(Units, d.get("units")),
        text=text if text is not None else to_toml(d),
    )


def load_scene(source: str | Path | dict[str, Any] | None = None) -> Scene:
    """Read and validate a scene: a TOML path, a dict of tables, or None for the paper's case."""
    if isinstance(source, dict):
        return scene_from_dict(source)
    if source is None:
        text = resources.files("spectralrecip").joinpath("data", DEFAULT_SCENE).read_text()
    else:
        path = Path(source)
        if not path.is_file():
            raise ValueError(f"scene: no such file {str(path)!r}")
        text = path.read_text()
    try:
        d = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"scene: {source}: not valid TOML: {exc}") from exc
    for table in ("material", "indenter"):  # a master curve or a height map beside the scene file
        t = d.get(table)
        if source is not None and isinstance(t, dict) and isinstance(t.get("file"), str):
            if not Path(t["file"]).is_absolute():
                t["file"] = str(Path(source).parent / t["file"])
    return scene_from_dict(d, text=text)


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int | float | np.floating | np.integer):
        return repr(float(v)) if isinstance(v, float | np.floating) else str(int(v))
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise ValueError(f"scene: cannot write {v!r} as TOML")


def to_toml(d: dict[str, Any]) -> str:
    """Write a scene dict (tables of scalars, lists, and lists of tables) as TOML text."""
    lines: list[str] = []
    for table, body in d.items():
        lines.append(f"[{table}]")
        arrays = {k: v for k, v in body.items() if isinstance(v, list) and v and isinstance(v[0], dict)}
        for k, v in body.items():
            if k not in arrays:
                lines.append(f"{k} = {_toml_value(v)}")
        for k, items in arrays.items():
            for item in items:
                lines.append(f"[[{table}.{k}]]")
                lines.extend(f"{ik} = {_toml_value(iv)}" for ik, iv in item.items())
        lines.append("")
    return "\n".join(lines)
