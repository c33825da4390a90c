"""Implicit time marching of the nonlinear blade equations (eq. 30).

Generalized-alpha (Chung & Hulbert 1993, in the form of Arnold & Bruls 2007 that
enforces eq. (30) exactly at the step ends), with Newton iterations per step.
Second-order accurate; rho_inf < 1 damps the highest (numerical) frequencies
without touching the rotor's low-frequency response. The blades are independent
given the inflow, so each blade solves its own ndof x ndof Newton system.
The Newton matrix M + gamma' h C + beta' h^2 K comes from the model's exact linearization
(or complex-step differentiation of the residual along each DOF), once per step and again
when the corrections stop contracting; a step that does not converge raises
TransientStepError instead of returning an unconverged state.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from . import complex_step


class TransientStepError(RuntimeError):
    """A time step whose Newton iteration did not converge (the march stops loudly)."""


@dataclass
class GeneralizedAlpha:
    rho_inf: float = 0.9

    def __post_init__(self):
        r = self.rho_inf
        self.alpha_m = (2 * r - 1) / (r + 1)
        self.alpha_f = r / (r + 1)
        self.gamma = 0.5 + self.alpha_f - self.alpha_m
        self.beta = 0.25 * (self.gamma + 0.5) ** 2

    def step(self, residual: Callable, q, qd, qdd, a, h: float, *, tol: float = 1e-10, max_iter: int = 20,
             jacobians: Callable | None = None):
        """Advance (q, qd, qdd, a) of shape (nb, ndof) over h; residual(q, qd, qdd) -> (nb, ndof).

        jacobians(q, qd, qdd) -> (dR/dq, dR/dqd, dR/dqdd), each (nb, ndof, ndof), when the
        model has its own exact linearization (else complex step along each DOF)."""
        am, af, g, b = self.alpha_m, self.alpha_f, self.gamma, self.beta
        n = q.shape[-1]
        c = (1 - af) / (1 - am)                      # d a_{n+1} / d qdd_{n+1}
        qdd_new = qdd.copy()

        def predict(x):
            a_new = (af * qdd + (1 - af) * x - am * a) / (1 - am)
            q_new = q + h * qd + h * h * ((0.5 - b) * a + b * a_new)
            qd_new = qd + h * ((1 - g) * a + g * a_new)
            return q_new, qd_new, a_new

        if n == 0:
            return q, qd, qdd, a, 0
        J = None
        last = np.inf
        converged = False
        for it in range(1, max_iter + 1):
            q_new, qd_new, a_new = predict(qdd_new)
            R = residual(q_new, qd_new, qdd_new)
            if J is None:
                # Newton matrix at the first iterate (modified Newton): within one step it
                # changes little, and the converged answer does not depend on it; it is
                # retaken below when the corrections stop contracting
                if jacobians is not None:
                    A, B, C = jacobians(q_new, qd_new, qdd_new)
                    J = C + (h * g * c) * B + (h * h * b * c) * A
                else:
                    J = complex_step.columns(
                        lambda e: residual(q_new + h * h * b * c * e, qd_new + h * g * c * e, qdd_new + e), n)
            dx = -np.linalg.solve(J, R[..., None])[..., 0]
            qdd_new = qdd_new + dx
            size = float(np.max(np.abs(dx)))
            if not np.isfinite(size):
                break
            if size <= tol * (1.0 + np.max(np.abs(qdd_new))):
                converged = True
                break
            if size > 0.5 * last:
                J = None            # slow contraction: a fresh Newton matrix at the next iterate
            last = size
        if not converged:
            raise TransientStepError(f"generalized-alpha step (h = {h:.3g} s) did not converge in {it} Newton "
                                     f"iterations (last correction {size:.3e}); reduce the step "
                                     f"(solver.steps_per_rev) or check the inputs")
        q_new, qd_new, a_new = predict(qdd_new)
        return q_new, qd_new, qdd_new, a_new, it
