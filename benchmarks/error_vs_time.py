"""Error against run time: a ladder of discretizations for three cases (issue 5, part 2).

Run: python benchmarks/error_vs_time.py [--quick] [--out DIR]
(--quick: 8, 16, 32 cells against 64 and 16 phases; without: 8 to 64 cells against 128 and 32 phases.)
The stiff case (Einf/E0 = 1000) runs on a ladder twice as fine (its glassy contact is small);
its errors are over the phases converged in both runs, the others have no solution (status).
Writes benchmarks/error_vs_time.md and .csv, each headed by the full command and the commit,
and docs/figures/error_vs_time.png (with --out DIR, all three into DIR instead).
Outside the test suite (it takes several minutes on 2 cores).
"""

import argparse
import csv
import multiprocessing as mp
import resource
import time
import tomllib
from pathlib import Path

import _provenance
import matplotlib.pyplot as plt
import numpy as np

import spectralrecip as sr
from spectralrecip.reference import hertz

ROOT = Path(__file__).resolve().parents[1]
CASES = {
    "paper (Einf/E0 = 11)": {"Einf": 11.0},
    # the glassy contact is ~5x smaller than the E0-Hertz one: a ladder twice as fine
    "stiff (Einf/E0 = 1000)": {"Einf": 1000.0, "scale": 2},
    "elastic Hertz": {"Einf": 1.0},
}


def scene(
    Einf: float,
    cells: float,
    tolerance: float,
    n_phases: int,
    method: str = "timeparametric",
    subcells: int = 2,
) -> sr.Scene:
    d = tomllib.loads(sr.load_scene().text)
    d["material"]["Einf"] = Einf
    d["grid"]["cells"] = cells
    d["phases"] = {"n": n_phases}
    d["solver"] = {"tolerance": tolerance, "error_estimate": False, "method": method, "subcells": subcells}
    d["output"] = {"fields": [], "track": False}
    return sr.scene_from_dict(d)


def _child(args: tuple) -> dict:
    """One run in a fresh process: wall time, peak resident memory, the results."""
    case, cells, tolerance, subcells, n_phases, method = args
    t = time.perf_counter()
    ds = sr.solve(scene(CASES[case]["Einf"], cells, tolerance, n_phases, method, subcells))
    wall = time.perf_counter() - t
    keep = ds[["mu", "penetration", "contact_area", "converged", "iterations", "linear_iterations"]]
    keep.attrs = {k: ds.attrs[k] for k in ("Fn", "R", "Estar0", "cells")}
    return {"wall": wall, "rss": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, "ds": keep.load()}


def run(
    case: str, cells: float, tolerance: float, subcells: int, n_phases: int, method: str = "timeparametric"
) -> dict:
    """Run one configuration in a fresh process (so that its peak memory is its own)."""
    with mp.get_context("spawn").Pool(1) as pool:
        out = pool.apply(_child, ((case, cells, tolerance, subcells, n_phases, method),))
    ds = out["ds"]
    return {
        "case": case,
        "cells": cells,
        "tolerance": tolerance,
        "subcells": subcells,
        "wall s": out["wall"],
        "peak MiB": out["rss"],
        "iterations": int(ds.iterations.sum()),
        "gmres": int(ds.linear_iterations.sum()),
        "converged": f"{int(ds.converged.sum())}/{ds.sizes['wt']}",
        "ds": ds,
    }


def errors(row: dict, ref, case: str) -> None:
    ds = row.pop("ds")
    if case == "elastic Hertz":
        H = hertz(ds.attrs["Fn"], ds.attrs["R"], ds.attrs["Estar0"])
        row["mu err"] = float(np.abs(ds.mu).max())
        row["penetration err"] = float(np.abs(ds.penetration / H.delta - 1).max())
        row["area err"] = float(np.abs(ds.contact_area / (np.pi * H.a**2) - 1).max())
        row["reference"] = "Hertz"
        return
    # over the phases converged in both runs (the stiff case has phases without a solution)
    ok = ds.converged.values & ref.converged.values
    ds, ref = ds.isel(wt=ok), ref.isel(wt=ok)
    scale = float(np.abs(ref.mu).max())
    row["mu err"] = float(np.abs(ds.mu - ref.mu).max()) / scale
    row["penetration err"] = float(np.abs(ds.penetration / ref.penetration - 1).max())
    row["area err"] = float(np.abs(ds.contact_area / ref.contact_area - 1).max())
    row["reference"] = f"{ref.attrs['cells']:.0f} cells, {int(ok.sum())} phases converged in both"


def pareto(points: list[tuple[float, float]]) -> list[int]:
    order = sorted(range(len(points)), key=lambda i: points[i][0])
    front, best = [], np.inf
    for i in order:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


def main(quick: bool = False, out_dir: Path | None = None) -> None:
    cmd = _provenance.command(
        "error_vs_time.py", (["--quick"] if quick else []) + (["--out", str(out_dir)] if out_dir else [])
    )
    out_dir = out_dir or ROOT / "benchmarks"
    fig_dir = ROOT / "docs" / "figures" if out_dir == ROOT / "benchmarks" else out_dir
    out_dir.mkdir(parents=True, exist_ok=True)
    ladder = [8, 16, 32] if quick else [8, 16, 32, 64]
    finest = 64 if quick else 128
    n_phases = 16 if quick else 32
    rows = []
    for case in CASES:
        k = CASES[case].get("scale", 1)
        ladder_c = [k * c for c in ladder]
        ref_row = run(case, k * finest, 1e-10, 2, n_phases)
        ref = ref_row["ds"]
        for cells in ladder_c:
            for tol in (1e-6, 1e-10):
                row = run(case, cells, tol, 2, n_phases)
                errors(row, ref, case)
                rows.append(row)
                print({k: v for k, v in row.items()}, flush=True)
        row = run(case, ladder_c[1], 1e-10, 4, n_phases)  # kernel quadrature: sub-lattice dx/4
        errors(row, ref, case)
        rows.append(row)
        ref_row.pop("ds")
        errors_ref = dict(
            ref_row,
            **{"mu err": np.nan, "penetration err": np.nan, "area err": np.nan, "reference": "(reference)"},
        )
        rows.append(errors_ref)
        if CASES[case]["Einf"] != 1.0:  # the modelling error: time-parametric against the exact march
            for cells in ladder_c[1:]:
                tp = next(
                    r for r in rows if r["case"] == case and r["cells"] == cells and r["tolerance"] == 1e-10
                )
                ex = run(case, cells, 1e-10, 2, n_phases, method="march")
                ds_ex = ex.pop("ds")
                tp_ds = run(case, cells, 1e-10, 2, n_phases)["ds"]
                scale = float(np.abs(ds_ex.mu).max())
                ok = tp_ds.converged.values  # the march converged at every phase (checked in the table)
                tp_ok, ex_ok = tp_ds.isel(wt=ok), ds_ex.isel(wt=ok)
                ex.update(case=f"{case}: exact march", tolerance=1e-10)
                ex["mu err"] = float(np.abs(tp_ok.mu - ex_ok.mu).max()) / scale
                ex["penetration err"] = float(np.abs(tp_ok.penetration / ex_ok.penetration - 1).max())
                ex["area err"] = float(np.abs(tp_ok.contact_area / ex_ok.contact_area - 1).max())
                ex["reference"] = (
                    f"time-parametric at {cells:g} cells ({tp['wall s']:.2f} s, {int(ok.sum())} phases "
                    "converged) vs this march"
                )
                rows.append(ex)
                print(ex, flush=True)
    out = out_dir / "error_vs_time"
    keys = [
        "case",
        "cells",
        "tolerance",
        "subcells",
        "wall s",
        "peak MiB",
        "iterations",
        "gmres",
        "converged",
        "mu err",
        "penetration err",
        "area err",
        "reference",
    ]
    with open(out.with_suffix(".csv"), "w", newline="") as f:
        f.write(_provenance.csv_comment(cmd))
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: r[k] for k in keys})
    fmt = lambda v: f"{v:.3g}" if isinstance(v, float) else str(v)  # noqa: E731
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    lines += ["| " + " | ".join(fmt(r[k]) for k in keys) + " |" for r in rows]
    (out.with_suffix(".md")).write_text(
        _provenance.markdown(cmd) + f"{n_phases} phases over a cycle, cells ladder {ladder} (the stiff case "
        f"twice as fine), tolerances 1e-6 and 1e-10, sub-lattice dx/2 (and dx/4 once); "
        f"errors of mu (max over the loop / max|mu|), penetration and contact area (max relative), against "
        f"the finest run ({finest} cells) or Hertz; peak MiB is the resident set of a fresh process "
        f"per run (the interpreter and libraries included); no error estimate (error_estimate = false).\n\n"
        + "\n".join(lines)
        + "\n"
    )
    fig, ax = plt.subplots(figsize=(6.5, 4.5), constrained_layout=True)
    for case, marker in zip([*CASES, *(f"{c}: exact march" for c in CASES)], "osdxv^", strict=True):
        if not any(r["case"] == case for r in rows):
            continue
        pts = [
            (r["wall s"], r["penetration err"] if case == "elastic Hertz" else r["mu err"])
            for r in rows
            if r["case"] == case and np.isfinite(r["mu err"])
        ]
        pts = [p for p in pts if p[1] > 0]
        if not pts:
            continue
        x, y = zip(*pts, strict=True)
        label = case.replace(": exact march", ": time-parametric modelling error, at the march's cost")
        (line,) = ax.loglog(x, y, marker, ls="none", alpha=0.6, label=label)
        front = pareto(pts)
        ax.loglog([x[i] for i in front], [y[i] for i in front], "-", color=line.get_color())
    ax.set(
        xlabel="wall time of the loop, s",
        ylabel="error (mu / max|mu|; Hertz: penetration)",
        title="Error against run time (lines: Pareto front)",
    )
    ax.legend(fontsize=8)
    fig.savefig(fig_dir / "error_vs_time.png", dpi=110)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the ladder 8-32 cells against 64, 16 phases")
    ap.add_argument("--out", type=Path, default=None, help="folder for the table and the figure")
    a = ap.parse_args()
    main(a.quick, a.out.resolve() if a.out else None)
