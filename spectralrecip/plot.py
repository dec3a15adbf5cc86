"""Figures of a run (matplotlib): pressure maps, track profiles, hysteresis loops.

Every function takes Datasets from ``spectralrecip.solve`` (or files opened
with xarray) and returns a ``matplotlib.figure.Figure``; ``plot_files`` writes
the figures that a set of results supports. matplotlib is imported here only.

Failed phases (``status`` other than "converged") are not solutions: they are
marked (grey, hollow markers) and never set a colour scale or an axis range.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import xarray as xr

from .failures import failed_mask

#: at most this many pressure panels in a row
MAX_COLUMNS = 5
#: above this many phases the track figure has a colour bar for wt instead of a legend
MAX_LEGEND = 10
#: colour of failed phases
FAILED = "0.55"


def _plt():
    """pyplot, imported on first use (matplotlib picks a headless backend by itself)."""
    import matplotlib.pyplot as plt

    return plt


def _tidy(x: float, scale: float = 1.0, digits: int = 3) -> str:
    """x with ``digits`` significant digits; 0 when |x| < 1e-9 scale (no '6.12e-17', no '-0')."""
    x = float(x)
    if not np.isfinite(x):
        return str(x)
    if abs(x) < 1e-9 * abs(scale):
        return "0"
    return f"{x:.{digits}g}"


def phase_label(wt: float) -> str:
    """'ωt = -0.36π' from a phase in rad (rounded to 1e-3 π; 0 and ±π written plainly)."""
    v = round(float(wt) / np.pi, 3) + 0.0
    if v == 0.0:
        return "\u03c9t = 0"
    text = {1.0: "\u03c0", -1.0: "\u2212\u03c0"}.get(v, f"{v:g}\u03c0".replace("-", "\u2212"))
    return f"\u03c9t = {text}"


def _speed_scale(ds: xr.Dataset) -> float:
    """A speed to compare velocities with: xi0 omega, or a0/tau (Pi = 1) for steady sliding."""
    if "xi0" in ds.attrs and "omega" in ds.attrs:
        return float(ds.attrs["xi0"]) * float(ds.attrs["omega"])
    tau = np.atleast_1d(ds.attrs.get("tau", 1.0))
    return float(ds.attrs.get("a0", 1.0)) / float(np.max(tau))


def groups_label(ds: xr.Dataset) -> str:
    """'Pi = .., Xi = .., Gamma = ..' from the Dataset's attrs (what it has)."""
    parts = []
    for key, sym in (("Pi", "\u03a0"), ("Xi", "\u039e"), ("Gamma", "\u0393")):
        if key in ds.attrs:
            v = np.atleast_1d(ds.attrs[key])
            parts.append(f"{sym} = " + ", ".join(_tidy(x) for x in v))
    if ds.attrs.get("kind") == "sliding":
        parts.append(f"steady sliding, v = {_tidy(ds.attrs['v'], _speed_scale(ds))}")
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
        return f"v = {_tidy(ds.velocity[i], _speed_scale(ds))}"
    return phase_label(float(ds.wt[i]))


def _status(ds: xr.Dataset, i: int) -> str:
    return str(ds["status"].values[i]) if "status" in ds else "not converged"


def _pressure_levels(panels: Sequence[tuple[xr.Dataset, int]], levels: int) -> np.ndarray:
    """Round contour levels of p/E0* (> 0) up to the largest pressure over the converged panels
    (over all, if none converged)."""
    from matplotlib.ticker import MaxNLocator

    good = [(d, i) for d, i in panels if not failed_mask(d)[i]] or list(panels)
    vmax = max(float(np.nanmax(d.pressure.values[i])) / _estar0(d) for d, i in good)
    vmax = vmax if vmax > 0 else 1.0
    lv = MaxNLocator(levels).tick_values(0.0, vmax)
    return lv[lv > 0]


def _panel(ax, ds: xr.Dataset, i: int, lv: np.ndarray):  # noqa: ANN001, ANN202
    """One pressure map (contours of p/E0*, white contact outline); a failed phase is greyed out."""
    a0 = float(ds.attrs["a0"])
    x, y = ds.x.values / a0, ds.y.values / a0
    lim = min(1.1, float(np.abs(x).max()))
    ax.set(xlim=(-lim, lim), ylim=(-lim, lim), aspect="equal")
    if failed_mask(ds)[i]:
        ax.set_facecolor("0.93")
        ax.text(0, 0, f"failed:\n{_status(ds, i)}", ha="center", va="center", color="0.3", fontsize=9)
        ax.set_title(_phase_title(ds, i), color=FAILED)
        cs = None
    else:
        p = ds.pressure.values[i] / _estar0(ds)
        cs = ax.contourf(x, y, p.T, levels=lv, cmap="viridis", extend="neither")
        ax.contour(x, y, ds.contact.values[i].T.astype(float), levels=[0.5], colors="w", linewidths=1.0)
        ax.set_title(_phase_title(ds, i))
    v = float(ds.velocity[i])
    if abs(v) > 1e-9 * _speed_scale(ds):
        ax.annotate(
            "",
            xy=(0.85 * np.sign(v), -0.9),
            xytext=(0.0, -0.9),
            arrowprops={"arrowstyle": "->", "color": "0.3"},
        )
    return cs


def _first(a, b):  # noqa: ANN001, ANN202
    return a if a is not None else b


def _colorbar(fig, cs, axes, lv: np.ndarray) -> None:  # noqa: ANN001
    """The p/E0* colour bar, ticks at round levels (every other one when there are many)."""
    if cs is None:
        return
    cb = fig.colorbar(cs, ax=axes, shrink=0.8, label="p / E0*")
    cb.set_ticks(lv[1::2] if lv.size > 8 else lv)


def plot_sliding_comparison(recip: xr.Dataset, sliding: Sequence[xr.Dataset]):  # noqa: ANN201
    """Reciprocating (top) against steady sliding at the same instantaneous speed (bottom), paper App. B."""
    plt = _plt()
    pairs = []
    for sl in sorted(sliding, key=lambda d: float(d.attrs["v"])):
        i = int(np.argmin(np.abs(np.abs(recip.velocity.values) - float(sl.attrs["v"]))))
        pairs.append((i, sl))
    fig, axes = plt.subplots(
        2, len(pairs), figsize=(3.0 * len(pairs) + 1.2, 6.0), squeeze=False, constrained_layout=True
    )
    lv = _pressure_levels([(recip, i) for i, _ in pairs] + [(sl, 0) for _, sl in pairs], 12)
    cs = None
    for col, (i, sl) in enumerate(pairs):
        cs = _first(_panel(axes[0, col], recip, i, lv), cs)
        cs = _first(_panel(axes[1, col], sl, 0, lv), cs)
        axes[1, col].set_title(f"sliding, v = {_tidy(sl.attrs['v'], _speed_scale(recip))}")
        axes[1, col].set_xlabel("x / a0")
    axes[0, 0].set_ylabel("reciprocating\ny / a0")
    axes[1, 0].set_ylabel("steady sliding\ny / a0")
    _colorbar(fig, cs, axes, lv)
    fig.suptitle("Reciprocating vs steady sliding at the same speed; " + groups_label(recip))
    return fig


def _layout(picks: Sequence[Sequence[int]]) -> tuple[int, int]:
    """Columns (at most MAX_COLUMNS, rows balanced) and blocks of rows (one row per Dataset each)."""
    most = max(len(p) for p in picks)
    blocks = math.ceil(most / MAX_COLUMNS)
    return math.ceil(most / blocks), blocks


def plot_pressure(  # noqa: ANN201
    datasets: xr.Dataset | Sequence[xr.Dataset], wt: Sequence[float] | None = None, levels: int = 12
):
    """Contour maps of p/E0* with the contact outline, in rows of at most ``MAX_COLUMNS`` panels:
    one row per Dataset for each block of phases (so that Datasets compare phase by phase).

    Axes are x/a0 and y/a0 in the indenter frame; the indenter moves along +x
    when its velocity is positive (arrow). The colour scale (round levels) is set
    by the converged phases; failed phases are greyed out and labelled.
    """
    plt = _plt()
    dsl = [datasets] if isinstance(datasets, xr.Dataset) else list(datasets)
    picks = [_pick_phases(ds, wt) for ds in dsl]
    ncol, blocks = _layout(picks)
    nrow = blocks * len(dsl)
    fig, axes = plt.subplots(
        nrow, ncol, figsize=(2.6 * ncol + 0.8, 2.7 * nrow + 0.6), squeeze=False, constrained_layout=True
    )
    lv = _pressure_levels([(ds, i) for ds, p in zip(dsl, picks, strict=True) for i in p], levels)
    cs, shown = None, np.zeros((nrow, ncol), dtype=bool)
    for row in range(nrow):
        ds, pick = dsl[row % len(dsl)], picks[row % len(dsl)]
        chunk = pick[(row // len(dsl)) * ncol :][:ncol]
        for col in range(ncol):
            ax = axes[row, col]
            if col >= len(chunk):
                ax.axis("off")
                continue
            cs, shown[row, col] = _first(_panel(ax, ds, chunk[col], lv), cs), True
            if col == 0:
                kind = "sliding" if ds.attrs.get("kind") == "sliding" else method_label(ds)
                ax.set_ylabel(f"{kind}\ny / a0" if len(dsl) > 1 else "y / a0")
    for row, col in zip(*np.nonzero(shown), strict=True):  # x labels where no panel is below
        if row == nrow - 1 or not shown[row + 1, col]:
            axes[row, col].set_xlabel("x / a0")
    _colorbar(fig, cs, axes, lv)
    fig.suptitle("Contact pressure and contact outline; " + groups_label(dsl[0]))
    return fig


def _track_phases(ds: xr.Dataset, wt: Sequence[float] | None) -> list[int]:
    return (
        list(range(ds.sizes["wt"])) if wt is None else [int(np.argmin(np.abs(ds.wt.values - w))) for w in wt]
    )


def _mark_failed_track(ax, ds: xr.Dataset, idx: Sequence[int]) -> None:  # noqa: ANN001
    """Hollow grey markers at the bottom edge, at the indenter position of each failed phase."""
    bad = [i for i in idx if failed_mask(ds)[i]]
    if not bad:
        return
    xi0 = float(ds.attrs["xi0"])
    ax.plot(
        [float(ds.xc[i]) / xi0 for i in bad],
        [0.02] * len(bad),
        "o",
        mfc="none",
        mec=FAILED,
        transform=ax.get_xaxis_transform(),
        clip_on=False,
        label=f"failed phase, not drawn ({len(bad)})",
    )


def plot_track(datasets: xr.Dataset | Sequence[xr.Dataset], wt: Sequence[float] | None = None):  # noqa: ANN201
    """Lab-frame track displacement u(x, y=0)/R against x/xi0, arrows at the indenter (paper, Fig. 1).

    Several Datasets (e.g. time-parametric and exact march) are drawn with
    different line styles at the same phases. With more than ``MAX_LEGEND``
    phases the colours are explained by a colour bar of wt/pi, else by a legend.
    Failed phases are not drawn: a hollow grey marker at the bottom shows where the indenter was.
    """
    plt = _plt()
    from matplotlib.colors import Normalize

    dsl = [datasets] if isinstance(datasets, xr.Dataset) else list(datasets)
    for d in dsl:
        if "track_displacement" not in d:
            raise ValueError("plot_track: a Dataset has no track_displacement ([output] track = true)")
    ds = dsl[0]
    fig, ax = plt.subplots(figsize=(7.5, 4.2), constrained_layout=True)
    R = float(ds.attrs["R"])
    idx = _track_phases(ds, wt)
    w = ds.wt.values[idx] / np.pi
    norm = Normalize(float(w.min()), float(w.max()) if w.max() > w.min() else float(w.min()) + 1.0)
    cmap = plt.get_cmap("plasma")
    color = lambda i: cmap(0.85 * norm(float(ds.wt[i]) / np.pi))  # noqa: E731
    legend = len(idx) <= MAX_LEGEND
    good = [i for i in idx if not failed_mask(ds)[i]]
    span = _track_span(dsl, ds, good) / R
    for k, d in enumerate(dsl):
        _draw_tracks(ax, d, ds, good, color, ("-", "--", ":")[k % 3], k, legend, len(dsl) > 1, span)
    _mark_failed_track(ax, ds, idx)
    ax.invert_yaxis()  # displacement into the solid, drawn downwards
    ax.set(
        xlabel="x / \u03be0 (lab frame)",
        ylabel="u(x, y = 0) / R (into the solid)",
        title="Surface displacement along the track; " + groups_label(ds),
    )
    if not legend:
        from matplotlib.cm import ScalarMappable
        from matplotlib.colors import LinearSegmentedColormap

        shown = LinearSegmentedColormap.from_list("plasma85", cmap(np.linspace(0.0, 0.85, 256)))
        fig.colorbar(ScalarMappable(norm=norm, cmap=shown), ax=ax, label="\u03c9t / \u03c0")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8, ncol=2)
    return fig


def _track_span(dsl: Sequence[xr.Dataset], ds: xr.Dataset, good: Sequence[int]) -> float:
    """Range of the drawn (converged) track displacements, length units (1 if none)."""
    vals = [
        d.track_displacement.values[int(np.argmin(np.abs(d.wt.values - float(ds.wt[i]))))]
        for d in dsl
        for i in good
    ]
    if not vals:
        return 1.0
    # the Datasets' lab grids may differ in length (a march covers the path plus its window)
    span = float(max(np.nanmax(v) for v in vals) - min(np.nanmin(v) for v in vals))
    return span if span > 0 else 1.0


def _draw_tracks(ax, d, ds, good, color, style, k, legend, several, span) -> None:  # noqa: ANN001
    """The track profiles of one Dataset at the converged phases of the first, arrows at the indenter
    (at most MAX_LEGEND of them, evenly spread)."""
    R, xi0 = float(ds.attrs["R"]), float(ds.attrs["xi0"])
    X = d.X.values / xi0
    every = math.ceil(len(good) / MAX_LEGEND) if good else 1
    for n, i in enumerate(good):
        j = int(np.argmin(np.abs(d.wt.values - float(ds.wt[i]))))
        if failed_mask(d)[j]:
            continue
        u = d.track_displacement.values[j] / R
        if legend:
            label = _phase_title(ds, i) + (f" ({method_label(d)})" if several else "")
            label = label if k == 0 or several else None
        else:
            label = method_label(d) if several and n == 0 else None
        ax.plot(X, u, style, color=color(i), label=label)
        if k == 0 and n % every == 0:
            xc = float(ds.xc[i]) / xi0
            uc = float(np.interp(xc, X, u))
            tail = uc + 0.2 * span
            ax.update_datalim([(xc, tail)])
            ax.annotate(
                "", xy=(xc, uc), xytext=(xc, tail), arrowprops={"arrowstyle": "->", "color": color(i)}
            )


def _hysteresis_arrows(ax, xc, mu, ok, color, arrows: int) -> None:  # noqa: ANN001
    n = mu.size
    for k in range(arrows):
        i = int((k + 0.5) * n / arrows) % n
        j = (i + 1) % n
        if ok[i] and ok[j]:
            ax.annotate(
                "",
                xy=(xc[j], mu[j]),
                xytext=(xc[i], mu[i]),
                arrowprops={"arrowstyle": "-|>", "color": color, "lw": 1.2},
            )


def _loop_label(ds: xr.Dataset, dsl: Sequence[xr.Dataset]) -> str:
    label = ", ".join(
        f"{sym} = {_tidy(np.atleast_1d(ds.attrs[k])[0])}"
        for k, sym in (("Xi", "\u039e"), ("Pi", "\u03a0"))
        if k in ds.attrs
    )
    if len({d.attrs.get("solver_method") for d in dsl}) > 1:
        label = f"{label}, {method_label(ds)}"
    return label


def _mark_failed_loop(ax, pts: np.ndarray, keep_range: bool) -> None:  # noqa: ANN001
    """Hollow grey markers at failed phases: circles in range, triangles at the edge when off the scale
    set by the converged phases (``keep_range``)."""
    lo, hi = ax.get_ylim() if keep_range else (-np.inf, np.inf)
    x, y = pts.T
    label = f"failed phase ({len(x)}), not a solution"
    for marker, sel in (("o", (y >= lo) & (y <= hi)), ("^", y > hi), ("v", y < lo)):
        if sel.any():
            off = " (off the scale)" if marker != "o" else ""
            ax.plot(
                x[sel], np.clip(y[sel], lo, hi), marker, ls="none", mfc="none", mec=FAILED, clip_on=False,
                label=label + off, scaley=not keep_range,
            )  # fmt: skip
            label = "_" + label  # one legend entry
    if keep_range:
        ax.set_ylim(lo, hi)


def plot_hysteresis(datasets: xr.Dataset | Sequence[xr.Dataset], arrows: int = 4):  # noqa: ANN201
    """Ft/Fn against x_c/xi0 over the cycle, with arrows for the direction (paper, Fig. 3).

    The loop is drawn through the converged phases (a gap at a failed one); failed
    phases are hollow grey circles, kept inside the axis range set by the converged ones.
    """
    plt = _plt()
    dsl = [datasets] if isinstance(datasets, xr.Dataset) else list(datasets)
    fig, ax = plt.subplots(figsize=(6.5, 4.5), constrained_layout=True)
    failed_pts = []
    for ds in dsl:
        xc = ds.xc.values / float(ds.attrs["xi0"])
        ok = ~failed_mask(ds)
        mu = np.where(ok, ds.mu.values, np.nan)
        style = "--" if ds.attrs.get("solver_method") == "march" else "-"
        (line,) = ax.plot(np.append(xc, xc[0]), np.append(mu, mu[0]), style, label=_loop_label(ds, dsl))
        _hysteresis_arrows(ax, xc, mu, ok, line.get_color(), arrows)
        failed_pts += [(xc[i], float(ds.mu[i])) for i in np.flatnonzero(~ok)]
    ax.axhline(0.0, color="0.6", lw=0.6)
    if failed_pts:
        _mark_failed_loop(ax, np.array(failed_pts), any((~failed_mask(ds)).any() for ds in dsl))
    gammas = sorted({round(float(ds.attrs["Gamma"]), 6) for ds in dsl})
    ax.set(
        xlabel="x_c / \u03be0",
        ylabel="Ft / Fn",
        title="Friction over a cycle, \u0393 = " + ", ".join(_tidy(g) for g in gammas),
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

    def save(fig, name: str) -> None:  # noqa: ANN001
        path = outdir / f"{name}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)

    cycles = [ds for ds in dsl if ds.recip.covers_cycle()]
    # pressure maps need (x, y) fields: a line contact's (wt, x) fields get no map
    maps = [ds for ds in dsl if "pressure" in ds and "contact" in ds and "y" in ds.dims]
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
