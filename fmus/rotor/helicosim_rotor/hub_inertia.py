"""The rotor's rigid-body inertia about the hub centre: M_rr (docs/interface-inertia.md).

The hub loads of eq. (16)/(30) contain the inertia reaction of the blades to the junction
acceleration. For the undeformed blades (q = 0) moving with the hub, a point of mass dm at
p (hub centre to the point) has the acceleration a + alpha x p (linear part), so the blades
apply to the hub

    [F; M] = -M_rr [a; alpha],   M_rr = [[m I, -[S]x], [[S]x, J]],
    m = int dm,  S = int p dm,  J = int (|p|^2 I - p p^T) dm     (about the hub centre, R0).

Each blade's S and J are formed in its rotating frame R1 (section masses on the undeformed
elastic axis, their c.g. offsets and second moments in the section plane, turned by the
built-in twist plus the mean control pitch), turned to R0 by rz(psi_k) and summed. For
N_b >= 3 identical blades the sum does not depend on the azimuth (the in-plane first
moments cancel, J is axisymmetric); for N_b < 3 this module returns N_b times the
azimuth average, the constant part. Whatever constant matrix is used, moving it from the
rotor's hub loads to the fuselage's junction leaves the coupled equations unchanged; an
accurate M_rr only makes the partition map contract faster.
"""
from __future__ import annotations

import numpy as np

from .kinematics import skew


def blade_mass_distribution(blade, mean_pitch: float = 0.0):
    """(c (n, 3), m (n,), s1 (n, 3), S2 (n, 3, 3)): mass points of one undeformed blade in
    R1: base points c, masses m, first moments s1 = int d dm and second moments
    S2 = int d d^T dm of the section offsets d about c."""
    if hasattr(blade, "st"):                                    # elastic blade
        st = blade.st
        sec = st.sec
        w = st.wdet
        r = st.r_g
        m = (sec.mass * w).ravel()
        th = (sec.theta + mean_pitch).ravel()
        c = np.stack([r.ravel(), 0.0 * th, 0.0 * th], -1)
        e_eta = np.stack([0.0 * th, np.cos(th), np.sin(th)], -1)
        e_xi = np.stack([0.0 * th, -np.sin(th), np.cos(th)], -1)
        s1 = (m * sec.eg_eta.ravel())[:, None] * e_eta + (m * sec.eg_xi.ravel())[:, None] * e_xi
        Iee, Ixx, Iex = ((getattr(sec, k) * w).ravel() for k in ("I_ee", "I_xx", "I_ex"))
        S2 = (Iee[:, None, None] * e_eta[:, :, None] * e_eta[:, None, :]
              + Ixx[:, None, None] * e_xi[:, :, None] * e_xi[:, None, :]
              + Iex[:, None, None] * (e_eta[:, :, None] * e_xi[:, None, :]
                                      + e_xi[:, :, None] * e_eta[:, None, :]))
        return c, m, s1, S2
    # rigid blade: uniform mass on the x1 axis from the flap hinge to the tip
    s, wm = blade.s_m, blade.w_m
    c = np.stack([blade.e + s, 0.0 * s, 0.0 * s], -1)
    n = len(s)
    return c, wm * blade.m, np.zeros((n, 3)), np.zeros((n, 3, 3))


def blade_moments(blade, mean_pitch: float = 0.0):
    """(m, S (3,), J (3, 3)) of one undeformed blade about the hub centre, R1."""
    c, m, s1, S2 = blade_mass_distribution(blade, mean_pitch)
    mass = float(np.sum(m))
    S = np.sum(m[:, None] * c, 0) + np.sum(s1, 0)
    eye = np.eye(3)
    cc = np.einsum("ni,nj->nij", c, c)
    cs = np.einsum("ni,nj->nij", c, s1)
    J = (np.sum(m[:, None, None] * (np.sum(c * c, -1)[:, None, None] * eye - cc), 0)
         + np.sum(2.0 * np.sum(c * s1, -1)[:, None, None] * eye - cs - np.swapaxes(cs, -1, -2), 0)
         + np.sum(np.trace(S2, axis1=-2, axis2=-1)[:, None, None] * eye - S2, 0))
    return mass, S, J


def mass_matrix(mass: float, S: np.ndarray, J: np.ndarray) -> np.ndarray:
    """The 6x6 [[m I, -[S]x], [[S]x, J]] (R0 order x, y, z, rx, ry, rz)."""
    Sx = skew(np.asarray(S, dtype=float))
    out = np.zeros((6, 6))
    out[:3, :3] = mass * np.eye(3)
    out[:3, 3:] = -Sx
    out[3:, :3] = Sx
    out[3:, 3:] = J
    return 0.5 * (out + out.T)


def rotor_inertia(blade, blades: int, mean_pitch: float = 0.0) -> np.ndarray:
    """M_rr (6, 6) of N_b identical undeformed blades about the hub centre, R0 (the
    azimuth-independent part; exact for N_b >= 3)."""
    mass, S, J = blade_moments(blade, mean_pitch)
    # azimuth average of rz(psi) S and rz(psi) J rz(psi)^T
    S0 = np.array([0.0, 0.0, S[2]])
    jp = 0.5 * (J[0, 0] + J[1, 1])
    J0 = np.diag([jp, jp, J[2, 2]])
    return blades * mass_matrix(mass, S0, J0)


def model_inertia(model) -> np.ndarray:
    """M_rr of a RotorModel: its blade, its number of blades and, for an elastic blade whose
    pitch is locked, the mean control pitch at the root (collective minus the twist at the
    collective's station), as at q = 0 in the model (a free pitch DOF is zero at q = 0; the
    collective then changes M_rr by about 1e-5 relative, through the section inertias)."""
    pitch = 0.0
    if hasattr(model.blade, "st") and not model.blade.st.root.free[2]:
        c = model.context.controls
        tw, _ = model.blade.st.sections.twist(np.array(c.theta0_station * model.R))
        pitch = c.theta0 - float(tw)
    return rotor_inertia(model.blade, model.nb, pitch)
