"""The exact periodic method against the lab march and the time-parametric method: accuracy and cost.

Run: python benchmarks/periodic.py [--cases 32x64,48x64] [--gammas 0.22] [--Xi 5] [--Einf 11]
                                   [--out DIR] [--threads 1] [--name periodic] [--repeat 1]
                                   [--methods timeparametric,periodic,march]
Each case is CELLSxPHASES (cells across 2 a0, phases per cycle) of the paper's scene
(cases/putignano2016.toml: Einf/E0 = 11, Xi = 5) at each Gamma. The three methods run side by
side in one process, one after the other, with the error estimate off (the pure solve), and are
timed by wall clock. Accuracy: against the march on the same grid at every phase where both converged, max |dmu| /
max |mu_march|, max |d penetration| / penetration, and the contact area (max and mean of |dA| / A).
Writes benchmarks/NAME.md and .csv (NAME = periodic; or into DIR), headed by the command and the commit;
``--threads`` sets OPENBLAS_NUM_THREADS / OMP_NUM_THREADS before numpy loads (recorded).
Also the periodic run's own parts (s): kernel assembly, the time-parametric start, the history
products, the sweeps' contact solves, and the number of sweeps. Outside the test suite.
"""

import argparse
import os
import sys

if __name__ == "__main__":  # BLAS threads must be fixed before numpy is imported
    _t = sys.argv[sys.argv.index("--threads") + 1] if "--threads" in sys.argv else "1"
    os.environ["OPENBLAS_NUM_THREADS"] = os.environ["OMP_NUM_THREADS"] = _t

import csv  # noqa: E402
import time  # noqa: E402
import tomllib  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

import _provenance  # noqa: E402
import numpy as np  # noqa: E402

import spectralrecip as sr  # noqa: E402
from spectralrecip import greens  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
COLUMNS = (
    "Gamma", "Xi", "Einf", "cells", "phases", "t_timeparametric", "t_periodic", "t_march",
    "periodic_over_tp", "march_over_periodic", "sweeps", "tp_dmu", "per_dmu", "tp_pen", "per_pen",
    "tp_area_max", "per_area_max", "tp_area_mean", "per_area_mean", "kernel_s", "tp_sweep_s",
    "history_s", "sweep_solves_s", "periodic_run_s", "status",
)  # fmt: skip


def scene(
    Gamma: float,
    Xi: float,
    Einf: float,
    cells: float,
    phases: int,
    method: str,
    half_width: float | None = None,
) -> sr.Scene:
    """The default scene with these parameters, solved by ``method``, no error estimate, no fields
    (``half_width`` in a0: the default scene's when None)."""
    base = sr.load_scene()
    d = tomllib.loads(base.text)
    d["motion"]["xi0"] = base.a0 / Gamma
    d["material"]["tau"] = Xi / d["motion"].get("omega", 1.0)
    d["material"]["Einf"] = Einf * d["material"]["E0"]
    d["grid"]["cells"] = cells
    if half_width is not None:
        d["grid"]["half_width"] = half_width
    d["phases"] = {"n": phases}
    d["output"] = {"fields": [], "track": False}
    d["solver"].update(method=method, error_estimate=False)
    return sr.scene_from_dict(d)


def errors(ds, ref) -> tuple[float, float, float, float]:
    """max |dmu| / max|mu_ref|, max relative penetration, max and mean relative area, over the
    phases where both runs converged (failed phases are no answer: NaN if none is left)."""
    from spectralrecip.failures import failed_mask

    ok = ~failed_mask(ds) & ~failed_mask(ref)
    if not ok.any():
        return (float("nan"),) * 4
    mu, mu_r = ds.mu.values[ok], ref.mu.values[ok]
    area = np.abs(ds.contact_area.values[ok] / ref.contact_area.values[ok] - 1)
    return (
        float(np.max(np.abs(mu - mu_r)) / np.max(np.abs(ref.mu.values))),
        float(np.max(np.abs(ds.penetration.values[ok] / ref.penetration.values[ok] - 1))),
        float(area.max()),
        float(area.mean()),
    )


def run_case(
    Gamma: float,
    Xi: float,
    Einf: float,
    cells: float,
    phases: int,
    repeat: int = 1,
    half_width: float | None = None,
    methods: tuple[str, ...] = ("timeparametric", "periodic", "march"),
) -> dict:
    """The three methods (or those in ``methods``; the others NaN) on one case, side by side; the
    time-parametric and periodic runs ``repeat`` times, alternating, their median times (the march once)."""
    out, runs = {}, {"timeparametric": [], "periodic": [], "march": []}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sr.ValidityWarning)
        for r in range(repeat):
            for method in ("timeparametric", "periodic", "march")[: 3 if r == 0 else 2]:
                if method not in methods:
                    continue
                t0 = time.perf_counter()
                greens.clear_kernel_sets()  # cold kernels: each run builds its own
                out[method] = sr.solve(scene(Gamma, Xi, Einf, cells, phases, method, half_width))
                runs[method].append(time.perf_counter() - t0)
    times = {m: float(np.median(v)) if v else float("nan") for m, v in runs.items()}
    tp, per, ref = out.get("timeparametric"), out["periodic"], out["march"]
    e_tp, e_per = errors(tp, ref) if tp is not None else (float("nan"),) * 4, errors(per, ref)
    a = per.attrs
    history = a["history_setup_time"] + a["history_time"]
    # the parts of the last periodic run, against its own total (run_time)
    solves = a["run_time"] - a["kernel_setup_time"] - a["timeparametric_sweep_time"] - history
    status = ",".join(sorted({f"{m}:{s}" for m, d in out.items() for s in np.asarray(d.status.values, str)}))
    return dict(
        zip(
            COLUMNS,
            (
                Gamma,
                Xi,
                Einf,
                cells,
                phases,
                times["timeparametric"],
                times["periodic"],
                times["march"],
                times["periodic"] / times["timeparametric"],
                times["march"] / times["periodic"],
                a["sweeps"],
                e_tp[0],
                e_per[0],
                e_tp[1],
                e_per[1],
                e_tp[2],
                e_per[2],
                e_tp[3],
                e_per[3],
                a["kernel_setup_time"],
                a["timeparametric_sweep_time"],
                history,
                solves,
                a["run_time"],
                status,
            ),  # fmt: skip
            strict=True,
        )
    )


def _fmt(v: object) -> str:
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def write(rows: list[dict], cmd: str, out_dir: Path, name: str = "periodic") -> None:
    """benchmarks/NAME.md (a table) and .csv, each headed by the provenance."""
    with open(out_dir / f"{name}.csv", "w", newline="") as f:
        f.write(_provenance.csv_comment(cmd))
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        w.writerows(rows)
    threads = os.environ.get("OPENBLAS_NUM_THREADS", "unset")
    text = _provenance.markdown(cmd) + (
        f"# Exact periodic method against the lab march (OPENBLAS_NUM_THREADS = {threads})\n\n"
        "Wall times in s, the three methods side by side in one process, error estimate off "
        "(time-parametric and periodic: the median of the repeats, alternating; the march once). "
        "Errors against the march on the same grid, at every phase where both converged (the statuses "
        "below: failed phases are left out): dmu is max |dmu| / max |mu_march|, "
        "pen the largest relative penetration difference, area the largest (and mean) relative "
        "contact-area difference (`contact_area`, its edges located inside the cells: docs/theory.md §6.8).\n\n"
    )
    head = (
        "| Gamma | Xi | Einf/E0 | cells | phases | t tp | t periodic | t march | periodic/tp | march/periodic "
        "| sweeps | dmu tp | dmu periodic | pen tp | pen periodic | area tp max (mean) "
        "| area periodic max (mean) |\n" + "|---" * 17 + "|\n"
    )
    body = "".join(
        f"| {r['Gamma']:g} | {r['Xi']:g} | {r['Einf']:g} | {r['cells']:g} | {r['phases']} "
        f"| {r['t_timeparametric']:.2f} | {r['t_periodic']:.2f} | {r['t_march']:.2f} "
        f"| {r['periodic_over_tp']:.2f} | {r['march_over_periodic']:.1f} | {r['sweeps']} "
        f"| {r['tp_dmu']:.4f} | {r['per_dmu']:.4f} | {r['tp_pen']:.5f} | {r['per_pen']:.5f} "
        f"| {r['tp_area_max']:.4f} ({r['tp_area_mean']:.4f}) | {r['per_area_max']:.4f} ({r['per_area_mean']:.4f}) |\n"
        for r in rows
    )
    parts = (
        "\n## Where the (last) periodic run's time goes (s)\n\n| Gamma | cells | phases | kernel assembly "
    )
    parts += "| time-parametric start | history weights and products | sweeps' contact solves (and the rest) "
    parts += "| total |\n" + "|---" * 8 + "|\n"
    parts += "".join(
        f"| {r['Gamma']:g} | {r['cells']:g} | {r['phases']} | {r['kernel_s']:.2f} | {r['tp_sweep_s']:.2f} "
        f"| {r['history_s']:.2f} | {r['sweep_solves_s']:.2f} | {r['periodic_run_s']:.2f} |\n"
        for r in rows
    )
    status = "\n## Statuses\n\n" + "".join(
        f"- {r['Gamma']:g}, {r['cells']:g}x{r['phases']}: {r['status']}\n" for r in rows
    )
    (out_dir / f"{name}.md").write_text(text + head + body + parts + status)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default="32x64", help="CELLSxPHASES,... (default 32x64)")
    ap.add_argument("--gammas", default="0.22")
    ap.add_argument("--Xi", type=float, default=5.0)
    ap.add_argument("--Einf", type=float, default=11.0, help="Einf/E0")
    ap.add_argument(
        "--half-width", type=float, default=None, help="domain half-width in a0 (default: the scene's)"
    )
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--threads", default="1", help="BLAS threads (OPENBLAS_NUM_THREADS)")
    ap.add_argument("--name", default="periodic", help="output file stem (NAME.md, NAME.csv)")
    ap.add_argument(
        "--repeat", type=int, default=1, help="time-parametric and periodic runs per case (median)"
    )
    ap.add_argument(
        "--methods", default="timeparametric,periodic,march", help="the methods run (periodic and march needed)"
    )
    args = ap.parse_args()
    argv = [
        "--cases",
        args.cases,
        "--gammas",
        args.gammas,
        "--Xi",
        f"{args.Xi:g}",
        "--Einf",
        f"{args.Einf:g}",
    ]
    if args.half_width is not None:
        argv += ["--half-width", f"{args.half_width:g}"]
    argv += ["--threads", args.threads, "--name", args.name, "--repeat", str(args.repeat)] + (
        ["--out", str(args.out)] if args.out else []
    )
    methods = tuple(args.methods.split(","))
    if methods != ("timeparametric", "periodic", "march"):
        argv += ["--methods", args.methods]
    cmd = _provenance.command("periodic.py", argv)
    out_dir = args.out or ROOT / "benchmarks"
    out_dir.mkdir(parents=True, exist_ok=True)
    with warnings.catch_warnings():  # warm-up (imports, FFT plans), not timed
        warnings.simplefilter("ignore")
        for method in methods:
            greens.clear_kernel_sets()  # cold kernels: each run builds its own
            sr.solve(scene(0.22, args.Xi, args.Einf, 8, 8, method))
    rows = []
    for Gamma in (float(g) for g in args.gammas.split(",")):
        for case in args.cases.split(","):
            cells, phases = case.split("x")
            rows.append(
                run_case(
                    Gamma, args.Xi, args.Einf, float(cells), int(phases), args.repeat, args.half_width, methods
                )
            )
            print({k: _fmt(v) for k, v in rows[-1].items()}, flush=True)
            write(rows, cmd, out_dir, args.name)


if __name__ == "__main__":
    main()
