"""Exact linearization of point force densities (Xiong & Yu eqs. 14-15, 18-19, 31).

The gyroscopic/damping and stiffness matrices of the inertial force (eqs. 14-15, 18-19)
and the aerodynamic tangents used by the Newton matrices of eq. 31 are not derived by
hand: they are the exact derivatives of the force density at each Gauss point with
respect to its 9 local variables (u, v, w, v', w', phi, beta, zeta, theta_p), by complex
step (point_tangents: exact to round-off because every operation is analytic), chained
through the shape functions to element matrices (chain_points).

Differentiating at the points instead of the element DOFs perturbs 9 variables instead
of 18, and the shape functions enter linearly, so the chaining is exact.
"""
from __future__ import annotations

import numpy as np

from ..complex_step import H


def point_tangents(fun, ev, ed, edd, rv, rd, rdd, h=H, which=(0, 1, 2)):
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


def chain_points(D, Nk, wdet):
    """Element matrices sum_g w_g Nk^T D Nk: (..., e, 18, 18) from D (..., e, g, 9, 9)."""
    tmp = np.matmul(D * wdet[..., None, None], Nk)                 # (..., e, g, 9, 18)
    return np.sum(np.matmul(np.swapaxes(Nk, -1, -2), tmp), -3)
