"""Failed phases: which phases of a result have no solution, and the warning that names them.

A phase has failed when its ``status`` is anything but ``"converged"`` (or, in
files without a status, when ``converged`` is false). Its fields and scalars
are the solver's last iterate, kept for diagnosis: they are not answers, and
nothing derived (the dissipated energy, error estimates, colour scales) uses them.
"""

from __future__ import annotations

import warnings
from collections import Counter

import numpy as np
import xarray as xr
from numpy.typing import NDArray

#: at most this many failed phases are listed by name in a message
LISTED = 8

#: a converged contact narrower than this many cells (its equivalent diameter 2 sqrt(A / pi) / dx)
#: is flagged: half the 16 cells the README gives for ~1% in mu, and the error estimate's coarse
#: grid would have fewer than 4 across it
RESOLUTION_CELLS = 8.0


class ContactEdgeError(RuntimeError):
    """The contact reached the edge of the computational domain: enlarge [grid] half_width."""


class ConvergenceWarning(UserWarning):
    """Some phases did not converge: their values are not a solution (see ``status``)."""


class ResolutionWarning(UserWarning):
    """A converged contact spans so few cells that its grid error, and the estimate of it, are not
    reliable (a stiff solid's glassy contact is (E0/Einf)^(1/3) of the relaxed one across)."""


def failed_mask(ds: xr.Dataset) -> NDArray[np.bool_]:
    """Per phase (along ``wt``): True where the phase failed (status other than "converged")."""
    ok = np.asarray(ds["converged"].values, dtype=bool).copy()
    if "status" in ds:
        ok &= np.asarray(ds["status"].values).astype(str) == "converged"
    return ~ok


def failure_text(ds: xr.Dataset, verb: str = "failed") -> str:
    """'N of M phases failed (status: count; wt/pi = a: status, ...)', or '' when none failed."""
    bad = np.flatnonzero(failed_mask(ds))
    if bad.size == 0:
        return ""
    status = (
        np.asarray(ds["status"].values).astype(str)[bad]
        if "status" in ds
        else np.full(bad.size, "not converged")
    )
    status = np.where(status == "converged", "not converged", status)  # converged False, status not set
    wt = np.asarray(ds["wt"].values)[bad] / np.pi
    listed = ", ".join(
        f"{round(float(w), 4) + 0.0:g}: {s}" for w, s in zip(wt[:LISTED], status, strict=False)
    )
    more = f", and {bad.size - LISTED} more" if bad.size > LISTED else ""
    counts = ", ".join(f"{k}: {v}" for k, v in Counter(status.tolist()).items())
    return f"{bad.size} of {ds.sizes['wt']} phases {verb} ({counts}; wt/pi = {listed}{more})"


def warn_if_failed(ds: xr.Dataset, what: str = "solve", stacklevel: int = 2) -> None:
    """Emit a ``ConvergenceWarning`` naming the failed phases of ``ds`` (nothing if none failed)."""
    text = failure_text(ds)
    if text:
        warnings.warn(
            f"{what}: {text}; their values are not a solution (see status and solver_message)",
            ConvergenceWarning,
            stacklevel=stacklevel + 1,
        )


def coarse_text(ds: xr.Dataset) -> str:
    """'the contact spans 5.8 cells across at wt/pi = ... (fewer than 8 at k of m converged phases)
    ...', or '' when every converged contact spans at least RESOLUTION_CELLS cells."""
    ok = ~failed_mask(ds)
    if not ok.any() or "contact_area" not in ds or "dx" not in ds.attrs:
        return ""
    area = np.asarray(ds["contact_area"].values, dtype=float)[ok]
    # a line contact's contact_area is its width (per unit length)
    line = ds.attrs.get("geometry") == "line"
    across = (area if line else 2.0 * np.sqrt(area / np.pi)) / float(ds.attrs["dx"])
    narrow = across < RESOLUTION_CELLS
    if not narrow.any():
        return ""
    k = int(np.argmin(across))
    wt = float(np.asarray(ds["wt"].values)[ok][k]) / np.pi
    return (
        f"the contact spans {across[k]:.1f} cells across at wt/pi = {round(wt, 4) + 0.0:g} (fewer than "
        f"{RESOLUTION_CELLS:g} at {int(narrow.sum())} of {int(ok.sum())} converged phases): its grid error, "
        "and the estimate of it, are not reliable; raise [grid] cells (a stiff solid's glassy contact "
        f"is (E0/Einf)^({'1/2' if line else '1/3'}) of a0 across)"
    )


def warn_if_coarse(ds: xr.Dataset, what: str = "solve", stacklevel: int = 2) -> None:
    """Emit a ``ResolutionWarning`` when a converged contact spans fewer than RESOLUTION_CELLS cells."""
    text = coarse_text(ds)
    if text:
        warnings.warn(f"{what}: {text}", ResolutionWarning, stacklevel=stacklevel + 1)
