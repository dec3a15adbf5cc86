"""Line figures of a run: the lab-frame track profile (paper, Fig. 1) and the friction loop over a
cycle (paper, Fig. 3). Failed phases are not drawn as solutions: hollow grey markers show where they are.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import xarray as xr

from .failures import failed_mask
from .plot_common import FAILED, _phase_title, _plt, _tidy, groups_label, method_label

#: above this many phases the track figure has a colour bar for wt instead of a legend
MAX_LEGEND = 10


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
