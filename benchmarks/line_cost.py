"""The cost of a line contact against the sphere: the paper's loop in 1D and in 2D, side by side.

Run: OMP_NUM_THREADS=1 python benchmarks/line_cost.py [--cells 32 64] [--repeats 3]

Both loops have the paper's material and motion (Einf/E0 = 11, nu = 0.5, Xi = 5, xi0/R = 1) and
64 phases (32 solved, 32 mirrored), the same cells across the contact (2 a0 for the sphere,
2 b for the cylinder, b/R = a0/R = 0.219), the time-parametric method, no error estimate, no track
profile, no fields kept. 2D: ``cases/putignano2016.toml`` (the sphere, Fn/(R^2 E0*) = 0.014); 1D:
``cases/line_cylinder.toml`` (the cylinder, F'/(R E0*) = 0.0375). Each run starts cold (the kernel
sets cleared); the wall time is the best of ``--repeats`` runs, taken in turn 2D, 1D.

Writes benchmarks/line_cost.md headed by the command and the commit. Outside the test suite.
"""

from __future__ import annotations

import argparse
import os
import time
import tomllib
import warnings
from pathlib import Path

import _provenance

import spectralrecip as sr
from spectralrecip import greens

ROOT = Path(__file__).resolve().parents[1]


def scene(name: str, cells: int) -> sr.Scene:
    d = tomllib.loads((ROOT / "cases" / name).read_text())
    d["grid"]["cells"] = cells
    d["solver"] = {**d.get("solver", {}), "error_estimate": False}
    d["output"] = {"fields": [], "track": False}
    return sr.scene_from_dict(d)


def timed(s: sr.Scene) -> tuple[float, object]:
    greens.clear_kernel_sets()
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the validity warning of the paper's case; status is in the table
        ds = sr.solve(s)
    return time.perf_counter() - t0, ds


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", type=int, nargs="+", default=[32, 64])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    cmd = _provenance.command("line_cost.py", _provenance.options({k: v for k, v in vars(args).items() if v}))
    out_dir = args.out or ROOT / "benchmarks"
    rows = [
        "# A line contact: the cost of the paper's loop in 1D against 2D",
        "",
        f"OMP_NUM_THREADS = {os.environ.get('OMP_NUM_THREADS', 'unset')}. The machine (2 cores) was shared "
        "with other sessions while this ran: the times are upper bounds of an idle machine's, the ratio "
        "the more stable number. Best of "
        f"{args.repeats} cold runs each (kernel sets cleared), 64 phases (32 solved), no error estimate.",
        "",
        "| cells across the contact | 2D grid | 2D wall s | 2D kernel set-up s | 1D grid | 1D wall s "
        "| 1D kernel set-up s | 1D / 2D | all converged (2D, 1D) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for cells in args.cells:
        best = {}
        for _ in range(args.repeats):
            for key, name in (("2d", "putignano2016.toml"), ("1d", "line_cylinder.toml")):
                t, ds = timed(scene(name, cells))
                if key not in best or t < best[key][0]:
                    best[key] = (t, ds)
        (t2, d2), (t1, d1) = best["2d"], best["1d"]
        n2, n1 = d2.attrs["n"], d1.attrs["n"]
        rows.append(
            f"| {cells} | {n2} x {n2} | {t2:.2f} | {d2.attrs['kernel_setup_time']:.2f} | {n1} | {t1:.3f} | "
            f"{d1.attrs['kernel_setup_time']:.3f} | {t1 / t2:.1%} | {bool(d2.converged.all())}, "
            f"{bool(d1.converged.all())} |"
        )
        print(rows[-1], flush=True)
    rows.append("")
    (out_dir / "line_cost.md").write_text(_provenance.markdown(cmd) + "\n".join(rows))


if __name__ == "__main__":
    main()
