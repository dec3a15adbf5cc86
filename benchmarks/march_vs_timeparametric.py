"""Error of the time-parametric method against the exact periodic march, against Gamma.

Run: python benchmarks/march_vs_timeparametric.py [cells] [n_phases] [--gammas 0.02,0.05,0.1,0.22,0.5]
                                                  [--no-startup] [--out DIR]
(defaults 16 cells across 2a0, 32 phases). Writes benchmarks/march_vs_timeparametric.md and
.csv, each headed by the full command (defaults included) and the commit, and the figures
docs/figures/march_vs_gamma.png and docs/figures/startup_transient.png (with --out DIR, all
of them into DIR instead). Outside the test suite.

The cost of one case at the README's resolution, e.g. the paper's Gamma at 32 cells and 64
phases: python benchmarks/march_vs_timeparametric.py 32 64 --gammas 0.22 --no-startup --out DIR
"""

import argparse
import csv
import time
import tomllib
from pathlib import Path

import _provenance
import matplotlib.pyplot as plt
import numpy as np

import spectralrecip as sr
from spectralrecip import greens
from spectralrecip.validity import DOUBTFUL_RATIO

ROOT = Path(__file__).resolve().parents[1]
GAMMAS = "0.02,0.05,0.1,0.22,0.5"


def scene(Gamma: float, cells: float, n_phases: int, **solver) -> sr.Scene:
    base = sr.load_scene()
    d = tomllib.loads(base.text)
    d["motion"]["xi0"] = base.a0 / Gamma
    d["grid"]["cells"] = cells
    d["phases"] = {"n": n_phases}
    d["output"] = {"fields": ["pressure", "contact"], "track": False}
    d["solver"].update(solver)
    return sr.scene_from_dict(d)


def main(
    cells: float = 16,
    n_phases: int = 32,
    gammas: str = GAMMAS,
    startup: bool = True,
    out_dir: Path | None = None,
) -> None:
    argv = [f"{cells:g}", str(n_phases), "--gammas", gammas] + ([] if startup else ["--no-startup"])
    if out_dir is not None:
        argv += ["--out", str(out_dir)]
    cmd = _provenance.command("march_vs_timeparametric.py", argv)
    out_dir = out_dir or ROOT / "benchmarks"
    fig_dir = ROOT / "docs" / "figures" if out_dir == ROOT / "benchmarks" else out_dir
    out_dir.mkdir(parents=True, exist_ok=True)
    rows = []
    for Gamma in (float(g) for g in gammas.split(",")):
        t = time.perf_counter()
        greens.clear_kernel_sets()  # cold kernels: each run builds its own
        tp = sr.solve(scene(Gamma, cells, n_phases))
        t_tp = time.perf_counter() - t
        t = time.perf_counter()
        greens.clear_kernel_sets()  # cold kernels: each run builds its own
        ex = sr.solve(scene(Gamma, cells, n_phases, method="march"))
        t_ex = time.perf_counter() - t
        scale = float(np.abs(ex.mu).max())
        # errors over the phases solved by both (a failed phase's values are not a solution)
        ok = tp.converged.values & ex.converged.values
        tp_ok, ex_ok = tp.isel(wt=ok), ex.isel(wt=ok)
        dmu = np.abs(tp_ok.mu - ex_ok.mu).values / scale
        dpen = float(np.abs(tp_ok.penetration / ex_ok.penetration - 1).max())
        l2 = np.sqrt(
            ((tp_ok.pressure - ex_ok.pressure) ** 2).sum(("x", "y")) / (ex_ok.pressure**2).sum(("x", "y"))
        )
        rows.append(
            {
                "Gamma": Gamma,
                "xi0/a0": 1 / Gamma,
                "max abs mu exact": scale,
                "max dmu / max abs mu": float(dmu.max()),
                "rms dmu / max abs mu": float(np.sqrt(np.mean(dmu**2))),
                "wt/pi of max dmu": float(tp_ok.wt[np.argmax(dmu)] / np.pi),
                "max dpenetration (rel)": dpen,
                "max pressure L2 (rel)": float(l2.max()),
                "time-parametric s": t_tp,
                "march s": t_ex,
                "cost ratio": t_ex / t_tp,
                "march cycles": ex.attrs["cycles"],
                "steps/cycle": ex.attrs["steps_per_cycle"],
                # the constant-shape check's input: the share of phases over its threshold
                "validity_ratio > 0.1 (share of phases)": float((tp.validity_ratio > DOUBTFUL_RATIO).mean()),
                "time-parametric phases failed": int((~tp.converged).sum()),
                "march phases failed": int((~ex.converged).sum()),
            }
        )
        print(rows[-1], flush=True)
    out = out_dir / "march_vs_timeparametric"
    with open(out.with_suffix(".csv"), "w", newline="") as f:
        f.write(_provenance.csv_comment(cmd))
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    keys = list(rows[0])
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    for r in rows:
        lines.append(
            "| " + " | ".join(f"{r[k]:.3g}" if isinstance(r[k], float) else str(r[k]) for k in keys) + " |"
        )
    fig, ax = plt.subplots(figsize=(5.5, 3.8), constrained_layout=True)
    G = [r["Gamma"] for r in rows]
    ax.loglog(G, [r["max dmu / max abs mu"] for r in rows], "o-", label="max |dmu| / max|mu|")
    ax.loglog(G, [r["rms dmu / max abs mu"] for r in rows], "s-", label="rms dmu / max abs mu")
    ax.loglog(G, [r["max pressure L2 (rel)"] for r in rows], "^-", label="max rel. L2 of pressure")
    ax.loglog(G, [r["max dpenetration (rel)"] for r in rows], "v-", label="max rel. penetration")
    ax.set(
        xlabel="\u0393 = a0 / \u03be0",
        ylabel="time-parametric error vs exact march",
        title="Error of the constant-shape approximation (\u039e = 5)",
    )
    ax.legend(fontsize=8)
    fig.savefig(fig_dir / "march_vs_gamma.png", dpi=110)
    tail = ""
    if startup:
        tail = startup_transient(cells, n_phases, fig_dir)
    head = _provenance.markdown(cmd) + (
        f"Paper's material (Einf/E0 = 11, Xi = 5), Fn/(R^2 E0*) = 0.014, {cells:g} cells across 2a0, "
        f"{n_phases} phases; errors over the phases both methods solved (failed phases are counted in "
        "the last columns); times are wall seconds of the whole loop (the march: its periodic state "
        "by Anderson-accelerated sweeps). Figures: march_vs_gamma.png"
        + (", startup_transient.png" if startup else "")
        + ".\n\n"
    )
    out.with_suffix(".md").write_text(head + "\n".join(lines) + "\n" + tail)


def startup_transient(cells: float, n_phases: int, fig_dir: Path) -> str:
    """The paper's case marched from rest: the figure, and a line for the table's file."""
    # start-up transient of the paper case, marched from rest
    greens.clear_kernel_sets()  # cold kernels: each run builds its own
    rest = sr.solve(scene(0.2186, cells, n_phases, method="march", start="rest"))
    fig, ax = plt.subplots(figsize=(7, 3.5), constrained_layout=True)
    T = 2 * np.pi / rest.attrs["omega"]
    ax.plot(rest.t / T, rest.mu_history, lw=0.8)
    ax.set(
        xlabel="t / T (cycles from rest)",
        ylabel="Ft / Fn",
        title=f"Start-up from rest, paper's case: periodic after {rest.attrs['cycles']} cycles "
        f"(change {rest.attrs['cycle_change']:.1e})",
    )
    fig.savefig(fig_dir / "startup_transient.png", dpi=110)
    print("startup cycles", rest.attrs["cycles"], rest.attrs["cycle_change"])
    return (
        f"\nStart-up from rest (paper's case, Gamma = 0.2186, {cells:g} cells, {n_phases} phases): periodic "
        f"after {rest.attrs['cycles']} cycles (relative change of the state over the last cycle "
        f"{rest.attrs['cycle_change']:.1e}).\n"
    )


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("cells", nargs="?", type=float, default=16, help="cells across 2 a0")
    ap.add_argument("n_phases", nargs="?", type=int, default=32, help="phases over a cycle")
    ap.add_argument("--gammas", default=GAMMAS, help="Gamma = a0/xi0 values, comma-separated")
    ap.add_argument("--no-startup", action="store_true", help="skip the start-up transient from rest")
    ap.add_argument("--out", type=Path, default=None, help="folder for the table and figures")
    a = ap.parse_args()
    main(a.cells, a.n_phases, a.gammas, not a.no_startup, a.out.resolve() if a.out else None)
