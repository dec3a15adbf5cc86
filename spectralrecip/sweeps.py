"""Parameter sweeps: every case of a sweep file solved as a task on ``dask.distributed``.

``sweep(base, axes)`` returns one ``xarray.Dataset`` with one dimension per axis (``mode =
"zip"``: one ``case`` dimension, the axes as its coordinates) plus ``wt``. Per case and phase it
keeps the scalars of ``solve`` (``mu``, ``Ft``, ``Fn``, ``penetration``, ``contact_area``,
``status``, ...); per case ``case_status`` ("ok", "failed_phases", "error"), ``case_message``,
``case_time`` (s, the case's wall time on its worker), ``W`` (dissipated energy per cycle, force
length, NaN unless every phase converged over a full cycle), ``max_abs_mu`` (over the converged
phases), ``a0``, ``dx`` and the groups ``group_Xi`` ... as solved. Fields only when asked, and
only at the phases ``field_wt``, on cell indices ``i``, ``j`` (x = i dx; padded with NaN to the
largest grid). A case that raises, or has failed phases, is recorded and never stops the sweep.

Execution: by default a ``LocalCluster`` of one single-threaded worker process per core; each
case runs with one FFTW thread and one BLAS/OpenMP thread (threadpoolctl), so that the workers do
not oversubscribe the cores. The FFTW wisdom is read once per worker process and written by
rename (``convolution``), so workers sharing a home never see a half-written file.

Storage and resume: with ``cache=DIR`` each finished case is written to its own NetCDF file in DIR
(a temporary name, then renamed) as soon as it arrives at the client, named by a hash of its
scene and options; a re-run skips the cases whose file is there. The final Dataset is built
from the case files the same way in both runs, so an interrupted and resumed sweep gives the same
Dataset as an uninterrupted one (apart from the timings ``case_time``, ``case_cpu_time`` and
``solve_time``).

The error estimate (a second solve on cells twice as large) is off in sweeps unless asked for
(``error_estimate = "corners"``, ``"all"`` or case numbers): ``mu_error`` ... are NaN elsewhere.

Nothing is shared between cases (each task builds its own kernels): see the README, "Parameter
sweeps", for the keys whose cases could share the Bessel spectra.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
import time
import tomllib
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from ._version import __version__
from .scene import Scene, scene_from_dict, to_toml
from .sweepfile import GROUPS, Case, SweepSpec, make_spec

#: per-phase variables kept from ``solve`` (the error estimate's only in the cases that have it)
PHASE_VARS = (
    "Fn", "Ft", "mu", "penetration", "contact_area", "xc", "velocity", "converged", "load_error",
    "iterations", "linear_iterations", "solve_time", "mirrored", "status",
    "mu_error", "penetration_error", "contact_area_error",
)  # fmt: skip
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


def case_key(case: Case, fields: Sequence[str], field_wt: Sequence[float] | None) -> str:
    """Hash of what makes a case's result: its scene, the kept fields and the package version."""
    text = f"{__version__}\n{case.scene.to_toml()}\n{list(fields)}\n{list(field_wt or ())}"
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def run_case(scene_toml: str, fields: Sequence[str], field_wt: Sequence[float] | None) -> xr.Dataset:
    """Solve one case single-threaded and reduce it to what a sweep keeps (worker side).

    Never raises for the case itself: an exception becomes ``case_status = "error"``.
    """
    from threadpoolctl import threadpool_limits

    from .engine import solve

    t0, cpu0 = time.perf_counter(), time.process_time()
    scene = scene_from_dict(tomllib.loads(scene_toml))
    with threadpool_limits(limits=1), warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            ds = solve(scene, threads=1)
        except Exception as exc:  # noqa: BLE001 - recorded, never stops the sweep
            return _error_case(scene, f"{type(exc).__name__}: {exc}", _since(t0, cpu0))
    message = "; ".join(sorted({f"{w.category.__name__}: {w.message}" for w in caught}))
    return _reduce(ds, scene, fields, field_wt, message, _since(t0, cpu0))


def _since(t0: float, cpu0: float) -> tuple[float, float]:
    """(wall, CPU) seconds since (t0, cpu0)."""
    return time.perf_counter() - t0, time.process_time() - cpu0


def _groups(scene: Scene) -> dict[str, float]:
    mat, mot = scene.material, scene.motion
    estar0 = mat.reduced(mat.E0)
    out = {"load_ratio": scene.Fn / (scene.indenter.R**2 * estar0), "Einf_over_E0": mat.Einf / mat.E0}
    tau = mat.tau[0] if len(mat.tau) == 1 else np.nan
    if mot.kind == "reciprocating":
        out.update(Xi=mot.omega * tau, Gamma=scene.a0 / mot.xi0, Pi=tau * mot.omega * mot.xi0 / scene.a0)
    else:
        out.update(Xi=np.nan, Gamma=np.nan, Pi=np.nan)
    return out


def _case_vars(scene: Scene, status: str, message: str, seconds: tuple[float, float]) -> dict[str, Any]:
    d: dict[str, Any] = {"case_status": status, "case_message": message, "case_time": seconds[0]}
    d.update(case_cpu_time=seconds[1], a0=scene.a0)
    d.update({f"group_{k}": v for k, v in _groups(scene).items()})
    return d


def _reduce(
    ds: xr.Dataset,
    scene: Scene,
    fields: Sequence[str],
    field_wt: Sequence[float] | None,
    message: str,
    seconds: tuple[float, float],
) -> xr.Dataset:
    from .failures import failed_mask

    failed = failed_mask(ds)
    out = xr.Dataset(coords={"wt": ds["wt"].values})
    for name in PHASE_VARS:
        if name in ds:
            out[name] = ("wt", ds[name].values.astype(str) if name == "status" else ds[name].values)
        else:
            out[name] = ("wt", np.full(ds.sizes["wt"], np.nan))
    W = np.nan
    if ds.recip.covers_cycle() and not failed.any():
        W = ds.recip.dissipated_energy()
    mu = np.abs(ds["mu"].values[~failed])
    status = "failed_phases" if failed.any() else "ok"
    if failed.any():
        message = f"{int(failed.sum())} of {failed.size} phases failed" + (f"; {message}" if message else "")
    scalars = _case_vars(scene, status, message, seconds)
    scalars.update(
        W=W, max_abs_mu=float(mu.max()) if mu.size else np.nan, dx=float(ds.attrs.get("dx", np.nan))
    )
    for k, v in scalars.items():
        out[k] = ((), v)
    if fields:
        idx = [int(np.argmin(np.abs(ds["wt"].values - w))) for w in field_wt or ()]
        n = ds.sizes["x"]
        for name in fields:
            out[name] = (("field_wt", "i", "j"), ds[name].values[idx].astype(float))
        out = out.assign_coords(
            field_wt=list(field_wt or ()), i=np.arange(n) - n // 2, j=np.arange(n) - n // 2
        )
    return out


def _error_case(scene: Scene, message: str, seconds: tuple[float, float]) -> xr.Dataset:
    wt = np.asarray(scene.wt)
    out = xr.Dataset(coords={"wt": wt})
    for name in PHASE_VARS:
        fill = {"status": "not_run", "converged": False, "mirrored": False}.get(name)
        if name in ("iterations", "linear_iterations"):
            fill = -1
        out[name] = ("wt", np.full(wt.size, np.nan if fill is None else fill))
    for k, v in {
        **_case_vars(scene, "error", message, seconds),
        "W": np.nan,
        "max_abs_mu": np.nan,
        "dx": np.nan,
    }.items():
        out[k] = ((), v)
    return out


def _write_case(ds: xr.Dataset, path: Path) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.part")
    try:
        ds.to_netcdf(tmp, engine="netcdf4")
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _local_client(workers: int | None) -> tuple[Any, Any]:
    from distributed import Client, LocalCluster

    n = workers or len(os.sched_getaffinity(0))
    one = {
        k: "1" for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "PYFFTW_NUM_THREADS")
    }
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0", env=one)
    return Client(cluster), cluster


def sweep(
    base: Scene | dict[str, Any] | str | Path | None,
    axes: dict[str, Any],
    client: Any = None,
    *,
    mode: str = "product",
    fields: Sequence[str] = (),
    field_wt: Sequence[float] | None = None,
    error_estimate: bool | str | Sequence[int] = False,
    cache: str | Path | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    spec: SweepSpec | None = None,
) -> xr.Dataset:
    """Solve every case of a sweep and gather them in one Dataset (module docstring).

    Parameters
    ----------
    base : Scene, dict of scene tables, scene path, or None (the paper's case)
        The scene every case starts from.
    axes : dict
        Axis name (a dotted scene key such as ``"material.tau"``, or a group ``Xi``, ``Gamma``,
        ``Pi``, ``load_ratio``, ``Einf_over_E0``; ``sweepfile`` states what each group holds
        fixed) -> a list of values or a range ``{"start", "stop", "num", "log"}``.
    client : distributed.Client, optional
        Run on this cluster. Default: ``scheduler`` if given, else a LocalCluster of ``workers``
        single-threaded processes (default one per core), closed at the end.
    mode : {"product", "zip"}
        Every combination of the axes, or the axes' values taken together.
    fields, field_wt :
        Fields ("pressure", "displacement", "contact") to keep, at the phases field_wt (rad).
    error_estimate : bool, "all", "corners" or case numbers
        The cases that get the error estimate (default none; "corners": the corners of the map).
    cache : path, optional
        Folder of the per-case files (resume); None keeps nothing on disk.
    progress : bool
        A progress bar over the cases on stderr.
    spec : SweepSpec, optional
        An already parsed sweep (``sweepfile.read_sweep``), instead of base, axes and options.
    """
    from tqdm import tqdm

    if spec is None:
        spec = make_spec(
            base, axes, mode=mode, fields=fields, field_wt=field_wt, error_estimate=error_estimate
        )
    cases = spec.cases()
    keys = [case_key(c, spec.fields, spec.field_wt) for c in cases]
    folder = Path(cache) if cache is not None else None
    results: dict[int, xr.Dataset] = {}
    if folder is not None:
        folder.mkdir(parents=True, exist_ok=True)
        for c, k in zip(cases, keys, strict=True):
            path = folder / f"case{c.number:05d}-{k}.nc"
            if path.is_file():
                results[c.number] = xr.load_dataset(path)
    todo = [c for c in cases if c.number not in results]
    if results and progress:
        print(
            f"spectralrecip: sweep: {len(results)} of {len(cases)} cases already in {folder}, skipped",
            file=sys.stderr,
        )
    bar = tqdm(
        total=len(cases),
        initial=len(results),
        desc="sweep",
        unit="case",
        file=sys.stderr,
        disable=not progress,
    )
    if todo:
        own = None
        if client is None:
            if scheduler:
                from distributed import Client

                client = own = Client(scheduler, timeout="20s")
            else:
                client, own = _local_client(workers)
        try:
            _run(client, todo, keys, spec, folder, results, bar)
        finally:
            bar.close()
            if own is not None:
                if client is not own:
                    client.close()
                own.close()
    bar.close()
    return combine(spec, cases, results)


def _run(
    client: Any,
    todo: list[Case],
    keys: list[str],
    spec: SweepSpec,
    folder: Path | None,
    results: dict[int, xr.Dataset],
    bar: Any,
) -> None:
    from distributed import as_completed

    futures = {
        client.submit(
            run_case, c.scene.to_toml(), spec.fields, spec.field_wt, key=f"case-{keys[c.number]}", pure=False
        ): c
        for c in todo
    }
    for fut in as_completed(futures):
        c = futures[fut]
        try:
            ds = fut.result()
        except Exception as exc:  # noqa: BLE001 - a lost worker: recorded, not cached (a re-run retries)
            ds = _error_case(c.scene, f"task failed: {type(exc).__name__}: {exc}", (np.nan, np.nan))
        else:
            if folder is not None:
                path = folder / f"case{c.number:05d}-{keys[c.number]}.nc"
                _write_case(ds, path)
                ds = xr.load_dataset(path)  # the same values a resumed run reads
        fut.release()
        results[c.number] = ds
        bar.update(1)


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
            arr[c.index] = r[name].values.astype(str) if kind is object else r[name].values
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
