"""Scene parsing and validation: one case per rule."""

import copy
from pathlib import Path

import numpy as np
import pytest

import spectralrecip as sr

ROOT = Path(__file__).resolve().parents[1]

BASE = {
    "material": {"E0": 1.0, "Einf": 11.0, "tau": 5.0, "nu": 0.5},
    "indenter": {"shape": "sphere", "R": 1.0},
    "motion": {"kind": "reciprocating", "xi0": 1.0, "omega": 1.0},
    "load": {"Fn": 0.0186},
}


def _with(path, value):
    d = copy.deepcopy(BASE)
    table, key = path.split(".")
    d.setdefault(table, {})[key] = value
    return d


def test_embedded_scene_is_the_cases_file():
    embedded = (ROOT / "spectralrecip" / "data" / "putignano2016.toml").read_text()
    assert (ROOT / "cases" / "putignano2016.toml").read_text() == embedded
    scene = sr.load_scene()
    assert scene.text == embedded
    assert scene.material.Einf / scene.material.E0 == pytest.approx(11.0)
    assert scene.Fn / (scene.indenter.R**2 * scene.material.reduced(scene.material.E0)) == pytest.approx(
        0.014
    )
    assert len(scene.wt) == 64 and scene.wt[0] == pytest.approx(-np.pi / 2)


def test_defaults_and_groups():
    scene = sr.load_scene(BASE)
    n, dx = scene.grid.resolve(scene.a0)
    assert n % 2 == 1 and 2 * scene.a0 / dx == pytest.approx(32)
    assert "[material]" in scene.text


def test_creep_list():
    d = copy.deepcopy(BASE)
    d["material"] = {"Einf": 10.0, "nu": 0.4, "creep": [{"C": 0.5, "tau": 1.0}, {"C": 0.2, "tau": 10.0}]}
    m = sr.load_scene(d).material
    assert m.E0 == pytest.approx(1 / (0.1 + 0.7))
    assert m.tau == (1.0, 10.0)


def test_sliding_scene_has_one_phase():
    d = copy.deepcopy(BASE)
    d["motion"] = {"kind": "sliding", "v": 2.0}
    assert sr.load_scene(d).wt == (0.0,)


@pytest.mark.parametrize(
    ("path", "value", "match"),
    [
        ("material.E0", -1.0, "E0"),
        ("material.Einf", 0.5, "Einf"),
        ("material.tau", 0.0, "tau"),
        ("material.nu", 0.7, "nu"),
        ("material.G", 1.0, "unknown"),
        ("indenter.shape", "cone", "shape"),
        ("indenter.R", 0.0, "R"),
        ("motion.kind", "spin", "kind"),
        ("motion.xi0", -1.0, "xi0"),
        ("motion.omega", 0.0, "omega"),
        ("load.Fn", 0.0, "Fn"),
        ("phases.n", 0, "phases"),
        ("phases.dt", 1, "phases"),
        ("grid.cells", 2, "cells"),
        ("grid.half_width", 0.2, "half_width"),
        ("grid.n", 10, "n"),
        ("solver.tolerance", 0.5, "tolerance"),
        ("solver.max_iterations", 0, "max_iterations"),
        ("output.fields", ["stress"], "fields"),
        ("output.track", "yes", "track"),
        ("colour.red", 1, "unknown table"),
    ],
)
def test_bad_input(path, value, match):
    with pytest.raises(ValueError, match=match):
        sr.load_scene(_with(path, value))


def test_missing_table_and_file(tmp_path):
    d = copy.deepcopy(BASE)
    del d["load"]
    with pytest.raises(ValueError, match="load"):
        sr.load_scene(d)
    with pytest.raises(ValueError, match="no such file"):
        sr.load_scene(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[material\nE0 = ")
    with pytest.raises(ValueError, match="TOML"):
        sr.load_scene(bad)


def test_scene_from_python_objects_records_its_toml():
    scene = sr.Scene(
        material=sr.Material.standard(1.0, 11.0, 5.0, 0.5),
        indenter=sr.Sphere(R=1.0),
        motion=sr.Reciprocating(xi0=1.0, omega=1.0),
        Fn=0.0186,
        wt=[0.0, 0.5],
    )
    back = sr.load_scene(__import__("tomllib").loads(scene.text))
    assert back.material == scene.material and back.wt == scene.wt and back.Fn == scene.Fn


def test_sliding_at_rest_is_relaxed_hertz():
    d = copy.deepcopy(BASE)
    d["motion"] = {"kind": "sliding", "v": 0.0}
    d["grid"] = {"cells": 16}
    ds = sr.solve(sr.load_scene(d))
    H = sr.hertz(0.0186, 1.0, 1.0 / 0.75)
    assert float(ds.penetration[0]) == pytest.approx(H.delta, rel=2e-3)


def test_path_scene_round_trips_its_toml():
    d = copy.deepcopy(BASE)
    d["motion"] = {
        "kind": "path",
        "period": 2.0,
        "t": [0.0, 0.5, 1.0, 1.5],
        "xc": [0, 1, 0, -1],
        "yc": [0, 0.2, 0, -0.2],
    }
    d["solver"] = {"method": "march"}
    scene = sr.load_scene(d)
    back = sr.Scene(**{**scene.__dict__, "text": ""})
    assert sr.load_scene(__import__("tomllib").loads(back.text)).motion == scene.motion
    assert float(scene.motion.yc(0.5 * np.pi)) == pytest.approx(0.2)


def test_tuning_options_round_trip_and_default_to_the_documented_constants():
    """[solver] step_cells, subcells, dense_first, inexact_tolerance (spectralrecip/tuning.py): a scene
    without them has the documented defaults and writes none of them; set, they survive the TOML."""
    import dataclasses
    import tomllib

    from spectralrecip import tuning

    plain = sr.load_scene(copy.deepcopy(BASE))
    expected = {
        "step_cells": tuning.STEP_CELLS,
        "subcells": tuning.SUBCELLS,
        "dense_first": tuning.DENSE_FIRST,
        "inexact_tolerance": tuning.INEXACT_TOLERANCE,
    }
    assert {k: getattr(plain.solver, k) for k in expected} == expected
    assert not set(expected) & set(tomllib.loads(plain.to_toml())["solver"])
    d = copy.deepcopy(BASE)
    d["solver"] = {"step_cells": 0.5, "subcells": 4, "dense_first": 0, "inexact_tolerance": 0.0}
    scene = sr.load_scene(d)
    back = sr.load_scene(tomllib.loads(dataclasses.replace(scene, text="").to_toml()))
    assert back.solver == scene.solver and back.solver.subcells == 4 and back.solver.dense_first == 0
