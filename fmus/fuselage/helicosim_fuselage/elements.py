"""Element matrices of the airframe (the [K_F], [M_F], [C_F] of the paper's eq. (32)).

All functions are vectorized over elements: they take arrays with a leading element
axis and return (n_el, ndof, ndof) matrices in global (R0) axes.

Node DOF order: x, y, z, rx, ry, rz (translations, then small rotations, right hand).

- Beams (12 DOF): Euler-Bernoulli, or Timoshenko with the shear parameter
  Phi = 12 E I / (G A_s L^2) (Przemieniecki's stiffness; mass from the
  shear-deformable interpolation of Friedman & Kosmatka 1993 with rotary inertia).
  Local axes follow OpenSees' vecxz convention: x along the element, y = v x x
  (normalized), z = x x y. End offsets are rigid arms in R0 axes from the node to the
  flexible end (OpenSees `-jntOffset`).
- Trusses (axial rods): stiffness EA/L along the axis; consistent mass mu L/6 [2 1; 1 2]
  on all three translations, or lumped mu L/2.
- Springs/dampers (6 DOF): diagonal in R0 axes, acting at a point `at` that is tied to
  each end node by a rigid arm (so a rigid-body motion of the pair stores no energy).
- Lumped masses with a rotary inertia tensor, at an optional CG offset from the node.
"""
from __future__ import annotations

import numpy as np


def skew(r: np.ndarray) -> np.ndarray:
    """skew(r) @ w = r x w, for r of shape (..., 3)."""
    r = np.asarray(r, dtype=float)
    s = np.zeros(r.shape[:-1] + (3, 3))
    s[..., 0, 1], s[..., 0, 2] = -r[..., 2], r[..., 1]
    s[..., 1, 0], s[..., 1, 2] = r[..., 2], -r[..., 0]
    s[..., 2, 0], s[..., 2, 1] = -r[..., 1], r[..., 0]
    return s


def rigid_arm(r: np.ndarray) -> np.ndarray:
    """6x6 map from a node's DOFs to the motion of a point at node + r (small rotations):
    u_p = u + theta x r = u - skew(r) theta, theta_p = theta."""
    r = np.asarray(r, dtype=float)
    t = np.zeros(r.shape[:-1] + (6, 6))
    t[..., :3, :3] = np.eye(3)
    t[..., 3:, 3:] = np.eye(3)
    t[..., :3, 3:] = -skew(r)
    return t


# --------------------------------------------------------------------------- lumped masses

def mass_matrices(m: np.ndarray, inertia: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """(n, 6, 6) nodal mass matrices of point masses m with inertia about their CG at
    node + offset (parallel-axis terms follow from the rigid-arm transformation)."""
    n = len(m)
    local = np.zeros((n, 6, 6))
    local[:, 0, 0] = local[:, 1, 1] = local[:, 2, 2] = m
    local[:, 3:, 3:] = inertia
    t = rigid_arm(offset)
    return np.einsum("nji,njk,nkl->nil", t, local, t)


# --------------------------------------------------------------------------- springs

def spring_matrices(values: np.ndarray, arm_a: np.ndarray, arm_b: np.ndarray | None) -> np.ndarray:
    """(n, 12, 12) (or (n, 6, 6) to ground when arm_b is None) matrices of diagonal
    6-DOF springs (or dampers) acting at node_a + arm_a (= node_b + arm_b)."""
    ta = rigid_arm(arm_a)
    d = np.einsum("ni,ij->nij", values, np.eye(6))
    if arm_b is None:
        return np.einsum("nji,njk,nkl->nil", ta, d, ta)
    g = np.concatenate([-ta, rigid_arm(arm_b)], axis=2)         # relative motion b - a
    return np.einsum("nji,njk,nkl->nil", g, d, g)


# --------------------------------------------------------------------------- trusses

def truss_matrices(xa, xb, EA, mu, lumped: bool):
    """(n, 6, 6) stiffness and mass of axial rods on the translations of both ends."""
    d = xb - xa
    length = np.linalg.norm(d, axis=1)
    e = d / length[:, None]
    ee = np.einsum("ni,nj->nij", e, e) * (EA / length)[:, None, None]
    k = np.zeros((len(length), 6, 6))
    k[:, :3, :3] = k[:, 3:, 3:] = ee
    k[:, :3, 3:] = k[:, 3:, :3] = -ee
    m = np.zeros_like(k)
    mt = mu * length
    eye = np.eye(3)
    if lumped:
        m[:, :3, :3] = m[:, 3:, 3:] = 0.5 * mt[:, None, None] * eye
    else:
        m[:, :3, :3] = m[:, 3:, 3:] = (mt / 3.0)[:, None, None] * eye
        m[:, :3, 3:] = m[:, 3:, :3] = (mt / 6.0)[:, None, None] * eye
    return k, m


# --------------------------------------------------------------------------- beams

def beam_axes(xa, xb, vecxz):
    """Rotation matrices (n, 3, 3), rows = local x, y, z in R0 (OpenSees vecxz rule)."""
    ex = (xb - xa) / np.linalg.norm(xb - xa, axis=1)[:, None]
    ey = np.cross(vecxz, ex)
    ey /= np.linalg.norm(ey, axis=1)[:, None]
    ez = np.cross(ex, ey)
    return np.stack([ex, ey, ez], axis=1)


_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(5)
_GAUSS_X = 0.5 * (_GAUSS_X + 1.0)       # on [0, 1]
_GAUSS_W = 0.5 * _GAUSS_W


def _bending_shapes(L, phi):
    """Timoshenko (Friedman-Kosmatka) interpolation at the Gauss points for one plane,
    DOFs (w1, psi1, w2, psi2) with psi = dw/dx when phi = 0. Shapes (n, g, 4)."""
    xi = _GAUSS_X[None, :]
    L = L[:, None]
    p = phi[:, None]
    f = 1.0 / (1.0 + p)
    nw = np.stack([f * (2 * xi**3 - 3 * xi**2 - p * xi + 1 + p),
                   f * L * (xi**3 - (2 + p / 2) * xi**2 + (1 + p / 2) * xi),
                   -f * (2 * xi**3 - 3 * xi**2 - p * xi),
                   f * L * (xi**3 - (1 - p / 2) * xi**2 - (p / 2) * xi)], axis=-1)
    npsi = np.stack([6 * f / L * (xi**2 - xi),
                     f * (3 * xi**2 - (4 + p) * xi + 1 + p),
                     -6 * f / L * (xi**2 - xi),
                     f * (3 * xi**2 - (2 - p) * xi)], axis=-1)
    return nw, npsi


def _bending_mass(L, mu, rho_i, phi):
    """(n, 4, 4) consistent bending mass: mu int Nw Nw + rho I int Npsi Npsi."""
    nw, npsi = _bending_shapes(L, phi)
    w = _GAUSS_W[None, :] * L[:, None]
    return (np.einsum("ng,ngi,ngj->nij", w * mu[:, None], nw, nw)
            + np.einsum("ng,ngi,ngj->nij", w * rho_i[:, None], npsi, npsi))


def beam_local(L, E, G, A, Iy, Iz, J, mu, rho, phi_y, phi_z, lumped, rotary):
    """Local (n, 12, 12) stiffness and mass of 3D beams.

    phi_y: shear parameter of bending in the local x-y plane (uses Iz, Asy),
    phi_z: of bending in the x-z plane (uses Iy, Asz); zero for Euler-Bernoulli.
    mu: mass per length (rho A + nsm); rho: density (rotary and torsional inertia).
    rotary: include the rotary inertia of the bending rotations (Timoshenko).
    """
    n = len(L)
    k = np.zeros((n, 12, 12))
    ea = E * A / L
    gj = G * J / L
    k[:, 0, 0] = k[:, 6, 6] = ea
    k[:, 0, 6] = k[:, 6, 0] = -ea
    k[:, 3, 3] = k[:, 9, 9] = gj
    k[:, 3, 9] = k[:, 9, 3] = -gj

    def plane(I, phi):
        f = E * I / (1.0 + phi)
        a, b = 12 * f / L**3, 6 * f / L**2
        c, d = (4 + phi) * f / L, (2 - phi) * f / L
        kp = np.zeros((n, 4, 4))
        kp[:, 0, :] = np.stack([a, b, -a, b], -1)
        kp[:, 1, :] = np.stack([b, c, -b, d], -1)
        kp[:, 2, :] = np.stack([-a, -b, a, -b], -1)
        kp[:, 3, :] = np.stack([b, d, -b, c], -1)
        return kp

    # x-y plane: (v1, rz1, v2, rz2), rz = dv/dx; x-z plane: (w1, ry1, w2, ry2), ry = -dw/dx
    iy_dofs, iz_dofs = [2, 4, 8, 10], [1, 5, 7, 11]
    sign = np.array([1.0, -1.0, 1.0, -1.0])
    kxy = plane(Iz, phi_y)
    kxz = plane(Iy, phi_z) * np.outer(sign, sign)
    k[:, np.ix_(iz_dofs, iz_dofs)[0], np.ix_(iz_dofs, iz_dofs)[1]] = kxy
    k[:, np.ix_(iy_dofs, iy_dofs)[0], np.ix_(iy_dofs, iy_dofs)[1]] = kxz

    m = np.zeros((n, 12, 12))
    mt = mu * L
    ip = rho * (Iy + Iz)       # polar mass moment per length of the section
    if lumped:
        for i in (0, 1, 2, 6, 7, 8):
            m[:, i, i] = 0.5 * mt
        m[:, 3, 3] = m[:, 9, 9] = 0.5 * ip * L
    else:
        m[:, 0, 0] = m[:, 6, 6] = mt / 3
        m[:, 0, 6] = m[:, 6, 0] = mt / 6
        m[:, 3, 3] = m[:, 9, 9] = ip * L / 3
        m[:, 3, 9] = m[:, 9, 3] = ip * L / 6
        zero = np.zeros(n)
        mxy = _bending_mass(L, mu, rho * Iz if rotary else zero, phi_y)
        mxz = _bending_mass(L, mu, rho * Iy if rotary else zero, phi_z) * np.outer(sign, sign)
        m[:, np.ix_(iz_dofs, iz_dofs)[0], np.ix_(iz_dofs, iz_dofs)[1]] = mxy
        m[:, np.ix_(iy_dofs, iy_dofs)[0], np.ix_(iy_dofs, iy_dofs)[1]] = mxz
    return k, m


def beam_matrices(xa, xb, off_a, off_b, vecxz, E, G, A, Iy, Iz, J, Asy, Asz, mu, rho,
                  shear, lumped):
    """Global (n, 12, 12) stiffness and mass of beams between nodes xa, xb with rigid
    end offsets (flexible part from xa + off_a to xb + off_b)."""
    pa, pb = xa + off_a, xb + off_b
    L = np.linalg.norm(pb - pa, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        phi_y = np.where(shear, 12 * E * Iz / (G * np.where(shear, Asy, 1.0) * L**2), 0.0)
        phi_z = np.where(shear, 12 * E * Iy / (G * np.where(shear, Asz, 1.0) * L**2), 0.0)
    kl = np.zeros((len(L), 12, 12))
    ml = np.zeros_like(kl)
    for flag in (False, True):      # rotary inertia only with the Timoshenko option
        sel = shear == flag
        if np.any(sel):
            kk, mm = beam_local(L[sel], E[sel], G[sel], A[sel], Iy[sel], Iz[sel], J[sel], mu[sel],
                                rho[sel], phi_y[sel], phi_z[sel], lumped, rotary=flag)
            kl[sel], ml[sel] = kk, mm
    rot = beam_axes(pa, pb, vecxz)
    lam = np.zeros((len(L), 12, 12))
    for i in range(4):
        lam[:, 3 * i:3 * i + 3, 3 * i:3 * i + 3] = rot
    arms = np.zeros((len(L), 12, 12))
    arms[:, :6, :6] = rigid_arm(off_a)
    arms[:, 6:, 6:] = rigid_arm(off_b)
    t = lam @ arms
    tt = np.transpose(t, (0, 2, 1))
    return tt @ kl @ t, tt @ ml @ t
