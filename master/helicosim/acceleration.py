"""Acceleration of the fixed-point (partition) iteration, preCICE-style.

One small interface (`Acceleration`): `initialize(x0)`, `perform(x, x_tilde) -> x_next`,
`converged()`. With the fixed-point map H (rotor then fuselage, paper section 3 (a)-(d)),
x_tilde = H(x) and the residual is r = x_tilde - x. Every scheme updates

    x_next = x + w_k r

and differs only in how the relaxation factor w_k is chosen:

- `NoAcceleration`:  w_k = 1 (plain Gauss-Seidel partition iteration, the paper's (d));
- `ConstantRelaxation(w)`: w_k = w;
- `Aitken(w0)`: dynamic relaxation of Irons & Tuck (1969), vector form as in
  preCICE and Kuettler & Wall (2008):
      w_k = -w_{k-1} * r_{k-1}.(r_k - r_{k-1}) / ||r_k - r_{k-1}||^2,
  w_0 = the initial relaxation. When the denominator vanishes (r_k == r_{k-1},
  e.g. the iteration has stalled exactly) the previous factor is kept.

- `IQNILS(w0)`: interface quasi-Newton with inverse Jacobian from a least-squares
  model (Degroote, Bathe & Vierendeels 2009; preCICE's IQN-ILS). With the differences
  V = [r_k - r_i], W = [x_tilde_k - x_tilde_i] over the kept history,
      c = argmin ||V c + r_k||,   x_next = x_tilde_k + W c,
  which is exact for an affine map once the history spans its range. The first step is
  a relaxation with w0. It converges where no scalar factor can: for a map whose
  Jacobian has eigenvalues both >> 1 and < 1 (the "added-mass" instability of
  displacement-in, load-out partitioning when the rotor's inertia beats the airframe's
  dynamic stiffness at some harmonic).
"""

from __future__ import annotations

import numpy as np


class Acceleration:
    name = "base"

    def __init__(self):
        self.relaxation: float | None = None  # factor used by the last perform()

    def initialize(self, x0: np.ndarray) -> None:
        """Called once before the first iteration with the initial junction motion."""

    def perform(self, x: np.ndarray, x_tilde: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def converged(self) -> None:
        """Called when the coupling has converged (multi-window schemes reuse history)."""


class NoAcceleration(Acceleration):
    name = "none"

    def perform(self, x, x_tilde):
        self.relaxation = 1.0
        return np.array(x_tilde, dtype=float, copy=True)


class ConstantRelaxation(Acceleration):
    name = "constant"

    def __init__(self, relaxation: float):
        super().__init__()
        if not 0.0 < relaxation < 2.0:
            raise ValueError("relaxation must be in (0, 2)")
        self.factor = float(relaxation)

    def perform(self, x, x_tilde):
        self.relaxation = self.factor
        return x + self.factor * (x_tilde - x)


class Aitken(Acceleration):
    name = "aitken"

    def __init__(self, initial_relaxation: float):
        super().__init__()
        self.initial = float(initial_relaxation)
        self._r_prev: np.ndarray | None = None
        self._factor = self.initial

    def initialize(self, x0):
        self._r_prev = None
        self._factor = self.initial

    def perform(self, x, x_tilde):
        r = (np.asarray(x_tilde, dtype=float) - np.asarray(x, dtype=float)).ravel()
        if self._r_prev is not None:
            dr = r - self._r_prev
            den = float(dr @ dr)
            # guard: a zero (or denormal) denominator keeps the previous factor
            if den > 1e-300 and np.isfinite(den):
                self._factor = -self._factor * float(self._r_prev @ dr) / den
        self._r_prev = r
        self.relaxation = self._factor
        return x + self._factor * (np.asarray(x_tilde, dtype=float) - x)

    def converged(self):
        self._r_prev = None


class IQNILS(Acceleration):
    name = "iqn-ils"

    def __init__(self, initial_relaxation: float, max_columns: int | None = None,
                 filter_eps: float = 1e-10):
        super().__init__()
        self.initial = float(initial_relaxation)
        self.max_columns = max_columns
        self.filter_eps = float(filter_eps)
        self._r: list[np.ndarray] = []
        self._xt: list[np.ndarray] = []

    def initialize(self, x0):
        self._r, self._xt = [], []

    def perform(self, x, x_tilde):
        x = np.asarray(x, dtype=float)
        xt = np.asarray(x_tilde, dtype=float)
        r = (xt - x).ravel()
        self._r.append(r)
        self._xt.append(xt.ravel())
        limit = self.max_columns or r.size
        if len(self._r) > limit + 1:
            self._r.pop(0)
            self._xt.pop(0)
        if len(self._r) == 1:
            self.relaxation = self.initial
            return x + self.initial * (xt - x)
        V = np.column_stack([r - ri for ri in self._r[:-1]])
        W = np.column_stack([self._xt[-1] - xi for xi in self._xt[:-1]])
        # QR filter: drop (oldest first) columns that are nearly dependent on the newer
        # ones, so the least-squares problem stays well conditioned
        keep = self._filter(V)
        V, W = V[:, keep], W[:, keep]
        c, *_ = np.linalg.lstsq(V, -r, rcond=None)
        self.relaxation = None  # a quasi-Newton step has no scalar factor
        return (xt.ravel() + W @ c).reshape(xt.shape)

    def _filter(self, V) -> list[int]:
        return independent_columns(V, self.filter_eps)

    def converged(self):
        self._r, self._xt = [], []


def independent_columns(V: np.ndarray, eps: float) -> list[int]:
    """Columns of V kept by a QR filter, newest (last) first: a column whose part orthogonal
    to the newer kept ones is below eps of its norm is dropped (preCICE's QR1 filter)."""
    kept: list[int] = []
    Q = np.zeros((V.shape[0], 0))
    for j in range(V.shape[1] - 1, -1, -1):
        v = V[:, j]
        w = v - Q @ (Q.T @ v)
        nv = np.linalg.norm(v)
        if nv > 0 and np.linalg.norm(w) > eps * nv:
            Q = np.column_stack([Q, w / np.linalg.norm(w)])
            kept.append(j)
    return sorted(kept)


# receptance-qn retakes the rotor Jacobian when an iteration cuts the residual by less than this
REFRESH_RATE = 0.1
TRIM_REFRESH_RATE = 0.5     # the same with [trim]


class ReceptanceQN(Acceleration):
    """Interface quasi-Newton that knows the fuselage (issue 12; docs/coupling.md).

    The fuselage's periodic map is affine and probed through FMI once
    (receptance.probe): x~ = H f + c. Only the rotor's map f = R(x) is unknown. It is
    modelled as f(z) ~ f_k + P (z - z_k), z = [x; u] (u: the free trim controls, if any),
    P = [J, G], with the prior P_0 = [J_0, 0], J_0 the rotor's analytic inertia Jacobian
    (n Omega)^2 M per harmonic (receptance.inertia_jacobian), corrected by the multi-secant
    least-change update over the run's history (generalized Broyden):

        P = P_0 + (dF - P_0 dZ) dZ^+,   dZ = [z_k - z_i], dF = [f_k - f_i]

    (dZ^+ the pseudo-inverse, on QR-filtered columns). The step is Newton's on the coupled
    residual r(x) = H R(x) + c - x with that model:

        (I - H J) dx = (x~_k - x_k) + H G (u_{k+1} - u_k),   x_{k+1} = x_k + dx

    where u_{k+1} is the trim's own proposal. With the exact J it is Newton's method; the
    prior carries the large eigenvalues of the added-mass instability (the rotor's inertia
    against the light hub), so the secant part only learns the blades' dynamics and
    aerodynamics, a small correction.
    """

    name = "receptance-qn"
    uses_loads = True
    MAX_REJECTIONS = 4

    def __init__(self, receptance, rotor_jacobian0: np.ndarray, filter_eps: float = 1e-10,
                 rotor_jacobian=None, refresh_rate: float = REFRESH_RATE):
        super().__init__()
        self.receptance = receptance
        self.J0 = np.asarray(rotor_jacobian0, dtype=float)
        self.filter_eps = float(filter_eps)
        # rotor_jacobian(): the rotor's own derivative at its last evaluation (the rotor FMU's
        # fmi2GetDirectionalDerivative), or None; taken at the first iteration and again
        # when an iteration cuts the residual by less than refresh_rate
        self.rotor_jacobian = rotor_jacobian
        self.refresh_rate = float(refresh_rate)
        self.jacobians = 0       # rotor Jacobians taken
        self.model_error = 0.0   # largest |H f + c - x~| / |x~| seen (0 for an affine fuselage)
        self._z: list[np.ndarray] = []
        self._f: list[np.ndarray] = []
        self._res: list[float] = []
        self._best = None        # (x, ||x~ - x||, x~ - x) of the best (last accepted) iterate
        self._direction, self._alpha = None, 1.0   # its Newton direction and the step taken
        self._rejections = 0     # rejections in a row
        self.rejected = 0        # iterates rejected by the globalization
        self.retreats = 0        # rotor failures stepped back from

    def initialize(self, x0):
        self._z, self._f, self._res = [], [], []
        self._best = None
        self._rejections = 0

    def _refresh(self, slow: bool) -> None:
        """Take the rotor's Jacobian (at the evaluation just made) as the new prior and restart
        the secant history: at the first iteration and when the iteration is slow."""
        if self.rotor_jacobian is None or not (self.jacobians == 0 or slow):
            return
        J = self.rotor_jacobian()
        if J is None:
            self.rotor_jacobian = None      # the FMU has none: the analytic prior stays
            return
        self.J0 = J
        self.jacobians += 1
        self._z, self._f = self._z[-1:], self._f[-1:]

    def perform(self, x, x_tilde, loads=None, u=None, u_next=None):
        if loads is None:
            raise ValueError("receptance-qn needs the hub loads of the evaluation")
        rec = self.receptance
        idx = rec.index
        x = np.asarray(x, dtype=float)
        xt = np.asarray(x_tilde, dtype=float)
        xa, xta = x.ravel()[idx], xt.ravel()[idx]
        fa = np.asarray(loads, dtype=float).ravel()[idx]
        u = np.zeros(0) if u is None else np.asarray(u, dtype=float)
        du = np.zeros(0) if u_next is None else np.asarray(u_next, dtype=float) - u
        self.model_error = max(self.model_error, rec.check(loads, xt))
        self._z.append(np.concatenate([xa, u]))
        self._f.append(fa)
        r = xta - xa
        norm = float(np.linalg.norm(r))
        self._res.append(norm / max(float(np.linalg.norm(xta)), 1e-300))
        self.relaxation = None  # a quasi-Newton step has no scalar factor
        # globalization (without trim, whose control steps change the residual too): an
        # iterate that does not lower ||x~ - x|| below the best one is rejected. The next trial
        # starts again from the best iterate: with the rotor's Jacobian, along half the last
        # step (backtracking); with the secant model only, along the Newton direction of the
        # model that now knows the rejected point, or along half the last step when that
        # proposal is the rejected step again (the model was right, the step too long). After
        # MAX_REJECTIONS in a row the iterate is taken anyway (a watchdog).
        rejected = (u.size == 0 and self._best is not None and not norm < self._best[1]
                    and self._rejections < self.MAX_REJECTIONS)
        if rejected:
            self.rejected += 1
            self._rejections += 1
            base, rbase = self._best[0], self._best[2]
        else:
            # with trim the residual also falls slowly because the controls still move, so
            # there "slow" means not even halved (measured on forward-trimmed: 5 Jacobians in 9
            # iterations with the 10x rule, 65 s; 1 Jacobian made forward-rigid's coupled trim
            # diverge)
            rate = self.refresh_rate if u.size == 0 else TRIM_REFRESH_RATE
            slow = self._best is not None and norm > rate * self._best[1]
            self._best = (xa, norm, r)
            self._rejections = 0
            self._refresh(slow)
            base, rbase = xa, r
        if rejected and self.rotor_jacobian is not None:
            # the direction came from the rotor's own Jacobian at the best iterate: keep it
            # and backtrack (secant pairs from far trial points would only blur it)
            self._alpha *= 0.5
            return self._full(x, base + self._alpha * self._direction)
        d = self._newton_direction(xa, fa, u, du, rbase)
        if rejected:
            tried = self._alpha * self._direction
            if np.linalg.norm(d - tried) <= 0.1 * np.linalg.norm(tried):
                self._alpha *= 0.5
                return self._full(x, base + self._alpha * self._direction)
        self._direction, self._alpha = d, 1.0
        return self._full(x, base + d)

    def _newton_direction(self, xa, fa, u, du, r) -> np.ndarray:
        """(I - H J) d = r + H G du with the prior and the multi-secant correction over the
        history since the last rotor Jacobian."""
        rec = self.receptance
        na, nu = xa.size, u.size
        P = np.hstack([self.J0, np.zeros((na, nu))])
        if len(self._z) > 1:
            z = self._z[-1]
            dZ = np.column_stack([z - zi for zi in self._z[:-1]])
            dF = np.column_stack([fa - fi for fi in self._f[:-1]])
            keep = independent_columns(dZ, self.filter_eps)
            dZ, dF = dZ[:, keep], dF[:, keep]
            # P dZ = dF on the kept columns, least change from the prior: (dF - P dZ) dZ^+
            P = P + (dF - P @ dZ) @ np.linalg.pinv(dZ, rcond=1e-12)
        J, G = P[:, :na], P[:, na:]
        rhs = r + (rec.H @ (G @ du) if nu else 0.0)
        A = np.eye(na) - rec.H @ J
        try:
            return np.linalg.solve(A, rhs)
        except np.linalg.LinAlgError:
            return np.linalg.lstsq(A, rhs, rcond=None)[0]

    def _full(self, x, active) -> np.ndarray:
        out = np.zeros(x.size)
        out[self.receptance.index] = active
        return out.reshape(x.shape)

    def retreat(self, x_failed) -> np.ndarray:
        """The next iterate after the rotor could not be evaluated at x_failed (its own periodic
        solve failed there): halfway back to the best iterate (or to the start)."""
        idx = self.receptance.index
        xf = np.asarray(x_failed, dtype=float)
        base = self._best[0] if self._best is not None else np.zeros(idx.size)
        self.retreats += 1
        return self._full(xf, base + 0.5 * (xf.ravel()[idx] - base))

    def converged(self):
        self._z, self._f, self._res = [], [], []
        self._best = None


def make_acceleration(name: str, relaxation: float) -> Acceleration:
    """`coupling.acceleration` + `coupling.relaxation` -> an Acceleration."""
    if name == "none":
        return NoAcceleration()
    if name == "constant":
        return ConstantRelaxation(relaxation)
    if name == "aitken":
        return Aitken(relaxation)
    if name == "iqn-ils":
        return IQNILS(relaxation)
    if name == "receptance-qn":
        raise ValueError("receptance-qn needs the fuselage's receptance: build it with "
                         "ReceptanceQN(receptance.probe(...), J0)")
    raise ValueError(f"unknown acceleration {name!r}")
