"""Error of the time-parametric method against the exact periodic march, against Gamma.

Run: python benchmarks/march_vs_timeparametric.py [cells] [n_phases]
Writes benchmarks/march_vs_timeparametric.md and .csv, docs/figures/march_vs_gamma.png
and docs/figures/startup_transient.png (outside the test suite).
"""

import csv
import sys
import time
import tomllib
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import spectralrecip as sr

ROOT = Path(__file__).resolve().parents[1]


def scene(Gamma: float, cells: float, n_phases: int, **solver) -> sr.Scene:
    base = sr.load_scene()
    d = tomllib.loads(base.text)
    d["motion"]["xi0"] = base.a0 / Gamma
    d["grid"]["cells"] = cells
    d["phases"] = {"n": n_phases}
    d["output"] = {"fields": ["pressure", "contact"], "track": False}
    d["solver"].update(solver)
    return sr.scene_from_dict(d)


def main(cells: float = 16, n_phases: int = 32) -> None:
    rows = []
    for Gamma in (0.02, 0.05, 0.1, 0.22, 0.5):
        t = time.perf_counter()
        tp = sr.solve(scene(Gamma, cells, n_phases))
        t_tp = time.perf_counter() - t
        t = time.perf_counter()
        ex = sr.solve(scene(Gamma, cells, n_phases, method="march"))
        t_ex = time.perf_counter() - t
        scale = float(np.abs(ex.mu).max())
        dmu = np.abs(tp.mu - ex.mu).values / scale
        dpen = float(np.abs(tp.penetration / ex.penetration - 1).max())
        l2 = np.sqrt(((tp.pressure - ex.pressure) ** 2).sum(("x", "y")) / (ex.pressure**2).sum(("x", "y")))
        rows.append(
            {
                "Gamma": Gamma,
                "xi0/a0": 1 / Gamma,
                "max abs mu exact": scale,
                "max dmu / max abs mu": float(dmu.max()),
                "rms dmu / max abs mu": float(np.sqrt(np.mean(dmu**2))),
                "wt/pi of max dmu": float(tp.wt[np.argmax(dmu)] / np.pi),
                "max dpenetration (rel)": dpen,
                "max pressure L2 (rel)": float(l2.max()),
                "time-parametric s": t_tp,
                "march s": t_ex,
                "cost ratio": t_ex / t_tp,
                "march cycles": ex.attrs["cycles"],
                "steps/cycle": ex.attrs["steps_per_cycle"],
            }
        )
        print(rows[-1], flush=True)
    out = ROOT / "benchmarks" / "march_vs_timeparametric"
    with open(out.with_suffix(".csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    keys = list(rows[0])
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    for r in rows:
        lines.append(
            "| " + " | ".join(f"{r[k]:.3g}" if isinstance(r[k], float) else str(r[k]) for k in keys) + " |"
        )
    head = (
        f"Paper's material (Einf/E0 = 11, Xi = 5), Fn/(R^2 E0*) = 0.014, {cells:g} cells across 2a0, "
        f"{n_phases} phases; `python benchmarks/march_vs_timeparametric.py {cells:g} {n_phases}`.\n\n"
    )
    out.with_suffix(".md").write_text(head + "\n".join(lines) + "\n")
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
    fig.savefig(ROOT / "docs" / "figures" / "march_vs_gamma.png", dpi=110)
    # start-up transient of the paper case, marched from rest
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
    fig.savefig(ROOT / "docs" / "figures" / "startup_transient.png", dpi=110)
    print("startup cycles", rest.attrs["cycles"], rest.attrs["cycle_change"])


if __name__ == "__main__":
    args = sys.argv[1:]
    main(float(args[0]) if args else 16, int(args[1]) if len(args) > 1 else 32)
