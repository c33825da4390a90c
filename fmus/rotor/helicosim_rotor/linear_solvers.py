"""Linear solves of the linearized periodic system (eq. 31 after collocation), one blade at a time.

Each Newton (or chord) step of the periodic solver (periodic.py) needs J^{-1} r for the
collocation Jacobian J of one blade (the blades couple only through lambda_0, which
periodic.Linearization handles by bordering). J is given pointwise by the blocks
A = dR/dq, B = dR/dq', C = dR/dq'' at the n_t instants (PeriodicProblem.blade_jacobian /
blade_operator). Here are the ways of solving with it and the choice among them:

- DenseLU: dense LU of the whole blade system (n_t ndof squared), direct;
- SparseLU: sparse LU of the whole blade system in DOF-major order (the finite elements
  couple only neighbouring DOFs), direct, for systems too large for the dense LU;
- AveragedPreconditioner: the azimuth-averaged operator, block diagonal per harmonic
  (cheap; enough in hover);
- BandedPreconditioner: the cyclic-banded harmonic-balance operator, the coefficients'
  azimuthal variation kept to `bandwidth` per rev (forward flight);
- blade_solver: dense LU for small systems, else a chain of stages (issue 12): GMRES on the
  exact matrix-free operator with the preconditioners above, ending in a direct solve
  (dense LU up to DENSE_LIMIT unknowns, sparse LU beyond), so that a nonsingular blade
  system is always solved. Which stages delivered the corrections is logged in the
  problem (PeriodicResult.linear_path / linear_log).

All preconditioner objects are picklable and immutable once built (they are kept across
Newton iterations and periodic solves, and in the FMU state).
"""
from __future__ import annotations

import contextlib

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
# with it; beyond, a fresh one (one LU) is cheaper than the extra iterations: a fresh LU
# of the current matrix serves every later right-hand side of its linearization in 1-2
# iterations (the rotor's derivative alone solves 30). Measured (rotor FMU time of coupled
# runs, one BLAS thread, 2 runs each, after the in-place dense assembly): 12 -> 4 took
# forward.toml 5.0-5.5 -> 3.9-4.4 s, forward-stiff 4.5-4.8 -> 3.7-4.0 s, forward-trimmed
# 8.7-9.0 -> 7.7-8.2 s, forward at 64 steps (the sparse LU) 21.2-21.7 -> 16.3-16.7 s,
# hingeless-forward 7.2-7.7 -> 6.7-6.9 s, hover unchanged; 6 was as fast as 4, and so was
# keeping 12 but building a fresh one after a kept one had needed more than 2-3 iterations
# (before the in-place assembly, when an LU cost more, 6 and 12 had been alike)
STALE_GMRES_LIMIT = 4


def _hugepage_switch():
    """numpy's switch of its transparent-huge-page hint (madvise(MADV_HUGEPAGE) on every
    array of 4 MB or more; the NUMPY_MADVISE_HUGEPAGE environment variable), or None."""
    for mod in ("numpy._core.multiarray", "numpy.core.multiarray"):     # numpy 2, numpy 1.26
        try:
            return getattr(__import__(mod, fromlist=["_set_madvise_hugepage"]), "_set_madvise_hugepage")
        except (ImportError, AttributeError):
            continue
    return None


_SET_MADVISE_HUGEPAGE = _hugepage_switch()


@contextlib.contextmanager
def small_pages():
    """Within: numpy's new arrays without its huge-page hint; the hint's setting (the host
    process's) is restored on leaving.

    Around the assembly of the dense blade Jacobian (dense_factor): 58 MB at 8 elements and
    36 steps, new at every factorization, written once and factored in place. Where the
    kernel honours the hint by direct compaction (Linux's default transparent_hugepage
    defrag = madvise), every first touch of a 2 MB page costs a compaction and a 2 MB
    zeroing. Measured with perf on an elastic forward run: the kernel's clear_page under this
    assembly took 0.6-1.2 s of a 6.7 s run with the hint, 0.2 s without, and the user time
    was the same either way (the LU gains nothing from huge pages here). Not around the
    sparse LU's builds: there the effect was mixed (a coupled run at 64 steps lost 1.6 s of
    kernel time with it, but an isolated solve after other solves in the same process ran
    3 s slower; docs/performance.md)."""
    if _SET_MADVISE_HUGEPAGE is None:
        yield
        return
    previous = _SET_MADVISE_HUGEPAGE(False)
    try:
        yield
    finally:
        _SET_MADVISE_HUGEPAGE(previous)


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
    with small_pages():
        J = problem.blade_jacobian(A, B, C)
    return DenseLU(scipy.linalg.lu_factor(J, overwrite_a=True, check_finite=False))


class SparseLU:
    """r -> J^{-1} r by SuperLU of the exact collocation Jacobian in DOF-major order (index
    i n_t + t): the blade's finite elements couple a DOF only to its neighbours (a bandwidth
    of ~14 DOFs), so the fill stays within a band of ~15 n_t and the factorization costs
    O(n_t^3 ndof) instead of the dense O(n_t^3 ndof^3); hinge DOFs, which couple to all
    others, are ordered last (sparse_factor). Picklable: the factors are rebuilt
    from the kept matrix on unpickling (the same factors, SuperLU being deterministic)."""

    def __init__(self, matrix, perm):
        self.matrix, self.perm = matrix, perm     # CSC (DOF-major); perm: (t, i) index -> DOF-major index
        self._factor()

    def _factor(self):
        import scipy.sparse.linalg as spla
        self._lu = spla.splu(self.matrix, permc_spec="COLAMD")

    def __getstate__(self):
        return {"matrix": self.matrix, "perm": self.perm}

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._factor()

    def __call__(self, r):
        r = np.asarray(r, dtype=float)
        y = np.empty_like(r)
        y[self.perm] = r
        return self._lu.solve(y)[self.perm]


def sparse_factor(problem, A, B, C):
    """SparseLU of one blade's collocation Jacobian
    J[(t, i), (u, j)] = A_t[i, j] delta_tu + B_t[i, j] D1[t, u] + C_t[i, j] D2[t, u],
    assembled directly in compressed-column form, DOF-major: every DOF pair (i, j) coupled
    in A, B or C gives an n_t x n_t block (dense in time: the spectral derivatives)."""
    import scipy.sparse as sp
    nt, n = problem.nt, problem.ndof
    pattern = (np.any(A != 0, axis=0) | np.any(B != 0, axis=0) | np.any(C != 0, axis=0))
    # DOFs coupled to (nearly) all others, the hinges', go last: fill-free there (an arrow
    # pattern); first, they would fill the whole band (measured 8 s against 1.8 s, 64 steps)
    degree = (pattern | pattern.T).sum(axis=1)
    dense = degree > 2 * np.median(degree)
    order = np.r_[np.nonzero(~dense)[0], np.nonzero(dense)[0]]
    pattern = pattern[np.ix_(order, order)]
    A, B, C = (X[:, order][:, :, order] for X in (A, B, C))
    jj, ii = np.nonzero(pattern.T)                 # pairs sorted by column DOF j, then row DOF i
    # values (pair, t, u)
    vals = B[:, ii, jj].T[:, :, None] * problem.D1[None] + C[:, ii, jj].T[:, :, None] * problem.D2[None]
    t = np.arange(nt)
    vals[:, t, t] += A[:, ii, jj].T
    counts = np.bincount(jj, minlength=n)          # coupled row DOFs per column DOF
    starts = np.r_[0, np.cumsum(counts)]
    data, indices = [], []
    for j in range(n):
        s, e = starts[j], starts[j + 1]
        # column (j, u): rows (i, t) for i in the pairs of j, t = 0..nt-1
        data.append(np.transpose(vals[s:e], (2, 0, 1)).reshape(-1))
        rows = (ii[s:e, None] * nt + t[None, :]).reshape(-1)
        indices.append(np.tile(rows, nt))
    indptr = np.r_[0, np.cumsum(np.repeat(counts * nt, nt))]
    M = sp.csc_matrix((np.concatenate(data), np.concatenate(indices), indptr), shape=(nt * n, nt * n))
    pos = np.empty(n, dtype=int)
    pos[order] = np.arange(n)
    perm = (pos[None, :] * nt + t[:, None]).reshape(-1)   # (t, i) -> pos(i) nt + t
    return SparseLU(M, perm)


class LinearSolveError(RuntimeError):
    """No stage of the linear-solver chain solved the blade system; the message is one line
    with each stage's diagnosis."""


# The linear-solver chain, tried in order (issue 12): each stage is a GMRES preconditioner
# on the exact matrix-free operator, except the last, a direct solve of the whole blade
# system (it cannot fail to converge on a nonsingular system). The stage that worked is
# tried first for the next right-hand side, and its preconditioner is kept (per blade)
# across Newton iterations and periodic solves while GMRES stays fast with it.
#   name: (build, GMRES restart, restart cycles)
STAGES = {
    "averaged": (averaged_preconditioner, 40, 1),
    "dense-lu": (dense_factor, 60, 2),
    "banded-3": (lambda pb, A, B, C: banded_preconditioner(pb, A, B, C, 3), 100, 1),
    "banded-6": (lambda pb, A, B, C: banded_preconditioner(pb, A, B, C, 6), 100, 1),
    "sparse-lu": (sparse_factor, 40, 1),
}
# systems up to DENSE_LIMIT: the dense LU (fast there, and exact) as the direct stage, else the
# sparse LU. Measured (bench/bench_envelope.py, single-threaded CPU s): the sparse LU right
# after the averaged operator is as fast as the 3/rev band before it at 8 elements (hingeless
# mu 0.3: 9.3 against 10.5 s; soft in-plane forward flight, 64 steps: 11.5 against 10.7 s),
# and much faster beyond (its cost grows linearly with the elements, the band's with their
# square: 16 elements took 208 s before); the bands stay available (--chain)
CHAIN_DENSE = ("averaged", "dense-lu")
CHAIN_SPARSE = ("averaged", "sparse-lu")
DIRECT_STAGES = ("dense-lu", "sparse-lu")
# iterative refinement steps of a direct stage that misses the tolerance (round-off)
REFINEMENT_STEPS = 3


class _TooSlow(Exception):
    pass


def chain_for(size: int) -> tuple:
    return CHAIN_DENSE if size <= DENSE_LIMIT else CHAIN_SPARSE


def blade_solver(problem, A, B, C, method: str = "auto", key=None):
    """A function (rhs, rtol) -> J^{-1} rhs for one blade of `problem` (periodic.PeriodicProblem).

    Small systems (n_t ndof <= DIRECT_LIMIT, e.g. rigid blades, or method "dense") are
    solved directly by dense LU ("dense"). Larger ones go down the chain (chain_for): GMRES
    on the exact (matrix-free) operator with the azimuth-averaged operator (cheap, enough
    in hover), then a harmonic-balance band (forward flight) for large systems, and a
    direct stage last: the dense LU for n_t ndof <= DENSE_LIMIT, else the sparse LU. The
    stage that worked is tried first next time (problem.preferred_path). A preconditioner
    built from an earlier linearization of the same blade (`key`, kept in
    `problem.preconditioners` across Newton iterations and across periodic solves when the
    caller shares the dict) is reused while GMRES needs at most STALE_GMRES_LIMIT
    iterations with it: the operator is always the current one, so staleness costs only
    Krylov iterations. Every solve is logged in problem.linear_log as (stage, relative
    residual achieved, accepted); only a singular or non-finite system raises
    LinearSolveError.
    """
    size = problem.nt * problem.ndof
    log = problem.linear_log
    if method == "dense" or (method == "auto" and size <= DIRECT_LIMIT):
        lu = dense_factor(problem, A, B, C)

        def direct(rhs, rtol=0.0):
            log.append(("dense", None, True))
            return lu(rhs)
        return direct
    import scipy.sparse.linalg as spla
    matvec = problem.blade_operator(A, B, C)
    J = spla.LinearOperator((size, size), matvec=matvec, dtype=float)
    chain = chain_for(size)
    store = problem.preconditioners
    fresh = {}

    def attempt(M, restart, restarts, rhs, rtol, nrm, limit=None):
        count = [0]

        def callback(_r):
            count[0] += 1
            if limit is not None and count[0] > limit:
                raise _TooSlow
        M = spla.LinearOperator((size, size), matvec=M, dtype=float)
        try:
            x, _ = spla.gmres(J, rhs, M=M, rtol=rtol, atol=0.0, restart=restart, maxiter=restarts,
                              callback=callback, callback_type="pr_norm")
        except _TooSlow:
            return None, np.inf, count[0]
        # GMRES can stall just short of a tight tolerance at the round-off floor of
        # the operator: judge by the true residual, not by info
        return x, float(np.linalg.norm(matvec(x) - rhs)) / nrm, count[0]

    def direct(M, rhs, nrm):
        """The direct stage: x = LU^{-1} rhs, refined against the exact operator."""
        x = M(rhs)
        achieved = float(np.linalg.norm(matvec(x) - rhs)) / nrm
        for _ in range(REFINEMENT_STEPS):
            if not np.isfinite(achieved) or achieved <= 1e-12:
                break
            x2 = x + M(rhs - matvec(x))
            a2 = float(np.linalg.norm(matvec(x2) - rhs)) / nrm
            if not a2 < achieved:
                break
            x, achieved = x2, a2
        return x, achieved

    def solve(rhs, rtol=1e-10):
        if not np.any(rhs):
            return np.zeros_like(rhs)
        nrm = float(np.linalg.norm(rhs))
        notes = []
        kept = store.get(key)
        if kept is not None and kept[0] not in chain:
            kept = None
        preferred = kept[0] if kept is not None else problem.preferred_path
        for name in sorted(chain, key=lambda s: s != preferred):
            make, restart, restarts = STAGES[name]
            if kept is not None and kept[0] == name and name not in fresh:
                x, achieved, its = attempt(kept[1], restart, restarts, rhs, rtol, nrm, limit=STALE_GMRES_LIMIT)
                if achieved <= 10.0 * rtol and its <= STALE_GMRES_LIMIT:
                    log.append((name, achieved, True))
                    return x
                notes.append(f"kept {name} {'too slow' if x is None else f'{achieved:.2e}'}")
            if name not in fresh:
                try:
                    fresh[name] = make(problem, A, B, C)
                except (np.linalg.LinAlgError, RuntimeError, ValueError, MemoryError) as exc:
                    fresh[name] = None
                    notes.append(f"{name} failed to build ({type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''})")
            if fresh[name] is None:
                continue
            x, achieved, its = attempt(fresh[name], restart, restarts, rhs, rtol, nrm)
            if not achieved <= 10.0 * rtol and name in DIRECT_STAGES and name == chain[-1]:
                x, achieved = direct(fresh[name], rhs, nrm)
                accept = bool(np.isfinite(achieved))
            else:
                accept = achieved <= 10.0 * rtol
            log.append((name, achieved, accept))
            if accept:
                problem.preferred_path = name
                if key is not None:
                    store[key] = (name, fresh[name])
                return x
            notes.append(f"{name} {achieved:.2e}")
        raise LinearSolveError("no linear solver solved the blade system (relative residual wanted "
                               f"{10.0 * rtol:.1e}; " + ", ".join(notes) + ")")

    return solve
