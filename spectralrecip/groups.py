"""Dimensionless groups of the reciprocating contact (paper, Sec. III)."""

from __future__ import annotations

import numpy as np


def hertz_radius(Fn: float, R: float, Estar: float) -> float:
    """Hertz contact radius a = (3 Fn R / (4 E*))^(1/3), length units."""
    return float(np.cbrt(3.0 * Fn * R / (4.0 * Estar)))


def Gamma(a0: float, xi0: float) -> float:
    """Gamma = a0 / xi0: contact size over stroke amplitude (must be << 1)."""
    return a0 / xi0


def Xi(omega: float, tau: float | np.ndarray) -> float | np.ndarray:
    """Xi = omega tau = 2 pi tau / T."""
    return omega * np.asarray(tau)


def Pi(tau: float | np.ndarray, a0: float, speed: float) -> float | np.ndarray:
    """Pi = tau / t0 with t0 = a0 / speed (speed = omega xi0 for reciprocating).

    For the reciprocating motion Pi = Xi / Gamma.
    """
    return np.asarray(tau) * speed / a0
