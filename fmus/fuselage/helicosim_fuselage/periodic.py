"""Periodic steady state of the airframe, harmonic by harmonic (paper, eq. (32)).

Hub loads f(psi) = F_0 + sum_n (F_cn cos n psi + F_sn sin n psi), psi = Omega t. For
harmonic n the exact steady response is U_n with
    (K - (n Omega)^2 M + i n Omega C) U_n = F_n,   F_n = F_cn - i F_sn,
and u = Re(U_n e^{i n psi}) (cos part Re U_n, sin part -Im U_n). The zero harmonic is
the static answer (inertia relief on a free-free airframe, see model.py). Velocities
and accelerations follow exactly: V_n = i n Omega U_n, A_n = -(n Omega)^2 U_n.

The model is linear, so the response of the outputs (junction, stations) to the six hub
loads is precomputed once per (Omega, N) as receptance matrices H_n (outputs x 6); one
periodic step is then a few small matrix products. On a free-free airframe the rigid-body
rotations also carry the load stiffness of the mean hub load (model.load_stiffness, rank 6
on the rigid-body coordinates: (A_n + D K D^T) U_n = B F_n), applied per step by the
Woodbury identity to the precomputed solves A_n^-1 [B, D]: the periodic map is then affine
in the harmonics for a given mean load (a 24 kN hover thrust changes the 3/rev rigid-body
rotation by h T / (I w^2) = 0.15 %).
"""
from __future__ import annotations

import numpy as np

from .fmi import fourier
from .model import FuselageModel


class PeriodicSolver:
    def __init__(self, model: FuselageModel, omega: float, harmonics: int):
        if not omega > 0:
            raise ValueError(f"omega must be > 0 for the periodic mode, got {omega}")
        self.model = model
        self.omega = float(omega)
        self.harmonics = int(harmonics)
        self.H = [model.receptance(0.0)]
        self._preload_terms = []          # per harmonic n >= 1: (O D-solve, D^T B-solve, D^T D-solve)
        out = model.out_rows
        B = model.B.toarray() if hasattr(model.B, "toarray") else np.asarray(model.B)
        D = getattr(model, "rigid_dual", None) if model.free_free else None
        for n in range(1, self.harmonics + 1):
            sol = model.dynamic_solver(n * self.omega)
            xb = sol.solve(B.astype(complex))
            self.H.append(np.asarray(out @ xb))
            if D is not None:
                xd = sol.solve(D.astype(complex))
                self._preload_terms.append((np.asarray(out @ xd), D.T @ xb, D.T @ xd))

    def solve(self, loads: np.ndarray) -> np.ndarray:
        """Hub-load coefficients (6, 2N+1) (Fx..Mz, the shared layout of fourier.py) ->
        displacement coefficients (n_out, 2N+1) of the outputs (junction x..rz, then the
        station translations, model.out_rows)."""
        nh = self.harmonics
        if np.shape(loads) != (6, 2 * nh + 1):
            raise ValueError(f"hub loads must be (6, {2 * nh + 1}) coefficients, got {np.shape(loads)}")
        f_mean, f_cos, f_sin = fourier.split(loads)
        out = fourier.zeros(self.H[0].shape[0], nh)
        out[:, 0] = np.real(self.H[0] @ f_mean)
        k = self.model.load_stiffness(f_mean) if self._preload_terms else None
        for n in range(1, nh + 1):
            h = self.H[n]
            if k is not None:
                od, db, dd = self._preload_terms[n - 1]
                h = h - od @ (k @ np.linalg.solve(np.eye(6) + dd @ k, db))
            u = h @ (f_cos[:, n - 1] - 1j * f_sin[:, n - 1])
            out[:, n] = u.real               # cos_n
            out[:, nh + n] = -u.imag         # sin_n
        return out
