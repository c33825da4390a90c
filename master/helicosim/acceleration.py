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
        cols = list(range(V.shape[1]))
        order = cols[::-1]  # newest first
        kept: list[int] = []
        Q = np.zeros((V.shape[0], 0))
        for j in order:
            v = V[:, j]
            w = v - Q @ (Q.T @ v)
            nv = np.linalg.norm(v)
            if nv > 0 and np.linalg.norm(w) > self.filter_eps * nv:
                Q = np.column_stack([Q, w / np.linalg.norm(w)])
                kept.append(j)
        return sorted(kept)

    def converged(self):
        self._r, self._xt = [], []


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
    raise ValueError(f"unknown acceleration {name!r}")
