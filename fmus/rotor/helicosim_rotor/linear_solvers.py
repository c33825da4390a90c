"""Linear solves of the linearized periodic system (eq. 31 after collocation), one blade at a time.

Each Newton (or chord) step of the periodic solver (periodic.py) needs J^{-1} r for the
collocation Jacobian J of one blade (the blades couple only through lambda_0, which
periodic.Linearization handles by bordering). J is given pointwise by the blocks
A = dR/dq, B = dR/dq', C = dR/dq'' at the n_t instants (PeriodicProblem.blade_jacobian /
blade_operator). Here are the ways of solving with it and the choice among them:

- DenseLU: dense LU of the whole blade system (n_t ndof squared), direct;
- AveragedPreconditioner: the azimuth-averaged operator, block diagonal per harmonic
  (cheap; enough in hover);
- BandedPreconditioner: the cyclic-banded harmonic-balance operator, the coefficients'
  azimuthal variation kept to BANDWIDTH per rev (forward flight);
- blade_solver: dense LU for small systems, else GMRES on the exact matrix-free operator
  with those preconditioners.

All preconditioner objects are picklable and immutable once built (they are kept across
Newton iterations and periodic solves, and in the FMU state).
"""
from __future__ import annotations

import numpy as np
import scipy.linalg

# blade systems up to DIRECT_LIMIT (n_t * ndof) are solved by dense LU; up to DENSE_LIMIT
# the dense LU serves as GMRES preconditioner (an LU of 3000 costs about 1 s on one core;
# kept, it makes the later chord steps a few Krylov iterations); beyond, the banded one
DIRECT_LIMIT = 1500
DENSE_LIMIT = 3000
# coefficient harmonics kept in the banded harmonic-balance preconditioner
BANDWIDTH = 3
# a kept (stale) preconditioner is used while GMRES needs at most this many iterations
# with it; beyond, a fresh one (one LU) is cheaper than the extra iterations (measured on
# coupled forward flight: 6 and 12 alike, 25 about 20 % slower)
STALE_GMRES_LIMIT = 12


class DenseLU:
    """r -> J^{-1} r by the dense LU factors (picklable, immutable once built)."""

    def __init__(self, factors):
        self.factors = factors

    def __call__(self, r):
        return scipy.linalg.lu_solve(self.factors, r, check_finite=False)


class AveragedPreconditioner:
    """r -> P_k^{-1} r_k per harmonic (picklable, immutable once built)."""

    def __init__(self, Pinv):
        self.Pinv = Pinv

    def __call__(self, r):
        nt, n = self.Pinv.shape[:2]
        R = np.fft.fft(np.asarray(r, dtype=float).reshape(nt, n), axis=0)
        return np.real(np.fft.ifft(np.einsum("kij,kj->ki", self.Pinv, R), axis=0)).reshape(-1)


class BandedPreconditioner:
    """r -> J_band^{-1} r with the banded LU of banded_preconditioner (picklable, immutable
    once built)."""

    def __init__(self, lu, piv, kl, ku, order):
        self.lu, self.piv, self.kl, self.ku, self.order = lu, piv, kl, ku, order

    def __call__(self, r):
        from scipy.linalg import lapack
        nt = self.order.size
        R = np.fft.fft(np.asarray(r, dtype=float).reshape(nt, -1), axis=0)
        x, _ = lapack.zgbtrs(self.lu, self.kl, self.ku, R[self.order].reshape(-1), self.piv)
        Z = np.empty_like(R)
        Z[self.order] = x.reshape(R.shape)
        return np.real(np.fft.ifft(Z, axis=0)).reshape(-1)


def harmonic_coefficients(problem, A, B, C):
    """s_k = i Omega k of the grid's Fourier modes and the blocks' Fourier coefficients
    X^_d (X(psi_j) = sum_d X^_d exp(i d psi_j)): in this basis the collocation operator
    is exactly J_kl = A^_(k-l) + B^_(k-l) s_l + C^_(k-l) s_l^2 (cyclic k - l)."""
    nt = problem.nt
    kk = np.fft.fftfreq(nt, d=1.0 / nt)
    if nt % 2 == 0:
        kk[nt // 2] = 0.0                 # as in fourier.differentiation_matrix
    return 1j * problem.omega * kk, [np.fft.fft(X, axis=0) / nt for X in (A, B, C)]


def averaged_preconditioner(problem, A, B, C):
    """J with the azimuth-averaged blocks J_kk = A^_0 + B^_0 s_k + C^_0 s_k^2: block
    diagonal per harmonic (enough in hover, where the coefficients vary little)."""
    s, (Ah, Bh, Ch) = harmonic_coefficients(problem, A, B, C)
    P = Ah[0][None] + s[:, None, None] * Bh[0][None] + (s ** 2)[:, None, None] * Ch[0][None]
    return AveragedPreconditioner(np.linalg.inv(P))


def banded_preconditioner(problem, A, B, C, bandwidth: int = BANDWIDTH):
    """J in the harmonic basis with the coefficients' azimuthal variation kept up to
    `bandwidth` per rev: J_kl for cyclic |k - l| <= bandwidth (harmonic balance with
    the coefficient spectrum truncated; exact spectral derivatives). Cyclic, because
    on the collocation grid the highest harmonics +K and -K are neighbours (a 1/rev
    coefficient times the K/rev response aliases to -K/rev); for the stiff axial DOFs,
    whose high harmonics are not small, dropping those corners spoils the
    preconditioner. With the harmonics interleaved (0, 1, -1, 2, -2, ...) every cyclic
    neighbour pair within `bandwidth` lies within 2 bandwidth + 1 positions, so the
    matrix is block banded and LAPACK's banded LU (zgbtrf) factorizes it in
    O(n_t n^3 b^2), without the fill a general sparse LU suffers on the cyclic
    pattern. Forward flight needs this: the azimuthal variation of the tangent
    (axial-bending coupling through the flap slope, aerodynamic damping) is felt at
    all harmonics, not only the low ones."""
    from scipy.linalg import lapack
    nt, n = problem.nt, problem.ndof
    order = np.array([0] + [k % nt for j in range(1, nt // 2 + 1) for k in (j, -j)])
    order = order[np.sort(np.unique(order, return_index=True)[1])]     # even nt: Nyquist once
    s, (Ah, Bh, Ch) = harmonic_coefficients(problem, A, B, C)
    m = max(0, min(int(bandwidth), nt // 2))
    w = min(2 * m + 1, nt - 1)                                      # block bandwidth
    kl = ku = (w + 1) * n - 1
    ab = np.zeros((2 * kl + ku + 1, nt * n), dtype=complex)
    p_, r_ = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    for dl in range(-w, w + 1):
        a = np.arange(max(0, -dl), min(nt, nt - dl))
        k, l = order[a], order[a + dl]
        d = (k - l) % nt
        keep = np.minimum(d, nt - d) <= m
        a, k, l, d = a[keep], k[keep], l[keep], d[keep]
        if a.size == 0:
            continue
        blk = Ah[d] + Bh[d] * s[l][:, None, None] + Ch[d] * (s[l] ** 2)[:, None, None]
        # LAPACK band storage: ab[kl + ku + i - j, j] = J[i, j]
        rows = kl + ku - dl * n + p_ - r_
        cols = (a + dl)[:, None, None] * n + r_[None]
        ab[np.broadcast_to(rows, cols.shape), cols] = blk
    lu, piv, info = lapack.zgbtrf(ab, kl, ku)
    if info != 0:
        raise np.linalg.LinAlgError(f"banded harmonic preconditioner is singular (zgbtrf info {info})")
    return BandedPreconditioner(lu, piv, kl, ku, order)


def dense_factor(problem, A, B, C):
    """Dense LU of one blade's collocation Jacobian (picklable). Double precision: a
    single-precision LU is not accurate enough as preconditioner for the stiff axial
    DOFs (GMRES stalls near 1e-7)."""
    return DenseLU(scipy.linalg.lu_factor(problem.blade_jacobian(A, B, C), overwrite_a=True,
                                          check_finite=False))


def blade_solver(problem, A, B, C, method: str = "auto", key=None):
    """A function (rhs, rtol) -> J^{-1} rhs for one blade of `problem` (periodic.PeriodicProblem).

    Small systems (n_t ndof <= DIRECT_LIMIT, e.g. rigid blades, or method "dense") are
    solved directly by dense LU. Larger ones use GMRES on the exact (matrix-free)
    operator with one of three preconditioners: the azimuth-averaged operator (cheap,
    enough in hover), tried briefly first; then the dense LU of the whole blade system
    when n_t ndof <= DENSE_LIMIT, else the cyclic-banded harmonic-balance operator
    (forward flight). The one that worked is tried first next time (problem.preferred_path).
    A preconditioner built from an earlier linearization of the same blade (`key`, kept in
    `problem.preconditioners` across Newton iterations and across periodic solves when the
    caller shares the dict) is reused while GMRES stays fast with it: the operator is
    always the current one, so staleness costs only Krylov iterations. If no
    preconditioner reaches the tolerance the step fails loudly.
    """
    size = problem.nt * problem.ndof
    if method == "dense" or (method == "auto" and size <= DIRECT_LIMIT):
        lu = dense_factor(problem, A, B, C)
        return lambda rhs, rtol=0.0: lu(rhs)
    import scipy.sparse.linalg as spla
    matvec = problem.blade_operator(A, B, C)
    J = spla.LinearOperator((size, size), matvec=matvec, dtype=float)
    # (preconditioner, GMRES restart, restarts)
    makers = [(lambda: averaged_preconditioner(problem, A, B, C), 40, 1)]
    if size <= DENSE_LIMIT:
        makers.append((lambda: dense_factor(problem, A, B, C), 60, 2))
    else:
        makers.append((lambda: banded_preconditioner(problem, A, B, C, BANDWIDTH), 100, 4))
    store = problem.preconditioners
    fresh = {}

    def attempt(M, restart, restarts, rhs, rtol, nrm):
        count = [0]
        M = spla.LinearOperator((size, size), matvec=M, dtype=float)
        x, _ = spla.gmres(J, rhs, M=M, rtol=rtol, atol=0.0, restart=restart, maxiter=restarts,
                          callback=lambda _r: count.__setitem__(0, count[0] + 1), callback_type="pr_norm")
        # GMRES can stall just short of a tight tolerance at the round-off floor of
        # the operator: judge by the true residual, not by info
        return x, float(np.linalg.norm(matvec(x) - rhs)) / nrm, count[0]

    def solve(rhs, rtol=1e-10):
        if not np.any(rhs):
            return np.zeros_like(rhs)
        nrm = float(np.linalg.norm(rhs))
        best = np.inf
        kept = store.get(key)
        if kept is not None and kept[0] >= len(makers):
            kept = None
        preferred = kept[0] if kept is not None else problem.preferred_path
        for i in sorted(range(len(makers)), key=lambda i: i != preferred):
            make, restart, restarts = makers[i]
            if kept is not None and kept[0] == i and i not in fresh:
                x, achieved, its = attempt(kept[1], restart, restarts, rhs, rtol, nrm)
                if achieved <= 10.0 * rtol and its <= STALE_GMRES_LIMIT:
                    return x
                best = min(best, achieved)
            if i not in fresh:
                fresh[i] = make()
            x, achieved, its = attempt(fresh[i], restart, restarts, rhs, rtol, nrm)
            if achieved <= 10.0 * rtol:
                problem.preferred_path = i
                if key is not None:
                    store[key] = (i, fresh[i])
                return x
            best = min(best, achieved)
        raise RuntimeError("GMRES did not converge on the linearized periodic system "
                           f"(best relative residual {best:.2e}, wanted {rtol:.1e})")

    return solve
