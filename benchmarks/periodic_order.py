"""Convergence of the exact periodic method in the phase spacing: the loop against itself at twice the phases.

Run: python benchmarks/periodic_order.py [--cells 16] [--phases 16,32,64,128] [--Xi 5] [--gamma 0.22]
                                         [--threads 1] [--out DIR]
The paper's scene (cases/putignano2016.toml) with ``[solver] method = "periodic"`` on one grid, for
each number of phases N. The phases of N are among those of 2N (uniform from -pi/2), so the
differences d(N) = max over the phases of N of |mu_N - mu_2N| / max |mu| (and of the penetration,
relative) need no interpolation; the order is log2(d(N) / d(2N)). Writes benchmarks/periodic_order.md
(or into DIR), headed by the command and the commit. Outside the test suite.
"""

import argparse
import os
import sys

if __name__ == "__main__":  # BLAS threads must be fixed before numpy is imported
    _t = sys.argv[sys.argv.index("--threads") + 1] if "--threads" in sys.argv else "1"
    os.environ["OPENBLAS_NUM_THREADS"] = os.environ["OMP_NUM_THREADS"] = _t

import time  # noqa: E402
import tomllib  # noqa: E402
from pathlib import Path  # noqa: E402

import _provenance  # noqa: E402
import numpy as np  # noqa: E402

import spectralrecip as sr  # noqa: E402
from spectralrecip import greens  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def solve(cells: float, phases: int, Xi: float, gamma: float) -> tuple[object, float]:
    """The periodic loop of the paper's scene with these parameters, and its wall time (s)."""
    base = sr.load_scene()
    d = tomllib.loads(base.text)
    d["motion"]["xi0"] = base.a0 / gamma
    d["material"]["tau"] = Xi / d["motion"].get("omega", 1.0)
    d["grid"]["cells"] = cells
    d["phases"] = {"n": phases}
    d["output"] = {"fields": [], "track": False}
    d["solver"].update(method="periodic", error_estimate=False)
    t0 = time.perf_counter()
    greens.clear_kernel_sets()  # cold kernels: each run builds its own
    ds = sr.solve(sr.scene_from_dict(d))
    return ds, time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", type=float, default=16.0)
    ap.add_argument("--phases", default="16,32,64,128")
    ap.add_argument("--Xi", type=float, default=5.0)
    ap.add_argument("--gamma", type=float, default=0.22)
    ap.add_argument("--threads", default="1")
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    argv = ["--cells", f"{args.cells:g}", "--phases", args.phases, "--Xi", f"{args.Xi:g}"]
    argv += ["--gamma", f"{args.gamma:g}", "--threads", args.threads] + (
        ["--out", str(args.out)] if args.out else []
    )
    cmd = _provenance.command("periodic_order.py", argv)
    out_dir = args.out or ROOT / "benchmarks"
    out_dir.mkdir(parents=True, exist_ok=True)
    Ns = [int(n) for n in args.phases.split(",")]
    runs = {N: solve(args.cells, N, args.Xi, args.gamma) for N in Ns}
    rows = []
    for N, N2 in zip(Ns[:-1], Ns[1:], strict=True):
        a, b = runs[N][0], runs[N2][0]
        step = N2 // N
        mu_b, pen_b = b.mu.values[::step], b.penetration.values[::step]
        dmu = float(np.max(np.abs(a.mu.values - mu_b)) / np.max(np.abs(b.mu.values)))
        dpen = float(np.max(np.abs(a.penetration.values / pen_b - 1)))
        rows.append((N, N2, dmu, dpen))
    lines = [
        f"# Exact periodic method: convergence in the phase spacing ({args.cells:g} cells across 2 a0, "
        f"Gamma = {args.gamma:g}, Xi = {args.Xi:g}, OPENBLAS_NUM_THREADS = {os.environ.get('OPENBLAS_NUM_THREADS')})",
        "",
        "d(N) = max over the phases of N of |mu_N - mu_2N| / max|mu_2N| (and the penetration, relative); "
        "order = log2(d(N) / d(2N)).",
        "",
        "| N | 2N | d mu | order | d penetration | order | sweeps (N) | time N (s) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for k, (N, N2, dmu, dpen) in enumerate(rows):
        o_mu = f"{np.log2(rows[k - 1][2] / dmu):.2f}" if k else ""
        o_pen = f"{np.log2(rows[k - 1][3] / dpen):.2f}" if k else ""
        ds, t = runs[N]
        lines.append(
            f"| {N} | {N2} | {dmu:.3e} | {o_mu} | {dpen:.3e} | {o_pen} | {ds.attrs['sweeps']} | {t:.2f} |"
        )
    status = {N: sorted(str(s) for s in set(np.asarray(r[0].status.values, str))) for N, r in runs.items()}
    lines += ["", f"Statuses: {status}", ""]
    (out_dir / "periodic_order.md").write_text(_provenance.markdown(cmd) + "\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
