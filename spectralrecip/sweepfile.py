"""Sweep files (TOML) and the cases of a parameter sweep: axes, ranges, groups, product or zip.

A sweep file holds a base scene and the axes to vary::

    base = "putignano2016.toml"     # a scene file, relative to the sweep file (or [base] tables)
    mode = "product"                # or "zip": the axes' values taken together, case by case
    fields = ["pressure"]           # optional: fields to keep (default none) ...
    field_wt = [-1.5707963267948966]  # ... only at these phases (rad), required with fields
    error_estimate = "corners"      # optional: false (default), "corners", "all" or case indices

    [axes]
    Xi = [0.1, 1.0, 5.0, 20.0]                         # a list of values
    Gamma = {start = 0.05, stop = 0.4, num = 4, log = true}  # or a range (linspace, or geomspace)
    "load.Fn" = [0.01, 0.02]                           # dotted scene keys: table.key

Group axes and what each holds fixed (applied after the dotted keys, in this order, so that
every group given is exact in every case):

- ``Einf_over_E0`` = Einf/E0: Einf = ratio E0 (E0, tau, nu held; C = 1/E0 - 1/Einf changes);
- ``Xi`` = omega tau: tau = Xi/omega (omega held, so the period and Gamma are held);
- ``load_ratio`` = Fn/(R^2 E0*), E0* = E0/(1 - nu^2): Fn = ratio R^2 E0* (R, E0, nu held; a0 moves
  as ratio^(1/3), and with xi0 held so does Gamma, unless Gamma or Pi is also an axis);
- ``Gamma`` = a0/xi0: xi0 = a0/Gamma, a0 the E0-Hertz radius of the case's load (Xi held, Pi = Xi/Gamma);
- ``Pi`` = tau omega xi0/a0: xi0 = Pi a0/(omega tau) (Xi and a0 held; Gamma = Xi/Pi). Not with Gamma.

Xi and Einf_over_E0 need a single-term material (``E0, Einf, tau``); Xi, Gamma and Pi a
reciprocating motion. A group and the scene key it sets cannot both be axes. ``[phases]``
and ``[output]`` keys cannot be axes (every case has the base's phases; fields: above).
"""

from __future__ import annotations

import copy
import itertools
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .indenter import indenter_from_dict
from .material import Material
from .scene import Scene, load_scene, scene_from_dict
from .validate import SCHEMA, check_value, did_you_mean

#: group axes, in the order they are applied, with (scene key they set, units, long name)
GROUPS: dict[str, tuple[str, str, str]] = {
    "Einf_over_E0": ("material.Einf", "1", "Einf / E0, glassy over relaxed modulus"),
    "Xi": ("material.tau", "1", "Xi = omega tau"),
    "load_ratio": ("load.Fn", "1", "Fn / (R^2 E0*), E0* = E0 / (1 - nu^2)"),
    "Gamma": ("motion.xi0", "1", "Gamma = a0 / xi0, a0 the E0-Hertz radius"),
    "Pi": ("motion.xi0", "1", "Pi = tau omega xi0 / a0"),
}
TOP_KEYS = ("base", "mode", "axes", "fields", "field_wt", "error_estimate")
MODES = ("product", "zip")
#: units of dotted keys: "L" length, "F" force, "T" time, "P" pressure, "1/T", "L/T", "" none
_KEY_UNITS = {
    "material.E0": "P",
    "material.Einf": "P",
    "material.tau": "T",
    "indenter.R": "L",
    "motion.xi0": "L",
    "motion.omega": "1/T",
    "motion.v": "L/T",
    "motion.period": "T",
    "load.Fn": "F",
    "grid.dx": "L",
    "solver.time_limit": "s",
}
_LONG = {
    "grid.cells": "cells across the Hertz diameter 2 a0",
    "grid.half_width": "domain half-width in a0",
    "material.tau": "creep time tau",
    "material.Einf": "glassy modulus Einf",
    "material.E0": "relaxed modulus E0",
    "material.nu": "Poisson ratio",
    "load.Fn": "normal load Fn",
    "motion.xi0": "stroke amplitude xi0",
    "motion.omega": "angular frequency omega",
    "indenter.R": "sphere radius R",
}


class SweepError(ValueError):
    """A bad sweep file or sweep argument: one line naming the key, the value and what is allowed."""


@dataclass(frozen=True)
class Case:
    """One case of a sweep: its position on the axes (``index``), its axis values and its scene."""

    number: int
    index: tuple[int, ...]
    values: dict[str, Any]
    scene: Scene
    error_estimate: bool


@dataclass(frozen=True)
class SweepSpec:
    """A parsed sweep: the base scene's tables, the axes (name -> values), mode and options."""

    base: dict[str, Any]
    axes: dict[str, np.ndarray]
    mode: str = "product"
    fields: tuple[str, ...] = ()
    field_wt: tuple[float, ...] | None = None
    error_estimate: Any = False
    text: str = ""

    @property
    def shape(self) -> tuple[int, ...]:
        """Sizes of the case dimensions: one per axis (product), or (cases,) for zip."""
        sizes = [len(v) for v in self.axes.values()]
        return tuple(sizes) if self.mode == "product" else (sizes[0],)

    def axis_attrs(self, name: str) -> dict[str, str]:
        """units and long_name of an axis coordinate, in the base scene's units."""
        if name in GROUPS:
            return {"units": GROUPS[name][1], "long_name": GROUPS[name][2]}
        u = {"length": "m", "force": "N", "time": "s", **self.base.get("units", {})}
        code = _KEY_UNITS.get(name, "1")
        units = {
            "L": u["length"],
            "F": u["force"],
            "T": u["time"],
            "P": f"{u['force']}/{u['length']}^2",
            "1/T": f"1/{u['time']}",
            "L/T": f"{u['length']}/{u['time']}",
        }.get(code, code)
        return {
            "units": units if isinstance(self.axes[name][0], float | np.floating) else "1",
            "long_name": _LONG.get(name, name),
        }

    def cases(self) -> list[Case]:
        """Every case, validated as a scene (a bad value raises SweepError naming the case)."""
        names = list(self.axes)
        if self.mode == "product":
            index = list(itertools.product(*(range(len(self.axes[n])) for n in names)))
        else:
            index = [(i,) * len(names) for i in range(len(self.axes[names[0]]))]
        chosen = self._estimated(index)
        out = []
        for number, idx in enumerate(index):
            values = {n: _plain(self.axes[n][i]) for n, i in zip(names, idx, strict=True)}
            d = case_dict(self.base, values)
            d.setdefault("solver", {})["error_estimate"] = number in chosen
            d["output"] = {"fields": list(self.fields), "track": False}
            if self.fields:
                d["output"]["field_wt"] = list(self.field_wt or ())
            try:
                scene = scene_from_dict(d)
            except ValueError as exc:
                raise SweepError(f"sweep: case {number} ({_describe(values)}): {exc}") from None
            out.append(
                Case(number, idx if self.mode == "product" else (number,), values, scene, number in chosen)
            )
        return out

    def _estimated(self, index: list[tuple[int, ...]]) -> set[int]:
        """Case numbers with the error estimate (the ``error_estimate`` option)."""
        e = self.error_estimate
        if e is False:
            return set()
        if e is True or e == "all":
            return set(range(len(index)))
        if e == "corners":
            ends = [(0, len(v) - 1) for v in self.axes.values()]
            if self.mode == "zip":
                return {0, len(index) - 1}
            return {
                k for k, idx in enumerate(index) if all(i in end for i, end in zip(idx, ends, strict=True))
            }
        bad = [k for k in e if not 0 <= k < len(index)]
        if bad:
            raise SweepError(f"sweep: error_estimate case numbers {bad} out of range 0..{len(index) - 1}")
        return set(e)


def _plain(v: Any) -> Any:
    return v.item() if isinstance(v, np.generic) else v


def _describe(values: dict[str, Any]) -> str:
    return ", ".join(f"{k} = {v!r}" for k, v in values.items())


def case_dict(base: dict[str, Any], values: dict[str, Any]) -> dict[str, Any]:
    """The scene tables of one case: the base with the dotted keys set, then the groups (module doc)."""
    d = copy.deepcopy(base)
    for name, v in values.items():
        if name not in GROUPS:
            table, key = name.split(".")
            d.setdefault(table, {})[key] = v
    mat, mot = d.get("material", {}), d.get("motion", {})
    for name in GROUPS:
        if name not in values:
            continue
        v = float(values[name])
        single = mat.get("kind", "creep") == "creep" and "creep" not in mat and "E0" in mat
        if name in ("Einf_over_E0", "Xi", "Pi") and not single:
            raise SweepError(
                f"sweep: axis {name} needs a single-term [material] (E0, Einf, tau), not a creep list"
            )
        if name in ("Xi", "Gamma", "Pi") and mot.get("kind", "reciprocating") != "reciprocating":
            raise SweepError(f"sweep: axis {name} needs a reciprocating [motion]")
        if name == "Einf_over_E0":
            mat["Einf"] = v * float(mat["E0"])
        elif name == "Xi":
            mat["tau"] = v / float(mot["omega"])
        elif name == "load_ratio":
            d["load"]["Fn"] = v * indenter_from_dict(d["indenter"]).R ** 2 * _estar0(mat)
        else:
            a0 = _a0(d)
            xi = mot["omega"] * float(mat["tau"]) if name == "Pi" else None
            mot["xi0"] = a0 / v if name == "Gamma" else v * a0 / xi
    return d


def _estar0(mat: dict[str, Any]) -> float:
    """The relaxed plane-strain modulus E0* of a [material] table (any kind), pressure units."""
    m = Material.from_dict(mat)
    return m.reduced(m.E0)


def _a0(d: dict[str, Any]) -> float:
    """The indenter's elastic contact radius at E0* under the scene tables' load (Hertz for a
    sphere: ``Scene.a0``), length units."""
    Fn = d["load"]["Fn"]
    Fn = float(np.mean(Fn)) if isinstance(Fn, list) else float(Fn)
    return indenter_from_dict(d["indenter"]).contact_radius(Fn, _estar0(d["material"]))


def axis_values(name: str, spec: Any) -> np.ndarray:
    """An axis' values from a list, or a range table {start, stop, num, log = false}."""
    if isinstance(spec, dict):
        extra = set(spec) - {"start", "stop", "num", "log"}
        if extra or not {"start", "stop", "num"} <= set(spec):
            raise SweepError(
                f"sweep: axes.{name} = {spec!r}: a range needs start, stop, num (and optionally log)"
            )
        for k in ("start", "stop"):
            check_value(f"axes.{name}.{k}", spec[k], "number")
        check_value(f"axes.{name}.num", spec["num"], "int")
        if spec["num"] < 1:
            raise SweepError(f"sweep: axes.{name}.num = {spec['num']!r}: must be >= 1")
        log = spec.get("log", False)
        if not isinstance(log, bool):
            raise SweepError(f"sweep: axes.{name}.log = {log!r}: must be true or false")
        if log and (spec["start"] <= 0 or spec["stop"] <= 0):
            raise SweepError(f"sweep: axes.{name}: a log range needs start > 0 and stop > 0")
        f = np.geomspace if log else np.linspace
        return f(float(spec["start"]), float(spec["stop"]), int(spec["num"]))
    if not isinstance(spec, list) or not spec:
        raise SweepError(f"sweep: axes.{name} = {spec!r}: must be a non-empty list or a range table")
    kinds = {type(v) for v in spec}
    if kinds <= {int, float}:
        return np.asarray(spec, dtype=float if float in kinds else np.int64)
    if kinds == {str} or kinds == {bool}:
        return np.asarray(spec)
    raise SweepError(f"sweep: axes.{name} = {spec!r}: values must all be numbers, strings or booleans")


def _check_axis_name(name: str, names: list[str]) -> None:
    if name in GROUPS:
        return
    table, _, key = name.partition(".")
    if table not in SCHEMA or not key or "." in key or key not in SCHEMA[table]:
        allowed = [*GROUPS, *(f"{t}.{k}" for t, ks in SCHEMA.items() for k in ks)]
        raise SweepError(
            f"sweep: unknown axis {name!r}{did_you_mean(name, allowed)}; "
            f"use a group ({', '.join(GROUPS)}) or a dotted scene key such as 'material.tau'"
        )
    if table in ("phases", "output"):
        raise SweepError(
            f"sweep: axis {name!r}: [{table}] keys cannot be swept (every case has the base's phases)"
        )
    for group, (key_set, _, _) in GROUPS.items():
        if group in names and key_set == name:
            raise SweepError(f"sweep: axes {group!r} and {name!r} both set {name}; keep one")


def make_spec(
    base: Scene | dict[str, Any] | str | Path | None,
    axes: dict[str, Any],
    *,
    mode: str = "product",
    fields: tuple[str, ...] | list[str] = (),
    field_wt: tuple[float, ...] | list[float] | None = None,
    error_estimate: Any = False,
    text: str = "",
) -> SweepSpec:
    """Check and gather a sweep's parts (see the module docstring); raises SweepError."""
    if isinstance(base, Scene):
        base_d = base.to_dict()
    elif isinstance(base, dict):
        base_d = copy.deepcopy(base)
    else:
        base_d = tomllib.loads(load_scene(base).text)
    if mode not in MODES:
        raise SweepError(f"sweep: mode = {mode!r}: must be 'product' or 'zip'")
    if not isinstance(axes, dict) or not axes:
        raise SweepError("sweep: [axes] must hold at least one axis (name = [values] or a range)")
    names = list(axes)
    if "Gamma" in names and "Pi" in names:
        raise SweepError("sweep: axes 'Gamma' and 'Pi' both set motion.xi0; keep one")
    for name in names:
        _check_axis_name(name, names)
    values = {name: axis_values(name, spec) for name, spec in axes.items()}
    if mode == "zip" and len({len(v) for v in values.values()}) > 1:
        sizes = {k: len(v) for k, v in values.items()}
        raise SweepError(f"sweep: mode = 'zip' needs axes of equal length, got {sizes}")
    check_value("fields", list(fields), "strs")
    if fields and not field_wt:
        raise SweepError("sweep: fields need field_wt, the phases (rad) at which they are kept")
    if field_wt is not None:
        check_value("field_wt", list(np.atleast_1d(field_wt)), "numbers")
        field_wt = tuple(float(w) for w in np.atleast_1d(field_wt))
    e = error_estimate
    if not (
        isinstance(e, bool)
        or e in ("corners", "all")
        or (isinstance(e, list | tuple) and all(isinstance(k, int) and not isinstance(k, bool) for k in e))
    ):
        raise SweepError(
            f"sweep: error_estimate = {e!r}: must be false, true, 'all', 'corners' or a list of case numbers"
        )
    return SweepSpec(base_d, values, mode, tuple(fields), field_wt, e, text)


def read_sweep(path: str | Path) -> SweepSpec:
    """Read and check a sweep file (the base path is relative to the sweep file); raises SweepError."""
    path = Path(path)
    if not path.is_file():
        raise SweepError(f"sweep: no such file {str(path)!r}")
    try:
        text = path.read_text(encoding="utf-8")
        d = tomllib.loads(text)
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise SweepError(f"sweep: {path}: not a valid UTF-8 TOML file: {exc}") from None
    for key in d:
        if key not in TOP_KEYS:
            raise SweepError(
                f"sweep: unknown key {key!r}{did_you_mean(key, list(TOP_KEYS))}; "
                f"allowed {', '.join(TOP_KEYS)}"
            )
    if "base" not in d:
        raise SweepError('sweep: needs a base scene: base = "scene.toml" or [base] tables')
    base = d["base"]
    if isinstance(base, str):
        base = path.parent / base
        if not base.is_file():
            raise SweepError(f"sweep: base scene {str(base)!r} not found (relative to the sweep file)")
    elif not isinstance(base, dict):
        raise SweepError(f"sweep: base = {base!r}: a scene file path or [base] tables")
    try:
        return make_spec(
            base,
            d.get("axes", {}),
            mode=d.get("mode", "product"),
            fields=d.get("fields", []),
            field_wt=d.get("field_wt"),
            error_estimate=d.get("error_estimate", False),
            text=text,
        )
    except SweepError:
        raise
    except ValueError as exc:
        raise SweepError(
            f"sweep: base scene: {exc}" if not str(exc).startswith("sweep") else str(exc)
        ) from None
