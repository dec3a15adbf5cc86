"""The command line's files: scene files read safely, results written atomically, result files checked.

``BadInput`` is a user error, reported by ``cli.main`` on one line with exit code 2.
"""

from __future__ import annotations

import os
import tempfile
import tomllib
from pathlib import Path

#: larger files are not read as scenes (a result file given to run, say)
MAX_SCENE_BYTES = 16 << 20


class BadInput(Exception):
    """A user error: reported on one line, exit code 2."""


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


def _check_text(path: str) -> None:
    """BadInput unless the scene file is readable UTF-8 text (a binary file gets one line)."""
    p = Path(path)
    if not p.is_file():
        return  # load_scene says so
    try:
        with p.open("rb") as f:
            data = f.read(MAX_SCENE_BYTES + 1)
    except OSError as exc:
        raise BadInput(f"{path}: cannot read the scene file ({exc.strerror or exc})") from exc
    if len(data) > MAX_SCENE_BYTES:
        raise BadInput(f"{path}: over {MAX_SCENE_BYTES >> 20} MiB, too large for a scene file")
    hint = (
        " (a NetCDF result: use spectralrecip show or plot)" if data[:4] in (b"\x89HDF", b"CDF\x01") else ""
    )
    if data[:2] in (b"\xff\xfe", b"\xfe\xff"):
        raise BadInput(f"{path}: UTF-16 text, not UTF-8; save the scene as UTF-8 TOML")
    if b"\x00" in data:
        raise BadInput(f"{path}: a binary file, not a TOML scene{hint}")
    try:
        data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise BadInput(
            f"{path}: not a UTF-8 text file (byte {data[exc.start : exc.start + 1]!r} at offset "
            f"{exc.start}){hint or '; save the scene as UTF-8 TOML'}"
        ) from exc


def _load(path: str | None, cells: float | None):  # noqa: ANN202
    from .scene import load_scene, scene_from_dict, to_toml

    if path is not None:
        _check_text(path)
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
        msg = str(exc).removeprefix(f"scene: {path}: ")
        raise BadInput(f"{path or 'default scene'}: {msg}") from exc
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
