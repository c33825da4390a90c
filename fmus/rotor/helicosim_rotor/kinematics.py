"""Hub (junction) motion seen from the rotating blade frames.

Xiong & Yu eq. (1) (T10, R0 -> R1), Appendix E ([w_h], [w_ah]) and section 3 (a):
the blade equations are written in the rotating frame R1 of each blade, which is
carried by the moving hub. This module turns the junction motion of R0
(translations x, y, z and small rotations rx, ry, rz, with their rates) into what
eq. (16) needs, expressed in R1 components: the hub-centre acceleration a_h, the
angular velocity w and angular acceleration w_a of R1, the hub-centre velocity
(for the airflow of Appendix F) and the frame orientation.

Conventions: R0 has x aft, y to the advancing side, z up the shaft. The rotor turns
counter-clockwise seen from above (about +z) at constant Omega; blade k sits at
azimuth psi_k = Omega t + 2 pi (k-1)/N_b, psi = 0 over the tail. R1: x1 radial
along the undeflected blade, y1 in the direction of rotation, z1 up the shaft.

Small hub rotations: the hub frame is R_h = exp([theta]x) (Rodrigues) with
angular velocity theta_dot and angular acceleration theta_ddot (exact to first
order in theta, which is all a linear airframe model provides).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def cross(a, b):
    """a x b over the last axis (numpy's cross is dominated by axis bookkeeping for small arrays)."""
    a1, a2, a3 = a[..., 0], a[..., 1], a[..., 2]
    b1, b2, b3 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a2 * b3 - a3 * b2, a3 * b1 - a1 * b3, a1 * b2 - a2 * b1], -1)


def skew(v: np.ndarray) -> np.ndarray:
    """[v]x with [v]x u = v x u, for v of shape (..., 3)."""
    v = np.asarray(v)
    z = np.zeros_like(v[..., 0])
    return np.stack([np.stack([z, -v[..., 2], v[..., 1]], -1),
                     np.stack([v[..., 2], z, -v[..., 0]], -1),
                     np.stack([-v[..., 1], v[..., 0], z], -1)], -2)


def rotation_from_vector(theta: np.ndarray) -> np.ndarray:
    """Rodrigues rotation matrix for rotation vectors theta (..., 3)."""
    theta = np.asarray(theta, dtype=float)
    angle = np.linalg.norm(theta, axis=-1)[..., None, None]
    K = skew(theta)
    small = angle < 1e-8
    safe = np.where(small, 1.0, angle)
    a = np.where(small, 1.0 - angle ** 2 / 6.0, np.sin(safe) / safe)
    b = np.where(small, 0.5 - angle ** 2 / 24.0, (1.0 - np.cos(safe)) / safe ** 2)
    return np.eye(3) + a * K + b * (K @ K)


def rz(psi: np.ndarray) -> np.ndarray:
    """Rotation about z by psi: columns are the R1 axes in hub axes (transpose of T10, eq. 1)."""
    c, s = np.cos(psi), np.sin(psi)
    z, o = np.zeros_like(psi), np.ones_like(psi)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


@dataclass
class HubMotion:
    """Junction motion of the hub in R0 at some instants (arrays of shape (..., 3))."""
    disp: np.ndarray        # x, y, z [m]
    rot: np.ndarray         # rx, ry, rz [rad]
    vel: np.ndarray         # [m/s]
    rot_rate: np.ndarray    # [rad/s]
    acc: np.ndarray         # [m/s^2]
    rot_acc: np.ndarray     # [rad/s^2]

    @classmethod
    def still(cls, shape=()) -> "HubMotion":
        z = np.zeros(tuple(shape) + (3,))
        return cls(z, z, z, z, z, z)


@dataclass
class FrameKinematics:
    """The rotating frame R1 of each blade at each instant (arrays (..., 3) or (..., 3, 3))."""
    E: np.ndarray           # columns: R1 axes in R0 components (v_R0 = E @ v_R1)
    omega: np.ndarray       # angular velocity of R1, R1 components [w_h] of Appendix E
    alpha: np.ndarray       # angular acceleration of R1, R1 components [w_ah]
    a_hub: np.ndarray       # hub-centre acceleration, R1 components (a_h of eq. 16)
    v_hub: np.ndarray       # hub-centre velocity, R1 components (Appendix F)


def frame_kinematics(psi_k: np.ndarray, omega: float, hub: HubMotion) -> FrameKinematics:
    """R1 kinematics for blade azimuths psi_k (...) and hub motion broadcastable to (..., 3)."""
    psi_k = np.asarray(psi_k, dtype=float)
    Rh = rotation_from_vector(hub.rot)
    E = Rh @ rz(psi_k)
    shaft = Rh[..., :, 2]                                   # hub z axis in R0
    w0 = hub.rot_rate + omega * shaft                       # angular velocity of R1 in R0
    a0 = hub.rot_acc + omega * cross(hub.rot_rate, shaft)  # d/dt of (Omega * shaft)
    Et = np.swapaxes(E, -1, -2)

    def to_r1(v):
        return np.einsum("...ij,...j->...i", Et, np.broadcast_to(v, E.shape[:-1]))

    return FrameKinematics(E=E, omega=to_r1(w0), alpha=to_r1(a0),
                           a_hub=to_r1(hub.acc), v_hub=to_r1(hub.vel))
