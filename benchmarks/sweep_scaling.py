"""Scaling of ``spectralrecip sweep``: a 16-case Xi x Gamma map of the paper's case on 1 and 2 workers.

Run: python benchmarks/sweep_scaling.py [--Xi 0.5,1,5,20] [--gamma 0.05,0.1,0.15,0.22] [--phases 64]
                                        [--cells 32] [--workers 1,2] [--repeat 2] [--out DIR]
cases/putignano2016.toml with the axes Xi and Gamma (``sweepfile``: tau = Xi/omega, xi0 = a0/Gamma),
no fields, no error estimate. For each worker count a LocalCluster of single-threaded worker
processes is started and warmed up (one tiny case: imports, FFTW plans) before the clock starts,
then the whole sweep is timed (``sr.sweep(..., client)``, no cache), ``--repeat`` times, keeping the
fastest. Efficiency = T(1) / (n T(n)). Then, in this process, the share of the kernels in one case
(what cases differing only in the load could share; not implemented). The machine is shared: the load average is recorded before
and after each run. Writes benchmarks/sweep_scaling.md (or into DIR), headed by the command and the
commit. Outside the test suite.
"""

import argparse
import os
import time
from pathlib import Path

import _provenance
import numpy as np

import spectralrecip as sr
from spectralrecip.greens import clear_kernel_sets

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "cases" / "putignano2016.toml"


def _floats(text: str) -> list[float]:
    return [float(v) for v in text.split(",")]


def base_scene(phases: int, cells: float) -> dict:
    """The paper's scene tables with these phases and cells."""
    import tomllib

    d = tomllib.loads(CASE.read_text())
    d["phases"] = {"n": phases}
    d["grid"]["cells"] = cells
    return d


def timed(base: dict, axes: dict, workers: int, repeat: int) -> tuple[float, object, tuple, tuple]:
    """Fastest wall time (s) of the sweep on a warmed-up LocalCluster of ``workers`` processes."""
    from distributed import Client, LocalCluster

    one = {
        k: "1" for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "PYFFTW_NUM_THREADS")
    }
    with (
        LocalCluster(n_workers=workers, threads_per_worker=1, dashboard_address=":0", env=one) as cluster,
        Client(cluster) as client,
    ):
        client.run(lambda: __import__("spectralrecip.engine"))  # every worker imports the package
        warm = {**base, "phases": {"n": 4}, "grid": {**base["grid"], "cells": 8}}
        sr.sweep(warm, {"Xi": [5.0] * workers}, client, mode="zip", progress=False)
        best, ds = np.inf, None
        load_before = os.getloadavg()
        for _ in range(repeat):
            client.run(clear_kernel_sets)  # cold kernels in every repeat (a worker keeps its sets)
            t0 = time.perf_counter()
            run = sr.sweep(base, axes, client, progress=False)
            wall = time.perf_counter() - t0
            if wall < best:  # the fastest run, with its own case times
                best, ds = wall, run
        return best, ds, load_before, os.getloadavg()


def kernel_share(base: dict, Xi: float, Gamma: float) -> tuple[float, float, float]:
    """(solve s, kernel set-up s, per-phase kernels s) of one case in this process, one thread: the
    work that cases differing only in the load could share with the grid in absolute units."""
    import tomllib
    import warnings

    from threadpoolctl import threadpool_limits

    from spectralrecip.greens import KernelAssembler
    from spectralrecip.phases import mirror_sources
    from spectralrecip.sweepfile import make_spec

    (case,) = make_spec(base, {"Xi": [Xi], "Gamma": [Gamma]}).cases()
    scene = sr.scene_from_dict(tomllib.loads(case.scene.to_toml()))
    with threadpool_limits(limits=1), warnings.catch_warnings():  # one thread, as a sweep's worker
        warnings.simplefilter("ignore", sr.ValidityWarning)
        warnings.simplefilter("ignore", sr.ConvergenceWarning)  # failed phases: in the case counts above
        clear_kernel_sets()
        t0 = time.perf_counter()
        sr.solve(scene, threads=1)
        t_solve = time.perf_counter() - t0
        n, dx = scene.grid.resolve(scene.a0)
        wt = np.asarray(scene.wt)
        solved = wt[mirror_sources(wt, scene.mirrored) < 0]
        t0 = time.perf_counter()
        assembler = KernelAssembler(scene.material, scene.motion, (n, n), dx, solved)
        t_setup = time.perf_counter() - t0
        t0 = time.perf_counter()
        for i in range(solved.size):
            assembler.kernel(i)
        return t_solve, t_setup, time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--Xi", default="0.5,1,5,20")
    ap.add_argument("--gamma", default="0.05,0.1,0.15,0.22")
    ap.add_argument("--phases", type=int, default=64)
    ap.add_argument("--cells", type=float, default=32.0)
    ap.add_argument("--workers", default="1,2")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks")
    args = ap.parse_args()
    cmd = _provenance.command(
        "sweep_scaling.py",
        ["--Xi", args.Xi, "--gamma", args.gamma, "--phases", str(args.phases), "--cells", f"{args.cells:g}",
         "--workers", args.workers, "--repeat", str(args.repeat)],
    )  # fmt: skip
    base = base_scene(args.phases, args.cells)
    axes = {"Xi": _floats(args.Xi), "Gamma": _floats(args.gamma)}
    ncases = len(axes["Xi"]) * len(axes["Gamma"])
    rows, t1, ref = [], None, None
    for n in (int(w) for w in args.workers.split(",")):
        wall, ds, before, after = timed(base, axes, n, args.repeat)
        t1 = wall if t1 is None else t1
        busy, cpu = float(ds.case_time.sum()), float(ds.case_cpu_time.sum())
        rows.append((n, wall, t1 / (n * wall), busy, busy / (n * wall), cpu, before, after))
        print(
            f"{n} workers: {wall:.2f} s (sum of case times {busy:.2f} s), load {before} -> {after}",
            flush=True,
        )
        if ref is None:
            ref = ds
        else:  # the same map whatever the worker count
            np.testing.assert_array_equal(ds.mu.values, ref.mu.values)
    status = ref.case_status.values.astype(str).ravel()
    mean_case, mean_cpu = float(ref.case_time.mean()), float(ref.case_cpu_time.mean())
    per_core = 10_000 / 100
    lines = [
        _provenance.markdown(cmd),
        f"# Sweep scaling: {ncases} cases (Xi x Gamma = {len(axes['Xi'])} x {len(axes['Gamma'])}) of the paper's case, "
        f"{args.phases} phases, {args.cells:g} cells across 2 a0, no error estimate\n",
        f"Xi = {axes['Xi']}, Gamma = {axes['Gamma']}. Cases: "
        + ", ".join(f"{(status == s).sum()} {s}" for s in ("ok", "failed_phases", "error"))
        + f". Wall time of the whole sweep on a warmed-up LocalCluster (best of {args.repeat}); "
        "efficiency = T(1) / (n T(n)). The 2-core machine is shared with two other sessions: the load "
        "average (1, 5, 15 min) before and after each run says how busy it was.\n",
        "Occupancy = sum of the case wall times / (n T(n)): the fraction of the time the workers were "
        "running a case (the scheduler's and the client's share is the rest). Case CPU = sum of the "
        "CPU time of the worker processes during their cases: when it stays while the case wall times "
        "grow, the workers waited for a core taken by other jobs, not for the sweep.\n",
        "| workers | wall time (s) | efficiency | sum of case wall times (s) | occupancy | sum of case CPU (s) "
        "| load before | load after |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for n, wall, eff, busy, occ, cpu, before, after in rows:
        fmt = lambda la: " ".join(f"{v:.2f}" for v in la)
        lines.append(
            f"| {n} | {wall:.2f} | {eff:.0%} | {busy:.2f} | {occ:.0%} | {cpu:.2f} | {fmt(before)} | {fmt(after)} |"
        )
    slowest = float(ref.case_time.max())
    kb = ref.nbytes / ncases / 1e3
    lines += [
        "",
        "## A 10 000-case map on a 100-core cluster (estimate, not measured)",
        "",
        f"Mean case here: {mean_case:.2f} s wall, {mean_cpu:.2f} s CPU (slowest {slowest:.2f} s wall), at "
        f"{args.phases} phases and {args.cells:g} cells. Xi x Gamma x load x Einf/E0 = 10 000 cases on 100 "
        f"single-threaded workers is {per_core:.0f} cases per worker: {per_core * mean_cpu / 60:.1f} min on "
        f"dedicated cores (the CPU time per case; {per_core * mean_case / 60:.1f} min at this machine's "
        "contended wall time per case), plus the cluster's start-up, as long as the cluster keeps its "
        f"workers busy (occupancy {rows[-1][4]:.0%} here with 2 workers). The cost of a case grows with "
        "the resolution (cells^2 log cells per FFT, more active-set iterations) and varies from case to "
        "case, which the dynamic scheduling absorbs while there are many more cases than workers. The "
        "scheduler's own cost, of the order of 1 ms per task as dask documents it, is ~10 s for the "
        f"map; each result is {kb:.0f} kB in memory (no fields), {10_000 * kb / 1e3:.0f} MB for the map, "
        "received and written by the client one case file at a time: "
        f"{100 / mean_cpu:.0f} files per second for 100 workers at this case time (not measured here).",
        "",
    ]
    lines += [
        "## What a case that shares the kernels saves",
        "",
        "The kernels (Bessel-series trail spectra of all the solved phases, then one kernel per phase) do "
        "not depend on the load or the indenter: cases differing only in those share them on a worker "
        "when the grid is in absolute units ([grid] n, dx; greens.kernel_set). Their share of one case, "
        "measured in this process on one thread (the solve includes its own kernels, built cold):",
        "",
        "| Xi | Gamma | solve (s) | kernel set-up (s) | per-phase kernels (s) | share |",
        "|---|---|---|---|---|---|",
    ]
    for xi in (1.0, 5.0):
        t_solve, t_setup, t_kernels = kernel_share(base, xi, 0.22)
        lines.append(
            f"| {xi:g} | 0.22 | {t_solve:.2f} | {t_setup:.2f} | {t_kernels:.2f} | {(t_setup + t_kernels) / t_solve:.0%} |"
        )
    lines.append("")
    out = args.out / "sweep_scaling.md"
    out.write_text("\n".join(lines))
    print(out.read_text())


if __name__ == "__main__":
    main()
