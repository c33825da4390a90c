"""Start of a transient march: the blades at rest in the rotating frame, in quasi-static equilibrium.

The march begins from R(q, 0, 0) = 0 at t0 (centrifugal stretch, coning, elastic deflection
under the t0 loads) rather than from the undeformed blade, on which the t0 loads act as an
impulse (which a stiff axial DOF turns into a violent start). Newton's method on the static
equations, with the model's exact stiffness (or its complex-step columns).
"""
from __future__ import annotations

import numpy as np

from . import complex_step

MAX_ITERATIONS = 50
TOLERANCE = 1e-12       # on max |dq| relative to 1 + max |q|


def quasi_static_equilibrium(blade, env, blades: int) -> np.ndarray:
    """q (blades, ndof) with blade.residual(q, 0, 0, env) = 0. Newton from the undeformed
    blade; when that does not converge (a blade clamped at the axis: linearized about the
    unstretched blade, it lacks the centrifugal stiffening, and the first step throws the
    tip metres away), again from the blade's own initial guess (the elastic blade: its
    steady stretched state in vacuum); if that does not converge either, the first result
    as before; zeros if it is not finite (then the march starts undeformed)."""
    n = blade.ndof
    z = np.zeros((blades, n))
    if not n:
        return z.copy()
    q, converged = _newton(blade, env, z.copy(), z)
    if not converged:
        start = np.broadcast_to(blade.initial_guess(env), (blades, n)).astype(float)
        retry, converged = _newton(blade, env, start, z)
        if converged:
            q = retry
    if not np.all(np.isfinite(q)):
        q = z.copy()
    return q


def _newton(blade, env, q, z):
    n = blade.ndof
    for _ in range(MAX_ITERATIONS):
        R, _ = blade.residual(q, z, z, env)
        if hasattr(blade, "jacobians"):
            K = blade.jacobians(q, z, z, env)[0][0]
        else:
            K = complex_step.columns(lambda e: blade.residual(q + e, z, z, env)[0], n)
        dq = -np.linalg.solve(K, R[..., None])[..., 0]
        q = q + dq
        if np.max(np.abs(dq)) <= TOLERANCE * (1.0 + np.max(np.abs(q))):
            return q, True
    return q, False
