"""The error estimate on a periodic domain ([grid] periodic = true; docs/theory.md §12, §14.7).

1. A band-limited 2D surface (an egg box with a second harmonic, the same surface on any lattice):
   the time-parametric loop with its estimate against the exact march on twice the cells.
2. Westergaard's sinusoid in partial contact: the area's estimate against the analytic width.
3. cases/rough_periodic.toml: the estimate's parts, and the cost with and without it, side by side.

    python benchmarks/rough_estimate.py
"""

from __future__ import annotations

import argparse
import time
import warnings
from dataclasses import replace
from pathlib import Path

import _provenance
import numpy as np

import spectralrecip as sr
from spectralrecip.material import Material
from spectralrecip.motion import motion_from_dict
from spectralrecip.rough import PeriodicMap
from spectralrecip.scene import Grid, Scene, Solver

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
NU = 0.5
ESTAR = 1.0 / (1.0 - NU**2)
NAMES = ("mu", "penetration", "contact_area")


def scene(surface: PeriodicMap, Fn: float, Einf: float, wt: tuple, xi0: float = 1.0, estimate: bool = True) -> Scene:
    """E0 = 1, tau = 5, omega = 1, nu = 0.5 on the lattice of ``surface``."""
    mat = {"E0": 1.0, "Einf": Einf, "nu": NU} | ({} if Einf == 1.0 else {"tau": 5.0})
    return Scene(
        material=Material.from_dict(mat),
        indenter=surface,
        motion=motion_from_dict({"kind": "reciprocating", "xi0": xi0, "omega": 1.0}),
        Fn=Fn,
        wt=wt,
        grid=Grid(periodic=True),
        solver=Solver(tolerance=1e-10, error_estimate=estimate),
    )


def egg_box(n: int, L: float = 1.0, depth: float = 0.01) -> PeriodicMap:
    """The surface of tests/test_periodic_domain_estimate.py."""
    x = (np.arange(n) - (n - 1) // 2) * L / n
    X, Y = np.meshgrid(x, x, indexing="ij")
    h = 2.0 - np.cos(2 * np.pi * X / L) - np.cos(2 * np.pi * Y / L)
    h += 0.3 * np.cos(4 * np.pi * X / L + 0.7) * np.cos(2 * np.pi * Y / L)
    return PeriodicMap(depth * h, L / n)


def part1(cells: list[int], phases: int) -> list[str]:
    wt = tuple(-0.5 * np.pi + 2.0 * np.pi * np.arange(phases) / phases)
    rows = [
        "## 1. A band-limited surface: the estimate against the exact march on twice the cells",
        "",
        f"Egg box (waves L and L/2, depth 0.01 L), Fn = 0.03 E0 L^2, Einf/E0 = 11, Xi = 5, xi0 = L, {phases} phases."
        " The true error: the difference from the march on twice the cells (penetrations from the same lowest"
        " point). Bracketed: phases where the total estimate is at least the true error, of those with an"
        " estimate (failed phases and phases failed in an estimate's run have none).",
        "",
        "| cells | phases with an estimate | quantity | bracketed | median est / true | max est / true "
        "| median grid part / total | t run + estimate s | t reference march s |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for n in cells:
        t0 = time.perf_counter()
        tp = sr.solve(scene(egg_box(n), 0.03, 11.0, wt))
        t_tp = time.perf_counter() - t0
        t0 = time.perf_counter()
        ref = sr.solve(replace(scene(egg_box(2 * n), 0.03, 11.0, wt), solver=Solver(tolerance=1e-10, method="march", error_estimate=False)))
        t_ref = time.perf_counter() - t0
        lowest = egg_box(2 * n).datum - egg_box(n).datum
        ok_ref = ref.status.values == "converged"
        for name in NAMES:
            true = np.abs(tp[name].values - ref[name].values - (lowest if name == "penetration" else 0.0))
            est = tp[f"{name}_error"].values
            given = np.isfinite(est) & ok_ref
            r = est[given] / true[given]
            share = np.median(tp[f"{name}_error_grid"].values[given] / est[given])
            rows.append(
                f"| {n} | {int(given.sum())} of {phases} | {name} | {int((r >= 1).sum())} of {int(given.sum())} "
                f"| {np.median(r):.2f} | {r.max():.1f} | {share:.2f} | {t_tp:.1f} | {t_ref:.1f} |"
            )
        print(rows[-1], flush=True)
    return rows + [""]


def part2(cells: list[int]) -> list[str]:
    rows = [
        "## 2. Westergaard's sinusoid: the area's estimate against the analytic contact width",
        "",
        "h = Delta (1 - cos 2 pi x / lam), Delta = 0.01 lam, elastic (E0), 4 cells in y; pbar = ratio p*,"
        " p* = pi E* Delta / lam, sin^2(pi a / lam) = ratio (Johnson §13.2). Elastic: the method part is zero.",
        "",
        "| pbar / p* | cells | area | exact | true error | estimate | estimate / true |",
        "|---|---|---|---|---|---|---|",
    ]
    lam, delta, ny = 1.0, 0.01, 4
    pstar = np.pi * ESTAR * delta / lam
    for ratio in (0.2, 0.6):
        a = lam / np.pi * np.arcsin(np.sqrt(ratio))
        for n in cells:
            x = (np.arange(n) - (n - 1) // 2) * lam / n
            surf = PeriodicMap(delta * (1.0 - np.cos(2.0 * np.pi * x / lam))[:, None] * np.ones(ny), lam / n)
            ds = sr.solve(scene(surf, ratio * pstar * lam * lam * ny / n, 1.0, (0.0,)))
            A, exact, e = float(ds.contact_area[0]), 2.0 * a * lam * ny / n, float(ds.contact_area_error[0])
            rows.append(f"| {ratio} | {n} | {A:.5f} | {exact:.5f} | {abs(A - exact):.2e} | {e:.2e} | {e / abs(A - exact):.1f} |")
    return rows + [""]


def part3(repeat: int) -> list[str]:
    sc = sr.load_scene(str(ROOT / "cases" / "rough_periodic.toml"))
    off = replace(sc, solver=replace(sc.solver, error_estimate=False))
    times = {"off": [], "on": []}
    for _ in range(repeat):  # alternating, side by side
        for key, s in (("off", off), ("on", sc)):
            t0 = time.perf_counter()
            ds = sr.solve(s)
            times[key].append(time.perf_counter() - t0)
    rows = [
        "## 3. cases/rough_periodic.toml (64 x 64, Xi = 5, xi0 = 2 L, 16 phases)",
        "",
        f"Wall times, median of {repeat} alternating runs: without the estimate {np.median(times['off']):.2f} s,"
        f" with it {np.median(times['on']):.2f} s ({np.median(times['on']) / np.median(times['off']):.1f}x)."
        " The estimate runs the time-parametric loop and the march on the 32 x 32 coarse lattice. The"
        " surface's short cutoff is 4 cells, so its shortest waves (at the coarse Nyquist wavenumber) are"
        " missing from the coarse surface: the grid part includes their loss. No finer reference here.",
        "",
        "| quantity | max abs value | median total estimate | median grid part | median method part | phases with an estimate |",
        "|---|---|---|---|---|---|",
    ]
    for name in NAMES:
        est = ds[f"{name}_error"].values
        given = np.isfinite(est)
        rows.append(
            f"| {name} | {np.nanmax(np.abs(ds[name].values)):.3g} | {np.median(est[given]):.3g} "
            f"| {np.median(ds[f'{name}_error_grid'].values[given]):.3g} "
            f"| {np.median(ds[f'{name}_error_method'].values[given]):.3g} | {int(given.sum())} of {given.size} |"
        )
    return rows + [""]


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", type=int, nargs="+", default=[16, 24])
    ap.add_argument("--phases", type=int, default=16)
    ap.add_argument("--westergaard-cells", type=int, nargs="+", default=[32, 64, 128])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("-o", default=str(HERE / "rough_estimate.md"), help="output file")
    args = ap.parse_args(argv)
    cmd = _provenance.command("rough_estimate.py", _provenance.options(vars(args)))
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # failed phases: flagged, no estimate, counted in the tables
        body = part1(args.cells, args.phases) + part2(args.westergaard_cells) + part3(args.repeat)
    md = [
        "# The error estimate on a periodic domain",
        "",
        _provenance.markdown(cmd).rstrip(),
        f"Run time {time.perf_counter() - t0:.0f} s; OMP_NUM_THREADS as set by the caller; the machine (2 cores)"
        " is shared: the times are indicative, the ratio of part 3 is side by side.",
        "",
        *body,
    ]
    Path(args.o).write_text("\n".join(md))


if __name__ == "__main__":
    main()
