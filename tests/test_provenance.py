"""Issue 10, part 2: what a Dataset records is the scene that was solved, however it was built.

- ``attrs["scene"]`` is written from the Scene's values (also after ``dataclasses.replace``), the
  file as read is kept under ``attrs["scene_file_text"]`` only while it describes the scene;
- every check runs when a Scene is built, by ``dataclasses.replace`` too, with the messages of a
  scene file;
- one tolerance, ``scene.PHASE_TOLERANCE``, decides when two phases are the same phase.
"""

import copy
import dataclasses
import tomllib

import numpy as np
import pytest

import spectralrecip as sr
from spectralrecip.phases import mirror_sources
from spectralrecip.scene import PHASE_TOLERANCE, Grid, Output, Units

BASE = {
    "material": {"E0": 1.0, "Einf": 11.0, "tau": 5.0, "nu": 0.5},
    "indenter": {"shape": "sphere", "R": 1.0},
    "motion": {"kind": "reciprocating", "xi0": 1.0, "omega": 1.0},
    "load": {"Fn": 0.0186},
    "phases": {"wt": [0.0]},
    "grid": {"cells": 12},
    "solver": {"error_estimate": False},
}
FILE_TEXT = """# a scene file with comments, which attrs["scene_file_text"] keeps verbatim
[material]
E0 = 1.0    # relaxed
Einf = 11.0
tau = 5.0
nu = 0.5

[indenter]
shape = "sphere"
R = 1.0

[motion]
kind = "reciprocating"
xi0 = 1.0
omega = 1.0

[load]
Fn = 0.0186

[phases]
wt = [0.0]

[grid]
cells = 12

[solver]
error_estimate = false
"""


@pytest.fixture
def scene_file(tmp_path):
    path = tmp_path / "scene.toml"
    path.write_text(FILE_TEXT)
    return path


def _recorded(ds) -> sr.Scene:
    return sr.load_scene(tomllib.loads(ds.attrs["scene"]))


def test_a_scene_file_is_recorded_verbatim_and_by_its_values(scene_file):
    scene = sr.load_scene(scene_file)
    ds = sr.solve(scene)
    assert ds.attrs["scene_file_text"] == FILE_TEXT
    assert _recorded(ds).to_dict() == scene.to_dict()


@pytest.mark.parametrize(
    "change",
    [
        {"Fn": 2.0 * 0.0186},
        {"material": sr.Material.standard(1.0, 3.0, 2.0, 0.5)},
        {"wt": (0.25, 0.5)},
    ],
    ids=["Fn", "material", "wt"],
)
def test_a_replaced_scene_records_its_own_values(scene_file, change):
    derived = dataclasses.replace(sr.load_scene(scene_file), **change)
    ds = sr.solve(derived)
    recorded = _recorded(ds)
    assert recorded.to_dict() == derived.to_dict()
    assert recorded.Fn == ds.attrs["Fn"] == derived.Fn
    assert recorded.material == derived.material and recorded.wt == derived.wt
    assert "scene_file_text" not in ds.attrs  # the file no longer describes the scene


def test_a_scene_built_in_python_records_its_values_only():
    scene = sr.Scene(
        material=sr.Material.standard(1.0, 11.0, 5.0, 0.5),
        indenter=sr.Sphere(R=1.0),
        motion=sr.Reciprocating(xi0=1.0, omega=1.0),
        Fn=0.0186,
        wt=(0.0,),
        grid=Grid(cells=12),
        solver=sr.scene.Solver(error_estimate=False),
    )
    ds = sr.solve(scene)
    assert _recorded(ds).to_dict() == scene.to_dict()
    assert "scene_file_text" not in ds.attrs


def _base_scene() -> sr.Scene:
    return sr.load_scene(copy.deepcopy(BASE))


def _file_message(table: str, key: str, value) -> str:
    d = copy.deepcopy(BASE)
    d.setdefault(table, {})
    if table == "grid" and key in ("n", "dx"):
        d["grid"] = {}
    d[table][key] = value
    with pytest.raises(ValueError) as info:
        sr.load_scene(d)
    return str(info.value)


def _replace_message(change) -> str:
    """The message of deriving the base scene with the fields ``change(scene)`` (built in the check)."""
    scene = _base_scene()
    with pytest.raises(ValueError) as info:
        dataclasses.replace(scene, **change(scene))
    return str(info.value)


def test_replace_checks_an_explicit_grid_as_a_file_does():
    a0 = _base_scene().a0
    d = copy.deepcopy(BASE)
    for grid, words in (({"n": 3, "dx": a0 / 8}, "half-width"), ({"n": 21, "dx": a0 / 3}, "cells across")):
        d["grid"] = grid
        with pytest.raises(ValueError, match=words) as from_file:
            sr.load_scene(d)
        assert _replace_message(lambda s, grid=grid: {"grid": Grid(**grid)}) == str(from_file.value)


@pytest.mark.parametrize(
    ("table", "key", "value", "change"),
    [
        (
            "solver",
            "tolerance",
            "1e-3",
            lambda s: {"solver": dataclasses.replace(s.solver, tolerance="1e-3")},
        ),
        ("solver", "mirror", "yes", lambda s: {"solver": dataclasses.replace(s.solver, mirror="yes")}),
        ("grid", "cells", "many", lambda s: {"grid": Grid(cells="many")}),
        ("grid", "n", 4.5, lambda s: {"grid": Grid(n=4.5, dx=0.01)}),
        ("output", "fields", "pressure", lambda s: {"output": Output(fields="pressure")}),
        ("output", "track", 1, lambda s: {"output": Output(track=1)}),
        ("units", "length", 3, lambda s: {"units": Units(length=3)}),
        ("load", "Fn", "0.02", lambda s: {"Fn": "0.02"}),
        ("load", "Fn", float("nan"), lambda s: {"Fn": float("nan")}),
        ("phases", "wt", ["0"], lambda s: {"wt": ["0"]}),
    ],
    ids=lambda v: v if isinstance(v, str) else None,
)
def test_replace_gives_the_message_of_a_scene_file(table, key, value, change):
    expected = _file_message(table, key, value)
    assert f"{table}.{key}" in expected
    assert _replace_message(change) == expected


def test_replace_checks_the_class_of_each_part():
    message = _replace_message(lambda s: {"grid": {"cells": 16}})
    assert message.startswith("scene: grid must be a Grid"), message
    assert "\n" not in message


def test_a_varying_load_keeps_fn_its_mean():
    d = copy.deepcopy(BASE)
    d["load"] = {"t": [0.0, np.pi], "Fn": [0.01, 0.03]}
    d["solver"]["method"] = "march"
    scene = sr.load_scene(d)
    assert scene.Fn == pytest.approx(0.02, rel=1e-15)
    with pytest.raises(ValueError, match="mean of the Fn values"):
        dataclasses.replace(scene, Fn=0.05)  # the recorded [load] could not say so


def test_one_phase_tolerance_for_field_wt():
    w = 0.3
    d = copy.deepcopy(BASE)
    d["phases"] = {"wt": [w, 0.6]}
    d["output"] = {"field_wt": [w + 0.5 * PHASE_TOLERANCE]}
    assert list(sr.load_scene(d).kept_fields()) == [True, False]
    d["output"] = {"field_wt": [w + 2.0 * PHASE_TOLERANCE]}
    with pytest.raises(ValueError, match="not among the scene's phases"):
        sr.load_scene(d)


def test_one_phase_tolerance_for_mirroring():
    w = -0.4
    near = np.array([w, w + np.pi + 0.5 * PHASE_TOLERANCE])
    far = np.array([w, w + np.pi + 2.0 * PHASE_TOLERANCE])
    assert list(mirror_sources(near, True)) == [-1, 0]
    assert list(mirror_sources(far, True)) == [-1, -1]


@pytest.mark.parametrize(("offset", "on_steps"), [(0.5, True), (2.0, False)])
def test_one_phase_tolerance_for_the_march_steps(offset, on_steps):
    """A reported phase within the tolerance of a step is that step; further off it is a step of its own."""
    d = copy.deepcopy(BASE)
    d["material"] = {"E0": 1.0, "Einf": 1.0, "nu": 0.5}
    wt = -0.5 * np.pi + 0.5 * np.pi * np.arange(4)
    wt[1] += offset * PHASE_TOLERANCE
    d["phases"] = {"wt": [float(w) for w in wt]}
    d["solver"].update(method="march")
    ds = sr.solve(sr.load_scene(d))
    steps = ds.attrs["steps_per_cycle"]
    per_cycle = ds.sizes["t"] / ds.attrs["cycles"]
    if on_steps:
        assert steps % 4 == 0 and per_cycle == steps
    else:
        assert per_cycle > steps
    assert bool(ds.converged.all())


def test_a_phase_within_the_tolerance_of_the_first_is_the_first():
    """The march reports the first phase at the cycle's end; a phase the same as it is reported there too."""
    d = copy.deepcopy(BASE)
    d["material"] = {"E0": 1.0, "Einf": 1.0, "nu": 0.5}
    w0 = -0.5 * np.pi
    d["phases"] = {"wt": [w0, w0 + 0.5 * PHASE_TOLERANCE, 0.0, 0.5 * np.pi]}
    d["solver"].update(method="march", steps_per_cycle=16)
    ds = sr.solve(sr.load_scene(d))
    assert ds.sizes["t"] == 16 * ds.attrs["cycles"]  # no step of its own
    assert float(ds.penetration[1]) == float(ds.penetration[0])
    assert bool(ds.converged.all())
