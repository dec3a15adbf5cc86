"""Paper case at several resolutions: friction range, iterations and time per phase.

Run: python benchmarks/paper_case.py [cells ...] [--out DIR]   (default 32 64; outside the test suite)
Writes benchmarks/paper_case.md (the table it prints), headed by the command and the commit.
Each row is the paper's scene (64 phases, 32 solved and 32 mirrored, default solver and error
estimate) at that resolution; "loop s" is the wall time of the whole solve, "s/phase" is
(loop s - kernel setup) / 64, and "hertz" the relative errors of the elastic material
(Einf = E0) on the same grid: contact radius (sub-cell edge estimate), peak pressure, penetration.
"""

import argparse
import sys
import time
from pathlib import Path

import _provenance

import spectralrecip as sr
from spectralrecip import greens
from spectralrecip.reference import hertz

ROOT = Path(__file__).resolve().parents[1]


def main(cells_list: list[int], out_dir: Path | None = None) -> None:
    cmd = _provenance.command(
        "paper_case.py", [str(c) for c in cells_list] + (["--out", str(out_dir)] if out_dir else [])
    )
    base = sr.load_scene()
    lines = [
        "| cells across 2a0 | n | loop s | kernel setup s | s/phase | active-set iter. min-max (mean) "
        "| GMRES iter./phase | GMRES iter. in all | mu min | mu max | W/(Fn xi0) | hertz a, p0, delta | converged |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    print(lines[0])
    for cells in cells_list:
        d = {
            "material": {"E0": 1.0, "Einf": 11.0, "tau": 5.0, "nu": 0.5},
            "indenter": {"R": 1.0},
            "motion": {"xi0": 1.0, "omega": 1.0},
            "load": {"Fn": base.Fn},
            "grid": {"cells": cells},
            "output": {"fields": ["pressure"]},
        }
        t = time.perf_counter()
        greens.clear_kernel_sets()  # cold kernels: each run builds its own
        ds = sr.solve(sr.load_scene(d))
        run = time.perf_counter() - t
        d["material"]["Einf"] = 1.0
        greens.clear_kernel_sets()  # cold kernels: each run builds its own
        el = sr.solve(sr.load_scene({**d, "phases": {"wt": [0.0]}}))
        H = hertz(base.Fn, 1.0, 1.0 / 0.75)
        errs = (
            float(el.recip.contact_radius()[0]) / H.a - 1,
            float(el.pressure.max()) / H.p0 - 1,
            float(el.penetration[0]) / H.delta - 1,
        )
        it, lin = ds.iterations.values, ds.linear_iterations.values
        lines.append(
            f"| {cells} | {ds.attrs['n']} | {run:.2f} | {ds.attrs['kernel_setup_time']:.2f} | "
            f"{(run - ds.attrs['kernel_setup_time']) / ds.sizes['wt']:.3f} | "
            f"{it.min()}-{it.max()} ({it.mean():.1f}) | {lin.min()}-{lin.max()} | {lin.sum()} | "
            f"{float(ds.mu.min()):.5f} | {float(ds.mu.max()):.5f} | "
            f"{ds.recip.dissipated_energy() / (base.Fn * 1.0):.5f} | "
            f"{errs[0]:+.1e}, {errs[1]:+.1e}, {errs[2]:+.1e} | {bool(ds.converged.all())} |"
        )
        print(lines[-1])
        sys.stdout.flush()
    head = _provenance.markdown(cmd) + (
        "The paper's case (Einf/E0 = 11, nu = 0.5, Xi = 5, Fn/(R^2 E0*) = 0.014, xi0/R = 1), "
        "64 phases over a cycle (32 solved, 32 mirrored), default solver and error estimate. "
        "loop s: wall time of the whole solve; s/phase: (loop s - kernel setup) / 64; hertz: relative "
        "errors of the elastic material on the same grid (contact radius, peak pressure, penetration).\n\n"
    )
    out_dir = out_dir or ROOT / "benchmarks"
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "paper_case.md").write_text(head + "\n".join(lines) + "\n")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("cells", nargs="*", type=int, default=[32, 64], help="cells across 2 a0")
    ap.add_argument("--out", type=Path, default=None, help="folder for paper_case.md")
    a = ap.parse_args()
    main(a.cells, a.out.resolve() if a.out else None)
