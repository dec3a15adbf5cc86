"""The command line and the figures as a new user meets them (issue 10, part 2)."""

from __future__ import annotations

import logging
import re
import tomllib

import numpy as np
import pytest
import xarray as xr

import spectralrecip as sr
from spectralrecip import contact_operator
from spectralrecip.cli import main
from spectralrecip.plot import phase_label, plot_pressure, plot_sliding_comparison, plot_track
from spectralrecip.units import combine, parse

from .conftest import make_scene

ROW = re.compile(r"^\s*-?\d+\.\d{4}\s")


def _write(tmp_path, scene: sr.Scene, name: str = "s.toml"):
    path = tmp_path / name
    path.write_text(scene.text)
    return path


def _quick(**kw) -> sr.Scene:
    d = tomllib.loads(make_scene(**kw).text)
    d["solver"]["error_estimate"] = False
    return sr.scene_from_dict(d)


def _paper(n_phases: int, cells: float, fields: tuple[str, ...] = ()) -> sr.Scene:
    """The paper's scene file as shipped (units R, E0*R^2, 1/omega), fewer phases and cells."""
    d = tomllib.loads(sr.load_scene().text)
    d["phases"] = {"n": n_phases}
    d["grid"]["cells"] = cells
    d["output"] = {"fields": list(fields)}
    d["solver"]["error_estimate"] = False
    return sr.scene_from_dict(d, text=sr.scene.to_toml(d))


def test_version(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr().out.strip() == f"spectralrecip {sr.__version__}"


def test_table_has_units_and_status_and_goes_to_stdout(tmp_path, capsys):
    path = _write(tmp_path, _paper(8, 8))
    assert main(["run", str(path), "-o", str(tmp_path / "s.nc")]) == 0
    out, err = capsys.readouterr()
    lines = out.splitlines()
    head = next(i for i, ln in enumerate(lines) if ln.split()[:1] == ["wt/pi"])
    assert lines[head].split()[-1] == "status"
    assert lines[head + 1].split() == ["[-]", "[-]", "[-]", "[R]", "[R^2]", "[-]"]  # the scene's length is R
    rows = [ln for ln in lines if ROW.match(ln)]
    assert len(rows) == 8 and all(r.split()[6] == "converged" for r in rows)
    assert sum("(mirrored)" in r for r in rows) == 4
    # the paper's case is doubtful by the constant-shape check: said on stderr, not in the table
    assert "constant-shape" in err and "constant-shape" not in out
    assert not any(ln.split()[:1] == ["wt/pi"] for ln in err.splitlines())  # the table's header


def test_units_are_simplified():
    assert combine(("E0*R^2", 1), ("R", -2)) == "E0"
    assert combine(("R", 1), ("1/omega", -1)) == "R*omega"
    assert combine(("N", 1), ("mm", -2)) == "N/mm^2"
    assert combine(("kg m/s^2", 1), ("m", -2)) == "kg/(m*s^2)"
    assert combine(("m", 1), ("m", -1)) == "1"
    assert parse("E0/(1-nu^2)") is None  # not a product of powers: kept verbatim
    assert combine(("E0/(1-nu^2)", 1), ("R", -2)) == "(E0/(1-nu^2))/R^2"
    with pytest.warns(sr.ValidityWarning):
        ds = sr.solve(_paper(8, 8, ("pressure",)))
    assert ds.pressure.attrs["units"] == "E0"  # force E0*R^2 over length R squared
    assert ds.velocity.attrs["units"] == "R*omega"  # was 'R/1/omega'
    assert ds.contact_area.attrs["units"] == "R^2"


def test_ctrl_c_keeps_the_solved_phases_and_exits_130(tmp_path, capsys, monkeypatch):
    # the Hertz-like start: the spy counts contact solves, and a nested start adds its own
    d = tomllib.loads(_quick(n_phases=8, cells=12, fields=[]).text)
    d["solver"]["initial"] = "hertz"
    scene = sr.scene_from_dict(d)
    full = sr.solve(scene)  # the same phases, not interrupted
    real, calls = contact_operator.solve_phase, []

    def interrupted_at_third(*args, **kw):  # noqa: ANN002, ANN003
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(*args, **kw)

    monkeypatch.setattr(contact_operator, "solve_phase", interrupted_at_third)
    path = _write(tmp_path, scene)
    assert main(["run", str(path), "-o", str(tmp_path / "s.nc")]) == 130
    out, err = capsys.readouterr()
    assert err.strip().splitlines() == ["spectralrecip: interrupted after 2 of 4 phases; s: nothing written"]
    rows = [ln for ln in out.splitlines() if ROW.match(ln)]
    assert len(rows) == 2
    for row, i in zip(rows, (0, 1), strict=True):
        cols = row.split()
        assert float(cols[0]) == pytest.approx(float(full.wt[i]) / np.pi, abs=1e-4)
        assert float(cols[2]) == pytest.approx(float(full.mu[i]), abs=2e-6)
        assert float(cols[3]) == pytest.approx(float(full.penetration[i]), rel=1e-5)
        assert cols[6] == "converged"
    assert not (tmp_path / "s.nc").exists()
    assert not list(tmp_path.glob("*.part"))


def test_the_march_shows_its_progress(tmp_path, capsys):
    d = tomllib.loads(make_scene(n_phases=4, cells=8, fields=[]).text)
    d["solver"].update(method="march", error_estimate=False, max_cycles=2)
    path = tmp_path / "m.toml"
    path.write_text(sr.scene.to_toml(d))
    assert main(["run", str(path), "-o", str(tmp_path / "m.nc")]) == 1  # two cycles: not periodic yet
    out, err = capsys.readouterr()
    cycles = re.findall(r"m: march cycle (\d) \(of at most 2\): change", err)
    assert cycles == ["1", "2"]
    assert "march cycle" not in out


@pytest.mark.parametrize("flag, level", [("-v", "INFO"), ("-vv", "DEBUG")])
def test_verbose_logs_to_stderr(tmp_path, capsys, flag, level):
    path = _write(tmp_path, _quick(wt=[0.0, 0.25 * np.pi], cells=8))
    assert main(["run", str(path), "-o", str(tmp_path / "s.nc"), flag]) == 0
    out, err = capsys.readouterr()
    assert re.search(r"spectralrecip: INFO: spectralrecip\.engine: time-parametric solve: 2 phases", err)
    per_phase = re.findall(r"DEBUG: spectralrecip\.engine: phase \d/2, wt/pi = [-\d.]+: converged", err)
    assert len(per_phase) == (2 if level == "DEBUG" else 0)
    assert "INFO" not in out
    assert logging.getLogger("spectralrecip").handlers == []  # removed on exit
    assert main(["-v", "show", str(tmp_path / "s.nc")]) == 0  # -v before the command too


def test_quiet_by_default(tmp_path, capsys):
    path = _write(tmp_path, _quick(wt=[0.0], cells=8))
    assert main(["run", str(path), "-o", str(tmp_path / "s.nc")]) == 0
    assert "INFO" not in capsys.readouterr().err


@pytest.mark.parametrize(
    "content, says",
    [
        (b"\x00\x01\x02binary\xff" * 20, "a binary file, not a TOML scene"),
        ("[material]\nE0 = 1 # \u00e9\n".encode("latin-1"), "not a UTF-8 text file"),
        (b"\x89HDF\r\n\x1a\n" + bytes(range(256)), "a NetCDF result: use spectralrecip show or plot"),
        ("[material]\nE0 = 1\n".encode("utf-16"), "UTF-16 text, not UTF-8"),
    ],
)
def test_binary_or_undecodable_scene_is_one_line(tmp_path, capsys, content, says):
    path = tmp_path / "bad.toml"
    path.write_bytes(content)
    assert main(["run", str(path), "-o", str(tmp_path / "x.nc")]) == 2
    out, err = capsys.readouterr()
    assert err.count("\n") == 1 and err.startswith("spectralrecip: bad input: ") and says in err
    assert "Traceback" not in err and not (tmp_path / "x.nc").exists()


def test_unreadable_scene_is_one_line(tmp_path, capsys, monkeypatch):
    path = _write(tmp_path, _quick(wt=[0.0], cells=8))
    import pathlib

    def denied(self, *args, **kw):  # noqa: ANN001, ANN002, ANN003, ANN202
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(pathlib.Path, "open", denied)
    assert main(["run", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "cannot read the scene file (Permission denied)" in err


def test_phase_titles_are_round():
    assert phase_label(6.123e-17) == "\u03c9t = 0"
    assert phase_label(-1e-17) == "\u03c9t = 0"
    assert phase_label(np.pi * (1 + 1e-15)) == "\u03c9t = \u03c0"
    assert phase_label(-0.36 * np.pi) == "\u03c9t = \u22120.36\u03c0"
    assert phase_label(0.123456 * np.pi) == "\u03c9t = 0.123\u03c0"


def _titles(fig) -> list[str]:  # noqa: ANN001
    return [ax.get_title() for ax in fig.axes if ax.get_title()]


def test_pressure_maps_in_rows_of_at_most_five_with_round_ticks():
    wt = np.linspace(-np.pi / 2, np.pi / 2, 10)
    ds = sr.solve(_quick(wt=wt, cells=8, fields=["pressure", "contact"]))
    fig = plot_pressure(ds, wt=wt)
    panels = [ax for ax in fig.axes if ax.get_title()]
    assert len(panels) == 10
    grid = {(ax.get_subplotspec().rowspan.start, ax.get_subplotspec().colspan.start) for ax in panels}
    assert max(c for _, c in grid) + 1 <= 5 and max(r for r, _ in grid) + 1 == 2
    assert all("e-" not in t and "-0" not in t for t in _titles(fig))
    cbar = [ax for ax in fig.axes if ax.get_ylabel() == "p / E0*"]
    ticks = np.asarray(cbar[0].get_yticks())
    ticks = ticks[(ticks > 0) & (ticks <= cbar[0].get_ylim()[1])]
    step = float(np.min(np.diff(ticks)))
    mantissa = step / 10 ** np.floor(np.log10(step))
    assert any(np.isclose(mantissa, m) for m in (1, 2, 2.5, 5))
    assert np.allclose(ticks / step, np.round(ticks / step))


def test_sliding_title_at_a_dead_point_speed_is_zero():
    scene = _quick(wt=[-0.5 * np.pi], cells=8, fields=["pressure", "contact"])
    recip = sr.solve(scene)
    v_dead = abs(float(recip.velocity[0]))
    assert 0 < v_dead < 1e-15  # cos(-pi/2) in floating point
    slide = sr.solve(_quick(sliding_v=v_dead, cells=8, fields=["pressure", "contact"]))
    titles = _titles(plot_sliding_comparison(recip, [slide]))
    assert "sliding, v = 0" in titles and not any("e-" in t for t in titles)


def test_many_phase_track_has_a_colour_bar_not_a_long_legend():
    ds = sr.solve(_quick(n_phases=16, cells=12, track=True, fields=[]))
    assert bool(ds.converged.all())  # a failed phase adds a legend entry of its own
    fig = plot_track(ds)
    assert len(fig.axes) == 2 and fig.axes[1].get_ylabel() == "\u03c9t / \u03c0"
    assert fig.axes[0].get_legend() is None
    few = plot_track(ds, wt=ds.wt.values[:4])
    assert len(few.axes) == 1 and len(few.axes[0].get_legend().get_texts()) == 4


def test_run_writes_figures_even_with_failed_phases(tmp_path, capsys):
    d = tomllib.loads(make_scene(wt=[-0.45 * np.pi, 0.0], cells=8, track=True).text)
    d["solver"].update(max_iterations=1, error_estimate=False)
    path = tmp_path / "f.toml"
    path.write_text(sr.scene.to_toml(d))
    assert main(["run", str(path), "-o", str(tmp_path / "f.nc"), "--plot", str(tmp_path / "figs")]) == 1
    capsys.readouterr()
    assert sorted(p.name for p in (tmp_path / "figs").glob("*.png")) == ["f_pressure.png", "f_track.png"]
    assert not xr.load_dataset(tmp_path / "f.nc").recip.all_converged()


def test_a_huge_file_is_not_read_as_a_scene(tmp_path, capsys):
    path = tmp_path / "big.toml"
    with path.open("wb") as f:
        f.truncate((16 << 20) + 10)  # sparse: cheap to make
    assert main(["run", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "too large for a scene file" in err


def test_track_of_datasets_with_lab_grids_of_different_lengths():
    """The time-parametric and march tracks of one scene have lab grids of different lengths (the
    march covers its window beyond the path): drawn together, and the vertical range spans both."""
    ds = sr.solve(_quick(n_phases=4, cells=8, track=True, fields=[]))
    shorter = ds.isel(X=slice(3, -3))
    shorter["track_displacement"] = shorter.track_displacement * 2.0  # a larger span, on fewer points
    fig = plot_track([ds, shorter])
    lo, hi = fig.axes[0].get_ylim()
    R = float(ds.attrs["R"])
    assert (
        abs(hi - lo)
        >= 0.99 * float(np.nanmax(shorter.track_displacement) - np.nanmin(ds.track_displacement)) / R
    )


def test_a_closed_pipe_ends_quietly(tmp_path):
    """`spectralrecip show OUT.nc | head -0`: the reader has gone before the summary is written; the
    command stops with 141 (128 + SIGPIPE, as shell tools) and no traceback."""
    import subprocess
    import sys

    path = tmp_path / "h.toml"
    d = tomllib.loads(_quick(Einf=1.0, wt=[0.0], cells=8, fields=()).text)
    path.write_text(sr.scene.to_toml(d))
    assert main(["run", str(path), "-o", str(tmp_path / "h.nc")]) == 0
    cmd = [
        sys.executable,
        "-c",
        "import sys; from spectralrecip.cli import main; sys.exit(main(sys.argv[1:]))",
    ]
    proc = subprocess.Popen(
        [*cmd, "show", str(tmp_path / "h.nc")], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    proc.stdout.close()  # the reader goes away before anything is written
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 141, err
    assert "Traceback" not in err
