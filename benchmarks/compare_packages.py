"""spectralrecip against ContactMechanics and tamaas on the elastic Hertz problem (issue 5, part 3).

Run (outside the test suite, with the optional extra installed):

    pip install ".[bench]"
    python benchmarks/compare_packages.py [--sizes 255 511] [--repeat 3] [--out DIR]

Writes benchmarks/compare_packages.md, headed by the full command and the commit. The problem: a rigid sphere (R = 1) on
an elastic half-space (E = 1, nu = 0.5) under Fn = 0.014 R^2 E*, the domain
4 a0 wide (the contact diameter half of it), n x n cells, solver tolerance
1e-8. Each package's accuracy is its error against Hertz (peak pressure and
penetration), so that the timings compare like with like.

- spectralrecip: the public API (``spectralrecip.solve`` of an elastic scene),
  free boundary (Love's cell coefficients on a grid padded to >= 2n - 1).
- ContactMechanics: FreeFFTElasticHalfSpace + constrained conjugate gradients
  (Polonsky-Keer), free boundary by its own padding to 2n.
- tamaas: PolonskyKeerRey on a periodic model (tamaas has no free-boundary
  operator); the free boundary is emulated the usual way, by a periodic
  domain twice as wide (2n x 2n points, the same FFT size as the padded
  free-boundary grid): the periodic images then add an error that the table shows.

Every package is timed in the same process, one after the other, ``--repeat``
times, and the best time is kept (the machine is shared and noisy). The ratios
are of those best times, measured side by side.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one thread for every package (before their imports)

import _provenance  # noqa: E402
import numpy as np  # noqa: E402
import scipy.fft  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
NU = 0.5
E = 1.0
ESTAR = E / (1.0 - NU**2)
R = 1.0
FN = 0.014 * ESTAR * R**2
A0 = (3.0 * FN * R / (4.0 * ESTAR)) ** (1.0 / 3.0)
P0 = 3.0 * FN / (2.0 * np.pi * A0**2)
DELTA = A0**2 / R
TOL = 1e-8


def _grid(n: int) -> tuple[float, np.ndarray]:
    """Cell size and the centred cell coordinates of an n x n grid 4 a0 wide."""
    dx = 4.0 * A0 / n
    x = (np.arange(n) - (n - 1) / 2.0) * dx
    return dx, x


def run_spectralrecip(n: int) -> dict:
    import spectralrecip as sr

    dx, _ = _grid(n)
    scene = sr.load_scene(
        {
            "material": {"E0": E, "Einf": E, "tau": 1.0, "nu": NU},
            "indenter": {"shape": "sphere", "R": R},
            "motion": {"kind": "reciprocating", "xi0": 1.0, "omega": 1.0},
            "load": {"Fn": FN},
            "phases": {"wt": [0.0]},
            "grid": {"n": n, "dx": dx},
            "solver": {"tolerance": TOL, "error_estimate": False},
            "output": {"fields": ["pressure"], "track": False},
        }
    )
    t = time.perf_counter()
    ds = sr.solve(scene)
    wall = time.perf_counter() - t
    return {
        "time": wall,
        "iterations": f"{int(ds.iterations[0])} active-set, {int(ds.linear_iterations[0])} CG",
        "p0": float(ds.pressure.isel(wt=0).max()),
        "delta": float(ds.penetration[0]),
        "converged": bool(ds.converged[0]),
    }


def run_spectralrecip_flat(n: int) -> dict:
    """The same solver from a flat start (uniform pressure on the whole grid), no Hertz guess."""
    from spectralrecip.convolution import Convolver
    from spectralrecip.engine import _block, _Boxes
    from spectralrecip.greens import love_influence
    from spectralrecip.solver import solve_phase

    t = time.perf_counter()
    dx, x = _grid(n)
    X, Y = np.meshgrid(x, x, indexing="ij")
    off = (np.arange(2 * n - 1) - (n - 1)) * dx
    OX, OY = np.meshgrid(off, off, indexing="ij")
    K = love_influence(OX, OY, dx, dx, NU) / E
    conv, boxes = Convolver((n, n)), _Boxes(n, "pyfftw", None)
    conv.set_kernel(K)
    boxes.set_kernel(K)
    sol = solve_phase(
        conv,
        (X**2 + Y**2) / (2.0 * R),
        FN,
        dx * dx,
        FN / (np.pi * A0**2),
        DELTA,
        tolerance=TOL,
        p_init=np.full((n, n), FN / (n * dx) ** 2),
        delta_init=DELTA,
        block=_block(K, n),
        restrict=boxes,
        symmetric=True,
    )
    return {
        "time": time.perf_counter() - t,
        "iterations": f"{sol.iterations} active-set, {sol.linear_iterations} CG",
        "p0": float(sol.pressure.max()),
        "delta": sol.penetration,
        "converged": sol.converged,
    }


def run_contactmechanics(n: int) -> dict:
    from ContactMechanics import FreeFFTElasticHalfSpace
    from ContactMechanics.Systems import NonSmoothContactSystem
    from SurfaceTopography import Topography

    dx, x = _grid(n)
    L = n * dx
    X, Y = np.meshgrid(x, x, indexing="ij")
    heights = -(X**2 + Y**2) / (2.0 * R)
    substrate = FreeFFTElasticHalfSpace((n, n), ESTAR, physical_sizes=(L, L))
    system = NonSmoothContactSystem(substrate, Topography(heights, physical_sizes=(L, L)))
    iterations = [0]

    def callback(*_args, **_kwargs) -> None:
        iterations[0] += 1

    t = time.perf_counter()
    res = system.minimize_proxy(
        external_force=FN, pentol=TOL * DELTA, forcetol=TOL, maxiter=10000, callback=callback
    )
    wall = time.perf_counter() - t
    force = np.asarray(res.jac)
    return {
        "time": wall,
        "iterations": f"{iterations[0]} CG",
        "p0": float(force.max() / dx**2),
        "delta": float(res.offset),
        "converged": bool(res.success),
    }


@contextlib.contextmanager
def _captured_stderr(lines: list[str]):  # noqa: ANN202
    """Collect what C++ code writes to file descriptor 2 (tamaas logs its iterations there)."""
    sys.stderr.flush()
    with tempfile.TemporaryFile(mode="w+") as tmp:
        saved = os.dup(2)
        os.dup2(tmp.fileno(), 2)
        try:
            yield
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            lines.extend(tmp.read().splitlines())


def run_tamaas(n: int) -> dict:
    import tamaas as tm

    dx, _ = _grid(n)
    # periodic domain about twice as wide, at a fast FFT size (as the free-boundary padding)
    m = scipy.fft.next_fast_len(2 * n)
    L = m * dx
    xs = (np.arange(m) - (m - 1) / 2.0) * dx
    X, Y = np.meshgrid(xs, xs, indexing="ij")
    surface = -(X**2 + Y**2) / (2.0 * R)
    model = tm.ModelFactory.createModel(tm.model_type.basic_2d, [L, L], [m, m])
    model.E, model.nu = E, NU
    solver = tm.PolonskyKeerRey(model, surface, TOL)
    solver.max_iter = 10000
    log: list[str] = []
    with _captured_stderr(log):
        t = time.perf_counter()
        solver.solve(FN / L**2)
        wall = time.perf_counter() - t
    rows = [line.split() for line in log if line.split() and line.split()[0].isdigit()]
    error = float(rows[-1][-1]) if rows else float("nan")
    p = np.asarray(model.traction)
    return {
        "time": wall,
        "iterations": f"{rows[-1][0]} CG" if rows else "?",
        "p0": float(p.max()),
        # a periodic solution has no far field to measure the penetration from
        "delta": float("nan"),
        "converged": error < TOL,
    }


RUNNERS = {
    "spectralrecip": (run_spectralrecip, "spectralrecip"),
    "spectralrecip, flat start": (run_spectralrecip_flat, "spectralrecip"),
    "ContactMechanics": (run_contactmechanics, "ContactMechanics"),
    "tamaas": (run_tamaas, "tamaas"),
}


def _version(module: str) -> str:
    import importlib.metadata

    try:
        return importlib.metadata.version(module.lower())
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[255, 511])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks", help="folder for compare_packages.md")
    args = ap.parse_args()
    argv = ["--sizes", *map(str, args.sizes), "--repeat", str(args.repeat)]
    if args.out.resolve() != (ROOT / "benchmarks").resolve():
        argv += ["--out", str(args.out)]
    cmd = _provenance.command("compare_packages.py", argv)
    available = {}
    for name, (fn, module) in RUNNERS.items():
        try:
            importlib.import_module(module)
            available[name] = fn
        except ImportError:
            print(f"{name}: not installed, skipped")
    lines = [
        "# spectralrecip against ContactMechanics and tamaas: elastic Hertz, free boundary",
        "",
        _provenance.markdown(cmd).rstrip("\n"),
        "",
        "Versions: "
        + ", ".join(f"{m} {_version(m)}" for m in sorted({mod for _, mod in RUNNERS.values()}))
        + ".",
        "",
        f"Tolerance {TOL:g}; domain 4 a0 wide; best of {args.repeat} runs, side by side in one process "
        "(one FFT thread each).",
        "",
        "| n | package | wall s | iterations | p0 error | penetration error | converged | "
        "time / spectralrecip |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for n in args.sizes:
        best: dict[str, dict] = {}
        for _ in range(args.repeat):
            for name, fn in available.items():
                r = fn(n)
                if name not in best or r["time"] < best[name]["time"]:
                    best[name] = r
        ref = best.get("spectralrecip", {}).get("time", float("nan"))
        for name, r in best.items():
            lines.append(
                f"| {n} | {name} | {r['time']:.2f} | {r['iterations']} | {r['p0'] / P0 - 1:+.1e} | "
                f"{r['delta'] / DELTA - 1:+.1e} | {r['converged']} | {r['time'] / ref:.1f} |"
            )
        print("\n".join(lines[-len(best) :]), flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "compare_packages.md").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
