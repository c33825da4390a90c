"""Strain energy of the 15-dof element: internal force and exact tangent (Xiong & Yu eqs. 2-7).

The strain energy of the moderate-deflection Green strain (eq. 2) with pretwist theta(x),
theta'(x), elastic twist phi and section offsets; its internal force vector Q^E (eq. 6)
and its EXACT tangent stiffness K^E (eq. 7), from the analytic gradient and Hessian of
the density with respect to the strain fields of shape.py.

Strain energy per unit length (eq. 2 integrated over the section, stiffness form):
    eps_xx = e0 + eta k1 + xi k2 + (eta^2 + xi^2) tau,
    e0 = u' + (v'^2 + w'^2)/2,  k1 = -(v'' c + w'' s),  k2 = v'' s - w'' c,
    tau = theta' phi' + phi'^2/2,
    W = 1/2 p^T H_p p + 1/2 GJ phi'^2,  p = (e0, k1, k2, tau),
    H_p = [[EA, EA eA, EA eX, EA kA^2], [EA eA, EI_lag + EA eA^2, EA eA eX, 0],
           [EA eX, EA eA eX, EI_flap + EA eX^2, 0], [EA kA^2, 0, 0, 0]]
(c, s of theta + phi; eA, eX: chordwise and normal tension-centre offsets from the
elastic axis, kA the polar radius of gyration of the modulus-weighted area; the tau^2
and tau*k terms, of higher order in the moderate-deflection ordering, are dropped). The
EA kA^2 e0 tau term is the 'trapeze' coupling that stiffens torsion under centrifugal
tension. Centrifugal stiffening is not added by hand: it comes from the steady axial
strain e0 through the (v'^2+w'^2)/2 term.

All functions accept complex arrays (no abs, no conjugation), so that the residual can
be complex-step differentiated.
"""
from __future__ import annotations

import numpy as np

from .shape import NFIELD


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
