"""The command line's text of a result: the per-phase table, the error estimate and energy lines.

``spectralrecip run`` and ``show`` print these (``cli``); a failed phase's physics columns are '-'.
"""

from __future__ import annotations

import math

import numpy as np

from .contact_area import phase_area

#: (header, width) of the per-phase table
COLUMNS = (
    ("wt/pi", 8),
    ("xc/xi0", 8),
    ("mu", 10),
    ("penetration", 12),
    ("contact_area", 13),
    ("iter", 5),
)


def _tidy(x: float, decimals: int) -> float:
    """x rounded to ``decimals`` places, -0.0 made 0.0 (no '-0.0000', no '6e-17')."""
    return round(float(x), decimals) + 0.0


def _header(length: str) -> list[str]:
    """The table's two header lines: names, then units ([-]: dimensionless)."""
    units = ("[-]", "[-]", "[-]", f"[{length}]", f"[{_area(length)}]", "[-]")
    names = " ".join(f"{h:>{w}}" for h, w in COLUMNS) + "  status"
    return [names, " ".join(f"{u:>{w}}" for u, (_, w) in zip(units, COLUMNS, strict=True))]


def _area(length: str) -> str:
    from .units import combine

    return combine((length, 2))


def _cell(value: float, fmt: str, width: int) -> str:
    return f"{value:{width}{fmt}}" if np.isfinite(value) else f"{'-':>{width}}"


def _row(wt: float, xc: float, mu: float, pen: float, area: float, it: int, status: str) -> str:
    """One table line; the physics columns of a failed phase are '-' (they are not a solution)."""
    if not status.startswith("converged"):
        mu = pen = area = math.nan
    cells = (
        _cell(_tidy(wt / np.pi, 4), ".4f", 8),
        _cell(_tidy(xc, 4), ".4f", 8),
        _cell(_tidy(mu, 6), ".6f", 10),
        _cell(pen, ".5e", 12),
        _cell(area, ".5e", 13),
        f"{it:5d}",
    )
    return " ".join(cells) + f"  {status}"


def _table(ds) -> list[str]:  # noqa: ANN001 - an xarray.Dataset
    from .failures import failed_mask

    xi0 = float(ds.attrs.get("xi0", np.nan))
    failed = failed_mask(ds)
    status = ds["status"].values.astype(str) if "status" in ds else np.where(failed, "NO", "converged")
    mirrored = ds["mirrored"].values if "mirrored" in ds else np.zeros(ds.sizes["wt"], dtype=bool)
    lines = _header(ds["penetration"].attrs.get("units", ds.attrs.get("units_length", "")))
    for i in range(ds.sizes["wt"]):
        s = "converged" if not failed[i] else status[i].replace("converged", "not converged")
        s += " (mirrored)" if mirrored[i] else ""
        lines.append(
            _row(
                float(ds.wt[i]),
                float(ds.xc[i]) / xi0,
                float(ds.mu[i]),
                float(ds.penetration[i]),
                float(ds.contact_area[i]),
                int(ds.iterations[i]),
                s,
            )
        )
    return lines


def _error_line(ds) -> str | None:  # noqa: ANN001
    """The estimated errors, max over the phases: the total and its two parts, in words."""
    if "mu_error" not in ds:
        return None
    have = np.isfinite(ds["mu_error"].values)
    if not have.any():
        why = ds.attrs.get("error_estimate_method", "") if "mu_error_method" in ds else ""
        why = why if why.startswith("not available") else ds.attrs.get("error_estimate_grid", "")
        return f"mu error not available ({why or ds.attrs.get('error_estimate', 'no estimate')})"
    lines = [_quantity_error(ds, name) for name in ("mu", "penetration", "contact_area")]
    if not have.all():
        lines[-1] += (
            f"; no estimate at {int((~have).sum())} of {have.size} phases (failed here or in an estimate's run)"
        )
    return "\n".join(lines)


def _quantity_error(ds, name: str) -> str:  # noqa: ANN001
    """'mu error ~ T: grid ~ G + time-parametric approximation ~ M (x% of max|mu|)[: use ...]'."""
    label = name.replace("_", " ")
    total = float(np.nanmax(ds[f"{name}_error"].values))
    line = f"{label} error ~ {total:.1e}"
    if f"{name}_error_grid" not in ds:  # a file of an older version: the grid part only
        return line
    method = str(ds.attrs.get("solver_method", "timeparametric"))
    grid = float(np.nanmax(ds[f"{name}_error_grid"].values))
    if method == "march":  # its coarse run halves the time step with the cells: one part
        return f"{line}: grid and time step ~ {grid:.1e}"
    part = ds[f"{name}_error_method"].values
    from .error_estimate import METHOD_PART

    words = METHOD_PART.get(method, "method")
    if not np.isfinite(part).any():
        return f"{line}: grid ~ {grid:.1e}, {words} not available"
    model = float(np.nanmax(part))
    scale = float(np.nanmax(np.abs(ds[name].values)))
    share = f" ({100 * model / scale:.2g}% of max|{label}|)" if scale > 0 and model > 0 else ""
    exact = " (exact here)" if str(ds.attrs.get("error_estimate_method", "")).startswith("none:") else ""
    line = f"{line}: grid ~ {grid:.1e} + {words} ~ {model:.1e}{share}{exact}"
    if method == "timeparametric" and model > grid:
        line += ': use [solver] method = "periodic"'
    return line


def _energy_line(ds) -> str | None:  # noqa: ANN001
    from .failures import failed_mask

    if not ds.recip.covers_cycle():
        return None
    bad = int(failed_mask(ds).sum())
    if bad:
        return f"W not available: {bad} phases failed"
    W = ds.recip.dissipated_energy()
    return (
        f"dissipated energy per cycle W = {W:.6e} (W/(Fn xi0) = {W / (ds.attrs['Fn'] * ds.attrs['xi0']):.6e})"
    )


def _summary(ds) -> str:  # noqa: ANN001 - an xarray.Dataset
    """The per-phase table with units and status, the error estimate, run time and W."""
    lines = _table(ds)
    err = _error_line(ds)
    if err:
        lines.append(err)
    solved = ds.attrs.get("phases_solved", ds.sizes["wt"])
    lattice = int(ds.attrs.get("periodic_phases", ds.sizes["wt"]))
    where = f" of the periodic method's {lattice}-phase lattice" if lattice != ds.sizes["wt"] else ""
    satellites = int(ds.attrs.get("satellite_phases", 0))
    if satellites:
        where += f", and {satellites} phases between its phases"
    lines.append(f"run time {ds.attrs['run_time']:.2f} s, {ds.sizes['wt']} phases ({solved} solved{where})")
    if ds.attrs.get("memory_form") == "relaxation":  # not the default form: say why (docs/theory.md §7.7)
        lines.append(
            f"memory kernel form: {ds.attrs.get('memory_form_choice', 'relaxation')}; docs/theory.md §7.7"
        )
    energy = _energy_line(ds)
    if energy:
        lines.append(energy)
    return "\n".join(lines)


def _phases_to_solve(scene) -> np.ndarray:  # noqa: ANN001
    from .phases import mirror_sources

    wt = np.asarray(scene.wt)
    return wt[mirror_sources(wt, scene.mirrored) < 0]


def _partial_rows(scene, sols: list) -> list[str]:  # noqa: ANN001
    """Table lines of solved phases (in the order solved), from the solutions themselves."""
    n, dx = scene.grid.resolve(scene.a0)
    x = (np.arange(n) - (n - 1) // 2) * dx
    X, Y = np.meshgrid(x, x, indexing="ij")
    slope = scene.stroke_indenter.slope_x(X, Y)
    xi0 = float(getattr(scene.motion, "xi0", np.nan))
    rows = []
    for w, s in zip(_phases_to_solve(scene), sols, strict=False):
        load = float(s.pressure.sum())  # mu = Ft / Fn = -sum(p dh/dx) / sum(p), as the engine
        mu = -float(np.sum(s.pressure * slope)) / load if load > 0 else math.nan
        xc = float(scene.motion.xc(w)) / xi0
        area = phase_area(
            s.pressure, s.contact, scene.material, dx, None if scene.line else dx, scene.grid.periodic
        )[0]
        rows.append(_row(w, xc, mu, s.penetration, area, s.iterations, s.status))
    return rows
