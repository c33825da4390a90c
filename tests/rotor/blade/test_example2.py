"""Example 2 of Xiong & Yu (section 4, Example 2, Figs. 8-9): the nonlinear periodic beam.

The model (tests/rotor/blade/example2_model.py, whose docstring gives the interpretation of the
missing Fig. 8, the damping, EA and quadrature choices and the coexisting solutions) is
the residual of eq. (30) for four of the project's 15-dof elements (moderate-deflection
Green strain eq. 2, internal force eq. 6, exact tangent eq. 7). Its periodic response is
computed three ways:
  1. quasi-linearization (section 2.8, eq. 31) with the project's periodic solver
     (helicosim_rotor.periodic: spectral collocation on nt instants, Newton with the
     complex-step linearization), nt = 64;
  2. a long generalized-alpha time march (helicosim_rotor.transient) from rest, until
     the transient has decayed, sampled at the collocation instants of its last period;
  3. an independent harmonic balance written here: unknowns the Fourier coefficients of
     all DOFs (mean, cos k, sin k, k <= H), residual the Galerkin projection of the
     time-domain residual sampled on M = 4H + 4 instants (alternating frequency-time).
     The residual is a cubic polynomial in q, so its harmonics stop at 3H and the
     projection on M > 4H points is exact (no aliasing, unlike the collocation).
     Newton's method with the Jacobian projected the same way from the element's exact
     tangent (eq. 7) instead of finite differences ((2H+1) n = 1940 residual evaluations
     per iteration otherwise); a different code path from the periodic solver's
     complex-step linearization.

Differences are relative to the mid-span amplitude (half the peak-to-peak deflection,
0.62 m), the maximum over the collocation instants of one period.

Fast tests (default): the linear frequency, the mass matrix against the element's
inertial force, the quadrature (membrane locking), periodic vs harmonic balance
(< 1e-4) and its H-convergence (< 1e-5), the EA sensitivity, Newton's quadratic
convergence, and periodic vs a march at 256 steps per period (< 5e-3: its O(h^2)
error, 3.1e-3, measured by the slow test). Slow tests: periodic vs the Richardson
extrapolation of marches at 256 and 512 steps per period (< 1e-4, with the O(h^2)
error ratio), collocation convergence in nt, and the coexisting solutions.
"""
import numpy as np
import pytest
import scipy.linalg

from example2_model import (EA_STIFF, F2, NP2, Example2Beam, closed_form_omega1, collocation_times,
                            mirror, periodic_solution, resample, richardson, symmetric_branch, time_march)

NT = 64                 # collocation instants (spectral error vs nt = 128: 1.8e-5)
H_HB = 48               # harmonic-balance harmonics (change to H = 56: ~1e-6)
SPP = 256               # march steps per period (fast test)


# ---------------------------------------------------------------------------------------
# independent harmonic balance
# ---------------------------------------------------------------------------------------

class HarmonicBalance:
    """Galerkin harmonic balance of the Example 2 beam with H harmonics on M instants."""

    def __init__(self, beam, H, M=None):
        self.beam, self.H = beam, H
        self.M = M if M is not None else 4 * H + 4
        psi = 2.0 * np.pi * np.arange(self.M) / self.M
        self.t = psi / beam.Omega
        self.E, self.E1, self.E2 = self.basis(self.t)
        self.W = self.E * (2.0 / self.M)      # Galerkin weights (the mean row's factor is immaterial)

    def basis(self, t):
        """[1, cos k Omega t, sin k Omega t] (len(t), 2H+1) and its first two t-derivatives."""
        Om, k = self.beam.Omega, np.arange(1, self.H + 1)
        ph = Om * np.outer(np.asarray(t), k)
        c, s = np.cos(ph), np.sin(ph)
        one = np.ones((ph.shape[0], 1))
        E = np.hstack([one, c, s])
        E1 = Om * np.hstack([0 * one, -s * k, c * k])
        E2 = Om ** 2 * np.hstack([0 * one, -c * k ** 2, -s * k ** 2])
        return E, E1, E2

    def residual(self, c):
        R = self.beam.residual(self.E @ c, self.E1 @ c, self.E2 @ c, self.t)
        return self.W.T @ R

    def jacobian(self, c):
        K, _, _ = self.beam.jacobians(self.E @ c, self.E1 @ c, self.E2 @ c)
        n, m = self.beam.ndof, 2 * self.H + 1
        # J[k a, l b] = sum_j W_jk (K_jab E_jl + C_ab E1_jl + M_ab E2_jl)
        J = np.einsum("jk,jab,jl->kalb", self.W, K, self.E, optimize=True)
        J += np.einsum("kl,ab->kalb", self.W.T @ self.E1, self.beam.C)
        J += np.einsum("kl,ab->kalb", self.W.T @ self.E2, self.beam.M)
        return J.reshape(m * n, m * n)

    def coefficients(self, q):
        """Fourier coefficients (2H+1, n) of samples q (m, n) on m equally spaced instants."""
        m = q.shape[0]
        X = np.fft.rfft(q, axis=0) / m
        c = np.zeros((2 * self.H + 1, q.shape[1]))
        c[0] = X[0].real
        kmax = min(self.H, (m - 1) // 2)
        c[1:kmax + 1] = 2 * X[1:kmax + 1].real
        c[self.H + 1:self.H + 1 + kmax] = -2 * X[1:kmax + 1].imag
        return c

    def solve(self, c0, tol=1e-12, max_iter=30):
        """Newton's method; returns (c, converged, step history)."""
        c = np.array(c0, dtype=float)
        steps = []
        for _ in range(max_iter):
            dc = scipy.linalg.solve(self.jacobian(c), -self.residual(c).reshape(-1),
                                    check_finite=False).reshape(c.shape)
            c = c + dc
            steps.append(float(np.max(np.abs(dc))))
            if not np.isfinite(steps[-1]):
                break
            if steps[-1] <= tol * (1.0 + np.max(np.abs(c))):
                return c, True, steps
        return c, False, steps

    def evaluate(self, c, t):
        """q(t) (len(t), n)."""
        return self.basis(t)[0] @ c


def harmonic_balance(beam, H, q_samples):
    hb = HarmonicBalance(beam, H)
    c, ok, steps = hb.solve(hb.coefficients(q_samples))
    assert ok, f"harmonic balance (H = {H}) did not converge: {steps}"
    return hb, c


def amplitude(w):
    return 0.5 * (np.max(w) - np.min(w))


def rel_diff(w, w_ref):
    return float(np.max(np.abs(np.asarray(w) - np.asarray(w_ref))) / amplitude(w_ref))


# ---------------------------------------------------------------------------------------
# shared solutions (the branch the time march from rest reaches)
# ---------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def beam():
    return Example2Beam()


@pytest.fixture(scope="module")
def march(beam):
    """256 steps per period from rest over 18 periods (the transient is ~1e-4 by then)."""
    return time_march(beam, SPP, 18, nt=NT)


@pytest.fixture(scope="module")
def periodic(beam, march):
    """Quasi-linearization, started from the march's last period (selects its branch)."""
    r = periodic_solution(beam, NT, q0=march.q)
    assert r.success, r.message
    return r


@pytest.fixture(scope="module")
def hb48(beam, march):
    return harmonic_balance(beam, H_HB, march.q)


# ---------------------------------------------------------------------------------------
# model checks
# ---------------------------------------------------------------------------------------

def test_linear_bending_frequency():
    """First bending frequency at q = 0 against pi^2 sqrt(EI/(m L^4)) = 248.04 rad/s.

    Hermite cubics with a consistent mass overestimate omega_n by (k h)^4/1440 to leading
    order (k = n pi/L, h the element length): 2.64e-4 for 4 elements, 1.65e-5 for 8. The
    model must show this error (within 5 %) and its h^4 rate; the axial spring, EA and
    the loads do not enter (bending and axial DOFs decouple at q = 0)."""
    w0 = closed_form_omega1()
    assert abs(w0 - 248.036) < 1e-3
    errs = []
    for ne in (4, 8):
        err = Example2Beam(n_el=ne).linear_frequencies()[0][0] / w0 - 1.0
        lead = (np.pi / ne) ** 4 / 1440.0
        assert abs(err - lead) < 0.05 * lead, (ne, err, lead)
        errs.append(err)
    assert 3.8 < np.log2(errs[0] / errs[1]) < 4.2
    assert Example2Beam(EA=1e14, Kt=0.0).linear_frequencies()[0][0] == pytest.approx(
        Example2Beam().linear_frequencies()[0][0], rel=1e-9)


def test_consistent_mass_is_the_elements_inertial_force(beam):
    """M qdd equals the project's element inertial force (eqs. 12, 17) of a non-rotating,
    non-accelerating beam at an arbitrary state (translational inertia only: km = 0)."""
    from helicosim_rotor.blade.hinge_chain import RootGeometry
    from helicosim_rotor.blade.inertia import inertial_forces
    rng = np.random.default_rng(7)
    q, qd, qdd = (rng.standard_normal((3, beam.ndof)) * s for s in (0.1, 10.0, 1e4))
    z = np.zeros((3, 3))
    Q = inertial_forces(beam.gather(q), beam.gather(qd), beam.gather(qdd), beam.Nk, beam.wdet_m, beam.x_m,
                        beam.sec_m, RootGeometry(), z, z, z)
    Mq = qdd @ beam.M.T
    np.testing.assert_allclose(beam.scatter(Q), Mq, rtol=0, atol=1e-12 * np.max(np.abs(Mq)))


def static_midspan(beam, F, steps=10):
    """Static mid-span deflection under a mid-span load F (Newton with load steps)."""
    q = np.zeros(beam.ndof)
    for s in np.linspace(0.0, 1.0, steps + 1)[1:]:
        P = np.zeros(beam.ndof)
        P[beam.i_wmid] = F * s
        for _ in range(50):
            Q, K = beam.elastic(q, tangent=True)
            dq = -np.linalg.solve(K, Q - P)
            q += dq
            if np.max(np.abs(dq)) < 1e-13 * (1.0 + np.max(np.abs(q))):
                break
    return q[beam.i_wmid]


def test_three_point_strain_energy_rule_avoids_membrane_locking():
    """Static mid-span deflection under F2 (linear theory: 2.12 m; the membrane force
    limits it to ~0.47 m). Converged reference: 16 elements (8 and 32 agree to 1.3e-4). With 3 Gauss points the
    4-element model is within 0.3 % of it and insensitive to EA (1e12 -> 1e14 N: < 1e-5);
    with the exact 5-point rule it locks (> 2 % too stiff)."""
    ref = static_midspan(Example2Beam(n_el=16), F2)
    assert 0.45 < ref < 0.50
    w3 = static_midspan(Example2Beam(), F2)
    w5 = static_midspan(Example2Beam(gauss=5), F2)
    assert abs(w3 / ref - 1.0) < 3e-3
    assert w5 < 0.98 * ref
    assert abs(static_midspan(Example2Beam(EA=1e14), F2) / w3 - 1.0) < 1e-5


# ---------------------------------------------------------------------------------------
# the periodic solution against the other two methods
# ---------------------------------------------------------------------------------------

def test_periodic_matches_harmonic_balance(beam, periodic, hb48):
    """Periodic solver (nt = 64) vs harmonic balance (H = 48): < 1e-4 at the collocation
    instants; the harmonic balance itself changes by < 1e-5 from H = 48 to H = 56."""
    t = collocation_times(beam, NT)
    w_per = periodic.q[0, :, beam.i_wmid]
    hb, c = hb48
    w_hb = hb.evaluate(c, t)[:, beam.i_wmid]
    d = rel_diff(w_per, w_hb)
    print(f"periodic vs HB(H={H_HB}): {d:.2e}")
    assert d < 1e-4
    hb2, c2 = harmonic_balance(beam, H_HB + 8, periodic.q[0])
    tf = np.linspace(0.0, 2 * np.pi / beam.Omega, 512, endpoint=False)
    dH = rel_diff(hb.evaluate(c, tf)[:, beam.i_wmid], hb2.evaluate(c2, tf)[:, beam.i_wmid])
    print(f"HB H={H_HB} vs H={H_HB + 8}: {dH:.2e}")
    assert dH < 1e-5
    # the answer is the strongly nonlinear one (far from the 2.1 m linear static estimate)
    assert 0.70 < np.max(w_hb) < 0.80 and -0.52 < np.min(w_hb) < -0.44


def test_periodic_matches_time_march_within_its_step_error(beam, periodic, march):
    """March at 256 steps per period from rest over 18 periods: every step converged, the
    transient has decayed (last two periods agree to 2e-4), and it lands on the periodic
    solution within its O(h^2) error (< 5e-3; the slow test measures 3.1e-3 and shows the
    1e-4 agreement after Richardson extrapolation)."""
    assert march.max_newton < 60
    nt = NT
    last, before = march.history_w[-nt:], march.history_w[-2 * nt:-nt]
    assert rel_diff(before, last) < 2e-4
    d = rel_diff(march.q[:, beam.i_wmid], periodic.q[0, :, beam.i_wmid])
    print(f"periodic vs march (256/period): {d:.2e}")
    assert d < 5e-3


def test_periodic_newton_converges_quadratically(beam, periodic):
    """Newton's method (quasi-linearization with the complex-step linearization) is
    quadratic: one iteration from q* + eps d (q* the converged solution, d a fixed smooth
    perturbation of all DOFs with max |d| = 1) leaves an error C eps^2, i.e. the observed
    order log(e1(1e-8)/e1(1e-9))/log(10) is 2 (asserted in [1.8, 2.2]; a linearly
    convergent iteration gives 1). C ~ 1.3e6 /m is large: the linearized Green strain
    misses dw'^2/2, whose penalty force with the near-rigid EA is ~1e12 dw'^2, so the
    quadratic regime starts below ~1e-7 m and the step history of a solve from the
    march (corrections 5e-3, 3e-5, 6e-5, 5e-9, 2e-12, 3e-15) is too short in that
    regime for an order estimate (0.8 on its last pair above round-off); it is checked
    for convergence to round-off in <= 8 iterations."""
    s = np.array(periodic.step_history)
    print("Newton corrections:", " ".join(f"{x:.1e}" for x in s))
    assert periodic.nit <= 8 and s[-1] < 1e-12
    qs = periodic.q[0]
    t = collocation_times(beam, NT)
    rng = np.random.default_rng(3)
    d = sum(np.outer(np.cos(k * beam.Omega * t), rng.standard_normal(beam.ndof))
            + np.outer(np.sin(k * beam.Omega * t), rng.standard_normal(beam.ndof)) for k in (1, 2, 3))
    d /= np.max(np.abs(d))
    e1 = []
    for eps in (1e-8, 1e-9):
        r1 = periodic_solution(beam, NT, q0=qs + eps * d, max_iter=1)
        e1.append(float(np.max(np.abs(r1.q[0] - qs))))
    order = np.log10(e1[0] / e1[1])
    print(f"one-step errors {e1[0]:.3e}, {e1[1]:.3e}: order {order:.3f}, C = {e1[1] / 1e-18:.2e}")
    assert e1[0] < 1e-8 * 0.1        # contraction
    assert 1.8 < order < 2.2


def test_stiff_EA_stands_for_an_inextensible_beam(beam, periodic):
    """EA = 1e12 N vs 1e14 N changes the periodic mid-span response by < 1e-4 (measured
    2.9e-5; 1e11 N would give ~2.7e-4)."""
    assert beam.EA == EA_STIFF
    r = periodic_solution(Example2Beam(EA=1e14), NT, q0=periodic.q[0])
    assert r.success
    d = rel_diff(r.q[0, :, beam.i_wmid], periodic.q[0, :, beam.i_wmid])
    print(f"EA 1e12 -> 1e14: {d:.2e}")
    assert d < 1e-4


# ---------------------------------------------------------------------------------------
# slow: the 1e-4 time-march comparison, nt convergence, coexisting solutions
# ---------------------------------------------------------------------------------------

@pytest.mark.slow
def test_periodic_matches_richardson_extrapolated_time_march(beam):
    """March from rest, 256 steps per period over 24 periods (transient < 1e-6), then
    512 steps per period from that state over 18 more (the change of step size is a
    ~2e-3 perturbation, decayed to < 1e-7). Generalized-alpha is second order: the errors
    against the periodic solution (nt = 128, spectral error < 1e-8) must fall by 4 +- 0.6
    when h halves, and the Richardson extrapolation (4 y_h/2 - y_h)/3 agree within 1e-4."""
    c = time_march(beam, 256, 24, nt=NT)
    f = time_march(beam, 512, 18, nt=NT, q0=c.state[0][0], qd0=c.state[1][0], t0=c.t_end)
    assert c.max_newton < 60 and f.max_newton < 60
    ref = periodic_solution(beam, 128, q0=resample(c.q, 128))
    assert ref.success
    w_ref = ref.q[0, ::2, beam.i_wmid]
    e_c = rel_diff(c.q[:, beam.i_wmid], w_ref)
    e_f = rel_diff(f.q[:, beam.i_wmid], w_ref)
    e_r = rel_diff(richardson(c.q, f.q)[:, beam.i_wmid], w_ref)
    print(f"march 256: {e_c:.2e}, 512: {e_f:.2e}, ratio {e_c / e_f:.2f}, Richardson: {e_r:.2e}")
    assert 3.4 < e_c / e_f < 4.6
    assert e_r < 1e-4


@pytest.mark.slow
def test_collocation_converges_in_nt(beam, periodic):
    """nt = 64 (the fast tests) against nt = 128: < 1e-4 (measured 1.8e-5; spectral)."""
    r = periodic_solution(beam, 128, q0=resample(periodic.q[0], 128))
    assert r.success
    d = rel_diff(periodic.q[0, :, beam.i_wmid], r.q[0, ::2, beam.i_wmid])
    print(f"nt 64 vs 128: {d:.2e}")
    assert d < 1e-4


@pytest.mark.slow
def test_coexisting_periodic_solutions(beam, periodic):
    """B (from rest at t = 0, the one used) is not the only periodic solution:
    B'(t) = S q~(t - T/2), q~ the Np -> -Np problem marched from rest, is another stable one
    (a periodic solve started there converges to it, > 0.1 m away from B), and the
    nearly symmetric solution A of the continuation from the symmetric problem is
    unstable: a march started on it ends on B."""
    nt = NT
    wB = periodic.q[0, :, beam.i_wmid]
    neg = time_march(Example2Beam(Np2=-NP2), SPP, 30, nt=nt)
    guess = mirror(beam, np.roll(neg.q, nt // 2, axis=0))      # S q~(t - T/2)
    rBp = periodic_solution(beam, nt, q0=guess)
    assert rBp.success
    wBp = rBp.q[0, :, beam.i_wmid]
    assert np.max(np.abs(wBp - wB)) > 0.1
    assert rel_diff(guess[:, beam.i_wmid], wBp) < 5e-3        # the march's branch, to its step error
    rA, _ = symmetric_branch(nt)
    wA = rA.q[0, :, beam.i_wmid]
    assert np.max(np.abs(wA - wB)) > 0.05 and np.max(np.abs(wA - wBp)) > 0.05
    away = time_march(beam, SPP, 30, nt=nt, q0=rA.q[0, 0], qd0=rA.qd[0, 0])
    assert rel_diff(away.q[:, beam.i_wmid], wB) < 5e-3
    print(f"B: {wB.max():.4f}/{wB.min():.4f}  B': {wBp.max():.4f}/{wBp.min():.4f}  "
          f"A: {wA.max():.4f}/{wA.min():.4f}")
