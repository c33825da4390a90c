"""Quasi-static blade DOFs in the transient march (solver.quasi_static, docs/interface-inertia.md).

The elastic blade's axial DOFs (extension, ~20-30/rev on the AS350-class blade) lie far above
the band of a fixed-step coupling (64 steps/rev: Nyquist 32/rev, omega h = 2 at 20/rev) and
are the modes the one-step lag of an explicit coupling pumps. This wrapper drops their
RELATIVE-acceleration inertia: the blade equations and hub loads are evaluated with
qdd_s = 0 for the masked DOFs s,

    R(q, qd, qdd) -> R(q, qd, P_m qdd),   loads(q, qd, qdd) -> loads(q, qd, P_m qdd),

P_m the projection on the kept (massive) DOFs. Everything else stays: the hub acceleration's
inertial loads on the masked DOFs (the blade's absolute acceleration minus the relative part),
the centrifugal and Coriolis terms, stiffness and aerodynamics. A masked DOF then follows the
rest of the blade and the hub within the step (its equation is algebraic in q_s up to the
Coriolis term), so the blade mass it carries moves with the hub instantly and enters the
instantaneous inertia the fuselage carries (hub_inertia.effective_inertia). The transient's
model changes by the masked DOFs' relative inertia, of relative size (f / f_s)^2 at a
frequency f below their natural frequencies f_s (measured against the periodic answer,
which keeps the full model: docs/interface-inertia.md). The periodic mode never uses it.
"""
from __future__ import annotations

import numpy as np


class QuasiStaticBlade:
    """A blade model whose DOFs `mask` (bool, (ndof,)) carry no relative-acceleration inertia."""

    def __init__(self, blade, mask):
        self.inner = blade
        self.mask = np.asarray(mask, dtype=bool)
        self.keep = (~self.mask).astype(float)

    def __getattr__(self, name):
        return getattr(self.__dict__["inner"], name)

    def residual(self, q, qd, qdd, env):
        return self.inner.residual(q, qd, np.asarray(qdd) * self.keep, env)

    def jacobians(self, q, qd, qdd, env):
        blocks, tblocks, dR, dT = self.inner.jacobians(q, qd, np.asarray(qdd) * self.keep, env)
        blocks = list(blocks)
        blocks[2] = blocks[2] * self.keep            # d/dqdd_s = 0: the columns of the masked DOFs
        tblocks = list(tblocks)
        tblocks[2] = tblocks[2] * self.keep
        return blocks, tblocks, dR, dT

    def loads(self, q, qd, qdd, env):
        return self.inner.loads(q, qd, np.asarray(qdd) * self.keep, env)

    def observables(self, q, qd, qdd, env):
        return self.inner.observables(q, qd, np.asarray(qdd) * self.keep, env)


def axial_mask(blade) -> np.ndarray:
    """(ndof,) True at the axial (extension) DOFs of an elastic or modal blade (none for others)."""
    full = getattr(blade, "full", None)
    if hasattr(full, "st"):                                  # modal: its physical axial DOFs
        st = full.st
        axial = np.array([st.group[i] == "axial" for i in full.free_idx])
        return np.r_[np.zeros(blade.ndof - int(axial.sum()), bool), np.ones(int(axial.sum()), bool)]
    if hasattr(blade, "st"):
        st = blade.st
        return np.array([st.group[i] == "axial" for i in blade.free_idx], dtype=bool)
    return np.zeros(blade.ndof, dtype=bool)
