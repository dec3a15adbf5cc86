"""Stability sweep over stiff and extreme cases (issue 6, part 1).

Run: python benchmarks/stability_sweep.py [--phases 8] [--time-limit 30]
Writes benchmarks/stability_sweep.md and .csv (outside the test suite; ~10 min on 2 cores).

Einf/E0 in {1, 11, 100, 1e3, 1e4} x Xi in {1e-3, 0.1, 1, 5, 50, 1e3} x Gamma in
{0.02, 0.1, 0.22, 0.5, 1} x three loads on one fixed grid (33 x 33 cells, the
cell 1/8 of the E0-Hertz diameter at the smallest load): Fn x 1, 8, 27, i.e. 8,
16 and 24 cells across 2 a0 (the last fills most of the domain). For a stiff
material the glassy contact is much smaller: down to one or two cells at
Einf/E0 = 1e4. Gamma = a0/xi0 is set per load by xi0. Each case ends with every
phase converged and checked, or a status naming why not, or a named error
(the contact at the domain edge); the table counts them. NaN or inf in any
result is counted as a failure of the package.
"""

from __future__ import annotations

import argparse
import collections
import csv
import itertools
import time
import warnings
from pathlib import Path

import numpy as np

import spectralrecip as sr

ROOT = Path(__file__).resolve().parents[1]
RATIOS = (1.0, 11.0, 100.0, 1e3, 1e4)
XIS = (1e-3, 0.1, 1.0, 5.0, 50.0, 1e3)
GAMMAS = (0.02, 0.1, 0.22, 0.5, 1.0)
LOADS = (1.0, 8.0, 27.0)
NU, R, E0 = 0.5, 1.0, 1.0
FN0 = 0.014 * E0 / (1 - NU**2)
N = 33


def case_scene(
    ratio: float, Xi: float, Gamma: float, load: float, phases: int, time_limit: float
) -> sr.Scene:
    a0_ref = sr.hertz(FN0, R, E0 / (1 - NU**2)).a
    a0 = a0_ref * load ** (1.0 / 3.0)
    return sr.load_scene(
        {
            "material": {"E0": E0, "Einf": E0 * ratio, "tau": Xi, "nu": NU},
            "indenter": {"shape": "sphere", "R": R},
            "motion": {"kind": "reciprocating", "xi0": a0 / Gamma, "omega": 1.0},
            "load": {"Fn": FN0 * load},
            "phases": {"n": phases},
            "grid": {"n": N, "dx": 2.0 * a0_ref / 8.0},
            "solver": {"tolerance": 1e-8, "error_estimate": False, "time_limit": time_limit},
            "output": {"fields": ["contact"], "track": False},
        }
    )


def run_case(scene: sr.Scene) -> dict:
    t = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", sr.ValidityWarning)
            ds = sr.solve(scene)
    except sr.ContactEdgeError as exc:
        return {
            "outcome": "edge error",
            "statuses": "",
            "time": time.perf_counter() - t,
            "note": str(exc)[:60],
        }
    numeric = [v for v in ds.data_vars if np.issubdtype(ds[v].dtype, np.number)]
    finite = all(bool(np.isfinite(ds[v].values).all()) for v in numeric)
    statuses = collections.Counter(ds.status.values.tolist())
    ok = bool(ds.converged.all())
    return {
        "outcome": ("converged" if ok else "flagged") if finite else "NaN/inf",
        "statuses": ", ".join(f"{k} {v}" for k, v in sorted(statuses.items())),
        "time": time.perf_counter() - t,
        "iterations": int(ds.iterations.max()),
        "min contact cells": int(ds.contact.sum(axis=(1, 2)).min()),
        "max contact cells": int(ds.contact.sum(axis=(1, 2)).max()),
        "note": "",
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--phases", type=int, default=8)
    ap.add_argument("--time-limit", type=float, default=30.0)
    args = ap.parse_args()
    rows = []
    for ratio, Xi, Gamma, load in itertools.product(RATIOS, XIS, GAMMAS, LOADS):
        row = {"Einf/E0": ratio, "Xi": Xi, "Gamma": Gamma, "load": load}
        row.update(run_case(case_scene(ratio, Xi, Gamma, load, args.phases, args.time_limit)))
        rows.append(row)
        print(row, flush=True)
    keys = [
        "Einf/E0",
        "Xi",
        "Gamma",
        "load",
        "outcome",
        "statuses",
        "iterations",
        "min contact cells",
        "max contact cells",
        "time",
        "note",
    ]
    out = ROOT / "benchmarks" / "stability_sweep"
    with open(out.with_suffix(".csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k, "") for k in keys})
    total = collections.Counter(r["outcome"] for r in rows)
    by_ratio = {
        ratio: collections.Counter(r["outcome"] for r in rows if r["Einf/E0"] == ratio) for ratio in RATIOS
    }
    phase_status = collections.Counter()
    for r in rows:
        for part in filter(None, r["statuses"].split(", ")):
            name, count = part.rsplit(" ", 1)
            phase_status[name] += int(count)
    fmt = lambda v: f"{v:.3g}" if isinstance(v, float) else str(v)  # noqa: E731
    lines = [
        f"`python benchmarks/stability_sweep.py`: {len(rows)} cases, {args.phases} phases each (half solved, "
        f"half mirrored), grid {N} x {N}, tolerance 1e-8, time limit {args.time_limit:g} s per phase; "
        f"total {sum(r['time'] for r in rows):.0f} s.",
        "",
        "Cases: " + ", ".join(f"{k} {v}" for k, v in sorted(total.items())),
        "",
        "Phases by status: " + ", ".join(f"{k} {v}" for k, v in sorted(phase_status.items())),
        "",
        "| Einf/E0 | " + " | ".join(sorted(total)) + " |",
        "|---|" + "---|" * len(total),
    ]
    lines += [
        f"| {fmt(k)} | " + " | ".join(str(c.get(o, 0)) for o in sorted(total)) + " |"
        for k, c in by_ratio.items()
    ]
    lines += ["", "| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    lines += ["| " + " | ".join(fmt(r.get(k, "")) for k in keys) + " |" for r in rows]
    out.with_suffix(".md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines[:12]))


if __name__ == "__main__":
    main()
