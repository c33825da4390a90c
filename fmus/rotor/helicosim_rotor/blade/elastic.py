"""Finite-element elastic blade for the rotor solvers (BladeModel interface of base.py).

Xiong & Yu eq. (30) for one blade discretized with the 15-dof elements (shape.py, strain_energy.py,
inertia.py) and the root DOFs q16-q18:
    R = Q^T + Q^I (eqs. 12, 17: inertia in the moving frame R1)
      + Q^E (eq. 6: strain energy)
      + Q^C (root springs/dampers, control-system pitch stiffness)
      - Q^A (eqs. 25-26: quasi-steady aerodynamics, Gauss-integrated along the blade).
Aerodynamics (section 2.6, Appendix F) use the shared section function of
aero/quasi_steady.py (eqs. 21-24) with:
- section frame B = the deformed section frame (e_eta, e_xi of eq. 8) rotated back
  about the deformed tangent by the total geometric pitch alpha = theta_p + theta + phi
  (Appendix F), so that alpha is the section pitch relative to B and includes the
  elastic twist phi;
- air velocity relative to the elastic axis (assumed to coincide with the airfoil's
  pitch axis): free stream + induced inflow - hub velocity - w x r0 - r0_dot
  (Appendix F, with the blade-motion velocities r0_dot);
- virtual work: section force (F_y y_B + F_z z_B) . d r0/d q + M_x d alpha/d q (eq. 25).
Aero damping and stiffness (eqs. 27-28) are part of the exact linearization of R.

DOFs (ndof = free DOFs only): the free root DOFs among (beta, zeta, theta_p) in
that order, then the elastic DOFs of BladeStructure (node 0 clamped). A locked flap
or lag is 0; a locked pitch follows the control pitch
    theta_c(psi) = theta0 - theta_b(theta0_station R) + theta1c cos psi + theta1s sin psi
(theta_b the built-in twist), which is also the reference of the pitch spring
when pitch is free.

Observables: flap = precone + beta, lag = zeta, pitch = theta_p (pitch-bearing
angle, control included); tip_/mid_flap = w, tip_/mid_lag = v (elastic
displacements [m] in the blade frame carried by the root rotations, i.e. relative
to the undeformed blade at the same root angles; +w toward +z (flap up), +v toward
the leading edge), at the tip and at mid-span of the elastic blade (x = L/2);
*_acc their second time derivatives [m/s^2]; tip_twist = phi at the tip [rad].
"""
from __future__ import annotations

import numpy as np

from .. import complex_step
from ..aero.quasi_steady import section_loads
from .base import BladeEnvironment, BladeLoads
from .config import collective_pitch, structure_from_params
from .hinge_chain import point_kinematics, project, root_kinematics, section_kinematics
from .inertia import _absolute, inertial_density, inertial_mass_density, inertial_resultants
from .linearization import chain_points, point_tangents
from ..fmi import InputError
from .section import SOURCE
from .shape import interpolation_matrices, local_variables
from .strain_energy import elastic_forces
from .structure import BladeStructure

ROOT_DOF_NAMES = ("flap", "lag", "pitch")
# aerodynamic Gauss points per element: the integrand has a kink at the edge of the
# reverse-flow region (|U_T|), so it is integrated with more points than the structure
DEFAULT_AERO_POINTS = 6


class ElasticBlade:
    """Elastic finite-element blade with root flap/lag/pitch DOFs (free, sprung, damped or locked)."""

    observable_names = ("flap", "lag", "pitch", "tip_flap", "tip_lag", "mid_flap", "mid_lag",
                        "tip_flap_acc", "tip_lag_acc", "mid_flap_acc", "mid_lag_acc", "tip_twist",
                        "tip_flap_acc_abs", "tip_lag_acc_abs", "mid_flap_acc_abs", "mid_lag_acc_abs")

    def __init__(self, structure: BladeStructure, *, chord: float, root_cutout: float = 0.0,
                 aero_points: int = DEFAULT_AERO_POINTS):
        self.st = st = structure
        self.R = st.radius
        self.full = st.ndof
        self.free_idx = np.where(st.free)[0]
        self.ndof = int(self.free_idx.size)
        self.dof_names = tuple(f"{st.dof_fields[i]}@{st.dof_x[i]:.4g}" if i >= 3 else
                               ROOT_DOF_NAMES[i] for i in self.free_idx)
        self.P = np.zeros((self.full, self.ndof))
        self.P[self.free_idx, np.arange(self.ndof)] = 1.0
        self.default_chord = float(chord)
        self.root_cutout = float(root_cutout)
        self.split_reverse_flow = True        # aero_rule; False: one rule per element (for tests)
        self._aero_points(aero_points)
        self._observation_points()
        # generalized-force scale: centrifugal flap moment of 1 rad for rotations and
        # moments, and the matching force m R^2 for displacement DOFs
        m = float(np.mean(st.sec.mass))
        rot = np.array([f not in ("u", "v", "w", "u3", "u4") for f in st.dof_fields])
        self._scale_full = np.where(rot, m * self.R ** 3 / 3.0, m * self.R ** 2)
        self.omega_hint = None

    @classmethod
    def from_parameters(cls, p: dict) -> "ElasticBlade":
        st = structure_from_params(p)
        # parameter ranges are checked once, by the rotor's schema (parameters.py)
        n_aero = p.get("rotor.blade.aero_points", DEFAULT_AERO_POINTS)
        blade = cls(st, chord=float(p.get("rotor.blade.chord", 0.0) or 0.0),
                    root_cutout=float(p.get("rotor.root_cutout", 0.0) or 0.0), aero_points=int(n_aero))
        blade.omega_hint = float(p.get("rotor.omega", 0.0) or 0.0) or None
        n_modes = p.get("rotor.blade.modes", 0)
        if isinstance(n_modes, bool) or int(n_modes) != n_modes or not 0 <= int(n_modes) <= blade.ndof:
            raise InputError(SOURCE, "rotor.blade.modes", f"must be an integer in 0..{blade.ndof}, got {n_modes!r}")
        if int(n_modes) > 0:
            from .modal import ModalElasticBlade
            return ModalElasticBlade(blade, int(n_modes), float(p.get("rotor.omega", 0.0)),
                                     collective_pitch(p, st.sections))
        return blade

    # -- set-up ----------------------------------------------------------------------------
    def _aero_points(self, n):
        st = self.st
        xc = max(self.root_cutout - st.attach, 0.0)
        sg, wg = np.polynomial.legendre.leggauss(n)
        xa, xb = st.nodes[:-1], st.nodes[1:]
        a = np.clip(np.maximum(xa, xc), xa, xb)
        half = 0.5 * (xb - a)
        x = a[:, None] + half[:, None] * (1.0 + sg)
        self.xa_pts = x
        self.wa = half[:, None] * wg                       # zero for elements inboard of the cutout
        self.Nk_a, self.theta_a, self.chord_a = self._aero_point_data(x)
        self._aero_start = a
        # the reverse-flow split (aero_rule): n // 2 points inboard of the boundary, the rest outboard
        self._half_rules = (np.polynomial.legendre.leggauss(n // 2),
                            np.polynomial.legendre.leggauss(n - n // 2))
        self._rule_cache = None

    def _aero_point_data(self, x):
        """Nk (..., e, g, 9, 18), built-in pitch and chord (..., e, g) at aerodynamic points x (..., e, g)."""
        st = self.st
        xa = st.nodes[:-1]
        s_el = 2.0 * (x - xa[:, None]) / st.le[:, None] - 1.0
        lead = s_el.shape[:-2]
        n_el, n_g = s_el.shape[-2:]
        Nk, _ = interpolation_matrices(s_el.reshape(-1, n_g), np.tile(st.le, int(np.prod(lead, dtype=int))))
        Nk = Nk.reshape(lead + (n_el, n_g) + Nk.shape[-2:])
        sec = st.sections.at(st.attach + x)
        ch = np.asarray(sec.chord)
        return Nk, np.asarray(sec.theta), np.where(ch > 0, ch, self.default_chord)

    def aero_rule(self, env: BladeEnvironment):
        """Aerodynamic quadrature (x, w, Nk, theta, chord) at the samples of env.

        In forward flight the section loads have a kink (|U_T| U_T) at the reverse-flow
        boundary U_T = 0, r = -mu R sin psi on the retreating side, and one Gauss rule across
        it converges slowly. At each azimuth the element that contains the boundary is split
        there: n // 2 Gauss points inboard of it, the rest outboard (the rigid blade's rule,
        rigid.py). The boundary is taken on the undeformed blade, x = -mu R sin psi - attach
        (x from the attachment; root angles, elastic deflection and hub motion neglected: the
        residual offset of the kink is O(beta^2, zeta^2) of r). In hover, and at azimuths where
        the boundary lies outside the aerodynamic span, the fixed rule (shapes (e, g)) is
        returned; otherwise arrays with the sample axes of env.psi in front."""
        fixed = (self.xa_pts, self.wa, self.Nk_a, self.theta_a, self.chord_a)
        mu = float(getattr(getattr(env.rotor, "inflow", None), "mu", 0.0) or 0.0)
        if mu == 0.0 or not self.split_reverse_flow:
            return fixed
        psi = np.real(np.asarray(env.psi)).astype(float)
        key = (mu, psi.shape, psi.tobytes())
        if self._rule_cache is not None and self._rule_cache[0] == key:
            return self._rule_cache[1]
        st = self.st
        a, b = self._aero_start, st.nodes[1:]
        kink = (-mu * self.R * np.sin(psi) - st.attach)[..., None]          # S + (1,)
        tol = 1e-9 * st.length
        split = (kink > a + tol) & (kink < b - tol)                           # S + (e,)
        if not np.any(split):
            rule = fixed
        else:
            (x1, w1), (x2, w2) = self._half_rules
            k = np.where(split, kink, 0.5 * (a + b))[..., None]
            x_in = a[:, None] + 0.5 * (k - a[:, None]) * (1.0 + x1)
            w_in = 0.5 * (k - a[:, None]) * w1
            x_out = k + 0.5 * (b[:, None] - k) * (1.0 + x2)
            w_out = 0.5 * (b[:, None] - k) * w2
            sp = split[..., None]
            x = np.where(sp, np.concatenate([x_in, x_out], -1), self.xa_pts)
            w = np.where(sp, np.concatenate([w_in, w_out], -1), self.wa)
            Nk, theta, chord = self._aero_point_data(x)
            rule = (x, w, Nk, theta, chord)
        self._rule_cache = (key, rule)
        return rule

    def _observation_points(self):
        st = self.st
        x = np.array([st.length, 0.5 * st.length])
        e = np.minimum(np.searchsorted(st.nodes, x, side="right") - 1, st.n_el - 1)
        s = 2.0 * (x - st.nodes[e]) / st.le[e] - 1.0
        self.obs_el = e
        self.obs_x = x
        self.obs_theta = st.sections.at(st.attach + x).theta
        self.obs_N = np.stack([interpolation_matrices(np.array([s[k]]), st.le[e[k]:e[k] + 1])[0][0, 0]
                               for k in range(2)])            # (2, 9, 18)

    # -- controls and DOF expansion ----------------------------------------------------------
    def control_pitch(self, env: BladeEnvironment):
        """theta_c and its first two time derivatives at the samples."""
        c = env.rotor.controls
        Om = env.rotor.omega
        tw, _ = self.st.sections.twist(np.array(c.theta0_station * self.R))
        psi = env.psi
        cs, sn = np.cos(psi), np.sin(psi)
        th = c.theta0 - float(tw) + c.theta1c * cs + c.theta1s * sn
        thd = Om * (-c.theta1c * sn + c.theta1s * cs)
        thdd = -Om * Om * (c.theta1c * cs + c.theta1s * sn)
        return th, thd, thdd

    def expand(self, q, qd, qdd, env: BladeEnvironment):
        """Full DOF vectors (locked root DOFs prescribed) from the free ones."""
        shape = np.shape(env.psi)
        qf = np.asarray(q) @ self.P.T
        qdf = np.asarray(qd) @ self.P.T
        qddf = np.asarray(qdd) @ self.P.T
        qf, qdf, qddf = (np.broadcast_to(a, shape + (self.full,)).copy() for a in (qf, qdf, qddf))
        if not self.st.root.free[2]:
            th, thd, thdd = self.control_pitch(env)
            qf[..., 2] = qf[..., 2] + th
            qdf[..., 2] = qdf[..., 2] + thd
            qddf[..., 2] = qddf[..., 2] + thdd
        return qf, qdf, qddf

    # -- element-level terms -------------------------------------------------------------------
    def _env_arrays(self, env: BladeEnvironment, extra: bool):
        f = env.frame
        arrs = [np.asarray(f.omega), np.asarray(f.alpha), np.asarray(f.a_hub), np.asarray(f.v_hub),
                np.asarray(env.air)]
        psi = np.asarray(env.psi)
        if extra:
            arrs = [a[..., None, :] for a in arrs]
            psi = psi[..., None]
        return arrs, psi

    def _aero_density(self, ev, ed, edd, rv, rd, rdd, env: BladeEnvironment, extra=False, rule=None):
        """Aerodynamic virtual work per local variable (..., e, g, 9) and thrust density (..., e, g)
        at the aerodynamic points (eqs. 21-25 with Appendix F) of `rule` (aero_rule)."""
        st = self.st
        (w, _, _, vh, air), psi = self._env_arrays(env, extra)
        x, _, _, theta, chord = self.aero_rule(env) if rule is None else rule
        if extra and np.ndim(x) > 2:      # sample-dependent points: the perturbation axis before (e, g)
            x, theta, chord = (a[..., None, :, :] for a in (x, theta, chord))
        root = root_kinematics(rv, rd, rdd, st.root.geometry)
        r0j, eej, exj, geo = section_kinematics(ev, ed, edd, x, theta, root, jacobian=False)
        fA, M_x, r0, yB, zB = self._section_air_loads(ev, ed, rv, rd, r0j, eej, exj, w, vh, air, psi, env,
                                                      theta, chord)
        Qa = project(fA, None, None, geo)
        Qa[..., 5] = Qa[..., 5] + M_x
        Qa[..., 8] = Qa[..., 8] + M_x
        return Qa, fA[..., 2]

    def _section_air_loads(self, ev, ed, rv, rd, r0j, eej, exj, w, vh, air, psi, env, theta, chord):
        rotor = env.rotor
        r0, r0d = r0j[0], r0j[1]
        ee, ex = eej[0], exj[0]
        alpha = rv[..., None, None, 2] + theta + ev[..., 5]
        alpha_d = rd[..., None, None, 2] + ed[..., 5]
        ca, sa = np.cos(alpha)[..., None], np.sin(alpha)[..., None]
        yB = ca * ee - sa * ex
        zB = sa * ee + ca * ex
        wv = w[..., None, None, :]
        w_frame = vh[..., None, None, :] + np.cross(wv, r0)
        lam = rotor.inflow.local(env.lambda0, r0[..., 0] / rotor.radius, psi[..., None, None])
        wrel = air[..., None, None, :] - w_frame - r0d
        wrel = wrel + np.stack([0.0 * lam, 0.0 * lam, -rotor.tip_speed * lam], -1)
        U_T = -np.sum(wrel * yB, -1)
        U_P = -np.sum(wrel * zB, -1)
        F_y, F_z, M_x = section_loads(U_T, U_P, alpha, alpha_d, chord, rotor.density, rotor.airfoil)
        fA = F_y[..., None] * yB + F_z[..., None] * zB
        return fA, M_x, r0, yB, zB

    def _aero_resultants(self, qe, qde, qdde, env):
        st = self.st
        (w, _, _, vh, air), psi = self._env_arrays(env, False)
        x, wq, Nk, theta, chord = self.aero_rule(env)
        ev, ed, edd, rv, rd, rdd = local_variables(qe, qde, qdde, Nk)
        root = root_kinematics(rv, rd, rdd, st.root.geometry)
        r0j, eej, exj, _ = section_kinematics(ev, ed, edd, x, theta, root, jacobian=False)
        fA, M_x, r0, yB, zB = self._section_air_loads(ev, ed, rv, rd, r0j, eej, exj, w, vh, air, psi, env,
                                                      theta, chord)
        xB = np.cross(yB, zB)
        wa = wq[..., None]
        return (np.sum(wa * fA, axis=(-3, -2)),
                np.sum(wa * (np.cross(r0, fA) + M_x[..., None] * xB), axis=(-3, -2)))

    def _inertial_density(self, ev, ed, edd, rv, rd, rdd, env, extra=False):
        st = self.st
        (w, wa, ah, _, _), _ = self._env_arrays(env, extra)
        return inertial_density(ev, ed, edd, rv, rd, rdd, st.x_g, st.sec, st.root.geometry, w, wa, ah)[0], None

    def _aero_on(self, env):
        return env.rotor.density != 0.0 and np.any(self.wa > 0)

    def _element_residual(self, qe, qde, qdde, env):
        st = self.st
        f, _ = self._inertial_density(*local_variables(qe, qde, qdde, st.Nk), env)
        Q = np.einsum("...ega,egai->...ei", f * st.wdet[..., None], st.Nk)
        Qel, _ = elastic_forces(qe, st.B, st.wdet, st.sec, tangent=False)
        Q = Q + Qel
        if self._aero_on(env):
            rule = self.aero_rule(env)
            _, wq, Nk = rule[:3]
            fa, t = self._aero_density(*local_variables(qe, qde, qdde, Nk), env, rule=rule)
            Q = Q - np.einsum("...ega,...egai->...ei", fa * wq[..., None], Nk)
            Te = np.sum(wq * t, -1)
        else:
            Te = 0.0 * Q[..., 0]
        return Q, Te

    def _root_forces(self, qf, qdf, env):
        root = self.st.root
        k, c = np.asarray(root.stiffness), np.asarray(root.damping)
        ref = 0.0 * qf[..., :3]
        refd = 0.0 * qf[..., :3]
        if root.free[2]:
            th, thd, _ = self.control_pitch(env)
            ref[..., 2] = ref[..., 2] + th
            refd[..., 2] = refd[..., 2] + thd
        return k * (qf[..., :3] - ref) + c * (qdf[..., :3] - refd)

    # -- BladeModel interface -------------------------------------------------------------------
    def residual(self, q, qd, qdd, env: BladeEnvironment):
        st = self.st
        qf, qdf, qddf = self.expand(q, qd, qdd, env)
        Re, Te = self._element_residual(st.gather(qf), st.gather(qdf), st.gather(qddf), env)
        R = st.scatter(Re)
        R[..., :3] = R[..., :3] + self._root_forces(qf, qdf, env)
        return R[..., self.free_idx], np.sum(Te, -1)

    def jacobians(self, q, qd, qdd, env: BladeEnvironment):
        """Exact linearization in the layout of periodic.PeriodicProblem.linearize:
        ([dR/dq, dR/dqd, dR/dqdd], [dT/dq, dT/dqd, dT/dqdd], dR/dlambda0, dT/dlambda0),
        shapes S + (n, n), S + (n,), S + (n,), S (T: thrust). Elastic part analytic (eq. 7);
        inertial and aerodynamic parts by complex step on the 9 local variables at each
        point (exact to round-off), chained through the shape functions."""
        st = self.st
        qf, qdf, qddf = self.expand(np.real(q), np.real(qd), np.real(qdd), env)
        qe, qde, qdde = st.gather(qf), st.gather(qdf), st.gather(qddf)
        lv = local_variables(qe, qde, qdde, st.Nk)
        Din, _ = point_tangents(lambda *a: self._inertial_density(*a[:6], env, a[6]), *lv, which=(0, 1))
        Din[2] = inertial_mass_density(lv[0], lv[3], st.x_g, st.sec, st.root.geometry)
        Ke = [chain_points(D, st.Nk, st.wdet) for D in Din]
        Ke[0] = Ke[0] + elastic_forces(qe, st.B, st.wdet, st.sec, tangent=True)[1]
        Te = [None, None, None]
        aero = self._aero_on(env)
        if aero:
            rule = self.aero_rule(env)
            _, wq, Nk = rule[:3]
            Da, Ta = point_tangents(lambda *a: self._aero_density(*a[:6], env, a[6], rule=rule),
                                    *local_variables(qe, qde, qdde, Nk), which=(0, 1))
            Te[2] = 0.0 * Ke[0][..., 0, :]          # quasi-steady aerodynamics: no acceleration terms
            for k in range(2):
                Ke[k] = Ke[k] - chain_points(Da[k], Nk, wq)
                Te[k] = np.sum(np.matmul((Ta[k] * wq[..., None])[..., None, :], Nk)[..., 0, :], -2)
        fi = self.free_idx
        blocks, tblocks = [], []
        for k in range(3):
            K = st.assemble(Ke[k])
            if k == 0:
                K[..., [0, 1, 2], [0, 1, 2]] += np.asarray(st.root.stiffness)
            elif k == 1:
                K[..., [0, 1, 2], [0, 1, 2]] += np.asarray(st.root.damping)
            blocks.append(K[..., fi[:, None], fi[None, :]])
            if aero:
                tblocks.append(np.einsum("...ej,ejd->...d", Te[k], st.A)[..., fi])
            else:
                tblocks.append(np.zeros(np.shape(env.psi) + (self.ndof,)))
        h = complex_step.H
        if aero:
            lam = env.lambda0
            env.lambda0 = lam + 1j * h
            try:
                Re, Tl = self._element_residual(qe, qde, qdde, env)
            finally:
                env.lambda0 = lam
            dR = st.scatter(np.imag(Re) / h)[..., fi]
            dT = np.sum(np.imag(Tl) / h, -1)
        else:
            dR = np.zeros(np.shape(env.psi) + (self.ndof,))
            dT = np.zeros(np.shape(env.psi))
        return blocks, tblocks, dR, dT

    @property
    def residual_scale(self):
        return self._scale_full[self.free_idx] * (self.omega_hint or 1.0) ** 2

    def loads(self, q, qd, qdd, env: BladeEnvironment) -> BladeLoads:
        st = self.st
        qf, qdf, qddf = self.expand(q, qd, qdd, env)
        qe, qde, qdde = st.gather(qf), st.gather(qdf), st.gather(qddf)
        (w, wa, ah, _, _), _ = self._env_arrays(env, False)
        Fi, Mi = inertial_resultants(qe, qde, qdde, st.Nk, st.wdet, st.x_g, st.sec, st.root.geometry, w, wa, ah)
        if self._aero_on(env):
            Fa, Ma = self._aero_resultants(qe, qde, qdde, env)
        else:
            Fa, Ma = 0.0 * Fi, 0.0 * Mi
        return BladeLoads(force=np.real(Fa - Fi), moment=np.real(Ma - Mi))

    def observables(self, q, qd, qdd, env: BladeEnvironment) -> dict:
        st = self.st
        qf, qdf, qddf = self.expand(q, qd, qdd, env)
        qf, qdf, qddf = np.real(qf), np.real(qdf), np.real(qddf)
        out = {"flap": st.root.geometry.precone + qf[..., 0], "lag": qf[..., 1], "pitch": qf[..., 2]}
        (w, wa, ah, _, _), _ = self._env_arrays(env, False)
        for k, where in enumerate(("tip", "mid")):
            e = self.obs_el[k]
            N = self.obs_N[k]
            loc = np.einsum("ai,...i->...a", N, st.gather(qf)[..., e, :])
            acc = np.einsum("ai,...i->...a", N, st.gather(qddf)[..., e, :])
            out[f"{where}_flap"] = loc[..., 2]
            out[f"{where}_lag"] = loc[..., 1]
            out[f"{where}_flap_acc"] = acc[..., 2]
            out[f"{where}_lag_acc"] = acc[..., 1]
            # absolute (inertial) acceleration of the elastic-axis point, components along the
            # blade's rotating hub frame R1 (z up the shaft, y in the disk plane toward the
            # leading edge): the point chain of eq. 8 with the root hinges, plus the frame's
            # rotation, Coriolis and the hub acceleration (inertia.py, eq. 16)
            jets = [np.einsum("ai,...i->...a", N, st.gather(a)[..., e, :]) for a in (qf, qdf, qddf)]
            r0, _, _ = point_kinematics(*jets, self.obs_x[k], self.obs_theta[k], st.root.geometry)
            a_abs = np.real(_absolute(r0, np.real(w), np.real(wa), np.real(ah)))
            out[f"{where}_flap_acc_abs"] = a_abs[..., 2]
            out[f"{where}_lag_acc_abs"] = a_abs[..., 1]
            if where == "tip":
                out["tip_twist"] = loc[..., 5]
        return out

    def initial_guess(self, env: BladeEnvironment) -> np.ndarray:
        """The steady deformed state in vacuum at the collective pitch, at every sample."""
        Om = env.rotor.omega
        self.omega_hint = Om
        th, _, _ = self.control_pitch(env)
        st = self.st.steady_state(Om, pitch_control=float(np.mean(th)))
        q = st.q[self.free_idx] if st.success else np.zeros(self.ndof)
        return np.broadcast_to(q, np.shape(env.psi) + (self.ndof,)).copy()
