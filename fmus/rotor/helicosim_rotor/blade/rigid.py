"""Rigid articulated blade: flap about an offset hinge (lag and pitch locked).

The rigid blade is the elastic blade of Xiong & Yu with no elastic DOFs: only the
root flap DOF q16 = beta of Appendix D remains. Its single equation is eq. (30)
projected on d r_p / d beta:

    int m (a_abs . dr/dbeta) ds + K_beta beta + C_beta beta_dot - int f_A . dr/dbeta ds = 0,

where a_abs = a_h + w_a x r + w x (w x r) + 2 w x r_dot + r_ddot is the absolute
acceleration of a blade point expressed in the rotating frame R1: the relative
acceleration (Q^T, eqs. 10-12) plus the non-inertial terms of eq. (16) with
[w_h], [w_ah] of Appendix E. f_A is the section aerodynamic force of eqs. (21)-(25)
with the airflow of Appendix F.

Geometry (position chain of eq. 8 with b0 = e and T21 of Appendix C): the point at
distance s from the flap hinge sits at r = (e + s cos beta, 0, s sin beta) in R1;
the blade's structural span runs from the hinge (r = e) to the tip (r = R), its
aerodynamic span from max(root_cutout, e) to R. Mass is uniform.

Hub loads (what the blade applies to the hub): the blade's free-body balance,
F = int f_A ds - int m a_abs ds and M = int r x f_A + m_A x_B ds - int m r x a_abs ds
about the hub centre; the hinge-spring moment is internal to this balance.
Gravity is not included (vibratory loads; the steady 1 g is the trim's concern).
"""
from __future__ import annotations

import numpy as np

from ..aero.quasi_steady import section_loads
from ..kinematics import cross
from .base import BladeEnvironment, BladeLoads


def _gauss(a: float, b: float, n: int):
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (b - a) * x + 0.5 * (b + a), 0.5 * (b - a) * w


class RigidBlade:
    """Rigid blade with a flap hinge at offset e; flap free (with spring/damper) or locked."""

    dof_names = ("flap",)
    observable_names = ("flap",)

    def __init__(self, *, radius: float, hinge_offset: float, mass_per_length: float, chord: float,
                 flap_stiffness: float = 0.0, flap_damping: float = 0.0, flap_locked: bool = False,
                 n_aero: int = 24, root_cutout: float = 0.0):
        if not 0.0 <= hinge_offset < radius:
            raise ValueError("hinge_offset must lie in [0, radius)")
        self.e = float(hinge_offset)
        self.R = float(radius)
        self.m = float(mass_per_length)
        self.chord = float(chord)
        self.k_beta = float(flap_stiffness)
        self.c_beta = float(flap_damping)
        self.locked = bool(flap_locked)
        self.ndof = 0 if self.locked else 1
        L = self.R - self.e
        # inertia integrands are polynomials of degree <= 2 in s: 4 points are exact
        self.s_m, self.w_m = _gauss(0.0, L, 4)
        r0 = max(root_cutout, self.e)
        self.s_a, self.w_a = _gauss(r0 - self.e, L, n_aero) if r0 < self.R else (np.zeros(0), np.zeros(0))
        self.s_a0 = r0 - self.e
        self.n_aero = n_aero
        x, w = np.polynomial.legendre.leggauss(n_aero // 2)
        self._half_rule = (x, w, n_aero - n_aero // 2, *np.polynomial.legendre.leggauss(n_aero - n_aero // 2))

    def aero_points(self, env: BladeEnvironment, beta=None):
        """Aerodynamic quadrature points s and weights, (n_aero,) or S + (n_aero,).

        In forward flight the section loads have a kink (|U_T| U_T) at the reverse-flow
        boundary U_T = 0, r = -mu R sin psi on the retreating side. One Gauss rule straddling
        it converges slowly, so at each azimuth where the boundary lies inside the
        aerodynamic span the span is split there: n_aero/2 Gauss points on each side. The
        boundary is taken at s = -mu R sin psi - e (the hinge offset, small flapping and hub
        motion neglected: the residual kink offset is O(beta^2) of s). Elsewhere, and always
        in hover, the one rule of n_aero points is used."""
        mu = getattr(getattr(env.rotor, "inflow", None), "mu", 0.0)
        if mu == 0.0 or self.s_a.size == 0:
            return self.s_a, self.w_a
        psi = np.asarray(env.psi, dtype=float)
        s0, L = self.s_a0, self.R - self.e
        kink = -mu * self.R * np.sin(psi) - self.e
        if beta is not None:      # the flapped blade reaches the boundary at s cos(beta)
            kink = kink / np.cos(np.real(np.broadcast_to(beta, psi.shape)))
        split = (kink > s0 + 1e-9 * L) & (kink < L - 1e-9 * L)
        if not np.any(split):
            return self.s_a, self.w_a
        x1, w1, _, x2, w2 = self._half_rule
        k = np.where(split, kink, 0.5 * (s0 + L))[..., None]
        s_in = 0.5 * (k - s0) * x1 + 0.5 * (k + s0)
        w_in = 0.5 * (k - s0) * w1
        s_out = 0.5 * (L - k) * x2 + 0.5 * (L + k)
        w_out = 0.5 * (L - k) * w2
        s_split = np.concatenate([s_in, s_out], -1)
        w_split = np.concatenate([w_in, w_out], -1)
        sp = split[..., None]
        return (np.where(sp, s_split, self.s_a), np.where(sp, w_split, self.w_a))

    # -- flap-hinge moments of inertia, for users and tests ---------------------------
    @property
    def I_beta(self) -> float:
        """Flap inertia about the hinge, int m s^2 ds [kg m^2]."""
        return float(np.sum(self.w_m * self.m * self.s_m ** 2))

    @property
    def S_beta(self) -> float:
        """First moment about the hinge, int m s ds [kg m]."""
        return float(np.sum(self.w_m * self.m * self.s_m))

    # -- kinematics ----------------------------------------------------------------
    def _angles(self, q, qd, qdd, shape):
        if self.locked:
            z = np.zeros(shape)
            return z, z, z
        return q[..., 0], qd[..., 0], qdd[..., 0]

    def _points(self, beta, bd, bdd, s):
        """Positions, velocities, accelerations relative to R1 and the flap tangent, S + (G, 3)."""
        cb, sb = np.cos(beta)[..., None], np.sin(beta)[..., None]
        zero = 0.0 * cb * s
        r = np.stack([self.e + s * cb, zero, s * sb], -1)
        t = np.stack([-sb + zero, zero, cb + zero], -1)          # d r/d beta / s = z_B
        n = np.stack([-cb + zero, zero, -sb + zero], -1)         # d t/d beta
        sd = (s * bd[..., None])[..., None]
        rd = sd * t
        rdd = (s * bdd[..., None])[..., None] * t + (s * bd[..., None] ** 2)[..., None] * n
        return r, rd, rdd, t

    def _absolute_acceleration(self, r, rd, rdd, env):
        f = env.frame
        w = f.omega[..., None, :]
        wa = f.alpha[..., None, :]
        return (f.a_hub[..., None, :] + cross(wa, r) + cross(w, cross(w, r))
                + 2.0 * cross(w, rd) + rdd)

    def _aero(self, beta, bd, bdd, env: BladeEnvironment):
        """Section loads at the aerodynamic Gauss points: (r, t, F_y, F_z, M_x, y_B, x_B)."""
        rotor = env.rotor
        s_a, w_a = self.aero_points(env, beta)
        r, rd, _, t = self._points(beta, bd, bdd, s_a)
        f = env.frame
        w_frame = f.v_hub[..., None, :] + cross(f.omega[..., None, :], r)
        lam = rotor.inflow.local(env.lambda0, r[..., 0] / rotor.radius, env.psi[..., None])
        induced = np.zeros(np.broadcast_shapes(r.shape), dtype=np.result_type(r, lam))
        induced[..., 2] = -rotor.tip_speed * lam
        w = env.air[..., None, :] + induced - w_frame - rd        # air relative to the section
        yB = np.zeros_like(r)
        yB[..., 1] = 1.0
        U_T = -w[..., 1]
        U_P = -np.sum(w * t, -1)
        station = (self.e + s_a) / rotor.radius
        c = rotor.controls
        theta = c.root_pitch(env.psi)[..., None] + c.twist * station
        theta_dot = c.root_pitch_rate(env.psi, rotor.omega)[..., None] + 0.0 * station
        F_y, F_z, M_x = section_loads(U_T, U_P, theta, theta_dot, self.chord, rotor.density, rotor.airfoil)
        xB = cross(yB, t)
        return r, t, F_y, F_z, M_x, yB, xB, s_a, w_a

    # -- BladeModel interface -----------------------------------------------------------
    def residual(self, q, qd, qdd, env: BladeEnvironment):
        shape = np.shape(env.psi)
        beta, bd, bdd = self._angles(q, qd, qdd, shape)
        r_a, t_a, F_y, F_z, _, _, _, s_a, w_a = self._aero(beta, bd, bdd, env)
        thrust = np.sum(w_a * (F_z * t_a[..., 2]), -1)      # y_B has no z part
        if self.locked:
            return np.zeros(shape + (0,), dtype=np.result_type(thrust)), thrust
        r, rd, rdd, t = self._points(beta, bd, bdd, self.s_m)
        acc = self._absolute_acceleration(r, rd, rdd, env)
        inertia = np.sum(self.w_m * self.m * self.s_m * np.sum(acc * t, -1), -1)
        aero = np.sum(w_a * s_a * F_z, -1)
        R = inertia + self.k_beta * beta + self.c_beta * bd - aero
        return R[..., None], thrust

    def loads(self, q, qd, qdd, env: BladeEnvironment) -> BladeLoads:
        shape = np.shape(env.psi)
        beta, bd, bdd = self._angles(q, qd, qdd, shape)
        r_a, t_a, F_y, F_z, M_x, yB, xB, _, w_a = self._aero(beta, bd, bdd, env)
        f_a = F_y[..., None] * yB + F_z[..., None] * t_a
        r, rd, rdd, t = self._points(beta, bd, bdd, self.s_m)
        acc = self._absolute_acceleration(r, rd, rdd, env)
        wa = np.asarray(w_a)[..., None]
        wm = (self.w_m * self.m)[:, None]
        force = np.sum(wa * f_a, -2) - np.sum(wm * acc, -2)
        moment = (np.sum(wa * (cross(r_a, f_a) + M_x[..., None] * xB), -2)
                  - np.sum(wm * cross(r, acc), -2))
        return BladeLoads(force=np.real(force), moment=np.real(moment))

    def observables(self, q, qd, qdd, env: BladeEnvironment) -> dict:
        beta, _, _ = self._angles(q, qd, qdd, np.shape(env.psi))
        return {"flap": np.real(beta)}

    def initial_guess(self, env: BladeEnvironment) -> np.ndarray:
        return np.zeros(np.shape(env.psi) + (self.ndof,))
