"""Assembled airframe model: sparse [M_F], [C_F], [K_F] of the paper's eq. (32),
constraints (rigid links, supports), and the maps between the hub loads / junction
motion and the structural DOFs.

DOFs: 6 per node (x, y, z, rx, ry, rz in R0). Constraints are applied by a sparse
transformation u_full = T q:
- rigid links (master-slave): u_s = u_m + theta_m x (x_s - x_m), theta_s = theta_m;
- supports: fixed DOFs are dropped;
- DOFs with neither stiffness nor mass (e.g. the rotations of a node that only trusses
  touch) are dropped, so the reduced matrices have no empty rows.

Free-free airframes (no supports, no springs to ground) have six rigid-body modes R
(M-orthonormal, about the CG). Their treatment (README.md ("Fuselage"), "zero harmonic"):
- mean load (zero harmonic): inertia relief. The rigid-body part of the mean hub load is
  balanced by gravity and trim (the paper solves no coupled trim); the mean deflection
  is the elastic part in mean axes, K u = F - M R R^T F with R^T M u = 0.
- harmonics n >= 1 and the transient: the rigid-body modes respond freely, except for a
  slow "trim" controller on the rigid-body coordinates q = R^T M u, with a triple pole at
  the airframe's `trim_frequency` (stands for the pilot holding the trimmed flight),
      f_trim = -M R (k_p qb + k_d qb' + k_i int qb dt),  qb(t) = (1/T) int_{t-T}^t q dt,
  acting on qb, the rigid-body coordinates averaged over one rotor revolution T = 2 pi /
  Omega (`set_rotor_period`; the fuselage FMU sets it from its `omega`). Its integral action
  makes the transient's steady mean equal to the inertia-relief answer. The revolution
  average W(iw) = (1 - e^{-iwT}) / (iwT) is zero at every rotor harmonic n Omega, so the
  controller does not act on the periodic response at all: the harmonics n >= 1 are those
  of the free-free airframe, whatever `trim_frequency` (a controller on q itself adds its
  derivative gain 3 w_c as rigid-body damping at every harmonic: with 0.1 Hz, 1.6 % of
  the inertia force at 3/rev, which moved the as350-class station vibration by up to 8 %).
  Without a period (None), the controller acts on q directly, C(iw) = k_p + i w k_d +
  k_i / (i w), in every harmonic.
"""
from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from . import elements
from .airframe import Airframe, DOF_NAMES
from .fmi import InputError

PIVOT_TOLERANCE = 1e-12   # |U_ii| / max |U_ii| below this: singular structure


def skew3(v) -> np.ndarray:
    """[v]x: skew3(v) @ w = v x w."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


class LowRankSolver:
    """Solve (A + U S U^T) x = b for sparse A, dense U (n, r), S (r, r) invertible, r small
    (6 rigid-body modes of the trim controller plus the modally damped modes).

    Woodbury identity on a sparse LU of A (r extra solves once). A alone is nonsingular in
    every use: K - w^2 M + i w C is singular only on an undamped mode, and modal damping
    always puts beta K into C (model._setup_modal_damping), so even a mode whose damping
    sits in the rank-r part leaves A regular. If A is singular anyway, the bordered system
    [[A, U], [U^T, -S^-1]] is factorized instead (exact, slower: dense border columns)."""

    def __init__(self, a: sp.spmatrix, u: np.ndarray | None = None, s: np.ndarray | None = None):
        self.n = a.shape[0]
        self.dtype = complex if (np.iscomplexobj(a.data) or np.iscomplexobj(s)) else float
        a = sp.csc_matrix(a).astype(self.dtype)
        self.r = 0 if u is None else u.shape[1]
        self.bordered = False
        self.au = None
        if not self.r:
            self.lu = factorize(a)
            return
        try:
            self.lu = factorize(a)
            self.u = np.asarray(u, dtype=self.dtype)
            self.au = self.lu.solve(self.u)
            self.cap = np.linalg.inv(np.linalg.inv(s) + self.u.T @ self.au)
        except SingularError:
            border = sp.bmat([[a, sp.csc_matrix(u)], [sp.csc_matrix(u.T), sp.csc_matrix(-np.linalg.inv(s))]],
                             format="csc").astype(self.dtype)
            # pivot-ratio test meaningless across the border; exactly singular still raises
            self.lu = factorize(border, check=False)
            self.bordered = True

    def solve(self, b: np.ndarray) -> np.ndarray:
        b = np.asarray(b, dtype=self.dtype)
        if self.bordered:
            b = np.concatenate([b, np.zeros((self.r,) + b.shape[1:], dtype=self.dtype)])
            return self.lu.solve(b)[:self.n]
        x = self.lu.solve(b)
        if self.au is not None:
            x = x - self.au @ (self.cap @ (self.u.T @ x))
        return x


class SingularError(Exception):
    """A (numerically) singular matrix. Internal: the model turns a singular structure
    into an InputError naming the airframe (`_check_singular`); at run time it reports
    a harmonic at an undamped natural frequency (`dynamic_solver`)."""


def factorize(a: sp.spmatrix, check: bool = True):
    """Sparse LU with a check for (numerically) singular matrices."""
    a = sp.csc_matrix(a)
    try:
        lu = spla.splu(a)
    except RuntimeError as exc:   # "Factor is exactly singular"
        raise SingularError(str(exc)) from None
    d = np.abs(lu.U.diagonal())
    if check and d.size and (not np.all(np.isfinite(d)) or d.min() <= PIVOT_TOLERANCE * d.max()):
        raise SingularError("matrix is singular to working precision")
    return lu


class FuselageModel:
    """The assembled airframe. Attributes (reduced = after constraints):

    K, M, C: reduced sparse matrices (C without modal damping, see `damping_lowrank`);
    T: full-to-reduced map u_full = T q; n: number of reduced DOFs;
    B: (n, 6) reduced load vectors of unit hub loads Fx..Mz at the junction;
    out_rows: (6 + 3 n_stations, n) sparse rows giving junction x..rz and the station
      translations from q; free_free: bool; R: (n, 6) M-orthonormal rigid-body modes
      (free-free only); total_mass, cg.
    """

    def __init__(self, airframe: Airframe):
        self.airframe = af = airframe
        nn = af.n_nodes
        nf = 6 * nn
        self.n_full = nf
        k_f, m_f, c_f = self._assemble(af, nf)
        self.K_full, self.M_full, self.Cd_full = k_f, m_f, c_f

        # total mass and CG from the full mass matrix (independent of constraints)
        tr = np.zeros((nf, 3))
        for j in range(3):
            tr[j::6, j] = 1.0
        mt = tr.T @ (m_f @ tr)
        self.total_mass = float(np.trace(mt) / 3.0)
        if not self.total_mass > 0:
            raise InputError(af.file, "masses", "the airframe has no mass (add [[masses]] or densities)")
        # first moments: sum m_i x_i from the rigid-body rotation vectors
        rot = self._rigid_vectors(np.zeros(3))[:, 3:]
        first = tr.T @ (m_f @ rot)          # first[j, k] = e_j . M (e_k x x)
        # first[j, k] = eps_jkm S_m with S = sum m x (first moment); extract x_cg = S / m
        s = 0.5 * (first - first.T) / self.total_mass
        self.cg = np.array([s[1, 2], s[2, 0], s[0, 1]])

        self.T, self.dof_ids = self._constraints(af, k_f, m_f)
        tt = self.T.T.tocsr()
        self.K = (tt @ k_f @ self.T).tocsc()
        self.M = (tt @ m_f @ self.T).tocsc()
        cd = (tt @ c_f @ self.T).tocsc()
        self.K = 0.5 * (self.K + self.K.T)
        self.M = 0.5 * (self.M + self.M.T)
        self.n = self.K.shape[0]
        d = af.damping
        self.C = cd
        if d.model == "rayleigh":
            self.C = (d.alpha * self.M + d.beta * self.K + cd).tocsc()

        j = af.junction
        tcsr = self.T.tocsr()
        jrows = tcsr[6 * j:6 * j + 6, :]
        for i in range(6):
            if jrows[i].nnz == 0 and not self._supported(6 * j + i):
                raise InputError(af.file, "airframe.junction",
                                    f"junction DOF {DOF_NAMES[i]} has neither stiffness nor mass, "
                                    "so hub loads on it cannot be carried")
        self.B = np.asarray(jrows.T.todense())
        rows = [jrows]
        for node in af.stations.values():
            rows.append(tcsr[6 * node:6 * node + 3, :])
        self.out_rows = sp.vstack(rows).tocsr()
        self.station_names = list(af.stations)

        self.free_free = not af.grounded
        self.R = None
        self._lam_scale = self._lambda_scale()
        if self.free_free:
            r = self._rigid_vectors(self.cg)[self.dof_ids]
            g = r.T @ (self.M @ r)
            g = 0.5 * (g + g.T)
            w = np.linalg.eigvalsh(g)
            if w.min() <= 1e-12 * w.max():
                raise InputError(af.file, "masses", "free-free airframe whose mass distribution "
                                    "does not resist every rigid-body motion (add rotary inertia)")
            # M-orthonormal by Cholesky (g = L L^T, R = r L^-T): the translations stay pure
            # x, y, z motions, the rotations (about the CG) are orthogonalized in order
            lo = np.linalg.cholesky(g)
            self.R = np.linalg.solve(lo, r.T).T
            # the dual basis of the physical rigid-body coordinates rho = [t; theta] (about
            # the CG): rho = D^T u, D = M r g^-1 (load_stiffness)
            self.rigid_dual = np.asarray(self.M @ r) @ np.linalg.inv(g)
            self.junction_arm = af.coords[af.junction] - self.cg
            wt = 2 * math.pi * af.trim_frequency
            self.trim_gains = (3 * wt**2, 3 * wt, wt**3)     # k_p, k_d, k_i: triple pole at -wt
        self.rotor_period = None               # s: the revolution average of the trim controller
        self._modal_lowrank = None
        self._static_solver = None
        self.M_junction = sp.csc_matrix((self.n, self.n))     # lumped junction mass (set_junction_mass)
        self._check_singular()
        if d.model == "modal" and d.ratio > 0:
            self._setup_modal_damping()

    # ------------------------------------------------------------------ assembly
    @staticmethod
    def _assemble(af: Airframe, nf: int):
        rows_k, cols_k, vals_k = [], [], []
        rows_m, cols_m, vals_m = [], [], []
        rows_c, cols_c, vals_c = [], [], []

        def add(rows, cols, vals, dofs, mats):
            nd = dofs.shape[1]
            rows.append(np.repeat(dofs, nd, axis=1).ravel())
            cols.append(np.tile(dofs, (1, nd)).ravel())
            vals.append(mats.reshape(len(dofs), -1).ravel())

        def node_dofs(nodes, which=range(6)):
            nodes = np.asarray(nodes)
            return (6 * nodes[:, None] + np.asarray(list(which))[None, :])

        x = af.coords
        lumped = af.mass_matrix == "lumped"
        if af.masses:
            nodes = np.array([m.node for m in af.masses])
            mm = elements.mass_matrices(np.array([m.m for m in af.masses]),
                                        np.array([m.inertia for m in af.masses]),
                                        np.array([m.offset for m in af.masses]))
            add(rows_m, cols_m, vals_m, node_dofs(nodes), mm)
        for ground in (True, False):
            sel = [s for s in af.springs if (s.b is None) == ground]
            if not sel:
                continue
            a = np.array([s.a for s in sel])
            at = np.array([s.at for s in sel])
            arm_a = at - x[a]
            if ground:
                dofs = node_dofs(a)
                arm_b = None
            else:
                b = np.array([s.b for s in sel])
                dofs = np.concatenate([node_dofs(a), node_dofs(b)], axis=1)
                arm_b = at - x[b]
            add(rows_k, cols_k, vals_k, dofs, elements.spring_matrices(np.array([s.k for s in sel]), arm_a, arm_b))
            add(rows_c, cols_c, vals_c, dofs, elements.spring_matrices(np.array([s.c for s in sel]), arm_a, arm_b))
        if af.trusses:
            a = np.array([t.a for t in af.trusses])
            b = np.array([t.b for t in af.trusses])
            ea = np.array([t.material.E * t.A for t in af.trusses])
            mu = np.array([t.material.rho * t.A + t.nsm for t in af.trusses])
            k, m = elements.truss_matrices(x[a], x[b], ea, mu, lumped)
            dofs = np.concatenate([node_dofs(a, range(3)), node_dofs(b, range(3))], axis=1)
            add(rows_k, cols_k, vals_k, dofs, k)
            add(rows_m, cols_m, vals_m, dofs, m)
        if af.beams:
            bm = af.beams
            a = np.array([e.a for e in bm])
            b = np.array([e.b for e in bm])

            def col(f):
                return np.array([f(e) for e in bm], dtype=float)
            shear = np.array([e.shear for e in bm])
            k, m = elements.beam_matrices(
                x[a], x[b], np.array([e.offset_a for e in bm]), np.array([e.offset_b for e in bm]),
                np.array([e.orientation for e in bm]),
                col(lambda e: e.material.E), col(lambda e: e.material.G), col(lambda e: e.section.A),
                col(lambda e: e.section.Iy), col(lambda e: e.section.Iz), col(lambda e: e.section.J),
                col(lambda e: e.section.Asy or 0.0), col(lambda e: e.section.Asz or 0.0),
                col(lambda e: e.material.rho * e.section.A + e.nsm), col(lambda e: e.material.rho),
                shear, lumped)
            dofs = np.concatenate([node_dofs(a), node_dofs(b)], axis=1)
            add(rows_k, cols_k, vals_k, dofs, k)
            add(rows_m, cols_m, vals_m, dofs, m)

        def build(rows, cols, vals):
            if not rows:
                return sp.csr_matrix((nf, nf))
            return sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                                 shape=(nf, nf)).tocsr()
        return build(rows_k, cols_k, vals_k), build(rows_m, cols_m, vals_m), build(rows_c, cols_c, vals_c)

    def _supported(self, dof: int) -> bool:
        return dof in self._fixed

    def _constraints(self, af: Airframe, k_f, m_f):
        nf = self.n_full
        self._fixed = set()
        for s in af.supports:
            self._fixed.update(6 * s.node + d for d in s.dofs)
        slave_master = {}
        for link in af.rigid_links:
            for s in link.slaves:
                slave_master[s] = link.master
        # candidate independent DOFs: all DOFs of non-slave nodes that are not fixed
        indep = [i for i in range(nf) if (i // 6) not in slave_master and i not in self._fixed]
        col_of = {d: c for c, d in enumerate(indep)}
        rows, cols, vals = [], [], []
        for d, c in col_of.items():
            rows.append(d), cols.append(c), vals.append(1.0)
        x = af.coords
        for s, m in slave_master.items():
            arm = elements.rigid_arm(x[s] - x[m])
            for i in range(6):
                for j in range(6):
                    v = arm[i, j]
                    if v != 0.0 and (6 * m + j) in col_of:
                        rows.append(6 * s + i), cols.append(col_of[6 * m + j]), vals.append(v)
        t = sp.coo_matrix((vals, (rows, cols)), shape=(nf, len(indep))).tocsc()
        # drop DOFs with neither stiffness nor mass after the constraints
        kk = abs(t.T @ abs(k_f) @ abs(t)).tocsr()
        mm = abs(t.T @ abs(m_f) @ abs(t)).tocsr()
        active = np.flatnonzero((np.asarray(kk.sum(axis=1)).ravel() > 0) | (np.asarray(mm.sum(axis=1)).ravel() > 0))
        t = t[:, active].tocsc()
        return t, np.asarray(indep)[active]

    def _rigid_vectors(self, ref: np.ndarray) -> np.ndarray:
        """(n_full, 6) rigid-body motions: translations x, y, z and rotations about the
        axes through `ref`."""
        nn = self.airframe.n_nodes
        r = np.zeros((6 * nn, 6))
        d = self.airframe.coords - ref
        for j in range(3):
            r[j::6, j] = 1.0
            e = np.zeros(3)
            e[j] = 1.0
            tr = np.cross(e, d)               # translations of a rotation about e_j
            for i in range(3):
                r[i::6, 3 + j] = tr[:, i]
            r[3 + j::6, 3 + j] = 1.0
        return r

    def _lambda_scale(self) -> float:
        kd = np.abs(self.K.diagonal())
        md = np.abs(self.M.diagonal())
        sel = (kd > 0) & (md > 0)
        return float(np.median(kd[sel] / md[sel])) if np.any(sel) else 1.0

    def _check_singular(self):
        af = self.airframe
        try:
            self.static_solver()
        except SingularError:
            if self.free_free:
                key = "airframe"
                msg = ("singular structure: the free-free airframe has a mechanism besides the 6 "
                       "rigid-body motions (an unconnected node or an unrestrained DOF)")
            else:
                key = "supports"
                msg = ("structure is singular after supports: a mechanism or a rigid-body motion "
                       "that neither supports nor springs to ground restrain")
            raise InputError(af.file, key, msg) from None

    # ------------------------------------------------------------------ solvers
    def static_solver(self):
        """Solver of the zero harmonic: K^-1 (grounded) or inertia relief (free-free)."""
        if self._static_solver is None:
            if self.free_free:
                s = self._lam_scale
                mr = np.asarray(self.M @ self.R)
                aug = sp.bmat([[self.K, sp.csc_matrix(s * mr)], [sp.csc_matrix(s * mr.T), None]], format="csc")
                lu = factorize(aug)
                n = self.n

                class _IR:
                    def solve(self_, b):
                        b = np.asarray(b)
                        pad = np.zeros((6,) + b.shape[1:], dtype=b.dtype)
                        return lu.solve(np.concatenate([b, pad]))[:n]
                self._static_solver = _IR()
            else:
                self._static_solver = factorize(self.K)
        return self._static_solver

    def static(self, f: np.ndarray) -> np.ndarray:
        """Reduced static response to reduced loads f (inertia relief if free-free)."""
        return self.static_solver().solve(np.asarray(f, dtype=float))

    def full_load(self, f_full: np.ndarray) -> np.ndarray:
        """Reduced load vector of a full (6 per node) load vector."""
        return self.T.T @ f_full

    def expand(self, q: np.ndarray) -> np.ndarray:
        """Full DOF vector (6 per node) of a reduced vector."""
        return self.T @ q

    def _setup_modal_damping(self):
        """Modal damping: the lowest `modes` elastic modes get exactly `ratio`; all higher
        modes get stiffness-proportional damping beta K with beta = 2 ratio / w_N (w_N the
        highest retained mode), i.e. zeta_i = ratio w_i / w_N > ratio, so no mode is left
        undamped (an undamped high mode would ring for ever in the transient). Written as
        C = beta K + M Phi diag(2 zeta w_i - beta w_i^2) Phi^T M (sparse + rank N): the
        retained modes see exactly 2 zeta w_i, the others beta w_i^2."""
        from .modal import modal_analysis
        d = self.airframe.damping
        res = modal_analysis(self, n_modes=d.modes)
        el = np.flatnonzero(~res.rigid)[:d.modes]
        w = res.frequencies[el]
        beta = 2 * d.ratio / w.max()
        self.C = (self.C + beta * self.K).tocsc()
        dd = 2 * d.ratio * w - beta * w**2
        keep = dd > 1e-9 * dd.max() if dd.size and dd.max() > 0 else np.zeros(len(w), bool)
        phi = res.shapes_reduced[:, el[keep]]           # w_N itself needs no correction
        self._modal_lowrank = (np.asarray(self.M @ phi), dd[keep]) if keep.any() else None
        self.modal_damping_beta = beta

    def damping_lowrank(self):
        """(U, d): the rank-N part M Phi diag(d) Phi^T M of modal damping, or None."""
        return self._modal_lowrank

    def load_stiffness(self, hub_load) -> np.ndarray | None:
        """K (6, 6) on the rigid-body coordinates rho = [t; theta] (about the CG) of the
        preloaded free-free airframe: f = -D K D^T u (D = rigid_dual), or None (grounded, or
        no rotor period: the mean load is a revolution average).

        The rotor's hub loads turn with the hub (a rotation theta of the junction turns the
        mean load F0, M0 by theta x: the thrust tilts, eq. (16) in R0 of the moving hub), and
        are balanced by loads of the rest of the aircraft: forces fixed in space (weight,
        fuselage drag), moments turning with the body (tail rotor, engine). Exactly, a rigid
        rotation theta about the CG turns the hub's moment about the CG, M_cg = r x F0 + M0
        (r: CG to hub), into theta x M_cg, and the body-fixed balance cancels it: no moment
        stiffness; the force turns, theta x F0, unbalanced (a tilt accelerates the aircraft).
        The linear airframe applies the turned load at the undeformed junction, whose moment
        about the CG is r x (theta x F0) + theta x M0; what it misses is
            (theta x r) x F0 - theta x M_cg = -(F0.r I - r F0^T - [M_cg]x) theta,
        the load stiffness of the preload (the thrust's point of application moves with the
        body: P-delta) less the balance's turn. Without it a hover thrust T a height h above
        the CG leaves a negative roll and pitch stiffness -h T. Rigid-body coordinates only:
        on the elastic modes the same term is of relative size T / (E A) (negligible)."""
        if not self.free_free or self.rotor_period is None:
            return None
        f0 = np.asarray(hub_load[:3], dtype=float)
        m0 = np.asarray(hub_load[3:6], dtype=float)
        r = self.junction_arm
        mcg = np.cross(r, f0) + m0
        k = np.zeros((6, 6))
        k[3:, 3:] = np.dot(f0, r) * np.eye(3) - np.outer(r, f0) - skew3(mcg)
        return k

    def set_rotor_period(self, period: float | None) -> None:
        """The rotor's period T = 2 pi / Omega [s] (the fuselage FMU sets it from its omega):
        the window of the trim controller's revolution average and of the mean hub load
        behind the preload's load stiffness (load_stiffness: periodic and transient alike).
        None: the controller acts on the rigid-body coordinates themselves and there is no
        load stiffness (see the module docstring)."""
        if period is not None and not (np.isfinite(period) and period > 0):
            raise ValueError(f"the rotor period must be > 0, got {period}")
        self.rotor_period = None if period is None else float(period)

    def trim_transfer(self, w: float) -> complex | None:
        """The trim controller's gain at circular frequency w > 0 (the coefficient of the
        rank-6 term M R s R^T M of the dynamic stiffness), or None where it is zero: on a
        grounded airframe, and with the revolution average at every multiple of 2 pi / T,
        where W(iw) = (1 - e^{-iwT}) / (iwT) vanishes exactly."""
        if not self.free_free:
            return None
        kp, kd, ki = self.trim_gains
        c = kp + 1j * w * kd + ki / (1j * w)
        if self.rotor_period is None:
            return c
        x = w * self.rotor_period / (2 * np.pi)
        if abs(x - round(x)) < 1e-9 and round(x) != 0:
            return None
        return c * (1 - np.exp(-1j * w * self.rotor_period)) / (1j * w * self.rotor_period)

    def lowrank_terms(self, s_trim: complex | float | None, s_modal_factor: complex | float):
        """U and S of the rank-r terms: trim (free-free) with coefficient s_trim on M R,
        and modal damping with s_modal_factor * 2 zeta omega_i on M Phi."""
        us, ss = [], []
        if self.free_free and s_trim is not None:
            us.append(np.asarray(self.M @ self.R))
            ss.append(np.full(6, s_trim))
        md = self.damping_lowrank()
        if md is not None:
            us.append(md[0])
            ss.append(s_modal_factor * md[1])
        if not us:
            return None, None
        return np.hstack(us), np.diag(np.concatenate(ss))

    def set_junction_mass(self, mass6: np.ndarray) -> None:
        """A lumped 6x6 mass at the junction (x..rz, R0), e.g. the rotor's rigid-body inertia
        moved to the structure side (docs/interface-inertia.md). It adds B mass6 B^T to the
        inertia of the dynamic stiffness and of the Newmark march only: the rigid-body modes R,
        the trim controller, the inertia relief of the mean load and the damping (Rayleigh,
        modal) stay those of the airframe alone, so the coupled equations are exactly those of
        the rotor carrying the same inertia in its hub loads."""
        mass6 = np.asarray(mass6, dtype=float)
        if mass6.shape != (6, 6) or not np.all(np.isfinite(mass6)):
            raise ValueError("the junction mass must be a finite 6x6 matrix")
        b = sp.csc_matrix(self.B)
        self.M_junction = (b @ sp.csc_matrix(0.5 * (mass6 + mass6.T)) @ b.T).tocsc()
        self._inertia = (self.M + self.M_junction).tocsc() if self.M_junction.nnz else None

    def set_junction_damping(self, damping6: np.ndarray) -> None:
        """A lumped 6x6 damper from the junction to ground (x..rz, R0), e.g. the rotor's
        instantaneous hub damping moved to the structure side (docs/interface-inertia.md:
        elastic blades in a Jacobi march). It adds B damping6 B^T to the damping of the dynamic
        stiffness and of the Newmark march; the rotor's exchanged loads then carry
        + damping6 v_junction, so the coupled equations are unchanged (at the mean, w = 0, it
        does nothing; the rigid-body modes, trim and inertia relief are the airframe's)."""
        damping6 = np.asarray(damping6, dtype=float)
        if damping6.shape != (6, 6) or not np.all(np.isfinite(damping6)):
            raise ValueError("the junction damping must be a finite 6x6 matrix")
        if not hasattr(self, "_C_airframe"):
            self._C_airframe = self.C
        b = sp.csc_matrix(self.B)
        self.C_junction = (b @ sp.csc_matrix(0.5 * (damping6 + damping6.T)) @ b.T).tocsc()
        self.C = (self._C_airframe + self.C_junction).tocsc()

    def inertia(self):
        """The mass matrix that multiplies the acceleration: M + the lumped junction mass."""
        return self.M if getattr(self, "_inertia", None) is None else self._inertia

    def dynamic_solver(self, w: float) -> LowRankSolver | object:
        """Solver of the harmonic problem at circular frequency w:
        (K - w^2 M + i w C) U = F (+ trim and modal-damping terms); w = 0: static."""
        if w == 0:
            return self.static_solver()
        a = (self.K - w**2 * self.inertia() + 1j * w * self.C).tocsc()
        u, s = self.lowrank_terms(self.trim_transfer(w), 1j * w)
        try:
            return LowRankSolver(a, u, s)
        except SingularError:
            raise SingularError(f"the dynamic stiffness is singular at {w:.6g} rad/s "
                                "(an undamped natural frequency)") from None

    def receptance(self, w: float) -> np.ndarray:
        """(6 + 3 n_stations, 6) complex displacement response of the outputs (junction
        x..rz, station x, y, z) to unit harmonic hub loads Fx..Mz at frequency w."""
        sol = self.dynamic_solver(w)
        u = sol.solve(self.B.astype(complex) if w else self.B)
        return np.asarray(self.out_rows @ u)
