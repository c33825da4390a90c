"""Transient response of the airframe: implicit integration of eq. (32).

rho_inf = 1 (the default): Newmark average acceleration (gamma = 1/2, beta = 1/4:
unconditionally stable, second order, no numerical damping). rho_inf < 1: the
generalized-alpha method (Chung & Hulbert 1993) in the form of Arnold & Bruls (2007), as
the rotor's blades use (helicosim_rotor/transient.py): the physical acceleration satisfies
eq. (32) exactly at every step end, a pseudo-acceleration carries the Newmark update,

    u+ = u + h v + h^2 (1/2 - beta) p + h^2 beta p+,   v+ = v + h (1 - gamma) p + h gamma p+,
    (1 - alpha_m) p+ + alpha_m p = (1 - alpha_f) a+ + alpha_f a,

second order, with the spectral radius rho_inf at infinite frequency: the step-to-step
oscillation of stiff DOFs (which the average-acceleration scheme keeps undamped in its
acceleration) decays, and the low modes are left almost untouched. rho_inf = 1 reduces to
the average-acceleration scheme (p = a). The effective matrix K + g1 M + g2 C (+ the
rank-r trim and modal-damping terms, see model.py), g1 = 1 / (beta h^2 c), g2 = gamma /
(beta h), c = (1 - alpha_f) / (1 - alpha_m), is factorized once per step size and reused.

The free-free trim controller (model.py) acts on the rigid-body coordinates q = R^T M u
averaged over one rotor revolution T (the model's rotor_period): f = -M R (k_p qb + k_d qb'
+ k_i z), qb the trapezoidal average of the piecewise-linear history of q over [t - T, t]
(q held at its first value before the start), qb' = (q(t) - q(t - T)) / T, z' = qb by
the trapezoidal rule. It is applied explicitly, from the state at the step's start: a
controller of 0.1-1 Hz lags the step by h/T = 1/16-1/64 of a revolution, and the average
of a T-periodic history over exactly T carries none of its harmonics, so the steady state
is the periodic answer (its harmonics free-free, its mean inertia relief) whatever the
step. Without a rotor_period the controller acts on q itself and is implicit (in the
effective matrix, its integral by the trapezoidal rule), the periodic solver's C(iw).

The load stiffness of the mean hub load on the rigid-body coordinates (model.load_stiffness)
is explicit too, f = -D K(F0) D^T u at the step's start, with F0 the hub-load input averaged
over the last revolution (the periodic solver's mean load at the steady state); without a
rotor_period there is none (model.load_stiffness).
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .model import FuselageModel, LowRankSolver


class NewmarkIntegrator:
    """State: u, v, a (reduced DOFs; a the physical acceleration), p (the generalized-alpha
    pseudo-acceleration, = a when rho_inf = 1), z (trim integral, 6) and the time t."""

    def __init__(self, model: FuselageModel, rho_inf: float = 1.0):
        self.model = model
        n = model.n
        self.u = np.zeros(n)
        self.v = np.zeros(n)
        self.a = np.zeros(n)
        self.p = np.zeros(n)
        self.z = np.zeros(6)
        self.t = 0.0
        self.hist_t = np.zeros(0)             # the rigid-body coordinates' history (windowed trim)
        self.hist_q = np.zeros((0, 6))
        self.hist_f = np.zeros((0, 6))        # and the hub-load input's (the preload)
        self.hub = None                       # the current hub-load input (6,), if given
        self.started = False
        self._solvers: dict[float, LowRankSolver] = {}
        self._mass_solver = None
        # a time-varying part of the junction mass (the fuselage FMU's junction.mass_input.*
        # minus its junction.mass.*): 6x6 in junction coordinates, None = none. It enters the
        # step matrix as a rank-6 Woodbury update of the factorization (_solve), no refactorization.
        self.mass_delta: np.ndarray | None = None
        self._junction_z = None               # (solver, A^-1 B, B^T A^-1 B) of the update
        self.rho_inf = float(rho_inf)
        r = self.rho_inf
        self.alpha_m = (2 * r - 1) / (r + 1)
        self.alpha_f = r / (r + 1)
        self.gamma = 0.5 + self.alpha_f - self.alpha_m
        self.beta = 0.25 * (self.gamma + 0.5) ** 2

    # state handling (copies, for FMU get/set state)
    def get_state(self):
        return (self.u.copy(), self.v.copy(), self.a.copy(), self.z.copy(), self.started, self.p.copy(),
                self.t, self.hist_t.copy(), self.hist_q.copy(), self.hist_f.copy(),
                None if self.hub is None else self.hub.copy())

    def set_state(self, state):
        u, v, a, z, started = state[:5]
        self.u, self.v, self.a, self.z, self.started = u.copy(), v.copy(), a.copy(), z.copy(), started
        self.p = state[5].copy() if len(state) > 5 else a.copy()
        if len(state) > 8:
            self.t, self.hist_t, self.hist_q = state[6], state[7].copy(), state[8].copy()
        if len(state) > 10:
            self.hist_f = state[9].copy()
            self.hub = None if state[10] is None else state[10].copy()

    # the trim controller
    def _windowed(self) -> bool:
        return self.model.free_free and self.model.rotor_period is not None

    def _implicit_trim(self) -> bool:
        return self.model.free_free and self.model.rotor_period is None

    def _record(self):
        """Append the current rigid-body coordinates to the history, dropping what lies
        before the window (all but the last sample older than t - T)."""
        m = self.model
        q = m.R.T @ (m.M @ self.u)
        self.hist_t = np.append(self.hist_t, self.t)
        self.hist_q = np.vstack([self.hist_q, q[None]])
        self.hist_f = np.vstack([self.hist_f, (np.zeros(6) if self.hub is None else self.hub)[None]])
        old = np.flatnonzero(self.hist_t <= self.t - m.rotor_period)
        if old.size > 1:
            k = old[-1]
            self.hist_t, self.hist_q, self.hist_f = self.hist_t[k:], self.hist_q[k:], self.hist_f[k:]

    def _window(self, qs=None):
        """(qb, qb'): the revolution average of q (or of another history `qs` on the same
        times) and its derivative at the current time."""
        T = self.model.rotor_period
        ts = self.hist_t
        qs = self.hist_q if qs is None else qs
        a = self.t - T
        if ts[0] >= a:                       # before the start: q held at its first value
            ts, qs = np.r_[a, ts], np.vstack([qs[:1], qs])
        else:                                # interpolate q(t - T) inside the first segment
            w = (a - ts[0]) / (ts[1] - ts[0])
            ts, qs = np.r_[a, ts[1:]], np.vstack([(1 - w) * qs[:1] + w * qs[1:2], qs[1:]])
        dt = np.diff(ts)[:, None]
        qb = np.sum(0.5 * dt * (qs[1:] + qs[:-1]), 0) / T
        return qb, (qs[-1] - qs[0]) / T

    def _preload_force(self) -> np.ndarray | float:
        """-D K(F0) D^T u (model.load_stiffness) at the current state, or 0 (grounded, or
        no hub-load input given)."""
        m = self.model
        if not self._windowed() or self.hub is None:
            return 0.0
        k = m.load_stiffness(self._window(self.hist_f)[0])
        return -(m.rigid_dual @ (k @ (m.rigid_dual.T @ self.u)))

    def _trim_force(self) -> np.ndarray:
        """The windowed controller's load at the current state, -M R (k_p qb + k_d qb' + k_i z)."""
        m = self.model
        kp, kd, ki = m.trim_gains
        qb, qbd = self._window()
        return -(m.M @ (m.R @ (kp * qb + kd * qbd + ki * self.z)))

    def _gains(self, h: float):
        """(g1, g2): u+ = u~ + (1/g1) a+, v+ = v~ + (g2/g1) a+ (the average-acceleration
        scheme's 4/h^2 and 2/h when rho_inf = 1)."""
        if self.rho_inf == 1.0:
            return 4.0 / h**2, 2.0 / h
        c = (1 - self.alpha_f) / (1 - self.alpha_m)
        return 1.0 / (self.beta * h * h * c), self.gamma / (self.beta * h)

    def _solver(self, h: float) -> LowRankSolver:
        if h not in self._solvers:
            if len(self._solvers) >= 4:          # variable step sizes: keep the newest few
                self._solvers.pop(next(iter(self._solvers)))
            m = self.model
            g1, g2 = self._gains(h)
            a = (m.K + g1 * m.inertia() + g2 * m.C).tocsc()
            s_trim = None
            if self._implicit_trim():
                kp, kd, ki = m.trim_gains
                s_trim = kp + g2 * kd + 0.5 * h * ki
            u, s = m.lowrank_terms(s_trim, g2)
            self._solvers[h] = LowRankSolver(a, u, s)
        return self._solvers[h]

    def _inertia_times(self, x: np.ndarray) -> np.ndarray:
        """(M + the junction mass, + B mass_delta B^T) x."""
        out = self.model.inertia() @ x
        if self.mass_delta is not None:
            B = self.model.B
            out = out + B @ (self.mass_delta @ (B.T @ x))
        return out

    def _solve(self, h: float, rhs: np.ndarray) -> np.ndarray:
        """Solve the step matrix A + g1 B D B^T (D = mass_delta) for rhs: the factorized A
        (_solver) and the Woodbury identity for the rank-6 junction term,

            (A + B (g1 D) B^T)^-1 = A^-1 - Z (I + g1 D G)^-1 g1 D B^T A^-1,  Z = A^-1 B, G = B^T Z,

        (no inverse of D, which may be singular); Z costs 6 solves once per factorization."""
        solver = self._solver(h)
        x = solver.solve(rhs)
        if self.mass_delta is None:
            return x
        if self._junction_z is None or self._junction_z[0] is not solver:
            Z = solver.solve(self.model.B)
            self._junction_z = (solver, Z, self.model.B.T @ Z)
        _, Z, G = self._junction_z
        g1d = self._gains(h)[0] * self.mass_delta
        return x - Z @ np.linalg.solve(np.eye(6) + g1d @ G, g1d @ (self.model.B.T @ x))

    def _internal_force(self, u, v):
        """C v + K u + trim + modal damping (everything but inertia), reduced DOFs."""
        m = self.model
        f = m.C @ v + m.K @ u
        if self._windowed():
            f = f - self._trim_force()
        elif m.free_free:
            kp, kd, ki = m.trim_gains
            mr = m.M @ m.R
            f = f + mr @ (kp * (m.R.T @ (m.M @ u)) + kd * (m.R.T @ (m.M @ v)) + ki * self.z)
        md = m.damping_lowrank()
        if md is not None:
            f = f + md[0] @ (md[1] * (md[0].T @ v))
        return f

    def start(self, f: np.ndarray):
        """Initial acceleration from equilibrium M a0 = f - (C v + K u) on the DOFs that
        carry mass (massless DOFs have no acceleration of their own)."""
        m = self.model
        if self._windowed() and not self.hist_t.size:
            self._record()                   # the history starts here
        r = f - self._internal_force(self.u, self.v)
        mi = m.inertia()
        if self.mass_delta is not None:
            b = sp.csc_matrix(m.B)
            mi = (mi + b @ sp.csc_matrix(self.mass_delta) @ b.T).tocsc()
        md = np.abs(mi.diagonal()) > 0
        a = np.zeros(m.n)
        if np.any(md):
            mm = mi[md][:, md].tocsc()
            try:
                a[md] = spla.splu(mm).solve(r[md])
            except RuntimeError:
                a[md] = spla.lsqr(mm, r[md], atol=1e-14, btol=1e-14)[0]
        self.a = a
        self.p = a.copy()
        self.started = True

    def start_static(self, f: np.ndarray):
        """Start in static equilibrium with the load f instead of at rest: u = the static
        deflection (grounded: K^-1 f; free-free: the inertia-relief deflection, whose
        rigid-body coordinates are zero) and, free-free, the trim integral that balances the
        rigid-body part of f (k_i z = R^T f, R M-orthonormal), so that the airframe neither
        rings under a suddenly applied load nor drifts away under its mean; v = a = 0. Only
        the initial state differs from a start at rest: the equations, and so the periodic
        steady state, are the same."""
        m = self.model
        self.u = m.static(f)
        self.v = np.zeros(m.n)
        if m.free_free:
            self.z = (m.R.T @ f) / m.trim_gains[2]
        self.start(f)

    def _begin(self, f, start):
        if start == "static":
            self.start_static(f)
        else:
            self.start(f)

    def step(self, f: np.ndarray, h: float, start: str = "rest", hub: np.ndarray | None = None):
        """Advance by h with the load f held over the step (equilibrium at t + h). The
        first step starts at rest (start = "rest") or in static equilibrium with f
        ("static", start_static). hub: the six hub loads behind f (Fx..Mz), for the preload's
        load stiffness (model.load_stiffness; None: left out)."""
        if not self.started:
            if self._windowed():             # the history starts with the initial state
                self.hist_t, self.hist_q, self.hist_f = np.zeros(0), np.zeros((0, 6)), np.zeros((0, 6))
                if start == "static":
                    self.u = self.model.static(f)
                self.hub = None if hub is None else np.array(hub, dtype=float)
            self._begin(f, start)
        if self._windowed():
            # explicit controller and preload stiffness: their loads from the state at the
            # step's start, held
            qb0, _ = self._window()
            fc = f + self._trim_force() + self._preload_force()
            if self.rho_inf != 1.0:
                self._step_alpha(fc, h)
            else:
                self._step_newmark(fc, h)
            self.t += h
            if hub is not None:
                self.hub = np.array(hub, dtype=float)
            self._record()
            qb1, _ = self._window()
            self.z = self.z + 0.5 * h * (qb0 + qb1)
            return
        if self.rho_inf != 1.0:
            return self._step_alpha(f, h)
        return self._step_newmark(f, h)

    def _step_newmark(self, f: np.ndarray, h: float):
        m = self.model
        u, v, a = self.u, self.v, self.a
        if self.mass_delta is None:
            rhs = f + m.inertia() @ ((4.0 / h**2) * u + (4.0 / h) * v + a) + m.C @ ((2.0 / h) * u + v)
        else:
            rhs = f + self._inertia_times((4.0 / h**2) * u + (4.0 / h) * v + a) + m.C @ ((2.0 / h) * u + v)
        if self._implicit_trim():
            kp, kd, ki = m.trim_gains
            mr = m.M @ m.R
            q = m.R.T @ (m.M @ u)
            rhs = rhs + mr @ (kd * (m.R.T @ (m.M @ ((2.0 / h) * u + v))) - ki * (self.z + 0.5 * h * q))
        md = m.damping_lowrank()
        if md is not None:
            rhs = rhs + md[0] @ (md[1] * (md[0].T @ ((2.0 / h) * u + v)))
        un = self._solve(h, rhs)
        vn = (2.0 / h) * (un - u) - v
        an = (4.0 / h**2) * (un - u) - (4.0 / h) * v - a
        if self._implicit_trim():
            self.z = self.z + 0.5 * h * (m.R.T @ (m.M @ u) + m.R.T @ (m.M @ un))
        self.u, self.v, self.a, self.p = un, vn, an, an

    def _step_alpha(self, f: np.ndarray, h: float):
        """One generalized-alpha step (rho_inf < 1): the predictor u~, v~ of the update with
        a+ = 0, then the linear equilibrium at t + h for u+ (the same matrix structure as
        the average-acceleration step, with g1, g2 of _gains)."""
        m = self.model
        am, af, g, b = self.alpha_m, self.alpha_f, self.gamma, self.beta
        u, v, a, p = self.u, self.v, self.a, self.p
        p0 = (af * a - am * p) / (1 - am)                 # p+ = p0 + c a+
        ut = u + h * v + h * h * ((0.5 - b) * p + b * p0)
        vt = v + h * ((1 - g) * p + g * p0)
        g1, g2 = self._gains(h)
        w = g2 * ut - vt                                  # v+ = g2 u+ - w
        rhs = f + self._inertia_times(g1 * ut) + m.C @ w
        if self._implicit_trim():
            kp, kd, ki = m.trim_gains
            mr = m.M @ m.R
            q = m.R.T @ (m.M @ u)
            rhs = rhs + mr @ (kd * (m.R.T @ (m.M @ w)) - ki * (self.z + 0.5 * h * q))
        md = m.damping_lowrank()
        if md is not None:
            rhs = rhs + md[0] @ (md[1] * (md[0].T @ w))
        un = self._solve(h, rhs)
        an = g1 * (un - ut)
        vn = g2 * un - w
        pn = p0 + (1 - af) / (1 - am) * an
        if self._implicit_trim():
            self.z = self.z + 0.5 * h * (m.R.T @ (m.M @ u) + m.R.T @ (m.M @ un))
        self.u, self.v, self.a, self.p = un, vn, an, pn
