"""The time-parametric field just after a reversal: the frozen shape's echo (docs/theory.md §7.8).

The phases that stay flagged over the paper's range at 32 cells (``benchmarks/convergence_range.md``:
Xi = 3 at wt = -0.4375 pi, Gamma = 0.5 at -0.4063 pi, and their mirrors) are just after a reversal.
This script follows the first phases after the reversal at several grids, for the time-parametric
loop and for the exact periodic method on the same grid and phases, and measures the pressure along
x through the centre of the contact:

- ``a_t``, the distance from the indenter back to the trail's turning point, xi0 (1 + sin wt), in cells;
- ``odd-even``, the solver's own measure (``contact_checks.odd_even_amplitude``);
- ``TV excess``, the total variation of p along the centre line over 2 max p, minus 1: 0 for a
  profile with one peak, larger for ripples (the edge cells included);
- ``spacing / a_t``, the mean distance between the profile's interior local maxima over a_t.

    python benchmarks/reversal_echo.py                 # both cases at 32, 48 and 64 cells
"""

from __future__ import annotations

import argparse
import dataclasses
import time
import warnings
from pathlib import Path

import _provenance
import numpy as np

import spectralrecip as sr
from spectralrecip.contact_checks import EDGE_CELLS, _alternation, odd_even_amplitude
from spectralrecip.motion import Reciprocating
from spectralrecip.reference import hertz

HERE = Path(__file__).resolve().parent
NU, EINF, LOAD = 0.5, 11.0, 0.014
CASES = {"Xi3": (3.0, None), "Gamma0.5": (5.0, 0.5)}


def scene(Xi: float, Gamma: float | None, cells: int, method: str) -> sr.Scene:
    """The paper's case (as in convergence_range.py): omega = R = E0 = 1, tau = Xi, xi0 = a0/Gamma."""
    Fn = LOAD / (1.0 - NU**2)
    a0 = hertz(Fn, 1.0, 1.0 / (1.0 - NU**2)).a
    xi0 = 1.0 if Gamma is None else a0 / Gamma
    return sr.scene_from_dict(
        {
            "material": {"E0": 1.0, "Einf": EINF, "tau": Xi, "nu": NU},
            "indenter": {"shape": "sphere", "R": 1.0},
            "motion": {"kind": "reciprocating", "xi0": xi0, "omega": 1.0},
            "load": {"Fn": Fn},
            "phases": {"n": 64},
            "grid": {"cells": cells, "half_width": 1.5},
            "solver": {"error_estimate": False, "method": method},
            "output": {"fields": ["pressure"], "track": False},
        }
    )


def centre_profile(p: np.ndarray) -> np.ndarray:
    """p along x (axis 0) through the centre row in y, inside the contact."""
    line = p[:, p.shape[1] // 2]
    inside = np.flatnonzero(line > 0)
    return line[inside[0] : inside[-1] + 1] if inside.size else line[:0]


def ripple(p: np.ndarray) -> tuple[float, float]:
    """The TV excess of the centre profile, and the mean spacing of its interior maxima (cells)."""
    prof = centre_profile(p)
    if prof.size < 3:
        return float("nan"), float("nan")
    tv = float(np.abs(np.diff(np.concatenate([[0.0], prof, [0.0]]))).sum()) / (2.0 * prof.max()) - 1.0
    peaks = np.flatnonzero((prof[1:-1] > prof[:-2]) & (prof[1:-1] >= prof[2:])) + 1
    spacing = float(np.diff(peaks).mean()) if peaks.size > 1 else float("nan")
    return tv, spacing


def run(name: str, cells: int, after: int) -> list[str]:
    """Rows for the first ``after`` phases after the reversal at -pi/2, both methods."""
    Xi, Gamma = CASES[name]
    out = {}
    for method in ("timeparametric", "periodic"):
        sc = scene(Xi, Gamma, cells, method)
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            out[method] = sr.solve(sc), time.perf_counter() - t0
    ds = out["timeparametric"][0]
    xi0, dx = float(ds.attrs["xi0"]), float(ds.attrs["dx"])
    wt = ds.wt.values
    first = int(np.argmin(np.abs(wt + np.pi / 2)))
    rows = []
    for i in range(first + 1, first + 1 + after):
        a_t = float(Reciprocating(xi0=xi0, omega=1.0).turning_distance(wt[i])) / dx
        cols = [name, str(cells), f"{wt[i] / np.pi:+.4f}", f"{a_t:.2f}"]
        for method in ("timeparametric", "periodic"):
            d = out[method][0]
            p = d["pressure"].values[i]
            tv, spacing = ripple(p)
            cols += [
                str(d["status"].values[i]),
                f"{odd_even_amplitude(p):.3f}",
                f"{tv:.3f}",
                f"{spacing / a_t:.2f}" if np.isfinite(spacing) else "-",
            ]
        rows.append("| " + " | ".join(cols) + " |")
    flagged = {m: int(np.sum(out[m][0]["status"].values != "converged")) for m in out}
    rows.append(
        f"| {name} | {cells} | all 64 | | {flagged['timeparametric']} flagged ({out['timeparametric'][1]:.1f} s) "
        f"| | | | {flagged['periodic']} flagged ({out['periodic'][1]:.1f} s) | | | |"
    )
    return rows


def where_it_alternates(p: np.ndarray) -> tuple[int, int] | None:
    """The cell of the largest alternation the solver measures (``odd_even_amplitude``): its distance
    in cells to the leading (+x) edge of the contact along its row in x, and its offset in y from the
    centre row (None where nothing alternates)."""
    from scipy import ndimage

    interior = ndimage.binary_erosion(p > 0, iterations=EDGE_CELLS)
    amp = np.where(interior, np.maximum(_alternation(p), _alternation(p.T).T), 0.0)
    if not amp.max() > 0.0:
        return None
    i, j = np.unravel_index(int(np.argmax(amp)), amp.shape)
    along = np.flatnonzero(p[:, j] > 0)
    return int(along[-1] - i), int(j - p.shape[1] // 2)


def scan(name: str, cells: int, targets: list[float]) -> list[str]:
    """Single phases after the reversal at -pi/2 placed at fixed a_t in cells (time-parametric)."""
    Xi, Gamma = CASES[name]
    sc = scene(Xi, Gamma, cells, "timeparametric")
    mot = sc.motion
    n, dx = sc.grid.resolve(sc.a0)
    rows = []
    for target in targets:
        wt = float(np.arcsin(target * dx / mot.xi0 - 1.0))  # xi0 (1 + sin wt) = target dx
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ds = sr.solve(dataclasses.replace(sc, wt=(wt,)))
        p = ds["pressure"].values[0]
        at = where_it_alternates(p)
        where = "- | -" if at is None else f"{at[0]} | {at[1]:+d}"
        rows.append(
            f"| {name} | {cells} | {target:.1f} | {wt / np.pi:+.4f} | {ds['status'].values[0]} "
            f"| {odd_even_amplitude(p):.3f} | {where} |"
        )
    return rows


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", type=int, nargs="+", default=[32, 48, 64])
    ap.add_argument("--cases", nargs="+", default=list(CASES), choices=list(CASES))
    ap.add_argument("--after", type=int, default=6, help="phases after the reversal to tabulate")
    ap.add_argument("--scan-cells", type=int, nargs="+", default=[32, 40, 48, 64])
    ap.add_argument("--scan-at", type=float, nargs="+", default=[1.0, 1.2, 1.4, 1.6, 1.8, 2.0], help="a_t in cells")
    ap.add_argument("-o", default=str(HERE / "reversal_echo.md"), help="output file")
    args = ap.parse_args(argv)
    cmd = _provenance.command("reversal_echo.py", _provenance.options(vars(args)))
    t0 = time.perf_counter()
    rows = []
    for name in args.cases:
        for cells in args.cells:
            rows += run(name, cells, args.after)
            print(rows[-1], flush=True)
    scanned = [r for name in args.cases for cells in args.scan_cells for r in scan(name, cells, args.scan_at)]
    md = [
        "# The time-parametric field just after a reversal: the frozen shape's echo",
        "",
        _provenance.markdown(cmd).rstrip(),
        f"Run time {time.perf_counter() - t0:.0f} s (OMP_NUM_THREADS as set by the caller; the machine is"
        " shared, so the times are indicative). Einf/E0 = 11, nu = 0.5, Fn/(R^2 E0*) = 0.014, 64 phases,"
        " no error estimate. Xi3: Xi = 3, Gamma = 0.22; Gamma0.5: Xi = 5, Gamma = 0.5.",
        "",
        "a_t = xi0 (1 + sin wt) / dx: the distance back to the trail's turning point, in cells. TV excess:"
        " the total variation of p along x through the contact's centre over 2 max p, minus 1 (0 for one"
        " peak). spacing / a_t: the mean distance between the centre profile's interior maxima over a_t."
        " Each row: the same grid and phase for the time-parametric loop (tp) and the exact periodic method.",
        "",
        "| case | cells | wt/pi | a_t (cells) | tp status | tp odd-even | tp TV excess | tp spacing / a_t "
        "| periodic status | periodic odd-even | periodic TV excess | periodic spacing / a_t |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
        *rows,
        "",
        "## 2. Single phases at a fixed a_t in cells",
        "",
        "The phase after the reversal at -pi/2 where a_t is the given number of cells, on each grid (time-parametric"
        " loop, one phase). Where the solver's alternation measure is largest: its distance in cells to the"
        " leading (+x) edge of the contact along x on its row, and that row's offset in y from the centre row"
        f" (cells within {EDGE_CELLS} of the edge are left out of the measure).",
        "",
        "| case | cells | a_t (cells) | wt/pi | status | odd-even | cells to the leading edge | rows from the centre |",
        "|---|---|---|---|---|---|---|---|",
        *scanned,
        "",
    ]
    Path(args.o).write_text("\n".join(md))


if __name__ == "__main__":
    main()
