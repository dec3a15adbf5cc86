"""The Dataset of a sweep: the cases' Datasets on the sweep's dimensions, its units, attrs and file.

``combine`` puts the per-case Datasets of ``sweeps.run_case`` (dims ``wt``, and ``field_wt, i, j``
for fields) on one dimension per axis (``mode = "product"``) or on ``case`` (``"zip"``), the axes as
coordinates with units and long names, the sweep file verbatim in ``attrs["sweep_file"]``;
``write`` writes it to NetCDF or zarr under a temporary name, then renames it.
"""

from __future__ import annotations

import os
import shutil
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from ._version import __version__
from .scene import Scene, to_toml
from .sweepfile import GROUPS, Case, SweepSpec

_CASE_META = {
    "case_status": ("1", "outcome of the case: ok, failed_phases (see status) or error (see case_message)"),
    "case_message": ("1", "the exception of a case that raised, or the warnings of its solve"),
    "case_time": ("s", "wall time of the case on its worker"),
    "case_cpu_time": ("s", "CPU time of the case's worker process during the case (all its threads)"),
    "W": ("force*length", "dissipated energy per cycle W = -closed int Ft dxc (NaN unless all converged)"),
    "max_abs_mu": ("1", "max |mu| over the converged phases"),
    "a0": ("length", "Hertz radius with the relaxed modulus E0*"),
    "dx": ("length", "cell size of the contact grid"),
}


def combine(spec: SweepSpec, cases: list[Case], results: dict[int, xr.Dataset]) -> xr.Dataset:
    """The cases' Datasets on the sweep's dimensions (axes, or ``case``), plus wt."""
    names = list(spec.axes)
    dims = tuple(names) if spec.mode == "product" else ("case",)
    shape = spec.shape
    first = results[cases[0].number]
    wt = first["wt"].values
    nf = max((r.sizes.get("i", 0) for r in results.values()), default=0)
    data: dict[str, tuple] = {}
    variables = [v for v in first.data_vars if v not in ("pressure", "displacement", "contact")]
    for name in variables:
        var = first[name]
        kind = object if name in ("status", "case_status", "case_message") else var.dtype
        arr = np.empty(shape + var.shape, dtype=kind)
        for c in cases:
            r = results[c.number]
            if r.sizes.get("wt", wt.size) != wt.size or not np.allclose(r["wt"].values, wt):
                raise RuntimeError(f"sweep: case {c.number} has other phases than case 0")
            values = r[name].values
            if kind is object:  # Python strings (a 0-d value would be stored as an array object)
                values = str(values.item()) if values.ndim == 0 else values.astype(str).astype(object)
            arr[c.index] = values
        data[name] = (dims + var.dims, arr)
    for name in spec.fields:
        arr = np.full(shape + (len(spec.field_wt or ()), nf, nf), np.nan)
        for c in cases:
            r = results[c.number]
            if name in r:
                n = r.sizes["i"]
                lo = (nf - n) // 2
                arr[c.index][:, lo : lo + n, lo : lo + n] = r[name].values
        data[name] = (dims + ("field_wt", "i", "j"), arr)
    coords: dict[str, Any] = {"wt": ("wt", wt, {"units": "rad", "long_name": "phase omega t"})}
    for name in names:
        coords[name] = ((dims[0] if spec.mode == "zip" else name), spec.axes[name], spec.axis_attrs(name))
    if spec.mode == "zip":
        coords["case"] = ("case", np.arange(shape[0]), {"long_name": "case number"})
    if spec.fields:
        coords["field_wt"] = (
            "field_wt",
            list(spec.field_wt or ()),
            {"units": "rad", "long_name": "phases of the fields"},
        )
        coords["i"] = ("i", np.arange(nf) - nf // 2, {"long_name": "cell index along x (x = i dx)"})
        coords["j"] = ("j", np.arange(nf) - nf // 2, {"long_name": "cell index along y (y = j dx)"})
    out = xr.Dataset(data, coords=coords, attrs=_attrs(spec, cases))
    _units(out, cases[0].scene, first)
    return out


def _units(out: xr.Dataset, scene: Scene, first: xr.Dataset) -> None:
    from .results import _meta
    from .units import combine as unit

    u = scene.units
    meta = _meta({"length": u.length, "force": u.force, "time": u.time, "pressure": u.pressure})
    sub = {"force*length": unit((u.force, 1), (u.length, 1)), "length": u.length}
    for name in out.data_vars:
        if name in meta:
            out[name].attrs.update(units=meta[name][0], long_name=meta[name][1])
        elif name in _CASE_META:
            units, long = _CASE_META[name]
            out[name].attrs.update(units=sub.get(units, units), long_name=long)
        elif name.startswith("group_"):
            out[name].attrs.update(units="1", long_name=GROUPS[name[6:]][2] + " (as solved)")
        elif name in first and first[name].attrs:
            out[name].attrs.update(first[name].attrs)
    for name in ("mu_error", "penetration_error", "contact_area_error"):
        base = {"mu": "1", "penetration": u.length, "contact_area": unit((u.length, 2))}[name[:-6]]
        out[name].attrs.update(units=base, long_name=f"error estimate of {name[:-6]} (NaN: not estimated)")


def _attrs(spec: SweepSpec, cases: list[Case]) -> dict[str, Any]:
    chosen = [c.number for c in cases if c.error_estimate]
    return {
        "title": "spectralrecip parameter sweep",
        "spectralrecip_version": __version__,
        "mode": spec.mode,
        "cases": len(cases),
        "sweep_file": spec.text or _spec_toml(spec),
        "base_scene": to_toml(spec.base),
        "error_estimate_cases": ", ".join(map(str, chosen)) or "none (off by default in sweeps)",
        "shared_between_cases": "nothing: every case builds its own kernels",
    }


def _spec_toml(spec: SweepSpec) -> str:
    """A sweep made in Python, written as a sweep file (what ``sweepfile.read_sweep`` reads)."""
    head = {"mode": spec.mode, "fields": list(spec.fields), "error_estimate": spec.error_estimate}
    if spec.field_wt:
        head["field_wt"] = list(spec.field_wt)
    lines = [f"{k} = {_value(v)}" for k, v in head.items()]
    lines += ["", "[axes]"] + [
        f'"{k}" = {_value(list(np.asarray(v).tolist()))}' for k, v in spec.axes.items()
    ]
    body = to_toml({f"base.{t}": b for t, b in spec.base.items()})
    return "\n".join(lines) + "\n\n" + body


def _value(v: Any) -> str:
    return to_toml({"t": {"v": v}}).splitlines()[1][4:]


def write(ds: xr.Dataset, out: str | Path) -> None:
    """Write the sweep's Dataset to ``out`` (.nc NetCDF, or a .zarr store) under a temporary name, then rename."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.{os.getpid()}.part")
    try:
        if out.suffix == ".zarr":
            with warnings.catch_warnings():  # zarr 3: consolidated metadata is not in the v3 spec (yet)
                warnings.filterwarnings("ignore", "Consolidated metadata", UserWarning)
                ds.to_zarr(tmp, mode="w")
            if out.exists():
                shutil.rmtree(out)
        else:
            ds.to_netcdf(tmp, engine="netcdf4")
        os.replace(tmp, out)
    except BaseException:
        if tmp.is_dir():
            shutil.rmtree(tmp, ignore_errors=True)
        else:
            tmp.unlink(missing_ok=True)
        raise
