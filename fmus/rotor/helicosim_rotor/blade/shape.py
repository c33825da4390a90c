"""Shape functions of the 15-dof, 5-node beam element (Xiong & Yu section 2.2, Appendix A).

The shape functions are re-derived: the printed Appendix A is garbled (e.g. N_u1 = N_u2
there). They interpolate the element DOFs to the local kinematic variables of a point
(interpolation_matrices, local_variables) and to the strain fields of eq. 2.

Element coordinate: s in [-1, 1], x = x_a + le (1 + s) / 2 (x measured along the
undeformed blade from its attachment, x_a the element's left end).

Element DOF ordering (0-based; the paper's q1..q18 are index + 1):
    0 u1   1 v1   2 v1'   3 w1   4 w1'   5 phi1        node 1 (s = -1)
    6 u2   7 v2   8 v2'   9 w2  10 w2'  11 phi2        node 2 (s = +1)
   12 u3 (s = -1/3)  13 u4 (s = +1/3)  14 phi5 (s = 0)  interior nodes 3, 4, 5
   15 beta (flap)  16 zeta (lag)  17 theta_p (pitch)    root DOFs q16-q18
Slopes v', w' are d/dx (physical), not d/ds.

Shape functions (derivation): u is the cubic Lagrange interpolant through
s = -1, -1/3, 1/3, 1, so N_i(s_j) = delta_ij:
    N_u1 = (1-s)(9s^2-1)/16,  N_u2 = (1+s)(9s^2-1)/16,
    N_u3 = 9(1-s^2)(1-3s)/16, N_u4 = 9(1-s^2)(1+3s)/16;
phi is the quadratic Lagrange interpolant through s = -1, 0, 1:
    N_phi1 = s(s-1)/2, N_phi5 = 1-s^2, N_phi2 = s(s+1)/2;
v and w are Hermite cubics (value and d/dx slope at both ends), with dx/ds = le/2:
    H1 = (1-s)^2(2+s)/4,  H1' = le(1-s)^2(1+s)/8,
    H2 = (1+s)^2(2-s)/4,  H2' = le(1+s)^2(s-1)/8.
"""
from __future__ import annotations

import numpy as np

NDOF = 18          # 15 elastic + 3 root DOFs
# local kinematic variables at a point: u, v, w, v', w', phi, beta, zeta, theta_p
NLOC = 9
# elastic strain fields at a point: u', v', w', v'', w'', phi, phi'
NFIELD = 7

U_DOFS = (0, 12, 13, 6)          # in s order: s = -1, -1/3, 1/3, 1
V_DOFS = (1, 2, 7, 8)            # v1, v1', v2, v2'
W_DOFS = (3, 4, 9, 10)
PHI_DOFS = (5, 14, 11)           # s = -1, 0, 1
ROOT_DOFS = (15, 16, 17)


def shape_functions(s):
    """Lagrange/Hermite shape functions and their s-derivatives at points s.

    Returns (Nu, dNu, Nphi, dNphi, H, dH, d2H) with H for le = 1 in the (value,
    slope) layout [H1, H1'/le, H2, H2'/le] (slope columns scale with le).
    """
    s = np.asarray(s, dtype=float)
    Nu = np.stack([(1 - s) * (9 * s**2 - 1) / 16, 9 * (1 - s**2) * (1 - 3 * s) / 16,
                   9 * (1 - s**2) * (1 + 3 * s) / 16, (1 + s) * (9 * s**2 - 1) / 16], -1)
    dNu = np.stack([(-27 * s**2 + 18 * s + 1) / 16, 9 * (9 * s**2 - 2 * s - 3) / 16,
                    9 * (-9 * s**2 - 2 * s + 3) / 16, (27 * s**2 + 18 * s - 1) / 16], -1)
    Nphi = np.stack([s * (s - 1) / 2, 1 - s**2, s * (s + 1) / 2], -1)
    dNphi = np.stack([s - 0.5, -2 * s, s + 0.5], -1)
    H = np.stack([(1 - s)**2 * (2 + s) / 4, (1 - s)**2 * (1 + s) / 8,
                  (1 + s)**2 * (2 - s) / 4, (1 + s)**2 * (s - 1) / 8], -1)
    dH = np.stack([3 * (s**2 - 1) / 4, (3 * s**2 - 2 * s - 1) / 8,
                   3 * (1 - s**2) / 4, (3 * s**2 + 2 * s - 1) / 8], -1)
    d2H = np.stack([1.5 * s, (3 * s - 1) / 4, -1.5 * s, (3 * s + 1) / 4], -1)
    return Nu, dNu, Nphi, dNphi, H, dH, d2H


def interpolation_matrices(s, le):
    """Kinematic (Nk, n_el x n_g x 9 x 18) and strain-field (B, n_el x n_g x 7 x 18) matrices.

    Nk maps element DOFs to (u, v, w, v', w', phi, beta, zeta, theta_p) and B to
    (u', v', w', v'', w'', phi, phi') at the points s of elements of lengths le.
    """
    le = np.asarray(le, dtype=float)[:, None, None]
    s = np.asarray(s, dtype=float)
    # s: points common to all elements (n_g,) or per element (n_el, n_g)
    Nu, dNu, Nphi, dNphi, H, dH, d2H = ((a[None] if s.ndim == 1 else a) for a in shape_functions(s))
    scale = np.array([1.0, 0.0, 1.0, 0.0])[None, None, :] + np.array([0.0, 1.0, 0.0, 1.0]) * le
    Hx = H * scale                     # value functions, slopes scaled by le
    dHx = dH * scale * (2.0 / le)      # d/dx
    d2Hx = d2H * scale * (2.0 / le) ** 2
    ne, ng = le.shape[0], s.shape[-1]
    Nk = np.zeros((ne, ng, NLOC, NDOF))
    B = np.zeros((ne, ng, NFIELD, NDOF))
    Nk[:, :, 0, list(U_DOFS)] = Nu
    Nk[:, :, 1, list(V_DOFS)] = Hx
    Nk[:, :, 2, list(W_DOFS)] = Hx
    Nk[:, :, 3, list(V_DOFS)] = dHx
    Nk[:, :, 4, list(W_DOFS)] = dHx
    Nk[:, :, 5, list(PHI_DOFS)] = Nphi
    for k, d in enumerate(ROOT_DOFS):
        Nk[:, :, 6 + k, d] = 1.0
    B[:, :, 0, list(U_DOFS)] = dNu * (2.0 / le)
    B[:, :, 1, list(V_DOFS)] = dHx
    B[:, :, 2, list(W_DOFS)] = dHx
    B[:, :, 3, list(V_DOFS)] = d2Hx
    B[:, :, 4, list(W_DOFS)] = d2Hx
    B[:, :, 5, list(PHI_DOFS)] = Nphi
    B[:, :, 6, list(PHI_DOFS)] = dNphi * (2.0 / le)
    return Nk, B


def local_variables(qe, qde, qdde, Nk):
    """Elastic local variables at the points (..., e, g, 6) and root DOFs (..., 3), with rates.

    The root DOFs are shared by all elements (columns 15-17, taken from element 0)."""
    N6 = Nk[..., :6, :]
    out = [np.matmul(N6, np.asarray(a)[..., :, None, :, None])[..., 0] for a in (qe, qde, qdde)]
    out += [a[..., 0, 15:18] for a in (qe, qde, qdde)]
    return out
