"""Error against run time for the three methods, against a fine exact march: the Pareto front.

Run: python benchmarks/method_pareto.py [--cells 8,16,32,48] [--march-cells 8,16,32] [--reference 64]
                                        [--phases 32] [--out DIR]

The paper's case (Xi = 5, Gamma = 0.22, Einf/E0 = 11) over a cycle: the time-parametric loop, the
exact periodic method (at the scene's phases, and at twice as many, reported at the scene's) and
the exact lab march, on a ladder of grids, each against the march on the finest grid (the
reference). Error: max over the phases of |mu - mu_ref| / max|mu_ref| (the total error: grid and
method together), and the largest relative penetration difference; beside it the run's own total
estimate (max of mu_error / max|mu_ref|). Wall time: the run with error_estimate = false (its cost),
and with the default estimate. Writes benchmarks/method_pareto.md and docs/figures/method_pareto.png
(with --out DIR, both into DIR), headed by the command and the commit. Outside the test suite.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
import warnings
from pathlib import Path

import _provenance
import matplotlib.pyplot as plt
import numpy as np
from error_vs_time import pareto  # the Pareto front of benchmarks/error_vs_time.py

import spectralrecip as sr
from spectralrecip import greens

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from tests.conftest import make_scene  # noqa: E402  (the tests' scene builder: the paper's case)


def _solve(cells: float, phases: int, **solver):  # noqa: ANN003, ANN202
    scene = make_scene(n_phases=phases, cells=cells, fields=())
    scene = dataclasses.replace(scene, solver=dataclasses.replace(scene.solver, **solver))
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the statuses are in the table
        greens.clear_kernel_sets()  # cold kernels: each run builds its own
        ds = sr.solve(scene)
    return ds, time.perf_counter() - t0


def _row(label: str, cells: float, ds, ref, t_run: float, t_est: float) -> dict:
    ok = ~ds.recip.failed_phases().values & ~ref.recip.failed_phases().values
    scale = float(np.abs(ref.mu.values).max())
    est = ds["mu_error"].values if "mu_error" in ds else np.full(ds.sizes["wt"], np.nan)
    return {
        "method": label,
        "cells": cells,
        "solved": f"{int(ok.sum())}/{ok.size}",
        "mu err": float(np.abs(ds.mu.values - ref.mu.values)[ok].max() / scale),
        "mu estimate": float(np.nanmax(est[ok]) / scale) if np.isfinite(est[ok]).any() else np.nan,
        "penetration err": float(np.abs(ds.penetration.values / ref.penetration.values - 1)[ok].max()),
        "s": t_run,
        "s with estimate": t_est,
    }


def _runs(label: str, cells: float, phases: int, ref, report: int, **solver) -> dict:  # noqa: ANN003
    ds, t_run = _solve(cells, phases, error_estimate=False, **solver)
    est, t_est = _solve(cells, phases, **solver)
    step = phases // report
    ds = ds.isel(wt=slice(None, None, step))
    est = est.isel(wt=slice(None, None, step))
    ds["mu_error"] = est["mu_error"]
    return _row(label, cells, ds, ref, t_run, t_est)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", default="8,16,32,48")
    ap.add_argument("--march-cells", default="8,16,32")
    ap.add_argument("--reference", type=float, default=64)
    ap.add_argument("--phases", type=int, default=32)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    cmd = _provenance.command(
        "method_pareto.py", _provenance.options({k: v for k, v in vars(args).items() if v})
    )
    out_dir = args.out or ROOT / "benchmarks"
    fig_dir = ROOT / "docs" / "figures" if args.out is None else out_dir
    N = args.phases
    ref, t_ref = _solve(args.reference, N, method="march", error_estimate=False)
    print(f"reference march at {args.reference:g} cells: {t_ref:.1f} s", flush=True)
    rows = []
    for c in [float(x) for x in args.cells.split(",")]:
        rows.append(_runs("time-parametric", c, N, ref, N))
        rows.append(_runs(f"periodic, {N} phases", c, N, ref, N, method="periodic"))
        rows.append(_runs(f"periodic, {2 * N} phases", c, 2 * N, ref, N, method="periodic"))
        print(rows[-3:], flush=True)
    for c in [float(x) for x in args.march_cells.split(",")]:
        rows.append(_runs("march", c, N, ref, N, method="march"))
        print(rows[-1], flush=True)
    keys = list(rows[0])
    fmt = lambda v: f"{v:.3g}" if isinstance(v, float) else str(v)  # noqa: E731
    lines = [
        "# Error against run time: time-parametric, periodic and march, against a fine march",
        "",
        f"The paper's case, {N} phases over a cycle; reference: the march at {args.reference:g} cells "
        f"({t_ref:.0f} s). 'mu err': max |mu - mu_ref| / max|mu_ref| over the phases solved in both "
        "(grid and method error together); 'mu estimate': the run's own total estimate, max of mu_error "
        "/ max|mu_ref|; 's': wall time with error_estimate = false, 's with estimate': with the default "
        "estimate; shared 2-core machine (noisy). Pareto front (mu err against s): "
        + ", ".join(
            f"{rows[i]['method']} {rows[i]['cells']:g}" for i in pareto([(r["s"], r["mu err"]) for r in rows])
        )
        + ".",
        "",
        "| " + " | ".join(keys) + " |",
        "|" + "---|" * len(keys),
    ]
    lines += ["| " + " | ".join(fmt(r[k]) for k in keys) + " |" for r in rows]
    (out_dir / "method_pareto.md").write_text(_provenance.markdown(cmd) + "\n".join(lines) + "\n")
    print("\n".join(lines))
    _figure(rows, fig_dir / "method_pareto.png")


def _figure(rows: list[dict], path: Path) -> None:
    fig, ax = plt.subplots(figsize=(6.5, 4.5), constrained_layout=True)
    for method, marker in zip(dict.fromkeys(r["method"] for r in rows), "osdx^v", strict=False):
        mine = [r for r in rows if r["method"] == method]
        (line,) = ax.loglog([r["s"] for r in mine], [r["mu err"] for r in mine], marker + "-", label=method)
        ax.loglog(
            [r["s"] for r in mine],
            [r["mu estimate"] for r in mine],
            marker,
            mfc="none",
            color=line.get_color(),
        )
        for r in mine:
            ax.annotate(
                f"{r['cells']:g}",
                (r["s"], r["mu err"]),
                fontsize=7,
                xytext=(3, 3),
                textcoords="offset points",
            )
    pts = [(r["s"], r["mu err"]) for r in rows]
    front = pareto(pts)
    ax.loglog([pts[i][0] for i in front], [pts[i][1] for i in front], "k--", lw=1, label="Pareto front")
    ax.set(
        xlabel="wall time of the loop, s (no estimate)",
        ylabel="max |mu - mu_ref| / max |mu_ref|",
        title="Error against a fine march (hollow: the run's own estimate)",
    )
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=120)


if __name__ == "__main__":
    main()
