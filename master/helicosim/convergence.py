"""Convergence measure of the partition iteration (paper section 3 (d)).

The paper stops "when the periodic responses of the junction resulting from two
consecutive iterations are approximately the same". Here: x is the junction displacement
coefficient vector the rotor was given (6 components x (2N+1) Fourier coefficients, m and
rad, flattened), x_tilde the fuselage's response to the resulting hub loads; the measure is

    residual = ||x_tilde - x||_2 / max(||x_tilde||_2, 1e-12)

(preCICE's relative convergence measure on the fixed-point residual). The iteration has
converged when residual <= coupling.tolerance. The floor 1e-12 (m or rad) only guards a
junction that does not move at all (then the absolute change is compared with 1e-12).
"""

from __future__ import annotations

import numpy as np

FLOOR = 1e-12


class RelativeChange:
    def __init__(self, tolerance: float, floor: float = FLOOR):
        self.tolerance = float(tolerance)
        self.floor = float(floor)

    def residual(self, x, x_tilde) -> float:
        x = np.asarray(x, dtype=float).ravel()
        xt = np.asarray(x_tilde, dtype=float).ravel()
        return float(np.linalg.norm(xt - x) / max(np.linalg.norm(xt), self.floor))

    def converged(self, residual: float) -> bool:
        return bool(np.isfinite(residual) and residual <= self.tolerance)
