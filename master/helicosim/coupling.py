"""Partition iteration of the coupled rotor-fuselage system (paper section 3, steps (a)-(d)).

Serial (Gauss-Seidel) fixed-point scheme on the junction displacement coefficients x:

    (a)-(b) rotor FMU, periodic mode:    hub loads f_HF = R(x)      (one period of hub motion in)
    (c)     fuselage FMU, periodic mode: x_tilde   = F(f_HF)       (periodic response of eq. 32)
    (d)     residual = ||x_tilde - x|| / max(||x_tilde||, 1e-12)   (convergence.RelativeChange)
            x <- acceleration.perform(x, x_tilde)                  (none / constant / Aitken /
                                                                    IQN-ILS; receptance-qn also
                                                                    gets the hub loads f_HF)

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
from .errors import FmuError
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
    trim: dict | None = None  # trim summary (trim.TrimNewton.summary), None without [trim]
    stations: dict[str, np.ndarray] = field(default_factory=dict)  # station -> (3, 2N+1) ax, ay, az (coupled)

    def __repr__(self):
        return (f"CouplingResult(success={self.success}, status={self.status!r}, nit={self.nit}, "
                f"residual={self.residual:.3e}, message={self.message!r})")


IterationCallback = Callable[[int, "float | None", "float | None", dict], None]
# callback(iteration, residual (None in rigid-hub), relaxation used next (None: stop), rotor Newton status)


class PartitionIteration:
    """Serial-implicit partition iteration; see the module docstring."""

    def __init__(self, rotor: RotorPeriodic, fuselage: FuselagePeriodic | None,
                 acceleration: Acceleration, measure: RelativeChange, max_iterations: int,
                 callback: IterationCallback | None = None,
                 should_stop: Callable[[], bool] | None = None,
                 harmonic_mask: np.ndarray | None = None, trim=None,
                 trim_callback: Callable[[dict], None] | None = None,
                 junction0: np.ndarray | None = None):
        self.rotor = rotor
        self.trim = trim  # trim.TrimNewton or None (docs/trim.md)
        self.trim_callback = trim_callback
        self._trim_ok = trim is None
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
        if self.trim is not None:
            if success and not self._trim_ok:
                success, status = False, "not-converged"
            if not self._trim_ok and status != "interrupted":
                message += ("; trim not converged after " f"{len(self.trim.history)} iterations "
                            "(max |scaled residual|: " + ", ".join(
                                f"{h['max_residual']:.3e}" for h in self.trim.history) + ")")
        return CouplingResult(
            success=success, status=status, message=message, nit=nit, residual=residual,
            residual_history=hist, relaxation_history=relax,
            configuration="coupled" if self.fuselage is not None else "rigid-hub",
            harmonics=r.n, omega=r.omega, hub_loads=hub, junction=x,
            blade=r.blade_outputs() if hub is not None else {},
            scalars=r.scalar_outputs() if hub is not None else {},
            rotor_newton=newton, time_rotor=r.fmu.fmi_time,
            time_fuselage=self.fuselage.fmu.fmi_time if self.fuselage is not None else 0.0,
            time_total=time.perf_counter() - t0,
            trim=self.trim.summary(self._trim_ok) if self.trim is not None else None,
            stations=({k: self._filter(v) for k, v in self.fuselage.station_outputs().items()}
                      if self.fuselage is not None and hub is not None else {}))

    # -- trim, solved together with the partition iteration (trim.py) -------------------
    def _trim_evaluate(self, x: np.ndarray, hub: np.ndarray) -> dict:
        """Scaled trim residuals of the rotor evaluation just made (controls of the trim);
        builds the trim Jacobian at this junction motion when needed; logs the iteration."""
        tr, r = self.trim, self.rotor
        spec = tr.spec
        measured = spec.measured(hub, r.blade_outputs(), r.scalar_outputs(), tr.controls)
        res = spec.residuals(measured)
        entry = tr.record(res, measured)
        self._trim_ok = tr.converged(res)
        self._trim_built = False
        if not self._trim_ok and tr.needs_jacobian():
            def evaluate(controls):
                h, b, sc, _ = r.probe(x, controls)
                return spec.residuals(spec.measured(self._filter(h), b, sc, controls))
            tr.build_jacobian(tr.vector(res), evaluate)
            self._trim_built = True
        if self.trim_callback:
            self.trim_callback(entry)
        return res

    def _trim_step(self, res: dict) -> None:
        self.rotor.set_controls(self.trim.step(self.trim.vector(res), self._trim_built))

    def _run_rigid_trim(self, x, newton, t0) -> CouplingResult:
        """Rigid hub with [trim]: Newton on the controls, one rotor solve an iteration."""
        tr = self.trim
        hub = None
        for k in range(1, tr.spec.max_iterations + 1):
            if self.should_stop():
                return self._result(False, "interrupted", "interrupted by the user", k - 1,
                                    float("nan"), [], [], hub, x, newton, t0)
            hub = self.rotor.step(x)
            problem = self._rotor_problem(newton)
            if self.callback:
                self.callback(k, None, None, newton[-1])
            if problem:
                return self._result(False, "not-converged", problem, k, float("nan"), [], [],
                                    hub, x, newton, t0)
            res = self._trim_evaluate(x, hub)
            if self._trim_ok:
                return self._result(True, "converged", f"rigid hub: trimmed in {k} iterations",
                                    k, 0.0, [], [], hub, x, newton, t0)
            self._trim_step(res)
        return self._result(False, "not-converged", "rigid hub", tr.spec.max_iterations, float("nan"),
                            [], [], hub, x, newton, t0)

    RETREATS = 4    # halvings toward the best iterate when the rotor fails at an iterate

    def _rotor_step(self, x: np.ndarray):
        """(hub loads, x) of the rotor at x. With an acceleration that can step back
        (receptance-qn) and a rotor FMU that can roll back (canGetAndSetFMUstate), a rotor
        whose own periodic solve fails at x is rolled back (fmi2SetFMUstate) and evaluated at
        the acceleration's retreat point instead."""
        retreat = getattr(self.acceleration, "retreat", None)
        fmu = self.rotor.fmu
        if retreat is None or not fmu.can_roll_back:
            return self._filter(self.rotor.step(x)), x
        for attempt in range(self.RETREATS + 1):
            state = fmu.get_state()
            try:
                return self._filter(self.rotor.step(x)), x
            except FmuError:
                if attempt == self.RETREATS:
                    raise
                fmu.set_state(state)
                x = retreat(x)
            finally:
                fmu.free_state(state)
        raise AssertionError("unreachable")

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

        if self.fuselage is None and self.trim is not None:
            return self._run_rigid_trim(x, newton, t0)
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
        # with [trim], the accelerated unknown is z = [junction coefficients, free controls]:
        # the coupled fixed-point map is (x, u) -> (F(R(x, u)), u - J^-1 r(x, u)), so the
        # acceleration (IQN-ILS) learns the interaction of trim and coupling (docs/trim.md)
        trimmed = self.trim is not None
        nx = x.size
        self.acceleration.initialize(np.concatenate([x.ravel(), self.trim.u]) if trimmed else x)
        hub = None
        x_tilde = x
        for k in range(1, self.max_iterations + 1):
            if self.should_stop():
                return self._result(False, "interrupted", "interrupted by the user", k - 1,
                                    hist[-1] if hist else float("nan"), hist, relax, hub,
                                    x_tilde, newton, t0)
            hub, x = self._rotor_step(x)  # (a)-(b)
            problem = self._rotor_problem(newton)
            trim_res = self._trim_evaluate(x, hub) if self.trim is not None and not problem else None
            x_tilde = self._filter(self.fuselage.step(hub))  # (c)
            res = self.measure.residual(x, x_tilde)  # (d)
            hist.append(res)
            if problem:
                relax.append(None)
                if self.callback:
                    self.callback(k, res, None, newton[-1])
                return self._result(False, "not-converged", problem, k, res, hist, relax, hub,
                                    x_tilde, newton, t0)
            if self.measure.converged(res) and self._trim_ok:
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
            if trimmed:
                if len(self.trim.history) >= self.trim.spec.max_iterations and not self._trim_ok:
                    return self._result(False, "not-converged", f"iteration {k}", k, res, hist,
                                        relax + [None], hub, x_tilde, newton, t0)
                u = self.trim.u
                u_tilde = (self.trim.proposal(self.trim.vector(trim_res), self._trim_built)
                           if self.trim.jacobian is not None else u)
                if getattr(self.acceleration, "uses_loads", False):
                    # receptance-qn: the trim's own proposal for u, Newton for x given it
                    x = self.acceleration.perform(x, x_tilde, loads=hub, u=u, u_next=u_tilde)
                    self.rotor.set_controls(self.trim.set_free(u_tilde))
                else:
                    z = self.acceleration.perform(np.concatenate([x.ravel(), u]),
                                                  np.concatenate([x_tilde.ravel(), u_tilde]))
                    x = z[:nx].reshape(x.shape)
                    self.rotor.set_controls(self.trim.set_free(z[nx:]))
            elif getattr(self.acceleration, "uses_loads", False):
                x = self.acceleration.perform(x, x_tilde, loads=hub)
            else:
                x = self.acceleration.perform(x, x_tilde)
            relax.append(self.acceleration.relaxation)
            if self.callback:
                self.callback(k, res, self.acceleration.relaxation, newton[-1])
        return self._result(False, "not-converged",
                            f"not converged after {self.max_iterations} iterations (residual "
                            f"{hist[-1]:.3e} > {self.measure.tolerance:g})", self.max_iterations,
                            hist[-1], hist, relax, hub, x_tilde, newton, t0)
