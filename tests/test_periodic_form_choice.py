"""The periodic method's own-kernel form chosen from the solid and the grid (docs/theory.md §11.7,
eq. (T97)), the lattice form's stopping rule (T98), and the short-memory estimate it gives (§12)."""

import dataclasses
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest

import spectralrecip as sr
from spectralrecip import coupled, lattice_form
from spectralrecip.fixed_point import StallWatch
from spectralrecip.periodic import solve_periodic

from .conftest import make_scene

CASES = Path(__file__).resolve().parents[1] / "cases"


def _with(scene: sr.Scene, **solver) -> sr.Scene:
    opts = dict(error_estimate=False, **solver)
    return dataclasses.replace(scene, solver=dataclasses.replace(scene.solver, **opts))


def test_stall_watch_gives_up_only_on_a_repeated_failure_without_progress():
    """(T98): a phase failed in two consecutive sweeps and a change that is no new least: stalled; a
    new least change, or a different phase failing each sweep, or none: not. Over the budget: stopped
    only when a phase has failed in consecutive sweeps (a transient failure is not enough)."""
    w = StallWatch(2)
    assert w.stalled({3}, 1.0) == []  # first failure
    assert w.stalled({3}, 0.5) == []  # again, but the change fell to a new least
    assert w.stalled({3}, 0.7) == [3]  # again, no progress
    w = StallWatch(2)
    assert w.stalled({1}, 1.0) == [] and w.stalled({2}, 1.0) == [] and w.stalled(set(), 2.0) == []
    w = StallWatch(2, budget=10.0)
    assert w.stop(1, {3}, 1.0, 1.0) == ""
    assert "stalled" in (why := w.stop(2, {3}, 1.0, 2.0)) and "method = 'march'" in why
    assert w.stop(1, set(), 1.0, 9.0) == ""
    assert w.stop(2, set(), 0.5, 11.0) == ""  # over budget but nothing failing: the clock never stops it
    assert w.stop(3, {5}, 0.4, 12.0) == ""  # over budget, a phase failing once (transient): not stopped
    assert "budget" in w.stop(4, {5}, 0.3, 13.0)  # failing again, though the change still falls: stopped


def test_a_stalled_lattice_run_gives_up_with_named_statuses(monkeypatch):
    """A lattice-form run (Einf/E0 = 1e3) whose phase 2 fails its own solve in every sweep with a
    pressure that jumps from sweep to sweep (a stand-in for the 48-cell Einf/E0 = 1e4 case, whose first
    sweep alone took 174 s): the sweeps stop at the second or third sweep, not at max_cycles; phase 2
    keeps its own status, the others are history_failed, the messages say what to do, and the run
    says why it stopped (attr periodic_stop)."""
    solve = coupled.Phases.solve
    rng = np.random.default_rng(0)

    def failing(self, k, history, final=True, start=None):  # noqa: ANN001
        sol = solve(self, k, history, final, start)
        if k == 2 and self.last[0] is not None:
            sol = dataclasses.replace(sol, pressure=sol.pressure * (1 + rng.random()), converged=False)
            sol.status, sol.message = "stagnation", "forced"
        return sol

    monkeypatch.setattr(coupled.Phases, "solve", failing)
    monkeypatch.setattr(coupled.Phases, "quick", lambda self, k, history: None)
    scene = _with(make_scene(Einf=1e3, n_phases=16, cells=12, fields=()), max_cycles=30)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ds = solve_periodic(scene)
    assert ds.attrs["periodic_form"].startswith("lattice")
    assert 2 <= ds.attrs["sweeps"] <= 3, ds.attrs["sweeps"]
    assert "stalled" in ds.attrs["periodic_stop"]
    status = np.asarray(ds.status.values, str)
    assert "stagnation" in status and set(status) == {"stagnation", "history_failed"}, set(status)
    assert all("method = 'march'" in str(m) for m in ds.solver_message.values)


def test_the_form_does_not_flip_with_the_phase_count(monkeypatch):
    """Xi = 0.1 on the paper's solid (Einf/E0 = 11), 12 cells: the lattice defect (T97) at 64 and 256
    phases agrees to 10%, both runs take the same form; the older criterion (T92), whose own hat
    shrinks like 1/N, straddles its 0.2 there (a reviewer found the form flipping at 16 cells)."""
    seen = []
    built = lattice_form.OwnKernels.__init__

    def spy(self, K_full, history, Einf, form=None):  # noqa: ANN001
        built(self, K_full, history, Einf, form)
        seen.append((self.lattice_form, float(np.max(self.defect)), float(np.max(self.mismatch))))

    monkeypatch.setattr(lattice_form.OwnKernels, "__init__", spy)
    for n in (64, 256):
        scene = _with(make_scene(Xi=0.1, n_phases=n, cells=12, fields=()), max_cycles=1)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            solve_periodic(scene)
    (f64, d64, m64), (f256, d256, m256) = seen
    assert f64 == f256
    assert abs(d256 / d64 - 1) < 0.1, (d64, d256)
    assert m64 < 0.2 < m256, (m64, m256)  # the (T92) choice would have flipped


@pytest.mark.slow
def test_both_sides_of_the_threshold_against_the_march():
    """Einf/E0 = 60 (lattice defect below 0.4: split form) and 70 (above: lattice form), 12 cells, 32
    phases: every phase converges in both, and the change of form moves the periodic answer's
    difference from the exact lab march (the O(dx) of indenter-frame against lab cells) by less than
    that difference itself on either side."""
    dev, forms = [], []
    for Einf in (60.0, 70.0):
        base = make_scene(Einf=Einf, n_phases=32, cells=12, fields=())
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            per = sr.solve(_with(base, method="periodic"))
            ref = sr.solve(_with(base, method="march"))
        assert (per.status.values == "converged").all() and (ref.status.values == "converged").all()
        forms.append(per.attrs["periodic_form"].split()[0])
        dev.append((per.mu.values - ref.mu.values) / np.abs(ref.mu.values).max())
    assert forms == ["split", "lattice"], forms
    jump = np.abs(dev[1] - dev[0]).max()
    # the two forms discretise the same problem on the same grid: their difference is below the smaller
    # of their distances from the exact march (a worse form on one side cannot widen the bound)
    assert jump < min(np.abs(d).max() for d in dev), (jump, [np.abs(d).max() for d in dev])


@pytest.mark.slow
def test_the_short_memory_estimate_has_its_method_part():
    """cases/fig3_Xi0.1.toml at 16 cells, 32 phases (time-parametric, the default estimate): the method
    part's periodic run on 8 cells takes the lattice form (T97), which solves phases the split form
    leaves under_resolved (in the split form there, none of the phases had a method part), so the
    method part exists at phases; where the total exists it is at least the true difference from
    the exact march at 90% of the phases and at most 10x its largest value (issue 11)."""
    d = tomllib.loads((CASES / "fig3_Xi0.1.toml").read_text())
    d["grid"]["cells"], d["phases"] = 16, {"n": 32}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ds = sr.solve(sr.scene_from_dict(d))
        d["solver"] = {"method": "march", "error_estimate": False}
        ref = sr.solve(sr.scene_from_dict(d))
    has = np.isfinite(ds.mu_error_method.values)
    assert has.any()
    ok = (
        np.isfinite(ds.mu_error.values)
        & (ds.status.values == "converged")
        & (ref.status.values == "converged")
    )
    true = np.abs(ds.mu.values - ref.mu.values)[ok]
    est = ds.mu_error.values[ok]
    assert ok.sum() >= 4 and np.mean(est >= true) >= 0.9, (est, true)
    assert est.max() <= 10 * true.max()
