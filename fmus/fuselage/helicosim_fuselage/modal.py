"""Modal analysis of the airframe: K phi = omega^2 M phi (undamped eq. (32)).

- Massless DOFs (lumped mass without rotary inertia) are condensed statically, which is
  exact for the eigenproblem; the dense path then solves the symmetric-definite problem
  with LAPACK. Large models use ARPACK in shift-invert mode around a small negative
  shift (sparse LU of K + |sigma| M).
- Rigid-body modes: on a free-free airframe the six rigid-body motions R are known
  exactly (model.py); they are deflated: the elastic modes are solved in the
  M-orthogonal complement of R (dense path) or the near-zero eigenpairs of the sparse
  solve are replaced by R (sparse path), and the rigid frequencies are the square roots of
  the Rayleigh quotients r^T K r (round-off of the assembled K, ~1e-7 of the first elastic
  frequency for the shipped airframes, where a plain eigensolve gives ~1e-6). Other
  near-zero modes (supported airframes cannot have any) would be flagged rigid when
  omega^2 <= RIGID_TOLERANCE * lambda_scale, lambda_scale = median diag(K)/diag(M).
- Effective masses: for M-normalized phi, Gamma_j = phi^T M r_j with r_j the rigid-body
  motion j (translations x, y, z; rotations about the CG); effective mass Gamma_j^2
  (kg, or kg m^2 for rotations). They sum to the total mass (and the inertia about the
  CG) over all modes. On a free-free airframe the elastic modes are M-orthogonal to the
  rigid-body motions, so all of it sits in the rigid-body modes; the junction effective
  mass 1 / phi_junction,j^2 (the mass a mode presents at the hub, direction j) is the
  useful per-mode figure there and is reported too.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .airframe import DOF_NAMES

RIGID_TOLERANCE = 1e-9
DENSE_LIMIT = 2500


@dataclass
class ModalResult:
    frequencies: np.ndarray       # rad/s, ascending
    rigid: np.ndarray             # bool
    shapes_reduced: np.ndarray    # (n, k) M-normalized, reduced DOFs
    shapes: np.ndarray            # (n_nodes, 6, k) nodal DOFs
    effective_mass: np.ndarray    # (k, 6) base-motion effective masses x y z rx ry rz
    junction_mass: np.ndarray     # (k, 6) 1/phi_junction^2 (inf where the hub does not move)
    total_mass: float
    cg: np.ndarray
    method: str
    success: bool = True
    message: str = ""

    @property
    def hz(self):
        return self.frequencies / (2 * np.pi)

    def table(self) -> str:
        lines = [f"{'mode':>4} {'f [Hz]':>10} {'w [rad/s]':>11}  {'kind':7} "
                 + " ".join(f"{'m_' + d:>9}" for d in DOF_NAMES)]
        for i, w in enumerate(self.frequencies):
            kind = "rigid" if self.rigid[i] else "elastic"
            lines.append(f"{i + 1:>4} {w / (2 * np.pi):>10.4f} {w:>11.4f}  {kind:7} "
                         + " ".join(f"{m:>9.3g}" for m in self.effective_mass[i]))
        return "\n".join(lines)


def _condense(k: sp.spmatrix, m: sp.spmatrix):
    """Static condensation of the massless DOFs: (K_c, M_c, (a, o, X)) with
    u_o = -X u_a, X = K_oo^-1 K_oa. Massless = zero diagonal of M."""
    md = np.abs(m.diagonal()) > 0
    if md.all():
        return k.toarray(), m.toarray(), None
    a, o = np.flatnonzero(md), np.flatnonzero(~md)
    k = k.tocsc()
    kaa = k[a][:, a].toarray()
    kao = k[a][:, o]
    koo = k[o][:, o].tocsc()
    x = spla.splu(koo).solve(kao.T.toarray())            # K_oo^-1 K_oa
    kc = kaa - kao @ x
    return 0.5 * (kc + kc.T), m.tocsc()[a][:, a].toarray(), (a, o, x)


def _condense_general(kd: np.ndarray, md: np.ndarray):
    """Condensation for a singular mass matrix whose null space is not a set of DOFs
    (e.g. lumped rotary mass of a skewed member, a point mass at an offset): split by
    the eigenvectors of M; returns K_c, M_c (diagonal) and the map u = T_c y."""
    mu, v = np.linalg.eigh(md)
    pos = mu > 1e-12 * mu.max()
    v1, v0 = v[:, pos], v[:, ~pos]
    k11, k10, k00 = v1.T @ kd @ v1, v1.T @ kd @ v0, v0.T @ kd @ v0
    x = np.linalg.solve(k00, k10.T)
    kc = k11 - k10 @ x
    tc = v1 - v0 @ x
    return 0.5 * (kc + kc.T), np.diag(mu[pos]), tc


def modal_analysis(model, n_modes: int | None = None, method: str = "auto") -> "ModalResult":
    """Lowest modes of a FuselageModel (all modes with the dense method if n_modes is None).

    n_modes counts elastic modes; the rigid-body modes come on top."""
    k, m = model.K, model.M
    n = model.n
    want = None if n_modes is None else n_modes + (6 if model.free_free else 0)
    if method == "auto":
        method = "dense" if n <= DENSE_LIMIT or want is None else "sparse"
    rr = rl = None
    if model.free_free:
        # rigid-body modes x, y, z, rx, ry, rz (M-orthonormal); omega^2 = Rayleigh quotient
        rr = model.R
        rl = np.abs(np.einsum("ij,ij->j", rr, k @ rr))
    if method == "dense":
        kc, mc, cond = _condense(k, m)
        try:
            np.linalg.cholesky(mc)
            tc = None
        except np.linalg.LinAlgError:
            kc, mc, tc = _condense_general(kc, mc)
        if rr is not None:
            ra = rr if cond is None else rr[cond[0]]
            if tc is not None:
                ra = np.linalg.lstsq(tc, ra, rcond=None)[0]
            # orthonormal basis of {x : ra^T mc x = 0}
            qf, _ = np.linalg.qr(mc @ ra, mode="complete")
            basis = qf[:, ra.shape[1]:]
            lam, y = sla.eigh(basis.T @ kc @ basis, basis.T @ mc @ basis)
            vec = basis @ y
        else:
            lam, vec = sla.eigh(kc, mc)
        if tc is not None:
            vec = tc @ vec
        if cond is not None:
            a, o, x = cond
            full = np.zeros((n, vec.shape[1]))
            full[a] = vec
            full[o] = -x @ vec
            vec = full
        if rr is not None:
            lam = np.concatenate([rl, lam])
            vec = np.hstack([rr, vec])
        if want is not None:
            lam, vec = lam[:want], vec[:, :want]
    else:
        kk = min(want or 20, n - 1)
        sigma = -1e-3 * model._lam_scale
        lam, vec = spla.eigsh(k.tocsc(), k=kk, M=m.tocsc(), sigma=sigma, which="LM")
        order = np.argsort(lam)
        lam, vec = lam[order], vec[:, order]
        # M-normalize (ARPACK returns M-orthonormal vectors already; be explicit)
        vec = vec / np.sqrt(np.einsum("ij,ij->j", vec, m @ vec))
        if rr is not None:
            near = lam <= RIGID_TOLERANCE * model._lam_scale
            if near.sum() != 6:
                raise RuntimeError(f"sparse eigensolve found {near.sum()} near-zero modes, expected 6")
            lam = np.concatenate([rl, lam[~near]])
            vec = np.hstack([rr, vec[:, ~near]])
    lam = np.maximum(lam, 0.0)
    rigid = lam <= RIGID_TOLERANCE * model._lam_scale
    if rr is not None:
        rigid[:6] = True
    w = np.sqrt(lam)
    r = model._rigid_vectors(model.cg)[model.dof_ids]
    gam = vec.T @ (m @ r)
    eff = gam**2
    jd = np.asarray(model.out_rows[:6] @ vec).T           # (k, 6)
    with np.errstate(divide="ignore"):
        jm = np.where(np.abs(jd) > 1e-300, 1.0 / np.where(jd == 0, 1.0, jd)**2, np.inf)
    shapes = np.asarray(model.expand(vec)).reshape(model.airframe.n_nodes, 6, -1)
    return ModalResult(w, rigid, vec, shapes, eff, jm, model.total_mass, model.cg, method)
