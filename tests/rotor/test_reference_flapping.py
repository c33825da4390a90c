"""Checks of the independent flapping reference (tests/rotor/reference_flapping.py).

Every check compares against something derived separately: closed forms of Johnson,
Helicopter Theory ch. 5 (re-derived below, signs for psi = 0 downstream, CCW rotation), a
hand-derived closed form of the reverse-flow integrals, adaptive quadrature (scipy quad), and a
time-domain solution (solve_ivp) that evaluates the hinge moment directly from (beta, beta').
"""


import numpy as np
import pytest
from scipy.integrate import quad

from reference_flapping import (
    evaluate_beta,
    flap_equation_coefficients,
    nu_beta2_uniform_articulated,
    solve_flapping,
    solve_flapping_time_domain,
)

# A representative trim-like input set (rad); the checks do not depend on it being trimmed.
BASE = dict(gamma=8.0, theta0=0.15, theta_tw=-0.14, theta1c=0.02, theta1s=-0.07, lambda_=0.04)

# Round-off level for quantities of size ~0.1 rad after a small dense solve and FFTs of a few
# thousand samples: 1e-12 leaves ~100x margin over the observed ~1e-15.
ROUNDOFF = 1e-12


def _first(r):
    return np.array([r["beta0"], r["beta1c"], r["beta1s"]])


# ---------------------------------------------------------------------------------------------
# (a) Hover. mu = 0: U_T = r, U_P = lambda + r beta' (e = 0), so equation (1) of the reference is
#   beta'' + (gamma/8) beta' + nu2 beta = gamma (theta0/8 + theta_tw/10 - lambda/6)
#                                         + (gamma/8) (theta1c cos psi + theta1s sin psi).
# Constant part: beta0 = gamma (theta0/8 + theta_tw/10 - lambda/6) / nu2.
# First harmonic with beta = b_c cos + b_s sin:  cos: (nu2-1) b_c + (g/8) b_s = (g/8) theta1c,
#                                                sin: (nu2-1) b_s - (g/8) b_c = (g/8) theta1s.
# For nu2 = 1:  beta1c = -theta1s,  beta1s = +theta1c  (independent of gamma), i.e. the flap
# response lags the pitch input by exactly 90 deg in the direction of rotation: a pitch maximum at
# psi = 90 deg (theta1s > 0, advancing side) gives a flap maximum at psi = 180 deg (front of the
# disk, -theta1s cos psi), so positive theta1s tilts the tip-path plane forward.
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("gamma", [2.0, 8.0, 12.0])
def test_hover_closed_form_articulated_no_offset(gamma):
    p = dict(BASE, gamma=gamma)
    r = solve_flapping(mu=0.0, nu_beta2=1.0, **p)
    beta0 = gamma * (p["theta0"] / 8 + p["theta_tw"] / 10 - p["lambda_"] / 6)
    np.testing.assert_allclose(_first(r), [beta0, -p["theta1s"], p["theta1c"]], rtol=0, atol=ROUNDOFF)
    # hover: the equation has constant coefficients, so no higher harmonics at all
    np.testing.assert_allclose(r["beta_c"][2:], 0.0, atol=ROUNDOFF)
    np.testing.assert_allclose(r["beta_s"][2:], 0.0, atol=ROUNDOFF)


def _moment(n, e, r0):
    """int_{r0}^{1} (r - e) r^n dr, by hand."""
    return (1 - r0 ** (n + 2)) / (n + 2) - e * (1 - r0 ** (n + 1)) / (n + 1)


@pytest.mark.parametrize("arm", ["hinge", "axis"])
@pytest.mark.parametrize("e,x_root,nu2", [(0.05, 0.0, None), (0.05, 0.2, None), (0.0, 0.15, 1.0),
                                          (0.1, 0.1, 1.3)])
def test_hover_closed_form_offset_cutout_spring(e, x_root, nu2, arm):
    # Hover with hinge offset e, cutout r0 = max(e, x_root) and any nu2 (same algebra as above):
    #   damping  Cd = (g/2) int (r-e) h r dr,  h = r-e (hinge) or r (axis),
    #   forcing  F0 = (g/2)[theta0 M2 + theta_tw M3 - lambda M1],  Fm = (g/2) M2 (cyclic),
    #   with M_n = int_{r0}^1 (r-e) r^n dr; beta0 = F0/nu2 and
    #   b_c = Fm [(nu2-1) th1c - Cd th1s] / D,  b_s = Fm [(nu2-1) th1s + Cd th1c] / D,
    #   D = (nu2-1)^2 + Cd^2.
    nu2 = nu_beta2_uniform_articulated(e) if nu2 is None else nu2
    g, r0 = BASE["gamma"], max(e, x_root)
    M1, M2, M3 = (_moment(n, e, r0) for n in (1, 2, 3))
    Cd = 0.5 * g * (M2 - e * M1 if arm == "hinge" else M2)
    F0 = 0.5 * g * (BASE["theta0"] * M2 + BASE["theta_tw"] * M3 - BASE["lambda_"] * M1)
    Fm = 0.5 * g * M2
    th1c, th1s = BASE["theta1c"], BASE["theta1s"]
    D = (nu2 - 1) ** 2 + Cd**2
    expected = [F0 / nu2, Fm * ((nu2 - 1) * th1c - Cd * th1s) / D, Fm * ((nu2 - 1) * th1s + Cd * th1c) / D]
    for rf in ("ignore", "abs"):   # no reverse flow in hover: both must agree with the closed form
        r = solve_flapping(mu=0.0, nu_beta2=nu2, e=e, x_root=x_root, reverse_flow=rf,
                           flap_velocity_arm=arm, **BASE)
        np.testing.assert_allclose(_first(r), expected, rtol=0, atol=ROUNDOFF)


def test_hover_damping_uniform_blade_docstring_formula():
    # docstring claim: (g/2) int_e^1 (r-e)^2 r dr = (g/8)(1-e)^3(1+e/3); check with quad.
    for e in (0.0, 0.04, 0.1):
        val = quad(lambda r: (r - e) ** 2 * r, e, 1.0)[0]
        assert val / 2 == pytest.approx((1 - e) ** 3 * (1 + e / 3) / 8, rel=1e-13)


# ---------------------------------------------------------------------------------------------
# (b) Forward flight, e = 0, nu2 = 1, no cutout, reverse flow ignored. With s = sin, c = cos:
#   int r U_T^2 dr = 1/4 + 2mu s/3 + mu^2 s^2/2,   int r^2 U_T^2 dr = 1/5 + mu s/2 + mu^2 s^2/3,
#   int r U_T U_P dr = lambda (1/3 + mu s/2) + beta' (1/4 + mu s/3) + mu c beta (1/3 + mu s/2).
# Projecting (1) on 1, cos, sin with beta truncated to beta0 + beta1c c + beta1s s (all the beta1
# terms cancel in the constant equation and beta0 drops out of the sine equation):
#   beta0  = gamma [theta0 (1+mu^2)/8 + theta_tw (1 + 5mu^2/6)/10 + mu theta1s/6 - lambda/6]
#   beta1s = theta1c - (4/3) mu beta0 / (1 + mu^2/2)
#   beta1c = -theta1s - (8/3) mu [theta0 + 3/4 theta_tw + 3/4 mu theta1s - 3/4 lambda] / (1 - mu^2/2)
# These are Johnson's classical results; here they are the EXACT first-harmonic truncation.
# ---------------------------------------------------------------------------------------------
def _johnson_first_harmonic(gamma, mu, theta0, theta_tw, theta1c, theta1s, lambda_):
    b0 = gamma * (theta0 * (1 + mu**2) / 8 + theta_tw * (1 + 5 * mu**2 / 6) / 10
                  + mu * theta1s / 6 - lambda_ / 6)
    b1s = theta1c - (4.0 / 3.0) * mu * b0 / (1 + mu**2 / 2)
    b1c = -theta1s - (8.0 / 3.0) * mu * (theta0 + 0.75 * theta_tw + 0.75 * mu * theta1s
                                          - 0.75 * lambda_) / (1 - mu**2 / 2)
    return np.array([b0, b1c, b1s])


@pytest.mark.parametrize("mu", [0.1, 0.2, 0.3])
def test_forward_flight_first_harmonic_truncation_is_johnson(mu):
    # n_harm = 1 solves exactly the 3x3 system above (FFT quadrature exact for the band-limited
    # coefficients): agreement to round-off.
    r = solve_flapping(mu=mu, nu_beta2=1.0, n_harm=1, **BASE)
    np.testing.assert_allclose(_first(r), _johnson_first_harmonic(mu=mu, **BASE), rtol=0, atol=ROUNDOFF)


def test_forward_flight_johnson_error_order_in_mu():
    # The converged solution differs from the first-harmonic formulas only through beta_2 and up.
    # beta_2 = O(mu^2): its O(mu) sources cancel (theta_cyc * 2mu s/3 against the beta1 terms of
    # U_P, because for nu2 = 1 cyclic pitch just tilts the hover solution). beta_2 feeds back into
    # the first harmonic through O(mu) coefficients and into the constant through O(mu^2) ones, so
    # the formulas' error is O(mu^3) in beta1c, beta1s and O(mu^4) in beta0 (formulas exact to
    # O(mu^2)). Observed order from mu = 0.025 -> 0.0125 must be within 0.35 of 3 (resp. 4): the
    # next term is one power of mu higher, observed drift of the order between mu=0.05 and 0.0125
    # is < 0.2.
    def err(mu):
        r = solve_flapping(mu=mu, nu_beta2=1.0, n_harm=16, **BASE)
        return np.abs(_first(r) - _johnson_first_harmonic(mu=mu, **BASE))

    e1, e2 = err(0.025), err(0.0125)
    order = np.log(e1 / e2) / np.log(2.0)
    np.testing.assert_allclose(order, [4.0, 3.0, 3.0], atol=0.35)
    # and at mu = 0.3 the classical formulas are still good to a small fraction of beta1
    # (|beta1| ~ 0.07 rad here); bound mu^3 * 0.05 rad ~ 1.4e-3 rad from the O(mu^3) estimate
    # with O(0.05) coefficients (inputs ~ 0.1 rad, divided by 2 for the harmonic coupling).
    assert np.all(err(0.3) < 0.3**3 * 0.05)


# ---------------------------------------------------------------------------------------------
# Reverse-flow integrals. For e = 0, x_root = 0 and a = -mu sin psi in (0, 1) (retreating side),
# |r - a| = (r - a) + 2 (a - r) H(a - r); with int_0^a r^m (a-r)^n dr = a^(m+n+1) m! n!/(m+n+1)!:
#   C_abs = C_ign + gamma a^4/12,   K_abs = K_ign + gamma mu cos psi a^3/6,
#   F_abs = F_ign - gamma [(theta0 + theta_cyc) a^4/12 + theta_tw a^5/30] - gamma lambda a^3/6,
# and, from (b),  C_ign = (g/2)(1/4 + mu s/3),  K_ign = (g/2) mu c (1/3 + mu s/2),
#   F_ign = (g/2)[(theta0 + theta_cyc)(1/4 + 2mu s/3 + mu^2 s^2/2)
#                 + theta_tw (1/5 + mu s/2 + mu^2 s^2/3) - lambda (1/3 + mu s/2)].
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("mu", [0.3, 0.5])
def test_reverse_flow_coefficients_closed_form(mu):
    g, th0, tw, lam = BASE["gamma"], BASE["theta0"], BASE["theta_tw"], BASE["lambda_"]
    psi = np.linspace(0.0, 2 * np.pi, 73)
    s, c = np.sin(psi), np.cos(psi)
    thc = th0 + BASE["theta1c"] * c + BASE["theta1s"] * s
    C_ign = 0.5 * g * (0.25 + mu * s / 3)
    K_ign = 0.5 * g * mu * c * (1 / 3 + mu * s / 2)
    F_ign = 0.5 * g * (thc * (0.25 + 2 * mu * s / 3 + mu**2 * s**2 / 2)
                       + tw * (0.2 + mu * s / 2 + mu**2 * s**2 / 3) - lam * (1 / 3 + mu * s / 2))
    a = np.clip(-mu * s, 0.0, None)
    expected = {
        "ignore": (C_ign, K_ign, F_ign),
        "abs": (C_ign + g * a**4 / 12, K_ign + g * mu * c * a**3 / 6,
                F_ign - g * (thc * a**4 / 12 + tw * a**5 / 30) - g * lam * a**3 / 6),
    }
    for rf, exp in expected.items():
        got = flap_equation_coefficients(psi, mu=mu, reverse_flow=rf, **BASE)
        for gv, ev in zip(got, exp):
            np.testing.assert_allclose(gv, ev, rtol=0, atol=ROUNDOFF)


def test_coefficients_with_offset_cutout_against_quad():
    # General e, x_root, both arms: compare with adaptive quadrature (scipy quad, breakpoint at
    # the reverse-flow boundary); quad on a polynomial is exact to ~1e-15, so round-off tolerance.
    e, x_root, mu = 0.06, 0.2, 0.45
    g, th0, tw, lam = BASE["gamma"], BASE["theta0"], BASE["theta_tw"], BASE["lambda_"]
    r0 = max(e, x_root)
    for arm in ("hinge", "axis"):
        for rf in ("ignore", "abs"):
            psi = np.array([0.3, 1.6, 3.5, 4.4, 4.71, 5.9])
            C, K, F = flap_equation_coefficients(psi, mu=mu, e=e, x_root=x_root, reverse_flow=rf,
                                                 flap_velocity_arm=arm, **BASE)
            for i, ps in enumerate(psi):
                s, c = np.sin(ps), np.cos(ps)
                th = lambda r: th0 + tw * r + BASE["theta1c"] * c + BASE["theta1s"] * s
                ut = lambda r: r + mu * s
                W = (lambda r: abs(ut(r))) if rf == "abs" else ut
                h = (lambda r: r - e) if arm == "hinge" else (lambda r: r)
                pts = [-mu * s] if r0 < -mu * s < 1 else None
                q = lambda f: quad(f, r0, 1.0, points=pts, epsabs=1e-13, epsrel=1e-13)[0]
                assert C[i] == pytest.approx(0.5 * g * q(lambda r: (r - e) * h(r) * W(r)), abs=ROUNDOFF)
                assert K[i] == pytest.approx(0.5 * g * mu * c * q(lambda r: (r - e) * W(r)), abs=ROUNDOFF)
                assert F[i] == pytest.approx(
                    0.5 * g * q(lambda r: (r - e) * W(r) * (th(r) * ut(r) - lam)), abs=ROUNDOFF)


# ---------------------------------------------------------------------------------------------
# (c) Harmonic balance vs time domain at mu = 0.3, both reverse-flow options.
# Tolerance 1e-8 rad (on the harmonics and on beta(psi) at 512 azimuths). Error budget:
#  - time domain: DOP853 with rtol 1e-12 over one revolution; the periodic fixed point amplifies
#    it by |(I - Phi)^-1| ~ 1 (Floquet multipliers |.| ~ 0.04-0.06, strongly damped flap mode),
#    so ~1e-12..1e-11;
#  - harmonic balance: "ignore" has band-limited coefficients, the n_harm = 8 truncation error in
#    beta(psi) is ~1e-12 (super-geometric decay, test (d)); "abs" converges like n_harm^-4..-5
#    (test (d)), n_harm = 32 gives <= ~3e-10 in beta(psi); beta'(psi) converges one order slower
#    (k beta_k), ~1e-8 at n_harm = 32, hence n_harm = 64 (~1.5e-9) where beta' is compared.
# So 1e-8 leaves a >= 5x margin (>= 30x on beta) while still far below any physical effect.
# ---------------------------------------------------------------------------------------------
CASES = [
    dict(),                                                                   # e = 0, no cutout
    dict(e=0.05, x_root=0.15, nu_beta2=nu_beta2_uniform_articulated(0.05)),   # offset + cutout
    dict(e=0.0, x_root=0.1, nu_beta2=1.15, flap_velocity_arm="axis"),        # hinge spring
]


@pytest.mark.parametrize("reverse_flow,n_harm", [("ignore", 8), ("abs", 64)])
@pytest.mark.parametrize("case", range(len(CASES)))
def test_harmonic_balance_vs_time_domain_shooting(reverse_flow, n_harm, case):
    p = dict(BASE, mu=0.3, nu_beta2=1.0, reverse_flow=reverse_flow)
    p.update(CASES[case])
    hb = solve_flapping(n_harm=n_harm, **p)
    td = solve_flapping_time_domain(method="shooting", **p)
    assert hb["success"] and td["success"]
    assert td["periodicity_error"] < 1e-12
    np.testing.assert_allclose(_first(hb), _first(td), rtol=0, atol=1e-8)
    np.testing.assert_allclose(evaluate_beta(hb, td["psi"]), td["beta"], rtol=0, atol=1e-8)
    np.testing.assert_allclose(evaluate_beta(hb, td["psi"], 1), td["dbeta"], rtol=0, atol=1e-8)
    for k in range(2, 5):
        assert hb["beta_c"][k] == pytest.approx(td["beta_c"][k], abs=1e-8)
        assert hb["beta_s"][k] == pytest.approx(td["beta_s"][k], abs=1e-8)


@pytest.mark.parametrize("reverse_flow,n_harm", [("ignore", 8), ("abs", 32)])
def test_harmonic_balance_vs_time_marching(reverse_flow, n_harm):
    # true time marching from rest to a periodic state (same 1e-8 budget as above; the march
    # stops when the state changes < 1e-13 over a revolution, i.e. after ~10 revolutions)
    p = dict(BASE, mu=0.3, nu_beta2=nu_beta2_uniform_articulated(0.04), e=0.04, x_root=0.12,
             reverse_flow=reverse_flow)
    hb = solve_flapping(n_harm=n_harm, **p)
    tm = solve_flapping_time_domain(method="march", **p)
    assert tm["success"], tm["message"]
    np.testing.assert_allclose(_first(hb), _first(tm), rtol=0, atol=1e-8)
    np.testing.assert_allclose(evaluate_beta(hb, tm["psi"]), tm["beta"], rtol=0, atol=1e-8)


def test_reverse_flow_changes_the_answer_at_mu_03():
    # guard against "abs" silently equal to "ignore": at mu = 0.3 the reverse-flow region
    # (r < 0.3 on the retreating side) changes the flap harmonics by O(gamma lambda mu^3 / 6)
    # ~ 1e-3 of a radian-scale input; require a visible (> 1e-5) difference.
    p = dict(BASE, mu=0.3, nu_beta2=1.0)
    a = solve_flapping(reverse_flow="abs", n_harm=16, **p)
    i = solve_flapping(reverse_flow="ignore", n_harm=16, **p)
    assert np.max(np.abs(_first(a) - _first(i))) > 1e-5


# ---------------------------------------------------------------------------------------------
# (d) Convergence with n_harm (reference: n_harm = 128, whose own error is < 1e-12).
# ---------------------------------------------------------------------------------------------
def _fun_err(p, n, ref, psi):
    return np.max(np.abs(evaluate_beta(solve_flapping(n_harm=n, **p), psi) - evaluate_beta(ref, psi)))


def test_convergence_n_harm_ignore_super_geometric():
    # "ignore": C, K, F are trig polynomials (degree 1, 2, 3); harmonic k of beta is driven by
    # harmonics k-1..k-3 through O(gamma mu k) couplings and divided by ~k^2, so |beta_k| falls
    # like (c/k)^k: the error must decrease monotonically and be at round-off by n_harm = 12.
    p = dict(BASE, mu=0.3, nu_beta2=1.0, reverse_flow="ignore")
    psi = np.linspace(0, 2 * np.pi, 257)
    ref = solve_flapping(n_harm=128, **p)
    errs = [_fun_err(p, n, ref, psi) for n in range(1, 9)]
    assert all(b < a for a, b in zip(errs, errs[1:]))
    assert errs[-1] < 1e-11              # observed ~4e-13 at n_harm = 8
    assert _fun_err(p, 12, ref, psi) < ROUNDOFF
    # first harmonics converge even faster (observed 1e-10 at n_harm = 4)
    r4 = solve_flapping(n_harm=4, **p)
    np.testing.assert_allclose(_first(r4), _first(ref), rtol=0, atol=1e-9)


@pytest.mark.parametrize("extra,p_expected", [
    # r0 = 0: the reverse-flow terms of K, F are ~a^3 H(a) (test above): jump in the 3rd psi
    # derivative -> Fourier ~k^-4, beta_k ~k^-6, truncation error of beta(psi) ~ N^-5.
    (dict(), 5.0),
    # r0 = x_root > e: the C, K integrands do not vanish at r0, so the reverse-flow corrections
    # start like (a - r0)^2: jump in the 2nd derivative -> Fourier ~k^-3, beta_k ~k^-5, error ~N^-4.
    (dict(e=0.05, x_root=0.15, nu_beta2=nu_beta2_uniform_articulated(0.05)), 4.0),
])
def test_convergence_n_harm_abs_algebraic(extra, p_expected):
    # observed order between n_harm = 16 and 32 must be within 0.5 of the predicted one (observed
    # 4.8 and 4.1, and the order drifts < 0.2 between 16->32 and 32->64).
    p = dict(BASE, mu=0.3, nu_beta2=1.0, reverse_flow="abs")
    p.update(extra)
    psi = np.linspace(0, 2 * np.pi, 513)
    ref = solve_flapping(n_harm=128, **p)
    e16, e32 = _fun_err(p, 16, ref, psi), _fun_err(p, 32, ref, psi)
    assert abs(np.log2(e16 / e32) - p_expected) < 0.5
    # the first harmonics are far less sensitive to the truncation (observed < 1e-12 at 8)
    r8 = solve_flapping(n_harm=8, **p)
    np.testing.assert_allclose(_first(r8), _first(ref), rtol=0, atol=1e-10)


def test_bad_input_raises_one_line_value_error():
    with pytest.raises(ValueError, match="reverse_flow"):
        solve_flapping(mu=0.3, nu_beta2=1.0, reverse_flow="clip", **BASE)
    with pytest.raises(ValueError, match="n_harm"):
        solve_flapping(mu=0.3, nu_beta2=1.0, n_harm=0, **BASE)
