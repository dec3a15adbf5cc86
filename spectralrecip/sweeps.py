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
import sys
import time
import tomllib
import uuid
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from ._version import __version__
from .scene import Scene, scene_from_dict
from .sweepdata import combine, write
from .sweepfile import Case, SweepSpec, make_spec

#: per-phase variables kept from ``solve`` (the error estimate's only in the cases that have it)
PHASE_VARS = (
    "Fn", "Ft", "mu", "penetration", "contact_area", "xc", "velocity", "converged", "load_error",
    "iterations", "linear_iterations", "solve_time", "mirrored", "status",
    "mu_error", "penetration_error", "contact_area_error",
)  # fmt: skip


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

    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    n = workers or cores or 1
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
    own = None
    if todo and client is None:
        if scheduler:
            from distributed import Client

            try:
                client = own = Client(scheduler, timeout="10s")
            except OSError as exc:
                raise OSError(f"--scheduler {scheduler}: cannot reach the dask scheduler ({exc})") from None
        else:
            client, own = _local_client(workers)
    bar = tqdm(total=len(cases), initial=len(results), desc="sweep", unit="case", file=sys.stderr,
               disable=not progress)  # fmt: skip
    try:
        if todo:
            _run(client, todo, keys, spec, folder, results, bar)
    finally:
        bar.close()
        if own is not None:
            if client is not own:
                client.close()
            own.close()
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

    # each submission its own task key: a key the scheduler still holds from an earlier run (an erred
    # task released but not yet forgotten) would hand that run's result back (seen under load in the
    # suite's lost-worker test)
    run = uuid.uuid4().hex[:8]
    futures = {
        client.submit(
            run_case, c.scene.to_toml(), spec.fields, spec.field_wt, key=f"case-{keys[c.number]}-{run}", pure=False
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


__all__ = ["PHASE_VARS", "case_key", "combine", "run_case", "sweep", "write"]
