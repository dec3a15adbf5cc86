"""The checks of the periodic domain ([grid] periodic = true, docs/theory.md §14), as tables: what
tests/test_rough.py asserts, with the measured numbers.

Run: python benchmarks/rough_checks.py [--out DIR]

1. Elastic rough surfaces (H = 0.8, rms slope 0.1, rolloff L/2, 64 x 64) against ContactMechanics'
   PeriodicFFTElasticHalfSpace and its constrained conjugate gradients, same surface and load:
   real contact area, mean gap, peak pressure.
2. Westergaard's sinusoid h = Delta (1 - cos 2 pi x / lam), uniform in y: full contact (pbar = 1.5 p*)
   against p = pbar + p* cos; partial contact (pbar/p* = 0.2, 0.6) against pbar = p* sin^2(pi a/lam)
   and Westergaard's pressure, at 128, 256, 512 cells per wavelength.
3. The memory: a sinusoid in full contact while reciprocating (Einf/E0 = 11, Xi = 5) against the
   hereditary integral by quadrature; the mid-stroke reciprocating solution at Xi = 0.02 against steady
   sliding at v = xi0 omega.
4. Invariances on a viscoelastic loop (32 x 32, 8 phases): a shift by whole cells, a mirror of surface
   and motion.
5. The exact march on the lattice: the full-contact sinusoid against the exact periodic state from the
   relaxation integral, 32 to 256 steps per cycle; cases/rough_periodic.toml by both methods.
6. A layer on the periodic domain: elastic rough surfaces on a bonded layer (nu = 0.3) against
   ContactMechanics' PeriodicFFTElasticHalfSpace(thickness=h) (bonded only), and the full-contact
   sinusoid on bonded and frictionless layers by both methods against the references of 3 and 5 with
   the layer's factor chi(qh).

Writes benchmarks/rough_checks.md headed by the command and the commit. Outside the test suite.
"""

from __future__ import annotations

import argparse
import os
import time
import warnings
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import _provenance  # noqa: E402
import numpy as np  # noqa: E402

import spectralrecip as sr  # noqa: E402
from spectralrecip.material import Material  # noqa: E402
from spectralrecip.motion import motion_from_dict  # noqa: E402
from spectralrecip.reference import hereditary_compliance  # noqa: E402
from spectralrecip.rough import PeriodicMap, RoughSurface  # noqa: E402
from spectralrecip.scene import Grid, Scene, Solver  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
NU, E0 = 0.5, 1.0
ESTAR = E0 / (1 - NU**2)


def scene(surface, Fn, Einf=E0, tau=5.0, xi0=2.0, wt=(0.0,), v=None) -> Scene:
    mat = {"E0": E0, "Einf": Einf, "nu": NU} if Einf == E0 else {"E0": E0, "Einf": Einf, "tau": tau, "nu": NU}
    mot = (
        {"kind": "sliding", "v": v} if v is not None else {"kind": "reciprocating", "xi0": xi0, "omega": 1.0}
    )
    return Scene(
        material=Material.from_dict(mat),
        indenter=surface,
        motion=motion_from_dict(mot),
        Fn=Fn,
        wt=(0.0,) if v is not None else tuple(wt),
        grid=Grid(periodic=True),
        solver=Solver(tolerance=1e-10, error_estimate=False),
    )


def westergaard(n: int, ny: int, delta: float = 0.01) -> tuple[np.ndarray, PeriodicMap]:
    x = (np.arange(n) - (n - 1) // 2) / n
    return x, PeriodicMap(delta * (1 - np.cos(2 * np.pi * x))[:, None] * np.ones(ny), 1.0 / n)


def contactmechanics() -> list[str]:
    from ContactMechanics import PeriodicFFTElasticHalfSpace
    from ContactMechanics.Optimization import constrained_conjugate_gradients
    from SurfaceTopography import Topography

    rows = [
        "## 1. Elastic rough surfaces against ContactMechanics (periodic, constrained CG)",
        "",
        "H = 0.8, rms slope 0.1, rolloff L/2, short cutoff 4 dx, 64 x 64, nu = 0.5; relative differences "
        "(spectralrecip / ContactMechanics - 1). Tolerance of the test: 1% in area and mean gap.",
        "",
        "| seed | Fn / (E0 L^2) | area fraction | d area | d mean gap | d max p | spectralrecip s | CM s |",
        "|---|---|---|---|---|---|---|---|",
    ]
    L, n = 1.0, 64
    for seed, Fn in ((3, 0.02), (7, 0.005), (11, 0.05)):
        surf = RoughSurface(L, n, 0.8, rms_slope=0.1, rolloff=0.5, seed=seed)
        t = time.perf_counter()
        ds = sr.solve(scene(surf, Fn))
        t_sr = time.perf_counter() - t
        h = surf.heights
        gap = h - float(ds.penetration[0]) + ds.displacement.values[0]
        t = time.perf_counter()
        res = constrained_conjugate_gradients(
            PeriodicFFTElasticHalfSpace((n, n), ESTAR, physical_sizes=(L, L)),
            Topography(-h, physical_sizes=(L, L)),
            external_force=Fn,
            pentol=1e-10 * surf.rms_height(),
            forcetol=1e-10,
            maxiter=100000,
        )
        t_cm = time.perf_counter() - t
        f = np.asarray(res.jac)
        cm_gap = np.asarray(res.x) + h - res.offset
        area = float(ds.area_fraction[0])
        rows.append(
            f"| {seed} | {Fn:g} | {area:.4f} | {area / np.mean(f > 0) - 1:+.1e} | "
            f"{gap.mean() / cm_gap.mean() - 1:+.1e} | {float(ds.pressure.max()) / (f.max() * n * n) - 1:+.1e} | "
            f"{t_sr:.2f} | {t_cm:.2f} |"
        )
    return rows


def westergaard_rows() -> list[str]:
    pstar = np.pi * ESTAR * 0.01
    rows = [
        "",
        "## 2. Westergaard's sinusoid (elastic, analytic)",
        "",
        "h = Delta (1 - cos 2 pi x / lam), uniform in y (2 or 4 cells), p* = pi E* Delta / lam. Full contact "
        "at pbar = 1.5 p*: max |p - (pbar + p* cos)| / p*. Partial contact: the contact width (cells) against 2a "
        "from pbar = p* sin^2(pi a / lam), the peak pressure against 2 pbar / sin(pi a / lam), and max |p - "
        "p_Westergaard| / max p. Tests: full contact to 1e-8 p* (64 cells); partial (512 cells) width within 1 "
        "cell, peak to 1e-4, profile to 1%.",
        "",
    ]
    x, surf = westergaard(64, 4)
    ds = sr.solve(scene(surf, 1.5 * pstar * 4 / 64))
    err = np.abs(ds.pressure.values[0] - (1.5 * pstar + pstar * np.cos(2 * np.pi * x))[:, None]).max() / pstar
    rows += [f"Full contact, 64 cells: max error {err:.1e} p* ({ds.status.values[0]}).", ""]
    rows += [
        "| pbar / p* | cells | width - 2a (cells) | d peak | max abs(p - exact) / max p | status |",
        "|---|---|---|---|---|---|",
    ]
    for ratio in (0.2, 0.6):
        a = np.arcsin(np.sqrt(ratio)) / np.pi
        for n in (128, 256, 512):
            x, surf = westergaard(n, 2)
            ds = sr.solve(scene(surf, ratio * pstar * 2 / n))
            p = ds.pressure.values[0][:, 0]
            s2 = np.sin(np.pi * a) ** 2
            inside = np.abs(x) < a
            exact = np.zeros(n)
            exact[inside] = (
                2
                * ratio
                * pstar
                * np.cos(np.pi * x[inside])
                * np.sqrt(s2 - np.sin(np.pi * x[inside]) ** 2)
                / s2
            )
            width = float(ds.area_fraction[0]) * n - 2 * a * n
            rows.append(
                f"| {ratio} | {n} | {width:+.2f} | {p.max() / exact.max() - 1:+.1e} | "
                f"{np.abs(p - exact).max() / exact.max():.1e} | {ds.status.values[0]} |"
            )
    return rows


def memory_rows() -> list[str]:
    rows = ["", "## 3. The memory: hereditary integral and steady sliding", ""]
    n, Einf, tau, xi0 = 32, 11.0, 5.0, 0.37
    x, surf = westergaard(n, 2)
    wt = (-0.4 * np.pi, 0.0, 0.3 * np.pi)
    pbar = 20 * np.pi * Einf / (1 - NU**2) * 0.01
    ds = sr.solve(scene(surf, pbar * 2 / n, Einf=Einf, tau=tau, xi0=xi0, wt=wt))
    q = 2 * np.pi
    rows += [
        "A sinusoid (Delta = 0.01 lam, 32 cells) in full contact (pbar = 20 p* of Einf), reciprocating, "
        "Einf/E0 = 11, Xi = 5, xi0 = 0.37 lam: the pressure against pbar + Delta Re[e^{iqx} / G(q, wt)] with G "
        "from the hereditary integral by quadrature (reference.hereditary_compliance), and Ft. Test: 1e-7 pbar.",
        "",
        "| wt/pi | max abs(dp) / pbar | Ft relative difference | status |",
        "|---|---|---|---|",
    ]
    for k, w in enumerate(wt):
        g = hereditary_compliance(np.array([q * xi0]), w, Einf, [1 - 1 / Einf], [tau])[0]
        exact = pbar + 0.01 * np.real(np.exp(1j * q * x) / (2 * (1 - NU**2) / q * g))
        ft = np.sum(exact * (-0.01 * q * np.sin(q * x))) / n * 2 / n
        dp = np.abs(ds.pressure.values[k][:, 0] - exact).max() / pbar
        rows.append(
            f"| {w / np.pi:+.2f} | {dp:.1e} | {float(ds.Ft[k]) / ft - 1:+.1e} | {ds.status.values[k]} |"
        )
    surf = RoughSurface(1.0, 32, 0.7, rms_slope=0.1, seed=2)
    rows += [
        "",
        "Rough surface (H = 0.7, rms slope 0.1, 32 x 32), Einf/E0 = 11, Fn = 0.02 E0 L^2: the reciprocating "
        "solution at mid-stroke (wt = 0) with a short memory and a long stroke (Gamma -> 0) against steady sliding "
        "at v = xi0 omega (Pi = v tau / L = 0.5). Test (Xi = 0.02): mu and area to 1e-4.",
        "",
        "| Xi | xi0 / L | mu reciprocating | mu sliding | d mu | d area |",
        "|---|---|---|---|---|---|",
    ]
    for Xi in (0.2, 0.05, 0.02):
        v = 0.5 / Xi
        rec = sr.solve(scene(surf, 0.02, Einf=11.0, tau=Xi, xi0=v))
        sl = sr.solve(scene(surf, 0.02, Einf=11.0, tau=Xi, v=v))
        mr, ms = float(rec.mu[0]), float(sl.mu[0])
        da = float(rec.area_fraction[0]) / float(sl.area_fraction[0]) - 1
        rows.append(f"| {Xi} | {v:g} | {mr:.5f} | {ms:.5f} | {mr / ms - 1:+.1e} | {da:+.1e} |")
    return rows


def invariance_rows() -> list[str]:
    surf = RoughSurface(1.0, 32, 0.8, rms_slope=0.1, seed=5)
    wt = -0.5 * np.pi + 2 * np.pi * np.arange(8) / 8

    def run(s, w):  # noqa: ANN001, ANN202
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return sr.solve(scene(s, 0.02, Einf=11.0, tau=5.0, xi0=2.0, wt=tuple(w)))

    a = run(surf, wt)
    b = run(PeriodicMap(np.roll(surf.heights, (5, -3), axis=(0, 1)), surf.spacing), wt)
    n, ic = 32, 15
    m = (2 * ic - np.arange(n)) % n
    c = run(PeriodicMap(surf.heights[m], surf.spacing), wt + np.pi)
    ok = a.status.values == "converged"
    scale = float(a.pressure.max())
    shift = np.abs(np.roll(a.pressure.values[ok], (5, -3), axis=(1, 2)) - b.pressure.values[ok]).max() / scale
    mirror = np.abs(c.pressure.values[ok] - a.pressure.values[ok][:, m]).max() / scale
    mu = np.abs(a.mu.values[ok]).max()
    return [
        "",
        "## 4. Invariances (viscoelastic loop, Einf/E0 = 11, Xi = 5, xi0 = 2 L, 32 x 32, 8 phases)",
        "",
        f"Converged phases: {int(ok.sum())} of 8 (the same statuses in the shifted and mirrored runs: "
        f"{bool((a.status.values == b.status.values).all() and (a.status.values == c.status.values).all())}; "
        "the others: the time-parametric operator is indefinite there, docs/theory.md §7.3). Test: 1e-7 max p, "
        "mu to 1e-6.",
        "",
        "| check | max abs(dp) / max p | max abs(d mu) / max abs(mu) |",
        "|---|---|---|",
        f"| shift by (5, -3) cells | {shift:.1e} | {np.abs(a.mu.values[ok] - b.mu.values[ok]).max() / mu:.1e} |",
        f"| mirror x -> -x, wt -> wt + pi | {mirror:.1e} | {np.abs(a.mu.values[ok] + c.mu.values[ok]).max() / mu:.1e} |",
    ]


def march_rows() -> list[str]:
    from dataclasses import replace

    rows = [
        "",
        "## 5. The exact march on the periodic lattice",
        "",
        "The sinusoid of section 3 (32 cells, Einf/E0 = 11, Xi = 5, xi0 = 0.37 lam, 8 phases) in full contact: "
        "the march and the time-parametric pressure against the exact periodic state from the relaxation "
        "integral (R(t) = E0 + (Einf - E0) e^{-t/tau_R}, tau_R = tau E0/Einf; tests/test_rough.py). Test: 5e-5 "
        "pbar at 128 steps, order 2.",
        "",
        "| steps per cycle | cycles | max abs(dp) / pbar, march | time-parametric | march s |",
        "|---|---|---|---|---|",
    ]
    n, Einf, tau, xi0 = 32, 11.0, 5.0, 0.37
    x, surf = westergaard(n, 2)
    wt = tuple(-0.5 * np.pi + 2 * np.pi * np.arange(8) / 8)
    pbar = 20 * np.pi * Einf / (1 - NU**2) * 0.01
    base = scene(surf, pbar * 2 / n, Einf=Einf, tau=tau, xi0=xi0, wt=wt)
    q, tau_r = 2 * np.pi, tau * E0 / Einf
    t, w = np.polynomial.legendre.leggauss(16)
    e = np.linspace(0, 2 * np.pi, 201)
    s = (0.5 * (e[1:] + e[:-1])[:, None] + 0.5 * np.diff(e)[:, None] * t).ravel()
    ws = (0.5 * np.diff(e)[:, None] * w).ravel()

    def exact(theta: float) -> np.ndarray:
        hist = np.sum(ws * np.exp(-s / tau_r) * np.exp(-1j * q * xi0 * np.sin(theta - s))) / -np.expm1(
            -2 * np.pi / tau_r
        )
        F = np.exp(1j * q * xi0 * np.sin(theta)) * (
            Einf * np.exp(-1j * q * xi0 * np.sin(theta)) - (Einf - E0) / tau_r * hist
        )
        return pbar + 0.01 * np.real(F / (2 * (1 - NU**2) / q) * np.exp(1j * q * x))

    tp = sr.solve(base)
    e_tp = max(np.abs(tp.pressure.values[k][:, 0] - exact(w_)).max() for k, w_ in enumerate(wt)) / pbar
    for steps in (32, 64, 128, 256):
        t0 = time.perf_counter()
        ds = sr.solve(replace(base, solver=replace(base.solver, method="march", steps_per_cycle=steps)))
        wall = time.perf_counter() - t0
        err = max(np.abs(ds.pressure.values[k][:, 0] - exact(w_)).max() for k, w_ in enumerate(wt)) / pbar
        rows.append(f"| {steps} | {ds.attrs['cycles']} | {err:.2e} | {e_tp:.2e} | {wall:.2f} |")
    sc = sr.load_scene(str(ROOT / "cases" / "rough_periodic.toml"))
    sc = replace(sc, solver=replace(sc.solver, error_estimate=False))  # the two methods' own times
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t0 = time.perf_counter()
        tp = sr.solve(sc)
        t_tp = time.perf_counter() - t0
        t0 = time.perf_counter()
        m = sr.solve(replace(sc, solver=replace(sc.solver, method="march")))
        t_m = time.perf_counter() - t0
    ok = (tp.status.values == "converged") & (m.status.values == "converged")
    dmu = np.abs(tp.mu.values[ok] - m.mu.values[ok])
    top = np.abs(m.mu.values[ok]).max()
    da = np.abs(tp.area_fraction.values[ok] / m.area_fraction.values[ok] - 1)
    rows += [
        "",
        "cases/rough_periodic.toml (64 x 64, Xi = 5, xi0 = 2 L, 16 phases): the time-parametric loop against the "
        "march, the constant-shape error on a rough surface.",
        "",
        "| march steps per cycle, cycles, periodic | phases converged (TP, march) | max abs(dmu) / max abs(mu) | "
        "rms abs(dmu) / max abs(mu) | max relative d area | max abs(mu), march | TP s | march s |",
        "|---|---|---|---|---|---|---|---|",
        f"| {m.attrs['steps_per_cycle']}, {m.attrs['cycles']}, {m.attrs['periodic_converged']} | "
        f"{int((tp.status.values == 'converged').sum())}, {int((m.status.values == 'converged').sum())} of 16 | "
        f"{dmu.max() / top:.2f} | {np.sqrt(np.mean(dmu**2)) / top:.2f} | {da.max():.3f} | {top:.4f} | "
        f"{t_tp:.1f} | {t_m:.1f} |",
    ]
    return rows


def layer_rows() -> list[str]:
    import sys
    from dataclasses import replace

    from ContactMechanics import PeriodicFFTElasticHalfSpace
    from ContactMechanics.Optimization import constrained_conjugate_gradients
    from SurfaceTopography import Topography

    from spectralrecip.layer import chi

    sys.path.insert(0, str(ROOT))
    from tests.test_rough import _exact_full_contact  # noqa: PLC0415

    rows = [
        "",
        "## 6. A layer on the periodic domain",
        "",
        "Elastic rough surfaces as in section 1 (H = 0.8, rms slope 0.1, rolloff L/2, 64 x 64) on a bonded layer "
        "of thickness h, nu = 0.3, against ContactMechanics' `PeriodicFFTElasticHalfSpace((n, n), E, "
        "thickness=h, poisson=0.3)` (Carbone and Mangialardi's bonded layer, eq. A.30; ContactMechanics has "
        "no frictionless base) with its constrained conjugate gradients, same surface and load. The "
        "penetration is absolute on a layer (K(q = 0) = G1(0)/E0, (T73)) and compared as it is. Tolerance of "
        "the test (tests/test_rough.py): 0.5% in area and peak pressure, 1% in mean gap, 1e-6 penetration.",
        "",
        "| h / L | seed | Fn / (E0 L^2) | area fraction | d area | d max p | d mean gap | d penetration | status |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    L, n, nu = 1.0, 64, 0.3
    for h in (0.1, 0.05, 0.02):
        for seed, Fn in ((3, 0.02), (7, 0.005)):
            surf = RoughSurface(L, n, 0.8, rms_slope=0.1, rolloff=0.5, seed=seed)
            ds = sr.solve(
                Scene(
                    material=Material.from_dict({"E0": E0, "Einf": E0, "nu": nu, "thickness": h}),
                    indenter=surf,
                    motion=motion_from_dict({"kind": "reciprocating", "xi0": 2.0, "omega": 1.0}),
                    Fn=Fn,
                    wt=(0.0,),
                    grid=Grid(periodic=True),
                    solver=Solver(tolerance=1e-10, error_estimate=False),
                )
            )
            hh = surf.heights
            gap = hh - float(ds.penetration[0]) + ds.displacement.values[0]
            res = constrained_conjugate_gradients(
                PeriodicFFTElasticHalfSpace((n, n), E0, physical_sizes=(L, L), thickness=h, poisson=nu),
                Topography(-hh, physical_sizes=(L, L)),
                external_force=Fn,
                pentol=1e-10 * surf.rms_height(),
                forcetol=1e-10,
                maxiter=100000,
            )
            f = np.asarray(res.jac)
            cm_gap = np.asarray(res.x) + hh - res.offset
            area = float(ds.area_fraction[0])
            rows.append(
                f"| {h:g} | {seed} | {Fn:g} | {area:.4f} | {area / np.mean(f > 0) - 1:+.1e} | "
                f"{float(ds.pressure.max()) / (f.max() * n * n) - 1:+.1e} | {gap.mean() / cm_gap.mean() - 1:+.1e} | "
                f"{float(ds.penetration[0]) / res.offset - 1:+.1e} | {ds.status.values[0]} |"
            )
    rows += [
        "",
        "The sinusoid of sections 3 and 5 (32 cells, Delta = 0.01 lam, Einf/E0 = 11, Xi = 5, xi0 = 0.37 lam, "
        "nu = 0.5, 8 phases) in full contact on a layer h = 0.1 lam: the time-parametric pressure against "
        "pbar + Delta Re[e^{iqx} / (chi G)] (G from the hereditary integral), the march (128 steps per cycle) "
        "against the exact periodic state from the relaxation integral with G1 chi. Tests: 1e-7 pbar and "
        "5e-5 pbar.",
        "",
        "| base | chi(qh) | max abs(dp) / pbar, time-parametric vs hereditary | march vs relaxation | status |",
        "|---|---|---|---|---|",
    ]
    lam, delta, Einf, tau, xi0, h = 1.0, 0.01, 11.0, 5.0, 0.37, 0.1
    x, surf = westergaard(32, 2)
    q = 2 * np.pi / lam
    wt = tuple(-0.5 * np.pi + 2.0 * np.pi * np.arange(8) / 8)
    for base in ("bonded", "frictionless"):
        c = float(chi(q * h, NU, base))
        pbar = 20.0 * np.pi * Einf / (1 - NU**2) * delta / lam / c
        sc = scene(surf, pbar * 2 / 32, Einf=Einf, tau=tau, xi0=xi0, wt=wt)
        sc = replace(sc, material=replace(sc.material, thickness=h, base=base))
        tp = sr.solve(sc)
        e_tp = 0.0
        for k, w in enumerate(wt):
            g = hereditary_compliance(np.array([q * xi0]), w, Einf, [1.0 / E0 - 1.0 / Einf], [tau])[0]
            exact = pbar + delta * np.real(np.exp(1j * q * x) / (2.0 * (1.0 - NU**2) / q * g * c))
            e_tp = max(e_tp, float(np.abs(tp.pressure.values[k][:, 0] - exact).max()) / pbar)
        m = sr.solve(replace(sc, solver=replace(sc.solver, method="march", steps_per_cycle=128)))
        e_m = (
            max(
                float(
                    np.abs(
                        m.pressure.values[k][:, 0]
                        - _exact_full_contact(x, q, delta, pbar, Einf, tau, xi0, w, c)
                    ).max()
                )
                for k, w in enumerate(wt)
            )
            / pbar
        )
        ok = (
            "all converged"
            if bool((tp.status == "converged").all() and (m.status == "converged").all())
            else "FAILED"
        )
        rows.append(f"| {base} | {c:.4f} | {e_tp:.1e} | {e_m:.2e} | {ok} |")
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=None, help="folder of rough_checks.md (default benchmarks/)")
    args = ap.parse_args()
    cmd = _provenance.command(
        "rough_checks.py", _provenance.options({k: v for k, v in vars(args).items() if v})
    )
    rows = ["# Periodic rough surfaces: the checks", ""]
    rows += contactmechanics() + westergaard_rows() + memory_rows() + invariance_rows() + march_rows()
    rows += layer_rows()
    rows += [
        "",
        "OMP_NUM_THREADS=1; the machine (2 cores) was shared with other sessions: times are indicative.",
    ]
    out = args.out or ROOT / "benchmarks"
    out.mkdir(parents=True, exist_ok=True)
    (out / "rough_checks.md").write_text(_provenance.markdown(cmd) + "\n".join(rows) + "\n")


if __name__ == "__main__":
    main()
