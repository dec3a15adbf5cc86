"""The error estimate of a line contact against independent judges (docs/theory.md §13.10).

Run: OMP_NUM_THREADS=1 python benchmarks/line_error.py [--cells 16 32] [--phases 32]

1. Elastic (Einf = E0), one phase: the estimate of the contact width and of the penetration against
   the Hertz line contact in closed form (the penetration for the reference length R, eq. (T64)).
2. The paper's material and motion on a line (``cases/line_cylinder.toml``: Einf/E0 = 11, Xi = 5,
   b/xi0 = 0.22), ``--phases`` uniform phases: the time-parametric loop and the exact periodic method
   on ``--cells`` cells with the estimate, against the exact march on twice the cells (another
   formulation: lab frame, hereditary state), so that |result - march| holds the grid error and the
   method's own. Per quantity: the share of phases where the total covers that, and the rms and max
   ratios of the total to it (as tests/test_total_error.py asks in 2D: >= 90%, <= 10x). Also the wall
   time of each run with the estimate against the same run without it.

Writes benchmarks/line_error.md headed by the command and the commit. Outside the test suite.
"""

from __future__ import annotations

import argparse
import os
import time
import tomllib
import warnings
from pathlib import Path

import _provenance
import numpy as np

import spectralrecip as sr
from spectralrecip import greens
from spectralrecip.line_reference import hertz_line

ROOT = Path(__file__).resolve().parents[1]
NAMES = ("mu", "penetration", "contact_area")


def scene(
    cells: float, phases: dict, method: str, estimate: bool, elastic: bool = False, base: str | None = None
) -> sr.Scene:
    """cases/line_cylinder.toml, or with ``base`` cases/line_layer.toml on that base."""
    d = tomllib.loads((ROOT / "cases" / ("line_cylinder.toml" if base is None else "line_layer.toml")).read_text())
    if base is not None:
        d["material"]["base"] = base
    if elastic:
        d["material"] = {"E0": 1.0, "Einf": 1.0, "nu": 0.5}
    d["grid"]["cells"] = cells
    d["phases"] = phases
    d["solver"] = {"error_estimate": estimate, "method": method}
    return sr.scene_from_dict(d)


def run(s: sr.Scene) -> tuple[float, object]:
    greens.clear_kernel_sets()
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # statuses are in the tables
        ds = sr.solve(s)
    return time.perf_counter() - t0, ds


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", type=int, nargs="+", default=[16, 32])
    ap.add_argument("--phases", type=int, default=32)
    ap.add_argument("--layer-cells", type=int, nargs="+", default=[16, 32])
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    cmd = _provenance.command(
        "line_error.py", _provenance.options({k: v for k, v in vars(args).items() if v})
    )
    rows = [
        "# The error estimate of a line contact",
        "",
        f"OMP_NUM_THREADS = {os.environ.get('OMP_NUM_THREADS', 'unset')}. The machine (2 cores) was shared "
        "with other sessions while this ran: the times are single cold runs, upper bounds of an idle "
        "machine's.",
        "",
        "## 1. Elastic: against the Hertz line contact (one phase, wt = 0)",
        "",
        "| cells across 2b | width error | its estimate | ratio | penetration error (L = R) | its estimate | "
        "ratio | method part |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for cells in args.cells:
        _, ds = run(scene(cells, {"wt": [0.0]}, "timeparametric", True, elastic=True))
        H = hertz_line(float(ds.attrs["Fn"]), 1.0, 1.0 / 0.75, float(ds.attrs["reference_length"]))
        ew, ed = abs(float(ds.contact_area[0]) - 2 * H.b), abs(float(ds.penetration[0]) - H.delta)
        sw, sd = float(ds.contact_area_error[0]), float(ds.penetration_error[0])
        rows.append(
            f"| {cells} | {ew:.3e} | {sw:.3e} | {sw / ew:.2f} | {ed:.3e} | {sd:.3e} | {sd / ed:.2f} | "
            f"{float(ds.mu_error_method[0]):g} |"
        )
        print(rows[-1], flush=True)
    rows += [
        "",
        f"## 2. The paper's material and motion on a line, {args.phases} phases: the total against the march "
        "on twice the cells",
        "",
        "| cells | method | quantity | true error max | estimate max (grid, method) | covered | rms ratio | "
        "max ratio | phases estimated | wall s with / without the estimate |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    phases = {"n": args.phases}
    for cells in args.cells:
        t_m, march = run(scene(2 * cells, phases, "march", False))
        for method in ("timeparametric", "periodic"):
            t_on, ds = run(scene(cells, phases, method, True))
            t_off, _ = run(scene(cells, phases, method, False))
            for name in NAMES:
                true = np.abs(ds[name].values - march[name].values)
                est = ds[f"{name}_error"].values
                ok = np.isfinite(est) & march.converged.values
                covered = float(np.mean(est[ok] >= true[ok]))
                rms = float(np.sqrt(np.mean(est[ok] ** 2) / np.mean(true[ok] ** 2)))
                peak = float(est[ok].max() / true[ok].max())
                grid = float(np.nanmax(ds[f"{name}_error_grid"].values))
                part = float(np.nanmax(ds[f"{name}_error_method"].values))
                rows.append(
                    f"| {cells} | {method} | {name} | {true[ok].max():.3e} | {est[ok].max():.3e} ({grid:.2e}, "
                    f"{part:.2e}) | {covered:.0%} | {rms:.2f} | {peak:.2f} | {ok.mean():.0%} | "
                    f"{t_on:.2f} / {t_off:.2f} |"
                )
                print(rows[-1], flush=True)
        rows.append(f"| {2 * cells} | march (the reference) | | | | | | | | {t_m:.1f} |")
    rows += [
        "",
        "The true error of the march itself is not removed: at twice the cells it is a fraction of the "
        "result's grid error (second order in the cells).",
        "",
        f"## 3. A line on a layer (cases/line_layer.toml, h = 0.2185 R), {args.phases} phases: the "
        "time-parametric total against the march on twice the cells",
        "",
        "| base | cells | quantity | covered | median ratio | max ratio | phases estimated (of them equal) |",
        "|---|---|---|---|---|---|---|",
    ]
    for base in ("bonded", "frictionless"):
        for cells in args.layer_cells:
            _, march = run(scene(2 * cells, phases, "march", False, base=base))
            _, ds = run(scene(cells, phases, "timeparametric", True, base=base))
            for name in NAMES:
                true = np.abs(ds[name].values - march[name].values)
                est = ds[f"{name}_error"].values
                ok = np.isfinite(est) & march.converged.values
                # a width can match the march's to the cell (true error 0): no ratio there, counted
                exact = ok & (true <= 1e-12 * np.abs(march[name].values).max())
                ratio = est[ok & ~exact] / true[ok & ~exact]
                rows.append(
                    f"| {base} | {cells} | {name} | {np.mean(est[ok] >= true[ok]):.0%} | {np.median(ratio):.2f} "
                    f"| {ratio.max():.3g} | {ok.mean():.0%} ({int(exact.sum())} equal to the march) |"
                )
                print(rows[-1], flush=True)
    rows += [""]
    (args.out or ROOT / "benchmarks").joinpath("line_error.md").write_text(
        _provenance.markdown(cmd) + "\n".join(rows)
    )


if __name__ == "__main__":
    main()
