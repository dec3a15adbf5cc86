"""The periodic method's automatic lattice and its total error estimate, against the lab march.

Run: python benchmarks/phase_refinement.py [--cases 0.22:5,0.22:1,...] [--cells 32,48] [--phases 64]
                                           [--threads 1] [--name phase_refinement] [--out DIR]
Each case GAMMA:XI is the paper's scene (cases/putignano2016.toml, Einf/E0 = 11) at that Gamma and
Xi, PHASES phases, solved by ``method = "periodic"`` with its defaults: the error estimate on and the
lattice automatic (doubled while the estimated phase-interpolation error of mu exceeds
``phase_tolerance`` = 1.5% of max |mu|; docs/theory.md §11.4). Against the march on the same grid
(error estimate off) at every phase where both converged: max |dmu| / max |mu_march|, the lattices
the run went through, the largest estimated phase part and total of the mu error (relative to max
|mu|), the share of phases whose total estimate is at least the true |dmu|, and the largest
ratio estimate / true error over the phases where the true error exceeds 1e-3 max |mu|, and the
ratio of the largest estimate to the largest true error.
Wall times: the periodic run with its estimate and refinements, the march without. Writes
benchmarks/NAME.md and .csv headed by the command and the commit. Outside the test suite.
"""

import argparse
import os
import sys

if __name__ == "__main__":  # BLAS threads must be fixed before numpy is imported
    _t = sys.argv[sys.argv.index("--threads") + 1] if "--threads" in sys.argv else "1"
    os.environ["OPENBLAS_NUM_THREADS"] = os.environ["OMP_NUM_THREADS"] = _t

import csv  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from dataclasses import replace  # noqa: E402
from pathlib import Path  # noqa: E402

import _provenance  # noqa: E402
import numpy as np  # noqa: E402
from periodic import errors, scene  # noqa: E402

import spectralrecip as sr  # noqa: E402
from spectralrecip import greens  # noqa: E402
from spectralrecip.failures import failed_mask  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_CASES = "0.22:5,0.22:1,0.22:20,0.22:0.1,0.5:5,0.05:5,0.02:5"
COLUMNS = (
    "Gamma", "Xi", "cells", "phases", "lattices", "t_periodic", "t_march", "dmu", "pen", "area_max",
    "est_phase", "est_total", "covered", "over_max", "over_of_max", "status",
)  # fmt: skip


def run_case(Gamma: float, Xi: float, cells: float, phases: int) -> dict:
    """The periodic run with its defaults (estimate on, automatic lattice) and the march."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sr.ValidityWarning)
        warnings.simplefilter("ignore", sr.ConvergenceWarning)
        greens.clear_kernel_sets()
        s = scene(Gamma, Xi, 11.0, cells, phases, "periodic")
        t0 = time.perf_counter()
        per = sr.solve(replace(s, solver=replace(s.solver, error_estimate=True)))
        t_per = time.perf_counter() - t0
        greens.clear_kernel_sets()
        t0 = time.perf_counter()
        ref = sr.solve(scene(Gamma, Xi, 11.0, cells, phases, "march"))
        t_march = time.perf_counter() - t0
    dmu, pen, area, _ = errors(per, ref)
    ok = ~failed_mask(per) & ~failed_mask(ref) & np.isfinite(per.mu_error.values)
    scale = float(np.max(np.abs(ref.mu.values)))
    true = np.abs(per.mu.values - ref.mu.values)[ok]
    est = per.mu_error.values[ok]
    big = true > 1e-3 * scale
    status = ",".join(
        sorted(
            {
                f"{m}:{v}"
                for m, d in (("periodic", per), ("march", ref))
                for v in np.asarray(d.status.values, str)
            }
        )
    )
    return dict(
        zip(
            COLUMNS,
            (
                Gamma,
                Xi,
                cells,
                phases,
                per.attrs["periodic_lattices"],
                t_per,
                t_march,
                dmu,
                pen,
                area,
                float(np.nanmax(per.mu_error_method.values)) / scale,
                float(np.nanmax(per.mu_error.values)) / scale,
                float(np.mean(est >= true)) if ok.any() else float("nan"),
                float(np.max(est[big] / true[big])) if big.any() else float("nan"),
                float(np.max(est) / np.max(true)) if ok.any() else float("nan"),
                status,
            ),  # fmt: skip
            strict=True,
        )
    )


def write(rows: list[dict], cmd: str, out_dir: Path, name: str) -> None:
    """NAME.md (a table) and NAME.csv, each headed by the provenance."""
    with open(out_dir / f"{name}.csv", "w", newline="") as f:
        f.write(_provenance.csv_comment(cmd))
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        w.writerows(rows)
    threads = os.environ.get("OPENBLAS_NUM_THREADS", "unset")
    text = _provenance.markdown(cmd) + (
        f"# The periodic method's automatic lattice against the march (OPENBLAS_NUM_THREADS = {threads})\n\n"
        "The periodic run with its defaults (error estimate on, lattice doubled while the estimated "
        "phase-interpolation error of mu exceeds 1.5% of max |mu|), the march on the same grid with "
        "the same phases. dmu: max |dmu| / max |mu_march| over the phases where both converged; pen: the "
        "largest relative penetration difference; area: the largest relative contact-area difference. "
        "est phase / est total: the largest estimated phase part and total of the mu error, over max "
        "|mu|. covered: share of phases whose total estimate is at least the true |dmu|; over: the "
        "largest estimate / true error where the true error exceeds 1e-3 max |mu|; over max: the largest "
        "estimate over the largest true error. Times (s): the "
        "periodic run with its estimate and refinements; the march without its estimate. The machine "
        "is shared (2 cores): times are indicative.\n\n"
        "| Gamma | Xi | cells | phases | lattices | t periodic (with estimate) | t march | dmu | pen | area "
        "| est phase | est total | covered | over | over max |\n" + "|---" * 15 + "|\n"
    )
    body = "".join(
        f"| {r['Gamma']:g} | {r['Xi']:g} | {r['cells']:g} | {r['phases']} | {r['lattices']} "
        f"| {r['t_periodic']:.1f} | {r['t_march']:.1f} | {r['dmu']:.4f} | {r['pen']:.5f} | {r['area_max']:.4f} "
        f"| {r['est_phase']:.4f} | {r['est_total']:.4f} | {r['covered']:.2f} | {r['over_max']:.1f} | {r['over_of_max']:.1f} |\n"
        for r in rows
    )
    status = "\n## Statuses\n\n" + "".join(
        f"- {r['Gamma']:g}, {r['Xi']:g}, {r['cells']:g} cells: {r['status']}\n" for r in rows
    )
    (out_dir / f"{name}.md").write_text(text + body + status)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default=DEFAULT_CASES, help=f"GAMMA:XI,... (default {DEFAULT_CASES})")
    ap.add_argument("--cells", default="32,48", help="cells across 2 a0, comma-separated (default 32,48)")
    ap.add_argument("--phases", type=int, default=64)
    ap.add_argument("--threads", default="1", help="BLAS threads (OPENBLAS_NUM_THREADS)")
    ap.add_argument("--name", default="phase_refinement", help="output file stem")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    argv = ["--cases", args.cases, "--cells", args.cells, "--phases", str(args.phases)]
    argv += ["--threads", args.threads, "--name", args.name] + (["--out", str(args.out)] if args.out else [])
    cmd = _provenance.command("phase_refinement.py", argv)
    out_dir = args.out or ROOT / "benchmarks"
    out_dir.mkdir(parents=True, exist_ok=True)
    rows = []
    for cells in (float(c) for c in args.cells.split(",")):
        for case in args.cases.split(","):
            Gamma, Xi = (float(v) for v in case.split(":"))
            rows.append(run_case(Gamma, Xi, cells, args.phases))
            print({k: (f"{v:.4g}" if isinstance(v, float) else v) for k, v in rows[-1].items()}, flush=True)
            write(rows, cmd, out_dir, args.name)


if __name__ == "__main__":
    main()
