"""Periodic response by quasi-linearization: Xiong & Yu section 2.8, eq. (31).

Newton's method on the periodic problem: with q^k(t) the current periodic
iterate, eq. (31) M dq'' + C dq' + K dq = -Q(q^k) is a LINEAR periodic system
whose coefficients M, C, K are the exact linearization of eq. (30) about q^k(t);
its periodic solution dq gives q^{k+1} = q^k + dq. With the exact linearization
the iteration converges quadratically.

Time discretization: Fourier (spectral) collocation on n_t equally spaced
instants of one period, q' = Omega D q, q'' = Omega^2 D^2 q with the spectral
differentiation matrix D. It is exact for the trigonometric interpolant, so the
periodic boundary conditions hold by construction and the accuracy is spectral
in the harmonic content of the response (which a rotor concentrates in the
first few per-rev harmonics). The linear periodic system is then a dense linear
system per blade, bordered by one row and column when the inflow lambda_0 is
iterated with the thrust (the blades couple only through lambda_0). The
linearization blocks dR/dq, dR/dq', dR/dq'' at each instant come from
complex-step differentiation of the blade model's residual: exact to round-off,
which is what makes the convergence quadratic.

Linear solves: small systems (n_t * ndof <= DENSE_LIMIT, e.g. rigid blades) are
factorized densely. Large ones (finite-element blades) use GMRES on the collocation
operator, preconditioned by the azimuth-averaged operator (block-diagonal per
harmonic; enough in hover) or by its harmonic-balance form with the azimuthal
variation of the coefficients kept up to 3/rev (block-banded in the harmonic index,
sparse LU; needed in forward flight). The Krylov tolerance is far below the Newton tolerance, so the convergence stays
quadratic.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import scipy.linalg

from .harmonics import differentiation_matrix

CSTEP = 1e-30
DENSE_LIMIT = 1500


@dataclass
class PeriodicResult:
    """SciPy-style result of the periodic Newton solve."""
    q: np.ndarray                     # (N_b, n_t, ndof) at the collocation instants
    qd: np.ndarray
    qdd: np.ndarray
    lambda0: float
    success: bool
    message: str
    nit: int
    step_history: list = field(default_factory=list)      # max |correction| per iteration
    residual_history: list = field(default_factory=list)  # max |scaled residual| before each correction


class PeriodicProblem:
    """Residual of all blades at all collocation instants, with lambda_0 as extra unknown.

    `blade_residual(q, qd, qdd, lambda0) -> (R, thrust)` evaluates the blade model at
    the (N_b, n_t) samples; `momentum(lambda0, CT)` is the inflow equation (None when
    lambda_0 is fixed).
    """

    def __init__(self, nb: int, nt: int, ndof: int, omega: float,
                 blade_residual: Callable, momentum: Callable | None, thrust_scale: float,
                 residual_scale: np.ndarray | float = 1.0, blade_jacobians: Callable | None = None):
        self.nb, self.nt, self.ndof, self.omega = nb, nt, ndof, omega
        D = differentiation_matrix(nt)
        self.D1 = omega * D
        self.D2 = omega ** 2 * (D @ D)
        self.blade_residual = blade_residual
        self.momentum = momentum
        self.thrust_scale = thrust_scale
        self.residual_scale = residual_scale
        self.blade_jacobians = blade_jacobians

    def rates(self, q):
        qd = np.einsum("tu,bui->bti", self.D1, q)
        qdd = np.einsum("tu,bui->bti", self.D2, q)
        return qd, qdd

    def CT(self, thrust):
        if self.thrust_scale == 0.0:
            return 0.0 * np.sum(thrust)
        return np.sum(np.mean(thrust, axis=1)) / self.thrust_scale

    def evaluate(self, q, lambda0):
        qd, qdd = self.rates(q)
        R, thrust = self.blade_residual(q, qd, qdd, lambda0)
        g = self.momentum(lambda0, self.CT(thrust)) if self.momentum is not None else None
        return R, thrust, g

    def linearize(self, q, lambda0):
        """Pointwise blocks A = dR/dq, B = dR/dq', C = dR/dq'' (N_b, n_t, ndof, ndof) and
        the matching thrust derivatives, plus dR/dlambda0 and dthrust/dlambda0."""
        nb, nt, n = self.nb, self.nt, self.ndof
        qd, qdd = self.rates(q)
        if self.blade_jacobians is not None:
            # the model's own exact linearization (same layout as below)
            return self.blade_jacobians(q, qd, qdd, lambda0)
        blocks = []
        tblocks = []
        for which in range(3):
            Jb = np.zeros((nb, nt, n, n))
            Tb = np.zeros((nb, nt, n))
            for j in range(n):
                args = [q.astype(complex), qd.astype(complex), qdd.astype(complex)]
                args[which][..., j] += 1j * CSTEP
                R, thrust = self.blade_residual(*args, lambda0)
                Jb[..., :, j] = np.imag(R) / CSTEP
                Tb[..., j] = np.imag(thrust) / CSTEP
            blocks.append(Jb)
            tblocks.append(Tb)
        R, thrust = self.blade_residual(q, qd, qdd, lambda0 + 1j * CSTEP)
        dR_dlam = np.imag(R) / CSTEP
        dT_dlam = np.imag(thrust) / CSTEP
        return blocks, tblocks, dR_dlam, dT_dlam

    def blade_jacobian(self, A, B, C):
        """Dense Jacobian of one blade's collocation residual, ordered (instant, dof)."""
        nt, n = self.nt, self.ndof
        eye = np.eye(nt)
        J = (np.einsum("tij,tu->tiuj", A, eye) + np.einsum("tij,tu->tiuj", B, self.D1)
             + np.einsum("tij,tu->tiuj", C, self.D2))
        return J.reshape(nt * n, nt * n)

    def blade_operator(self, A, B, C):
        """Matrix-free J v for one blade."""
        nt, n = self.nt, self.ndof
        D1, D2 = self.D1, self.D2

        def matvec(v):
            v = np.asarray(v).reshape(nt, n)
            out = (np.einsum("tij,tj->ti", A, v) + np.einsum("tij,tj->ti", B, D1 @ v)
                   + np.einsum("tij,tj->ti", C, D2 @ v))
            return out.reshape(-1)

        return matvec

    def averaged_preconditioner(self, A, B, C):
        """J with azimuth-averaged blocks: block-diagonal per harmonic after an FFT."""
        nt, n = self.nt, self.ndof
        k = np.fft.fftfreq(nt, d=1.0 / nt)
        if nt % 2 == 0:
            k[nt // 2] = 0.0                 # as in differentiation_matrix
        s = 1j * self.omega * k
        P = A.mean(0)[None] + s[:, None, None] * B.mean(0)[None] + (s ** 2)[:, None, None] * C.mean(0)[None]
        Pinv = np.linalg.inv(P)

        def precondition(r):
            R = np.fft.fft(np.asarray(r).reshape(nt, n), axis=0)
            return np.real(np.fft.ifft(np.einsum("kij,kj->ki", Pinv, R), axis=0)).reshape(-1)

        return precondition

    def harmonic_preconditioner(self, A, B, C, bandwidth: int = 3):
        """J in the harmonic (Fourier) basis, keeping the azimuthal variation of the blocks up
        to `bandwidth` per rev: J_kl = A^_(k-l) + B^_(k-l) (i Omega l) + C^_(k-l) (i Omega l)^2
        for cyclic |k - l| <= bandwidth (harmonic balance with the coefficient spectrum
        truncated). Exact spectral derivatives, block-banded, sparse complex LU."""
        import scipy.sparse as sp
        import scipy.sparse.linalg as spla
        nt, n = self.nt, self.ndof
        kk = np.fft.fftfreq(nt, d=1.0 / nt)
        if nt % 2 == 0:
            kk[nt // 2] = 0.0
        s = 1j * self.omega * kk
        Ah, Bh, Ch = (np.fft.fft(X, axis=0) / nt for X in (A, B, C))
        rows, cols, vals = [], [], []
        ii, jj = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
        m = min(bandwidth, nt // 2)
        for k in range(nt):
            for d in range(-m, m + 1):
                l = (k - d) % nt
                blk = Ah[d % nt] + Bh[d % nt] * s[l] + Ch[d % nt] * s[l] ** 2
                rows.append(k * n + ii.ravel())
                cols.append(l * n + jj.ravel())
                vals.append(blk.ravel())
        P = sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                          shape=(nt * n, nt * n))
        lu = spla.splu(P)

        def precondition(r):
            R = np.fft.fft(np.asarray(r, dtype=float).reshape(nt, n), axis=0).reshape(-1)
            Z = lu.solve(R.astype(complex)).reshape(nt, n)
            return np.real(np.fft.ifft(Z, axis=0)).reshape(-1)

        return precondition

    def blade_solver(self, A, B, C, method: str = "auto"):
        """A function rhs -> J^{-1} rhs for one blade (dense LU or preconditioned GMRES).

        GMRES tries the azimuth-averaged preconditioner briefly, then the truncated
        harmonic-balance one (it keeps the azimuthal variation that forward flight
        brings), remembering which worked; if neither reaches the tolerance the step
        fails loudly.
        """
        size = self.nt * self.ndof
        if method == "dense" or (method == "auto" and size <= DENSE_LIMIT):
            lu = scipy.linalg.lu_factor(self.blade_jacobian(A, B, C), check_finite=False)
            return lambda rhs: scipy.linalg.lu_solve(lu, rhs)
        import scipy.sparse.linalg as spla
        J = spla.LinearOperator((size, size), matvec=self.blade_operator(A, B, C), dtype=float)
        # (preconditioner, GMRES restart, restarts): the averaged one is cheap to build and
        # enough when the coefficients vary little around the azimuth (hover), so it gets
        # a short trial; the harmonic one costs a sparse LU but handles forward flight.
        # The last one that worked is tried first on the next solve.
        makers = [(self.averaged_preconditioner, 60, 2), (self.harmonic_preconditioner, 100, 8)]
        order = sorted(range(len(makers)), key=lambda i: i != getattr(self, "_preferred", 0))
        cache = {}

        def solve(rhs):
            if not np.any(rhs):
                return np.zeros_like(rhs)
            for i in order:
                make, restart, restarts = makers[i]
                if i not in cache:
                    cache[i] = spla.LinearOperator((size, size), matvec=make(A, B, C), dtype=float)
                x, info = spla.gmres(J, rhs, M=cache[i], rtol=1e-11, atol=0.0, restart=restart,
                                     maxiter=restarts)
                if info == 0:
                    self._preferred = i
                    return x
            raise RuntimeError("GMRES did not converge on the linearized periodic system "
                               "(neither the averaged nor the harmonic preconditioner)")

        return solve

    def thrust_row(self, a, b, c):
        """d(sum_t thrust_t)/dq for one blade, ordered (instant, dof)."""
        row = a + np.einsum("ti,tu->ui", b, self.D1) + np.einsum("ti,tu->ui", c, self.D2)
        return row.reshape(-1)


def solve_periodic(problem: PeriodicProblem, q0: np.ndarray, lambda0: float, *,
                   tol: float = 1e-10, max_iter: int = 25, linear_solver: str = "auto") -> PeriodicResult:
    """Quasi-linearization of the periodic problem; linear_solver: auto, dense or gmres."""
    nb, nt, n = problem.nb, problem.nt, problem.ndof
    iterate_lambda = problem.momentum is not None
    q = np.array(q0, dtype=float).reshape(nb, nt, n)
    lam = float(lambda0)
    steps, residuals = [], []
    scale = problem.residual_scale
    for it in range(1, max_iter + 1):
        R, thrust, g = problem.evaluate(q, lam)
        res = float(np.max(np.abs(R / scale))) if R.size else 0.0
        if iterate_lambda:
            res = max(res, abs(float(g)))
        residuals.append(res)
        if not np.isfinite(res):
            return _result(problem, q, lam, False, "residual is not finite (the response diverged)", it, steps, residuals)
        (A, B, C), (a, b, c), dR_dlam, dT_dlam = problem.linearize(q, lam)
        dq = np.zeros_like(q)
        dlam = 0.0
        xs, ys = [], []
        for k in range(nb):
            if n == 0:
                xs.append(np.zeros(0)); ys.append(np.zeros(0))
                continue
            solve = problem.blade_solver(A[k], B[k], C[k], linear_solver)
            xs.append(solve(-R[k].reshape(-1)))
            ys.append(solve(dR_dlam[k].reshape(-1)) if iterate_lambda else None)
        if iterate_lambda:
            # bordered system: the momentum row couples the blades through lambda_0
            dg_dlam_direct = np.imag(problem.momentum(lam + 1j * CSTEP, 0.0)) / CSTEP
            inv_scale = 1.0 / (nt * problem.thrust_scale) if problem.thrust_scale else 0.0
            d = dg_dlam_direct - inv_scale * np.sum(dT_dlam)
            row_x = row_y = 0.0
            for k in range(nb):
                if n == 0:
                    continue
                row = -inv_scale * problem.thrust_row(a[k], b[k], c[k])
                row_x += row @ xs[k]
                row_y += row @ ys[k]
            dlam = (-float(g) - row_x) / (d - row_y)
            for k in range(nb):
                if n:
                    dq[k] = (xs[k] - ys[k] * dlam).reshape(nt, n)
        else:
            for k in range(nb):
                if n:
                    dq[k] = xs[k].reshape(nt, n)
        step = max(float(np.max(np.abs(dq))) if dq.size else 0.0, abs(dlam))
        steps.append(step)
        q = q + dq
        lam = lam + dlam
        if not np.isfinite(step):
            return _result(problem, q, lam, False, "Newton correction is not finite", it, steps, residuals)
        if step <= tol * (1.0 + max(float(np.max(np.abs(q))) if q.size else 0.0, abs(lam))):
            return _result(problem, q, lam, True, f"converged in {it} Newton iterations", it, steps, residuals)
    return _result(problem, q, lam, False,
                   f"periodic Newton iteration did not converge in {max_iter} iterations "
                   f"(last correction {steps[-1]:.3e})", max_iter, steps, residuals)


def _result(problem, q, lam, success, message, nit, steps, residuals):
    qd, qdd = problem.rates(q)
    return PeriodicResult(q=q, qd=qd, qdd=qdd, lambda0=lam, success=success, message=message,
                          nit=nit, step_history=steps, residual_history=residuals)
