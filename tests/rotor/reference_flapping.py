"""Independent reference: rigid-blade flapping, classical linear theory (Johnson, Helicopter Theory, ch. 5).

Written from theory only, for tests of the project's rotor model; it imports nothing from the
project (in particular not fmus/rotor). The harmonic-balance solver is pure numpy; the
time-domain cross-check imports scipy lazily.

Conventions (Johnson; docs/standards): the rotor turns counter-clockwise seen from above, azimuth
psi = Omega t, psi = 0 points downstream (blade over the tail), psi = 90 deg is the advancing side.
Nondimensional: lengths by R, velocities by Omega R, time by 1/Omega, ' = d/dpsi.
    theta(r, psi) = theta0 + theta_tw r + theta1c cos psi + theta1s sin psi   (theta0 at the axis)
    beta(psi)     = beta0 + sum_k (beta_kc cos k psi + beta_ks sin k psi)
    U_T = r + mu sin psi
    U_P = lambda + (r - e) beta' + mu beta cos psi    (flap_velocity_arm="hinge", default)
    U_P = lambda + r beta' + mu beta cos psi          (flap_velocity_arm="axis")
lambda is the total uniform inflow ratio, positive down through the disk; beta positive up.
For e = 0 both U_P forms are the classical one (Johnson eq. for U_P in 5.x). For e > 0 the
out-of-plane velocity of a rigid blade hinged at e is (r - e) beta', hence the default.

Flap equation (moment equilibrium about the flap hinge at r = e, small angles, rigid blade):
dimensional, with x the radius, m(x) the mass per length, inertia and centrifugal moments about
the hinge give
    I_beta (beta'' + nu_beta2 beta) = M_aero / Omega^2,
    I_beta = int m (x - eR)^2 dx,  nu_beta2 = 1 + e R S_beta / I_beta + K_spring/(I_beta Omega^2),
    S_beta = int m (x - eR) dx.
For the uniform blade from e to 1 without spring nu_beta2 = 1 + 3e / (2 (1 - e))
(`nu_beta2_uniform_articulated`). The section lift (classical blade element, lift slope a,
chord c, no drag in the flap moment) is L = 1/2 rho a c (Omega R)^2 W (theta U_T - U_P) with
W = U_T ("ignore", classical) or |U_T| ("abs", reverse-flow lift sign fix). Its moment about the
hinge is M_aero = 1/2 rho a c (Omega R)^2 R^2 int_{r0}^{1} (r - e) W (theta U_T - U_P) dr,
r0 = max(e, x_root). Dividing by I_beta Omega^2:
    beta'' + nu_beta2 beta = (gamma / 2) int_{r0}^{1} (r - e) W (theta U_T - U_P) dr,   (1)
    gamma = rho a c R^4 / I_beta,  I_beta ABOUT THE HINGE.
So for e > 0 gamma is NOT the "axis" Lock number gamma_0 = rho a c R^4 / I_0 with
I_0 = m R^3 / 3 (uniform blade, full span, about the shaft): for the uniform blade on [e, 1],
I_beta = m R^3 (1 - e)^3 / 3 and gamma = gamma_0 / (1 - e)^3. The e-effect on the aerodynamics
is entirely in the arm (r - e), the U_P arm and the limit r0; e.g. hover damping is
    (gamma/2) int_e^1 (r - e)^2 r dr = (gamma/8) (1 - e)^3 (1 + e/3)   (x_root <= e, hinge arm),
which is gamma/8 for e = 0 (Johnson).

Equation (1) is linear in beta:  beta'' + C(psi) beta' + (nu_beta2 + K(psi)) beta = F(psi), with
    C = (gamma/2) int (r-e) h W dr,  K = (gamma/2) mu cos psi int (r-e) W dr,
    F = (gamma/2) int (r-e) W (theta U_T - lambda) dr,   h = r - e or r (flap_velocity_arm).
Radial integrals: Gauss-Legendre with n_radial points on [r0, 1]; with reverse_flow="abs" the
interval is split at the reverse-flow boundary r = -mu sin psi (where |U_T| has its kink) and
n_radial points are used on each piece. The integrand is then a polynomial of degree <= 4 in r
on each piece, so the radial quadrature is exact (any n_radial >= 3).

Solvers:
  solve_flapping             harmonic balance (Galerkin in psi, harmonics 0..n_harm, azimuthal
                             projections by FFT of n_psi equally spaced samples).
  solve_flapping_time_domain periodic solution of (1) by solve_ivp with the aerodynamic moment
                             evaluated directly from (beta, beta') (not via C, K, F):
                             "shooting" (affine one-revolution map, fixed point solved) or
                             "march" (from rest until periodic).
"""

from __future__ import annotations

import functools

import numpy as np

__all__ = [
    "FlappingResult",
    "flap_equation_coefficients",
    "nu_beta2_uniform_articulated",
    "solve_flapping",
    "solve_flapping_time_domain",
    "evaluate_beta",
]

_REVERSE_FLOW = ("ignore", "abs")
_ARMS = ("hinge", "axis")


class FlappingResult(dict):
    """dict with attribute access (like scipy.optimize.OptimizeResult)."""

    def __getattr__(self, name):
        try:
            return self[name]
        except KeyError as exc:
            raise AttributeError(name) from exc

    __setattr__ = dict.__setitem__


def nu_beta2_uniform_articulated(e: float) -> float:
    """nu_beta^2 = 1 + e S_beta / I_beta for a uniform blade on [e, 1] with no hinge spring."""
    return 1.0 + 1.5 * e / (1.0 - e)


def _check(gamma, mu, e, x_root, reverse_flow, n_harm, n_radial, flap_velocity_arm):
    if reverse_flow not in _REVERSE_FLOW:
        raise ValueError(f"reverse_flow: expected one of {_REVERSE_FLOW}, got {reverse_flow!r}")
    if flap_velocity_arm not in _ARMS:
        raise ValueError(f"flap_velocity_arm: expected one of {_ARMS}, got {flap_velocity_arm!r}")
    if not (0.0 <= e < 1.0):
        raise ValueError(f"e: hinge offset must be in [0, 1), got {e!r}")
    if not (0.0 <= x_root < 1.0):
        raise ValueError(f"x_root: root cutout must be in [0, 1), got {x_root!r}")
    if gamma <= 0.0:
        raise ValueError(f"gamma: Lock number must be > 0, got {gamma!r}")
    if mu < 0.0:
        raise ValueError(f"mu: advance ratio must be >= 0, got {mu!r}")
    if int(n_harm) != n_harm or n_harm < 1:
        raise ValueError(f"n_harm: must be an integer >= 1, got {n_harm!r}")
    if int(n_radial) != n_radial or n_radial < 3:
        raise ValueError(f"n_radial: must be an integer >= 3, got {n_radial!r}")


@functools.lru_cache(maxsize=16)
def _leggauss(n):
    return np.polynomial.legendre.leggauss(n)


def _radial_nodes(psi, mu, r0, n_radial, reverse_flow):
    """Gauss-Legendre nodes/weights on [r0, 1] for each psi, shape (len(psi), n).

    With "abs" the interval is split at r = -mu sin psi (clipped to [r0, 1]) so that each piece
    has a polynomial integrand; a piece of zero length gets zero weights.
    """
    x, w = _leggauss(int(n_radial))
    psi = np.atleast_1d(np.asarray(psi, dtype=float))
    if reverse_flow == "ignore":
        r = r0 + (1.0 - r0) * 0.5 * (x + 1.0)
        wr = 0.5 * (1.0 - r0) * w
        return np.broadcast_to(r, (psi.size, r.size)), np.broadcast_to(wr, (psi.size, r.size))
    a = np.clip(-mu * np.sin(psi), r0, 1.0)[:, None]
    r = np.concatenate([r0 + (a - r0) * 0.5 * (x + 1.0), a + (1.0 - a) * 0.5 * (x + 1.0)], axis=1)
    wr = np.concatenate([0.5 * (a - r0) * w, 0.5 * (1.0 - a) * w], axis=1)
    return r, wr


def flap_equation_coefficients(psi, gamma, mu, theta0, theta_tw, theta1c, theta1s, lambda_,
                               e=0.0, x_root=0.0, reverse_flow="ignore", n_radial=400,
                               flap_velocity_arm="hinge"):
    """C(psi), K(psi), F(psi) of beta'' + C beta' + (nu_beta2 + K) beta = F (module docstring)."""
    psi = np.atleast_1d(np.asarray(psi, dtype=float))
    r0 = max(e, x_root)
    r, w = _radial_nodes(psi, mu, r0, n_radial, reverse_flow)
    s, c = np.sin(psi)[:, None], np.cos(psi)[:, None]
    ut = r + mu * s
    wgt = np.abs(ut) if reverse_flow == "abs" else ut
    d = r - e                                   # moment arm about the hinge
    h = d if flap_velocity_arm == "hinge" else r  # arm of beta' in U_P
    theta = theta0 + theta_tw * r + theta1c * c + theta1s * s
    half = 0.5 * gamma
    C = half * np.sum(w * d * h * wgt, axis=1)
    K = half * mu * c[:, 0] * np.sum(w * d * wgt, axis=1)
    F = half * np.sum(w * d * wgt * (theta * ut - lambda_), axis=1)
    return C, K, F


def _basis(psi, n_harm):
    """Real Fourier basis [1, cos psi, sin psi, ..., cos N psi, sin N psi] and its derivatives."""
    k = np.arange(1, n_harm + 1)
    kp = np.outer(psi, k)
    ck, sk = np.cos(kp), np.sin(kp)
    m = psi.size
    phi = np.empty((m, 2 * n_harm + 1))
    dphi = np.zeros_like(phi)
    ddphi = np.zeros_like(phi)
    phi[:, 0] = 1.0
    phi[:, 1::2], phi[:, 2::2] = ck, sk
    dphi[:, 1::2], dphi[:, 2::2] = -k * sk, k * ck
    ddphi[:, 1::2], ddphi[:, 2::2] = -(k**2) * ck, -(k**2) * sk
    return phi, dphi, ddphi


def _fft_project(samples, n_harm):
    """Fourier coefficients [a0, a1, b1, ..., aN, bN] of equally spaced periodic samples (axis 0).

    Trapezoidal (= FFT) quadrature: exact for trigonometric polynomials of degree < n_psi.
    """
    m = samples.shape[0]
    f = np.fft.rfft(samples, axis=0) / m
    out = np.empty((2 * n_harm + 1,) + samples.shape[1:])
    out[0] = f[0].real
    out[1::2] = 2.0 * f[1:n_harm + 1].real
    out[2::2] = -2.0 * f[1:n_harm + 1].imag
    return out


def _default_n_psi(n_harm, reverse_flow):
    # "ignore": C, K, F are trig polynomials of degree 1, 2, 3, so every projected product has
    # degree <= 2 n_harm + 2 and n_psi >= 2 n_harm + 3 samples integrate it exactly.
    # "abs": |U_T| makes C, K, F only finitely smooth in psi (Fourier tails ~ k^-3..k^-5), so
    # the projection is not exact; 4096 samples put the aliasing error well below 1e-10.
    if reverse_flow == "ignore":
        return 2 * n_harm + 8
    return max(4096, 16 * (n_harm + 1))


def solve_flapping(gamma, mu, nu_beta2, theta0, theta_tw, theta1c, theta1s, lambda_, e=0.0,
                   x_root=0.0, reverse_flow="ignore", n_harm=8, n_radial=400, n_psi=None,
                   flap_velocity_arm="hinge"):
    """Steady periodic flapping by harmonic balance (Galerkin in psi on harmonics 0..n_harm).

    Angles in radians. Returns a FlappingResult (a dict, also attribute access) with
      beta0, beta1c, beta1s         first-harmonic flap coefficients (rad)
      beta_c[k], beta_s[k]          all harmonics k = 0..n_harm (beta_s[0] = 0, beta_c[0] = beta0)
      residual_max                  max |residual of (1)| on the psi grid (truncation indicator)
      success, message, n_harm, n_psi, params
    """
    _check(gamma, mu, e, x_root, reverse_flow, n_harm, n_radial, flap_velocity_arm)
    n_harm = int(n_harm)
    if n_psi is None:
        n_psi = _default_n_psi(n_harm, reverse_flow)
    if n_psi < 2 * n_harm + 3:
        raise ValueError(f"n_psi: need >= 2*n_harm+3 = {2 * n_harm + 3}, got {n_psi}")
    psi = 2.0 * np.pi * np.arange(n_psi) / n_psi
    C, K, F = flap_equation_coefficients(psi, gamma, mu, theta0, theta_tw, theta1c, theta1s,
                                         lambda_, e, x_root, reverse_flow, n_radial,
                                         flap_velocity_arm)
    phi, dphi, ddphi = _basis(psi, n_harm)
    # residual of each basis function, sampled: L[phi_j] = phi_j'' + C phi_j' + (nu2 + K) phi_j
    L = ddphi + C[:, None] * dphi + (nu_beta2 + K)[:, None] * phi
    A = _fft_project(L, n_harm)       # Galerkin: residual orthogonal to harmonics 0..n_harm
    b = _fft_project(F, n_harm)
    x = np.linalg.solve(A, b)
    resid = L @ x - F
    beta_c = np.concatenate([[x[0]], x[1::2]])
    beta_s = np.concatenate([[0.0], x[2::2]])
    cond = np.linalg.cond(A)
    ok = bool(np.isfinite(x).all() and cond < 1e12)
    return FlappingResult(
        beta0=float(x[0]), beta1c=float(x[1]), beta1s=float(x[2]),
        beta_c=beta_c, beta_s=beta_s, coefficients=x,
        residual_max=float(np.max(np.abs(resid))), condition=float(cond),
        success=ok, message="harmonic balance solved" if ok else "ill-conditioned system",
        n_harm=n_harm, n_psi=int(n_psi),
        params=dict(gamma=gamma, mu=mu, nu_beta2=nu_beta2, theta0=theta0, theta_tw=theta_tw,
                    theta1c=theta1c, theta1s=theta1s, lambda_=lambda_, e=e, x_root=x_root,
                    reverse_flow=reverse_flow, n_radial=n_radial,
                    flap_velocity_arm=flap_velocity_arm),
    )


def evaluate_beta(result, psi, derivative=0):
    """beta(psi) (or its first/second derivative) of a harmonic-balance result."""
    psi = np.atleast_1d(np.asarray(psi, dtype=float))
    k = np.arange(len(result["beta_c"]))
    kp = np.outer(psi, k)
    bc, bs = result["beta_c"], result["beta_s"]
    if derivative == 0:
        return np.cos(kp) @ bc + np.sin(kp) @ bs
    if derivative == 1:
        return np.cos(kp) @ (k * bs) - np.sin(kp) @ (k * bc)
    if derivative == 2:
        return -(np.cos(kp) @ (k**2 * bc) + np.sin(kp) @ (k**2 * bs))
    raise ValueError(f"derivative: expected 0, 1 or 2, got {derivative!r}")


def _kink_azimuths(mu, r0):
    """Azimuths in (0, 2 pi) where the reverse-flow boundary -mu sin psi crosses r0 or 1."""
    out = []
    for rb in (r0, 1.0):
        if 0.0 < rb < mu or (rb == 0.0 and mu > 0.0):
            a = np.arcsin(rb / mu)
            out += [np.pi + a, 2.0 * np.pi - a]
    return sorted(p for p in set(out) if 0.0 < p < 2.0 * np.pi)


def solve_flapping_time_domain(gamma, mu, nu_beta2, theta0, theta_tw, theta1c, theta1s, lambda_,
                               e=0.0, x_root=0.0, reverse_flow="ignore", n_radial=16,
                               flap_velocity_arm="hinge", method="shooting", n_samples=512,
                               rtol=1e-12, atol=1e-14, max_revs=200, tol_periodic=1e-13):
    """Periodic flapping from time integration of (1) with scipy.integrate.solve_ivp (DOP853).

    The right-hand side evaluates the hinge moment (gamma/2) int (r-e) W (theta U_T - U_P) dr
    directly from (psi, beta, beta'), independently of flap_equation_coefficients. In "abs" mode
    the integration is split at the azimuths where the coefficients are not smooth.
    method="shooting": the one-revolution map x(0) -> x(2 pi) is affine; it is built from three
    integrations and its fixed point solved. method="march": integrate from rest revolution by
    revolution until |x(2 pi n) - x(2 pi (n-1))| < tol_periodic.
    n_radial defaults to 16 (not 400): on each radial piece the integrand is a polynomial of degree
    <= 4, so 3 points are already exact, and a different rule from solve_flapping's keeps the
    cross-check from sharing quadrature nodes.
    Returns a FlappingResult with psi (n_samples equally spaced on [0, 2 pi)), beta, dbeta,
    beta0/beta1c/beta1s and beta_c/beta_s (FFT of the samples), x0, success, message, nit.
    """
    from scipy.integrate import solve_ivp

    _check(gamma, mu, e, x_root, reverse_flow, 1, n_radial, flap_velocity_arm)
    if method not in ("shooting", "march"):
        raise ValueError(f"method: expected 'shooting' or 'march', got {method!r}")
    r0 = max(e, x_root)
    half = 0.5 * gamma

    xg, wg = _leggauss(int(n_radial))

    def rhs(psi, y):
        beta, dbeta = y
        s, c = np.sin(psi), np.cos(psi)
        if reverse_flow == "abs":
            a = min(max(-mu * s, r0), 1.0)      # reverse-flow boundary: split there
            r = np.concatenate([r0 + (a - r0) * 0.5 * (xg + 1.0), a + (1.0 - a) * 0.5 * (xg + 1.0)])
            w = np.concatenate([0.5 * (a - r0) * wg, 0.5 * (1.0 - a) * wg])
        else:
            r = r0 + (1.0 - r0) * 0.5 * (xg + 1.0)
            w = 0.5 * (1.0 - r0) * wg
        ut = r + mu * s
        arm = (r - e) if flap_velocity_arm == "hinge" else r
        up = lambda_ + arm * dbeta + mu * beta * c
        theta = theta0 + theta_tw * r + theta1c * c + theta1s * s
        wgt = np.abs(ut) if reverse_flow == "abs" else ut
        moment = half * np.dot(w, (r - e) * wgt * (theta * ut - up))
        return [dbeta, moment - nu_beta2 * beta]

    breaks = [0.0] + (_kink_azimuths(mu, r0) if reverse_flow == "abs" else []) + [2.0 * np.pi]

    def one_rev(x0, t_eval=None):
        """Integrate one revolution from x0; optionally sample at t_eval (sorted, in [0, 2 pi))."""
        y = np.asarray(x0, dtype=float)
        ts, ys = [], []
        for a, b in zip(breaks[:-1], breaks[1:]):
            te = None
            if t_eval is not None:
                # b appended so the last column is the state at the end of the piece
                te = np.concatenate([t_eval[(t_eval >= a) & (t_eval < b)], [b]])
            sol = solve_ivp(rhs, (a, b), y, method="DOP853", rtol=rtol, atol=atol, t_eval=te)
            if not sol.success:
                raise RuntimeError(f"solve_ivp failed on [{a}, {b}]: {sol.message}")
            y = sol.y[:, -1]
            if t_eval is not None:
                ts.append(sol.t[:-1])
                ys.append(sol.y[:, :-1])
        if t_eval is None:
            return y
        return y, np.concatenate(ts), np.concatenate(ys, axis=1)

    nit = 0
    if method == "shooting":
        # P(x) = Phi x + q is affine: q = P(0), Phi columns = P(e_i) - q.
        q = one_rev([0.0, 0.0])
        Phi = np.column_stack([one_rev([1.0, 0.0]) - q, one_rev([0.0, 1.0]) - q])
        x0 = np.linalg.solve(np.eye(2) - Phi, q)
        nit = 3
        msg = "fixed point of the one-revolution map"
        ok = True
        floquet = np.linalg.eigvals(Phi)
    else:
        x0 = np.zeros(2)
        ok = False
        floquet = None
        for nit in range(1, max_revs + 1):
            x1 = one_rev(x0)
            done = np.max(np.abs(x1 - x0)) < tol_periodic
            x0 = x1
            if done:
                ok = True
                break
        msg = (f"periodic after {nit} revolutions" if ok
               else f"not periodic after {max_revs} revolutions")

    psi = 2.0 * np.pi * np.arange(n_samples) / n_samples
    xend, t, y = one_rev(x0, t_eval=psi)
    coef = _fft_project(y[0], n_samples // 2 - 1)
    beta_c = np.concatenate([[coef[0]], coef[1::2]])
    beta_s = np.concatenate([[0.0], coef[2::2]])
    return FlappingResult(
        psi=t, beta=y[0], dbeta=y[1], x0=x0, periodicity_error=float(np.max(np.abs(xend - x0))),
        beta0=float(beta_c[0]), beta1c=float(beta_c[1]), beta1s=float(beta_s[1]),
        beta_c=beta_c, beta_s=beta_s, floquet_multipliers=floquet,
        success=ok, message=msg, nit=nit, method=method,
    )
