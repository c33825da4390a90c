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

Linear solves: one blade at a time (the blades couple only through lambda_0, handled by
bordering in Linearization), by linear_solvers.blade_solver: dense LU for small systems,
GMRES on the exact matrix-free collocation operator (PeriodicProblem.blade_operator) with
harmonic-basis preconditioners for large ones. The Krylov tolerance follows the residual
(inexact Newton, still quadratic).

Chord steps (solve_periodic(chord=True), the rotor's default): a Linearization is kept
while it keeps cutting the residual fast, also from one solve to the next (the next
coupling iteration), and preconditioners are kept while GMRES stays fast with them.
"""
from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from . import complex_step, linear_solvers
from .fmi import fourier

CSTEP = complex_step.H
# chord steps (solve_periodic(chord=True)) continue while each cuts the scaled residual to
# at most this fraction of the last: a chord step costs one residual and a few Krylov
# iterations with the kept factorization, some 15x less than a new linearization and its
# LU, so it pays even at a modest rate (measured: 0.05 -> 0.3 cut the coupled forward-flight
# run from 13.7 to 11.6 s; 0.5 gave no more)
CHORD_RATE = 0.3
# the iteration is declared diverged when the scaled residual exceeds DIVERGED times its
# starting value (the shipped scenarios stay below 10 times)
DIVERGED = 1e8
# the tightest relative tolerance asked of a linear solve (see solve_periodic)
LINEAR_RTOL_FLOOR = 1e-8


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
    njev: int = 0                     # linearizations (Jacobian evaluations) taken
    linearization: object = None      # the last Linearization (for chord steps of a later solve)
    # the linear-solver stages that delivered corrections (linear_solvers.blade_solver), in the
    # order of first use, e.g. ("averaged",), ("banded-3", "sparse-lu"); "dense": direct dense LU
    linear_path: tuple = ()
    linear_log: list = field(default_factory=list)   # (stage, relative residual, accepted) per blade solve
    debug: str = ""                   # traceback of a failure, for a debug log (never in `message`)


class PeriodicProblem:
    """Residual of all blades at all collocation instants, with lambda_0 as extra unknown.

    `blade_residual(q, qd, qdd, lambda0) -> (R, thrust)` evaluates the blade model at
    the (N_b, n_t) samples; `momentum(lambda0, CT)` is the inflow equation (None when
    lambda_0 is fixed).
    """

    def __init__(self, nb: int, nt: int, ndof: int, omega: float,
                 blade_residual: Callable, momentum: Callable | None, thrust_scale: float,
                 residual_scale: np.ndarray | float = 1.0, blade_jacobians: Callable | None = None,
                 preconditioners: dict | None = None):
        self.nb, self.nt, self.ndof, self.omega = nb, nt, ndof, omega
        D = fourier.differentiation_matrix(nt)
        self.D1 = omega * D
        self.D2 = omega ** 2 * (D @ D)
        self.blade_residual = blade_residual
        self.momentum = momentum
        self.thrust_scale = thrust_scale
        self.residual_scale = residual_scale
        self.blade_jacobians = blade_jacobians
        self.preconditioners = {} if preconditioners is None else preconditioners
        self.preferred_path = "averaged"   # the linear-solver stage that worked last (linear_solvers)
        self.linear_log = []        # (stage, relative residual, accepted) of every blade solve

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
        base = (q, qd, qdd)
        for which in range(3):
            Jb, Tb = complex_step.columns(
                lambda e: self.blade_residual(*(a + e if k == which else a for k, a in enumerate(base)), lambda0), n)
            blocks.append(Jb)
            tblocks.append(Tb)
        R, thrust = self.blade_residual(q, qd, qdd, lambda0 + 1j * CSTEP)
        dR_dlam = np.imag(R) / CSTEP
        dT_dlam = np.imag(thrust) / CSTEP
        return blocks, tblocks, dR_dlam, dT_dlam

    def blade_jacobian(self, A, B, C):
        """Dense Jacobian of one blade's collocation residual, ordered (instant, dof):
        J[t, i, u, j] = A_t[i, j] delta_tu + B_t[i, j] D1[t, u] + C_t[i, j] D2[t, u].

        Returned in Fortran order (a transposed view of JT[u, j, t, i]), filled in place one
        column block u at a time: LAPACK's getrf factors it without a copy (lu_factor with
        overwrite_a), and the assembly allocates the one (n_t ndof)^2 array instead of three
        (the two broadcast products and their sum). Each fresh array of that size (58 MB at 8
        elements, 36 steps) is new memory from the kernel, zeroed on first touch: the two
        temporaries and LAPACK's copy were 0.8-1.2 s of kernel time in a 7 s elastic forward
        run (measured with perf: clear_page under the broadcast multiply); see also
        linear_solvers.small_pages."""
        nt, n = self.nt, self.ndof
        JT = np.empty((nt, n, nt, n))                   # [u, j, t, i]
        BT, CT = B.transpose(2, 0, 1), C.transpose(2, 0, 1)     # [j, t, i]
        tmp = np.empty((n, nt, n))
        for u in range(nt):
            np.multiply(self.D1[:, u][None, :, None], BT, out=JT[u])
            np.multiply(self.D2[:, u][None, :, None], CT, out=tmp)
            JT[u] += tmp
        t = np.arange(nt)
        JT[t, :, t, :] += A.transpose(0, 2, 1)
        return JT.reshape(nt * n, nt * n).T

    def blade_operator(self, A, B, C):
        """Matrix-free J v for one blade: [A_t B_t C_t] times [v_t, (D1 v)_t, (D2 v)_t] at
        each instant, as one batched matmul (measured 0.22 ms against 0.36 ms for the einsum, 8
        elements at 36 steps)."""
        nt, n = self.nt, self.ndof
        W = np.concatenate([A, B, C], axis=2)                      # (nt, n, 3n)
        D12 = np.concatenate([self.D1, self.D2], axis=0)           # (2 nt, nt)

        def matvec(v):
            v = np.asarray(v).reshape(nt, n)
            d = (D12 @ v).reshape(2, nt, n)
            x = np.concatenate([v, d[0], d[1]], axis=1)             # (nt, 3n)
            return np.matmul(W, x[:, :, None])[:, :, 0].reshape(-1)

        return matvec

    def thrust_row(self, a, b, c):
        """d(sum_t thrust_t)/dq for one blade, ordered (instant, dof)."""
        row = a + np.einsum("ti,tu->ui", b, self.D1) + np.einsum("ti,tu->ui", c, self.D2)
        return row.reshape(-1)


class Linearization:
    """The Newton matrix of eq. (31) at one iterate (all blades, bordered by lambda_0), kept
    so that later iterations, and later solves with slightly different hub motion, can take
    chord steps with it. Picklable: the per-blade linear solvers are rebuilt on demand."""

    def __init__(self, problem: "PeriodicProblem", q, lam, linear_solver: str, rtol: float):
        nb, nt, n = problem.nb, problem.nt, problem.ndof
        (self.A, self.B, self.C), (a, b, c), dR_dlam, dT_dlam = problem.linearize(q, lam)
        self.linear_solver = linear_solver
        self.shape = (nb, nt, n)
        self._solvers = {}
        self.ys = self.rows = None
        self.d = 0.0
        if problem.momentum is not None and n:
            # bordered system: the momentum row couples the blades through lambda_0
            dg_dlam_direct = np.imag(problem.momentum(lam + 1j * CSTEP, 0.0)) / CSTEP
            inv_scale = 1.0 / (nt * problem.thrust_scale) if problem.thrust_scale else 0.0
            self.d = float(dg_dlam_direct - inv_scale * np.sum(dT_dlam))
            self.rows = [-inv_scale * problem.thrust_row(a[k], b[k], c[k]) for k in range(nb)]
            self.ys = [self.solver(problem, k)(dR_dlam[k].reshape(-1), rtol) for k in range(nb)]
        elif problem.momentum is not None:
            self.d = float(np.imag(problem.momentum(lam + 1j * CSTEP, 0.0)) / CSTEP)

    def __getstate__(self):
        state = dict(self.__dict__)
        state["_solvers"] = {}
        return state

    def rebound(self) -> "Linearization":
        """A copy (sharing the matrices and dense factors) whose iterative linear solvers
        will be built for a new problem."""
        other = copy.copy(self)
        other._solvers = {}
        return other

    def solver(self, problem, k):
        if k not in self._solvers:
            self._solvers[k] = linear_solvers.blade_solver(problem, self.A[k], self.B[k], self.C[k],
                                                            self.linear_solver, key=k)
        return self._solvers[k]

    def correction(self, problem, R, g, rtol):
        """(dq, dlambda0) from this matrix and the residual (R, g) of the current iterate."""
        nb, nt, n = self.shape
        dq = np.zeros((nb, nt, n))
        if n == 0:
            return dq, (-float(g) / self.d if g is not None else 0.0)
        xs = [self.solver(problem, k)(-R[k].reshape(-1), rtol) for k in range(nb)]
        dlam = 0.0
        if g is not None:
            row_x = sum(float(r @ x) for r, x in zip(self.rows, xs))
            row_y = sum(float(r @ y) for r, y in zip(self.rows, self.ys))
            dlam = (-float(g) - row_x) / (self.d - row_y)
            xs = [x - y * dlam for x, y in zip(xs, self.ys)]
        for k in range(nb):
            dq[k] = xs[k].reshape(nt, n)
        return dq, dlam


def solve_periodic(problem: PeriodicProblem, q0: np.ndarray, lambda0: float, *,
                   tol: float = 1e-10, max_iter: int = 25, linear_solver: str = "auto",
                   chord: bool = False, linearization: Linearization | None = None) -> PeriodicResult:
    """Quasi-linearization of the periodic problem; linear_solver: auto, dense or gmres.

    chord=False (default): Newton's method, a fresh linearization at every iterate
    (quadratic convergence). chord=True: an iterate keeps the last linearization (or the
    `linearization` given, e.g. the converged one of a previous solve with slightly
    different hub motion) while the scaled residual falls at least CHORD_RATE per
    iteration, and relinearizes when it does not (after undoing a step that raised the
    residual). The converged answer is the same, to the tolerance: only the path differs.
    """
    nb, nt, n = problem.nb, problem.nt, problem.ndof
    iterate_lambda = problem.momentum is not None
    q = np.array(q0, dtype=float).reshape(nb, nt, n)
    lam = float(lambda0)
    steps, residuals = [], []
    scale = problem.residual_scale
    lin = None
    if chord and linearization is not None and linearization.shape == (nb, nt, n):
        lin = linearization.rebound()       # the caller's object stays as it was
    stale = lin is not None     # lin was taken at an earlier iterate (or in an earlier solve)
    prev = None                 # (q, lam, res, chord step?) before the last correction
    njev = 0
    it = 0
    while it < max_iter:
        R, thrust, g = problem.evaluate(q, lam)
        res = float(np.max(np.abs(R / scale))) if R.size else 0.0
        if iterate_lambda:
            res = max(res, abs(float(g)))
        if chord and prev is not None and not (res <= CHORD_RATE * prev[2]):
            if prev[3] and not (res <= prev[2]):
                # a chord step made things worse: undo it and relinearize where we were
                q, lam, res = prev[0], prev[1], prev[2]
                steps.pop()
                residuals.pop()
                it -= 1
                R, thrust, g = problem.evaluate(q, lam)
            lin = None          # too slow for chord steps: Newton from here
        residuals.append(res)
        it += 1
        if not np.isfinite(res):
            return _result(problem, q, lam, False,
                           f"residual is not finite at Newton iteration {it} (the response diverged; last "
                           f"finite scaled residual {max([r for r in residuals if np.isfinite(r)] or [np.nan]):.3e}, "
                           f"linear path {' > '.join(linear_path(problem)) or 'none'})", it,
                           steps, residuals, njev, lin)
        if residuals and res > DIVERGED * residuals[0]:
            return _result(problem, q, lam, False,
                           f"periodic Newton iteration diverged at iteration {it} (scaled residual {res:.3e}, "
                           f"{residuals[0]:.3e} at the start; linear path {' > '.join(linear_path(problem)) or 'none'})",
                           it, steps, residuals, njev, lin)
        # inexact Newton: a linear tolerance proportional to the residual keeps the
        # convergence quadratic (Dembo, Eisenstat & Steihaug 1982) without solving the
        # early, far-from-converged corrections to round-off; floored at LINEAR_RTOL_FLOOR:
        # near convergence a correction needs only that relative accuracy (it cuts the
        # residual by that factor at least), and asking more of a Krylov solve at the
        # operator's round-off floor sent it down the chain to a fresh dense LU (measured:
        # 1.9 s for the last, 1e-9-sized correction of a coupled hover run)
        rtol = float(np.clip(1e-2 * res, LINEAR_RTOL_FLOOR, 1e-4))
        try:
            if lin is None or (stale and not chord):
                lin = Linearization(problem, q, lam, linear_solver, rtol)
                njev += 1
                stale = False
            dq, dlam = lin.correction(problem, R, g if iterate_lambda else None, rtol)
        except (linear_solvers.LinearSolveError, np.linalg.LinAlgError) as exc:
            import traceback
            return _result(problem, q, lam, False,
                           f"periodic Newton iteration {it} (scaled residual {res:.3e}): {_one_line(exc)}",
                           it, steps, residuals, njev, None, debug=traceback.format_exc())
        step = max(float(np.max(np.abs(dq))) if dq.size else 0.0, abs(dlam))
        steps.append(step)
        prev = (q, lam, res, stale)
        q = q + dq
        lam = lam + dlam
        stale = True
        if not np.isfinite(step):
            return _result(problem, q, lam, False, "Newton correction is not finite", it, steps, residuals,
                           njev, lin)
        if step <= tol * (1.0 + max(float(np.max(np.abs(q))) if q.size else 0.0, abs(lam))):
            return _result(problem, q, lam, True, f"converged in {it} Newton iterations", it, steps, residuals,
                           njev, lin)
    return _result(problem, q, lam, False,
                   f"periodic Newton iteration did not converge in {max_iter} iterations "
                   f"(last correction {steps[-1]:.3e}, scaled residual {residuals[-1]:.3e}; "
                   f"linear path {' > '.join(linear_path(problem)) or 'none'})", max_iter, steps, residuals,
                   njev, lin)


def linear_path(problem) -> tuple:
    """The linear-solver stages that delivered corrections, in the order of first use."""
    return tuple(dict.fromkeys(stage for stage, _, ok in problem.linear_log if ok))


def _one_line(exc) -> str:
    text = " ".join(str(exc).split())
    return text or type(exc).__name__


def _result(problem, q, lam, success, message, nit, steps, residuals, njev=0, lin=None, debug=""):
    qd, qdd = problem.rates(q)
    return PeriodicResult(q=q, qd=qd, qdd=qdd, lambda0=lam, success=success, message=message,
                          nit=nit, step_history=steps, residual_history=residuals, njev=njev,
                          linearization=lin, linear_path=linear_path(problem),
                          linear_log=list(problem.linear_log), debug=debug)
