"""The receptance quasi-Newton (acceleration.ReceptanceQN, receptance.py) on closed-form
coupled problems (no FMUs): an affine "fuselage" x~ = H f + c and a "rotor" f = R(x, u)."""

from __future__ import annotations

import numpy as np
import pytest

from helicosim import receptance
from helicosim.acceleration import ReceptanceQN
from helicosim.convergence import RelativeChange


def added_mass_problem(seed=3, n=12, gain=200.0):
    """A coupled map with the added-mass structure: H J has eigenvalues up to `gain`, so
    plain iteration diverges (spectral radius >> 1)."""
    rng = np.random.default_rng(seed)
    Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    H = Q @ np.diag(np.linspace(0.2, 1.0, n)) @ Q.T * 1e-4
    J = (rng.normal(size=(n, n)) * 0.1 + np.diag(np.linspace(1.0, gain, n))) * 1e4
    f0 = rng.normal(size=n) * 1e3
    c = rng.normal(size=n) * 1e-3
    return H, J, f0, c


def run(acc, H, rotor, c, n, tol=1e-12, kmax=60):
    measure = RelativeChange(tol)
    x = np.zeros(n)
    acc.initialize(x)
    for k in range(1, kmax + 1):
        f = rotor(x)
        xt = H @ f + c
        if measure.converged(measure.residual(x, xt)):
            return xt, k
        x = acc.perform(x, xt, loads=f)
    return x, None


def make(H, J0, rotor_jacobian=None):
    n = H.shape[0]
    rec = receptance.Receptance(H=H, c=np.zeros(n), index=np.arange(n), shape=(1, n), probes=0, seconds=0.0)
    return ReceptanceQN(rec, J0, rotor_jacobian=rotor_jacobian)


def test_plain_iteration_diverges_on_the_added_mass_problem():
    H, J, f0, c = added_mass_problem()
    assert np.max(np.abs(np.linalg.eigvals(H @ J))) > 10.0


def test_exact_prior_solves_an_affine_coupling_in_one_newton_step():
    # affine rotor, exact Jacobian: the first Newton step lands on the fixed point, so the
    # second evaluation already has a relative change at round-off
    H, J, f0, c = added_mass_problem()
    n = H.shape[0]
    exact = np.linalg.solve(np.eye(n) - H @ J, H @ f0 + c)
    x, k = run(make(H, J), H, lambda x: f0 + J @ x, c, n)
    assert k == 2
    np.testing.assert_allclose(x, exact, rtol=1e-9)     # conditioning of I - H J (~1e3) x eps


def test_secant_update_corrects_a_wrong_prior():
    # a prior 10 % off in every entry: the multi-secant least-change update learns the
    # difference; the iteration converges where plain iteration diverges
    H, J, f0, c = added_mass_problem()
    n = H.shape[0]
    exact = np.linalg.solve(np.eye(n) - H @ J, H @ f0 + c)
    x, k = run(make(H, 0.9 * J), H, lambda x: f0 + J @ x, c, n)
    assert k is not None and k <= n + 2
    np.testing.assert_allclose(x, exact, rtol=1e-8)


def test_rotor_jacobian_is_taken_at_the_first_iteration():
    H, J, f0, c = added_mass_problem()
    n = H.shape[0]
    calls = []

    def jac():
        calls.append(1)
        return J

    acc = make(H, np.zeros((n, n)), rotor_jacobian=jac)
    x, k = run(acc, H, lambda x: f0 + J @ x, c, n)
    assert k == 2 and acc.jacobians == 1 and len(calls) == 1


@pytest.mark.parametrize("k3", [5e6, 5e8, 5e10])
def test_globalization_reaches_the_fixed_point_of_a_stiffening_rotor(k3):
    # a stiffening rotor (cubic term) with its local Jacobian at each evaluation (as the
    # rotor FMU's directional derivatives give it): full Newton steps from x = 0 overshoot;
    # the line search rejects them and still reaches the fixed point of the nonlinear map
    # (checked by its residual, not by the iteration's own measure)
    H, J, f0, c = added_mass_problem(n=6, gain=50.0)
    n = H.shape[0]
    last = {}

    def rotor(x):
        last["x"] = x.copy()
        return f0 + J @ x + k3 * x ** 3

    acc = make(H, J, rotor_jacobian=lambda: J + np.diag(3 * k3 * last["x"] ** 2))
    x, k = run(acc, H, rotor, c, n, tol=1e-10, kmax=80)
    assert k is not None
    np.testing.assert_allclose(H @ rotor(x) + c, x, rtol=1e-8, atol=1e-14)
    assert acc.rejected >= 1


def test_retreat_halves_toward_the_best_iterate():
    H, J, f0, c = added_mass_problem(n=4)
    acc = make(H, J)
    acc.initialize(np.zeros(4))
    x1 = np.zeros(4)
    acc.perform(x1, H @ f0 + c, loads=f0)           # best iterate: x = 0
    failed = np.array([1.0, -2.0, 4.0, 0.5])
    np.testing.assert_allclose(acc.retreat(failed), 0.5 * failed)


def test_trim_controls_enter_through_the_secant_model():
    # f = f0 + J x + G u: with the trim's own proposals u_k -> u*, the x-steps account for
    # the control change (H G du), and x converges to the coupled answer at u*
    H, J, f0, c = added_mass_problem(n=8)
    n = H.shape[0]
    rng = np.random.default_rng(7)
    G = rng.normal(size=(n, 2)) * 1e4
    u_star = np.array([0.1, -0.05])
    acc = make(H, J)
    x, u = np.zeros(n), np.zeros(2)
    acc.initialize(x)
    measure = RelativeChange(1e-12)
    for k in range(1, 40):
        f = f0 + J @ x + G @ u
        xt = H @ f + c
        if measure.converged(measure.residual(x, xt)) and np.allclose(u, u_star, rtol=0, atol=1e-15):
            break
        u_next = u + 0.5 * (u_star - u) if k < 20 else u_star      # a trim converging on its own
        x = acc.perform(x, xt, loads=f, u=u, u_next=u_next)
        u = u_next
    exact = np.linalg.solve(np.eye(n) - H @ J, H @ (f0 + G @ u_star) + c)
    np.testing.assert_allclose(x, exact, rtol=1e-8)


def test_inertia_jacobian_is_the_harmonic_rigid_body_term():
    # F = -M a, a_n = -(n Omega)^2 x_n: dF/dx = (n Omega)^2 M on both the cos and the sin
    # coefficient of harmonic n, nothing across harmonics, zero on the mean
    N, omega = 3, 40.0
    M = np.diag([100.0, 100.0, 100.0, 500.0, 500.0, 1000.0])
    M[0, 4] = M[4, 0] = 7.0
    index = np.arange(6 * (2 * N + 1))
    J = receptance.inertia_jacobian(M, omega, N, index)
    m = 2 * N + 1
    for i in range(6):
        for a in range(6):
            for s1 in range(m):
                for s2 in range(m):
                    n = s1 if s1 <= N else s1 - N
                    want = (n * omega) ** 2 * M[i, a] if s1 == s2 else 0.0
                    assert J[i * m + s1, a * m + s2] == pytest.approx(want, rel=1e-14, abs=0)


def test_active_index_follows_the_filter():
    mask = np.array([1, 0, 0, 1, 0, 0, 1.0])           # N = 3, N_b = 3: mean, cos3, sin3
    idx = receptance.active_index(3, mask)
    assert list(idx[:3]) == [0, 3, 6] and list(idx[3:6]) == [7, 10, 13] and idx.size == 18
    assert receptance.active_index(3, None).size == 42
