"""Figures of a run (matplotlib): pressure maps, track profiles, hysteresis loops.

Every function takes Datasets from ``spectralrecip.solve`` (or files opened
with xarray) and returns a ``matplotlib.figure.Figure``; ``plot_files`` writes
the figures that a set of results supports. matplotlib is imported here only.
"""

from __future__ import annotations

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


def _phase_title(ds: xr.Dataset, i: int) -> str:
    if ds.attrs.get("kind") == "sliding":
        return f"v = {float(ds.velocity[i]):.3g}"
    return f"\u03c9t = {float(ds.wt[i]) / np.pi:.3f}\u03c0"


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
        len(dsl), ncol, figsize=(2.6 * ncol + 0.8, 2.7 * len(dsl) + 0.6), squeeze=False, constrained_layout=True
    )
    vmax = max(float(ds.pressure.isel(wt=p).max()) / _estar0(ds) for ds, p in zip(dsl, picks, strict=True))
    lv = np.linspace(0.0, vmax, levels + 1)[1:]
    cs = None
    for row, (ds, pick) in enumerate(zip(dsl, picks, strict=True)):
        a0 = float(ds.attrs["a0"])
        x, y = ds.x.values / a0, ds.y.values / a0
        for col in range(ncol):
            ax = axes[row, col]
            if col >= len(pick):
                ax.axis("off")
                continue
            i = pick[col]
            p = ds.pressure.values[i] / _estar0(ds)
            cs = ax.contourf(x, y, p.T, levels=lv, cmap="viridis", extend="neither")
            ax.contour(x, y, ds.contact.values[i].T.astype(float), levels=[0.5], colors="w", linewidths=1.0)
            v = float(ds.velocity[i])
            if abs(v) > 1e-12:
                ax.annotate(
                    "", xy=(0.85 * np.sign(v), -0.9), xytext=(0.0, -0.9),
                    arrowprops={"arrowstyle": "->", "color": "0.3"},
                )
            lim = min(1.1, float(np.abs(x).max()))
            ax.set(xlim=(-lim, lim), ylim=(-lim, lim), aspect="equal", title=_phase_title(ds, i))
            if row == len(dsl) - 1:
                ax.set_xlabel("x / a0")
            if col == 0:
                ax.set_ylabel(("sliding\n" if ds.attrs.get("kind") == "sliding" else "") + "y / a0")
    if cs is not None:
        fig.colorbar(cs, ax=axes, shrink=0.8, label="p / E0*")
    fig.suptitle("Contact pressure and contact outline; " + groups_label(dsl[0]))
    return fig


def plot_track(ds: xr.Dataset, wt: Sequence[float] | None = None):
    """Lab-frame track displacement u(x, y=0)/R against x/xi0, arrows at the indenter (paper, Fig. 1)."""
    plt = _plt()
    if "track_displacement" not in ds:
        raise ValueError("plot_track: the Dataset has no track_displacement ([output] track = true)")
    fig, ax = plt.subplots(figsize=(7.5, 4.2), constrained_layout=True)
    R, xi0 = float(ds.attrs["R"]), float(ds.attrs["xi0"])
    X = ds.X.values / xi0
    idx = range(ds.sizes["wt"]) if wt is None else [int(np.argmin(np.abs(ds.wt.values - w))) for w in wt]
    colors = plt.cm.plasma(np.linspace(0.0, 0.85, len(list(idx))))
    for c, i in zip(colors, idx, strict=True):
        u = ds.track_displacement.values[i] / R
        ax.plot(X, u, color=c, label=_phase_title(ds, i))
        xc = float(ds.xc[i]) / xi0
        uc = float(np.interp(xc, X, u))
        ax.annotate("", xy=(xc, uc), xytext=(xc, uc + 0.25 * (np.nanmax(u) - np.nanmin(u) + 1e-30)),
                    arrowprops={"arrowstyle": "->", "color": c})
    ax.invert_yaxis()  # displacement into the solid, drawn downwards
    ax.set(xlabel="x / \u03be0 (lab frame)", ylabel="u(x, y = 0) / R (into the solid)",
           title="Surface displacement along the track; " + groups_label(ds))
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
        (line,) = ax.plot(closed_x, closed_mu, "-", label=f"\u039e = {float(np.atleast_1d(ds.attrs['Xi'])[0]):.3g}")
        n = mu.size
        for k in range(arrows):
            i = int((k + 0.5) * n / arrows) % n
            j = (i + 1) % n
            ax.annotate("", xy=(xc[j], mu[j]), xytext=(xc[i], mu[i]),
                        arrowprops={"arrowstyle": "-|>", "color": line.get_color(), "lw": 1.2})
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set(xlabel="x_c / \u03be0", ylabel="Ft / Fn",
           title="Friction over a cycle; " + groups_label(dsl[0]).split(", \u039e")[0].split(", \u0393")[0]
           + f", \u0393 = {float(dsl[0].attrs['Gamma']):.3g}")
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

    for ds, name in zip(dsl, names, strict=True):
        if "track_displacement" in ds:
            save(plot_track(ds), f"{name}_track")
        if "pressure" in ds and "contact" in ds:
            save(plot_pressure(ds), f"{name}_pressure")
        if ds.recip.covers_cycle():
            save(plot_hysteresis(ds), f"{name}_hysteresis")
    cycles = [ds for ds in dsl if ds.recip.covers_cycle()]
    if len(cycles) > 1:
        save(plot_hysteresis(sorted(cycles, key=lambda d: float(np.atleast_1d(d.attrs["Xi"])[0]))), "hysteresis")
    maps = [ds for ds in dsl if "pressure" in ds and "contact" in ds]
    if len(maps) > 1:
        save(plot_pressure(maps), "pressure_comparison")
    return written
