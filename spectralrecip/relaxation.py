"""Relaxation descriptions of a material, converted exactly to the creep spectrum the solver uses.

Two inputs that DMA users have (docs/theory.md §2.3):

- a relaxation Prony series, E(t) = E0 + sum_i E_i exp(-t/tau_i) (pressure units, time units),
  so that the complex modulus is E(omega) = E0 + sum_i E_i i omega tau_i / (1 + i omega tau_i)
  and Einf = E0 + sum_i E_i;
- a master curve, a table of (omega, E'(omega), E''(omega)), fitted by a positive Prony series
  (``fit_master_curve``).

The creep form 1/E(omega) = 1/Einf + sum_j C_j / (1 + i omega lambda_j) follows exactly: the
retardation times lambda_j are the roots s_j = -1/lambda_j of the relaxation transform
s Ehat(s) = E0 + sum_i E_i s tau_i / (1 + s tau_i) (one in (-1/tau_max, 0) and one between each
two consecutive poles -1/tau_i: the function is monotone between its poles), and the weights
are the residues, C_j = lambda_j / (d/ds s Ehat)(s_j)  (eq. (T9a)).
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq, nnls

FloatArray = NDArray[np.float64]

#: the positive fit of a master curve is rejected when off by more than this (relative, max over
#: the table) in |E*| or in tan delta: no Kramers-Kronig-consistent material reproduces the data
FIT_LIMIT = 0.05


def creep_from_prony(E0: float, E: FloatArray, tau: FloatArray) -> tuple[float, FloatArray, FloatArray]:
    """(Einf, C_j, lambda_j) of the creep spectrum equal to the relaxation series (E0, E_i, tau_i).

    E0, E_i in pressure units (E0 > 0, E_i >= 0), tau_i > 0 in time units; terms with equal
    tau are merged and zero terms dropped. Eq. (T9a); exact up to the root tolerance (1e-14
    relative). Raises ValueError for non-physical input.
    """
    E0 = float(E0)
    E, tau = np.atleast_1d(np.asarray(E, float)), np.atleast_1d(np.asarray(tau, float))
    if not (np.isfinite(E0) and E0 > 0):
        raise ValueError(f"material: E0 must be a positive finite modulus, got {E0!r}")
    if E.shape != tau.shape:
        raise ValueError(f"material: relax terms need one tau per E, got {E.size} E and {tau.size} tau")
    if np.any(~np.isfinite(E)) or np.any(E < 0):
        raise ValueError(f"material: relax moduli E must be >= 0, got {E.tolist()!r}")
    if np.any(~np.isfinite(tau)) or np.any(tau <= 0):
        raise ValueError(f"material: relax times tau must be positive, got {tau.tolist()!r}")
    merged: dict[float, float] = {}
    for e, t in zip(E, tau, strict=True):
        if e > 0:
            merged[float(t)] = merged.get(float(t), 0.0) + float(e)
    Einf = E0 + sum(merged.values())
    if not merged:
        return Einf, np.zeros(0), np.zeros(0)
    t = np.array(sorted(merged, reverse=True))
    e = np.array([merged[x] for x in t])

    def g(s: float) -> float:  # s Ehat(s), poles at -1/t
        return E0 + float(np.sum(e * s * t / (1.0 + s * t)))

    def dg(s: float) -> float:
        return float(np.sum(e * t / (1.0 + s * t) ** 2))

    ends = [0.0, *(-1.0 / t)]  # g(0) = E0 > 0, g -> -inf at each pole from the right
    lam, C = [], []
    for right, left in zip(ends[:-1], ends[1:], strict=True):
        eps = 1e-13 * abs(left - right)
        s = brentq(g, left + eps, right - eps, xtol=1e-300, rtol=1e-15, maxiter=500)
        lam.append(-1.0 / s)
        C.append(lam[-1] / dg(s))
    C_arr, lam_arr = np.array(C), np.array(lam)
    want = 1.0 / E0 - 1.0 / Einf
    if not np.all(C_arr > 0) or abs(C_arr.sum() - want) > 1e-9 * want:
        raise ValueError(
            "material: the relax series could not be converted to a creep spectrum accurately "
            f"(sum C = {C_arr.sum():.6g} against 1/E0 - 1/Einf = {want:.6g}): spread the tau apart"
        )
    return Einf, C_arr, lam_arr


def prony_modulus(E0: float, E: FloatArray, tau: FloatArray, omega: FloatArray) -> NDArray[np.complex128]:
    """E(omega) = E0 + sum_i E_i i omega tau_i / (1 + i omega tau_i), pressure units."""
    w = np.asarray(omega, float)[..., None]
    return E0 + np.sum(np.asarray(E) * 1j * w * np.asarray(tau) / (1.0 + 1j * w * np.asarray(tau)), axis=-1)


def read_master_curve(path: str | Path) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(omega, E', E'') from a CSV file with a header line and those three columns (rad/time, pressure)."""
    path = Path(path)
    try:
        with open(path, newline="") as f:
            rows = [r for r in csv.reader(f) if r and not r[0].lstrip().startswith("#")]
    except OSError as exc:
        raise ValueError(
            f"material: cannot read the master curve {str(path)!r} ({exc.strerror or exc})"
        ) from exc
    try:
        data = np.array([[float(x) for x in r[:3]] for r in rows[1:]])
    except (ValueError, IndexError) as exc:
        raise ValueError(
            f"material: {str(path)!r}: expected a header line and columns omega, E', E'' of numbers ({exc})"
        ) from exc
    if data.ndim != 2 or data.shape[0] < 3 or data.shape[1] != 3:
        raise ValueError(f"material: {str(path)!r}: needs at least 3 rows of omega, E', E''")
    order = np.argsort(data[:, 0])
    omega, Ep, Epp = data[order].T
    if np.any(omega <= 0) or np.any(np.diff(omega) <= 0):
        raise ValueError(f"material: {str(path)!r}: omega must be positive and distinct")
    if np.any(Ep <= 0) or np.any(Epp < 0):
        raise ValueError(
            f"material: {str(path)!r}: E' must be > 0 and E'' >= 0 (a passive material stores and loses energy)"
        )
    return omega, Ep, Epp


def fit_master_curve(
    omega: FloatArray, Ep: FloatArray, Epp: FloatArray, terms: int
) -> tuple[float, FloatArray, FloatArray, dict[str, float]]:
    """A positive Prony series (E0, E_i, tau_i) fitted to a master curve, and its fit errors.

    tau_i are ``terms`` times log-spaced over [0.1/omega_max, 10/omega_min] (a decade beyond the
    table at each end, so that its edges are fitted like its middle); E0 and E_i >= 0 by
    non-negative least squares on E' and E'' relative to |E*| at each frequency. A positive
    series is Kramers-Kronig consistent by construction, so data that no positive series fits
    (error above FIT_LIMIT in |E*| or in tan delta) violate Kramers-Kronig, or are not a
    linear viscoelastic solid: ValueError says so, with the worst frequency. Returns also
    {"modulus": max relative error of |E*|, "tan_delta": max error of tan delta relative to its
    largest value in the table}.
    """
    if not (isinstance(terms, int) and 1 <= terms <= 60):
        raise ValueError(f"material: terms must be an integer in [1, 60], got {terms!r}")
    tau = np.logspace(-np.log10(omega.max()) - 1.0, -np.log10(omega.min()) + 1.0, terms)
    wt = omega[:, None] * tau[None, :]
    weight = 1.0 / np.hypot(Ep, Epp)
    A = np.vstack(
        [
            np.hstack([np.ones((omega.size, 1)), wt**2 / (1 + wt**2)]) * weight[:, None],
            np.hstack([np.zeros((omega.size, 1)), wt / (1 + wt**2)]) * weight[:, None],
        ]
    )
    x, _ = nnls(A, np.concatenate([Ep * weight, Epp * weight]), maxiter=50 * A.shape[1])
    E0, E = float(x[0]), x[1:]
    fit = prony_modulus(E0, E, tau, omega)
    modulus = np.abs(np.abs(fit) / np.hypot(Ep, Epp) - 1.0)
    tan_fit, tan_data = fit.imag / fit.real, Epp / Ep
    tan_err = np.abs(tan_fit - tan_data) / tan_data.max()  # relative to the loss peak
    errors = {"modulus": float(modulus.max()), "tan_delta": float(tan_err.max())}
    worst = max(errors, key=errors.get)
    if errors[worst] > FIT_LIMIT:
        at = omega[int(np.argmax(modulus if worst == "modulus" else tan_err))]
        raise ValueError(
            f"material: the master curve violates Kramers-Kronig (no positive Prony series of {terms} terms "
            f"fits it: {worst.replace('_', ' ')} off by {errors[worst]:.1%} at omega = {at:.3g}, limit "
            f"{FIT_LIMIT:.0%}): check the data, or raise terms"
        )
    if E0 <= 0:
        raise ValueError(
            "material: the master curve's fit has no relaxed modulus (E0 = 0): extend the table to lower omega"
        )
    keep = E > 0
    return E0, E[keep], tau[keep], errors
