"""Relaxation inputs (a Prony series, a fitted master curve) converted to the creep spectrum
(spectralrecip/relaxation.py, docs/theory.md §2.3), against independent evaluations."""

import warnings

import numpy as np
import pytest

import spectralrecip as sr
from spectralrecip.material import Material
from spectralrecip.relaxation import creep_from_prony, fit_master_curve, prony_modulus

from .conftest import make_scene


def test_one_term_series_is_the_standard_solid_exactly():
    """E = Einf - E0, tau = tau_creep E0 / Einf gives the paper's material (Einf/E0 = 11, tau = 5)."""
    m = Material.prony(1.0, (10.0,), (5.0 / 11.0,), nu=0.5)
    ref = Material.standard(1.0, 11.0, 5.0, nu=0.5)
    assert m.Einf == pytest.approx(ref.Einf, rel=1e-15)
    assert m.C[0] == pytest.approx(ref.C[0], rel=1e-13) and m.tau[0] == pytest.approx(ref.tau[0], rel=1e-13)


def test_twenty_terms_over_eight_decades_are_converted_exactly():
    """The complex modulus of the creep form equals the Prony series' at 241 frequencies over 12
    decades, s Ehat(s) s Jhat(s) = 1 on the real axis, and the relaxation times found back from
    the creep form (``Material.relaxation_times``: the other root problem) are the series' own."""
    tau = np.logspace(-4, 4, 20)
    E = 0.3 + np.linspace(0.0, 1.0, 20) ** 2
    m = Material.prony(2.0, tuple(E), tuple(tau))
    w = np.logspace(-6, 6, 241)
    assert np.max(np.abs(1.0 / m.compliance(w) / prony_modulus(2.0, E, tau, w) - 1.0)) < 1e-12
    s = np.logspace(-6, 6, 97)
    sE = 2.0 + np.sum(E * s[:, None] * tau / (1 + s[:, None] * tau), axis=1)
    sJ = 1.0 / m.Einf + np.sum(np.asarray(m.C) / (1 + s[:, None] * np.asarray(m.tau)), axis=1)
    assert np.max(np.abs(sE * sJ - 1.0)) < 1e-12
    assert np.allclose(sorted(m.relaxation_times()), tau, rtol=1e-9)
    assert m.E0 == pytest.approx(2.0, rel=1e-12) and m.Einf == pytest.approx(2.0 + E.sum(), rel=1e-15)


def test_bad_relaxation_series_get_one_line_errors():
    with pytest.raises(ValueError, match="E0 must be a positive"):
        creep_from_prony(0.0, np.array([1.0]), np.array([1.0]))
    with pytest.raises(ValueError, match="relax moduli E must be >= 0"):
        creep_from_prony(1.0, np.array([-1.0]), np.array([1.0]))
    with pytest.raises(ValueError, match="relax times tau must be positive"):
        creep_from_prony(1.0, np.array([1.0]), np.array([0.0]))


def _scene_dict(material):
    import tomllib

    d = tomllib.loads(make_scene(n_phases=4, cells=12, fields=[]).text)
    d["material"] = material
    d["solver"]["error_estimate"] = False
    return d


def test_a_prony_scene_solves_as_its_creep_equivalent():
    d = _scene_dict({"kind": "prony", "E0": 1.0, "nu": 0.5, "relax": [{"E": 10.0, "tau": 5.0 / 11.0}]})
    scene = sr.scene_from_dict(d)
    ref = sr.scene_from_dict(_scene_dict({"E0": 1.0, "Einf": 11.0, "tau": 5.0, "nu": 0.5}))
    ds, ds_ref = sr.solve(scene), sr.solve(ref)
    np.testing.assert_allclose(ds.mu.values, ds_ref.mu.values, rtol=1e-9, atol=1e-13)
    assert "Prony" in ds.attrs["material_origin"]
    with pytest.raises(ValueError, match="unknown key 'C'"):
        sr.scene_from_dict(_scene_dict({"kind": "prony", "E0": 1.0, "relax": [{"C": 1.0, "tau": 1.0}]}))
    with pytest.raises(ValueError, match="kind must be"):
        sr.scene_from_dict(_scene_dict({"kind": "maxwell", "E0": 1.0}))


def _write_curve(path, omega, E):
    lines = ["omega,E_storage,E_loss"] + [
        f"{w:.10g},{e.real:.10g},{e.imag:.10g}" for w, e in zip(omega, E, strict=True)
    ]
    path.write_text("\n".join(lines) + "\n")


def test_master_curve_fit_recovers_a_known_material(tmp_path):
    """Data from a broad 12-term spectrum (a Gaussian in log tau over five decades, as rubbers have)
    whose times are not on the fit's grid: the 20-term positive fit reproduces |E*| within 0.5% and
    tan delta within 1% of its peak over the table, and the solved loop matches the true material's
    within 1% of max|mu| (the fit is what the solver sees, to within its stated error)."""
    tau = np.logspace(-2.3, 2.7, 12)
    E0, E = 1.0, 4.0 * np.exp(-(((np.log10(tau) - 0.2) / 1.5) ** 2))
    omega = np.logspace(-3, 3, 61)
    _write_curve(tmp_path / "curve.csv", omega, prony_modulus(E0, E, tau, omega))
    scene_path = tmp_path / "s.toml"
    scene_path.write_text(sr.scene.to_toml(_scene_dict({"kind": "table", "file": "curve.csv", "nu": 0.5})))
    scene = sr.load_scene(scene_path)  # the file is found beside the scene; terms = 20 by default
    origin = scene.material.origin
    assert "master curve" in origin and "fitted by a positive Prony series of 20 terms" in origin
    fit = 1.0 / scene.material.compliance(omega)
    true = prony_modulus(E0, E, tau, omega)
    assert np.max(np.abs(np.abs(fit) / np.abs(true) - 1)) < 0.005
    tan_true = true.imag / true.real
    assert np.max(np.abs(fit.imag / fit.real - tan_true)) < 0.01 * tan_true.max()
    relax = [{"E": e, "tau": t} for e, t in zip(E, tau, strict=True)]
    ref = sr.scene_from_dict(_scene_dict({"kind": "prony", "E0": E0, "nu": 0.5, "relax": relax}))
    mu, mu_ref = sr.solve(scene).mu.values, sr.solve(ref).mu.values
    assert np.max(np.abs(mu - mu_ref)) < 0.01 * np.max(np.abs(mu_ref))


def test_master_curve_that_violates_kramers_kronig_is_refused(tmp_path):
    """A loss modulus with no matching rise of the storage modulus (E' flat, E'' large over six
    decades): no positive Prony series fits it, so no passive linear material has it."""
    omega = np.logspace(-3, 3, 31)
    bad = np.full(omega.size, 1.0) + 1j * np.full(omega.size, 2.0)
    with pytest.raises(ValueError, match="violates Kramers-Kronig"):
        fit_master_curve(omega, bad.real, bad.imag, 20)
    path = tmp_path / "neg.csv"
    _write_curve(path, omega, np.full(omega.size, 1.0) - 0.1j)
    with pytest.raises(ValueError, match="E'' >= 0"):
        sr.scene_from_dict(_scene_dict({"kind": "table", "file": str(path)}))
    with pytest.raises(ValueError, match="cannot read the master curve"):
        sr.scene_from_dict(_scene_dict({"kind": "table", "file": str(tmp_path / "none.csv")}))


def _twenty_terms():
    """20 relaxation terms over tau = 1e-4 .. 1e4 (equal weights, Einf/E0 = 11), as a DMA fit gives."""
    tau = np.logspace(-4, 4, 20)
    return Material.prony(1.0, tuple(np.full(20, 0.5)), tuple(tau), nu=0.5)


@pytest.mark.slow
def test_twenty_term_kernel_against_the_hereditary_integral_term_by_term():
    """The assembled kernel of a 20-term spectrum (times over eight decades, the near trail's panels
    sized per term) against the real-space hereditary integral summed term by term (``reference``:
    each term's memory integrated on panels of its own, independent of ``greens``), at a phase after
    a reversal and at mid-stroke; the tolerances of the one-term check (test_greens)."""
    from spectralrecip import greens
    from spectralrecip.motion import Reciprocating
    from spectralrecip.reference import hereditary_kernel

    mat, xi0 = _twenty_terms(), 10.0
    wts = [-0.45 * np.pi, 0.0]
    A = greens.KernelAssembler(mat, Reciprocating(xi0=xi0, omega=1.0), (11, 11), 1.0, wts)
    ix, iy = np.arange(-10, 11), np.arange(11)
    for i, wt in enumerate(wts):
        ref = hereditary_kernel(ix, iy, 1.0, 0.5, mat.Einf, 0.0, xi0, 1.0, wt, panels=1)
        for c, x in zip(mat.C, mat.tau, strict=True):
            end = min(2 * np.pi, 45 * x)
            panels = int(min(1000, max(200, np.ceil(end / (0.05 * min(x, 1.0))))))
            ref = ref + hereditary_kernel(ix, iy, 1.0, 0.5, np.inf, c, xi0, x, wt, panels=panels, end=end)
        err = A.kernel(i) - ref
        assert np.max(np.abs(err)) < 1e-2 * np.max(np.abs(ref)), np.max(np.abs(err)) / np.max(np.abs(ref))
        assert np.sqrt(np.mean(err**2)) < 1e-3 * np.max(np.abs(ref))


def _twenty_term_run(top: float, method: str, cells: float, phases: int, estimate: bool):
    relax = [{"E": 0.5, "tau": float(t)} for t in np.logspace(-4, top, 20)]
    d = _scene_dict({"kind": "prony", "E0": 1.0, "nu": 0.5, "relax": relax})
    d["phases"] = {"n": phases}
    d["grid"]["cells"] = cells
    d["solver"] = {"method": method, "error_estimate": estimate}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sr.ValidityWarning)
        warnings.simplefilter("ignore", sr.ConvergenceWarning)
        return sr.solve(sr.scene_from_dict(d))


@pytest.mark.slow
def test_twenty_term_loops_by_the_three_methods():
    """20-term materials under the paper's sphere, load and stroke. Over tau = 1e-4 .. 1e4 (12
    cells, 8 phases) the time-parametric and periodic runs solve every phase; the march cannot
    reach the periodic state there (its slowest term remembers ~1600 cycles, beyond its 30
    Anderson-accelerated cycles) and says so ('periodic_not_reached'). Over tau = 1e-4 .. 1e2 (16
    cells, 16 phases) the march solves every phase, and the periodic loop is within its own total
    error estimate (grid + phase interpolation) of it at 90% or more of the phases."""
    for method in ("timeparametric", "periodic"):
        ds = _twenty_term_run(4, method, 12, 8, False)
        assert ds.recip.all_converged(), (method, ds.status.values)
    slow = _twenty_term_run(4, "march", 12, 8, False)
    assert set(np.asarray(slow.status.values, str)) == {"periodic_not_reached"}
    march = _twenty_term_run(2, "march", 16, 16, False)
    per = _twenty_term_run(2, "periodic", 16, 16, True)
    assert march.recip.all_converged() and per.recip.all_converged()
    covered = np.abs(per.mu.values - march.mu.values) <= per.mu_error.values
    assert covered.mean() >= 0.9, (np.abs(per.mu.values - march.mu.values), per.mu_error.values)
