"""Bad input (issue 6, part 3): one clear message naming the key, the value and what is allowed,
before any computation; the CLI exits with code 2, no traceback, an existing output untouched."""

import copy

import pytest

import spectralrecip as sr
from spectralrecip.cli import main

BASE = {
    "material": {"E0": 1.0, "Einf": 11.0, "tau": 5.0, "nu": 0.5},
    "indenter": {"shape": "sphere", "R": 1.0},
    "motion": {"kind": "reciprocating", "xi0": 1.0, "omega": 1.0},
    "load": {"Fn": 0.0186},
    "phases": {"n": 4},
    "grid": {"cells": 8},
}

CASES = [
    # (table.key, value or DELETE, words the message must contain)
    ("material.Einff", 11.0, ["Einff", "did you mean 'Einf'"]),
    ("solver.tolerence", 1e-8, ["tolerence", "did you mean 'tolerance'"]),
    ("grid.Cells", 16, ["Cells", "did you mean 'cells'"]),
    ("materail.E0", 1.0, ["materail", "did you mean 'material'"]),
    ("material.E0", "stiff", ["material.E0", "'stiff'", "must be a number"]),
    ("solver.mirror", "yes", ["solver.mirror", "'yes'", "true or false"]),
    ("phases.n", 4.5, ["phases.n", "4.5", "integer"]),
    ("output.fields", "pressure", ["output.fields", "list of strings"]),
    ("material.E0", float("nan"), ["material.E0", "nan", "finite"]),
    ("load.Fn", float("inf"), ["load.Fn", "inf", "finite"]),
    ("material.E0", 0.0, ["E0", "0.0", "positive"]),
    ("material.Einf", 0.5, ["Einf", "0.5", ">= E0"]),
    ("material.nu", 0.6, ["nu", "0.6", "[0, 0.5]"]),
    ("material.nu", -0.1, ["nu", "-0.1", "[0, 0.5]"]),
    ("material.tau", 0.0, ["tau", "0.0", "positive"]),
    ("motion.omega", -1.0, ["omega", "-1.0", "positive"]),
    ("motion.xi0", -0.5, ["xi0", "-0.5", "positive"]),
    ("load.Fn", 0.0, ["Fn", "0.0", "positive"]),
    ("indenter.R", -1.0, ["R", "-1.0", "positive"]),
    ("phases.wt", [], ["phases", "wt", "non-empty"]),
    ("grid.cells", 6, ["cells = 6", "at least 8"]),
    ("material", "DELETE", ["[material]", "required"]),
    ("material.Einf", "DELETE", ["Einf", "required"]),
    # the tuning options (spectralrecip/tuning.py), one case per rule
    ("solver.step_cells", 0.0, ["step_cells", "0.0", "(0, 8]"]),
    ("solver.step_cells", "one", ["solver.step_cells", "'one'", "must be a number"]),
    ("solver.subcells", 0, ["subcells", "got 0", "[1, 64]"]),
    ("solver.subcells", 2.5, ["solver.subcells", "2.5", "integer"]),
    ("solver.dense_first", -1, ["dense_first", "-1", "[0, 6000]"]),
    ("solver.inexact_tolerance", 1.0, ["inexact_tolerance", "1.0", "[0, 1)"]),
    ("solver.dense_frist", 0, ["dense_frist", "did you mean 'dense_first'"]),
]


def _scene(path, value):
    d = copy.deepcopy(BASE)
    table, _, key = path.partition(".")
    if value == "DELETE":
        if key:
            del d[table][key]
        else:
            del d[table]
    else:
        if table == "phases":
            d["phases"] = {}
        d.setdefault(table, {})[key] = value
    return d


@pytest.mark.parametrize(("path", "value", "words"), CASES, ids=[f"{c[0]}={c[1]!r}" for c in CASES])
def test_bad_scene_message(path, value, words):
    with pytest.raises(ValueError) as info:
        sr.load_scene(_scene(path, value))
    message = str(info.value)
    for w in words:
        assert w in message, (w, message)


def test_explicit_grid_too_coarse_or_too_small():
    d = copy.deepcopy(BASE)
    a0 = sr.load_scene(d).a0
    d["grid"] = {"n": 21, "dx": a0 / 3}
    with pytest.raises(ValueError, match="cells across the contact diameter"):
        sr.load_scene(d)
    d["grid"] = {"n": 3, "dx": a0 / 8}
    with pytest.raises(ValueError, match="half-width"):
        sr.load_scene(d)


def test_cli_bad_scene_exit_2_no_traceback_output_untouched(tmp_path, capsys):
    out = tmp_path / "s.nc"
    out.write_bytes(b"previous result")
    for path, value, _ in CASES[:6]:
        text = sr.scene.to_toml(_scene(path, value))
        scene = tmp_path / "s.toml"
        scene.write_text(text)
        assert main(["run", str(scene), "-o", str(out)]) == 2
        err = capsys.readouterr().err
        assert "bad input" in err and "Traceback" not in err and err.count("\n") == 1
        assert out.read_bytes() == b"previous result"


def test_cli_malformed_toml(tmp_path, capsys):
    scene = tmp_path / "m.toml"
    scene.write_text("[material\nE0 = 1\n")
    assert main(["run", str(scene), "-o", str(tmp_path / "m.nc")]) == 2
    assert "not valid TOML" in capsys.readouterr().err


@pytest.mark.parametrize("command", ["plot", "show"])
def test_cli_non_netcdf_and_foreign_files(tmp_path, capsys, command):
    import xarray as xr

    text = tmp_path / "notes.nc"
    text.write_text("not a netcdf file")
    foreign = tmp_path / "foreign.nc"
    xr.Dataset({"a": ("x", [1.0, 2.0])}).to_netcdf(foreign, engine="netcdf4")
    for f, words in (
        (text, "not a readable NetCDF"),
        (foreign, "not written by spectralrecip"),
        (tmp_path / "missing.nc", "no such file"),
    ):
        assert main([command, str(f)]) == 2
        err = capsys.readouterr().err
        assert words in err and "Traceback" not in err, err
