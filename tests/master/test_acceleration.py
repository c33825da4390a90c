"""Acceleration and convergence measure on closed-form fixed-point problems (no FMUs)."""

from __future__ import annotations

import numpy as np
import pytest

from helicosim.acceleration import (IQNILS, Aitken, ConstantRelaxation, NoAcceleration,
                                     make_acceleration)
from helicosim.convergence import RelativeChange
from helicosim_fmi import contract, fourier


def iterate(acc, H, x0, tol=1e-12, kmax=5000):
    m = RelativeChange(tol)
    x = x0
    acc.initialize(x)
    for k in range(1, kmax + 1):
        xt = H(x)
        if not np.all(np.abs(xt) < 1e100):  # diverged
            return xt, None
        if m.converged(m.residual(x, xt)):
            return xt, k
        x = acc.perform(x, xt)
    return x, None


def test_aitken_is_exact_on_a_scalar_contraction():
    # H(x) = c + a x with one eigenvalue a: the secant (Aitken) factor is 1/(1-a) after
    # one difference, so the third evaluation hits the fixed point c/(1-a) to round-off.
    a, c = 0.9, np.arange(1.0, 7.0)
    x, k = iterate(Aitken(0.5), lambda x: c + a * x, np.zeros(6))
    assert k == 3
    np.testing.assert_allclose(x, c / (1 - a), rtol=1e-12)


def test_aitken_beats_constant_and_none_on_a_slow_vector_problem():
    rng = np.random.default_rng(1)
    Q, _ = np.linalg.qr(rng.normal(size=(8, 8)))
    M = Q @ np.diag(np.linspace(0.5, 0.95, 8)) @ Q.T  # symmetric, spectral radius 0.95
    c = rng.normal(size=8)
    exact = np.linalg.solve(np.eye(8) - M, c)
    H = lambda x: c + M @ x  # noqa: E731
    xa, ka = iterate(Aitken(0.5), H, np.zeros(8))
    xc, kc = iterate(ConstantRelaxation(0.5), H, np.zeros(8))
    xn, kn = iterate(NoAcceleration(), H, np.zeros(8))
    assert ka is not None and kc is not None and kn is not None
    assert ka < kn < kc
    # tolerance: stopping at a relative step of 1e-12 with a contraction rate q leaves an
    # error <= 1e-12 q/(1-q) relative; the slowest here is constant relaxation 0.5,
    # q = 1 - 0.5 (1 - 0.95) = 0.975 -> 4e-11, so 1e-9 is safe
    for x in (xa, xc, xn):
        np.testing.assert_allclose(x, exact, rtol=1e-9)


def test_aitken_guards_a_zero_denominator():
    acc = Aitken(0.5)
    x = np.ones(3)
    acc.initialize(x)
    acc.perform(x, x + 1.0)
    y = acc.perform(x, x + 1.0)  # identical residual: r_k - r_{k-1} = 0
    assert acc.relaxation == 0.5 and np.all(np.isfinite(y))


def test_constant_relaxation_and_factory():
    acc = make_acceleration("constant", 0.25)
    assert isinstance(acc, ConstantRelaxation)
    np.testing.assert_allclose(acc.perform(np.zeros(2), np.ones(2)), 0.25)
    assert isinstance(make_acceleration("none", 0.5), NoAcceleration)
    assert isinstance(make_acceleration("aitken", 0.5), Aitken)
    with pytest.raises(ValueError):
        make_acceleration("newton", 0.5)


def test_relative_change_measure():
    m = RelativeChange(1e-6)
    assert m.residual([1.0, 0.0], [2.0, 0.0]) == pytest.approx(0.5)
    assert m.residual([0.0], [0.0]) == 0.0  # a junction that does not move has converged
    assert m.residual([0.0], [1e-13]) == pytest.approx(1e-13 / 1e-12)  # floor
    assert not m.converged(float("nan"))


def test_fourier_derivative_matches_the_analytic_one():
    # x = 0.3 cos 2psi - 0.4 sin 3psi, psi = W t: dx/dt = W(-0.6 sin 2psi - 1.2 cos 3psi)
    W, n = 7.0, 4
    c = np.zeros(2 * n + 1)
    c[2], c[n + 3] = 0.3, -0.4
    psi = fourier.grid(17)
    exact_v = W * (-0.6 * np.sin(2 * psi) - 1.2 * np.cos(3 * psi))
    exact_a = W**2 * (-1.2 * np.cos(2 * psi) + 3.6 * np.sin(3 * psi))
    np.testing.assert_allclose(fourier.evaluate(fourier.derivative(c, W), psi), exact_v, atol=1e-12)
    np.testing.assert_allclose(fourier.evaluate(fourier.derivative(c, W, 2), psi), exact_a,
                               atol=1e-10)
    assert contract.slot_names("a", 2) == ["a.mean", "a.cos_1", "a.cos_2", "a.sin_1", "a.sin_2"]


def test_iqn_ils_converges_where_no_scalar_relaxation_can():
    # eigenvalues 40 and -3 (unstable under plain iteration) next to 0.5 and 0.9: a
    # constant factor omega needs |1 + omega (lambda - 1)| < 1 for all lambda, impossible
    # with lambda both > 1 and < 1 (Aitken's varying factor gets there only slowly). IQN-ILS on an affine map in R^n is exact once its
    # history spans R^n: at most n + 2 evaluations.
    rng = np.random.default_rng(3)
    Q, _ = np.linalg.qr(rng.normal(size=(6, 6)))
    M = Q @ np.diag([40.0, -3.0, 0.5, 0.9, 0.2, -0.4]) @ Q.T
    c = rng.normal(size=6)
    exact = np.linalg.solve(np.eye(6) - M, c)
    H = lambda x: c + M @ x  # noqa: E731
    x, k = iterate(IQNILS(0.5), H, np.zeros(6))
    assert k is not None and k <= 6 + 2
    # tolerance: the last step is a least-squares solve of a 6x6 system with condition
    # ~ 40/0.1; round-off leaves ~1e-13 relative, the stopping test 1e-12: 1e-9 is safe
    np.testing.assert_allclose(x, exact, rtol=1e-9)
    _, k_none = iterate(NoAcceleration(), H, np.zeros(6), kmax=300)
    _, k_aitken = iterate(Aitken(0.5), H, np.zeros(6), kmax=300)
    assert k_none is None and (k_aitken is None or k_aitken > 5 * k)


def test_iqn_ils_filter_drops_dependent_columns():
    acc = IQNILS(0.5)
    V = np.array([[1.0, 2.0, 0.0], [0.0, 0.0, 1.0]])  # column 1 = 2 * column 0
    assert acc._filter(V) == [1, 2]  # the newest of the dependent pair is kept
