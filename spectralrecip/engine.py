"""The time-parametric engine: scene -> kernels -> contact solve per phase -> Dataset."""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable

import numpy as np
import scipy.signal
import xarray as xr

from . import greens
from .convolution import Convolver
from .greens import KernelAssembler
from .motion import Reciprocating
from .results import PhaseRecord, to_dataset
from .scene import Scene
from .solver import PhaseSolution, solve_phase

log = logging.getLogger(__name__)


class ContactEdgeError(RuntimeError):
    """The contact reached the edge of the computational domain: enlarge [grid] half_width."""


def _full_kernel(K_half: np.ndarray, reach: int, nx: int) -> np.ndarray:
    """Offsets |ix| <= nx-1 and y mirrored: shape (2nx-1, 2ny-1) for the Convolver."""
    K = K_half[reach - (nx - 1) : reach + nx]
    return np.concatenate([K[:, :0:-1], K], axis=1)


def _track(K_half: np.ndarray, reach: int, p: np.ndarray, kmax: int) -> np.ndarray:
    """u(x_k, y=0) in the indenter frame for x_k = k dx, |k| <= kmax (odd grid, y=0 is a row)."""
    nx, ny = p.shape
    jc, ic = (ny - 1) // 2, (nx - 1) // 2
    rows = K_half[:, np.abs(np.arange(ny) - jc)]  # K(x offset, 0 - y_j)
    conv = scipy.signal.fftconvolve(rows, p, axes=0).sum(axis=1)
    k = np.arange(-kmax, kmax + 1)
    return conv[k + ic + reach]


def solve(
    scene: Scene,
    *,
    backend: str = "pyfftw",
    threads: int | None = None,
    progress: Callable[[int, int, PhaseSolution], None] | None = None,
) -> xr.Dataset:
    """Solve a scene at all its phases and return the results as an xarray.Dataset.

    Parameters
    ----------
    scene : Scene
        From ``load_scene``.
    backend : {"pyfftw", "numpy"}
        FFT library of the contact convolution.
    threads : int, optional
        FFTW threads.
    progress : callable, optional
        Called as progress(i, n, solution) after each phase.

    Raises
    ------
    ContactEdgeError
        If the contact reaches the edge of the domain at some phase.
    """
    t_start = time.perf_counter()
    mat, mot, ind = scene.material, scene.motion, scene.indenter
    a0 = scene.a0
    n, dx = scene.grid.resolve(a0)
    ic = (n - 1) // 2
    x = (np.arange(n) - ic) * dx
    X2, Y2 = np.meshgrid(x, x, indexing="ij")
    h = ind.height(X2, Y2)
    slope = ind.slope_x(X2, Y2)
    dA = dx * dx
    wt = np.asarray(scene.wt)
    kmax, reach = 0, n - 1
    X_lab = None
    if scene.output.track:
        margin = scene.grid.half_width * a0
        kmax = math.ceil((2.0 * mot.xi0 + margin) / dx)
        reach = max(reach, kmax + ic)
        lmax = math.floor((mot.xi0 + margin) / dx)
        X_lab = np.arange(-lmax, lmax + 1) * dx
    t0 = time.perf_counter()
    assembler = KernelAssembler(mat, mot, (n, n), dx, wt, reach=reach)
    t_setup = time.perf_counter() - t0
    conv = Convolver((n, n), backend=backend, threads=threads)
    Estar0 = mat.reduced(mat.E0)
    pressure_scale = scene.Fn / (math.pi * a0**2)
    length_scale = a0**2 / ind.R
    records: list[PhaseRecord] = []
    p_prev, d_prev = None, None
    for i in range(wt.size):
        t_phase = time.perf_counter()
        K_half = assembler.kernel(i)
        conv.set_kernel(_full_kernel(K_half, reach, n))
        sol = solve_phase(
            conv,
            h,
            scene.Fn,
            dA,
            pressure_scale,
            length_scale,
            tolerance=scene.solver.tolerance,
            max_iterations=scene.solver.max_iterations,
            p_init=p_prev,
            delta_init=d_prev,
        )
        sol.solve_time = time.perf_counter() - t_phase
        edge = sol.contact[[0, -1], :].any() or sol.contact[:, [0, -1]].any()
        if edge:
            raise ContactEdgeError(
                f"the contact reaches the domain edge at wt = {wt[i]:.4f} rad "
                f"(half width {scene.grid.half_width:g} a0): raise [grid] half_width"
            )
        Ft = -float(np.sum(sol.pressure * slope) * dA)  # Ft = int p du/dx dA, u = delta - h in contact
        track = None
        if X_lab is not None:
            u_sphere = _track(K_half, reach, sol.pressure, kmax)
            xs = np.arange(-kmax, kmax + 1) * dx
            track = np.interp(X_lab - mot.xc(wt[i]), xs, u_sphere)
        records.append(PhaseRecord(solution=sol, Ft=Ft, track=track))
        if sol.converged:
            p_prev, d_prev = sol.pressure, sol.penetration
        if progress is not None:
            progress(i, wt.size, sol)
    extra = {
        "cells": float(2.0 * a0 / dx),
        "dx": dx,
        "n": n,
        "half_width": float(ic * dx / a0),
        "Estar0": Estar0,
        "subcells": greens.SUBCELLS,
        "alias_zones": greens.ZONES,
        "harmonics_evaluated": assembler.harmonics_evaluated,
        "kernel_setup_time": t_setup,
        "run_time": time.perf_counter() - t_start,
        "backend": backend,
        "tolerance": scene.solver.tolerance,
    }
    if isinstance(mot, Reciprocating):
        extra["track_margin"] = scene.grid.half_width * a0 if X_lab is not None else 0.0
    ds = to_dataset(scene, x, x.copy(), records, X=X_lab, extra_attrs=extra)
    ds.attrs["run_time"] = time.perf_counter() - t_start
    return ds
