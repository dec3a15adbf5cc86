"""The contact area with its edges inside the cells (docs/theory.md §6.8, (T103)-(T104)) against the
cell count, on analytic contacts and between two lattices.

Run: python benchmarks/contact_area.py [--cells 16 24 32 48 64] [--pair-cells 32 48] [-o FILE]

1. Hertz, an elastic sphere (nu = 0.5, Fn/(R^2 E0*) = 0.014), one phase: the relative error of the
   Dataset's ``contact_area`` and of the cell count (``contact`` mask) against pi a^2.
2. Hertz line, an elastic cylinder (F'/(R E0*) = 0.0375): the width against 2b.
3. A thin bonded layer, nu = 0.3, h = a0/40, 128 cells across 2 a0: Johnson's Winkler limit,
   area 2 pi R delta with delta = sqrt(Fn / (pi k R)), k = E (1 - nu)/((1 + nu)(1 - 2 nu) h).
4. Two lattices: the paper's case (Einf/E0 = 11, Xi = 5, Gamma = 0.22, 64 phases), the periodic
   method (indenter-frame cells) against the lab march (lab cells) on the same grid: largest and
   mean relative difference of ``contact_area`` over the phases, and of the cell count of the
   reported ``contact`` masks (the march's mask is its lab contact taken to the indenter cells).

Writes benchmarks/contact_area.md headed by the command and the commit. Outside the test suite.
Run with OMP_NUM_THREADS=1; the machine may be shared: wall times are indicative.
"""

from __future__ import annotations

import argparse
import sys
import time
import tomllib
import warnings
from pathlib import Path

import _provenance
import numpy as np

import spectralrecip as sr
from spectralrecip.line_reference import hertz_line
from spectralrecip.reference import hertz

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from tests.conftest import ESTAR0, FN_PAPER, a0_paper  # noqa: E402
from tests.test_layer import _elastic  # noqa: E402
from tests.test_line import ESTAR0 as ESTAR_LINE  # noqa: E402
from tests.test_line import FN as FN_LINE  # noqa: E402
from tests.test_line import R as R_LINE  # noqa: E402
from tests.test_line import line_scene  # noqa: E402


def _count(ds) -> np.ndarray:  # noqa: ANN001
    """Per phase, the cell count of the reported contact mask (area, or a line's width)."""
    dx = float(ds.attrs["dx"])
    c = ds["contact"].values
    return c.reshape(c.shape[0], -1).sum(axis=1) * (dx if c.ndim == 2 else dx * dx)


def _fields(scene: sr.Scene, fields: list[str]) -> sr.Scene:
    d = tomllib.loads(scene.text)
    d["output"] = {"fields": fields, "track": False}
    d["solver"]["error_estimate"] = False
    return sr.scene_from_dict(d)


def sphere(cells: list[int], rows: list[str]) -> None:
    A = np.pi * hertz(FN_PAPER, 1.0, ESTAR0).a ** 2
    rows += [
        "## 1. Hertz, an elastic sphere",
        "",
        "| cells across 2a0 | contact_area / (pi a^2) - 1 | cell count / (pi a^2) - 1 |",
        "|---|---|---|",
    ]
    for n in cells:
        ds = sr.solve(_fields(_elastic(n), ["contact"]))
        rows.append(f"| {n} | {float(ds.contact_area[0]) / A - 1:+.2e} | {_count(ds)[0] / A - 1:+.2e} |")


def line(cells: list[int], rows: list[str]) -> None:
    b = hertz_line(FN_LINE, R_LINE, ESTAR_LINE, reference=R_LINE).b
    rows += [
        "",
        "## 2. Hertz line, an elastic cylinder",
        "",
        "| cells across 2b | contact_area / (2b) - 1 | cell count / (2b) - 1 |",
        "|---|---|---|",
    ]
    for n in cells:
        ds = sr.solve(_fields(line_scene(cells=n, wt=[0.0]), ["contact"]))
        rows.append(
            f"| {n} | {float(ds.contact_area[0]) / (2 * b) - 1:+.2e} | {_count(ds)[0] / (2 * b) - 1:+.2e} |"
        )


def winkler(rows: list[str]) -> None:
    nu, R, h = 0.3, 1.0, a0_paper() / 40
    k = (1 - nu) / ((1 + nu) * (1 - 2 * nu) * h)
    A = 2 * np.pi * R * np.sqrt(FN_PAPER / (np.pi * k * R))
    ds = sr.solve(_fields(_elastic(128, nu=nu, half_width=1.0, thickness=h, base="bonded"), ["contact"]))
    rows += [
        "",
        "## 3. A thin bonded layer (Winkler limit), h = a0/40, nu = 0.3, 128 cells across 2a0",
        "",
        "| contact_area / A_W - 1 | cell count / A_W - 1 |",
        "|---|---|",
        f"| {float(ds.contact_area[0]) / A - 1:+.2e} | {_count(ds)[0] / A - 1:+.2e} |",
    ]


def _paper(cells: int, method: str) -> sr.Scene:
    d = tomllib.loads(sr.load_scene().text)
    d["grid"]["cells"] = cells
    d["solver"].update(method=method, error_estimate=False)
    d["output"] = {"fields": ["contact"], "track": False}
    return sr.scene_from_dict(d)


def pair(cells: list[int], rows: list[str]) -> None:
    rows += [
        "",
        "## 4. Two lattices: the periodic method against the lab march, the paper's case, 64 phases",
        "",
        "Relative differences over the phases where both converged: largest (mean).",
        "",
        "| cells across 2a0 | phases compared | contact_area | cell count of the contact masks | periodic s | march s |",
        "|---|---|---|---|---|---|",
    ]
    for n in cells:
        out, wall = {}, {}
        for method in ("periodic", "march"):
            t0 = time.perf_counter()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                out[method] = sr.solve(_paper(n, method))
            wall[method] = time.perf_counter() - t0
        p, m = out["periodic"], out["march"]
        ok = (p.status.values == "converged") & (m.status.values == "converged")
        da = np.abs(p.contact_area.values[ok] / m.contact_area.values[ok] - 1)
        dc = np.abs(_count(p)[ok] / _count(m)[ok] - 1)
        rows.append(
            f"| {n} | {int(ok.sum())} | {da.max():.2%} ({da.mean():.2%}) | {dc.max():.2%} ({dc.mean():.2%}) "
            f"| {wall['periodic']:.1f} | {wall['march']:.1f} |"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cells", type=int, nargs="+", default=[16, 24, 32, 48, 64])
    ap.add_argument("--pair-cells", type=int, nargs="+", default=[32, 48])
    ap.add_argument("-o", "--out", type=Path, default=ROOT / "benchmarks" / "contact_area.md")
    args = ap.parse_args()
    t0 = time.perf_counter()
    rows = ["# The contact area with its edges inside the cells (docs/theory.md §6.8)", ""]
    sphere(args.cells, rows)
    line(args.cells, rows)
    winkler(rows)
    pair(args.pair_cells, rows)
    head = _provenance.markdown(_provenance.command("contact_area.py", _provenance.options(vars(args))))
    note = f"\nRun time {time.perf_counter() - t0:.0f} s; OMP_NUM_THREADS as set by the caller; the machine is shared.\n"
    args.out.write_text(head + note + "\n" + "\n".join(rows) + "\n")
    print(args.out.read_text())


if __name__ == "__main__":
    main()
