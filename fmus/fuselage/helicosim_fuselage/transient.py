"""Transient response of the airframe: implicit Newmark integration of eq. (32),
average acceleration (gamma = 1/2, beta = 1/4: unconditionally stable, second order, no
numerical damping). The effective matrix K + 4/h^2 M + 2/h C (+ the rank-r trim and
modal-damping terms, see model.py) is factorized once per step size and reused.

The free-free trim controller f = -M R (k_p q + k_d q' + k_i z), q = R^T M u, z' = q,
is integrated with the trapezoidal rule, consistent with the average-acceleration scheme.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse.linalg as spla

from .model import FuselageModel, LowRankSolver


class NewmarkIntegrator:
    """State: u, v, a (reduced DOFs), z (trim integral, 6) and the time t."""

    def __init__(self, model: FuselageModel):
        self.model = model
        n = model.n
        self.u = np.zeros(n)
        self.v = np.zeros(n)
        self.a = np.zeros(n)
        self.z = np.zeros(6)
        self.started = False
        self._solvers: dict[float, LowRankSolver] = {}
        self._mass_solver = None

    # state handling (copies, for FMU get/set state)
    def get_state(self):
        return (self.u.copy(), self.v.copy(), self.a.copy(), self.z.copy(), self.started)

    def set_state(self, state):
        u, v, a, z, started = state
        self.u, self.v, self.a, self.z, self.started = u.copy(), v.copy(), a.copy(), z.copy(), started

    def _solver(self, h: float) -> LowRankSolver:
        if h not in self._solvers:
            if len(self._solvers) >= 4:          # variable step sizes: keep the newest few
                self._solvers.pop(next(iter(self._solvers)))
            m = self.model
            a = (m.K + (4.0 / h**2) * m.inertia() + (2.0 / h) * m.C).tocsc()
            s_trim = None
            if m.free_free:
                kp, kd, ki = m.trim_gains
                s_trim = kp + 2.0 * kd / h + 0.5 * h * ki
            u, s = m.lowrank_terms(s_trim, 2.0 / h)
            self._solvers[h] = LowRankSolver(a, u, s)
        return self._solvers[h]

    def _internal_force(self, u, v):
        """C v + K u + trim + modal damping (everything but inertia), reduced DOFs."""
        m = self.model
        f = m.C @ v + m.K @ u
        if m.free_free:
            kp, kd, ki = m.trim_gains
            mr = m.M @ m.R
            f = f + mr @ (kp * (m.R.T @ (m.M @ u)) + kd * (m.R.T @ (m.M @ v)) + ki * self.z)
        md = m.damping_lowrank()
        if md is not None:
            f = f + md[0] @ (md[1] * (md[0].T @ v))
        return f

    def start(self, f: np.ndarray):
        """Initial acceleration from equilibrium M a0 = f - (C v + K u) on the DOFs that
        carry mass (massless DOFs have no acceleration of their own)."""
        m = self.model
        r = f - self._internal_force(self.u, self.v)
        mi = m.inertia()
        md = np.abs(mi.diagonal()) > 0
        a = np.zeros(m.n)
        if np.any(md):
            mm = mi[md][:, md].tocsc()
            try:
                a[md] = spla.splu(mm).solve(r[md])
            except RuntimeError:
                a[md] = spla.lsqr(mm, r[md], atol=1e-14, btol=1e-14)[0]
        self.a = a
        self.started = True

    def step(self, f: np.ndarray, h: float):
        """Advance by h with the load f held over the step (equilibrium at t + h)."""
        if not self.started:
            self.start(f)
        m = self.model
        u, v, a = self.u, self.v, self.a
        rhs = f + m.inertia() @ ((4.0 / h**2) * u + (4.0 / h) * v + a) + m.C @ ((2.0 / h) * u + v)
        if m.free_free:
            kp, kd, ki = m.trim_gains
            mr = m.M @ m.R
            q = m.R.T @ (m.M @ u)
            rhs = rhs + mr @ (kd * (m.R.T @ (m.M @ ((2.0 / h) * u + v))) - ki * (self.z + 0.5 * h * q))
        md = m.damping_lowrank()
        if md is not None:
            rhs = rhs + md[0] @ (md[1] * (md[0].T @ ((2.0 / h) * u + v)))
        un = self._solver(h).solve(rhs)
        vn = (2.0 / h) * (un - u) - v
        an = (4.0 / h**2) * (un - u) - (4.0 / h) * v - a
        if m.free_free:
            self.z = self.z + 0.5 * h * (m.R.T @ (m.M @ u) + m.R.T @ (m.M @ un))
        self.u, self.v, self.a = un, vn, an
