"""Command line: ``spectralrecip run [SCENE] [-o OUT.nc]`` and ``spectralrecip show OUT.nc``.

Exit codes: 0 success, 2 bad input (one line, no traceback), 1 numerical
failure (a phase did not converge, or the contact reached the domain edge).
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
import tempfile
from pathlib import Path

import numpy as np


def _summary(ds) -> str:
    xi0 = ds.attrs.get("xi0", np.nan)
    lines = [
        f"{'wt/pi':>8} {'xc/xi0':>8} {'mu':>10} {'penetration':>12} {'contact_area':>13} {'iter':>5} converged"
    ]
    for i in range(ds.sizes["wt"]):
        r = ds.isel(wt=i)
        lines.append(
            f"{float(r.wt) / np.pi:8.4f} {float(r.xc) / xi0:8.4f} {float(r.mu):10.6f} "
            f"{float(r.penetration):12.5e} {float(r.contact_area):13.5e} {int(r.iterations):5d} "
            f"{'yes' if bool(r.converged) else 'NO'}"
        )
    lines.append(f"run time {ds.attrs['run_time']:.2f} s, {ds.sizes['wt']} phases")
    if ds.recip.covers_cycle():
        W = ds.recip.dissipated_energy()
        lines.append(
            f"dissipated energy per cycle W = {W:.6e} (W/(Fn xi0) = {W / (ds.attrs['Fn'] * xi0):.6e})"
        )
    return "\n".join(lines)


def _write_atomic(ds, out: Path) -> None:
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


def _run(args: argparse.Namespace) -> int:
    from .engine import ContactEdgeError, solve
    from .scene import load_scene

    try:
        scene = load_scene(args.scene)
    except ValueError as exc:
        print(f"spectralrecip: bad input: {exc}", file=sys.stderr)
        return 2
    name = Path(args.scene).stem if args.scene else "putignano2016"
    out = Path(args.output) if args.output else Path(f"{name}.nc")
    try:
        ds = solve(scene, threads=args.threads)
    except ContactEdgeError as exc:
        print(f"spectralrecip: numerical failure: {exc}", file=sys.stderr)
        return 1
    _write_atomic(ds, out)
    print(_summary(ds))
    print(f"wrote {out}")
    if not ds.recip.all_converged():
        bad = ds.wt.values[~ds.converged.values]
        print(
            f"spectralrecip: numerical failure: {bad.size} phase(s) did not converge "
            f"(wt/pi = {np.round(bad / np.pi, 4).tolist()}); see solver_message in {out}",
            file=sys.stderr,
        )
        return 1
    return 0


def _show(args: argparse.Namespace) -> int:
    import xarray as xr

    try:
        ds = xr.open_dataset(args.file)
    except (OSError, ValueError) as exc:
        print(f"spectralrecip: bad input: cannot open {args.file}: {exc}", file=sys.stderr)
        return 2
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
    run = sub.add_parser("run", help="solve a scene and write a NetCDF file")
    run.add_argument("scene", nargs="?", default=None, help="scene TOML (default: the paper's case)")
    run.add_argument("-o", "--output", help="output NetCDF (default: SCENE_NAME.nc)")
    run.add_argument("--threads", type=int, default=None, help="FFTW threads")
    run.set_defaults(func=_run)
    show = sub.add_parser("show", help="describe a NetCDF file written by run")
    show.add_argument("file")
    show.set_defaults(func=_show)
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING)
    return int(args.func(args))


if __name__ == "__main__":
    raise SystemExit(main())
