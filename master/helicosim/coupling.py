"""Partition iteration of the coupled rotor-fuselage system (paper section 3, steps (a)-(d)).

Serial (Gauss-Seidel) fixed-point scheme on the junction displacement coefficients x:

    (a)-(b) rotor FMU, periodic mode:    hub loads f_HF = R(x)      (one period of hub motion in)
    (c)     fuselage FMU, periodic mode: x_tilde   = F(f_HF)       (periodic response of eq. 32)
    (d)     residual = ||x_tilde - x|| / max(||x_tilde||, 1e-12)   (convergence.RelativeChange)
            x <- acceleration.perform(x, x_tilde)                  (none / constant / Aitken)

starting from the undeformed junction x_0 = 0, until the residual is below
`coupling.tolerance` or `coupling.max_iterations` rotor+fuselage evaluations are spent.
`rigid-hub` evaluates the rotor once with x = 0.

The coupling scheme (this module), the acceleration (acceleration.py) and the
convergence measure (convergence.py) are separate objects and can be combined freely.

Harmonic filter (`coupling.filter = "blade-passage"`, the default): with N_b identical
blades, hub loads that contain only the mean and multiples of N_b per rev produce
junction motion with the same content, and that motion produces such hub loads again:
the blade-passage harmonics form an invariant subspace holding the exact solution.
The other harmonics are zero in exact arithmetic, but the partition iteration
amplifies their round-off by the coupled map's largest eigenvalues (hundreds, from the
rotor's inertia against a light hub), so both exchanged vectors are projected onto the
subspace. This also halves the unknowns that IQN-ILS has to learn.
On convergence the reported hub loads are R(x) of the last iteration and the reported
junction motion is x_tilde = F(R(x)): the fuselage's response to exactly those loads.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .acceleration import Acceleration
from .convergence import RelativeChange
from helicosim_fmi import contract

from .periodic_fmus import FuselagePeriodic, RotorPeriodic


@dataclass
class CouplingResult:
    """SciPy-like result of the partition iteration."""

    success: bool
    status: str  # "converged" | "not-converged" | "interrupted"
    message: str
    nit: int  # rotor (and fuselage) evaluations
    residual: float
    residual_history: list[float] = field(default_factory=list)
    relaxation_history: list[float | None] = field(default_factory=list)
    configuration: str = "coupled"
    harmonics: int = 0
    omega: float = 0.0
    hub_loads: np.ndarray | None = None  # (6, 2N+1), HUB_LOADS order
    junction: np.ndarray | None = None  # (6, 2N+1), JUNCTION order (zeros in rigid-hub)
    blade: dict[str, np.ndarray] = field(default_factory=dict)  # q -> (blades, 2N+1)
    scalars: dict[str, float] = field(default_factory=dict)  # rotor.thrust, rotor.mu, ...
    rotor_newton: list[dict] = field(default_factory=list)  # per iteration, if offered
    time_rotor: float = 0.0  # wall time in rotor FMI calls [s]
    time_fuselage: float = 0.0
    time_total: float = 0.0

    def __repr__(self):
        return (f"CouplingResult(success={self.success}, status={self.status!r}, nit={self.nit}, "
                f"residual={self.residual:.3e}, message={self.message!r})")


IterationCallback = Callable[[int, "float | None", "float | None", dict], None]
# callback(iteration, residual (None in rigid-hub), relaxation used next (None: stop), rotor Newton status)


def blade_passage_mask(harmonics: int, blades: int) -> np.ndarray:
    """1 for the mean and the multiples of N_b per rev in a [mean, cos_1..N, sin_1..N] row."""
    n = np.arange(1, harmonics + 1)
    keep = (n % blades == 0).astype(float)
    return np.concatenate([[1.0], keep, keep])


class PartitionIteration:
    """Serial-implicit partition iteration; see the module docstring."""

    def __init__(self, rotor: RotorPeriodic, fuselage: FuselagePeriodic | None,
                 acceleration: Acceleration, measure: RelativeChange, max_iterations: int,
                 callback: IterationCallback | None = None,
                 should_stop: Callable[[], bool] | None = None,
                 harmonic_mask: np.ndarray | None = None, junction0: np.ndarray | None = None):
        self.rotor = rotor
        # initial iterate x_0 (a warm start, e.g. a neighbouring sweep point's converged
        # junction motion); None: the undeformed junction x_0 = 0
        self.junction0 = None if junction0 is None else np.array(junction0, dtype=float)
        self.mask = None if harmonic_mask is None else np.asarray(harmonic_mask, dtype=float)
        self.fuselage = fuselage
        self.acceleration = acceleration
        self.measure = measure
        self.max_iterations = int(max_iterations)
        self.callback = callback
        self.should_stop = should_stop or (lambda: False)

    def _result(self, success, status, message, nit, residual, hist, relax, hub, x, newton, t0):
        r = self.rotor
        return CouplingResult(
            success=success, status=status, message=message, nit=nit, residual=residual,
            residual_history=hist, relaxation_history=relax,
            configuration="coupled" if self.fuselage is not None else "rigid-hub",
            harmonics=r.n, omega=r.omega, hub_loads=hub, junction=x,
            blade=r.blade_outputs() if hub is not None else {},
            scalars=r.scalar_outputs() if hub is not None else {},
            rotor_newton=newton, time_rotor=r.fmu.fmi_time,
            time_fuselage=self.fuselage.fmu.fmi_time if self.fuselage is not None else 0.0,
            time_total=time.perf_counter() - t0)

    def _filter(self, coefficients: np.ndarray) -> np.ndarray:
        return coefficients if self.mask is None else coefficients * self.mask

    def _rotor_problem(self, newton: list[dict]) -> str | None:
        st = self.rotor.newton_status()
        newton.append(st)
        if st.get("converged") is False:
            return (f"the rotor's periodic Newton solve did not converge "
                    f"({st.get('newton_iterations', '?')} iterations, residual "
                    f"{st.get('residual', float('nan')):.3e}); raise solver.newton_max_iterations "
                    f"or check the scenario")
        return None

    def run(self) -> CouplingResult:
        t0 = time.perf_counter()
        shape = (len(contract.JUNCTION), 2 * self.rotor.n + 1)
        x = np.zeros(shape)
        if self.junction0 is not None and self.fuselage is not None:
            if self.junction0.shape != shape:
                raise ValueError(f"junction0 has shape {self.junction0.shape}, expected {shape}")
            x = self._filter(self.junction0.copy())
        newton: list[dict] = []

        if self.fuselage is None:  # rigid-hub: the junction is held still
            hub = self.rotor.step(x)
            problem = self._rotor_problem(newton)
            if self.callback:
                self.callback(1, None, None, newton[-1])
            if problem:
                return self._result(False, "not-converged", problem, 1, float("nan"), [], [],
                                    hub, x, newton, t0)
            return self._result(True, "converged", "rigid hub: rotor periodic solution", 1, 0.0,
                                [], [], hub, x, newton, t0)

        hist: list[float] = []
        relax: list[float | None] = []
        self.acceleration.initialize(x)
        hub = None
        x_tilde = x
        for k in range(1, self.max_iterations + 1):
            if self.should_stop():
                return self._result(False, "interrupted", "interrupted by the user", k - 1,
                                    hist[-1] if hist else float("nan"), hist, relax, hub,
                                    x_tilde, newton, t0)
            hub = self._filter(self.rotor.step(x))  # (a)-(b)
            problem = self._rotor_problem(newton)
            x_tilde = self._filter(self.fuselage.step(hub))  # (c)
            res = self.measure.residual(x, x_tilde)  # (d)
            hist.append(res)
            if problem:
                relax.append(None)
                if self.callback:
                    self.callback(k, res, None, newton[-1])
                return self._result(False, "not-converged", problem, k, res, hist, relax, hub,
                                    x_tilde, newton, t0)
            if self.measure.converged(res):
                relax.append(None)
                if self.callback:
                    self.callback(k, res, None, newton[-1])
                self.acceleration.converged()
                return self._result(True, "converged",
                                    f"converged in {k} iterations (residual {res:.3e} <= "
                                    f"{self.measure.tolerance:g})", k, res, hist, relax, hub,
                                    x_tilde, newton, t0)
            if not np.isfinite(res) or not np.all(np.isfinite(x_tilde)):
                relax.append(None)
                if self.callback:
                    self.callback(k, res, None, newton[-1])
                return self._result(False, "not-converged",
                                    f"diverged: non-finite junction motion at iteration {k}", k, res,
                                    hist, relax, hub, x_tilde, newton, t0)
            x = self.acceleration.perform(x, x_tilde)
            relax.append(self.acceleration.relaxation)
            if self.callback:
                self.callback(k, res, self.acceleration.relaxation, newton[-1])
        return self._result(False, "not-converged",
                            f"not converged after {self.max_iterations} iterations (residual "
                            f"{hist[-1]:.3e} > {self.measure.tolerance:g})", self.max_iterations,
                            hist[-1], hist, relax, hub, x_tilde, newton, t0)
