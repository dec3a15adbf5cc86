"""The periodic method's two own-kernel forms (split, lattice) against the lab march, and the form chosen.

Run: python benchmarks/periodic_forms.py [--cases 11:0.1:16:64,11:0.1:32:64] [--estimate 32]
                                         [--threads 1] [--name periodic_forms]
Each case is EINF:XI:CELLS:PHASES of the scene cases/fig3_Xi0.1.toml (E0 = 1, R = 1, xi0/R = 1,
omega = 1, the paper's load: Gamma = 0.22) with Einf/E0 = EINF, tau = XI (Xi = omega tau), CELLS
across 2 a0 and PHASES uniform phases. For each case: the lattice defect (docs/theory.md §11.7,
eq. (T97)) and the older mismatch (T92) of the periodic method's own kernels, the form chosen by
(T97), and the periodic run forced into each form (``periodic.solve_periodic(form=...)``) against
the exact lab march on the same grid, at every phase where both solved their discrete problems
(converged or under_resolved): max |dmu| / max |mu_march|, max |d penetration| / penetration, the
mean |dA| / A, the two forms' largest mu difference where both converged; and the statuses.
Error estimates off in these runs. With ``--estimate CELLS`` (0: none), the time-parametric run of
cases/fig3_Xi0.1.toml on CELLS cells with its error estimate (the default solve), against the march
on the same grid: where its method part is missing, and the estimate's coverage (the share of
phases, converged in both, where the total estimate is at least the true difference) and its
overestimate (largest estimate over largest true difference). Wall times on a shared machine.
Writes benchmarks/NAME.md, headed by the command and the commit. Outside the test suite.
"""

import argparse
import os
import sys

if __name__ == "__main__":  # BLAS threads must be fixed before numpy is imported
    _t = sys.argv[sys.argv.index("--threads") + 1] if "--threads" in sys.argv else "1"
    os.environ["OPENBLAS_NUM_THREADS"] = os.environ["OMP_NUM_THREADS"] = _t

import time  # noqa: E402
import tomllib  # noqa: E402
import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

import _provenance  # noqa: E402
import numpy as np  # noqa: E402

import spectralrecip as sr  # noqa: E402
from spectralrecip.lattice_form import DEFECT_LIMIT  # noqa: E402
from spectralrecip.periodic import solve_periodic  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "cases" / "fig3_Xi0.1.toml"
SOLVED = ("converged", "under_resolved")


def scene(Einf: float, Xi: float, cells: int, phases: int, method: str, estimate: bool = False) -> sr.Scene:
    """cases/fig3_Xi0.1.toml with these changes."""
    d = tomllib.loads(CASE.read_text())
    d["material"].update(Einf=Einf, tau=Xi)
    d["grid"]["cells"] = cells
    d["phases"] = {"n": phases}
    d["solver"] = {"method": method, "error_estimate": estimate}
    return sr.scene_from_dict(d)


def counts(ds) -> str:  # noqa: ANN001
    st, n = np.unique(np.asarray(ds.status.values, str), return_counts=True)
    return ", ".join(f"{s} {c}" for s, c in zip(st, n, strict=True))


def errors(ds, ref) -> tuple[float, float, float]:  # noqa: ANN001
    """max |dmu| / max |mu_ref|, max relative penetration, mean relative area, where both solved."""
    ok = np.isin(np.asarray(ds.status.values, str), SOLVED) & np.isin(
        np.asarray(ref.status.values, str), SOLVED
    )
    if not ok.any():
        return (np.nan,) * 3
    mu = np.abs(ds.mu.values - ref.mu.values)[ok].max() / np.abs(ref.mu.values).max()
    pen = np.abs(ds.penetration.values / ref.penetration.values - 1)[ok].max()
    area = np.abs(ds.contact_area.values / ref.contact_area.values - 1)[ok].mean()
    return float(mu), float(pen), float(area)


def run_case(Einf: float, Xi: float, cells: int, phases: int) -> list[str]:
    t = time.perf_counter()
    march = sr.solve(scene(Einf, Xi, cells, phases, "march"))
    t_march = time.perf_counter() - t
    runs = {}
    for form in ("split", "lattice"):
        t = time.perf_counter()
        runs[form] = (
            solve_periodic(scene(Einf, Xi, cells, phases, "periodic"), form=form),
            time.perf_counter() - t,
        )
    lat = runs["lattice"][0]
    a, b = (np.asarray(runs[f][0].status.values, str) == "converged" for f in ("split", "lattice"))
    both = a & b
    jump = (
        np.abs(runs["split"][0].mu.values - lat.mu.values)[both].max() / np.abs(march.mu.values).max()
        if both.any()
        else np.nan
    )
    chosen = "lattice" if lat.attrs["lattice_defect"] > DEFECT_LIMIT else "split"
    rows = []
    for form, (ds, t_run) in runs.items():
        mu, pen, area = errors(ds, march)
        rows.append(
            f"| {Einf:g} | {Xi:g} | {cells} | {phases} | {lat.attrs['lattice_defect']:.3f} | "
            f"{lat.attrs['own_kernel_mismatch']:.3f} | {chosen} | {form} | {t_run:.1f} | {ds.attrs['sweeps']} | "
            f"{mu:.4f} | {pen:.5f} | {area:.4f} | {jump:.4f} | {counts(ds)} | {t_march:.1f}: {counts(march)} |"
        )
    return rows


def estimate(cells: int) -> str:
    """The time-parametric run of cases/fig3_Xi0.1.toml with its estimate, against the march."""
    d = tomllib.loads(CASE.read_text())
    d["grid"]["cells"] = cells
    t = time.perf_counter()
    ds = sr.solve(sr.scene_from_dict(d))
    t_run = time.perf_counter() - t
    d["solver"] = {"method": "march", "error_estimate": False}
    march = sr.solve(sr.scene_from_dict(d))
    st = np.asarray(ds.status.values, str)
    lines = [
        f"\n## The time-parametric estimate of cases/fig3_Xi0.1.toml at {cells} cells (`sr.solve`, defaults)\n",
        f"- run: {t_run:.1f} s, memory form {ds.attrs.get('memory_form')}; statuses: {counts(ds)}",
        f"- method part missing (NaN) at {int(np.isnan(ds.mu_error_method.values).sum())} of {st.size} phases, "
        f"the total at {int(np.isnan(ds.mu_error.values).sum())}",
        f"- method part: {ds.attrs['error_estimate_method']}",
    ]
    ok = (
        np.isfinite(ds.mu_error.values)
        & (st == "converged")
        & (np.asarray(march.status.values, str) == "converged")
    )
    lines.append(f"- phases with a total estimate, converged in the run and the march: {int(ok.sum())}")
    if ok.any():
        lines.append(
            "\n| quantity | coverage (estimate >= true) | largest estimate / largest true | largest true (rel.) |"
        )
        lines.append("|---|---|---|---|")
        for name in ("mu", "penetration", "contact_area"):
            true = np.abs(ds[name].values - march[name].values)[ok]
            est = ds[f"{name}_error"].values[ok]
            scale = np.abs(march[name].values).max()
            lines.append(
                f"| {name} | {np.mean(est >= true):.3f} | {est.max() / true.max():.2f} | {true.max() / scale:.4f} |"
            )
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default="11:0.1:16:64,11:0.1:32:64", help="EINF:XI:CELLS:PHASES,...")
    ap.add_argument("--estimate", type=int, default=32, help="cells of the estimate's check (0: none)")
    ap.add_argument("--threads", default="1", help="BLAS threads (OPENBLAS_NUM_THREADS)")
    ap.add_argument("--name", default="periodic_forms", help="output file stem (NAME.md)")
    args = ap.parse_args()
    cmd = _provenance.command("periodic_forms.py", _provenance.options(vars(args)))
    head = (
        f"# The periodic method's own-kernel forms against the lab march (OPENBLAS_NUM_THREADS = {args.threads})\n\n"
        "A machine shared with other jobs: the times are indicative. Columns: the lattice defect (T97) and "
        "mismatch (T92) of the case (docs/theory.md §11.7), the form (T97) chooses "
        f"(threshold {DEFECT_LIMIT:g}), the form run, its time (s) and sweeps; against the march "
        "on the same grid, where both solved (converged or under_resolved): dmu = max |dmu| / max |mu_march|, "
        "pen = max relative penetration difference, area = mean relative contact-area difference; "
        "split-lattice = the two forms' largest mu difference / max |mu_march| where both converged.\n\n"
        "| Einf/E0 | Xi | cells | phases | defect (T97) | mismatch (T92) | chosen | form | t (s) | sweeps | dmu | pen | "
        "area mean | split-lattice | statuses | march t (s): statuses |\n" + "|---" * 16 + "|\n"
    )
    rows: list[str] = []
    out = ROOT / "benchmarks" / f"{args.name}.md"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for case in args.cases.split(","):
            Einf, Xi, cells, phases = case.split(":")
            rows += run_case(float(Einf), float(Xi), int(cells), int(phases))
            print("\n".join(rows[-2:]), flush=True)
            out.write_text(_provenance.markdown(cmd) + head + "\n".join(rows) + "\n")
        tail = estimate(args.estimate) if args.estimate else ""
    out.write_text(_provenance.markdown(cmd) + head + "\n".join(rows) + "\n" + tail)
    print(tail)


if __name__ == "__main__":
    main()
