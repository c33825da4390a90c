"""Fourier series of one rotor period, x(psi) = mean + sum_n (c_n cos n psi + s_n sin n psi).

The periodic exchange across the FMI boundary and the time collocation of the
periodic solver (section 2.8) both use these helpers. psi = Omega t.
"""
from __future__ import annotations

import numpy as np


def grid(nt: int) -> np.ndarray:
    """Collocation azimuths psi_j = 2 pi j / nt, j = 0..nt-1."""
    return 2.0 * np.pi * np.arange(nt) / nt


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


def coefficients(samples: np.ndarray, n_harm: int, axis: int = -1):
    """(mean, cos[n_harm], sin[n_harm]) of samples on grid(nt) along `axis`.

    Harmonics the grid cannot resolve (n >= nt/2) are returned as zero.
    """
    x = np.moveaxis(np.asarray(samples), axis, -1)
    nt = x.shape[-1]
    X = np.fft.rfft(x, axis=-1) / nt
    mean = X[..., 0].real
    cos = np.zeros(x.shape[:-1] + (n_harm,))
    sin = np.zeros(x.shape[:-1] + (n_harm,))
    nmax = min(n_harm, (nt - 1) // 2)
    cos[..., :nmax] = 2.0 * X[..., 1:nmax + 1].real
    sin[..., :nmax] = -2.0 * X[..., 1:nmax + 1].imag
    return mean, cos, sin


def evaluate(mean, cos, sin, psi, derivative: int = 0):
    """d^k x / dpsi^k at azimuths psi (any shape) for coefficient arrays (..., n_harm).

    mean has shape (...), cos/sin (..., n_harm); the result has shape (...) + psi.shape.
    """
    mean = np.asarray(mean, dtype=float)
    cos = np.asarray(cos, dtype=float)
    sin = np.asarray(sin, dtype=float)
    psi = np.asarray(psi, dtype=float)
    n = np.arange(1, cos.shape[-1] + 1)
    arg = n[:, None] * psi.reshape(1, -1)                   # (H, P)
    c, s = np.cos(arg), np.sin(arg)
    # d^k/dpsi^k of cos(n psi) and sin(n psi): rotate by k quarter turns, scale by n^k
    k = derivative % 4
    basis = [(c, s), (-s, c), (-c, -s), (s, -c)][k]
    scale = n.astype(float) ** derivative
    out = np.einsum("...h,hp->...p", cos * scale, basis[0]) + np.einsum("...h,hp->...p", sin * scale, basis[1])
    if derivative == 0:
        out = out + mean[..., None]
    return out.reshape(mean.shape + psi.shape)
