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

from .kinematics import HubMotion, skew


def fe_blade(blade):
    """The FE blade behind a modal blade (its `full`), else the blade itself (an ElasticBlade's
    own `full` is its number of expanded DOFs, an int)."""
    full = getattr(blade, "full", None)
    return full if hasattr(full, "st") else blade


def blade_mass_distribution(blade, mean_pitch: float = 0.0):
    """(c (n, 3), m (n,), s1 (n, 3), S2 (n, 3, 3)): mass points of one undeformed blade in
    R1: base points c, masses m, first moments s1 = int d dm and second moments
    S2 = int d d^T dm of the section offsets d about c."""
    blade = fe_blade(blade)                                     # a modal blade: its full FE blade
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
    full = fe_blade(model.blade)                                # a modal blade: its full FE blade
    if hasattr(full, "st") and not full.st.root.free[2]:
        c = model.context.controls
        tw, _ = full.st.sections.twist(np.array(c.theta0_station * model.R))
        pitch = c.theta0 - float(tw)
    return rotor_inertia(model.blade, model.nb, pitch)



def effective_inertia(model, frequency: float | None = None, samples: int | None = None) -> np.ndarray:
    """The rotor's inertia about the hub centre as the hub feels it at circular frequency
    `frequency` (R0, real 6x6): M_rr minus what the blades' own DOFs take up,

        M_eff(w) = M_rr - sum_k D_k (M_bb - K_bb / w^2)^-1 C_k,

    for blade k linearized at q = 0 (the undeformed blades, rotating): M_bb = dR/dqdd, K_bb =
    dR/dq (elastic and centrifugal stiffness, complex step), C_k = dR/d[a; alpha] (the hub
    accelerations' inertial forces on its DOFs) and D_k = -d(hub loads)/dqdd_k. The blades'
    damping and Coriolis coupling and the frequency shift of the rotating frame (a fixed-frame
    in-plane motion at w is seen at w +- Omega on the blades) are left out: this is the
    known, fixed-frame approximation of the rotor's inertia (the split is exact whatever
    the matrix). w = None: the instantaneous (infinite-frequency) inertia, K_bb left out. A
    hinged or soft blade moves relative to the hub instead of following it (a uniform
    flap-hinged blade carries only 1/4 of its mass in a sudden vertical hub motion), so above
    the blade frequencies M_eff is much smaller than M_rr. The inertial terms are linear in
    the accelerations at q = 0, so differences of unit accelerations are exact. Averaged
    over `samples` azimuths in 1/N_b rev (default 1 for N_b >= 3, whose sum does not depend
    on the azimuth, else 8)."""
    from . import complex_step
    if samples is None:
        samples = 1 if model.nb >= 3 else 8
    blade, nb = model.blade, model.nb
    if frequency is None:       # the transient's blade (quasi-static DOFs: blade/quasi_static.py)
        blade = getattr(model, "transient_blade", blade)
    n = blade.ndof
    M = model_inertia(model)
    if n == 0:
        return M
    z = np.zeros((nb, n))
    out = np.zeros((6, 6))
    period = 2.0 * np.pi / (model.omega * nb)
    for t in np.arange(samples) * period / samples:
        def env_for(acc6):
            hub = HubMotion(np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), acc6[:3], acc6[3:])
            return model.environment(np.asarray(t), hub, 0.0)

        env0 = env_for(np.zeros(6))
        R0, _ = blade.residual(z, z, z, env0)
        L0 = model._loads_R0(z, z, z, env0)
        C = np.stack([blade.residual(z, z, z, env_for(e))[0] - R0 for e in np.eye(6)], -1)  # (nb, n, 6)
        Mbb = np.zeros((nb, n, n))
        D = np.zeros((nb, 6, n))
        for j in range(n):
            qdd = z.copy()
            qdd[:, j] = 1.0
            Mbb[:, :, j] = blade.residual(z, z, qdd, env0)[0] - R0
            for k in range(nb):
                qk = z.copy()
                qk[k, j] = 1.0
                D[k, :, j] = -(model._loads_R0(z, z, qk, env0) - L0)
        A = Mbb
        kept = np.arange(n)
        if frequency is not None:
            Kbb = complex_step.columns(lambda e: blade.residual(z + e, z, z, env0)[0], n)
            A = Mbb - Kbb / float(frequency) ** 2
        elif getattr(blade, "mask", None) is not None:
            # quasi-static DOFs carry no relative inertia: the instantaneous response is that
            # of the massive DOFs (the masked ones move with the hub, their mass in M_rr)
            kept = np.where(~blade.mask)[0]
        sub = np.ix_(kept, kept)
        out += M - sum(D[k][:, kept] @ np.linalg.solve(A[k][sub], C[k][kept]) for k in range(nb))
    out /= samples
    return 0.5 * (out + out.T)


def step_inertia(model, h: float | None = None, da: float = 1.0) -> np.ndarray:
    """The rotor's STEP-CONSISTENT inertia (docs/interface-inertia.md): minus the change of
    the hub loads at the end of one transient step of size h (the rotor's own
    generalized-alpha march, substeps included, the junction motion held over the step as
    in doStep) per unit junction acceleration held over that step, from the start of the
    march (blades at rest in the rotating frame, quasi-static equilibrium, hub still):

        M_step = -d hub_loads(t0 + h) / d a_junction,

    which for the linearized blade is M_rr - D (M_bb + gamma' h C_bb + beta' h^2 K_bb)^-1 C
    with the integrator's own coefficients (the Newton matrix of transient.py) and every
    term of the model (aerodynamic damping, centrifugal stiffness, inflow). An explicit
    coupling at that step sees exactly this inertia within one step; the instantaneous one
    (h -> 0) misses what the blades' damping and stiffness carry within a step. Central
    differences of +-da (m/s^2, rad/s^2); the result is symmetrized (the fuselage carries a
    symmetric mass). h None: one rotor step, 2 pi / (Omega solver.steps_per_rev)."""
    if h is None or h <= 0:
        h = 2.0 * np.pi / (model.omega * model.p["solver.steps_per_rev"])
    saved = model.transient
    still = HubMotion.still()
    model.start_transient(0.0, hub=still)
    start = {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in model.transient.items()}

    def loads(acc6):
        model.transient = {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in start.items()}
        hub = HubMotion(np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), acc6[:3], acc6[3:])
        model.step_transient(0.0, h, hub)
        return model.transient_outputs(hub)["loads"]

    try:
        out = np.stack([-(loads(da * e) - loads(-da * e)) / (2.0 * da) for e in np.eye(6)], -1)
    finally:
        model.transient = saved
    return 0.5 * (out + out.T)


def instantaneous_damping(model, eps: float = 1e-6) -> np.ndarray:
    """The rotor's INSTANTANEOUS DAMPING at the hub centre, C_inf (R0, symmetric 6x6;
    docs/interface-inertia.md, elastic blades in Jacobi): the s^1 coefficient of the
    high-frequency expansion of the hub impedance Z(s) (hub loads = -Z(s) u_junction),

        Z(s) = s^2 M_inst + s C_inf + O(1),

    of the blades linearized at the transient march's start state (quasi-static equilibrium,
    hub still; the transient's blade, quasi-static DOFs included). For blade k with the blade
    equations Cm qdd + B qd + A q = -(Ra a + Rv v) (the hub's acceleration and velocity
    forcing, R = dR/d.) and its loads L = Pa a + Pv v + La qdd + Lv qd + ...:
    q = -(s^2 Cm + s B + A)^-1 (s^2 Ra + s Rv) u, expanded in 1/s with Mi = Cm^-1,

        M_inst = -(Pa - La Mi Ra),
        C_inf  = -(Pv - La Mi Rv - Lv Mi Ra + La Mi B Mi Ra),

    summed over the blades. It is what the hub feels within a step from what the blades'
    inertia holds still while the hub moves: the root dampers (the lag damper of a soft
    in-plane rotor: about 3 c_lag in yaw), the aerodynamic damping. An explicit Jacobi
    coupling fed this damping with a step's delay on a light hub (the shipped rotor's lag
    dampers, 7500 N m s/rad against the hub's 4 kg m^2: c h / J = 4.6 at 64 steps/rev)
    grows; carried by the fuselage (implicitly, junction.damping.*) it does not. Any
    constant matrix moved leaves the coupled equations unchanged (the exchanged loads carry
    + C v_junction), so the approximations (frozen at t = 0, fixed frame, symmetrized,
    forward differences of step eps) only change how stable the explicit march is. The
    instantaneous inertia M_inst from the same expansion is effective_inertia(model, None)."""
    blade, nb = model.transient_blade, model.nb
    n = blade.ndof
    if n == 0:
        return np.zeros((6, 6))
    saved = model.transient
    model.start_transient(0.0, hub=HubMotion.still())
    q0, lam = model.transient["q"].copy(), model.transient["lambda0"]
    model.transient = saved
    z = np.zeros((nb, n))
    keep = ~np.asarray(getattr(blade, "mask", np.zeros(n, bool)), bool)

    def rl(qd, qdd, vel6=np.zeros(6), acc6=np.zeros(6)):
        hub = HubMotion(np.zeros(3), np.zeros(3), vel6[:3], vel6[3:], acc6[:3], acc6[3:])
        env = model.environment(np.asarray(0.0), hub, lam)
        return np.real(blade.residual(q0, qd, qdd, env)[0]), model._loads_R0(q0, qd, qdd, env, blade)

    R0, L0 = rl(z, z)
    Rv = np.stack([(rl(z, z, vel6=eps * e)[0] - R0) / eps for e in np.eye(6)], -1)     # (nb, n, 6)
    Ra = np.stack([(rl(z, z, acc6=eps * e)[0] - R0) / eps for e in np.eye(6)], -1)
    Pv = np.stack([(rl(z, z, vel6=eps * e)[1] - L0) / eps for e in np.eye(6)], -1)      # (6, 6)
    env0 = model.environment(np.asarray(0.0), HubMotion.still(), lam)
    out = -Pv
    for k in range(nb):
        if hasattr(blade, "jacobians"):
            blocks = blade.jacobians(q0, z, z, env0)[0]
            B, Cm = blocks[1][k], blocks[2][k]
        else:
            from . import complex_step
            B = complex_step.columns(lambda e: blade.residual(q0, z + e, z, env0)[0], n)[k]
            Cm = complex_step.columns(lambda e: blade.residual(q0, z, z + e, env0)[0], n)[k]
        La, Lv = np.zeros((6, n)), np.zeros((6, n))
        for j in range(n):
            d = z.copy()
            d[k, j] = eps
            Lv[:, j] = (rl(d, z)[1] - L0) / eps
            La[:, j] = (rl(z, d)[1] - L0) / eps
        kk = np.where(keep)[0]
        Mi = np.zeros((n, n))
        Mi[np.ix_(kk, kk)] = np.linalg.inv(Cm[np.ix_(kk, kk)])
        out = out + La @ Mi @ Rv[k] + Lv @ Mi @ Ra[k] - La @ Mi @ B @ Mi @ Ra[k]
    return 0.5 * (out + out.T)


def _loads_per_blade(model, blade, q, qd, qdd, env) -> np.ndarray:
    """(nb, 6) hub loads of each blade in R0 (model._loads_R0 before the sum over blades)."""
    L = blade.loads(q, qd, qdd, env)
    E = env.frame.E
    F = np.einsum("...ij,...j->...i", E, L.force)
    M = np.einsum("...ij,...j->...i", E, L.moment)
    return np.real(np.concatenate([F, M], axis=-1))


def current_inertia(model, hub: HubMotion) -> np.ndarray:
    """The rotor's instantaneous inertia about the hub centre AT THE CURRENT TRANSIENT STATE
    (hub.inertia_model = "current"; docs/interface-inertia.md, forward flight): at the march's
    state (t, q, qd, qdd, lambda0) and the hub motion `hub` (the junction input held over the
    last step), with blade k's equations Cm_k qdd + Ra_k a + (terms without acceleration) = 0
    and its hub loads L_k = Pa_k a + La_k qdd + ...,

        M(q) = -sum_k (Pa_k - La_k Cm_k^-1 Ra_k),

    the effective_inertia(model, None) / instantaneous_damping expansion's s^2 term, but at
    the flapped (deformed) blades instead of q = 0 / the start state: a hinged blade's inertia
    about the hub changes around the revolution in forward flight (its 1/rev flapping tilts
    the blades' mass out of the disc plane: roll-yaw products). The blade equations and the
    loads are linear in the accelerations (qdd, a, alpha), so unit differences about the
    current state are exact (no step-size error). Quasi-static DOFs (the transient blade's
    mask) carry no relative inertia and are left out of Cm, as in instantaneous_damping.
    Cost: 8 + ndof evaluations of the blade residual and loads (all blades at once)."""
    st = model.transient
    blade, nb = model.transient_blade, model.nb
    q, qd, qdd = st["q"], st["qd"], st["qdd"]
    n = blade.ndof

    def env_for(acc6):
        h = HubMotion(hub.disp, hub.rot, hub.vel, hub.rot_rate, np.asarray(hub.acc) + acc6[:3],
                      np.asarray(hub.rot_acc) + acc6[3:])
        return model.environment(np.asarray(st["t"]), h, st["lambda0"])

    env0 = env_for(np.zeros(6))
    R0 = np.real(blade.residual(q, qd, qdd, env0)[0])             # (nb, n)
    L0 = _loads_per_blade(model, blade, q, qd, qdd, env0)          # (nb, 6)
    Ra = np.zeros((nb, n, 6))
    Pa = np.zeros((nb, 6, 6))
    for j, e in enumerate(np.eye(6)):
        env = env_for(e)
        Ra[:, :, j] = np.real(blade.residual(q, qd, qdd, env)[0]) - R0
        Pa[:, :, j] = _loads_per_blade(model, blade, q, qd, qdd, env) - L0
    out = -np.sum(Pa, 0)
    if n:
        Cm = np.zeros((nb, n, n))
        La = np.zeros((nb, 6, n))
        for j in range(n):          # blade k's residual and loads depend on its own DOFs only
            d = qdd.copy()
            d[:, j] += 1.0
            Cm[:, :, j] = np.real(blade.residual(q, qd, d, env0)[0]) - R0
            La[:, :, j] = _loads_per_blade(model, blade, q, qd, d, env0) - L0
        mask = getattr(blade, "mask", None)
        kk = np.arange(n) if mask is None else np.where(~np.asarray(mask, bool))[0]
        sub = np.ix_(kk, kk)
        for k in range(nb):
            out = out + La[k][:, kk] @ np.linalg.solve(Cm[k][sub], Ra[k][kk])
    return 0.5 * (out + out.T)
