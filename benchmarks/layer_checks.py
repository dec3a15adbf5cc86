"""The checks of a layer on a rigid base (docs/theory.md §1.6), as tables: what tests/test_layer.py asserts.

Run: python benchmarks/layer_checks.py [--out DIR]

1. h -> infinity: an elastic sphere (the paper's load, nu = 0.5, 32 cells across 2 a0) on bonded layers
   h/a0 = 5, 10, 50, 1000 against the half-space: p0, area, penetration, and the penetration after the
   first-order rigid shift Fn D(0)/E0 (D(0) from scipy's quadrature of int (chi - 1) dt); the paper's
   viscoelastic loop (32 cells, 16 phases) at h = 50 a0: mu, area, p0 and penetration.
2. Johnson's thin-layer (Winkler) limit, nu = 0.3, bonded and frictionless, 128 cells across 2 a0:
   deviation of penetration, p0 and area from k = E(1-nu)/((1+nu)(1-2nu)h), resp. E/((1-nu^2)h).
3. ContactMechanics' PeriodicFFTElasticHalfSpace(thickness = a0), nu = 0.3, period 16 a0, against a
   bonded layer h = a0 (32 and 64 cells across 2 a0): area, p0, penetration.
4. Coatings h = a0 and 0.1 a0 (bonded, nu = 0.5) under the paper's loop, 16 phases, 16 and 32 cells:
   time-parametric and periodic mu against the exact march, beside the same for the half-space; wall times.

Writes benchmarks/layer_checks.md headed by the command and the commit. Outside the test suite.
"""

from __future__ import annotations

import argparse
import time
import tomllib
import warnings
from pathlib import Path

import _provenance
import numpy as np
from scipy.integrate import quad

import spectralrecip as sr
from spectralrecip import greens
from spectralrecip.layer import chi_minus_one

ROOT = Path(__file__).resolve().parents[1]
FN = 0.014 / (1 - 0.25)  # Fn / (R^2 E0*) = 0.014, nu = 0.5, E0 = R = 1


def elastic(cells: int, nu: float = 0.5, half_width: float = 1.5, **layer) -> sr.Scene:
    return sr.load_scene(
        {
            "material": {"E0": 1.0, "Einf": 1.0, "nu": nu, **layer},
            "indenter": {"shape": "sphere", "R": 1.0},
            "motion": {"kind": "reciprocating", "xi0": 1.0, "omega": 1.0},
            "load": {"Fn": FN},
            "phases": {"wt": [0.0]},
            "grid": {"cells": cells, "half_width": half_width},
            "output": {"fields": ["pressure"], "track": False},
            "solver": {"tolerance": 1e-12, "error_estimate": False},
        }
    )


def loop(cells: int, phases: int, method: str = "timeparametric", **layer) -> sr.Scene:
    d = tomllib.loads(sr.load_scene().text)
    d["material"].update(layer)
    d["grid"]["cells"] = cells
    d["phases"] = {"n": phases}
    d["solver"] = {"method": method, "error_estimate": False}
    d["output"] = {"fields": ["pressure"] if method == "timeparametric" else [], "track": False}
    return sr.scene_from_dict(d)


def solve(scene: sr.Scene) -> tuple:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t0 = time.perf_counter()
        ds = sr.solve(scene)
    return ds, time.perf_counter() - t0


def shift(Fn: float, nu: float, h: float) -> float:
    d0 = quad(lambda t: float(chi_minus_one(t, nu, "bonded")), 0, np.inf)[0]
    return Fn * (1 - nu**2) / (np.pi * h) * d0


def thick(rows: list[str]) -> None:
    a0 = sr.load_scene().a0
    hs, _ = solve(elastic(32))
    p_hs, A_hs, d_hs = float(hs.pressure.max()), float(hs.contact_area[0]), float(hs.penetration[0])
    rows += [
        "## 1. h -> infinity: the half-space",
        "",
        "Elastic sphere, the paper's load, nu = 0.5, bonded layer, 32 cells across 2 a0; relative differences "
        "from the half-space. `shifted`: against the half-space penetration plus Fn D(0)/E0, the first-order "
        "rigid shift of a thick layer (the pressure is unchanged by it).",
        "",
        "| h/a0 | p0 | area | penetration | penetration, shifted |",
        "|---|---|---|---|---|",
    ]
    for r in (5, 10, 50, 1000):
        h = r * a0
        ly, _ = solve(elastic(32, thickness=h))
        pen = float(ly.penetration[0])
        rows.append(
            f"| {r} | {float(ly.pressure.max()) / p_hs - 1:+.2e} | {float(ly.contact_area[0]) / A_hs - 1:+.2e} | "
            f"{pen / d_hs - 1:+.2e} | {pen / (d_hs + shift(FN, 0.5, h)) - 1:+.2e} |"
        )
        print(rows[-1], flush=True)
    h = 50 * a0
    a, _ = solve(loop(32, 16))
    b, _ = solve(loop(32, 16, thickness=h))
    peak = ("x", "y")
    rows += [
        "",
        "The paper's viscoelastic loop (32 cells, 16 phases) at h = 50 a0, largest difference over the phases:",
        "",
        "| max abs(dmu)/max abs(mu) | area | p0 | penetration | penetration, shifted |",
        "|---|---|---|---|---|",
        f"| {float(np.max(np.abs(b.mu - a.mu))) / float(np.abs(a.mu).max()):.2e} | "
        f"{float(np.max(np.abs(b.contact_area / a.contact_area - 1))):.2e} | "
        f"{float(np.max(np.abs(b.pressure.max(peak) / a.pressure.max(peak) - 1))):.2e} | "
        f"{float(np.max(np.abs(b.penetration / a.penetration - 1))):.2e} | "
        f"{float(np.max(np.abs(b.penetration / (a.penetration + shift(FN, 0.5, h)) - 1))):.2e} |",
        "",
    ]
    print(rows[-2], flush=True)


def winkler(rows: list[str]) -> None:
    a0 = sr.load_scene().a0
    nu, R = 0.3, 1.0
    rows += [
        "## 2. Thin compressible layer: Johnson's Winkler limit",
        "",
        "nu = 0.3, 128 cells across 2 a0 (Hertz's), half-width a0; relative deviation from the Winkler "
        "foundation p = k u: delta = sqrt(Fn/(pi k R)), area 2 pi R delta, p0 = k delta.",
        "",
        "| base | h/a0 | penetration | p0 | area | wall s |",
        "|---|---|---|---|---|---|",
    ]
    for base in ("bonded", "frictionless"):
        for r in (0.2, 0.1, 0.05, 0.025):
            h = r * a0
            k = (1 - nu) / ((1 + nu) * (1 - 2 * nu) * h) if base == "bonded" else 1 / ((1 - nu**2) * h)
            delta = np.sqrt(FN / (np.pi * k * R))
            ds, wall = solve(elastic(128, nu=nu, half_width=1.0, thickness=h, base=base))
            rows.append(
                f"| {base} | {r} | {float(ds.penetration[0]) / delta - 1:+.2e} | "
                f"{float(ds.pressure.max()) / (k * delta) - 1:+.2e} | "
                f"{float(ds.contact_area[0]) / (2 * np.pi * R * delta) - 1:+.2e} | {wall:.2f} |"
            )
            print(rows[-1], flush=True)
    rows.append("")


def contactmechanics(rows: list[str]) -> None:
    rows += ["## 3. ContactMechanics' periodic layered half-space", ""]
    try:
        from ContactMechanics import PeriodicFFTElasticHalfSpace
        from ContactMechanics.Systems import NonSmoothContactSystem
        from SurfaceTopography import Topography
    except ImportError:
        rows += ["ContactMechanics is not installed (`pip install contactmechanics`): not run.", ""]
        return
    nu, R = 0.3, 1.0
    a0 = sr.load_scene().a0
    rows += [
        "Elastic sphere on a bonded layer h = a0, nu = 0.3. ContactMechanics: "
        "`PeriodicFFTElasticHalfSpace(thickness=a0, poisson=0.3)` (Carbone and Mangialardi's layer, bonded), "
        "period 16 a0, the same cell size, `minimize_proxy`; its area is the count of pixels under pressure, "
        "and ours is the count of our cells with p > 0 (like for like: `contact_area` locates the edges "
        "inside the cells, docs/theory.md §6.8).",
        "",
        "| cells across 2 a0 | area: ours | ContactMechanics | rel. | p0: ours | ContactMechanics | rel. | "
        "penetration rel. |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for cells in (32, 64):
        ours, _ = solve(elastic(cells, nu=nu, thickness=a0))
        dx = 2 * a0 / cells
        n = 8 * cells
        L = n * dx
        x = (np.arange(n) - n // 2) * dx
        sub = PeriodicFFTElasticHalfSpace((n, n), 1.0, physical_sizes=(L, L), thickness=a0, poisson=nu)
        system = NonSmoothContactSystem(
            sub, Topography(-(x[:, None] ** 2 + x[None, :] ** 2) / (2 * R), physical_sizes=(L, L))
        )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = system.minimize_proxy(
                external_force=FN, pentol=1e-12 * a0**2 / R, forcetol=1e-12, maxiter=100000
            )
        p = np.abs(np.asarray(res.jac)) / dx**2
        A_cm, p_cm = float((p > 0).sum() * dx * dx), float(p.max())
        # like for like: the count of our cells (their own size) with p > 0; contact_area locates the
        # edges inside the cells
        A = float((ours.pressure.values[0] > 0).sum()) * float(ours.attrs["dx"]) ** 2
        p0, pen = float(ours.pressure.max()), float(ours.penetration[0])
        rows.append(
            f"| {cells} | {A:.6g} | {A_cm:.6g} | {A / A_cm - 1:+.2e} | {p0:.6g} | {p_cm:.6g} | "
            f"{p0 / p_cm - 1:+.2e} | {pen / float(res.offset) - 1:+.2e} |"
        )
        print(rows[-1], flush=True)
    rows.append("")


def methods(rows: list[str]) -> None:
    a0 = sr.load_scene().a0
    rows += [
        "## 4. Three methods on a coating",
        "",
        "The paper's loop, 16 phases (mirrored), the half-space, bonded layers h = a0 and h = 0.1 a0 (0.8 and "
        "1.6 cells at 16 and 32 cells: the trail's sub-lattice refined, attr `subcells`); max abs(dmu)/max abs(mu) "
        "of the time-parametric and the periodic loop against the exact march; cold wall times (kernels "
        "rebuilt), shared 2-core machine.",
        "",
        "| solid | cells | subcells | time-parametric | periodic | march max abs(mu) | "
        "wall s: time-parametric, periodic, march |",
        "|---|---|---|---|---|---|---|",
    ]
    cases = (
        ("half-space", 16, {}),
        ("layer h = a0, bonded", 16, {"thickness": a0}),
        ("layer h = 0.1 a0, bonded", 16, {"thickness": 0.1 * a0}),
        ("layer h = 0.1 a0, bonded", 32, {"thickness": 0.1 * a0}),
    )
    for name, cells, layer in cases:
        out = {}
        for method in ("timeparametric", "periodic", "march"):
            greens.clear_kernel_sets()
            out[method] = solve(loop(cells, 16, method, **layer))
        m = out["march"][0].mu
        scale = float(np.abs(m).max())
        e = {k: float(np.max(np.abs(out[k][0].mu - m))) / scale for k in ("timeparametric", "periodic")}
        rows.append(
            f"| {name} | {cells} | {out['timeparametric'][0].attrs['subcells']} | {e['timeparametric']:.3f} | "
            f"{e['periodic']:.3f} | {scale:.4f} | "
            + ", ".join(f"{out[k][1]:.1f}" for k in ("timeparametric", "periodic", "march"))
            + " |"
        )
        print(rows[-1], flush=True)
    rows.append("")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    cmd = _provenance.command(
        "layer_checks.py", _provenance.options({k: v for k, v in vars(args).items() if v})
    )
    out_dir = args.out or ROOT / "benchmarks"
    rows = ["# A layer on a rigid base: the checks", ""]
    for part in (thick, winkler, contactmechanics, methods):
        part(rows)
    (out_dir / "layer_checks.md").write_text(_provenance.markdown(cmd) + "\n".join(rows))


if __name__ == "__main__":
    main()
