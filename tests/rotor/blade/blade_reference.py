"""Independent references for the blade tests (no use of the element code).

Frobenius power series for the uniform rotating cantilever (Euler-Bernoulli,
inextensible, no Coriolis): with xi = x/L, lambda = Omega sqrt(rho L^4/EI),
mu^2 = omega^2 rho L^4 / EI (+ lambda^2 for the in-plane (lag) case, whose
equation carries the -m Omega^2 v term):

    y'''' - (lambda^2/2) [(1 - xi^2) y']' - mu^2 y = 0,
    y(0) = y'(0) = 0,  y''(1) = y'''(1) = 0.

y = sum a_n xi^n with a_0 = a_1 = 0 and
    a_{n+4} = [lambda^2/2 ((n+2)(n+1) a_{n+2} - n(n+1) a_n) + mu^2 a_n] / ((n+4)(n+3)(n+2)(n+1)).
The series is entire (polynomial coefficients), so it converges at xi = 1; 260
terms (far past the point where they underflow below 1e-17 of the sums) are summed. Roots of the 2x2 boundary
determinant are bracketed on a grid and refined with brentq.
"""
import numpy as np
from scipy.optimize import brentq


def _series(lam, mu, a2, a3, nmax=260):
    """Second and third derivatives at xi = 1 of the series with a_2 = a2, a_3 = a3 (mu: array)."""
    mu = np.asarray(mu, dtype=float)
    a = [np.zeros_like(mu), np.zeros_like(mu), a2 + 0.0 * mu, a3 + 0.0 * mu]
    d2 = 2.0 * a[2] + 6.0 * a[3]
    d3 = 6.0 * a[3]
    for n in range(0, nmax):
        an = (0.5 * lam**2 * ((n + 2) * (n + 1) * a[n + 2] - n * (n + 1) * a[n]) + mu**2 * a[n]) \
            / ((n + 4) * (n + 3) * (n + 2) * (n + 1))
        a.append(an)
        k = n + 4
        d2 = d2 + k * (k - 1) * an
        d3 = d3 + k * (k - 1) * (k - 2) * an
    return d2, d3


def _det(lam, mu):
    p2, p3 = _series(lam, mu, 1.0, 0.0)
    q2, q3 = _series(lam, mu, 0.0, 1.0)
    return p2 * q3 - p3 * q2


def cantilever_mu(lam, n_roots, mu_max=120.0):
    """First n_roots nondimensional roots mu of the rotating cantilever."""
    grid = np.linspace(0.5, mu_max, 2400)
    vals = _det(lam, grid)
    roots = []
    for i in np.where(np.sign(vals[:-1]) != np.sign(vals[1:]))[0]:
        roots.append(brentq(lambda m: float(_det(lam, m)), grid[i], grid[i + 1], xtol=1e-14, rtol=1e-15))
        if len(roots) == n_roots:
            break
    return np.array(roots)


def flap_frequencies(lam, EI, rho, L, n=2):
    """Rotating-cantilever flap frequencies [rad/s] at lambda = Omega sqrt(rho L^4 / EI)."""
    return cantilever_mu(lam, n) * np.sqrt(EI / (rho * L**4))


def lag_frequencies(lam, EI, rho, L, n=1):
    """In-plane: omega^2 = (mu^2 - lambda^2) EI/(rho L^4), lambda with the lag EI."""
    mu = cantilever_mu(lam, n + 2)
    w2 = mu**2 - lam**2
    return np.sqrt(w2[w2 > 0][:n] * EI / (rho * L**4))
