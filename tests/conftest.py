"""Shared scene builders: the paper's case, rescaled as the tests need."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal

import spectralrecip as sr

NU = 0.5
ESTAR0 = 1.0 / (1.0 - NU**2)  # E0 = 1
FN_PAPER = 0.014 * ESTAR0  # Fn / (R^2 E0*) = 0.014 with R = 1


def a0_paper() -> float:
    return float(np.cbrt(3.0 * FN_PAPER / (4.0 * ESTAR0)))


def make_scene(
    *,
    Einf: float = 11.0,
    Xi: float = 5.0,
    Gamma: float | None = None,
    xi0: float = 1.0,
    wt=None,
    n_phases: int | None = None,
    cells: float = 32,
    half_width: float = 1.5,
    sliding_v: float | None = None,
    tau: float | None = None,
    track: bool = False,
    fields=("pressure", "displacement", "contact"),
    mirror: bool = True,
) -> sr.Scene:
    """The paper's case (E0 = 1, R = 1, omega = 1) with the given changes."""
    if Gamma is not None:
        xi0 = a0_paper() / Gamma
    material = {"E0": 1.0, "Einf": Einf, "tau": Xi if tau is None else tau, "nu": NU}
    if sliding_v is not None:
        motion = {"kind": "sliding", "v": sliding_v}
    else:
        motion = {"kind": "reciprocating", "xi0": xi0, "omega": 1.0}
    d = {
        "material": material,
        "indenter": {"shape": "sphere", "R": 1.0},
        "motion": motion,
        "load": {"Fn": FN_PAPER},
        "grid": {"cells": cells, "half_width": half_width},
        "output": {"fields": list(fields), "track": track},
        "solver": {"mirror": mirror},
    }
    if sliding_v is None:
        if wt is not None:
            d["phases"] = {"wt": [float(w) for w in np.atleast_1d(wt)]}
        else:
            d["phases"] = {"n": n_phases or 64}
    return sr.load_scene(d)


@pytest.fixture(scope="session")
def paper_cycle():
    """The paper's case over a full cycle (64 phases, every one solved) at 32 cells, once per session."""
    return sr.solve(make_scene(n_phases=64, mirror=False))


def with_march(scene: sr.Scene, **solver) -> sr.Scene:
    """The same scene solved by the exact time march (``[solver] method = "march"``)."""
    import tomllib

    d = tomllib.loads(scene.text)
    d["solver"].update(method="march", **solver)
    return sr.scene_from_dict(d)


@pytest.fixture(scope="session")
def paper_loops():
    """The paper's case at 16 cells, 16 phases: time-parametric and exact periodic loops."""
    scene = make_scene(n_phases=16, cells=16)
    return sr.solve(scene), sr.solve(with_march(scene))


@pytest.fixture(scope="session")
def paper_march_32():
    """The paper's case on the paper's grid (32 cells, 64 phases) by the exact lab march, no estimate."""
    import dataclasses

    scene = with_march(make_scene(n_phases=64, cells=32, fields=()))
    return sr.solve(
        dataclasses.replace(scene, solver=dataclasses.replace(scene.solver, error_estimate=False))
    )


# ----------------------------------------------------------------------------- independent checks
def reference_kernel(scene: sr.Scene, n: int, dx: float, wt: float) -> np.ndarray:
    """The scene's kernel at offsets (i, j) dx, |i|, |j| <= n - 1, from ``reference.trail_kernel``
    (the hereditary integral in real space, collocated at cell centres): independent of ``greens``."""
    from spectralrecip.reference import trail_kernel

    mat, mot = scene.material, scene.motion
    Xi = mot.omega * np.asarray(mat.tau) if mat.tau else np.ones(1)
    half = trail_kernel(
        np.arange(-n + 1, n), np.arange(n), dx, mat.nu, mat.Einf, mat.C or (0.0,), Xi, mot.xi0, wt
    )
    return np.concatenate([half[:, :0:-1], half], axis=1)  # even in y


def interior(contact: np.ndarray) -> np.ndarray:
    """Contact cells whose four neighbours are in contact."""
    c = np.pad(contact.astype(bool), 1)
    return c[1:-1, 1:-1] & c[:-2, 1:-1] & c[2:, 1:-1] & c[1:-1, :-2] & c[1:-1, 2:]


def assert_contact_solution(ds, i: int, scene: sr.Scene, tolerance: float) -> None:
    """Phase i of a time-parametric Dataset solves the contact problem, measured from its fields alone.

    - the load: sum p dA = Fn within the solver's own load tolerance max(100 tolerance, 1e-12), and
      p >= -10 tolerance max p (its own tensile threshold);
    - the displacement recomputed from the returned pressure with an independent kernel
      (``reference_kernel``: Love's coefficients integrated along the past path, collocated at cell
      centres) equals delta - h in the contact, h = r^2/2R at the cell centres. A consistent scheme
      may treat the target cell otherwise (the package averages u and h over it along x). Inside the
      contact (cells with four neighbours in contact) a collocated value and a cell average differ
      (i) by dx^2/24 d2u/dx2 for the smooth part (Taylor; in the contact d2u/dx2 = -d2h/dx2 = -1/R, so
      dx^2/24 (|u_xx| + 1/R) = dx^2/(12 R) with the height's own dx^2/(24 R)), and (ii) by the ripple of
      the displacement of a piecewise-constant pressure: a pressure step dp along a cell edge displaces
      the surface by 2 (1 - nu^2)/(pi E) dp (-s ln|s|) about it (the line load's solution), whose value
      at the cell centre and mean over the cell differ by (1/4 - ln(2)/2) dx = -0.097 dx per edge; the
      two edges' steps cancel except for their difference p[i+1] - 2 p[i] + p[i-1], and the compliance
      is at most 1/E0: 0.1 dx 2 (1 - nu^2)/(pi E0) |p[i+1] - 2 p[i] + p[i-1]| (along x: the target is
      collocated in y either way). At the contact edge the gap grows like
      d^(3/2) (square-root pressure edge; Hertz: g = 4 sqrt(2)/(3 pi) (a^2/R) (d/a)^(3/2)), whose
      cell average over a cell straddling the edge differs from the centre value by at most
      4 sqrt(2)/(3 pi) (2/5) (dx/a)^(3/2) a^2/R < 0.25 (dx/a0)^(3/2) a0^2/R: the bound at edge cells
      and for the (collocated) gap out of contact.
    """
    p = ds["pressure"].values[i]
    n, dx = p.shape[0], float(ds.attrs["dx"])
    R, a0, Fn = scene.indenter.R, scene.a0, float(ds.attrs["Fn"])
    assert abs(p.sum() * dx * dx / Fn - 1.0) <= max(100.0 * tolerance, 1e-12)
    assert p.min() >= -10.0 * tolerance * p.max()
    K = reference_kernel(scene, n, dx, float(ds.wt[i]))
    u = scipy.signal.fftconvolve(p, K)[n - 1 : 2 * n - 1, n - 1 : 2 * n - 1]
    x = ds["x"].values
    h = (x[:, None] ** 2 + x[None, :] ** 2) / (2.0 * R)
    gap = u - float(ds["penetration"][i]) + h
    contact = p > 0
    inner = interior(contact)
    edge_tol = 0.25 * (dx / a0) ** 1.5 * a0**2 / R
    wt = f"wt = {float(ds.wt[i]) / np.pi:+.4f} pi"
    if inner.any():
        d2p = np.zeros(p.shape)
        d2p[1:-1] = np.abs(p[2:] - 2.0 * p[1:-1] + p[:-2])
        E0, nu = scene.material.E0, scene.material.nu
        tol = dx**2 / (12.0 * R) + 0.1 * dx * 2.0 * (1.0 - nu**2) / (np.pi * E0) * d2p
        worst = float(np.max(np.abs(gap[inner]) / tol[inner]))
        assert worst <= 1.0, f"{wt}: |u - (delta - h)| = {worst:.3g} of its bound inside the contact"
    worst = np.abs(gap[contact & ~inner]).max()
    assert worst <= edge_tol, f"{wt}: |u - (delta - h)| = {worst:.3g} at the contact edge ({edge_tol:.3g})"
    assert gap[~contact].min() >= -edge_tol, f"{wt}: gap {gap[~contact].min():.3g} out of contact"


def symbol_minimum(scene: sr.Scene, wt: float, dx: float) -> float:
    """min over |k| <= 8 pi/dx of Einf Re g(k xi0, wt), g = 1/Einf + sum_j C_j M_j: by the independent
    hereditary quadrature (``reference.hereditary_compliance``). Negative: the compliance symbol's
    real part changes sign (the operator is indefinite); positive: it is positive definite.

    |z| <= 50 first (where the bands of negative Re g lie for long memories), then the whole range
    on a grid fine enough for the memory's extent (dz <= 1 / (4 max|sin wt - sin(wt - psi)|)).
    """
    from spectralrecip.reference import hereditary_compliance

    mat, mot = scene.material, scene.motion
    Xi = mot.omega * np.asarray(mat.tau)
    span = min(2.0, 45.0 * float(Xi.max()))  # max |sin wt - sin(wt - psi)| over the memory kept
    z = np.linspace(-50.0, 50.0, 2 * int(np.ceil(50.0 / min(0.1, 0.25 / span))) + 1)
    low = float(hereditary_compliance(z, wt, mat.Einf, mat.C, Xi).real.min()) * mat.Einf
    if low <= 0.0:
        return low
    Z = 8.0 * np.pi * mot.xi0 / dx
    z = np.linspace(-Z, Z, 2 * int(np.ceil(Z / (0.25 / span))) + 1)
    return min(low, float(hereditary_compliance(z, wt, mat.Einf, mat.C, Xi).real.min()) * mat.Einf)


def assert_indefinite_claim(ds, i: int, scene: sr.Scene) -> None:
    """A phase reported 'indefinite' is what it says, checked independently: the compliance symbol's real
    part changes sign (hereditary quadrature), the operator's symmetric part on the last contact set
    solved (the cells where the returned pressure is not 0; its size is in the message) has a negative
    eigenvalue with the independent kernel, and the returned field is not a contact solution."""
    import re

    assert ds["status"].values[i] == "indefinite"
    p = ds["pressure"].values[i]
    n, dx = p.shape[0], float(ds.attrs["dx"])
    solved = p != 0.0
    message = str(ds["solver_message"].values[i])
    found = re.search(r"last contact set solved \((\d+) cells\)", message)
    assert found and int(found.group(1)) == int(solved.sum()), message
    wt = float(ds.wt[i])
    assert symbol_minimum(scene, wt, dx) < 0.0
    K = reference_kernel(scene, n, dx, wt)
    ix, iy = np.nonzero(solved)
    B = K[ix[:, None] - ix[None, :] + n - 1, iy[:, None] - iy[None, :] + n - 1]
    lam = np.linalg.eigvalsh(0.5 * (B + B.T))
    assert lam[0] < 0.0, lam[:3]
    # not a solution: tensile pressure, or a negative gap beyond the discretisation's edge bound
    u = scipy.signal.fftconvolve(p, K)[n - 1 : 2 * n - 1, n - 1 : 2 * n - 1]
    x = ds["x"].values
    gap = u - float(ds["penetration"][i]) + (x[:, None] ** 2 + x[None, :] ** 2) / (2.0 * scene.indenter.R)
    edge_tol = 0.25 * (dx / scene.a0) ** 1.5 * scene.a0**2 / scene.indenter.R
    assert p.min() < -1e-6 * p.max() or gap[p <= 0].min() < -edge_tol


def independent_block(scene: sr.Scene, ds, i: int, cells: np.ndarray) -> np.ndarray:
    """The operator's dense block on a set of cells (n x n grid), from ``reference.hereditary_kernel``
    (the hereditary integral by quadrature along the path, x-averaged like the package's kernel):
    independent of ``greens``. One creep term."""
    from spectralrecip.reference import hereditary_kernel

    mat, mot = scene.material, scene.motion
    ix, iy = np.nonzero(cells)
    sx, sy = int(np.ptp(ix)), int(np.ptp(iy))
    K = hereditary_kernel(
        np.arange(-sx, sx + 1),
        np.arange(sy + 1),
        float(ds.attrs["dx"]),
        mat.nu,
        mat.Einf,
        mat.C[0],
        mot.xi0,
        mot.omega * mat.tau[0],
        float(ds.wt[i]),
        panels=PANELS_BLOCK,
    )
    return K[ix[:, None] - ix[None, :] + sx, np.abs(iy[:, None] - iy[None, :])]


#: quadrature panels of the independent block (16 Gauss points each over the cycle)
PANELS_BLOCK = 400


def assert_under_resolved_claim(ds, i: int, scene: sr.Scene, tolerance: float) -> None:
    """A phase reported 'under_resolved' is what it says: a contact solution of the discrete problem
    (``assert_contact_solution``), alternating by the solver's criterion recomputed from the returned
    field, on a contact set where the operator's symmetric part is positive definite with the
    independent kernel (``independent_block``)."""
    from spectralrecip import solver

    assert_contact_solution(ds, i, scene, tolerance)
    p = ds["pressure"].values[i]
    assert solver.odd_even_amplitude(p) > solver.ODD_EVEN_LIMIT or solver.striped(p > 0)
    B = independent_block(scene, ds, i, p > 0)
    lam = np.linalg.eigvalsh(0.5 * (B + B.T))
    assert lam[0] > 0.0, lam[:3]


def assert_failure_claim(ds, i: int, scene: sr.Scene, tolerance: float) -> None:
    """A phase that did not converge says why, and the claim is checked.

    'indefinite': ``assert_indefinite_claim`` (independently). 'oscillatory' ("the discrete equations are
    solved but the solution alternates cell to cell"): the first half independently, the field is a
    solution of the discrete problem by ``assert_contact_solution``; the second is the solver's own
    criterion (a heuristic: the odd-even amplitude inside the contact, or alternating holes), recomputed
    here from the returned field, since no independent measure separates it (a filter of my own,
    (p[i-1] - 3 p[i] + 3 p[i+1] - p[i+2]) / 8 two cells inside the contact, gives up to 0.11 of max p on
    converged fields and from 0.045 on flagged ones). 'under_resolved': ``assert_under_resolved_claim``
    (the same, plus a positive definite operator with an independent kernel). Any other status fails.
    """
    from spectralrecip import solver

    status = str(ds["status"].values[i])
    if status == "indefinite":
        assert_indefinite_claim(ds, i, scene)
    elif status == "under_resolved":
        assert_under_resolved_claim(ds, i, scene, tolerance)
    elif status == "oscillatory":
        assert_contact_solution(ds, i, scene, tolerance)
        p = ds["pressure"].values[i]
        amplitude = solver.odd_even_amplitude(p)
        assert amplitude == pytest.approx(float(ds["odd_even"].values[i]), rel=1e-9)  # the field's own
        assert amplitude > solver.ODD_EVEN_LIMIT or solver.striped(p > 0)
    else:
        raise AssertionError(f"wt = {float(ds.wt[i]):.4f}: {status}: {ds['solver_message'].values[i]}")


def assert_solution_or_claim(ds, i: int, scene: sr.Scene, tolerance: float) -> bool:
    """True if phase i converged (and is then checked as a solution, ``assert_contact_solution``),
    False if it reports why not (and the claim is checked, ``assert_failure_claim``)."""
    if bool(ds["converged"][i]):
        assert_contact_solution(ds, i, scene, tolerance)
        return True
    assert_failure_claim(ds, i, scene, tolerance)
    return False


def solve_checked(scene: sr.Scene):  # noqa: ANN201
    """sr.solve, asserting that a ConvergenceWarning names failed phases exactly when some phase failed
    (and keeping the ValidityWarning out of the way)."""
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("ignore", sr.ValidityWarning)
        warnings.simplefilter("always", sr.ConvergenceWarning)
        ds = sr.solve(scene)
    warned = any(issubclass(w.category, sr.ConvergenceWarning) for w in caught)
    assert warned == (not bool(ds["converged"].all()))
    return ds


def assert_track_is_the_row(ds, scene: sr.Scene) -> None:
    """At the two mid-stroke phases (xc = 0: the centre on a lab point) the track profile equals the
    y = 0 row of the displacement field to the cycle tolerance (docs/theory.md §11.6)."""
    mid = np.flatnonzero(np.abs(ds.xc.values) < 1e-12)
    assert mid.size == 2
    for k in mid:
        row = ds.displacement[k].sel(y=0.0, method="nearest").values
        track = np.interp(ds.x.values, ds.X.values, ds.track_displacement[k].values)
        assert np.abs(track - row).max() < scene.solver.cycle_tolerance * np.abs(row).max()
