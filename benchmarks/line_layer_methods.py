"""The exact methods for a line contact on a layer (docs/theory.md §13.9): what tests/test_line_layer_methods.py asserts.

Run: OMP_NUM_THREADS=1 python benchmarks/line_layer_methods.py [--cells 16 32 64] [--repeats 1]

1. The periodic method against the march (and the time-parametric loop, for scale) on
   ``cases/line_layer.toml`` (the paper's loop, Einf/E0 = 11, Xi = 5, Gamma = 0.22, on a coating
   h = b), both bases, and on the half-plane for comparison, 64 phases, each method on the same grid: the largest |mu - mu_march| over the
   phases relative to max|mu_march| and the largest relative difference of the penetration, the
   width of the contact in cells (smallest and largest over the phases) and the wall time.
2. The thick layer (h = 50, 200, 1000 b, bonded) against the half-plane by the same exact method,
   16 cells: mu, and the penetration against the half-plane's plus the rigid shift
   (2(1 - nu^2) Fn/(pi E0)) ln(L_eff/R), L_eff = h exp(d(0)), d(0) by adaptive quadrature.
3. Elastic, a thin layer (nu = 0.3, h = b/20, 256 cells across 2b) at wt = 0 and pi/2: the exact
   methods against Johnson's Winkler limit (T68) and against the time-parametric solution.
4. The mirror symmetry of the march's cycle (both halves marched) and of the periodic method's with
   every phase solved.

Writes benchmarks/line_layer_methods.md headed by the command and the commit. Outside the test suite.
The machine (2 cores) was shared with other sessions while this ran: the wall times are indicative.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
import warnings
from pathlib import Path

import _provenance
import numpy as np

import spectralrecip as sr
from spectralrecip import greens

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from tests.test_line_layer import FN, R, _b, line_scene  # noqa: E402
from tests.test_line_layer_methods import _thick_against_half_plane, _with, case, paper_line  # noqa: E402

METHODS = ("timeparametric", "periodic", "march")


def timed(s: sr.Scene) -> tuple[float, object]:
    greens.clear_kernel_sets()
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # validity and resolution warnings: the statuses are in the table
        ds = sr.solve(s)
    return time.perf_counter() - t0, ds


def iterations(ds) -> str:  # noqa: ANN001
    """The method's own count: sweeps of the periodic method, cycles and steps of the march."""
    method = ds.attrs["solver_method"]
    if method == "periodic":
        return f"{ds.attrs['sweeps']} sweeps"
    if method == "march":
        return f"{ds.attrs['cycles']} cycles x {ds.attrs['steps_per_cycle']} steps"
    return f"{ds.attrs['phases_solved']} phases solved"


def against_march(rows: list[str], cells_list: list[int], repeats: int) -> dict:
    """Section 1; returns the datasets by (solid, cells, method)."""
    rows += [
        "## 1. The periodic method against the march on a layer h = b",
        "",
        "`cases/line_layer.toml` (Einf/E0 = 11, Xi = 5, Gamma = 0.22, h = b = 0.2185 R) with `base` as "
        "given, and for comparison the same loop on the half-plane (`half-plane`: no thickness, the "
        "penetration from the reference depth R), 64 phases, no error estimate; each method on the same "
        "grid, the march the reference. "
        "max abs(dmu) is max over the phases of |mu - mu_march| / max|mu_march|; max abs(d delta) the largest "
        "relative difference of the penetration from the march's (absolute on a layer); the same two "
        "differences in absolute terms next to them. `contact cells`: the contact's "
        "width / dx, smallest and largest over the phases. `march vs finest`: the march against the march on "
        f"the finest grid ({max(cells_list)} cells), the same two relative differences (its own grid change). "
        f"Best of {repeats} run(s) each (kernel sets cleared).",
        "",
        "| solid | cells across 2b | method | wall s | / march | iterations | max abs(dmu) / max abs(mu) "
        "| max abs(dmu) | max abs(d delta) / delta | max abs(d delta) / R | contact cells | max abs(mu) "
        "| march vs finest: mu, delta | all converged |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    out: dict = {}
    for base in ("half-plane", "bonded", "frictionless"):
        for cells in cells_list:
            best: dict[str, tuple[float, object]] = {}
            for _ in range(repeats):
                for method in METHODS:
                    s = paper_line(cells, method) if base == "half-plane" else case(cells, method, base)
                    t, ds = timed(s)
                    if method not in best or t < best[method][0]:
                        best[method] = (t, ds)
            t_ref, ref = best["march"]
            scale = float(np.abs(ref.mu).max())
            out.update({(base, cells, m): ds for m, (_, ds) in best.items()})
            for method in METHODS:
                t, ds = best[method]
                dmu = float(np.abs(ds.mu - ref.mu).max())
                dpen = float(np.abs(ds.penetration / ref.penetration - 1.0).max())
                dpen_abs = float(np.abs(ds.penetration - ref.penetration).max()) / R
                dx = float(ds.x[1] - ds.x[0])
                width = ds.contact_area.values / dx
                rows.append(
                    f"| {base} | {cells} | {method} | {t:.2f} | {t / t_ref:.1%} | {iterations(ds)} | "
                    f"{dmu / scale:.2%} | {dmu:.1e} | {dpen:.3%} | {dpen_abs:.1e} | "
                    f"{width.min():.1f} .. {width.max():.1f} | {float(np.abs(ds.mu).max()):.4f} | "
                    f"{{finest}} | {bool(ds.converged.all())} |"
                )
    # the march against the finest grid's march (same 64 phases): its own change with the grid
    for i, row in enumerate(rows):
        if "{finest}" not in row:
            continue
        base, cells, method = (c.strip() for c in row.split("|")[1:4])
        text = ""
        if method == "march":
            ds, fine = out[base, int(cells), "march"], out[base, max(cells_list), "march"]
            scale = float(np.abs(fine.mu).max())
            text = (
                f"{float(np.abs(ds.mu - fine.mu).max()) / scale:.2%}, "
                f"{float(np.abs(ds.penetration / fine.penetration - 1.0).max()):.3%}"
            )
        rows[i] = row.replace("{finest}", text)
        print(rows[i], flush=True)
    rows.append("")
    return out


def thick(rows: list[str]) -> None:
    rows += [
        "## 2. A thick layer against the half-plane, by the same exact method",
        "",
        "The paper's loop as in §1 without the layer (the half-plane, reference length R) and on bonded "
        "layers h = 50, 200, 1000 b, 16 cells, 64 phases. max abs(dmu) relative to the half-plane's max|mu|; "
        "the penetration against the half-plane's plus the rigid shift (2(1 - nu^2) Fn/(pi E0)) ln(L_eff/R), "
        "L_eff = h exp(d(0)) (docs/theory.md §13.6, §13.9). Tests: 2e-3 (mu) and 1e-3 (penetration) from 200 b on.",
        "",
        "| method | h/b | max abs(dmu) / max abs(mu) | max abs(d delta) / delta, shifted | all converged |",
        "|---|---|---|---|---|",
    ]
    for method in ("march", "periodic"):
        _, hp = timed(paper_line(16, method))
        for ratio in (50.0, 200.0, 1000.0):
            h = ratio * _b()
            _, ly = timed(paper_line(16, method, thickness=h))
            mu, pen = _thick_against_half_plane(ly, hp, h)
            rows.append(f"| {method} | {ratio:g} | {mu:.2e} | {pen:.2e} | {bool(ly.converged.all())} |")
            print(rows[-1], flush=True)
    rows.append("")


def winkler(rows: list[str]) -> None:
    nu, h = 0.3, 0.05 * _b()
    rows += [
        "## 3. Elastic, a thin layer: Johnson's Winkler limit and the time-parametric solution",
        "",
        "nu = 0.3, h = b/20, 256 cells across 2b (Hertz's half-plane half-width), domain half-width b, "
        "phases wt = 0 (x_c on a lab cell) and pi/2 (x_c between lab cells; the march with 4 steps per "
        "cycle). Relative deviations of the penetration and p0 from the Winkler foundation "
        "p = k (delta - x^2/2R) (eq. (T68); first order in h/a, the test's bound 2e-3) and from the "
        "time-parametric loop on the same cells.",
        "",
        "| base | method | wt | penetration vs Winkler | p0 vs Winkler | penetration vs time-parametric "
        "| p0 vs time-parametric |",
        "|---|---|---|---|---|---|---|",
    ]
    for base in ("bonded", "frictionless"):
        k = (1 - nu) / ((1 + nu) * (1 - 2 * nu) * h) if base == "bonded" else 1.0 / ((1 - nu**2) * h)
        a = (3.0 * FN * R / (2.0 * k)) ** (1.0 / 3.0)
        delta = a * a / (2.0 * R)
        scene = line_scene(nu=nu, cells=256, half_width=1.0, thickness=h, base=base, wt=(0.0, 0.5 * np.pi))
        _, tp = timed(scene)
        for method, s in (
            ("march", _with(scene, method="march", steps_per_cycle=4)),
            ("periodic", _with(scene, method="periodic")),
        ):
            _, ds = timed(s)
            for i, name in enumerate(("0", "pi/2")):
                pen, p0 = float(ds.penetration[i]), float(ds.pressure[i].max())
                rows.append(
                    f"| {base} | {method} | {name} | {pen / delta - 1:+.2e} | {p0 / (k * delta) - 1:+.2e} | "
                    f"{pen / float(tp.penetration[i]) - 1:+.1e} | {p0 / float(tp.pressure[i].max()) - 1:+.1e} |"
                )
                print(rows[-1], flush=True)
    rows.append("")


def mirror(rows: list[str], runs: dict, cells: int) -> None:
    rows += [
        "## 4. Mirror symmetry of the cycle",
        "",
        f"The march of §1 at {cells} cells (both halves marched) and the periodic method at 16 cells with every "
        "phase solved (`mirror = false`), cases/line_layer.toml: max|p(wt + pi, x) - p(wt, -x)| / max p, "
        "max|mu(wt + pi) + mu(wt)| / max|mu|, max|delta(wt + pi) - delta(wt)| / max delta, and the tests' "
        "bounds: the march's 4 (b/R) cycle_change in mu (here / max|mu|) and 4 cycle_change in delta, the "
        "pressure 1e-3; the periodic method's sweep_change for all three.",
        "",
        "| base | method | pressure | mu | penetration | bound mu | bound delta | all converged |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for base in ("bonded", "frictionless"):
        _, pe = timed(case(16, "periodic", base, mirror=False))
        for method, ds in (("march", runs[base, cells, "march"]), ("periodic, mirror = false", pe)):
            k = ds.sizes["wt"] // 2
            p, mu, d = ds.pressure.values, ds.mu.values, ds.penetration.values
            scale = float(np.abs(mu).max())
            if method == "march":
                change = float(ds.attrs["cycle_change"])
                b_mu, b_d = 4.0 * (ds.attrs["a0"] / R) * change / scale, 4.0 * change
            else:
                b_mu = b_d = float(ds.attrs["sweep_change"])
            rows.append(
                f"| {base} | {method} | {np.abs(p[k:] - p[:k, ::-1]).max() / p.max():.1e} | "
                f"{np.abs(mu[k:] + mu[:k]).max() / scale:.1e} | {np.abs(d[k:] - d[:k]).max() / d.max():.1e} | "
                f"{b_mu:.1e} | {b_d:.1e} | {bool(ds.converged.all())} |"
            )
            print(rows[-1], flush=True)
    rows.append("")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", type=int, nargs="+", default=[16, 32, 64])
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    cmd = _provenance.command(
        "line_layer_methods.py", _provenance.options({k: v for k, v in vars(args).items() if v})
    )
    out_dir = args.out or ROOT / "benchmarks"
    rows = [
        "# The exact methods for a line contact on a layer: periodic against march, thick and thin limits",
        "",
        f"OMP_NUM_THREADS = {os.environ.get('OMP_NUM_THREADS', 'unset')}. The machine (2 cores) was shared "
        "with other sessions while this ran: the times are upper bounds of an idle machine's, the ratios "
        "the more stable numbers.",
        "",
    ]
    runs = against_march(rows, args.cells, args.repeats)
    thick(rows)
    winkler(rows)
    mirror(rows, runs, 32 if 32 in args.cells else max(args.cells))
    (out_dir / "line_layer_methods.md").write_text(_provenance.markdown(cmd) + "\n".join(rows))


if __name__ == "__main__":
    main()
