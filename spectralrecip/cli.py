"""Command line: ``spectralrecip run``, ``sweep``, ``plot`` and ``show`` (alias ``info``).

    spectralrecip run [SCENE ...] [-o OUT] [--plot DIR] [--cells N] [-v]
    spectralrecip sweep SWEEP.toml [-o OUT] [--workers N] [--scheduler ADDRESS]
    spectralrecip plot OUT.nc [...] [-o DIR]
    spectralrecip show OUT.nc

The table goes to stdout; progress, log lines (``-v`` INFO, ``-vv`` DEBUG),
warnings and failures to stderr. Exit codes: 0 success, 2 bad input (one line,
no traceback), 1 numerical failure (a phase did not converge, or the contact
reached the domain edge), 130 interrupted (Ctrl-C).
"""

from __future__ import annotations

import argparse
import logging
import os
import sys
import warnings
from pathlib import Path

import numpy as np

from ._version import __version__
from .cli_files import (  # noqa: F401  (re-exported: the command line's names stay importable here)
    MAX_SCENE_BYTES,
    BadInput,
    _check_text,
    _load,
    _open_result,
    _outputs,
    _write_atomic,
)
from .cli_report import (  # noqa: F401  (re-exported)
    COLUMNS,
    _area,
    _cell,
    _energy_line,
    _error_line,
    _header,
    _partial_rows,
    _phases_to_solve,
    _quantity_error,
    _row,
    _summary,
    _table,
    _tidy,
)

log = logging.getLogger(__name__)


class _Progress:
    """Progress of one scene: a tqdm bar on a terminal (off the terminal, the march prints a
    line per cycle on stderr), and the phase solutions so far (kept for an interrupted run)."""

    def __init__(self, label: str, march: bool, what: str = "march cycle") -> None:
        self.label, self.march, self.what = label, march, what
        self.solved: list = []  # PhaseSolution, in the order solved
        self.done, self.total = 0, 0
        self._bar = None

    def __call__(self, i: int, n: int, info) -> None:  # noqa: ANN001 - PhaseSolution or the march's change
        if self.march:
            self.done, self.total = i, n
        else:
            self.solved.append(info)
            self.done, self.total = i + 1, n
        bar = self._open(n, ("cycle" if np.isfinite(info) else "step") if self.march else "phase")
        bar.update(1)
        if self.march:
            if np.isfinite(info):
                bar.set_postfix(change=f"{info:.1e}")
                if bar.disable:
                    print(
                        f"{self.label}: {self.what} {i} (of at most {n}): change {info:.2e}", file=sys.stderr
                    )
        else:
            bar.set_postfix(it=info.iterations, status=info.status)
        if self.done == n:
            self.close()

    def _open(self, n: int, unit: str):  # noqa: ANN202
        if self._bar is None:
            from tqdm import tqdm

            self._bar = tqdm(total=n, desc=self.label, unit=unit, leave=False, disable=None, file=sys.stderr)
        return self._bar

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


def _solve(scene, args: argparse.Namespace, progress: _Progress):  # noqa: ANN001, ANN202
    """solve() with the package's warnings held back: the CLI says them as lines on stderr."""
    from .engine import solve
    from .failures import ConvergenceWarning, ResolutionWarning
    from .validity import ValidityWarning

    log.info("%s: %s, %d phases", progress.label, scene.solver.method, len(scene.wt))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ValidityWarning)
        warnings.simplefilter("ignore", ConvergenceWarning)
        warnings.simplefilter("ignore", ResolutionWarning)
        return solve(scene, threads=args.threads, progress=progress)


def _interrupted(scene, progress: _Progress) -> None:  # noqa: ANN001
    """Ctrl-C: the table of the phases solved so far (stdout), one line on stderr."""
    progress.close()
    if progress.march:
        print(
            f"spectralrecip: {progress.label}: interrupted after {progress.done} "
            + ("cycles of the march" if progress.what == "march cycle" else "periodic sweeps")
            + " (no phase is reported before the last cycle); nothing written",
            file=sys.stderr,
        )
        return
    rows = _partial_rows(scene, progress.solved)
    if rows:
        print(f"== {progress.label}: interrupted, the phases solved so far")
        print("\n".join(_header(scene.units.length) + rows))
    n = _phases_to_solve(scene).size
    during = " (during the error estimate)" if len(rows) == n else ""
    print(
        f"spectralrecip: interrupted after {len(rows)} of {n} phases{during}; {progress.label}: nothing written",
        file=sys.stderr,
    )


def _report(ds, out: Path) -> int:  # noqa: ANN001
    """Print a solved scene's table (stdout) and its warnings and failures (stderr); 1 if failed."""
    from .failures import coarse_text, failure_text
    from .validity import warning_text

    print(f"== {out.stem}: {ds.sizes['wt']} phases, Pi/Xi/Gamma: {_groups(ds)}")
    if "elastic_solid" in ds.attrs:
        print(f"   {ds.attrs['elastic_solid']}")
    print(_summary(ds))
    print(f"wrote {out}")
    if ds.attrs.get("validity_doubtful"):
        text = warning_text(ds.validity_ratio.values, ds.attrs["Gamma"])
        print(f"spectralrecip: warning: {out.stem}: {text}", file=sys.stderr)
    text = coarse_text(ds)
    if text:
        print(f"spectralrecip: warning: {out.stem}: {text}", file=sys.stderr)
    text = failure_text(ds, verb="did not converge")
    if text:
        print(
            f"spectralrecip: numerical failure: {out.stem}: {text}; see status and solver_message in {out}",
            file=sys.stderr,
        )
        return 1
    return 0


def _run(args: argparse.Namespace) -> int:
    from .failures import ContactEdgeError

    scene_paths = args.scene or [None]
    scenes = [_load(p, args.cells) for p in scene_paths]
    outs = _outputs(scene_paths, args.output)
    status, written = 0, []
    for scene, out in zip(scenes, outs, strict=True):
        method = scene.solver.method
        what = "periodic sweep" if method == "periodic" else "march cycle"
        progress = _Progress(out.stem, method in ("march", "periodic"), what)
        try:
            ds = _solve(scene, args, progress)
        except ContactEdgeError as exc:
            print(f"spectralrecip: numerical failure: {out.stem}: {exc}", file=sys.stderr)
            status = 1
            continue
        except KeyboardInterrupt:
            _interrupted(scene, progress)
            return 130
        finally:
            progress.close()
        _write_atomic(ds, out)
        written.append(out)
        status = max(status, _report(ds, out))
    if args.plot and written:  # failed phases are marked in the figures
        from .plot import plot_files

        for path in plot_files(written, args.plot):
            print(f"wrote {path}")
    return status


def _groups(ds) -> str:  # noqa: ANN001
    from .plot import groups_label

    return groups_label(ds)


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


def _sweep(args: argparse.Namespace) -> int:
    """``sweep``: the cases of a sweep file on dask (``sweeps``), cached per case next to OUT."""
    from . import sweeps
    from .sweepfile import read_sweep

    try:
        spec = read_sweep(args.sweep)
        spec.cases()  # every case a valid scene, before any cluster starts
    except ValueError as exc:
        raise BadInput(str(exc)) from None
    out = Path(args.output or Path(args.sweep).with_suffix(".nc").name)
    if out.suffix not in (".nc", ".zarr"):
        raise BadInput(f"-o {out}: the sweep's file must end in .nc (NetCDF) or .zarr")
    if args.workers is not None and args.workers < 1:
        raise BadInput(f"--workers {args.workers}: must be >= 1")
    cache = out.with_name(f"{out.stem}_cases")
    try:
        ds = sweeps.sweep(None, {}, spec=spec, cache=cache, workers=args.workers, scheduler=args.scheduler)
    except OSError as exc:  # no scheduler at ADDRESS, a full disk
        raise BadInput(f"{exc}") from None
    except KeyboardInterrupt:
        done = len(list(cache.glob("case*.nc")))
        print(
            f"spectralrecip: sweep interrupted: {done} cases are in {cache}; the same command resumes",
            file=sys.stderr,
        )
        raise
    sweeps.write(ds, out)
    status = ds["case_status"].values.astype(str).ravel()
    counts = ", ".join(f"{(status == s).sum()} {s}" for s in ("ok", "failed_phases", "error"))
    print(f"{status.size} cases ({counts}); wrote {out} (per-case files in {cache})")
    return 0 if (status == "ok").all() else 1


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="spectralrecip", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    parser.add_argument("-v", "--verbose", action="count", default=0, help="log progress (-vv: debug)")
    common = argparse.ArgumentParser(add_help=False)  # -v also after the command
    common.add_argument("-v", "--verbose", action="count", default=argparse.SUPPRESS, help=argparse.SUPPRESS)
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", parents=[common], help="solve scenes and write NetCDF files")
    run.add_argument("scene", nargs="*", help="scene TOML files (default: the paper's case)")
    run.add_argument("-o", "--output", help="output .nc (one scene) or folder (default: SCENE_NAME.nc here)")
    run.add_argument("--plot", metavar="DIR", help="also write the figures into DIR")
    run.add_argument("--cells", type=float, help="override [grid] cells (cells across 2 a0)")
    run.add_argument("--threads", type=int, default=None, help="FFTW threads")
    run.set_defaults(func=_run)
    sw = sub.add_parser("sweep", parents=[common], help="solve the cases of a sweep file on dask")
    sw.add_argument("sweep", help="sweep TOML file (base scene and [axes])")
    sw.add_argument("-o", "--output", help="output .nc or .zarr (default: SWEEP_NAME.nc here)")
    sw.add_argument(
        "--workers", type=int, help="worker processes of the local cluster (default: one per core)"
    )
    sw.add_argument(
        "--scheduler", metavar="ADDRESS", help="use the dask scheduler at ADDRESS (tcp://host:port)"
    )
    sw.set_defaults(func=_sweep)
    plot = sub.add_parser("plot", parents=[common], help="figures from NetCDF files written by run")
    plot.add_argument("files", nargs="+")
    plot.add_argument("-o", "--output", default="figures", help="folder for the PNG files (default: figures)")
    plot.set_defaults(func=_plot)
    for name in ("show", "info"):
        show = sub.add_parser(name, parents=[common], help="describe a NetCDF file written by run")
        show.add_argument("file")
        show.set_defaults(func=_show)
    return parser


def _log_to_stderr(verbosity: int) -> logging.Handler | None:
    """-v: the package's INFO lines on stderr; -vv: DEBUG. Returns the handler (removed on exit)."""
    if verbosity <= 0:
        return None
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("spectralrecip: %(levelname)s: %(name)s: %(message)s"))
    pkg = logging.getLogger("spectralrecip")
    pkg.addHandler(handler)
    pkg.setLevel(logging.INFO if verbosity == 1 else logging.DEBUG)
    return handler


def _silence_stdout() -> None:
    """Point stdout at the null device, so that the interpreter's last flush of a closed pipe does
    not raise a second time at exit."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # no real file descriptor (a test's captured stdout)
        pass


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``spectralrecip`` command."""
    args = _parser().parse_args(argv)
    handler = _log_to_stderr(args.verbose)
    try:
        return int(args.func(args))
    except BadInput as exc:
        print(f"spectralrecip: bad input: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("spectralrecip: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader went away (e.g. "| head"): stop quietly, as a shell tool does
        _silence_stdout()
        return 141
    finally:
        if handler is not None:
            pkg = logging.getLogger("spectralrecip")
            pkg.removeHandler(handler)
            pkg.setLevel(logging.NOTSET)


if __name__ == "__main__":
    raise SystemExit(main())
