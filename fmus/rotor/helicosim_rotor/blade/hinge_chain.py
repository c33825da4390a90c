"""Position chain of a blade point: root hinges and deformed section (Xiong & Yu eq. 8, Appendix C).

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

The hinge chain T21, T32, T43, T54 and the attachment point depend only on the root
DOFs q16-q18 (beta, zeta, theta_p); hinge_chain builds them. root_kinematics evaluates
it once per sample (with its derivatives with respect to the root DOFs) and
section_kinematics broadcasts it to the Gauss points, instead of rebuilding the 3 x 3
products at every point. point_kinematics evaluates the same chain at every point, with matmul products: the
tests use it to cross-check that broadcasting and the hand-derived derivative vectors
J0, Je, Jx. Time derivatives are propagated exactly as Taylor jets (jets.py).

project contracts section forces with the derivatives of r0, e_eta, e_xi with respect
to the 9 local variables: the generalized-force step of eqs. 12, 17 and 21-25.

All functions accept complex arrays (no abs, no conjugation): the tangents are their
complex-step derivatives.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .jets import bil, bil3, dot3, jadd, jconst, jcos_sin, jmat, jmul, jneg, jrow, jscale, mm, mv3, vm, vm3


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


class HingeChain(NamedTuple):
    """The hinge chain of eq. 8 as jets (value, rate, acceleration).

    cos_sin: ((cos, sin) of beta0 + beta, of zeta, of theta_p); T21, T32, T43: the
    single-hinge matrices (..., 3, 3); A = T32 T21, B = T43 T32 T21; T54: the presweep
    matrix (3, 3), None without presweep; R = T54 B (B without presweep); c: the blade
    attachment point (..., 3), hub centre origin."""
    cos_sin: tuple
    T21: tuple
    T32: tuple
    T43: tuple
    A: tuple
    B: tuple
    T54: np.ndarray | None
    R: tuple
    c: tuple


def hinge_chain(rv, rd, rdd, geom: RootGeometry) -> HingeChain:
    """The hinge chain at root DOFs (beta, zeta, theta_p) rv (..., 3) with rates rd, rdd."""
    def comp(i):
        return (rv[..., i], rd[..., i], rdd[..., i])

    b = comp(0)
    cb, sb = jcos_sin((b[0] + geom.precone, b[1], b[2]))
    cz, sz = jcos_sin(comp(1))
    ct, st = jcos_sin(comp(2))
    one, zer = jconst(1.0), jconst(0.0)
    T21 = jmat([[cb, zer, sb], [zer, one, zer], [jneg(sb), zer, cb]])
    T32 = jmat([[cz, jneg(sz), zer], [sz, cz, zer], [zer, zer, one]])
    T43 = jmat([[one, zer, zer], [zer, ct, st], [zer, jneg(st), ct]])
    A = bil(mm, T32, T21)
    Bm = bil(mm, T43, A)
    if geom.presweep != 0.0:
        c0, s0_ = np.cos(geom.presweep), np.sin(geom.presweep)
        T54 = np.array([[c0, s0_, 0.0], [-s0_, c0, 0.0], [0.0, 0.0, 1.0]])
        R = tuple(T54 @ m for m in Bm)
    else:
        T54, R = None, Bm
    # the offsets run along the first row (the local x axis) of each partial chain
    hub = np.array([geom.b0, 0.0, 0.0])
    c = tuple(geom.d0 * T21[k][..., 0, :] + geom.a0 * A[k][..., 0, :] + geom.s0 * Bm[k][..., 0, :]
              for k in range(3))
    c = (c[0] + hub, c[1], c[2])
    return HingeChain(((cb, sb), (cz, sz), (ct, st)), T21, T32, T43, A, Bm, T54, R, c)


def deformed_section(loc, x, theta):
    """Jets of the section position (x + u, v, w) in the blade frame 5 and of rows 2 and 3 of
    T75 (the e_eta and e_xi directions in frame 5), with cos, sin of theta + phi.

    loc: the six jets (u, v, w, v', w', phi) at the points; x, theta: distance from the
    attachment and pretwist. Returns (p, row2, row3, cos, sin)."""
    u, v, w, vp, wp, ph = loc
    p = jrow([(x + u[0], u[1], u[2]), v, w])
    c1, s1 = jcos_sin((theta + ph[0], ph[1], ph[2]))
    one = jconst(1.0)
    vv, ww, vw = jmul(vp, vp), jmul(wp, wp), jmul(vp, wp)
    av = jadd(one, jscale(-0.5, vv))       # 1 - v'^2/2
    aw = jadd(one, jscale(-0.5, ww))       # 1 - w'^2/2
    row2 = jrow([jneg(jadd(jmul(vp, c1), jmul(wp, s1))), jadd(jmul(av, c1), jneg(jmul(vw, s1))),
                 jmul(aw, s1)])
    row3 = jrow([jadd(jmul(vp, s1), jneg(jmul(wp, c1))), jneg(jadd(jmul(av, s1), jmul(vw, c1))),
                 jmul(aw, c1)])
    return p, row2, row3, c1, s1


def point_kinematics(sv, sd, sdd, x, theta, geom: RootGeometry):
    """Jets (value, rate, acceleration) of r0, e_eta, e_xi in R1 components.

    sv, sd, sdd: (..., 9) local variables (u, v, w, v', w', phi, beta, zeta,
    theta_p) and their first and second time derivatives; x, theta: distance from
    the attachment and pretwist, broadcastable to sv[..., 0].
    """
    chain = hinge_chain(sv[..., 6:9], sd[..., 6:9], sdd[..., 6:9], geom)
    p, row2, row3, _, _ = deformed_section([(sv[..., i], sd[..., i], sdd[..., i]) for i in range(6)], x, theta)
    r0 = jadd(chain.c, bil(vm, p, chain.R))
    e_eta = bil(vm, row2, chain.R)
    e_xi = bil(vm, row3, chain.R)
    return r0, e_eta, e_xi


def root_kinematics(rv, rd, rdd, geom: RootGeometry):
    """Hinge chain of eq. 8 at the root DOFs (beta, zeta, theta_p) (..., 3) and their rates.

    Returns (R, c, dR, dc): R = T54 T43 T32 T21 and the offset point c as jets (value,
    rate, acceleration), shapes (..., 3, 3) and (..., 3); dR (..., 3, 3, 3) and dc
    (..., 3, 3) their derivatives with respect to beta, zeta, theta_p (index -3 / -2).
    """
    chain = hinge_chain(rv, rd, rdd, geom)
    (cb, sb), (cz, sz), (ct, st) = chain.cos_sin
    # derivatives of the single-axis matrices (values)
    c1, s1, c2, s2, c3, s3 = cb[0], sb[0], cz[0], sz[0], ct[0], st[0]
    z = 0.0 * c1
    T21b = np.stack([np.stack([-s1, z, c1], -1), np.stack([z, z, z], -1), np.stack([-c1, z, -s1], -1)], -2)
    T32z = np.stack([np.stack([-s2, -c2, z], -1), np.stack([c2, -s2, z], -1), np.stack([z, z, z], -1)], -2)
    T43t = np.stack([np.stack([z, z, z], -1), np.stack([z, -s3, c3], -1), np.stack([z, -c3, -s3], -1)], -2)
    t21, t32, t43, A = chain.T21[0], chain.T32[0], chain.T43[0], chain.A[0]
    dA = [t32 @ T21b, T32z @ t21, 0.0 * A]
    dB = [t43 @ dA[0], t43 @ dA[1], T43t @ A]
    dR = dB if chain.T54 is None else [chain.T54 @ m for m in dB]
    dc = [geom.d0 * T21b[..., 0, :] + geom.a0 * dA[0][..., 0, :] + geom.s0 * dB[0][..., 0, :],
          geom.a0 * dA[1][..., 0, :] + geom.s0 * dB[1][..., 0, :],
          geom.s0 * dB[2][..., 0, :]]
    return chain.R, chain.c, np.stack(dR, -3), np.stack(dc, -2)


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

    p, row2, row3, c1, s1 = deformed_section([(ev[..., i], ed[..., i], edd[..., i]) for i in range(6)], x, theta)
    r0 = jadd(c, bil3(p, R))
    ee = bil3(row2, R)
    ex = bil3(row3, R)
    # derivatives of rows 2 and 3 of T75 with respect to v' and w' (values)
    V, W, C, S = ev[..., 3], ev[..., 4], c1[0], s1[0]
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
    pR = [dc[..., k, :] + vm3(p[0], dR[..., k, :, :]) for k in range(3)]
    J0 = np.stack([Rb[..., 0, :], Rb[..., 1, :], Rb[..., 2, :], zero3, zero3, zero3] + pR, -2)
    Je = np.stack([zero3, zero3, zero3, vm3(d2v, R0), vm3(d2w, R0), ex[0]]
                  + [vm3(row2[0], dR[..., k, :, :]) for k in range(3)], -2)
    Jx = np.stack([zero3, zero3, zero3, vm3(d3v, R0), vm3(d3w, R0), -ee[0]]
                  + [vm3(row3[0], dR[..., k, :, :]) for k in range(3)], -2)
    return r0, ee, ex, J0, Je, Jx


def project(G0, Ge, Gx, geo):
    """Virtual work per local variable, f_a = G0 . dr0/ds_a + Ge . de_eta/ds_a + Gx . de_xi/ds_a,
    without forming the derivative vectors (Ge, Gx may be None). Returns (..., 9)."""
    p, row2, row3, d2v, d2w, d3v, d3w, R, dR, dc = geo
    g0 = mv3(R, G0)
    out = [g0[..., 0], g0[..., 1], g0[..., 2]]
    root = [dot3(G0, dc[..., k, :]) + dot3(p, mv3(dR[..., k, :, :], G0)) for k in range(3)]
    if Ge is None:
        z = 0.0 * out[0]
        out += [z, z, z]
    else:
        ge, gx = mv3(R, Ge), mv3(R, Gx)
        out += [dot3(d2v, ge) + dot3(d3v, gx), dot3(d2w, ge) + dot3(d3w, gx),
                dot3(row3, ge) - dot3(row2, gx)]
        root = [root[k] + dot3(row2, mv3(dR[..., k, :, :], Ge)) + dot3(row3, mv3(dR[..., k, :, :], Gx))
                for k in range(3)]
    return np.stack(out + root, -1)
