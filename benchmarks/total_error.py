"""The total error estimate (grid + method) against the exact lab march on the same grid.

Run: python benchmarks/total_error.py [--cases paper:32,gamma0.05:16,gamma0.05:32] [--phases 64] [--out DIR]

For each case, the time-parametric and the periodic runs with their default error estimate
(error_estimate = true) and the march with none; per quantity (mu, penetration, contact area):
the share of the estimated phases where the total estimate covers |run - march|, the rms and
max ratios of the estimate to that difference, the largest estimated parts (grid, method) and
true difference, and the run time with and without the estimate. Writes
benchmarks/total_error.md, headed by the command and the commit. Outside the test suite (the
marches take minutes on 2 cores).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
import warnings
from pathlib import Path

import _provenance
import numpy as np

import spectralrecip as sr
from spectralrecip import greens

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from tests.conftest import make_scene  # noqa: E402  (the tests' scene builder: the paper's case)

GAMMAS = {"paper": None, "gamma0.05": 0.05, "gamma0.5": 0.5}
NAMES = ("mu", "penetration", "contact_area")


def _solve(scene: sr.Scene, **solver) -> tuple[object, float]:
    scene = dataclasses.replace(scene, solver=dataclasses.replace(scene.solver, **solver))
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # validity and convergence warnings: the statuses are in the table
        greens.clear_kernel_sets()  # cold kernels: each run builds its own
        ds = sr.solve(scene)
    return ds, time.perf_counter() - t0


def _row(case: str, cells: int, method: str, ds, ref, t_with: float, t_without: float) -> list[str]:
    out = []
    failed = ds.recip.failed_phases().values | ref.recip.failed_phases().values
    for name in NAMES:
        true = np.abs(ds[name].values - ref[name].values)
        est = ds[f"{name}_error"].values
        ok = np.isfinite(est) & ~failed
        cover = np.mean(est[ok] >= true[ok])
        rms = np.sqrt(np.mean(est[ok] ** 2) / np.mean(true[ok] ** 2))
        peak = est[ok].max() / true[ok].max()
        grid, model = np.nanmax(ds[f"{name}_error_grid"].values), np.nanmax(ds[f"{name}_error_method"].values)
        out.append(
            f"| {case} | {cells} | {method} | {name} | {ok.sum()}/{ok.size} | {cover:.0%} | {rms:.2f} | "
            f"{peak:.2f} | {true[ok].max():.2e} | {grid:.2e} | {model:.2e} | {t_with:.1f} | {t_without:.1f} |"
        )
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default="paper:32,gamma0.05:16,gamma0.05:32")
    ap.add_argument("--phases", type=int, default=64)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    cmd = _provenance.command(
        "total_error.py", _provenance.options({k: v for k, v in vars(args).items() if v})
    )
    out_dir = args.out or ROOT / "benchmarks"
    lines = [
        "# The total error estimate against the exact lab march on the same grid",
        "",
        f"{args.phases} phases over a cycle; Xi = 5, Einf/E0 = 11 (the paper's material). 'covered': the",
        "share of the estimated phases (both runs solved) where the total estimate >= |run - march|;",
        "'rms ratio' and 'max ratio': rms and max over those phases of the estimate against rms and max",
        "of the difference. The difference is the method's true modelling error on this grid plus the",
        "two formulations' O(dx) cell difference (indenter-frame against lab cells); the total also",
        "carries the grid part, which the same-grid march does not see. Times (s): with the default",
        "estimate and without it, on the shared 2-core machine (noisy).",
        "",
        "| case | cells | method | quantity | estimated | covered | rms ratio | max ratio | max true | "
        "max grid part | max method part | s (estimate) | s (none) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for item in args.cases.split(","):
        case, cells = item.split(":")
        scene = make_scene(n_phases=args.phases, cells=float(cells), fields=(), Gamma=GAMMAS[case])
        march, t_march = _solve(scene, method="march", error_estimate=False)
        for method in ("timeparametric", "periodic"):
            ds, t_with = _solve(scene, method=method)
            _, t_without = _solve(scene, method=method, error_estimate=False)
            lines += _row(case, int(cells), method, ds, march, t_with, t_without)
            print(lines[-1], flush=True)
        lines.append(f"| {case} | {cells} | march (reference) | | | | | | | | | | {t_march:.1f} |")
    (out_dir / "total_error.md").write_text(_provenance.markdown(cmd) + "\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
