"""Periodic quantities as truncated Fourier series: the one coefficient layout of helicosim.

    x(psi) = mean + sum_{n=1..N} (cos_n cos(n psi) + sin_n sin(n psi)),   psi = Omega t

A series is a "coefficient vector" [mean, cos_1..cos_N, sin_1..sin_N] of length 2N+1; an
array (..., 2N+1) holds many quantities (e.g. the six hub loads, (6, 2N+1)). Every
package works in this layout. At the FMI boundary the vector is `pack`ed into the fixed
slots of contract.py (N = H_MAX, unused harmonics zero) and `unpack`ed from them.

Time derivatives follow exactly from d/dt = Omega d/dpsi, which is why only the junction
displacements cross the FMU boundary (velocities and accelerations are derived). The
collocation helpers (`grid`, `differentiation_matrix`, `from_samples`) serve the rotor's
periodic solver (paper section 2.8: the periodic response on an equally spaced azimuth
grid).
"""
from __future__ import annotations

import numpy as np

from .contract import H_MAX


def harmonics_of(coeffs) -> int:
    """N of a coefficient vector (or of the last axis of an array)."""
    return (np.shape(coeffs)[-1] - 1) // 2


def split(coeffs):
    """(mean (...), cos (..., N), sin (..., N)) views of a coefficient array."""
    c = np.asarray(coeffs, dtype=float)
    n = harmonics_of(c)
    return c[..., 0], c[..., 1:n + 1], c[..., n + 1:]


def join(mean, cos, sin) -> np.ndarray:
    """The coefficient array of (mean (...), cos (..., N), sin (..., N))."""
    mean = np.asarray(mean, dtype=float)
    return np.concatenate([mean[..., None], np.asarray(cos, dtype=float),
                           np.asarray(sin, dtype=float)], axis=-1)


def zeros(shape, harmonics: int) -> np.ndarray:
    """Zero coefficient arrays: shape + (2N+1,)."""
    shape = (shape,) if isinstance(shape, int) else tuple(shape)
    return np.zeros(shape + (2 * harmonics + 1,))


def pack(coeffs) -> np.ndarray:
    """Coefficients (..., 2N+1) -> FMI slots (..., 2 H_MAX + 1); harmonics above N are 0."""
    mean, cos, sin = split(coeffs)
    n = cos.shape[-1]
    if n > H_MAX:
        raise ValueError(f"{n} harmonics do not fit the {H_MAX} FMI slots")
    out = np.zeros(mean.shape + (2 * H_MAX + 1,))
    out[..., 0] = mean
    out[..., 1:n + 1] = cos
    out[..., H_MAX + 1:H_MAX + 1 + n] = sin
    return out


def unpack(slots, harmonics: int) -> np.ndarray:
    """FMI slots (..., 2 H_MAX + 1) -> the first `harmonics` coefficients (..., 2N+1)."""
    s = np.asarray(slots, dtype=float)
    n = int(harmonics)
    return np.concatenate([s[..., :1], s[..., 1:n + 1], s[..., H_MAX + 1:H_MAX + 1 + n]], axis=-1)


def blade_passage_mask(harmonics: int, blades: int) -> np.ndarray:
    """1 for the mean and the multiples of N_b per rev, 0 elsewhere, in the layout of a
    coefficient vector: the harmonics of the hub loads and the hub motion of N_b identical
    blades (the master's `coupling.filter`, the rotor's one-blade reduction)."""
    keep = (np.arange(1, harmonics + 1) % blades == 0).astype(float)
    return np.concatenate([[1.0], keep, keep])


def flat_index(mask, rows: int) -> np.ndarray:
    """Flat indices, in a (rows, 2N+1) coefficient array, of the coefficients a mask (2N+1,)
    keeps (e.g. blade_passage_mask for the six hub loads or junction components)."""
    return np.flatnonzero(np.tile(np.asarray(mask) != 0, rows))


# --------------------------------------------------------------------------- evaluation

def grid(nt: int) -> np.ndarray:
    """Collocation azimuths psi_j = 2 pi j / nt, j = 0..nt-1."""
    return 2.0 * np.pi * np.arange(nt) / nt


def evaluate(coeffs, psi, derivative: int = 0) -> np.ndarray:
    """d^k x / dpsi^k at azimuths psi (any shape): coeffs (..., 2N+1) -> (...) + psi.shape."""
    mean, cos, sin = split(coeffs)
    psi = np.asarray(psi, dtype=float)
    n = np.arange(1, cos.shape[-1] + 1)
    arg = n[:, None] * psi.reshape(1, -1)                   # (N, P)
    c, s = np.cos(arg), np.sin(arg)
    # d^k/dpsi^k of cos(n psi) and sin(n psi): rotate by k quarter turns, scale by n^k
    basis = [(c, s), (-s, c), (-c, -s), (s, -c)][derivative % 4]
    scale = n.astype(float) ** derivative
    out = (np.einsum("...h,hp->...p", cos * scale, basis[0])
           + np.einsum("...h,hp->...p", sin * scale, basis[1]))
    if derivative == 0:
        out = out + mean[..., None]
    return out.reshape(mean.shape + psi.shape)


def derivative(coeffs, omega: float, order: int = 1) -> np.ndarray:
    """Coefficients of d^order x / dt^order, d/dt = Omega d/dpsi:
    d/dpsi (a cos n psi + b sin n psi) = n b cos n psi - n a sin n psi."""
    c = np.array(coeffs, dtype=float, copy=True)
    k = np.arange(1, harmonics_of(c) + 1)
    for _ in range(order):
        mean, cs, sn = split(c)
        c = join(np.zeros_like(mean), omega * k * sn, -omega * k * cs)
    return c


def from_samples(samples, harmonics: int, axis: int = -1) -> np.ndarray:
    """Coefficients (..., 2N+1) of samples on grid(nt) along `axis` (moved to the end).
    Harmonics the grid cannot resolve (n >= nt/2) are zero."""
    x = np.moveaxis(np.asarray(samples), axis, -1)
    nt = x.shape[-1]
    X = np.fft.rfft(x, axis=-1) / nt
    out = np.zeros(x.shape[:-1] + (2 * harmonics + 1,))
    nmax = min(harmonics, (nt - 1) // 2)
    out[..., 0] = X[..., 0].real
    out[..., 1:nmax + 1] = 2.0 * X[..., 1:nmax + 1].real
    out[..., harmonics + 1:harmonics + 1 + nmax] = -2.0 * X[..., 1:nmax + 1].imag
    return out


def differentiation_matrix(nt: int) -> np.ndarray:
    """Spectral d/dpsi on the periodic grid of nt points (exact for the trig interpolant).

    For even nt the Nyquist mode has no well-defined derivative; it is given zero
    derivative, so D2 = D @ D is consistent with D (the Nyquist component is then
    governed quasi-statically by the stiffness, which is harmless).
    """
    k = np.fft.fftfreq(nt, d=1.0 / nt)
    if nt % 2 == 0:
        k[nt // 2] = 0.0
    eye = np.eye(nt)
    return np.real(np.fft.ifft(1j * k[:, None] * np.fft.fft(eye, axis=0), axis=0))


# --------------------------------------------------------------------------- reporting

def amplitude(coeffs, n: int) -> float:
    """Amplitude sqrt(cos_n^2 + sin_n^2) of harmonic n (n = 0: |mean|)."""
    mean, cs, sn = split(coeffs)
    if n == 0:
        return float(abs(mean))
    return float(np.hypot(cs[n - 1], sn[n - 1]))


def as_dict(coeffs) -> dict:
    """{"mean": m, "cos": [c1..cN], "sin": [s1..sN]} (summary JSON form)."""
    mean, cs, sn = split(coeffs)
    return {"mean": float(mean), "cos": [float(v) for v in cs], "sin": [float(v) for v in sn]}
