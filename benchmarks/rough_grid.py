"""The largest periodic rough grid for one reciprocating loop on this machine: size, time, peak memory.

Run: python benchmarks/rough_grid.py [--sizes 64 128 256 512 1024] [--phases 16]

The scene is cases/rough_periodic.toml (Einf/E0 = 11, Xi = 5, xi0 = 2 L, Fn = 0.02 E0 L^2, H = 0.8,
rms slope 0.1, rolloff L/2) with n cells per period and the short cutoff at 4 dx (the surface gains
detail with n), no fields kept, one loop of ``--phases`` phases. Each size runs in a fresh process
(OMP_NUM_THREADS=1, one FFT worker): wall time of ``solve`` (kernel set-up included), and the peak
resident memory of that process (``resource.getrusage(RUSAGE_SELF).ru_maxrss``; the interpreter and
the imports alone take the "baseline" column).

Writes benchmarks/rough_grid.md headed by the command and the commit. Outside the test suite.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import _provenance

ROOT = Path(__file__).resolve().parents[1]

CHILD = r"""
import json, resource, sys, time, warnings
import numpy as np
from dataclasses import replace
import spectralrecip as sr
from spectralrecip.rough import RoughSurface
n, phases = int(sys.argv[1]), int(sys.argv[2])
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
scene = sr.load_scene(sys.argv[3])
params = dict(scene.indenter.params)
params.update(n=n, short_cutoff=4.0 * params["period"] / n)
scene = replace(scene, indenter=RoughSurface(**params), output=replace(scene.output, fields=()),
                solver=replace(scene.solver, error_estimate=False),  # the solve's own cost
                wt=tuple(-0.5 * np.pi + 2.0 * np.pi * np.arange(phases) / phases))
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    t = time.perf_counter()
    ds = sr.solve(scene)
    wall = time.perf_counter() - t
ok = ds.status.values == "converged"
print(json.dumps({"n": n, "wall": wall, "converged": int(ok.sum()), "phases": phases,
    "area": float(np.nanmean(ds.area_fraction.values)), "clusters": float(np.nanmean(ds.contact_clusters.values)),
    "mu": float(np.abs(ds.mu.values[ok]).max()) if ok.any() else float("nan"),
    "linear": int(ds.linear_iterations.sum()), "active": int(ds.iterations.sum()),
    "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, "base_mb": base}))
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[64, 128, 256, 512, 1024])
    ap.add_argument("--phases", type=int, default=16)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    cmd = _provenance.command(
        "rough_grid.py", _provenance.options({k: v for k, v in vars(args).items() if v})
    )
    env = {**os.environ, "OMP_NUM_THREADS": "1", "PYFFTW_NUM_THREADS": "1"}
    rows = [
        "# The largest periodic rough grid: one reciprocating loop",
        "",
        "cases/rough_periodic.toml with n cells per period, short cutoff 4 dx, no fields kept, "
        f"{args.phases} phases; each size in a fresh process, one thread. The machine (2 cores) was shared "
        "with other sessions: times are indicative.",
        "",
        "| n x n | phases converged | wall s | s per phase | peak memory MB | baseline MB | mean area fraction "
        "| mean clusters | max abs(mu) | active-set iterations | GMRES/CG iterations |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    scene = str(ROOT / "cases" / "rough_periodic.toml")
    for n in args.sizes:
        out = subprocess.run(
            [sys.executable, "-c", CHILD, str(n), str(args.phases), scene],
            capture_output=True,
            text=True,
            env=env,
            check=True,
        ).stdout
        r = json.loads(out.strip().splitlines()[-1])
        rows.append(
            f"| {n} x {n} | {r['converged']} of {r['phases']} | {r['wall']:.1f} | {r['wall'] / r['phases']:.2f} | "
            f"{r['peak_mb']:.0f} | {r['base_mb']:.0f} | {r['area']:.4f} | {r['clusters']:.1f} | {r['mu']:.4f} | "
            f"{r['active']} | {r['linear']} |"
        )
        print(rows[-1], flush=True)
    target = args.out or ROOT / "benchmarks"
    (target / "rough_grid.md").write_text(_provenance.markdown(cmd) + "\n".join(rows) + "\n")


if __name__ == "__main__":
    main()
