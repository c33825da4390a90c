"""Periodic steady state of the airframe, harmonic by harmonic (paper, eq. (32)).

Hub loads f(psi) = F_0 + sum_n (F_cn cos n psi + F_sn sin n psi), psi = Omega t. For
harmonic n the exact steady response is U_n with
    (K - (n Omega)^2 M + i n Omega C) U_n = F_n,   F_n = F_cn - i F_sn,
and u = Re(U_n e^{i n psi}) (cos part Re U_n, sin part -Im U_n). The zero harmonic is
the static answer (inertia relief on a free-free airframe, see model.py). Velocities
and accelerations follow exactly: V_n = i n Omega U_n, A_n = -(n Omega)^2 U_n.

The model is linear, so the response of the outputs (junction, stations) to the six hub
loads is precomputed once per (Omega, N) as receptance matrices H_n (outputs x 6); one
periodic step is then a few small matrix products.
"""
from __future__ import annotations

import numpy as np

from .model import FuselageModel


class PeriodicSolver:
    def __init__(self, model: FuselageModel, omega: float, harmonics: int):
        if not omega > 0:
            raise ValueError(f"omega must be > 0 for the periodic mode, got {omega}")
        self.model = model
        self.omega = float(omega)
        self.harmonics = int(harmonics)
        self.H = [model.receptance(0.0)]
        for n in range(1, self.harmonics + 1):
            self.H.append(model.receptance(n * self.omega))

    def solve(self, f_mean: np.ndarray, f_cos: np.ndarray, f_sin: np.ndarray):
        """f_mean (6,), f_cos/f_sin (N, 6) hub-load coefficients -> displacement
        coefficients of the outputs: mean (n_out,), cos (N, n_out), sin (N, n_out)."""
        mean = np.real(self.H[0] @ f_mean)
        nh = self.harmonics
        cos = np.zeros((nh, self.H[0].shape[0]))
        sin = np.zeros_like(cos)
        for n in range(1, nh + 1):
            u = self.H[n] @ (f_cos[n - 1] - 1j * f_sin[n - 1])
            cos[n - 1] = u.real
            sin[n - 1] = -u.imag
        return mean, cos, sin

    def derivative(self, cos: np.ndarray, sin: np.ndarray, order: int):
        """Coefficients of the order-th time derivative of a series (d/dt = Omega d/dpsi)."""
        c, s = cos.copy(), sin.copy()
        nw = self.omega * np.arange(1, len(c) + 1)[:, None]
        for _ in range(order):
            c, s = nw * s, -nw * c
        return c, s


def evaluate(mean, cos, sin, psi):
    """Value of a Fourier series at azimuth psi (arrays broadcast over the last axis)."""
    n = np.arange(1, len(cos) + 1)
    return mean + np.cos(n * psi) @ cos + np.sin(n * psi) @ sin
