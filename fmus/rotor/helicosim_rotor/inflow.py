"""Induced inflow models: fixed, uniform momentum theory (hover and Glauert), Drees.

The induced velocity v_i = Omega R lambda_i(r, psi) acts down the shaft (-z1).
The flight condition (issue 2 contract): mu = V cos(alpha_F)/(Omega R),
mu_z = V sin(alpha_F)/(Omega R) (alpha_F > 0 tilts the disk forward, which makes
the free stream go down through the disk), total inflow lambda = mu_z + lambda_0.

- fixed:   lambda_0 is given.
- uniform: Glauert's momentum theory, 2 lambda_0 sqrt(mu^2 + lambda^2) = C_T,
           which is hover momentum theory at mu = 0. C_T = T/(rho pi R^2 (Omega R)^2)
           with T the period-mean aerodynamic thrust along the shaft; the periodic
           solver iterates lambda_0 together with the blade motion (one Newton system).
- drees:   lambda_i = lambda_0 (1 + kx (r/R) cos psi + ky (r/R) sin psi), lambda_0 from
           the same momentum balance, kx = 4/3 (1 - cos chi - 1.8 mu^2)/sin chi,
           ky = -2 mu, wake skew tan chi = mu/lambda (Drees 1949, as tabulated in
           Leishman, Principles of Helicopter Aerodynamics, 2nd ed., table 3.1).

A tiny EPS keeps the momentum equation differentiable at zero thrust in hover
(sqrt(mu^2 + lambda^2 + EPS^2)); its effect on lambda_0 is of relative order
(EPS/lambda)^2 < 1e-9 for any thrusting rotor.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import complex_step

MODELS = ("fixed", "uniform", "drees")
EPS = 1e-6


@dataclass(frozen=True)
class InflowModel:
    model: str
    mu: float
    mu_z: float
    fixed_ratio: float = 0.0

    def __post_init__(self):
        if self.model not in MODELS:
            raise ValueError(f"inflow model must be one of {', '.join(MODELS)}, not {self.model!r}")

    @property
    def iterated(self) -> bool:
        """Whether lambda_0 is an unknown of the periodic problem."""
        return self.model != "fixed"

    def momentum_residual(self, lambda0, CT):
        """Glauert momentum balance 2 lambda_0 sqrt(mu^2 + lambda^2) - C_T (complex-step safe)."""
        lam = self.mu_z + lambda0
        return 2.0 * lambda0 * np.sqrt(self.mu ** 2 + lam ** 2 + EPS ** 2) - CT

    def solve_momentum(self, CT: float) -> float:
        """lambda_0 for a given C_T (Newton on the scalar momentum equation)."""
        if self.model == "fixed":
            return self.fixed_ratio
        lam0 = np.sqrt(max(abs(CT), 1e-8) / 2.0) * np.sign(CT if CT != 0 else 1.0)
        for _ in range(100):
            f = self.momentum_residual(lam0, CT)
            h = complex_step.H
            df = self.momentum_residual(lam0 + 1j * h, CT).imag / h
            step = f / df
            lam0 -= step
            if abs(step) < 1e-15 * (1 + abs(lam0)):
                break
        return float(lam0)

    def drees_coefficients(self, lambda0):
        """(kx, ky) of Drees' linear inflow; zero for the other models and in hover."""
        if self.model != "drees" or self.mu == 0.0:
            return 0.0 * lambda0, 0.0 * lambda0
        lam = self.mu_z + lambda0
        # chi = atan2(mu, lambda), written with arctan so complex steps pass through
        chi = np.arctan(self.mu / lam) + np.pi * (np.real(lam) < 0)
        kx = 4.0 / 3.0 * (1.0 - np.cos(chi) - 1.8 * self.mu ** 2) / np.sin(chi)
        ky = -2.0 * self.mu + 0.0 * lambda0
        return kx, ky

    def local(self, lambda0, r_over_R, psi):
        """lambda_i at radial stations r/R and blade azimuths psi (broadcast)."""
        if self.model == "fixed":
            return self.fixed_ratio + 0.0 * r_over_R * psi
        kx, ky = self.drees_coefficients(lambda0)
        return lambda0 * (1.0 + kx * r_over_R * np.cos(psi) + ky * r_over_R * np.sin(psi))
