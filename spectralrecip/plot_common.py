"""What the figures share (``plot``, ``plot_curves``): labels of phases, groups and methods, the
colour of failed phases, the phases picked for panels; pyplot imported on first use."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import xarray as xr

#: colour of failed phases
FAILED = "0.55"


def _plt():
    """pyplot, imported on first use (matplotlib picks a headless backend by itself)."""
    import matplotlib.pyplot as plt

    return plt


def _tidy(x: float, scale: float = 1.0, digits: int = 3) -> str:
    """x with ``digits`` significant digits; 0 when |x| < 1e-9 scale (no '6.12e-17', no '-0')."""
    x = float(x)
    if not np.isfinite(x):
        return str(x)
    if abs(x) < 1e-9 * abs(scale):
        return "0"
    return f"{x:.{digits}g}"


def phase_label(wt: float) -> str:
    """'ωt = -0.36π' from a phase in rad (rounded to 1e-3 π; 0 and ±π written plainly)."""
    v = round(float(wt) / np.pi, 3) + 0.0
    if v == 0.0:
        return "\u03c9t = 0"
    text = {1.0: "\u03c0", -1.0: "\u2212\u03c0"}.get(v, f"{v:g}\u03c0".replace("-", "\u2212"))
    return f"\u03c9t = {text}"


def _speed_scale(ds: xr.Dataset) -> float:
    """A speed to compare velocities with: xi0 omega, or a0/tau (Pi = 1) for steady sliding."""
    if "xi0" in ds.attrs and "omega" in ds.attrs:
        return float(ds.attrs["xi0"]) * float(ds.attrs["omega"])
    tau = np.atleast_1d(ds.attrs.get("tau", 1.0))
    return float(ds.attrs.get("a0", 1.0)) / float(np.max(tau))


def groups_label(ds: xr.Dataset) -> str:
    """'Pi = .., Xi = .., Gamma = ..' from the Dataset's attrs (what it has)."""
    parts = []
    for key, sym in (("Pi", "\u03a0"), ("Xi", "\u039e"), ("Gamma", "\u0393")):
        if key in ds.attrs:
            v = np.atleast_1d(ds.attrs[key])
            parts.append(f"{sym} = " + ", ".join(_tidy(x) for x in v))
    if ds.attrs.get("kind") == "sliding":
        parts.append(f"steady sliding, v = {_tidy(ds.attrs['v'], _speed_scale(ds))}")
    return ", ".join(parts)


def _estar0(ds: xr.Dataset) -> float:
    return float(ds.attrs["E0"]) / (1.0 - float(ds.attrs["nu"]) ** 2)


def _pick_phases(ds: xr.Dataset, wt: Sequence[float] | None, most: int = 6) -> list[int]:
    kept = ds["field_kept"].values if "field_kept" in ds else np.ones(ds.sizes["wt"], dtype=bool)
    idx = np.flatnonzero(kept)
    if wt is not None:
        return [int(np.argmin(np.abs(ds.wt.values - w))) for w in wt]
    if idx.size > most:
        idx = idx[np.linspace(0, idx.size - 1, most).round().astype(int)]
    return [int(i) for i in idx]


def method_label(ds: xr.Dataset) -> str:
    """'time-parametric' or 'exact march', from the Dataset's attrs."""
    return "exact march" if ds.attrs.get("solver_method") == "march" else "time-parametric"


def _phase_title(ds: xr.Dataset, i: int) -> str:
    if ds.attrs.get("kind") == "sliding":
        return f"v = {_tidy(ds.velocity[i], _speed_scale(ds))}"
    return phase_label(float(ds.wt[i]))


def _status(ds: xr.Dataset, i: int) -> str:
    return str(ds["status"].values[i]) if "status" in ds else "not converged"
