"""Modal reduction of the elastic blade: the paper's "generalized coordinates" (section 2.7).

q_free = q_s + Phi eta, with q_s the steady deformed state in vacuum at the rotor speed and
collective pitch and Phi the first `rotor.blade.modes` undamped, Coriolis-free vacuum modes
about it (structure.BladeStructure.modes), restricted to the bending, torsion and root DOFs;
every axial DOF stays a physical coordinate (in the moderate-deflection strain
u' + (v'^2 + w'^2)/2 the stretch must follow the bending foreshortening, which truncated
high-frequency axial modes cannot). The reduced equations are the Galerkin projection
Phi^T R(q_s + Phi eta, ...) = 0 of eq. (30), still fully nonlinear.
"""
from __future__ import annotations

import numpy as np

from .base import BladeEnvironment, BladeLoads


class ModalElasticBlade:
    """BladeModel interface in modal coordinates around an ElasticBlade."""

    def __init__(self, blade, n_modes: int, Omega: float, pitch: float):
        self.full = blade
        st = blade.st
        res = st.modes(Omega, pitch_control=pitch, n_modes=st.ndof, coriolis=False, damping=False)
        if not res.steady.success:
            raise RuntimeError(f"modal reduction: steady state not found ({res.steady.message})")
        self.q_s = res.steady.q[blade.free_idx]
        Phi = np.real(res.shapes[blade.free_idx])
        axial = np.array([st.group[i] == "axial" for i in blade.free_idx])
        bending = [k for k, t in enumerate(res.types) if t != "axial"][:n_modes]
        Phi = Phi[:, bending]
        Phi[axial] = 0.0
        E = np.eye(blade.ndof)[:, axial]
        self.Phi = np.concatenate([Phi, E], 1)
        self.frequencies = res.frequencies[bending]
        self.types = [res.types[k] for k in bending]
        self.ndof = self.Phi.shape[1]
        self.dof_names = tuple([f"mode{k + 1}_{t}" for k, t in enumerate(self.types)]
                               + [blade.dof_names[i] for i in np.where(axial)[0]])
        self.observable_names = blade.observable_names
        self.residual_scale = np.abs(self.Phi).T @ np.broadcast_to(blade.residual_scale, (blade.ndof,))

    def _to_full(self, q, qd, qdd):
        P = self.Phi
        return self.q_s + np.asarray(q) @ P.T, np.asarray(qd) @ P.T, np.asarray(qdd) @ P.T

    def residual(self, q, qd, qdd, env: BladeEnvironment):
        R, T = self.full.residual(*self._to_full(q, qd, qdd), env)
        return R @ self.Phi, T

    def jacobians(self, q, qd, qdd, env: BladeEnvironment):
        blocks, tblocks, dR, dT = self.full.jacobians(*self._to_full(q, qd, qdd), env)
        P = self.Phi
        return ([P.T @ B @ P for B in blocks], [t @ P for t in tblocks], dR @ P, dT)

    def loads(self, q, qd, qdd, env: BladeEnvironment) -> BladeLoads:
        return self.full.loads(*self._to_full(q, qd, qdd), env)

    def observables(self, q, qd, qdd, env: BladeEnvironment) -> dict:
        return self.full.observables(*self._to_full(q, qd, qdd), env)

    def initial_guess(self, env: BladeEnvironment) -> np.ndarray:
        return np.zeros(np.shape(env.psi) + (self.ndof,))
