"""Assembled finite-element blade: root DOFs, steady deformed state, vacuum modes.

Assembles the 15-dof elements (shape.py, strain_energy.py, inertia.py; Xiong & Yu section 2.2) with the
shared root DOFs q16-q18 (beta, zeta, theta_p; Appendix D) into one blade, adds the
root springs/dampers and the control-system pitch stiffness (the Q^C of eq. 30),
finds the steady deformed state under rotation by Newton iterations on eq. (30)
with all rates zero, and linearizes eq. (30) about it (eq. 31 with the mass,
gyroscopic and stiffness matrices of eqs. 7, 13-15, 18-19) for the natural
frequencies in vacuum, in the rotating frame.

Global DOF layout (ndof = 3 + 9 n_elements):
    [beta, zeta, theta_p,
     element 1 interior (u3, u4, phi5), node 1 (u, v, v', w, w', phi),
     element 2 interior, node 2, ...]
Node 0 (the attachment, x = 0) is clamped to the pitch-bearing frame: the blade's
rigid motion is carried by the root DOFs. A locked root DOF keeps a prescribed
value (0 for flap and lag, the control pitch for pitch) and is dropped from the
unknowns.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .hinge_chain import RootGeometry
from .inertia import inertial_density, inertial_forces, inertial_mass_density
from .linearization import chain_points, point_tangents
from ..fmi import InputError
from .section import SOURCE, BladeSections
from .shape import NDOF, interpolation_matrices, local_variables
from .strain_energy import elastic_forces

ROOT_NAMES = ("flap", "lag", "pitch")
NODE_FIELDS = ("u", "v", "v'", "w", "w'", "phi")
GROUP_OF_FIELD = {"u": "axial", "v": "lag", "v'": "lag", "w": "flap", "w'": "flap", "phi": "torsion",
                  "u3": "axial", "u4": "axial", "phi5": "torsion",
                  "beta": "flap", "zeta": "lag", "theta_p": "torsion"}


@dataclass
class RootConfig:
    """Root DOFs: geometry, which are free, springs [N m/rad] and dampers [N m s/rad]."""
    geometry: RootGeometry = field(default_factory=RootGeometry)
    locked: tuple[str, ...] = ()
    stiffness: tuple[float, float, float] = (0.0, 0.0, 0.0)     # flap, lag, pitch (control system)
    damping: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @property
    def free(self) -> tuple[bool, bool, bool]:
        return tuple(n not in self.locked for n in ROOT_NAMES)

    @property
    def attachment(self) -> float:
        g = self.geometry
        return g.b0 + g.d0 + g.a0 + g.s0


@dataclass
class FrameMotion:
    """Motion of R1 seen by the blade, R1 components (eq. 16): shapes (..., 3)."""
    omega: np.ndarray                       # angular velocity [rad/s], includes Omega about z1
    alpha: np.ndarray = None                # angular acceleration [rad/s^2]
    acc: np.ndarray = None                  # hub-centre acceleration (minus gravity if wanted) [m/s^2]

    def __post_init__(self):
        self.omega = np.asarray(self.omega)
        z = np.zeros(self.omega.shape)
        self.alpha = z if self.alpha is None else np.asarray(self.alpha)
        self.acc = z if self.acc is None else np.asarray(self.acc)

    @classmethod
    def steady(cls, Omega: float) -> "FrameMotion":
        return cls(np.array([0.0, 0.0, float(Omega)]))


@dataclass
class SteadyResult:
    q: np.ndarray
    success: bool
    message: str
    nit: int
    residual: float


@dataclass
class ModesResult:
    Omega: float
    frequencies: np.ndarray      # rad/s, sorted
    damping_ratios: np.ndarray
    types: list
    shapes: np.ndarray           # (ndof, n_modes), complex, full DOF vector
    energy_fractions: np.ndarray  # (n_modes, 4): axial, flap, lag, torsion kinetic-energy shares
    steady: SteadyResult


GROUPS = ("axial", "flap", "lag", "torsion")


class BladeStructure:
    """One elastic blade (structure and inertia, no aerodynamics)."""

    def __init__(self, sections: BladeSections, radius: float, root: RootConfig | None = None,
                 elements: int = 8, gauss: int = 5):
        self.root = root or RootConfig()
        self.radius = float(radius)
        self.sections = sections
        if int(elements) != elements or elements < 1:
            raise InputError(SOURCE, "rotor.blade.elements", f"must be an integer >= 1, got {elements!r}")
        self.n_el = int(elements)
        self.attach = self.root.attachment
        self.length = self.radius - self.attach
        if self.length <= 0:
            raise InputError(SOURCE, "rotor.root", "the blade attachment lies at or beyond the tip")
        self.nodes = np.linspace(0.0, self.length, self.n_el + 1)
        self.le = np.diff(self.nodes)
        s, w = np.polynomial.legendre.leggauss(gauss)
        self.s_g = s
        self.x_g = self.nodes[:-1, None] + 0.5 * self.le[:, None] * (1.0 + s)
        self.wdet = 0.5 * self.le[:, None] * w
        self.r_g = self.attach + self.x_g
        self.sec = sections.at(self.r_g)
        self.Nk, self.B = interpolation_matrices(s, self.le)
        self.ndof = 3 + 9 * self.n_el
        self._build_maps()

    # -- DOF bookkeeping ---------------------------------------------------------------
    def _build_maps(self):
        n = self.n_el
        edofs = -np.ones((n, NDOF), dtype=int)
        names = ["beta", "zeta", "theta_p"] + [""] * (9 * n)
        node_x = np.zeros(self.ndof)
        for e in range(n):
            base = 3 + 9 * e
            for k, loc in enumerate((12, 13, 14)):
                edofs[e, loc] = base + k
                names[base + k] = ("u3", "u4", "phi5")[k]
            for k in range(6):
                edofs[e, 6 + k] = base + 3 + k
                names[base + 3 + k] = NODE_FIELDS[k]
                node_x[base + 3 + k] = self.nodes[e + 1]
                if e > 0:
                    edofs[e, k] = 3 + 9 * (e - 1) + 3 + k
            edofs[e, 15:18] = (0, 1, 2)
        self.edofs = edofs
        self.dof_fields = tuple(names)
        self.dof_x = node_x
        A = np.zeros((n, NDOF, self.ndof))
        for e in range(n):
            for i in range(NDOF):
                if edofs[e, i] >= 0:
                    A[e, i, edofs[e, i]] = 1.0
        self.A = A
        self.A2 = A.reshape(n * NDOF, self.ndof)
        self._gidx = np.where(edofs < 0, self.ndof, edofs)
        self.free = np.ones(self.ndof, dtype=bool)
        self.free[:3] = self.root.free
        self.group = np.array([GROUP_OF_FIELD[f] for f in names])

    def node_dof(self, node: int, field: str) -> int:
        """Global index of `field` (u, v, v', w, w', phi) at node 1..n_el."""
        if not 1 <= node <= self.n_el:
            raise IndexError("node must be in 1..n_el (node 0 is clamped)")
        return 3 + 9 * (node - 1) + 3 + NODE_FIELDS.index(field)

    def gather(self, q):
        """Element DOF arrays (..., n_el, 18) from global vectors (..., ndof) (clamped DOFs 0)."""
        q = np.asarray(q)
        qpad = np.concatenate([q, np.zeros(q.shape[:-1] + (1,), dtype=q.dtype)], -1)
        return qpad[..., self._gidx]

    def scatter(self, Qe):
        """Sum of element vectors (..., n_el, 18) into global vectors (..., ndof)."""
        R = np.zeros(Qe.shape[:-2] + (self.ndof + 1,), dtype=Qe.dtype)
        for e in range(self.n_el):
            R[..., self._gidx[e]] += Qe[..., e, :]       # indices are distinct within an element
        return R[..., :-1]

    def assemble(self, Xe):
        """Global matrix from element matrices Xe (..., n_el, 18, 18) (clamped DOFs dropped)."""
        if not hasattr(self, "_flat"):
            ed = np.where(self.edofs < 0, self.ndof, self.edofs)
            self._flat = (ed[:, :, None] * (self.ndof + 1) + ed[:, None, :]).ravel()
        batch = Xe.shape[:-3]
        Xf = Xe.reshape((-1, self._flat.size))
        out = np.zeros((Xf.shape[0], (self.ndof + 1) ** 2), dtype=Xe.dtype)
        for b in range(Xf.shape[0]):
            out[b] = np.bincount(self._flat, weights=np.real(Xf[b]), minlength=out.shape[1])
            if np.iscomplexobj(Xf):
                out[b] = out[b] + 1j * np.bincount(self._flat, weights=np.imag(Xf[b]), minlength=out.shape[1])
        out = out.reshape(batch + (self.ndof + 1, self.ndof + 1))
        return out[..., :-1, :-1]

    # -- element-level forces ------------------------------------------------------------
    @staticmethod
    def _frame_arrays(frame: FrameMotion):
        return np.asarray(frame.omega), np.asarray(frame.alpha), np.asarray(frame.acc)

    def element_inertial(self, qe, qde, qdde, frame: FrameMotion, extra_axis=False):
        w, wa, ah = frame.omega, frame.alpha, frame.acc
        if extra_axis:
            w, wa, ah = w[..., None, :], wa[..., None, :], ah[..., None, :]
        return inertial_forces(qe, qde, qdde, self.Nk, self.wdet, self.x_g, self.sec, self.root.geometry,
                               w, wa, ah)

    def root_forces(self, q, qd, pitch_control=0.0):
        """Spring/damper moments at the root (Q^C of eq. 30), shape (..., 3)."""
        k, c = np.asarray(self.root.stiffness), np.asarray(self.root.damping)
        ref = np.zeros(np.shape(q)[:-1] + (3,)) + 0.0 * q[..., :3]
        ref[..., 2] = ref[..., 2] + pitch_control
        return k * (q[..., :3] - ref) + c * qd[..., :3]

    def residual(self, q, qd, qdd, frame: FrameMotion, pitch_control=0.0):
        """Structural + inertial residual of eq. (30) (no aerodynamics), shape (..., ndof).

        R = Q^T + Q^I + Q^E + Q^C. q, qd, qdd: full DOF vectors (locked root DOFs
        hold their prescribed values); complex-step safe.
        """
        qe, qde, qdde = self.gather(q), self.gather(qd), self.gather(qdd)
        Qe = self.element_inertial(qe, qde, qdde, frame)
        Qel, _ = elastic_forces(qe, self.B, self.wdet, self.sec, tangent=False)
        R = self.scatter(Qe + Qel)
        Rr = self.root_forces(q, qd, pitch_control)
        pad = np.zeros(np.shape(R)[:-1] + (self.ndof - 3,), dtype=Rr.dtype)
        return R + np.concatenate([Rr, pad], -1)

    def tangents(self, q, qd, qdd, frame: FrameMotion, coriolis=True):
        """(K, C, M): d R / d q, d R / d qd, d R / d qdd (full DOFs, real).

        Elastic part analytic (eq. 7); inertial part (eqs. 13-15, 18-19) by complex-step
        differentiation of the inertial virtual-work density with respect to the 9 local
        variables at each Gauss point (exact to round-off), chained through the shape functions.
        coriolis=False drops the gyroscopic/Coriolis matrix of the inertial terms.
        """
        qe, qde, qdde = self.gather(q), self.gather(qd), self.gather(qdd)
        _, Kel = elastic_forces(qe, self.B, self.wdet, self.sec, tangent=True)
        fr = self._frame_arrays(frame)

        def fun(ev, ed, edd, rv, rd, rdd, extra):
            w, wa, ah = (a[..., None, :] for a in fr) if extra else fr
            return inertial_density(ev, ed, edd, rv, rd, rdd, self.x_g, self.sec, self.root.geometry,
                                    w, wa, ah)[0], None

        lv = local_variables(qe, qde, qdde, self.Nk)
        D, _ = point_tangents(fun, *lv, which=(0, 1) if coriolis else (0,))
        Ke = Kel + chain_points(D[0], self.Nk, self.wdet)
        Ce = chain_points(D[1], self.Nk, self.wdet) if coriolis else np.zeros_like(Ke)
        Me = chain_points(inertial_mass_density(lv[0], lv[3], self.x_g, self.sec, self.root.geometry),
                          self.Nk, self.wdet)
        K, C, M = self.assemble(Ke), self.assemble(Ce), self.assemble(Me)
        K[..., [0, 1, 2], [0, 1, 2]] += np.asarray(self.root.stiffness)
        C[..., [0, 1, 2], [0, 1, 2]] += np.asarray(self.root.damping)
        return K, C, M

    # -- steady state and modes -------------------------------------------------------------
    def steady_state(self, Omega: float, pitch_control: float = 0.0, tol: float = 1e-10,
                     max_iter: int = 30, q0=None) -> SteadyResult:
        """Steady deformed state under rotation in vacuum: R(q, 0, 0) = 0 by Newton."""
        frame = FrameMotion.steady(Omega)
        q = np.zeros(self.ndof) if q0 is None else np.array(q0, dtype=float)
        if not self.root.free[2]:
            q[2] = pitch_control
        z = np.zeros(self.ndof)
        f = self.free
        scale = None
        R = self.residual(q, z, z, frame, pitch_control)[f]
        if not np.any(R):
            # nothing loads the blade (e.g. Omega = 0): the undeformed state is the answer, even
            # when a free hinge without spring makes the tangent singular
            return SteadyResult(q, True, "converged (unloaded)", 0, 0.0)
        for it in range(1, max_iter + 1):
            K, _, _ = self.tangents(q, z, z, frame, coriolis=False)
            Kf = K[np.ix_(f, f)]
            try:
                dq = np.linalg.solve(Kf, -R)
            except np.linalg.LinAlgError:
                dq = np.linalg.lstsq(Kf, -R, rcond=None)[0]   # free DOF without stiffness: minimum norm
            q[f] += dq
            step = np.max(np.abs(dq))
            if scale is None:
                scale = max(np.max(np.abs(q[f])), 1e-12)
            R = self.residual(q, z, z, frame, pitch_control)[f]
            if step <= tol * max(scale, np.max(np.abs(q[f]))):
                return SteadyResult(q, True, "converged", it, float(np.linalg.norm(R)))
        Rn = np.linalg.norm(self.residual(q, z, z, frame, pitch_control)[f])
        return SteadyResult(q, False, f"Newton did not converge in {max_iter} iterations", max_iter, float(Rn))

    def modes(self, Omega: float, pitch_control: float = 0.0, n_modes: int = 10,
              coriolis: bool = True, damping: bool = True) -> ModesResult:
        """Natural frequencies in vacuum about the steady state at rotor speed Omega (rotating frame).

        coriolis=False drops the gyroscopic matrix, damping=False the root dampers (then the
        modes are real when the stiffness is symmetric)."""
        import scipy.linalg    # here, not at the top: the scenario loader imports this module (start-up)
        st = self.steady_state(Omega, pitch_control)
        frame = FrameMotion.steady(Omega)
        z = np.zeros(self.ndof)
        K, C, M = self.tangents(st.q, z, z, frame, coriolis=coriolis)
        if not damping:
            C = C.copy()
            C[[0, 1, 2], [0, 1, 2]] -= np.asarray(self.root.damping)
        f = self.free
        K, C, M = K[np.ix_(f, f)], C[np.ix_(f, f)], M[np.ix_(f, f)]
        # massless DOFs (e.g. torsion without section inertia) are condensed statically
        scaleM = np.max(np.abs(M))
        zl = (np.max(np.abs(M), 1) <= 1e-13 * scaleM) & (np.max(np.abs(C), 1) <= 1e-13 * max(np.max(np.abs(C)), 1e-300))
        mm = ~zl
        T = np.zeros((len(zl), int(mm.sum())))
        T[mm] = np.eye(int(mm.sum()))
        if np.any(zl):
            T[zl] = -np.linalg.solve(K[np.ix_(zl, zl)], K[np.ix_(zl, mm)])
        Kr, Cr, Mr = T.T @ K @ T, C[np.ix_(mm, mm)], M[np.ix_(mm, mm)]
        n = Kr.shape[0]
        sym = np.allclose(Kr, Kr.T, rtol=0, atol=1e-10 * np.max(np.abs(Kr)))
        if not np.any(Cr) and sym:
            w2, Y = scipy.linalg.eigh(0.5 * (Kr + Kr.T), 0.5 * (Mr + Mr.T))
            freqs = np.sqrt(np.clip(w2, 0.0, None))
            zetas = np.zeros(n)
            X = T @ Y
        else:
            Ass = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(Mr, Kr), -np.linalg.solve(Mr, Cr)]])
            lam, V = scipy.linalg.eig(Ass)
            mag = np.abs(lam)
            tiny = 1e-7 * max(np.sqrt(np.max(np.abs(np.diag(Kr))) / np.max(np.diag(Mr))), 1.0)
            osc = np.imag(lam) > tiny
            real = np.abs(np.imag(lam)) <= tiny
            lr = np.where(real)[0]
            lr = lr[np.argsort(mag[lr])][: (len(lr) // 2)]
            idx = np.concatenate([np.where(osc)[0], lr])
            freqs = np.where(np.imag(lam[idx]) > tiny, mag[idx], 0.0)
            zetas = np.where(mag[idx] > tiny, -np.real(lam[idx]) / np.maximum(mag[idx], tiny), 1.0)
            X = T @ V[:n, idx]
            order = np.argsort(freqs)
            freqs, zetas, X = freqs[order], zetas[order], X[:, order]
        k = min(n_modes, len(freqs))
        freqs, zetas, X = freqs[:k], zetas[:k], X[:, :k]
        shapes = np.zeros((self.ndof, k), dtype=complex)
        shapes[f] = X
        grp = self.group[f]
        frac = np.zeros((k, len(GROUPS)))
        for gi, g in enumerate(GROUPS):
            sel = grp == g
            Mg = M[np.ix_(sel, sel)]
            Xg = X[sel]
            frac[:, gi] = np.real(np.einsum("ik,ij,jk->k", np.conj(Xg), Mg, Xg))
        frac = frac / np.maximum(frac.sum(1, keepdims=True), 1e-300)
        types = [GROUPS[int(i)] for i in np.argmax(frac, 1)]
        return ModesResult(Omega=float(Omega), frequencies=freqs, damping_ratios=zetas, types=types,
                           shapes=shapes, energy_fractions=frac, steady=st)
