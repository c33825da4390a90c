"""Example 2 of Xiong & Yu (section 4, Example 2, Figs. 8-9): the "simple nonlinear
periodic system" of their Ref. [28], a beam under a periodic transverse and axial load.

Data (paper, section 4): EI = 3.7201e5 N m^2, m = 6.8244 kg/m, L = 3.048 m, "elasticity
ratio" Kt = 8.6123e6 N/m, F(t) = F1 + F2 sin(Omega1 t + phi_t) with F1 = phi_t = 0,
F2 = 1.3348e6 N, Omega1 = 281.13 rad/s; Np(t) = Np1 + Np2 sin(Omega2 t + phi_a) with
Np1 = phi_a = 0, Np2 = 1.5808e5 N, Omega2 = 281.13 rad/s. "A four element model of a
beam with five nodes" gives the lateral deflection at mid-span (Fig. 9). Fig. 8 (the
sketch) is missing from the text, so the system is reconstructed here.

Interpretation (the reasoning):
- The setting resembles the axially restrained hinged beams of the incremental-harmonic-
  balance literature (the text does not identify Ref. [28] further): the only
  nonlinearity such a beam has is the membrane stretching that a transverse deflection
  causes when the ends cannot approach each other freely, and Kt (a force per length)
  is the axial spring that restrains them. So: hinged-hinged beam (w = 0 at both ends,
  slopes free), axially fixed at x = 0 (u = 0), its x = L end on an axial spring Kt
  (force -Kt u(L)); F(t) is a point load at mid-span (the output is the mid-span
  deflection, and a "transverse load" in N is a point load); Np(t) acts at x = L along
  the undeformed axis (fixed direction), positive in COMPRESSION (the dynamic-stability
  convention for an axial load): the generalized force on u(L) is -Np(t).
- EA is not given (the reference beam is axially inextensible): EA = 1e12 N, so the
  axial flexibility is the spring, N = (Kt Delta - Np)/(1 + Kt L/EA) with Delta the end
  shortening; the tests measure its effect on the answer (EA 1e12 -> 1e14 N: 2.9e-5 of
  the mid-span amplitude, < 1e-4; 1e11 N would give ~2.7e-4).
- Axial inertia is included (consistent mass of the cubic u interpolation). It is NOT
  a small effect here: with EA ~ rigid, u(L) ~ -Delta moves between ~0 and -0.4 m,
  mostly at 2 Omega (axial accelerations up to ~3e5 m/s^2), and the inertia of the
  axially moving beam makes N(x) vary along the span, unequally from the fixed end to
  the spring end, which drives the antisymmetric
  bending modes (end slopes w'(0) != -w'(L)) and breaks the half-period symmetry.
- Planar: the element's v, v', phi, phi5 and the root DOFs are locked (zero); only u
  (cubic Lagrange, 4 nodes per element) and w (Hermite cubic) are active.
- Strain-energy quadrature: 3 Gauss points per element (the mass uses 5, exact). The
  axial strain e0 = u' + w'^2/2 has a quadratic u' but a quartic w'^2/2, so with the
  exact 5-point rule a near-rigid EA penalizes the part of w'^2 that u' cannot follow:
  membrane locking (static mid-span deflection under F2 with 4 elements: 0.4564 m at
  5 points against 0.4722 m at 3 points and 0.4729 m converged; with 5 points the
  Gauss-point N also oscillates by +-2e7 N and the time march breaks down). With 3
  points u' can match w'^2/2 at every Gauss point (the mixed-formulation equivalent),
  the result no longer depends on EA, and the bending (w''^2) and axial (u'^2) terms
  are still integrated exactly; no zero-energy mode appears.
- Damping is not given. A periodic solution exists without it, but a time-marched
  steady state needs some, so the same viscous damping is used by all three methods:
  Rayleigh, C = alpha M + beta K_b, zeta = 5 % at the first and third bending modes
  (the symmetric ones the mid-span load drives), with K_b the linear BENDING stiffness
  (the w block of the tangent at q = 0). The stiffness part stays off the axial DOFs: a
  term beta EA u-dot' with the near-rigid EA would be a huge force resisting exactly
  the axial motion u' ~ -w'^2/2 that the membrane mechanism needs. The stiffness part
  keeps the high harmonics of the response small (the harmonics of Omega come close to
  the bending modes, e.g. 8 Omega ~ omega_3); with mass-proportional damping alone the
  spectrum decays much more slowly (in our trials the periodic Newton then converged
  only with nt = 128, not 32-64).

Coexisting periodic solutions (measured, see test_example2.py and bench/example2.py):
at these data there are at least three. B: reached by the time march from rest at
t = 0 (mid-span max 0.7584 m, min -0.4772 m, time mean -0.0748 m); it is the one used
("pick the branch the time march reaches"). B': the other stable one (max 0.5328 m,
min -0.7177 m), reached from rest at t = T/2 (equivalently: the solution of the
problem with Np -> -Np, i.e. Np taken positive in tension, marched from rest, mirrored
by S q(t - T/2), S = -1 on w); so the sign convention of Np selects the branch the
march from rest lands on. A: a nearly half-period-symmetric solution (max 0.6536 m,
min -0.6509 m), the continuation of the symmetric solution of the problem without
axial inertia and Np; unstable (a march started on it leaves it within ~10 periods
for B). Newton from the one-mode estimate below diverges (it lacks B's mean, even
harmonics and antisymmetric part; the quadratic regime of Newton is narrow here, see
test_example2.py), so the quasi-linearization is started from a short time march.

Sanity numbers: omega1 = pi^2 sqrt(EI/(m L^4)) = 248.04 rad/s < Omega = 281.13 rad/s
(the 4-element model: 248.10, the Hermite-cubic consistent-mass error (k h)^4/1440);
the linear static mid-span deflection under F2, F2 L^3/(48 EI) = 2.12 m, is limited by
the membrane force to 0.47 m; a one-mode Galerkin harmonic balance (w = A sin(pi x/L)
sin(Omega t)), (k1 - Omega^2 M1) A + 3/4 k3 A^3 = F2 with k1 = EI pi^4/(2 L^3),
M1 = m L/2, k3 = Kt pi^4/(8 L^2), gives A = 0.55 m.

Element and strain energy: helicosim_rotor.blade.element (Xiong & Yu sections 2.2-2.5,
the moderate-deflection Green strain eq. 2 with e0 = u' + w'^2/2, internal force eq. 6,
exact tangent eq. 7); the residual is eq. (30) without rotation:
    R(q, qd, qdd, t) = M qdd + C qd + Q^E(q) + Kt u_L e_uL - F(t) e_wmid + Np(t) e_uL = 0.

Global DOF layout (ndof = 20 for 4 elements): node i = 0..n_el contributes u_i, w_i, w'_i
except the constrained u_0, w_0, w_n; element e contributes its interior u3, u4. The
order is the one of `Example2Beam.names`.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from helicosim_rotor.blade.section import BladeSections
from helicosim_rotor.blade.shape import NDOF, interpolation_matrices
from helicosim_rotor.blade.strain_energy import elastic_forces

EI = 3.7201e5          # N m^2
MASS = 6.8244          # kg/m
LENGTH = 3.048         # m
KT = 8.6123e6          # N/m
F2 = 1.3348e6          # N
NP2 = 1.5808e5         # N
OMEGA = 281.13         # rad/s (Omega1 = Omega2)
EA_STIFF = 1e12        # N, "inextensible"
ZETA1 = 0.05


def closed_form_omega1(EI=EI, m=MASS, L=LENGTH):
    """First bending frequency of the hinged-hinged Euler-Bernoulli beam."""
    return np.pi ** 2 * np.sqrt(EI / (m * L ** 4))


@dataclass
class Example2Beam:
    n_el: int = 4
    EA: float = EA_STIFF
    zeta1: float = ZETA1
    stiffness_damping: bool = True
    axial_inertia: float = 1.0   # factor on the axial (u) mass: 1 = included; < 1 only for continuation
    Kt: float = KT
    F2: float = F2
    Np2: float = NP2
    Omega: float = OMEGA
    gauss: int = 3           # Gauss points of the strain energy (3: see the module docstring)
    gauss_mass: int = 5      # Gauss points of the consistent mass (exact for its degree-6 integrand)
    names: list = field(init=False)

    def __post_init__(self):
        if self.n_el % 2:
            raise ValueError("n_el must be even (a node at mid-span)")
        ne = self.n_el
        names = []
        for i in range(ne + 1):
            for f in ("u", "w", "w'"):
                if (f == "u" and i == 0) or (f == "w" and i in (0, ne)):
                    continue
                names.append(f"{f}{i}")
        for e in range(ne):
            names += [f"u3_{e}", f"u4_{e}"]
        self.names = names
        self.ndof = n = len(names)
        idx = {nm: k for k, nm in enumerate(names)}
        # element-local DOF -> global index (-1: locked/constrained)
        gidx = -np.ones((ne, NDOF), dtype=int)
        for e in range(ne):
            for node, (lu, lw, lwp) in ((e, (0, 3, 4)), (e + 1, (6, 9, 10))):
                gidx[e, lu] = idx.get(f"u{node}", -1)
                gidx[e, lw] = idx.get(f"w{node}", -1)
                gidx[e, lwp] = idx.get(f"w'{node}", -1)
            gidx[e, 12] = idx[f"u3_{e}"]
            gidx[e, 13] = idx[f"u4_{e}"]
        self.gidx = gidx
        A = np.zeros((ne, NDOF, n))
        for e in range(ne):
            for i in range(NDOF):
                if gidx[e, i] >= 0:
                    A[e, i, gidx[e, i]] = 1.0
        self.A3 = A
        self.A2 = A.reshape(ne * NDOF, n)
        self.i_wmid = idx[f"w{ne // 2}"]
        self.i_uL = idx[f"u{ne}"]
        # mesh, Gauss points, section data (uniform; EI_lag, GJ irrelevant: v, phi locked)
        self.nodes = np.linspace(0.0, LENGTH, ne + 1)
        self.le = le = np.diff(self.nodes)
        sections = BladeSections.uniform(mass_per_length=MASS, EI_flap=EI, EI_lag=EI, GJ=1.0, EA=self.EA,
                                         radius=LENGTH)
        s, w = np.polynomial.legendre.leggauss(self.gauss)
        self.x_g = self.nodes[:-1, None] + 0.5 * le[:, None] * (1.0 + s)
        self.wdet = 0.5 * le[:, None] * w
        self.sec = sections.at(self.x_g)
        _, self.B = interpolation_matrices(s, le)
        # consistent mass: int m (Nu^T Nu + Nw^T Nw) dx (no rotary inertia)
        s, w = np.polynomial.legendre.leggauss(self.gauss_mass)
        self.x_m = self.nodes[:-1, None] + 0.5 * le[:, None] * (1.0 + s)
        self.wdet_m = 0.5 * le[:, None] * w
        self.sec_m = sections.at(self.x_m)
        self.Nk, _ = interpolation_matrices(s, le)
        Nu, Nw = self.Nk[:, :, 0, :], self.Nk[:, :, 2, :]
        mw = (self.sec_m.mass * self.wdet_m)[..., None, None]
        Me = np.sum(mw * (self.axial_inertia * Nu[..., :, None] * Nu[..., None, :]
                          + Nw[..., :, None] * Nw[..., None, :]), axis=1)
        self.M = self.assemble(Me)
        self.K0 = self.tangent(np.zeros(n))
        freqs = self.linear_frequencies()[0]
        self.omega1 = freqs[0]
        # Rayleigh damping, zeta at the first and third bending modes (the symmetric ones the
        # mid-span load drives); the stiffness part uses the bending stiffness only
        w1, w3 = freqs[0], freqs[2]
        self.alpha = 2.0 * self.zeta1 * w1 * w3 / (w1 + w3)
        self.beta = 2.0 * self.zeta1 / (w1 + w3) if self.stiffness_damping else 0.0
        if not self.stiffness_damping:
            self.alpha = 2.0 * self.zeta1 * w1
        wdofs = np.array([not nm.startswith("u") for nm in self.names])
        self.K_bending = np.where(wdofs[:, None] & wdofs[None, :], self.K0, 0.0)
        self.C = self.alpha * self.M + self.beta * self.K_bending

    # -- assembly -----------------------------------------------------------------------
    def gather(self, q):
        """Element DOF arrays (..., n_el, 18) from global vectors (..., n) (locked DOFs 0)."""
        q = np.asarray(q)
        qpad = np.concatenate([q, np.zeros(q.shape[:-1] + (1,), dtype=q.dtype)], -1)
        return qpad[..., np.where(self.gidx < 0, self.ndof, self.gidx)]

    def scatter(self, Qe):
        """Sum of element vectors (..., n_el, 18) into global vectors (..., n)."""
        Qf = Qe.reshape(Qe.shape[:-2] + (-1,))
        if np.iscomplexobj(Qf):      # (complex @ real is not BLAS-dispatched: split it)
            return Qf.real @ self.A2 + 1j * (Qf.imag @ self.A2)
        return Qf @ self.A2

    def assemble(self, Ke):
        """Global matrices (..., n, n) from element matrices (..., n_el, 18, 18)."""
        K = np.zeros(Ke.shape[:-3] + (self.ndof, self.ndof), dtype=Ke.dtype)
        for e in range(self.n_el):
            loc = np.where(self.gidx[e] >= 0)[0]
            glo = self.gidx[e, loc]
            K[..., glo[:, None], glo[None, :]] += Ke[..., e, loc[:, None], loc[None, :]]
        return K

    def elastic(self, q, tangent=False):
        """Q^E(q) + Kt u_L (and its tangent), shapes (..., n) and (..., n, n)."""
        Qe, Ke = elastic_forces(self.gather(q), self.B, self.wdet, self.sec, tangent=tangent)
        Q = self.scatter(Qe)
        Q[..., self.i_uL] = Q[..., self.i_uL] + self.Kt * q[..., self.i_uL]
        if not tangent:
            return Q, None
        K = self.assemble(Ke)
        K[..., self.i_uL, self.i_uL] += self.Kt
        return Q, K

    def tangent(self, q):
        return self.elastic(q, tangent=True)[1]

    # -- loads and residual ----------------------------------------------------------------
    def loads(self, t):
        """External generalized force (..., n) at times t (...)."""
        t = np.asarray(t, dtype=float)
        P = np.zeros(t.shape + (self.ndof,))
        P[..., self.i_wmid] = self.F2 * np.sin(self.Omega * t)
        P[..., self.i_uL] = -self.Np2 * np.sin(self.Omega * t)      # compression positive
        return P

    def residual(self, q, qd, qdd, t):
        """R = M qdd + C qd + Q^E(q) + Kt u_L e_uL - P(t); complex-step safe in q, qd, qdd."""
        Q, _ = self.elastic(q)
        return qdd @ self.M.T + qd @ self.C.T + Q - self.loads(t)

    def jacobians(self, q, qd, qdd):
        """(dR/dq, dR/dqd, dR/dqdd), each (..., n, n) (exact: element tangent eq. 7)."""
        K = self.tangent(np.real(q))
        shape = K.shape
        return K, np.broadcast_to(self.C, shape).copy(), np.broadcast_to(self.M, shape).copy()

    # -- linear modes --------------------------------------------------------------------
    def linear_frequencies(self):
        """(bending, axial) undamped linear frequencies about q = 0 [rad/s], sorted. At q = 0
        the bending (w, w') and axial (u) DOFs decouple exactly (the Green strain's coupling
        terms vanish), so each block is solved alone."""
        wd = np.array([not nm.startswith("u") for nm in self.names])
        out = []
        for sel in (wd, ~wd):
            Ms = self.M[np.ix_(sel, sel)]
            if not np.any(Ms):
                out.append(np.full(int(sel.sum()), np.inf))
                continue
            w2 = scipy.linalg.eigh(self.K0[np.ix_(sel, sel)], Ms, eigvals_only=True)
            out.append(np.sqrt(np.clip(w2, 0.0, None)))
        return out[0], out[1]

    def one_mode_guess(self, t):
        """Initial guess: the one-mode harmonic balance amplitude (module docstring), shape (..., n)."""
        k1 = EI * np.pi ** 4 / (2 * LENGTH ** 3)
        M1 = MASS * LENGTH / 2
        k3 = self.Kt * np.pi ** 4 / (8 * LENGTH ** 2)
        roots = np.roots([0.75 * k3, 0.0, k1 - self.Omega ** 2 * M1, -self.F2])
        A = float(np.max(np.real(roots[np.abs(np.imag(roots)) < 1e-9 * np.abs(roots)])))
        q = np.zeros(np.shape(t) + (self.ndof,))
        for k, nm in enumerate(self.names):
            if nm.startswith("w'"):
                x = self.nodes[int(nm[2:])]
                q[..., k] = A * np.pi / LENGTH * np.cos(np.pi * x / LENGTH) * np.sin(self.Omega * t)
            elif nm.startswith("w"):
                x = self.nodes[int(nm[1:])]
                q[..., k] = A * np.sin(np.pi * x / LENGTH) * np.sin(self.Omega * t)
        return self.axial_equilibrium(q, t), A

    def axial_equilibrium(self, q, t):
        """q with its axial DOFs replaced by the quasi-static axial equilibrium at the given w
        (the strain energy is quadratic in u at fixed w, so one linear solve is exact)."""
        q = np.array(q, dtype=float)
        ax = np.array([nm.startswith("u") for nm in self.names])
        z = np.zeros_like(q)
        R = self.residual(q, z, z, t)[..., ax]
        q[..., ax] -= np.linalg.solve(self.K0[np.ix_(ax, ax)], R[..., None])[..., 0]
        return q


# ---------------------------------------------------------------------------------------
# the two solvers of the project
# ---------------------------------------------------------------------------------------

def collocation_times(beam: Example2Beam, nt: int):
    return 2.0 * np.pi / beam.Omega * np.arange(nt) / nt


def resample(q, nt):
    """Trigonometric interpolation of samples q (m, n) on m equally spaced instants to nt."""
    m = q.shape[0]
    X = np.fft.rfft(q, axis=0) / m
    k = min(X.shape[0], nt // 2 + 1)
    Y = np.zeros((nt // 2 + 1,) + q.shape[1:], dtype=complex)
    Y[:k] = X[:k]
    if m % 2 == 0 and k == X.shape[0]:
        Y[k - 1] *= 0.5 if nt > m else 1.0    # split the Nyquist term of the coarse grid
    return np.fft.irfft(Y * nt, n=nt, axis=0)


def periodic_solution(beam: Example2Beam, nt: int = 64, q0=None, tol: float = 1e-12, max_iter: int = 25,
                      exact_jacobians: bool = False, linear_solver: str = "auto", residual_scale=1.0):
    """Quasi-linearization (Xiong & Yu section 2.8, eq. 31) with the project's periodic solver.

    Returns the PeriodicResult (q of shape (1, nt, n)). q0: (nt, n) initial guess
    (default: the one-mode harmonic-balance estimate)."""
    from helicosim_rotor.periodic import PeriodicProblem, solve_periodic
    t = collocation_times(beam, nt)

    def blade_residual(q, qd, qdd, lam):
        return beam.residual(q, qd, qdd, t[None, :]), np.zeros((1, nt))

    jac = None
    if exact_jacobians:
        def jac(q, qd, qdd, lam):
            K, C, M = beam.jacobians(q, qd, qdd)
            z = np.zeros((1, nt, beam.ndof))
            return (K, C, M), (z, z, z), np.zeros((1, nt, beam.ndof)), np.zeros((1, nt))
    prob = PeriodicProblem(1, nt, beam.ndof, beam.Omega, blade_residual, None, 0.0, blade_jacobians=jac,
                           residual_scale=residual_scale)
    if q0 is None:
        q0 = beam.one_mode_guess(t)[0]
    return solve_periodic(prob, np.asarray(q0)[None], 0.0, tol=tol, max_iter=max_iter, linear_solver=linear_solver)


@dataclass
class MarchResult:
    t: np.ndarray              # (nt,) times of the last period's samples, ordered as the collocation instants
    q: np.ndarray              # (nt, n) at those times
    history_t: np.ndarray      # sample instants of the whole march
    history_w: np.ndarray      # mid-span deflection at those instants
    state: tuple               # final (q, qd, qdd, a) of the integrator, each (1, n)
    t_end: float
    max_newton: int            # largest Newton iteration count of a step (== max_iter: a step failed)
    steps: int


def time_march(beam: Example2Beam, steps_per_period: int, periods: int, nt: int = 64, rho_inf: float = 0.8,
               tol: float = 1e-8, max_iter: int = 60, q0=None, qd0=None, t0: float = 0.0):
    """Generalized-alpha march (the project's transient.GeneralizedAlpha, with the model's exact
    Newton matrix) from (q0, qd0) at t0 (default: rest at t = 0) over `periods` forcing
    periods; returns the last period sampled at the nt collocation instants
    (steps_per_period must be a multiple of nt, t0 a multiple of the period).

    tol is relative to max |qdd| (~3e5 m/s^2, axial): 1e-8 leaves an acceleration error of
    ~3e-3 m/s^2, i.e. ~1e-11 m per step."""
    from helicosim_rotor.transient import GeneralizedAlpha
    if steps_per_period % nt:
        raise ValueError("steps_per_period must be a multiple of nt")
    n = beam.ndof
    T = 2.0 * np.pi / beam.Omega
    h = T / steps_per_period
    ga = GeneralizedAlpha(rho_inf)
    q = np.zeros((1, n)) if q0 is None else np.array(q0, dtype=float).reshape(1, n)
    qd = np.zeros((1, n)) if qd0 is None else np.array(qd0, dtype=float).reshape(1, n)
    # consistent initial acceleration: M qdd = P - C qd - Q(q)
    r0 = beam.residual(q, qd, np.zeros((1, n)), np.full(1, t0))
    qdd = -np.linalg.solve(beam.M, r0[0])[None]
    a = qdd.copy()
    every = steps_per_period // nt
    total = steps_per_period * periods
    hist_t, hist_w, last_t, last_q = [], [], [], []
    worst = 0
    for k in range(total):
        t1 = t0 + (k + 1) * h

        def res(q_, qd_, qdd_, t1=t1):
            return beam.residual(q_, qd_, qdd_, np.full(q_.shape[:-1], t1))

        q, qd, qdd, a, it = ga.step(res, q, qd, qdd, a, h, tol=tol, max_iter=max_iter, jacobians=beam.jacobians)
        worst = max(worst, it)
        if (k + 1) % every == 0:
            hist_t.append(t1)
            hist_w.append(q[0, beam.i_wmid])
            if k + 1 > total - steps_per_period:
                last_t.append(t1)
                last_q.append(q[0].copy())
    # order the last period as the collocation instants j = 0..nt-1 (t = j T/nt mod T)
    last_t, last_q = np.array(last_t), np.array(last_q)
    j = np.rint(last_t / T * nt).astype(np.int64) % nt
    order = np.argsort(j)
    return MarchResult(last_t[order], last_q[order], np.array(hist_t), np.array(hist_w), (q, qd, qdd, a),
                       t0 + total * h, worst, total)


def richardson(coarse, fine, ratio=2.0, order=2):
    """Richardson extrapolation of two results with steps h and h/ratio, error O(h^order)."""
    f = ratio ** order
    return (f * np.asarray(fine) - np.asarray(coarse)) / (f - 1.0)


def mirror(beam: Example2Beam, q):
    """S q: w and w' negated, u kept. If q(t) solves the problem with (F2, Np2), then
    S q(t + T/2) solves it with (F2, -Np2) (the strain energy is even in w)."""
    q = np.array(q, dtype=float)
    wd = np.array([not nm.startswith("u") for nm in beam.names])
    q[..., wd] *= -1.0
    return q


def symmetric_branch(nt: int = 64, steps=(0.0, 0.75, 0.85, 0.95, 1.0)):
    """Solution A: continuation in lambda (axial mass x lambda, Np2 x lambda) from the
    half-period-symmetric problem (lambda = 0: no axial inertia, no Np), started from the
    one-mode estimate. Returns (PeriodicResult, beam)."""
    q = None
    for lam in steps:
        b = Example2Beam(axial_inertia=lam, Np2=NP2 * lam)
        if q is None:
            q = b.one_mode_guess(collocation_times(b, nt))[0]
        r = periodic_solution(b, nt, q0=q)
        if not r.success:
            raise RuntimeError(f"symmetric-branch continuation failed at lambda = {lam}: {r.message}")
        q = r.q[0]
    return r, b
