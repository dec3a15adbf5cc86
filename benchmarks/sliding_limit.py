"""The steady-sliding limit at mid-stroke (docs/theory.md §4.4) of a 20-term creep spectrum, three methods.

Run: python benchmarks/sliding_limit.py [--cells 16] [--gammas 0.2,0.1,0.05] [--pi-max 2] [--threads 1]
                                        [--out DIR]
The material of tests/test_sliding_limit.py: a relaxation Prony series of 20 equal terms (E = 0.5,
E0 = 1, Einf/E0 = 11), tau log-spaced over 1e-4 .. 1e4, under the paper's sphere and load. The
stroke keeps the mid-stroke speed v = Pi_max a0 / tau_max while Gamma = a0/xi0 shrinks (omega =
v/xi0), i.e. Gamma -> 0 at fixed Pi. For each method the quantities at wt = 0 (mu, penetration,
contact area) against the steady-sliding solution at v: the steady-sliding march from rest for the
march, the time-parametric sliding kernel (exact for steady sliding, (T19)) for the time-parametric
and periodic methods; and the ratio of successive differences (second order in Gamma: 4 per halving).
Writes benchmarks/sliding_limit.md (or into DIR), headed by the command and the commit. Outside the
test suite.
"""

import argparse
import os
import sys

if __name__ == "__main__":  # BLAS threads must be fixed before numpy is imported
    _t = sys.argv[sys.argv.index("--threads") + 1] if "--threads" in sys.argv else "1"
    os.environ["OPENBLAS_NUM_THREADS"] = os.environ["OMP_NUM_THREADS"] = _t

import time  # noqa: E402
from pathlib import Path  # noqa: E402

import _provenance  # noqa: E402
import numpy as np  # noqa: E402

import spectralrecip as sr  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
TAU = np.logspace(-4, 4, 20)
METHODS = ("timeparametric", "periodic", "march")


def scene(motion: dict, method: str, cells: float) -> sr.Scene:
    """The 20-term material under the paper's sphere and load, with this motion and method."""
    d = {
        "material": {
            "kind": "prony",
            "E0": 1.0,
            "nu": 0.5,
            "relax": [{"E": 0.5, "tau": float(t)} for t in TAU],
        },
        "indenter": {"shape": "sphere", "R": 1.0},
        "motion": motion,
        "load": {"Fn": 0.014 / 0.75},
        "grid": {"cells": cells, "half_width": 1.5},
        "solver": {"method": method, "error_estimate": False},
        "output": {"fields": [], "track": False},
    }
    if motion["kind"] == "reciprocating":
        d["phases"] = {"wt": [0.0]} if method == "timeparametric" else {"n": 8}
        if method == "march":
            d["solver"]["start"] = "rest"
    return sr.scene_from_dict(d)


def mid(ds) -> np.ndarray:  # noqa: ANN001
    """mu, penetration and contact area at wt = 0 (NaN if that phase failed)."""
    i = int(np.argmin(np.abs(ds.wt.values)))
    q = np.array([float(ds.mu[i]), float(ds.penetration[i]), float(ds.contact_area[i])])
    return q if bool(ds.converged[i]) else np.full(3, np.nan)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", type=float, default=16)
    ap.add_argument("--gammas", default="0.2,0.1,0.05")
    ap.add_argument("--pi-max", type=float, default=2.0)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    cmd = _provenance.command(
        "sliding_limit.py", _provenance.options({k: v for k, v in vars(args).items() if v})
    )
    gammas = [float(g) for g in args.gammas.split(",")]
    a0 = scene({"kind": "sliding", "v": 1.0}, "timeparametric", args.cells).a0
    v = args.pi_max * a0 / TAU.max()
    steady = {
        m: mid(sr.solve(scene({"kind": "sliding", "v": v}, m, args.cells)))
        for m in ("timeparametric", "march")
    }
    rows = [
        "# The steady-sliding limit at mid-stroke, 20 creep terms",
        "",
        f"{args.cells:g} cells across 2 a0; tau = 1e-4 .. 1e4 (20 terms), Pi_max = v tau_max / a0 = {args.pi_max:g}, "
        f"v = {v:.4g} (a0 = {a0:.4g}); OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS')}, a 2-core machine "
        "shared with other sessions (times indicative). Relative differences |q / q_steady - 1| at wt = 0; "
        "'ratio': the difference at the previous Gamma over this one (second order: 4). Steady mu: "
        f"{steady['timeparametric'][0]:.6f} (time-parametric sliding), {steady['march'][0]:.6f} (sliding march).",
        "",
        "| method | Gamma | Xi_max | mu | d mu | ratio | d penetration | ratio | d area | wall s |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for method in METHODS:
        ref = steady["march" if method == "march" else "timeparametric"]
        prev = None
        for gamma in gammas:
            xi0 = a0 / gamma
            t0 = time.perf_counter()
            q = mid(
                sr.solve(scene({"kind": "reciprocating", "xi0": xi0, "omega": v / xi0}, method, args.cells))
            )
            wall = time.perf_counter() - t0
            rel = np.abs(q / ref - 1.0)
            with np.errstate(divide="ignore", invalid="ignore"):  # the area's difference may be 0
                ratio = prev / rel if prev is not None else np.full(3, np.nan)
            rows.append(
                f"| {method} | {gamma:g} | {args.pi_max * gamma:.3g} | {q[0]:.6f} | {rel[0]:.2e} | {ratio[0]:.2f} | "
                f"{rel[1]:.2e} | {ratio[1]:.2f} | {rel[2]:.2e} | {wall:.2f} |"
            )
            print(rows[-1], flush=True)
            prev = rel
    out_dir = args.out or ROOT / "benchmarks"
    (out_dir / "sliding_limit.md").write_text(_provenance.markdown(cmd) + "\n".join(rows) + "\n")


if __name__ == "__main__":
    main()
