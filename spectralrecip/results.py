"""Results as an xarray.Dataset indexed by (wt, x, y), and the ``recip`` accessor."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
import xarray as xr
from numpy.typing import NDArray

from ._version import __version__
from .contact_area import edge_offsets, phase_area
from .failures import ConvergenceWarning, failed_mask, failure_text
from .groups import Gamma, Pi, Xi
from .motion import Reciprocating, Trajectory
from .scene import Scene
from .solver import STATUSES, PhaseSolution
from .units import combine


@dataclass
class PhaseRecord:
    """What the engine keeps of one phase: the solution, its friction and the track profile."""

    solution: PhaseSolution
    Ft: float
    track: NDArray[np.float64] | None = None
    Ft_perp: float = 0.0  # the force across the stroke, -int p dh/dy dA in the stroke's frame
    mirrored: bool = False
    Fn: float | None = None  # when the field is resampled: the load and area of the solved grid
    contact_area: float | None = None
    #: the area's uncertainty from its edges' location, on the solved grid (as ``contact_area``)
    area_edge_error: float | None = None


def _meta(units: dict[str, str]) -> dict[str, tuple[str, str]]:
    L, F, T, P = units["length"], units["force"], units["time"], units["pressure"]
    return {
        "wt": ("rad", "phase omega t"),
        "x": (L, "x in the indenter frame (motion along +x)"),
        "y": (L, "y in the indenter frame"),
        "X": (L, "x in the lab frame, from the stroke centre"),
        "pressure": (P, "contact pressure p"),
        "displacement": (L, "normal surface displacement u, positive into the solid"),
        "contact": ("1", "cell in contact (p > 0)"),
        "track_displacement": (L, "surface displacement along y = 0 in the lab frame"),
        "Fn": (F, "normal load, sum of p dA"),
        "Ft": (
            F,
            "tangential force on the indenter along the stroke, int p du/dx dA (< 0 opposes motion along +x of the stroke)",
        ),
        "mu": ("1", "friction coefficient Ft / Fn"),
        "Ft_x": (F, "tangential force on the indenter along +x (lab axes)"),
        "Ft_y": (F, "tangential force on the indenter along +y (lab axes)"),
        "penetration": (L, "penetration delta of the indenter"),
        "contact_area": (
            combine((L, 2)),
            "contact area, edges located inside the cells (docs/theory.md §6.8)",
        ),
        "contact_area_edge_error": (
            combine((L, 2)),
            "uncertainty of contact_area from the contact edges known only to their cell (docs/theory.md §6.8, (T105))",
        ),
        "xc": (L, "indenter centre x_c = xi0 sin(wt)"),
        "velocity": (combine((L, 1), (T, -1)), "indenter velocity xi0 omega cos(wt)"),
        "converged": ("1", "active set stable and the checks passed (gap, pressure, load, complementarity)"),
        "load_error": ("1", "|sum p dA - Fn| / Fn"),
        "min_pressure": ("1", "min p over the grid / (Fn / (pi a0^2))"),
        "min_gap": ("1", "min gap out of contact / (a0^2 / R)"),
        "complementarity": ("1", "sum |p| |gap| dA / (Fn a0^2 / R)"),
        "linear_residual": ("1", "max |gap| over the contact cells / (a0^2 / R): residual of u = delta - h"),
        "odd_even": ("1", "largest cell-to-cell alternating amplitude of the pressure / max p"),
        "iterations": ("1", "active-set iterations"),
        "linear_iterations": ("1", "GMRES iterations, all active-set steps (0: solved directly by LU)"),
        "solve_time": ("s", "wall time of the phase: kernel assembly and contact solve"),
        "mirrored": ("1", "phase obtained as the x-mirror of the phase half a cycle earlier"),
        "field_kept": ("1", "the (wt, x, y) fields are kept at this phase"),
    }


def _attrs(scene: Scene, extra: dict[str, float | int | str]) -> dict[str, object]:
    """The Dataset's attrs: parameters, groups, ``extra`` (numerical settings) and the scene.

    ``scene`` is the scene written from its own values (``Scene.to_toml``);
    ``scene_file_text`` the text it was read from, verbatim, when that still
    describes it (``Scene.source_text``; absent otherwise).
    """
    mat, mot = scene.material, scene.motion
    a0 = scene.a0
    attrs: dict[str, object] = {
        "title": "spectralrecip: reciprocating viscoelastic contact (time-parametric method)",
        "method": "time-parametric (Putignano, Carbone, Dini 2016), Bessel-series Green's function",
        "spectralrecip_version": __version__,
        "kind": mot.kind,
        "E0": mat.E0,
        "Einf": mat.Einf,
        "nu": mat.nu,
        "R": scene.indenter.R,
        "indenter": scene.indenter.shape,
        "delta0": scene.penetration_scale,
        "Fn": scene.Fn,
        "a0": a0,
        "units_length": scene.units.length,
        "units_force": scene.units.force,
        "units_time": scene.units.time,
    }
    if mat.origin:
        attrs["material_origin"] = mat.origin
    if mat.thickness is not None:
        attrs.update(thickness=mat.thickness, base=mat.base, elastic_solid=mat.solid.describe())
    if mat.C:
        tau = np.asarray(mat.tau)
        attrs["C"] = np.asarray(mat.C) if len(mat.C) > 1 else mat.C[0]
        attrs["tau"] = tau if tau.size > 1 else float(tau[0])
        if isinstance(mot, Trajectory):
            speed = float(mot.speed(np.linspace(0, 2 * np.pi, 721)).max())
        else:
            speed = mot.xi0 * mot.omega if isinstance(mot, Reciprocating) else mot.v
        pi = Pi(tau, a0, speed)
        attrs["Pi"] = pi if tau.size > 1 else float(pi[0])
        if isinstance(mot, Reciprocating | Trajectory):
            xi = Xi(mot.omega, tau)
            attrs["Xi"] = xi if tau.size > 1 else float(xi[0])
    if isinstance(mot, Reciprocating | Trajectory):
        attrs.update(xi0=mot.xi0, omega=mot.omega, Gamma=Gamma(a0, mot.xi0))
    if isinstance(mot, Trajectory):
        attrs["period"] = mot.period
    elif not isinstance(mot, Reciprocating):
        attrs["v"] = mot.v
    attrs.update(extra)
    record_scene(attrs, scene)
    return attrs


def record_scene(attrs: dict, scene: Scene) -> None:
    """``attrs["scene"]``, always from the scene's values (also after ``dataclasses.replace``), and
    ``attrs["scene_file_text"]``, the file as read, comments and all, while it describes the scene.
    Also where a run solved a variant of the scene it was given (its own form or lattice)."""
    attrs["scene"] = scene.to_toml()
    source = scene.source_text()
    if source is not None:
        attrs["scene_file_text"] = source


def _line_meta(meta: dict[str, tuple[str, str]], units: dict[str, str]) -> None:
    """The units and names of a line contact's per-unit-length quantities (docs/theory.md §13)."""
    L, F = units["length"], units["force"]
    per_length = combine((F, 1), (L, -1))
    for name in ("Fn", "Ft", "Ft_x", "Ft_y"):
        meta[name] = (per_length, meta[name][1] + ", per unit length of the cylinder")
    meta["contact_area"] = (
        L,
        "contact width (contact area per unit length of the cylinder), ends inside the cells",
    )
    meta["contact_area_edge_error"] = (
        L,
        "uncertainty of the contact width from the contact ends known only to their cell",
    )
    meta["pressure"] = (units["pressure"], "contact pressure p (uniform along the cylinder)")
    meta["min_pressure"] = ("1", "min p over the grid / (2 Fn / (pi b)), b the Hertz half-width")
    meta["min_gap"] = ("1", "min gap out of contact / (b^2 / R)")
    meta["complementarity"] = ("1", "sum |p| |gap| dx / (Fn b^2 / R)")
    meta["linear_residual"] = ("1", "max |gap| over the contact cells / (b^2 / R): residual of u = delta - h")


def _area(
    r: PhaseRecord, scene: Scene, x: NDArray[np.float64], y: NDArray[np.float64] | None
) -> tuple[float, float]:
    """A phase's contact area on the cells x (, y), edges inside the cells, and its uncertainty from
    the location of its edges (docs/theory.md §6.8, (T105)); the record's own where it has them
    (the march's, from its lab grid)."""
    if r.contact_area is not None and r.area_edge_error is not None:
        return r.contact_area, r.area_edge_error
    s = r.solution
    dy = float(y[1] - y[0]) if y is not None else None
    return phase_area(s.pressure, s.contact, scene.material, float(x[1] - x[0]), dy, scene.grid.periodic)


def to_dataset(
    scene: Scene,
    x: NDArray[np.float64],
    y: NDArray[np.float64] | None,
    records: list[PhaseRecord],
    X: NDArray[np.float64] | None = None,
    extra_attrs: dict[str, float | int | str] | None = None,
) -> xr.Dataset:
    """Gather the phase records into a Dataset (public contract: see README).

    ``y`` None: a line contact (docs/theory.md §13), its fields (wt, x) from the solutions' single
    row, its loads, forces and contact width per unit length.
    """
    units = {
        "length": scene.units.length,
        "force": scene.units.force,
        "time": scene.units.time,
        "pressure": combine((scene.units.force, 1), (scene.units.length, -2)),
    }
    meta = _meta(units)
    if y is None:
        _line_meta(meta, units)
    wt = np.asarray(scene.wt)
    sols = [r.solution for r in records]
    dA = float((x[1] - x[0]) * (y[1] - y[0])) if y is not None else float(x[1] - x[0])
    data: dict[str, tuple] = {}
    stack = {
        "pressure": [s.pressure for s in sols],
        "displacement": [s.displacement for s in sols],
        "contact": [s.contact for s in sols],
    }
    kept = scene.kept_fields()
    for name in scene.output.fields:
        values = np.stack(stack[name])
        if not kept.all():
            values[~kept] = False if name == "contact" else np.nan
        data[name] = (("wt", "x", "y"), values) if y is not None else (("wt", "x"), values[:, :, 0])
    Fn = np.array(
        [r.Fn if r.Fn is not None else s.pressure.sum() * dA for r, s in zip(records, sols, strict=True)]
    )
    Ft = np.array([r.Ft for r in records])
    # the lab components: the stroke's frame turned back by [motion] angle
    angle = math.radians(getattr(scene.motion, "angle", 0.0))
    Ft_perp = np.array([r.Ft_perp for r in records])
    areas = np.array([_area(r, scene, x, y) for r in records]).reshape(-1, 2)
    per_phase = {
        "Fn": Fn,
        "Ft": Ft,
        "mu": Ft / Fn,  # the load of each phase (constant, or Fn(t) for the march)
        "Ft_x": math.cos(angle) * Ft - math.sin(angle) * Ft_perp,
        "Ft_y": math.sin(angle) * Ft + math.cos(angle) * Ft_perp,
        "penetration": np.array([s.penetration for s in sols]),
        "contact_area": areas[:, 0],
        "contact_area_edge_error": areas[:, 1],
        "xc": scene.motion.xc(wt),
        "velocity": scene.motion.velocity(wt),
        "converged": np.array([s.converged for s in sols]),
        "load_error": np.array([s.load_error for s in sols]),
        "min_pressure": np.array([s.min_pressure for s in sols]),
        "min_gap": np.array([s.min_gap for s in sols]),
        "complementarity": np.array([s.complementarity for s in sols]),
        "linear_residual": np.array([s.linear_residual for s in sols]),
        "odd_even": np.array([s.odd_even for s in sols]),
        "iterations": np.array([s.iterations for s in sols], dtype=np.int64),
        "linear_iterations": np.array([s.linear_iterations for s in sols], dtype=np.int64),
        "solve_time": np.array([s.solve_time for s in sols]),
        "mirrored": np.array([r.mirrored for r in records]),
        "field_kept": kept,
    }
    for name, values in per_phase.items():
        data[name] = (("wt",), values)
    coords = {"wt": wt, "x": x, "y": y} if y is not None else {"wt": wt, "x": x}
    if X is not None:
        coords["X"] = X
        data["track_displacement"] = (("wt", "X"), np.stack([r.track for r in records]))
    data = {
        name: (*value, dict(zip(("units", "long_name"), meta[name], strict=True)))
        for name, value in data.items()
    }
    coords = {
        name: (name, value, dict(zip(("units", "long_name"), meta[name], strict=True)))
        for name, value in coords.items()
    }
    ds = xr.Dataset(data, coords=coords, attrs=_attrs(scene, extra_attrs or {}))
    status = {
        "units": "1",
        "long_name": "outcome of the phase solve: converged, or why not",
        "values": "; ".join(f"{k}: {v}" for k, v in STATUSES.items()),
    }
    ds.update(  # after the coordinates, as before; one merge for the two
        {
            "status": (("wt",), np.array([s.status for s in sols], dtype=object), status),
            "solver_message": (
                ("wt",),
                np.array([s.message for s in sols], dtype=object),
                {"long_name": "contact solver's closing message"},
            ),
        }
    )
    for name in scene.output.fields:
        ds[name].encoding.update(zlib=True, complevel=4)
    return ds


@xr.register_dataset_accessor("recip")
class RecipAccessor:
    """Derived quantities of a reciprocating run: ``ds.recip.dissipated_energy()``, ..."""

    def __init__(self, ds: xr.Dataset) -> None:
        self._ds = ds

    def covers_cycle(self) -> bool:
        """True when the phases are uniform and cover one full cycle."""
        wt = np.asarray(self._ds["wt"])
        if wt.size < 4 or self._ds.attrs.get("kind") not in ("reciprocating", "path"):
            return False
        step = np.diff(wt)
        return bool(np.allclose(step, step[0]) and np.isclose(step[0] * wt.size, 2.0 * np.pi))

    def dissipated_energy(self, *, allow_failed: bool = False) -> float:
        """W = -closed integral of Ft dx_c over one cycle (>= 0), force x length.

        Trapezoidal rule over the periodic phases: W = -sum Ft(wt) v(wt) / omega dwt.
        NaN, with a ``ConvergenceWarning`` naming the failed phases, unless every
        phase converged: a failed phase's Ft is not a solution. ``allow_failed=True``
        computes W from all phases regardless (for diagnosis only).
        """
        if not self.covers_cycle():
            raise ValueError("dissipated_energy: the phases must be uniform over one full cycle")
        ds = self._ds
        if not allow_failed and failed_mask(ds).any():
            warnings.warn(
                f"dissipated_energy: not available, {failure_text(ds)}; "
                "allow_failed=True computes it from all phases",
                ConvergenceWarning,
                stacklevel=2,
            )
            return float("nan")
        dwt = 2.0 * np.pi / ds.sizes["wt"]
        return float(-(ds["Ft"] * ds["velocity"]).sum() / ds.attrs["omega"] * dwt)

    def contact_edges(self) -> xr.DataArray:
        """Contact edges along the axes through the indenter centre, per phase.

        Along each half-axis (+x, -x, +y, -y; +x and -x for a line contact) the edge lies beyond the
        last cell with p > 0 where p^gamma, linear in the distance to a smooth contact's edge
        (gamma = 2 for p ~ sqrt(a - r)), extrapolates to zero: the sub-cell edge of the contact
        area (``contact_area.edge_offsets``, docs/theory.md §6.8, (T103)), always extrapolated (also
        on a layer thinner than 4 cells, where ``contact_area`` counts the cells), from the cells with
        p > 0, clipped at the neighbour's centre. Distances from the centre, length units, dims
        (wt, side).
        """
        ds = self._ds
        if "pressure" not in ds:
            raise ValueError("contact_edges: needs the pressure field in the Dataset")
        p = ds["pressure"].values
        if "y" not in ds.dims:  # a line contact: its two ends along x
            p = p[:, :, None]
        x = ds["x"].values
        dx, ic, jc = float(x[1] - x[0]), x.size // 2, p.shape[2] // 2
        # (axis, direction, the ray's cells as index arrays into the field)
        rays = {"+x": (0, 1), "-x": (0, -1)}
        if "y" in ds.dims:
            rays.update({"+y": (1, 1), "-y": (1, -1)})
        out = np.full((p.shape[0], len(rays)), np.nan)
        for i in range(p.shape[0]):
            for k, (axis, direction) in enumerate(rays.values()):
                ray = p[i, ic::direction, jc] if axis == 0 else p[i, ic, jc::direction]
                inside = np.nonzero(ray > 0)[0]
                if inside.size < 2 or inside[-1] == 0:
                    continue
                s = edge_offsets(p[i], p[i] > 0, axis, direction)
                j = inside[-1]
                cell = (ic + direction * j, jc) if axis == 0 else (ic, jc + direction * j)
                out[i, k] = (j + s[cell]) * dx
        return xr.DataArray(out, dims=("wt", "side"), coords={"wt": ds["wt"], "side": list(rays)})

    def contact_radius(self) -> xr.DataArray:
        """Mean of the four axis edges of ``contact_edges``: the radius of a near-circular contact."""
        return self.contact_edges().mean("side")

    def failed_phases(self) -> xr.DataArray:
        """Per phase (bool, dim wt): True where the phase failed (``status`` other than "converged")."""
        return xr.DataArray(failed_mask(self._ds), dims=("wt",), coords={"wt": self._ds["wt"]})

    def all_converged(self) -> bool:
        """True when every phase converged (``status`` "converged" at every phase)."""
        return not bool(failed_mask(self._ds).any())
