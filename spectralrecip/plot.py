"""Figures of a run (matplotlib): pressure maps, track profiles, hysteresis loops.

Every function takes Datasets from ``spectralrecip.solve`` (or files opened
with xarray) and returns a ``matplotlib.figure.Figure``; ``plot_files`` writes
the figures that a set of results supports. matplotlib is imported here only.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import xarray as xr


def _plt():
    """pyplot, imported on first use (matplotlib picks a headless backend by itself)."""
    import matplotlib.pyplot as plt

    return plt


def groups_label(ds: xr.Dataset) -> str:
    """'Pi = .., Xi = .., Gamma = ..' from the Dataset's attrs (what it has)."""
    parts = []
    for key, sym in (("Pi", "\u03a0"), ("Xi", "\u039e"), ("Gamma", "\u0393")):
        if key in ds.attrs:
            v = np.atleast_1d(ds.attrs[key])
            parts.append(f"{sym} = " + ", ".join(f"{x:.3g}" for x in v))
    if ds.attrs.get("kind") == "sliding":
        parts.append(f"steady sliding, v = {ds.attrs['v']:.3g}")
    return ", ".join(parts)


def _estar0(ds: xr.Dataset) -> float:
    return float(ds.attrs["E0"]) / (1.0 - float(ds.attrs["nu"]) ** 2)


def _pick_phases(ds: xr.Dataset, wt: Sequence[float] | None, most: int = 6) -> list[int]:
    kept = ds["field_kept"].values if "field_kept" in ds else np.ones(ds.sizes["wt"], dtype=bool)
    idx = np.flatnonzero(kept)
    if wt is not None:
        return [int(np.argmin(np.abs(ds.wt.values - w))) for w in wt]
    if idx.size > most:
        idx = idx[np.linspace(0, idx.size - 1, most).round().astype(int)]
    return [int(i) for i in idx]


def method_label(ds: xr.Dataset) -> str:
    """'time-parametric' or 'exact march', from the Dataset's attrs."""
    return "exact march" if ds.attrs.get("solver_method") == "march" else "time-parametric"


def _phase_title(ds: xr.Dataset, i: int) -> str:
    if ds.attrs.get("kind") == "sliding":
        return f"v = {float(ds.velocity[i]):.3g}"
    return f"\u03c9t = {float(ds.wt[i]) / np.pi:.3f}\u03c0"


def _panel(ax, ds: xr.Dataset, i: int, lv: np.ndarray):
    a0 = float(ds.attrs["a0"])
    x, y = ds.x.values / a0, ds.y.values / a0
    p = ds.pressure.values[i] / _estar0(ds)
    cs = ax.contourf(x, y, p.T, levels=lv, cmap="viridis", extend="neither")
    ax.contour(x, y, ds.contact.values[i].T.astype(float), levels=[0.5], colors="w", linewidths=1.0)
    v = float(ds.velocity[i])
    if abs(v) > 1e-12:
        ax.annotate(
            "",
            xy=(0.85 * np.sign(v), -0.9),
            xytext=(0.0, -0.9),
            arrowprops={"arrowstyle": "->", "color": "0.3"},
        )
    lim = min(1.1, float(np.abs(x).max()))
    ax.set(xlim=(-lim, lim), ylim=(-lim, lim), aspect="equal", title=_phase_title(ds, i))
    return cs


def plot_sliding_comparison(recip: xr.Dataset, sliding: Sequence[xr.Dataset]):
    """Reciprocating (top) against steady sliding at the same instantaneous speed (bottom), paper App. B."""
    plt = _plt()
    pairs = []
    for sl in sorted(sliding, key=lambda d: float(d.attrs["v"])):
        i = int(np.argmin(np.abs(np.abs(recip.velocity.values) - float(sl.attrs["v"]))))
        pairs.append((i, sl))
    fig, axes = plt.subplots(
        2, len(pairs), figsize=(3.0 * len(pairs) + 1.2, 6.0), squeeze=False, constrained_layout=True
    )
    vmax = max(
        float(recip.pressure.max()) / _estar0(recip),
        *(float(sl.pressure.max()) / _estar0(sl) for _, sl in pairs),
    )
    lv = np.linspace(0.0, vmax, 13)[1:]
    cs = None
    for col, (i, sl) in enumerate(pairs):
        cs = _panel(axes[0, col], recip, i, lv)
        _panel(axes[1, col], sl, 0, lv)
        axes[1, col].set_title(f"sliding, v = {float(sl.attrs['v']):.3g}")
        axes[1, col].set_xlabel("x / a0")
    axes[0, 0].set_ylabel("reciprocating\ny / a0")
    axes[1, 0].set_ylabel("steady sliding\ny / a0")
    fig.colorbar(cs, ax=axes, shrink=0.8, label="p / E0*")
    fig.suptitle("Reciprocating vs steady sliding at the same speed; " + groups_label(recip))
    return fig


def plot_pressure(
    datasets: xr.Dataset | Sequence[xr.Dataset], wt: Sequence[float] | None = None, levels: int = 12
):
    """Contour maps of p/E0* with the contact outline, one row per Dataset, one column per phase.

    Axes are x/a0 and y/a0 in the indenter frame; the indenter moves along +x
    when its velocity is positive (arrow).
    """
    plt = _plt()
    dsl = [datasets] if isinstance(datasets, xr.Dataset) else list(datasets)
    picks = [_pick_phases(ds, wt) for ds in dsl]
    ncol = max(len(p) for p in picks)
    fig, axes = plt.subplots(
        len(dsl),
        ncol,
        figsize=(2.6 * ncol + 0.8, 2.7 * len(dsl) + 0.6),
        squeeze=False,
        constrained_layout=True,
    )
    vmax = max(float(ds.pressure.isel(wt=p).max()) / _estar0(ds) for ds, p in zip(dsl, picks, strict=True))
    lv = np.linspace(0.0, vmax, levels + 1)[1:]
    cs = None
    for row, (ds, pick) in enumerate(zip(dsl, picks, strict=True)):
        for col in range(ncol):
            ax = axes[row, col]
            if col >= len(pick):
                ax.axis("off")
                continue
            cs = _panel(ax, ds, pick[col], lv)
            if row == len(dsl) - 1:
                ax.set_xlabel("x / a0")
            if col == 0:
                kind = "sliding" if ds.attrs.get("kind") == "sliding" else method_label(ds)
                ax.set_ylabel(f"{kind}\ny / a0" if len(dsl) > 1 else "y / a0")
    if cs is not None:
        fig.colorbar(cs, ax=axes, shrink=0.8, label="p / E0*")
    fig.suptitle("Contact pressure and contact outline; " + groups_label(dsl[0]))
    return fig


def plot_track(datasets: xr.Dataset | Sequence[xr.Dataset], wt: Sequence[float] | None = None):
    """Lab-frame track displacement u(x, y=0)/R against x/xi0, arrows at the indenter (paper, Fig. 1).

    Several Datasets (e.g. time-parametric and exact march) are drawn with
    different line styles at the same phases.
    """
    plt = _plt()
    dsl = [datasets] if isinstance(datasets, xr.Dataset) else list(datasets)
    for d in dsl:
        if "track_displacement" not in d:
            raise ValueError("plot_track: a Dataset has no track_displacement ([output] track = true)")
    ds = dsl[0]
    fig, ax = plt.subplots(figsize=(7.5, 4.2), constrained_layout=True)
    R, xi0 = float(ds.attrs["R"]), float(ds.attrs["xi0"])
    idx = range(ds.sizes["wt"]) if wt is None else [int(np.argmin(np.abs(ds.wt.values - w))) for w in wt]
    colors = plt.cm.plasma(np.linspace(0.0, 0.85, len(list(idx))))
    for k, d in enumerate(dsl):
        X = d.X.values / xi0
        style = ("-", "--", ":")[k % 3]
        for c, i in zip(colors, idx, strict=True):
            j = int(np.argmin(np.abs(d.wt.values - float(ds.wt[i]))))
            u = d.track_displacement.values[j] / R
            label = _phase_title(ds, i) + (f" ({method_label(d)})" if len(dsl) > 1 else "")
            ax.plot(X, u, style, color=c, label=label if k == 0 or len(dsl) > 1 and i == idx[0] else None)
            if k == 0:
                xc = float(ds.xc[i]) / xi0
                uc = float(np.interp(xc, X, u))
                ax.annotate(
                    "",
                    xy=(xc, uc),
                    xytext=(xc, uc + 0.25 * (np.nanmax(u) - np.nanmin(u) + 1e-30)),
                    arrowprops={"arrowstyle": "->", "color": c},
                )
    ax.invert_yaxis()  # displacement into the solid, drawn downwards
    ax.set(
        xlabel="x / \u03be0 (lab frame)",
        ylabel="u(x, y = 0) / R (into the solid)",
        title="Surface displacement along the track; " + groups_label(ds),
    )
    ax.legend(fontsize=8, ncol=2)
    return fig


def plot_hysteresis(datasets: xr.Dataset | Sequence[xr.Dataset], arrows: int = 4):
    """Ft/Fn against x_c/xi0 over the cycle, with arrows for the direction (paper, Fig. 3)."""
    plt = _plt()
    dsl = [datasets] if isinstance(datasets, xr.Dataset) else list(datasets)
    fig, ax = plt.subplots(figsize=(6.5, 4.5), constrained_layout=True)
    for ds in dsl:
        xc = ds.xc.values / float(ds.attrs["xi0"])
        mu = ds.mu.values
        closed_x, closed_mu = np.append(xc, xc[0]), np.append(mu, mu[0])
        label = ", ".join(
            f"{sym} = {float(np.atleast_1d(ds.attrs[k])[0]):.3g}"
            for k, sym in (("Xi", "\u039e"), ("Pi", "\u03a0"))
            if k in ds.attrs
        )
        if len({d.attrs.get("solver_method") for d in dsl}) > 1:
            label = f"{label}, {method_label(ds)}"
        style = "--" if ds.attrs.get("solver_method") == "march" else "-"
        (line,) = ax.plot(closed_x, closed_mu, style, label=label)
        n = mu.size
        for k in range(arrows):
            i = int((k + 0.5) * n / arrows) % n
            j = (i + 1) % n
            ax.annotate(
                "",
                xy=(xc[j], mu[j]),
                xytext=(xc[i], mu[i]),
                arrowprops={"arrowstyle": "-|>", "color": line.get_color(), "lw": 1.2},
            )
    ax.axhline(0.0, color="0.6", lw=0.6)
    gammas = sorted({round(float(ds.attrs["Gamma"]), 6) for ds in dsl})
    ax.set(
        xlabel="x_c / \u03be0",
        ylabel="Ft / Fn",
        title="Friction over a cycle, \u0393 = " + ", ".join(f"{g:.3g}" for g in gammas),
    )
    ax.legend()
    return fig


def plot_files(paths: Sequence[str | Path], outdir: str | Path) -> list[Path]:
    """Write the figures a set of result files supports into outdir; returns the PNG paths."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    plt = _plt()
    dsl = [xr.load_dataset(p) for p in paths]
    names = [Path(p).stem for p in paths]
    written: list[Path] = []

    def save(fig, name: str) -> None:
        path = outdir / f"{name}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)

    cycles = [ds for ds in dsl if ds.recip.covers_cycle()]
    maps = [ds for ds in dsl if "pressure" in ds and "contact" in ds]
    group = (os.path.commonprefix(names).rstrip("_") or "results") + "_set"  # figures of a set of files
    tracks = [ds for ds in dsl if "track_displacement" in ds]
    for ds, name in zip(dsl, names, strict=True):
        if len(tracks) == 1 and tracks[0] is ds:
            save(plot_track(ds), f"{name}_track")
        if len(maps) == 1 and maps[0] is ds:
            save(plot_pressure(ds), f"{name}_pressure")
        if len(cycles) == 1 and cycles[0] is ds:
            save(plot_hysteresis(ds), f"{name}_hysteresis")
    if len(cycles) > 1:  # one figure for the set, as the paper's Fig. 3
        key = lambda d: float(np.atleast_1d(d.attrs.get("Xi", np.inf))[0])  # noqa: E731
        save(plot_hysteresis(sorted(cycles, key=key)), f"{group}_hysteresis")
    if len(tracks) > 1:
        save(plot_track(tracks), f"{group}_track")
    recips = [ds for ds in maps if ds.attrs.get("kind") == "reciprocating"]
    slides = [ds for ds in maps if ds.attrs.get("kind") == "sliding"]
    if len(recips) == 1 and slides:  # the paper's Appendix B
        save(plot_sliding_comparison(recips[0], slides), f"{group}_pressure")
    elif len(maps) > 1:
        save(plot_pressure(maps), f"{group}_pressure")
    return written
