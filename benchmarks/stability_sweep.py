"""Stability sweep over stiff and extreme cases (issue 6, part 1).

Run: python benchmarks/stability_sweep.py [--phases -0.5,-0.4375,-0.375,0] [--time-limit 20] [--workers 2]
Writes benchmarks/stability_sweep.md and .csv, each headed by the full command (defaults
included) and the commit (outside the test suite; the defaults took 13 CPU-minutes, 30 min of
wall time on a shared 2-core machine at load 8: expect well under 15 min on two idle cores).

Einf/E0 in {1, 11, 100, 1e3, 1e4} x Xi in {1e-3, 0.1, 1, 5, 50, 1e3} x Gamma in
{0.02, 0.1, 0.22, 0.5, 1} x three loads on one fixed grid (33 x 33 cells, the
cell 1/8 of the E0-Hertz diameter at the smallest load): Fn x 1, 8, 27, i.e. 8,
16 and 24 cells across 2 a0 (the last fills most of the domain). For a stiff
material the glassy contact is much smaller: down to one or two cells at
Einf/E0 = 1e4. Gamma = a0/xi0 is set per load by xi0. Each case ends with every
phase converged and checked, or a status naming why not, or a named error
(the contact at the domain edge); the table counts them. NaN or inf in any
result is counted as a failure of the package.

``--geometry line`` runs the same family for a line contact (a cylinder, plane strain, docs/theory.md
§13; issue 15): loads per unit length F'_0 x 1, 4, 9 with b at F'_0 equal to the sphere's a0 at
its Fn x 1 (the Hertz half-width b grows like sqrt(F')), so again 8, 16 and 24 cells across 2 b
on a row of 33 cells; written to stability_sweep_line.md and .csv.

``--geometry layer`` runs a layer on a rigid base (``[material] thickness``, bonded; docs/theory.md
§1.6; issue 15): Einf/E0 in {1, 11, 100, 1e3, 1e4} x Xi in {0.1, 1, 5, 50} x Gamma in {0.1, 0.22, 0.5}
x h/a0 in {0.1, 0.3, 1, 3, 10} at the middle load (Fn x 8, 16 cells across 2 a0 of the half-space;
the column ``load`` holds h/a0); written to stability_sweep_layer.md and .csv.

Phases: ``--phases`` lists the solved phases wt/pi; each is run with its mirror image wt + pi
(not solved again), so the default solves the left dead point, the two phases just after it
where the time-parametric operator is most often indefinite (-0.4375 pi, -0.375 pi), and
mid-stroke, 8 phases per case. An integer instead, ``--phases 32``, runs that many uniform
phases from -pi/2 (half of them solved; 32 is the smallest uniform set with -0.4375 pi).
"""

from __future__ import annotations

import os

# one thread per case (BLAS, FFTW): the cases run in --workers processes side by side
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "PYFFTW_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import collections  # noqa: E402
import csv  # noqa: E402
import itertools  # noqa: E402
import multiprocessing as mp  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

import _provenance  # noqa: E402
import numpy as np  # noqa: E402

import spectralrecip as sr  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
RATIOS = (1.0, 11.0, 100.0, 1e3, 1e4)
XIS = (1e-3, 0.1, 1.0, 5.0, 50.0, 1e3)
GAMMAS = (0.02, 0.1, 0.22, 0.5, 1.0)
LOADS = (1.0, 8.0, 27.0)
NU, R, E0 = 0.5, 1.0, 1.0
FN0 = 0.014 * E0 / (1 - NU**2)
N = 33
#: default solved phases, wt/pi: the left dead point, just after it, and mid-stroke (+ their mirrors)
PHASES = "-0.5,-0.4375,-0.375,0"


def phase_list(spec: str) -> list[float]:
    """Phases (rad) from --phases: an integer n (uniform from -pi/2) or solved wt/pi values (+ mirrors)."""
    spec = spec.strip()
    if spec.isdigit():
        n = int(spec)
        return list(-np.pi / 2 + 2 * np.pi * np.arange(n) / n)
    solved = sorted(float(v) for v in spec.split(","))
    if any(not -0.5 <= v < 0.5 for v in solved):
        raise SystemExit(f"--phases: solved phases wt/pi must lie in [-0.5, 0.5), got {spec!r}")
    return [np.pi * v for v in solved] + [np.pi * (v + 1.0) for v in solved]


#: the layer family (``--geometry layer``): its axes, h/a0 in place of the load, at the load Fn x LAYER_LOAD
LAYER_RATIOS = (1.0, 11.0, 100.0, 1e3, 1e4)
LAYER_XIS = (0.1, 1.0, 5.0, 50.0)
LAYER_GAMMAS = (0.1, 0.22, 0.5)
LAYER_THICKNESS = (0.1, 0.3, 1.0, 3.0, 10.0)
LAYER_LOAD = 8.0

#: the line contact's loads (x F'_0): b ~ sqrt(F'), so 8, 16 and 24 cells across 2 b as for the sphere
LINE_LOADS = (1.0, 4.0, 9.0)


def case_scene(
    ratio: float,
    Xi: float,
    Gamma: float,
    load: float,
    phases: list[float],
    time_limit: float,
    geometry: str = "sphere",
) -> sr.Scene:
    a0_ref = sr.hertz(FN0, R, E0 / (1 - NU**2)).a
    material = {"E0": E0, "Einf": E0 * ratio, "tau": Xi, "nu": NU}
    if geometry == "line":  # the cylinder's F'_0 gives b = a0_ref (eq. (T61)): b = a0_ref sqrt(load)
        a0, Fn = a0_ref * load**0.5, np.pi * E0 / (1 - NU**2) * a0_ref**2 / (4.0 * R) * load
    elif geometry == "layer":  # ``load`` is h/a0 here, at the load Fn x LAYER_LOAD
        a0, Fn = a0_ref * LAYER_LOAD ** (1.0 / 3.0), FN0 * LAYER_LOAD
        material.update(thickness=load * a0, base="bonded")
    else:
        a0, Fn = a0_ref * load ** (1.0 / 3.0), FN0 * load
    return sr.load_scene(
        {
            "material": material,
            "indenter": {"shape": "cylinder" if geometry == "line" else "sphere", "R": R},
            "motion": {"kind": "reciprocating", "xi0": a0 / Gamma, "omega": 1.0},
            "load": {"Fn": Fn},
            "phases": {"wt": phases},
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
        "min contact cells": int(ds.contact.sum(axis=tuple(range(1, ds.contact.ndim))).min()),
        "max contact cells": int(ds.contact.sum(axis=tuple(range(1, ds.contact.ndim))).max()),
        "note": "",
    }


def _one(job: tuple) -> dict:
    ratio, Xi, Gamma, load, phases, time_limit, geometry = job
    row = {"Einf/E0": ratio, "Xi": Xi, "Gamma": Gamma, "load": load}
    row.update(run_case(case_scene(ratio, Xi, Gamma, load, phases, time_limit, geometry)))
    print(row, flush=True)
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--phases", default=PHASES, help="solved wt/pi values (comma list), or an integer n")
    ap.add_argument("--time-limit", type=float, default=20.0, help="seconds per phase")
    ap.add_argument("--workers", type=int, default=2, help="cases solved side by side, one thread each")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks", help="folder of the .md and .csv")
    ap.add_argument(
        "--geometry",
        choices=("sphere", "line", "layer"),
        default="sphere",
        help="a sphere, a line contact (cylinder), or a sphere on a bonded layer (h/a0 0.1 to 10)",
    )
    args = ap.parse_args()
    phases = phase_list(args.phases)
    argv = ["--phases", args.phases, "--time-limit", f"{args.time_limit:g}", "--workers", str(args.workers)]
    if args.geometry != "sphere":
        argv += ["--geometry", args.geometry]
    if args.out.resolve() != (ROOT / "benchmarks").resolve():
        argv += ["--out", str(args.out)]
    cmd = _provenance.command("stability_sweep.py", argv)
    if args.geometry == "layer":
        axes = (LAYER_RATIOS, LAYER_XIS, LAYER_GAMMAS, LAYER_THICKNESS)
    else:
        axes = (RATIOS, XIS, GAMMAS, LINE_LOADS if args.geometry == "line" else LOADS)
    jobs = [(*case, phases, args.time_limit, args.geometry) for case in itertools.product(*axes)]
    t_wall = time.perf_counter()
    if args.workers > 1:
        with mp.get_context("spawn").Pool(args.workers) as pool:
            rows = pool.map(_one, jobs, chunksize=1)
    else:
        rows = [_one(job) for job in jobs]
    t_wall = time.perf_counter() - t_wall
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
    args.out.mkdir(parents=True, exist_ok=True)
    out = args.out / ("stability_sweep" if args.geometry == "sphere" else f"stability_sweep_{args.geometry}")
    with open(out.with_suffix(".csv"), "w", newline="") as f:
        f.write(_provenance.csv_comment(cmd))
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k, "") for k in keys})
    total = collections.Counter(r["outcome"] for r in rows)
    by_ratio = {
        ratio: collections.Counter(r["outcome"] for r in rows if r["Einf/E0"] == ratio) for ratio in axes[0]
    }
    phase_status = collections.Counter()
    for r in rows:
        for part in filter(None, r["statuses"].split(", ")):
            name, count = part.rsplit(" ", 1)
            phase_status[name] += int(count)
    solved = sorted({round((w / np.pi + 0.5) % 1.0 - 0.5, 4) for w in phases})  # wt/pi in [-0.5, 0.5)
    fmt = lambda v: f"{v:.3g}" if isinstance(v, float) else str(v)  # noqa: E731
    lines = [
        _provenance.markdown(cmd)
        + f"{len(rows)} cases, {len(phases)} phases each (solved: wt/pi = "
        + ", ".join(f"{w:g}" for w in solved)
        + "; the others their mirror images), "
        + (
            f"a line contact (cylinder) on a row of {N} cells"
            if args.geometry == "line"
            else f"grid {N} x {N}"
            + (
                f", a bonded layer (column load: h/a0) at the load Fn x {LAYER_LOAD:g}"
                if args.geometry == "layer"
                else ""
            )
        )
        + ", tolerance 1e-8, time limit "
        f"{args.time_limit:g} s per phase; {sum(r['time'] for r in rows):.0f} s of case time in all, "
        f"{t_wall:.0f} s wall with {args.workers} worker(s).",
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
