"""Cost of a phase in FFT pairs, scaling with the grid, pyfftw against numpy (issue 5, part 3).

Run: python benchmarks/performance.py [--out DIR]   (outside the test suite)
Writes benchmarks/performance.md, headed by the command and the commit.
"""

import argparse
import time
import tomllib
from pathlib import Path

import _provenance
import numpy as np

import spectralrecip as sr
from spectralrecip import engine
from spectralrecip.convolution import Convolver
from spectralrecip.greens import KernelAssembler

ROOT = Path(__file__).resolve().parents[1]


def fft_pair_time(n: int, backend: str, repeat: int = 200) -> float:
    """Seconds for one padded forward + inverse pair of an (n, n) grid."""
    conv = Convolver((n, n), backend=backend)
    rng = np.random.default_rng(0)
    conv.set_kernel(rng.standard_normal((2 * n - 1, 2 * n - 1)))
    p = rng.standard_normal((n, n))
    conv(p)
    t = time.perf_counter()
    for _ in range(repeat):
        conv(p)
    return (time.perf_counter() - t) / repeat


def scene(Einf: float, cells: float, n_phases: int = 16) -> sr.Scene:
    d = tomllib.loads(sr.load_scene().text)
    d["material"]["Einf"] = Einf
    d["grid"]["cells"] = cells
    d["phases"] = {"n": n_phases}
    d["solver"] = {"tolerance": 1e-8, "error_estimate": False}
    d["output"] = {"fields": [], "track": False}
    return sr.scene_from_dict(d)


def counted_solve(sc: sr.Scene):
    """Solve, counting the convolution calls (one FFT pair each) of the contact solves."""
    calls = []
    original = engine.Convolver

    class Counting(original):
        def __init__(self, *a, **k):
            super().__init__(*a, **k)
            calls.append(self)

    engine.Convolver = Counting
    try:
        ds = sr.solve(sc)
    finally:
        engine.Convolver = original
    return ds, sum(c.calls for c in calls)


def main(out_dir: Path | None = None) -> None:
    cmd = _provenance.command("performance.py", ["--out", str(out_dir)] if out_dir else [])
    lines = ["# Performance (one FFTW thread)", "", _provenance.markdown(cmd).rstrip("\n"), ""]
    lines += [
        "## Cost per phase in FFT pairs (tolerance 1e-8, 16 phases over a cycle)",
        "",
        "| case | cells | n | padded | FFT pair ms | kernel setup s | kernel s/phase | contact solve s/phase | "
        "solve in FFT pairs | convolutions/phase |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for label, Einf in (("elastic", 1.0), ("paper", 11.0)):
        for cells in (32, 64):
            sc = scene(Einf, cells)
            ds, ncalls = counted_solve(sc)
            n = ds.attrs["n"]
            pair = fft_pair_time(n, "pyfftw")
            solved = ds.attrs["phases_solved"]
            wt = np.asarray(sc.wt)[:solved]
            A = KernelAssembler(sc.material, sc.motion, (n, n), ds.attrs["dx"], wt)
            t = time.perf_counter()
            for i in range(solved):
                A.kernel(i)
            kernel = (time.perf_counter() - t) / solved
            per_phase = float(ds.solve_time.sum()) / solved - kernel
            padded = Convolver((n, n)).padded_shape
            lines.append(
                f"| {label} | {cells} | {n} | {padded[0]}x{padded[1]} | {pair * 1e3:.3f} | "
                f"{ds.attrs['kernel_setup_time']:.2f} | {kernel:.3f} | {per_phase:.3f} | "
                f"{per_phase / pair:.0f} | {ncalls / solved:.0f} |"
            )
    lines += [
        "",
        "## Scaling of the elastic Hertz solve with the grid",
        "",
        "| padded grid | n | s/phase | FFT pair ms |",
        "|---|---|---|---|",
    ]
    sizes, times = [], []
    for cells in (21, 42, 85, 170):
        ds, _ = counted_solve(scene(1.0, cells, n_phases=1))
        n = ds.attrs["n"]
        t = float(ds.solve_time.sum())
        sizes.append(float(np.prod(Convolver((n, n)).padded_shape)))
        times.append(t)
        padded = Convolver((n, n)).padded_shape
        lines.append(
            f"| {padded[0]}x{padded[1]} | {n} | {t:.3f} | {fft_pair_time(n, 'pyfftw', 50) * 1e3:.2f} |"
        )
    slope = np.polyfit(np.log(sizes), np.log(times), 1)[0]
    slope_big = np.polyfit(np.log(sizes[-2:]), np.log(times[-2:]), 1)[0]
    lines += [
        "",
        f"Fitted exponent of time per phase against N = padded points: {slope:.2f} over all sizes, "
        f"{slope_big:.2f} between the two largest (Python overhead dominates the small grids)",
        "",
    ]
    lines += [
        "## pyfftw against numpy.fft (one forward + inverse padded pair, plans cached)",
        "",
        "| n | padded | pyfftw ms | numpy ms | ratio |",
        "|---|---|---|---|---|",
    ]
    for n in (49, 97, 193, 257):
        a, b = fft_pair_time(n, "pyfftw", 100), fft_pair_time(n, "numpy", 100)
        padded = Convolver((n, n)).padded_shape
        lines.append(f"| {n} | {padded[0]}x{padded[1]} | {a * 1e3:.3f} | {b * 1e3:.3f} | {b / a:.2f} |")
    lines += [
        "",
        "ContactMechanics and tamaas: `benchmarks/compare_packages.py` (the `bench` extra), "
        "results in `benchmarks/compare_packages.md`.",
    ]
    out_dir = out_dir or ROOT / "benchmarks"
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "performance.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=None, help="folder for performance.md")
    a = ap.parse_args()
    main(a.out.resolve() if a.out else None)
