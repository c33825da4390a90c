"""Inertial forces of the 15-dof element in the rotating frame R1 (Xiong & Yu eqs. 8-13, 16-17).

The generalized inertial force of a blade element: the relative kinetic part (eqs. 8-12)
and the non-inertial part of the moving hub (eqs. 16-17, with [w_h] and [w_ah] of
Appendix E), over the position chain of eq. 8 (hinge_chain.py) with the root DOFs
q16-q18 (beta, zeta, theta_p). The section integrals reduce to the mass, the centre of
gravity offsets and the section inertias of section.py, so each Gauss point carries the
three vectors r0, e_eta, e_xi and their absolute accelerations.

The mass matrix of eq. 13 is formed directly (inertial_mass_density): the force is linear
in the accelerations, with coefficients J_a . J_b of the position derivatives. The
gyroscopic/damping and stiffness matrices of eqs. 14-15, 18-19 are the exact
linearization of inertial_density (linearization.py).

Also the resultants (net force and moment about the hub centre) that enter the hub loads.

All functions accept complex arrays (no abs, no conjugation): the tangents are their
complex-step derivatives.
"""
from __future__ import annotations

import numpy as np

from .hinge_chain import RootGeometry, project, root_kinematics, section_kinematics
from .shape import local_variables


def _absolute(j, w, wa, ah=None):
    """r'' + 2 w x r' + w x (w x r) + wa x r (+ a_h): eq. 16 with [w_h], [w_ah] (Appendix E)."""
    r, rd, rdd = j
    a = rdd + 2.0 * np.cross(w, rd) + np.cross(w, np.cross(w, r)) + np.cross(wa, r)
    if ah is not None:
        a = a + ah
    return a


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
