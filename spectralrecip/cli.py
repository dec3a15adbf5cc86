"""Command line: ``spectralrecip run``, ``plot`` and ``show`` (alias ``info``).

    spectralrecip run [SCENE ...] [-o OUT] [--plot DIR] [--cells N]
    spectralrecip plot OUT.nc [...] [-o DIR]
    spectralrecip show OUT.nc

Exit codes: 0 success, 2 bad input (one line, no traceback), 1 numerical
failure (a phase did not converge, or the contact reached the domain edge).
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
import tempfile
import tomllib
import warnings
from collections import Counter
from pathlib import Path

import numpy as np


class BadInput(Exception):
    """A user error: reported on one line, exit code 2."""


def _summary(ds) -> str:  # noqa: ANN001 - an xarray.Dataset
    xi0 = ds.attrs.get("xi0", np.nan)
    lines = [
        f"{'wt/pi':>8} {'xc/xi0':>8} {'mu':>10} {'penetration':>12} {'contact_area':>13} {'iter':>5} converged"
    ]
    for i in range(ds.sizes["wt"]):
        r = ds.isel(wt=i)
        lines.append(
            f"{float(r.wt) / np.pi:8.4f} {float(r.xc) / xi0:8.4f} {float(r.mu):10.6f} "
            f"{float(r.penetration):12.5e} {float(r.contact_area):13.5e} {int(r.iterations):5d} "
            f"{'yes' if bool(r.converged) else 'NO'}{' (mirrored)' if bool(r.get('mirrored', False)) else ''}"
        )
    solved = ds.attrs.get("phases_solved", ds.sizes["wt"])
    if "mu_error" in ds:
        lines.append(
            f"mu error ~ {float(ds.mu_error.max()):.1e} (penetration ~ {float(ds.penetration_error.max()):.1e}, "
            f"contact area ~ {float(ds.contact_area_error.max()):.1e}), run time {ds.attrs['run_time']:.2f} s"
        )
    lines.append(f"run time {ds.attrs['run_time']:.2f} s, {ds.sizes['wt']} phases ({solved} solved)")
    if ds.recip.covers_cycle():
        W = ds.recip.dissipated_energy()
        lines.append(
            f"dissipated energy per cycle W = {W:.6e} (W/(Fn xi0) = {W / (ds.attrs['Fn'] * xi0):.6e})"
        )
    return "\n".join(lines)


def _write_atomic(ds, out: Path) -> None:  # noqa: ANN001
    """Write to a temporary file in the target folder, then rename: never a half file."""
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".part", dir=out.parent)
    os.close(fd)
    try:
        ds.to_netcdf(tmp, engine="netcdf4")
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes it private; give it the usual mode
        os.replace(tmp, out)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _load(path: str | None, cells: float | None):  # noqa: ANN202
    from .scene import load_scene, scene_from_dict, to_toml

    try:
        scene = load_scene(path)
        if cells is not None:
            d = tomllib.loads(scene.text)
            grid = d.setdefault("grid", {})
            if "n" in grid or "dx" in grid:
                raise ValueError("--cells: the scene fixes n and dx in [grid]")
            grid["cells"] = cells
            scene = scene_from_dict(d, text=to_toml(d))
    except ValueError as exc:
        raise BadInput(f"{path or 'default scene'}: {exc}") from exc
    return scene


def _outputs(scenes: list[str | None], output: str | None) -> list[Path]:
    names = [Path(s).stem if s else "putignano2016" for s in scenes]
    if len(scenes) == 1 and output and output.endswith(".nc"):
        return [Path(output)]
    folder = Path(output) if output else Path(".")
    if folder.suffix == ".nc":
        raise BadInput("-o: with several scenes, give a folder, not a .nc file")
    if len(set(names)) != len(names):
        raise BadInput("two scenes have the same name; their outputs would collide")
    return [folder / f"{n}.nc" for n in names]


def _progress(total_label: str):  # noqa: ANN202
    from tqdm import tqdm

    bar: dict[str, object] = {}

    def update(i: int, n: int, sol) -> None:  # noqa: ANN001
        if "bar" not in bar:
            bar["bar"] = tqdm(total=n, desc=total_label, unit="phase", leave=False, disable=None)
        b = bar["bar"]
        b.update(1)
        b.set_postfix(it=sol.iterations, ok=sol.converged)
        if i == n - 1:
            b.close()

    return update


def _run(args: argparse.Namespace) -> int:
    from .engine import ContactEdgeError, solve
    from .validity import ValidityWarning, warning_text

    scene_paths = args.scene or [None]
    scenes = [_load(p, args.cells) for p in scene_paths]
    outs = _outputs(scene_paths, args.output)
    status = 0
    for scene, out in zip(scenes, outs, strict=True):
        try:
            with warnings.catch_warnings():  # said below, as a CLI line
                warnings.simplefilter("ignore", ValidityWarning)
                ds = solve(scene, threads=args.threads, progress=_progress(out.stem))
        except ContactEdgeError as exc:
            print(f"spectralrecip: numerical failure: {out.stem}: {exc}", file=sys.stderr)
            status = 1
            continue
        _write_atomic(ds, out)
        print(f"== {out.stem}: {ds.sizes['wt']} phases, Pi/Xi/Gamma: {_groups(ds)}")
        print(_summary(ds))
        print(f"wrote {out}")
        if ds.attrs.get("validity_doubtful"):
            print(
                f"spectralrecip: warning: {out.stem}: {warning_text(ds.validity_ratio.values, ds.attrs['Gamma'])}"
            )
        if not ds.recip.all_converged():
            failed = ~ds.converged.values
            bad = ds.wt.values[failed]
            reasons = ", ".join(f"{k}: {v}" for k, v in Counter(ds.status.values[failed]).items())
            print(
                f"spectralrecip: numerical failure: {out.stem}: {bad.size} phase(s) did not converge "
                f"({reasons}; wt/pi = {np.round(bad / np.pi, 4).tolist()}); see status and solver_message "
                f"in {out}",
                file=sys.stderr,
            )
            status = 1
    if args.plot and status == 0:
        from .plot import plot_files

        for path in plot_files(outs, args.plot):
            print(f"wrote {path}")
    return status


def _groups(ds) -> str:  # noqa: ANN001
    from .plot import groups_label

    return groups_label(ds)


def _open_result(path: str):  # noqa: ANN202
    """Open a NetCDF file written by ``run``, or raise BadInput saying why it is not one."""
    import xarray as xr

    if not Path(path).is_file():
        raise BadInput(f"no such file {path!r}")
    try:
        ds = xr.open_dataset(path, engine="netcdf4")
    except (OSError, ValueError) as exc:
        raise BadInput(f"{path}: not a readable NetCDF file ({exc})") from exc
    missing = [v for v in ("mu", "penetration", "converged") if v not in ds]
    if missing or "scene" not in ds.attrs:
        ds.close()
        raise BadInput(
            f"{path}: not written by spectralrecip run (no {', '.join(missing) or 'scene attribute'})"
        )
    return ds


def _plot(args: argparse.Namespace) -> int:
    from .plot import plot_files

    for f in args.files:
        _open_result(f).close()
    for path in plot_files(args.files, args.output):
        print(f"wrote {path}")
    return 0


def _show(args: argparse.Namespace) -> int:
    ds = _open_result(args.file)
    with ds:
        print(ds)
        print()
        print(_summary(ds))
        print("\nscene:\n" + ds.attrs.get("scene", "(none)"))
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``spectralrecip`` command."""
    parser = argparse.ArgumentParser(prog="spectralrecip", description=__doc__.splitlines()[0])
    parser.add_argument("-v", "--verbose", action="store_true", help="log progress")
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="solve scenes and write NetCDF files")
    run.add_argument("scene", nargs="*", help="scene TOML files (default: the paper's case)")
    run.add_argument("-o", "--output", help="output .nc (one scene) or folder (default: SCENE_NAME.nc here)")
    run.add_argument("--plot", metavar="DIR", help="also write the figures into DIR")
    run.add_argument("--cells", type=float, help="override [grid] cells (cells across 2 a0)")
    run.add_argument("--threads", type=int, default=None, help="FFTW threads")
    run.set_defaults(func=_run)
    plot = sub.add_parser("plot", help="figures from NetCDF files written by run")
    plot.add_argument("files", nargs="+")
    plot.add_argument("-o", "--output", default="figures", help="folder for the PNG files (default: figures)")
    plot.set_defaults(func=_plot)
    for name in ("show", "info"):
        show = sub.add_parser(name, help="describe a NetCDF file written by run")
        show.add_argument("file")
        show.set_defaults(func=_show)
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING)
    try:
        return int(args.func(args))
    except BadInput as exc:
        print(f"spectralrecip: bad input: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
