"""The 15-dof, 5-node moderate-deflection beam element (Xiong & Yu sections 2.2-2.5).

Implements
- shape functions (section 2.2, Appendix A, re-derived: the printed Appendix A is
  garbled, e.g. N_u1 = N_u2 there);
- the strain energy of the moderate-deflection Green strain (eq. 2) with pretwist
  theta(x), theta'(x), elastic twist phi and section offsets, its internal force
  vector (eq. 6) and its EXACT tangent stiffness (eq. 7);
- the generalized inertial force of a blade element in the rotating frame R1
  (eqs. 8-12 relative kinetic part, eqs. 16-17 non-inertial part with [w_h] and
  [w_ah] of Appendix E), with the root DOFs q16-q18 (beta, zeta, theta_p) and the
  hinge chain of eq. 8 / Appendix C; the mass matrix of eq. 13 is formed directly
  (inertial_mass_density), the gyroscopic/damping and stiffness matrices of eqs. 14-15,
  18-19 are the exact linearization of the force, obtained by complex-step
  differentiation with respect to the 9 local variables of each Gauss point
  (point_tangents; exact to round-off because every operation is analytic) and chained
  through the shape functions (chain_points).

Kinematics: the hinge chain depends only on the root DOFs, so it is evaluated once per
sample (root_kinematics) and broadcast to the Gauss points (section_kinematics); time
derivatives are propagated exactly as Taylor jets (value, rate, acceleration).
point_kinematics is the generic all-point version of the same chain, kept as an
independent cross-check (tests).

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

Position chain (eq. 8, Appendix C, row-vector convention (1,0,0) T21 = (cos b, 0, sin b)):
    r0 = (b0,0,0) + (d0,0,0) T21 + (a0,0,0) T32 T21 + (s0,0,0) T43 T32 T21
         + (x+u, v, w) T54 T43 T32 T21
    e_eta = (0,1,0) T75 T54 T43 T32 T21,   e_xi = (0,0,1) T75 T54 T43 T32 T21
i.e. hub centre -> b0 along x1 -> flap hinge (beta0 + beta, T21) -> d0 -> lag hinge
(zeta, T32) -> a0 -> pitch bearing (theta_p, T43) -> s0 -> blade attachment,
presweep xi0 (T54) -> deformed section (T75). u, v, w are measured in the
pitched, preswept blade frame 5; a point of the section is r0 + eta e_eta + xi e_xi
(eta chordwise toward the leading edge, xi normal to the chord). T75 is the
second-order-consistent Hodges-Dowell matrix (its second-order diagonal terms are
missing from the printed Appendix C):
    row 1: (1 - (v'^2+w'^2)/2, v', w')
    row 2: (-v' c - w' s, (1 - v'^2/2) c - v' w' s, (1 - w'^2/2) s)
    row 3: ( v' s - w' c, -(1 - v'^2/2) s - v' w' c, (1 - w'^2/2) c),  c, s of theta + phi.

Strain energy per unit length (eq. 2 integrated over the section, stiffness form):
    eps_xx = e0 + eta k1 + xi k2 + (eta^2 + xi^2) tau,
    e0 = u' + (v'^2 + w'^2)/2,  k1 = -(v'' c + w'' s),  k2 = v'' s - w'' c,
    tau = theta' phi' + phi'^2/2,
    W = 1/2 p^T H_p p + 1/2 GJ phi'^2,  p = (e0, k1, k2, tau),
    H_p = [[EA, EA eA, EA eX, EA kA^2], [EA eA, EI_lag + EA eA^2, EA eA eX, 0],
           [EA eX, EA eA eX, EI_flap + EA eX^2, 0], [EA kA^2, 0, 0, 0]]
(eA, eX: chordwise and normal tension-centre offsets from the elastic axis, kA the
polar radius of gyration of the modulus-weighted area; the tau^2 and tau*k terms,
of higher order in the moderate-deflection ordering, are dropped). The EA kA^2 e0 tau
term is the 'trapeze' coupling that stiffens torsion under centrifugal tension.
Centrifugal stiffening is not added by hand: it comes from the steady axial strain
e0 through the (v'^2+w'^2)/2 term.

All residual functions accept complex arrays (no abs, no conjugation).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

NDOF = 18          # 15 elastic + 3 root DOFs
NELASTIC = 15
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


# ---------------------------------------------------------------------------------
# Strain energy (eqs. 2-7)
# ---------------------------------------------------------------------------------

def strain_energy_derivatives(F, sec, hessian=True):
    """Gradient g (..., 7) and Hessian H (..., 7, 7) of the strain energy density W(F).

    F: fields (..., 7) = (u', v', w', v'', w'', phi, phi'); sec: GaussSections whose
    arrays broadcast against F[..., 0]. Exact (analytic) derivatives of the density
    documented in the module docstring.
    """
    up, vp, wp, vpp, wpp, ph, php = (F[..., i] for i in range(NFIELD))
    th1 = sec.theta + ph
    c, s = np.cos(th1), np.sin(th1)
    e0 = up + 0.5 * (vp * vp + wp * wp)
    k1 = -(vpp * c + wpp * s)
    k2 = vpp * s - wpp * c
    tau = sec.theta_x * php + 0.5 * php * php
    EA, a1, a2, D11, D22, D12, P = sec.EA, sec.EA_eA, sec.EA_eX, sec.D11, sec.D22, sec.D12, sec.EAkA2
    sig0 = EA * e0 + a1 * k1 + a2 * k2 + P * tau
    sig1 = a1 * e0 + D11 * k1 + D12 * k2
    sig2 = a2 * e0 + D12 * k1 + D22 * k2
    sig3 = P * e0
    zero = 0.0 * e0
    one = zero + 1.0
    # J_p: d(e0, k1, k2, tau)/dF, shape (..., 4, 7)
    Jp = np.stack([
        np.stack([one, vp, wp, zero, zero, zero, zero], -1),
        np.stack([zero, zero, zero, -c, -s, k2, zero], -1),
        np.stack([zero, zero, zero, s, -c, -k1, zero], -1),
        np.stack([zero, zero, zero, zero, zero, zero, sec.theta_x + php], -1),
    ], -2)
    sig = np.stack([sig0, sig1, sig2, sig3], -1)
    g = np.einsum("...p,...pf->...f", sig, Jp)
    g[..., 6] = g[..., 6] + sec.GJ * php
    if not hessian:
        return g, None
    Hp = np.stack([np.stack([EA + zero, a1 + zero, a2 + zero, P + zero], -1),
                   np.stack([a1 + zero, D11 + zero, D12 + zero, zero], -1),
                   np.stack([a2 + zero, D12 + zero, D22 + zero, zero], -1),
                   np.stack([P + zero, zero, zero, zero], -1)], -2)
    H = np.einsum("...pf,...pq,...qh->...fh", Jp, Hp, Jp)
    # second derivatives of p weighted by sigma
    H[..., 1, 1] += sig0
    H[..., 2, 2] += sig0
    H[..., 3, 5] += sig1 * s + sig2 * c
    H[..., 5, 3] += sig1 * s + sig2 * c
    H[..., 4, 5] += -sig1 * c + sig2 * s
    H[..., 5, 4] += -sig1 * c + sig2 * s
    H[..., 5, 5] += -sig1 * k1 - sig2 * k2
    H[..., 6, 6] += sig3 + sec.GJ
    return g, H


def elastic_forces(qe, B, wdet, sec, tangent=True):
    """Internal force Q^E (eq. 6) and exact tangent K^E (eq. 7) of elements.

    qe: (..., n_el, 18); B: (n_el, n_g, 7, 18); wdet: (n_el, n_g) Gauss weight x
    Jacobian; sec: GaussSections of shape (n_el, n_g). Returns Q (..., n_el, 18) and
    K (..., n_el, 18, 18) (None if tangent is False).
    """
    F = np.matmul(B, qe[..., :, None, :, None])[..., 0]                     # (..., e, g, 7)
    g, H = strain_energy_derivatives(F, sec, hessian=tangent)
    Q = np.sum(np.matmul((g * wdet[..., None])[..., None, :], B)[..., 0, :], -2)
    if not tangent:
        return Q, None
    K = np.sum(np.matmul(np.swapaxes(B, -1, -2), np.matmul(H * wdet[..., None, None], B)), -3)
    return Q, K


# ---------------------------------------------------------------------------------
# Kinematics with time jets (value, d/dt, d2/dt2)
# ---------------------------------------------------------------------------------

def _jmul(a, b):
    return (a[0] * b[0], a[1] * b[0] + a[0] * b[1], a[2] * b[0] + 2.0 * a[1] * b[1] + a[0] * b[2])


def _jadd(*js):
    return tuple(sum(j[k] for j in js) for k in range(3))


def _jscale(c, a):
    return (c * a[0], c * a[1], c * a[2])


def _jcos_sin(a):
    c, s = np.cos(a[0]), np.sin(a[0])
    d2 = a[1] * a[1]
    return ((c, -s * a[1], -c * d2 - s * a[2]), (s, c * a[1], -s * d2 + c * a[2]))


def _jconst(x):
    return (x, 0.0, 0.0)


def _jmat(rows):
    """3x3 jet matrix from a nested list of scalar jets: arrays (..., 3, 3)."""
    out = []
    for k in range(3):
        ent = [rows[i][j][k] for i in range(3) for j in range(3)]
        ent = np.broadcast_arrays(*[np.asarray(e) for e in ent])
        out.append(np.stack(ent, -1).reshape(ent[0].shape + (3, 3)))
    return tuple(out)


def _jrow(entries):
    out = []
    for k in range(3):
        ent = np.broadcast_arrays(*[np.asarray(e[k]) for e in entries])
        out.append(np.stack(ent, -1))
    return tuple(out)


def _bil(f, a, b):
    return (f(a[0], b[0]), f(a[1], b[0]) + f(a[0], b[1]),
            f(a[2], b[0]) + 2.0 * f(a[1], b[1]) + f(a[0], b[2]))


def _mm(A, B):
    return np.matmul(A, B)


def _vm(v, M):
    return np.matmul(np.asarray(v)[..., None, :], M)[..., 0, :]


@dataclass(frozen=True)
class RootGeometry:
    """Hinge-chain offsets (m) and fixed angles (rad) of eq. 8 / Appendix C.

    b0: shaft axis -> flap hinge; d0: flap hinge -> lag hinge; a0: lag hinge ->
    pitch bearing; s0: pitch bearing -> blade attachment. precone beta0 (flap
    sense, up), presweep xi0 (T54 of Appendix C: positive toward +y, the leading edge).
    """
    b0: float = 0.0
    d0: float = 0.0
    a0: float = 0.0
    s0: float = 0.0
    precone: float = 0.0
    presweep: float = 0.0


def point_kinematics(sv, sd, sdd, x, theta, geom: RootGeometry):
    """Jets (value, rate, acceleration) of r0, e_eta, e_xi in R1 components.

    sv, sd, sdd: (..., 9) local variables (u, v, w, v', w', phi, beta, zeta,
    theta_p) and their first and second time derivatives; x, theta: distance from
    the attachment and pretwist, broadcastable to sv[..., 0].
    """
    def comp(i):
        return (sv[..., i], sd[..., i], sdd[..., i])

    beta = comp(6)
    beta = (beta[0] + geom.precone, beta[1], beta[2])
    cb, sb = _jcos_sin(beta)
    cz, sz = _jcos_sin(comp(7))
    ct, st = _jcos_sin(comp(8))
    one, zer = _jconst(1.0), _jconst(0.0)
    neg = lambda a: _jscale(-1.0, a)   # noqa: E731
    T21 = _jmat([[cb, zer, sb], [zer, one, zer], [neg(sb), zer, cb]])
    T32 = _jmat([[cz, neg(sz), zer], [sz, cz, zer], [zer, zer, one]])
    T43 = _jmat([[one, zer, zer], [zer, ct, st], [zer, neg(st), ct]])
    A = _bil(_mm, T32, T21)
    Bm = _bil(_mm, T43, A)
    if geom.presweep != 0.0:
        c0, s0_ = np.cos(geom.presweep), np.sin(geom.presweep)
        T54 = np.array([[c0, s0_, 0.0], [-s0_, c0, 0.0], [0.0, 0.0, 1.0]])
        R = tuple(np.einsum("ij,...jk->...ik", T54, m) for m in Bm)
    else:
        R = Bm
    hub = np.array([geom.b0, 0.0, 0.0])
    c = tuple(geom.d0 * T21[k][..., 0, :] + geom.a0 * A[k][..., 0, :] + geom.s0 * Bm[k][..., 0, :]
              for k in range(3))
    c = (c[0] + hub, c[1], c[2])
    u = comp(0)
    p = _jrow([(x + u[0], u[1], u[2]), comp(1), comp(2)])
    r0 = _jadd(c, _bil(_vm, p, R))
    vp, wp = comp(3), comp(4)
    ph = comp(5)
    c1, s1 = _jcos_sin((theta + ph[0], ph[1], ph[2]))
    vv = _jmul(vp, vp)
    ww = _jmul(wp, wp)
    vw = _jmul(vp, wp)
    av = _jadd(one, _jscale(-0.5, vv))       # 1 - v'^2/2
    aw = _jadd(one, _jscale(-0.5, ww))       # 1 - w'^2/2
    row2 = _jrow([neg(_jadd(_jmul(vp, c1), _jmul(wp, s1))),
                  _jadd(_jmul(av, c1), neg(_jmul(vw, s1))),
                  _jmul(aw, s1)])
    row3 = _jrow([_jadd(_jmul(vp, s1), neg(_jmul(wp, c1))),
                  neg(_jadd(_jmul(av, s1), _jmul(vw, c1))),
                  _jmul(aw, c1)])
    e_eta = _bil(_vm, row2, R)
    e_xi = _bil(_vm, row3, R)
    return r0, e_eta, e_xi


def _absolute(j, w, wa, ah=None):
    """r'' + 2 w x r' + w x (w x r) + wa x r (+ a_h): eq. 16 with [w_h], [w_ah] (Appendix E)."""
    r, rd, rdd = j
    a = rdd + 2.0 * np.cross(w, rd) + np.cross(w, np.cross(w, r)) + np.cross(wa, r)
    if ah is not None:
        a = a + ah
    return a


def _vm3(v, M):
    """Row vector times matrix, (..., 3) x (..., 3, 3), by broadcasting (no BLAS dispatch)."""
    return v[..., 0:1] * M[..., 0, :] + v[..., 1:2] * M[..., 1, :] + v[..., 2:3] * M[..., 2, :]


def _bil3(a, b):
    return (_vm3(a[0], b[0]), _vm3(a[1], b[0]) + _vm3(a[0], b[1]),
            _vm3(a[2], b[0]) + 2.0 * _vm3(a[1], b[1]) + _vm3(a[0], b[2]))


def root_kinematics(rv, rd, rdd, geom: RootGeometry):
    """Hinge chain of eq. 8 at the root DOFs (beta, zeta, theta_p) (..., 3) and their rates.

    Returns (R, c, dR, dc): R = T54 T43 T32 T21 and the offset point c as jets (value,
    rate, acceleration), shapes (..., 3, 3) and (..., 3); dR (..., 3, 3, 3) and dc
    (..., 3, 3) their derivatives with respect to beta, zeta, theta_p (index -3 / -2).
    """
    def comp(i):
        return (rv[..., i], rd[..., i], rdd[..., i])

    b = comp(0)
    cb, sb = _jcos_sin((b[0] + geom.precone, b[1], b[2]))
    cz, sz = _jcos_sin(comp(1))
    ct, st = _jcos_sin(comp(2))
    one, zer = _jconst(1.0), _jconst(0.0)
    neg = lambda a: _jscale(-1.0, a)   # noqa: E731
    T21 = _jmat([[cb, zer, sb], [zer, one, zer], [neg(sb), zer, cb]])
    T32 = _jmat([[cz, neg(sz), zer], [sz, cz, zer], [zer, zer, one]])
    T43 = _jmat([[one, zer, zer], [zer, ct, st], [zer, neg(st), ct]])
    A = _bil(_mm, T32, T21)
    Bm = _bil(_mm, T43, A)
    # derivatives of the single-axis matrices (values)
    c1, s1, c2, s2, c3, s3 = cb[0], sb[0], cz[0], sz[0], ct[0], st[0]
    z = 0.0 * c1
    T21b = np.stack([np.stack([-s1, z, c1], -1), np.stack([z, z, z], -1), np.stack([-c1, z, -s1], -1)], -2)
    T32z = np.stack([np.stack([-s2, -c2, z], -1), np.stack([c2, -s2, z], -1), np.stack([z, z, z], -1)], -2)
    T43t = np.stack([np.stack([z, z, z], -1), np.stack([z, -s3, c3], -1), np.stack([z, -c3, -s3], -1)], -2)
    t21, t32, t43 = T21[0], T32[0], T43[0]
    dA = [t32 @ T21b, T32z @ t21, 0.0 * A[0]]
    dB = [t43 @ dA[0], t43 @ dA[1], T43t @ A[0]]
    if geom.presweep != 0.0:
        c0, s0_ = np.cos(geom.presweep), np.sin(geom.presweep)
        T54 = np.array([[c0, s0_, 0.0], [-s0_, c0, 0.0], [0.0, 0.0, 1.0]])
        R = tuple(T54 @ m for m in Bm)
        dR = [T54 @ m for m in dB]
    else:
        R, dR = Bm, dB
    hub = np.array([geom.b0, 0.0, 0.0])
    c = tuple(geom.d0 * T21[k][..., 0, :] + geom.a0 * A[k][..., 0, :] + geom.s0 * Bm[k][..., 0, :]
              for k in range(3))
    c = (c[0] + hub, c[1], c[2])
    dc = [geom.d0 * T21b[..., 0, :] + geom.a0 * dA[0][..., 0, :] + geom.s0 * dB[0][..., 0, :],
          geom.a0 * dA[1][..., 0, :] + geom.s0 * dB[1][..., 0, :],
          geom.s0 * dB[2][..., 0, :]]
    return R, c, np.stack(dR, -3), np.stack(dc, -2)


def section_kinematics(ev, ed, edd, x, theta, root, jacobian=True):
    """Jets of r0, e_eta, e_xi (..., e, g, 3) and J0, Je, Jx = d/ds_a (..., e, g, 9, 3)
    (jacobian=False: the jets and the pieces `project` needs instead of J0, Je, Jx).

    ev, ed, edd: elastic local variables (u, v, w, v', w', phi) at the points (..., e, g, 6)
    and their rates; root: root_kinematics(...) with leading shape (...) (broadcast over
    the element and Gauss-point axes).
    """
    R, c, dR, dc = root
    R = tuple(a[..., None, None, :, :] for a in R)
    c = tuple(np.asarray(a)[..., None, None, :] if np.ndim(a) else a for a in c)
    dR = dR[..., None, None, :, :, :]
    dc = dc[..., None, None, :, :]

    def comp(i):
        return (ev[..., i], ed[..., i], edd[..., i])

    u = comp(0)
    p = _jrow([(x + u[0], u[1], u[2]), comp(1), comp(2)])
    r0 = _jadd(c, _bil3(p, R))
    vp, wp, ph = comp(3), comp(4), comp(5)
    c1, s1 = _jcos_sin((theta + ph[0], ph[1], ph[2]))
    neg = lambda a: _jscale(-1.0, a)   # noqa: E731
    one = _jconst(1.0)
    vv, ww, vw = _jmul(vp, vp), _jmul(wp, wp), _jmul(vp, wp)
    av = _jadd(one, _jscale(-0.5, vv))
    aw = _jadd(one, _jscale(-0.5, ww))
    row2 = _jrow([neg(_jadd(_jmul(vp, c1), _jmul(wp, s1))), _jadd(_jmul(av, c1), neg(_jmul(vw, s1))),
                  _jmul(aw, s1)])
    row3 = _jrow([_jadd(_jmul(vp, s1), neg(_jmul(wp, c1))), neg(_jadd(_jmul(av, s1), _jmul(vw, c1))),
                  _jmul(aw, c1)])
    ee = _bil3(row2, R)
    ex = _bil3(row3, R)
    V, W, C, S = vp[0], wp[0], c1[0], s1[0]
    Z = 0.0 * V
    d2v = np.stack([-C, -V * C - W * S, Z], -1)
    d2w = np.stack([-S, -V * S, -W * S], -1)
    d3v = np.stack([S, V * S - W * C, Z], -1)
    d3w = np.stack([-C, -V * C, -W * C], -1)
    geo = (p[0], row2[0], row3[0], d2v, d2w, d3v, d3w, R[0], dR, dc)
    if not jacobian:
        return r0, ee, ex, geo
    # first derivatives (values) with respect to (u, v, w, v', w', phi, beta, zeta, theta_p)
    R0 = R[0]
    zero3 = 0.0 * ee[0]
    Rb = np.broadcast_to(R0, ee[0].shape[:-1] + (3, 3))
    pR = [dc[..., k, :] + _vm3(p[0], dR[..., k, :, :]) for k in range(3)]
    J0 = np.stack([Rb[..., 0, :], Rb[..., 1, :], Rb[..., 2, :], zero3, zero3, zero3] + pR, -2)
    Je = np.stack([zero3, zero3, zero3, _vm3(d2v, R0), _vm3(d2w, R0), ex[0]]
                  + [_vm3(row2[0], dR[..., k, :, :]) for k in range(3)], -2)
    Jx = np.stack([zero3, zero3, zero3, _vm3(d3v, R0), _vm3(d3w, R0), -ee[0]]
                  + [_vm3(row3[0], dR[..., k, :, :]) for k in range(3)], -2)
    return r0, ee, ex, J0, Je, Jx


def _mv3(M, v):
    """Matrix times column vector, (..., 3, 3) x (..., 3), by broadcasting."""
    return v[..., 0:1] * M[..., :, 0] + v[..., 1:2] * M[..., :, 1] + v[..., 2:3] * M[..., :, 2]


def _dot3(a, b):
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]


def project(G0, Ge, Gx, geo):
    """Virtual work per local variable, f_a = G0 . dr0/ds_a + Ge . de_eta/ds_a + Gx . de_xi/ds_a,
    without forming the derivative vectors (Ge, Gx may be None). Returns (..., 9)."""
    p, row2, row3, d2v, d2w, d3v, d3w, R, dR, dc = geo
    g0 = _mv3(R, G0)
    out = [g0[..., 0], g0[..., 1], g0[..., 2]]
    root = [_dot3(G0, dc[..., k, :]) + _dot3(p, _mv3(dR[..., k, :, :], G0)) for k in range(3)]
    if Ge is None:
        z = 0.0 * out[0]
        out += [z, z, z]
    else:
        ge, gx = _mv3(R, Ge), _mv3(R, Gx)
        out += [_dot3(d2v, ge) + _dot3(d3v, gx), _dot3(d2w, ge) + _dot3(d3w, gx),
                _dot3(row3, ge) - _dot3(row2, gx)]
        root = [root[k] + _dot3(row2, _mv3(dR[..., k, :, :], Ge)) + _dot3(row3, _mv3(dR[..., k, :, :], Gx))
                for k in range(3)]
    return np.stack(out + root, -1)


def local_variables(qe, qde, qdde, Nk):
    """Elastic local variables at the points (..., e, g, 6) and root DOFs (..., 3), with rates.

    The root DOFs are shared by all elements (columns 15-17, taken from element 0)."""
    N6 = Nk[:, :, :6, :]
    out = [np.matmul(N6, np.asarray(a)[..., :, None, :, None])[..., 0] for a in (qe, qde, qdde)]
    out += [a[..., 0, 15:18] for a in (qe, qde, qdde)]
    return out


def point_state(qe, qde, qdde, Nk, x, theta, geom: RootGeometry):
    """Local variables and kinematics at points: (ev, ed, rv, rd, r0, e_eta, e_xi, J0, Je, Jx)."""
    ev, ed, edd, rv, rd, rdd = local_variables(qe, qde, qdde, Nk)
    root = root_kinematics(rv, rd, rdd, geom)
    return (ev, ed, rv, rd) + section_kinematics(ev, ed, edd, x, theta, root)


def inertial_density(ev, ed, edd, rv, rd, rdd, x, sec, geom: RootGeometry, omega, alpha, acc):
    """Section-integrated inertial virtual work per local variable f (..., e, g, 9)
    (eqs. 12 and 17 before the x-integration) and the point kinematics."""
    root = root_kinematics(rv, rd, rdd, geom)
    r0, ee, ex, geo = section_kinematics(ev, ed, edd, x, sec.theta, root, jacobian=False)
    w = np.asarray(omega)[..., None, None, :]
    wa = np.asarray(alpha)[..., None, None, :]
    ah = np.asarray(acc)[..., None, None, :]
    A0 = _absolute(r0, w, wa, ah)
    Ae = _absolute(ee, w, wa)
    Ax = _absolute(ex, w, wa)
    m = sec.mass[..., None]
    mg, mx = m * sec.eg_eta[..., None], m * sec.eg_xi[..., None]
    Iee, Ixx, Iex = sec.I_ee[..., None], sec.I_xx[..., None], sec.I_ex[..., None]
    G0 = m * A0 + mg * Ae + mx * Ax
    Ge = mg * A0 + Iee * Ae + Iex * Ax
    Gx = mx * A0 + Iex * Ae + Ixx * Ax
    f = project(G0, Ge, Gx, geo)
    return f, A0, Ae, Ax, r0[0], ee[0], ex[0]


def inertial_point_terms(qe, qde, qdde, Nk, x, sec, geom: RootGeometry, omega, alpha, acc):
    """inertial_density from element DOFs."""
    return inertial_density(*local_variables(qe, qde, qdde, Nk), x, sec, geom, omega, alpha, acc)


def point_tangents(fun, ev, ed, edd, rv, rd, rdd, h=1e-30, which=(0, 1, 2)):
    """Exact derivatives of a point function by complex step on the local variables.

    fun(ev, ed, edd, rv, rd, rdd, extra) -> (f (..., e, g, 9), t (..., e, g) or None), where
    `extra` says that one sample axis was added in front of (e, g) (env arrays must be
    expanded by one axis). Returns ([D_q, D_qd, D_qdd] each (..., e, g, 9, 9) = df_a/ds_b,
    and the same for t, (..., e, g, 9) or None).
    """
    E6 = np.eye(6)[:, None, None, :]
    E3 = np.eye(3)
    el = [np.asarray(a)[..., None, :, :, :] for a in (ev, ed, edd)]
    ro = [np.asarray(a)[..., None, :] for a in (rv, rd, rdd)]
    Ds, Ts = [], []
    wanted = which
    for which in range(3):
        if which not in wanted:
            Ds.append(None)
            Ts.append(None)
            continue
        a_el = list(el)
        a_el[which] = a_el[which] + 1j * h * E6
        f1, t1 = fun(*a_el, *ro, True)
        # a function independent of the perturbed input returns no perturbation axis: broadcast
        z1 = 0.0 * np.real(a_el[which][..., :1])
        f1 = f1 + z1
        a_ro = list(ro)
        a_ro[which] = a_ro[which] + 1j * h * E3
        f2, t2 = fun(*el, *a_ro, True)
        z2 = 0.0 * np.real(a_ro[which][..., None, None, :1])
        f2 = f2 + z2
        if t1 is not None:
            t1, t2 = t1 + z1[..., 0], t2 + z2[..., 0]
        D = np.concatenate([np.moveaxis(np.imag(f1) / h, -4, -1), np.moveaxis(np.imag(f2) / h, -4, -1)], -1)
        Ds.append(D)
        if t1 is not None:
            Ts.append(np.concatenate([np.moveaxis(np.imag(t1) / h, -3, -1), np.moveaxis(np.imag(t2) / h, -3, -1)],
                                     -1))
        else:
            Ts.append(None)
    return Ds, Ts


def inertial_mass_density(ev, rv, x, sec, geom: RootGeometry):
    """d f_a / d s''_b (eq. 13 before the x-integration): the section-integrated
    m J0_a.J0_b + m e_g (J0_a.Je_b + Je_a.J0_b) + ... + I_ee Je_a.Je_b + ..., (..., e, g, 9, 9)."""
    z6, z3 = 0.0 * ev, 0.0 * rv
    root = root_kinematics(rv, z3, z3, geom)
    _, _, _, J0, Je, Jx = section_kinematics(ev, z6, z6, x, sec.theta, root)

    def pair(A, B):
        return np.matmul(A, np.swapaxes(B, -1, -2))

    m = sec.mass[..., None, None]
    mg, mx = m * sec.eg_eta[..., None, None], m * sec.eg_xi[..., None, None]
    Iee, Ixx, Iex = sec.I_ee[..., None, None], sec.I_xx[..., None, None], sec.I_ex[..., None, None]
    Gee = pair(Je, Je)
    Gxx = pair(Jx, Jx)
    return (m * pair(J0, J0) + mg * (pair(J0, Je) + pair(Je, J0)) + mx * (pair(J0, Jx) + pair(Jx, J0))
            + Iee * Gee + Ixx * Gxx + Iex * (pair(Je, Jx) + pair(Jx, Je)))


def chain_points(D, Nk, wdet):
    """Element matrices sum_g w_g Nk^T D Nk: (..., e, 18, 18) from D (..., e, g, 9, 9)."""
    tmp = np.matmul(D * wdet[..., None, None], Nk)                 # (..., e, g, 9, 18)
    return np.sum(np.matmul(np.swapaxes(Nk, -1, -2), tmp), -3)


def inertial_forces(qe, qde, qdde, Nk, wdet, x, sec, geom: RootGeometry, omega, alpha, acc):
    """Generalized inertial force of elements: Q^T (eq. 12) + Q^I (eq. 17), (..., n_el, 18).

    Q_i = int int rho a_abs . d r_p / d q_i dA dx with a_abs the absolute
    acceleration of the point (R1 components): relative acceleration + a_h +
    2 w x r' + w x (w x r) + w_a x r. omega, alpha, acc: angular velocity,
    angular acceleration of R1 and hub-centre acceleration, R1 components,
    shape (..., 3) with the same leading shape as qe[..., 0, 0] (or broadcastable).
    Gravity can be included as acc - g.
    """
    f = inertial_point_terms(qe, qde, qdde, Nk, x, sec, geom, omega, alpha, acc)[0]
    return np.einsum("...ega,egai->...ei", f * wdet[..., None], Nk)


def inertial_resultants(qe, qde, qdde, Nk, wdet, x, sec, geom: RootGeometry, omega, alpha, acc):
    """int int rho a_abs dA dx and int int rho r_p x a_abs dA dx over the elements (R1,
    about the hub centre), shapes (..., 3): the inertial part of the hub loads."""
    _, A0, Ae, Ax, r0, ee, ex = inertial_point_terms(qe, qde, qdde, Nk, x, sec, geom, omega, alpha, acc)
    m = sec.mass[..., None]
    mg, mx = m * sec.eg_eta[..., None], m * sec.eg_xi[..., None]
    F = m * A0 + mg * Ae + mx * Ax
    cr = np.cross
    Mo = (m * cr(r0, A0) + mg * (cr(r0, Ae) + cr(ee, A0)) + mx * (cr(r0, Ax) + cr(ex, A0))
          + sec.I_ee[..., None] * cr(ee, Ae) + sec.I_xx[..., None] * cr(ex, Ax)
          + sec.I_ex[..., None] * (cr(ee, Ax) + cr(ex, Ae)))
    wd = wdet[..., None]
    return np.sum(F * wd, axis=(-3, -2)), np.sum(Mo * wd, axis=(-3, -2))


def complex_step_jacobian(fun, z, h=1e-30):
    """d fun / d z for element-wise functions: fun maps (..., n_el, 18) -> (..., n_el, 18).

    Returns (..., n_el, 18, 18) with [..., e, i, j] = d f_i / d z_j of element e.
    Each element's output depends only on its own inputs, so perturbing DOF j of all
    elements at once gives column j of every element matrix. z must be real.
    """
    z = np.asarray(z, dtype=float)
    n = z.shape[-1]
    pert = z[..., None, :, :] + 1j * h * np.eye(n)[:, None, :]      # (..., j, e, i)
    out = np.imag(fun(pert)) / h                                     # (..., j, e, i)
    return np.moveaxis(out, -3, -1)                                  # (..., e, i, j)
