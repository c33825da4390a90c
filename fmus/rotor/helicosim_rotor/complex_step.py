"""Complex-step derivatives for the Newton matrices of eqs. (30)-(31).

f'(x) v = Im f(x + i h v) / h is exact to round-off for a real-analytic f (no subtractive
cancellation, so h can be 1e-30), which is what keeps the periodic Newton iteration
quadratic and the time-step Newton matrices exact (Squire & Trapp 1998).
"""
from __future__ import annotations

from typing import Callable

import numpy as np

H = 1e-30


def columns(fun: Callable, n: int, h: float = H):
    """d fun / d x_j for j < n, stacked on a new last axis.

    fun(e) receives the complex perturbation e = i h e_j (shape (n,), to be added to the
    inputs it perturbs, broadcasting over their leading axes) and returns an array or a
    tuple of arrays; the result has the same structure, each array with a last axis of
    length n.
    """
    outs, is_tuple = None, False
    for j in range(max(n, 1)):
        e = np.zeros(n, dtype=complex)
        if n:
            e[j] = 1j * h
        val = fun(e)
        is_tuple = isinstance(val, tuple)
        parts = val if is_tuple else (val,)
        if outs is None:
            outs = [np.zeros(np.shape(p) + (n,)) for p in parts]
        if n:
            for o, p in zip(outs, parts):
                o[..., j] = np.imag(p) / h
    return tuple(outs) if is_tuple else outs[0]


def elementwise_jacobian(fun: Callable, z, h: float = H):
    """d fun / d z for element-wise functions: fun maps (..., n_el, 18) -> (..., n_el, 18).

    Returns (..., n_el, 18, 18) with [..., e, i, j] = d f_i / d z_j of element e.
    Each element's output depends only on its own inputs, so perturbing DOF j of all
    elements at once gives column j of every element matrix; the 18 perturbations go
    on one new axis, in a single call of fun. z must be real.
    """
    z = np.asarray(z, dtype=float)
    n = z.shape[-1]
    pert = z[..., None, :, :] + 1j * h * np.eye(n)[:, None, :]      # (..., j, e, i)
    out = np.imag(fun(pert)) / h                                     # (..., j, e, i)
    return np.moveaxis(out, -3, -1)                                  # (..., e, i, j)
