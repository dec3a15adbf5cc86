"""Cost per phase against the number of creep terms (1, 5, 20, 40), time-parametric and periodic.

Run: python benchmarks/creep_terms.py [--terms 1,5,20,40] [--cells 16] [--phases 16] [--out DIR]

The paper's sphere, load and stroke (Gamma = 0.22), a relaxation Prony series of N terms with times
log-spaced over tau = 1e-4 .. 1e4 (the spread a DMA fit gives), equal weights summing to
Einf - E0 = 10 (E0 = 1), converted exactly to the creep form. Per N: the wall time per solved
phase of the time-parametric loop (kernel assembly and contact solve) and of the periodic
method, error estimate off; the kernel's set-up time; the statuses. Writes
benchmarks/creep_terms.md headed by the command and the commit. Outside the test suite.
"""

from __future__ import annotations

import argparse
import os
import time
import tomllib
import warnings
from pathlib import Path

import _provenance
import numpy as np

import spectralrecip as sr
from spectralrecip import greens

ROOT = Path(__file__).resolve().parents[1]


def scene(terms: int, cells: float, phases: int, method: str) -> sr.Scene:
    d = tomllib.loads(sr.load_scene().text)
    tau = np.logspace(-4, 4, terms) if terms > 1 else np.array([5.0 / 11.0])
    d["material"] = {
        "kind": "prony",
        "E0": 1.0,
        "nu": 0.5,
        "relax": [{"E": 10.0 / terms, "tau": float(t)} for t in tau],
    }
    d["grid"]["cells"] = cells
    d["phases"] = {"n": phases}
    d["solver"] = {"method": method, "error_estimate": False}
    d["output"] = {"fields": [], "track": False}
    return sr.scene_from_dict(d)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--terms", default="1,5,20,40")
    ap.add_argument("--cells", type=float, default=16)
    ap.add_argument("--phases", type=int, default=16)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    cmd = _provenance.command(
        "creep_terms.py", _provenance.options({k: v for k, v in vars(args).items() if v})
    )
    out_dir = args.out or ROOT / "benchmarks"
    rows = [
        "# Cost per phase against the number of creep terms",
        "",
        f"{args.cells:g} cells across 2 a0, {args.phases} phases (mirrored: half solved), times log-spaced "
        "over 1e-4 .. 1e4 (one term: the paper's solid); wall s per solved phase, error estimate off; "
        f"OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS', 'unset')}, on a 2-core machine shared with "
        "other sessions (timings are indicative). The march is not timed: over tau up to 1e4 its slowest "
        "term remembers ~1600 cycles, beyond its 30 Anderson-accelerated cycles "
        "(tests/test_relaxation.py, 'periodic_not_reached').",
        "",
        "| terms | creep terms after conversion | kernel set-up s | time-parametric s/phase | "
        "periodic s/phase | statuses (time-parametric; periodic) |",
        "|---|---|---|---|---|---|",
    ]
    for n in [int(t) for t in args.terms.split(",")]:
        out = {}
        for method in ("timeparametric", "periodic"):
            s = scene(n, args.cells, args.phases, method)
            t0 = time.perf_counter()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                greens.clear_kernel_sets()  # cold kernels: each run builds its own
                ds = sr.solve(s)
            out[method] = (ds, time.perf_counter() - t0)
        tp, t_tp = out["timeparametric"]
        per, t_per = out["periodic"]
        solved = int(tp.attrs["phases_solved"])
        st = "; ".join(
            ", ".join(
                f"{k} {v}"
                for k, v in zip(*np.unique(np.asarray(d.status.values, str), return_counts=True), strict=True)
            )
            for d in (tp, per)
        )
        rows.append(
            f"| {n} | {len(s.material.C)} | {tp.attrs['kernel_setup_time']:.2f} | {t_tp / solved:.3f} | "
            f"{t_per / int(per.attrs['phases_solved']):.3f} | {st} |"
        )
        print(rows[-1], flush=True)
    (out_dir / "creep_terms.md").write_text(_provenance.markdown(cmd) + "\n".join(rows) + "\n")


if __name__ == "__main__":
    main()
