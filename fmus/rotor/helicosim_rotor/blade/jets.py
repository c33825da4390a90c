"""Taylor-jet algebra for the time derivatives of the blade kinematics (Xiong & Yu eq. 8).

A jet is a tuple (value, d/dt, d2/dt2) of arrays. The inertial force of eqs. 12 and 17
needs the first and second time derivatives of the position chain of eq. 8; propagating
them as jets through the products and the cos/sin of the hinge and section angles gives
them exactly (Leibniz rule), without deriving the chain's rates by hand. Every operation
is analytic, so the jets also carry the complex-step perturbations of the tangents.

The 3-vector products at the end (vm3, bil3, mv3, dot3) broadcast over the leading axes
instead of calling matmul, so that the 3 x 3 blocks of every Gauss point do not each go
through a BLAS dispatch.
"""
from __future__ import annotations

import numpy as np


def jmul(a, b):
    """Product of two scalar jets."""
    return (a[0] * b[0], a[1] * b[0] + a[0] * b[1], a[2] * b[0] + 2.0 * a[1] * b[1] + a[0] * b[2])


def jadd(*js):
    return tuple(sum(j[k] for j in js) for k in range(3))


def jscale(c, a):
    return (c * a[0], c * a[1], c * a[2])


def jneg(a):
    return jscale(-1.0, a)


def jcos_sin(a):
    """(cos a, sin a) as jets."""
    c, s = np.cos(a[0]), np.sin(a[0])
    d2 = a[1] * a[1]
    return ((c, -s * a[1], -c * d2 - s * a[2]), (s, c * a[1], -s * d2 + c * a[2]))


def jconst(x):
    return (x, 0.0, 0.0)


def jmat(rows):
    """3x3 jet matrix from a nested list of scalar jets: arrays (..., 3, 3)."""
    out = []
    for k in range(3):
        ent = [rows[i][j][k] for i in range(3) for j in range(3)]
        ent = np.broadcast_arrays(*[np.asarray(e) for e in ent])
        out.append(np.stack(ent, -1).reshape(ent[0].shape + (3, 3)))
    return tuple(out)


def jrow(entries):
    """Row-vector jet (..., n) from n scalar jets."""
    out = []
    for k in range(3):
        ent = np.broadcast_arrays(*[np.asarray(e[k]) for e in entries])
        out.append(np.stack(ent, -1))
    return tuple(out)


def bil(f, a, b):
    """Jet of the bilinear product f(a, b) (f: matrix or row-vector product)."""
    return (f(a[0], b[0]), f(a[1], b[0]) + f(a[0], b[1]),
            f(a[2], b[0]) + 2.0 * f(a[1], b[1]) + f(a[0], b[2]))


def mm(A, B):
    return np.matmul(A, B)


def vm(v, M):
    """Row vector times matrix, (..., 3) x (..., 3, 3), by matmul."""
    return np.matmul(np.asarray(v)[..., None, :], M)[..., 0, :]


def vm3(v, M):
    """Row vector times matrix, (..., 3) x (..., 3, 3), by broadcasting (no BLAS dispatch)."""
    return v[..., 0:1] * M[..., 0, :] + v[..., 1:2] * M[..., 1, :] + v[..., 2:3] * M[..., 2, :]


def bil3(a, b):
    """Jet of the row-vector-times-matrix product by broadcasting (vm3)."""
    return (vm3(a[0], b[0]), vm3(a[1], b[0]) + vm3(a[0], b[1]),
            vm3(a[2], b[0]) + 2.0 * vm3(a[1], b[1]) + vm3(a[0], b[2]))


def mv3(M, v):
    """Matrix times column vector, (..., 3, 3) x (..., 3), by broadcasting."""
    return v[..., 0:1] * M[..., :, 0] + v[..., 1:2] * M[..., :, 1] + v[..., 2:3] * M[..., :, 2]


def dot3(a, b):
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1] + a[..., 2] * b[..., 2]
