"""Periodic quantities as truncated Fourier series (the FMUs' periodic exchange).

x(psi) = mean + sum_{n=1..N} (cos_n cos(n psi) + sin_n sin(n psi)),  psi = Omega t
(README.md ("FMU variables")). A series is stored as a vector [mean, cos_1..cos_N, sin_1..sin_N]
of length 2N+1 ("coefficient vector"); a (m, 2N+1) array holds m quantities.
Time derivatives follow exactly from d/dt = Omega d/dpsi, which is why only the junction
displacements cross the FMU boundary.
"""

from __future__ import annotations

import numpy as np


def coefficient_names(base: str, n: int) -> list[str]:
    """FMI variable names of one periodic quantity, in coefficient-vector order."""
    return ([f"{base}.mean"] + [f"{base}.cos_{k}" for k in range(1, n + 1)]
            + [f"{base}.sin_{k}" for k in range(1, n + 1)])


def harmonics_of(coeffs) -> int:
    return (np.shape(coeffs)[-1] - 1) // 2


def split(coeffs):
    """(mean, cos[1..N], sin[1..N]) of a coefficient vector (or of the last axis)."""
    c = np.asarray(coeffs, dtype=float)
    n = harmonics_of(c)
    return c[..., 0], c[..., 1:n + 1], c[..., n + 1:]


def azimuths(steps: int) -> np.ndarray:
    """`steps` equally spaced azimuths over one revolution, starting at psi = 0."""
    return 2.0 * np.pi * np.arange(steps) / steps


def evaluate(coeffs, psi) -> np.ndarray:
    """Series value(s) at azimuth(s) psi; coeffs (..., 2N+1) -> (..., len(psi))."""
    mean, cs, sn = split(coeffs)
    n = cs.shape[-1]
    k = np.arange(1, n + 1)
    arg = np.multiply.outer(k, np.atleast_1d(psi))  # (N, P)
    return (mean[..., None] + cs @ np.cos(arg) + sn @ np.sin(arg))


def derivative(coeffs, omega: float, order: int = 1) -> np.ndarray:
    """Coefficients of d^order x / dt^order, d/dt = Omega d/dpsi.

    d/dpsi (a cos n psi + b sin n psi) = n b cos n psi - n a sin n psi."""
    c = np.array(coeffs, dtype=float, copy=True)
    n = harmonics_of(c)
    k = np.arange(1, n + 1)
    for _ in range(order):
        mean, cs, sn = split(c)
        c = np.concatenate([np.zeros_like(mean)[..., None], omega * k * sn, -omega * k * cs],
                           axis=-1)
    return c


def as_dict(coeffs) -> dict:
    """{"mean": m, "cos": [c1..cN], "sin": [s1..sN]} (summary JSON form)."""
    mean, cs, sn = split(coeffs)
    return {"mean": float(mean), "cos": [float(v) for v in cs], "sin": [float(v) for v in sn]}


def amplitude(coeffs, n: int) -> float:
    """Amplitude sqrt(cos_n^2 + sin_n^2) of harmonic n (n = 0: |mean|)."""
    mean, cs, sn = split(coeffs)
    if n == 0:
        return float(abs(mean))
    return float(np.hypot(cs[n - 1], sn[n - 1]))
