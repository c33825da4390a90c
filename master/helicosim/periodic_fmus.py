"""The rotor and fuselage FMUs in periodic mode, as the partition iteration sees them.

`RotorPeriodic` and `FuselagePeriodic` wrap one `Fmu` each and expose exactly the
calls the partition iteration needs (paper section 3 (b) and (c)), in the one coefficient
layout of helicosim_fmi.fourier:

- rotor:    junction displacement coefficients (6, 2N+1) -> hub-load coefficients (6, 2N+1)
- fuselage: hub-load coefficients (6, 2N+1) -> junction displacement coefficients (6, 2N+1)

Both run in mode "periodic": each doStep(t, T) returns the steady periodic response to the
current periodic inputs, T = 2 pi / Omega. The variable names are the junction contract's
(helicosim_fmi.contract); the master knows nothing else of the models.
"""

from __future__ import annotations

import numpy as np
from helicosim_fmi import contract

from .fmu import Fmu


class PeriodicFmu:
    """One FMU in periodic mode: each `step` sets one period of input coefficients, makes
    one doStep of one period T = 2 pi / Omega, and returns the output coefficients."""

    def __init__(self, fmu: Fmu, harmonics: int, omega: float, inputs: list[str], outputs: list[str]):
        self.fmu = fmu
        self.n = harmonics
        self.omega = omega
        self.period = 2.0 * np.pi / omega
        self.t = 0.0
        self._in = fmu.real_group(inputs)
        self._out = fmu.real_group(outputs)
        self.calls = 0
        self.last_input = None      # the input coefficients of the last step

    def step(self, coefficients: np.ndarray) -> np.ndarray:
        self._in.set(coefficients)
        self.last_input = np.array(coefficients, dtype=float)
        self.fmu.do_step(self.t, self.period)
        self.t += self.period
        self.calls += 1
        return self._out.get().reshape(-1, 2 * self.n + 1)


class RotorPeriodic(PeriodicFmu):
    """Rotor FMU in periodic mode. `step`, paper 3 (a)-(b): junction motion coefficients
    (6, 2N+1) in, hub-load coefficients (6, 2N+1) out."""

    def __init__(self, fmu: Fmu, harmonics: int, blades: int, omega: float):
        super().__init__(fmu, harmonics, omega, contract.junction_slot_names(harmonics),
                         contract.hub_slot_names(harmonics))
        self.blades = blades
        # blade quantities offered by this FMU (blade 1 decides)
        self.blade_quantities = sorted({m.group(2) for name in fmu.variables
                                        if (m := contract.BLADE_PERIODIC_RE.match(name))
                                        and int(m.group(1)) == 1})
        bases = [contract.blade_periodic(k, q) for k in range(1, blades + 1)
                 for q in self.blade_quantities]
        self._blade_present = [all(nm in fmu.variables for nm in contract.slot_names(b, harmonics))
                               for b in bases]
        names = [nm for b, ok in zip(bases, self._blade_present) if ok
                 for nm in contract.slot_names(b, harmonics)]
        self._blade = fmu.real_group(names) if names else None
        self.scalars = [s for s in contract.ROTOR_SCALARS if fmu.has(s)]
        self._scalars = fmu.real_group(self.scalars) if self.scalars else None

    def set_controls(self, controls: dict[str, float]) -> None:
        """Set the rotor's tunable trim controls (flight.theta0, ...); the FMU uses them
        from the next doStep on (docs/trim.md)."""
        self.fmu.set_parameters(controls, only_existing=False)

    def probe(self, coefficients: np.ndarray, controls: dict[str, float]):
        """The periodic answer for other controls at the same junction motion, rolled back:
        (hub coefficients, blade outputs, scalars); the FMU's state afterwards is the one
        before the call (fmi2Get/SetFMUstate)."""
        state = self.fmu.get_state()
        try:
            self.set_controls(controls)
            self._in.set(coefficients)
            self.fmu.do_step(self.t, self.period)
            self.calls += 1
            out = (self._out.get().reshape(-1, 2 * self.n + 1), self.blade_outputs(),
                   self.scalar_outputs(), self.newton_status())
            self.fmu.set_state(state)
        finally:
            self.fmu.free_state(state)
        return out

    def jacobian(self, index: np.ndarray) -> np.ndarray | None:
        """d(hub-load coefficients)/d(junction coefficients) on the flat coefficient indices
        `index` of the (6, 2N+1) layout, at the last step's solution, from the FMU's
        fmi2GetDirectionalDerivative (one call per column); None when the FMU does not
        provide directional derivatives."""
        if not self.fmu.provides_directional_derivative:
            return None
        known = [self.fmu.variables[nm].valueReference for nm in self._in.names]
        unknown = [self.fmu.variables[self._out.names[i]].valueReference for i in index]
        cols = [known[i] for i in index]
        J = np.empty((len(index), len(index)))
        for j, vr in enumerate(cols):
            J[:, j] = self.fmu.directional_derivative(unknown, [vr], [1.0])
        return J

    def newton_status(self) -> dict:
        """The rotor's own periodic solve: Newton iterations, residual, converged (if offered)."""
        out = {}
        for name, key in (("periodic.newton_iterations", "newton_iterations"),
                          ("periodic.residual", "residual"), ("periodic.converged", "converged")):
            if self.fmu.has(name):
                out[key] = self.fmu.get(name)
        return out

    def blade_outputs(self) -> dict[str, np.ndarray]:
        """{q: (blades, 2N+1) coefficients} of every blade quantity the FMU offers."""
        if self._blade is None:
            return {}
        flat = self._blade.get()
        m = 2 * self.n + 1
        out = {q: np.zeros((self.blades, m)) for q in self.blade_quantities}
        nq = len(self.blade_quantities)
        i = 0
        for j, present in enumerate(self._blade_present):
            if present:
                out[self.blade_quantities[j % nq]][j // nq] = flat[i:i + m]
                i += m
        return out

    def scalar_outputs(self) -> dict[str, float]:
        if self._scalars is None:
            return {}
        return dict(zip(self.scalars, map(float, self._scalars.get())))


class FuselagePeriodic(PeriodicFmu):
    """Fuselage FMU in periodic mode. `step`, paper 3 (c): hub-load coefficients (6, 2N+1)
    in, the periodic junction displacement (6, 2N+1) out."""

    def __init__(self, fmu: Fmu, harmonics: int, omega: float):
        super().__init__(fmu, harmonics, omega, contract.hub_slot_names(harmonics),
                         contract.junction_slot_names(harmonics))
        # optional station accelerations (contract: all of a station's variables or none;
        # third-party FMUs may have none)
        names = sorted({m.group(1) for v in fmu.variables if (m := contract.STATION_RE.match(v))})
        self.stations = [st for st in names
                         if all(nm in fmu.variables for a in contract.STATION_PERIODIC
                                for nm in contract.slot_names(contract.station_periodic(st, a), harmonics))]
        slots = [nm for st in self.stations for a in contract.STATION_PERIODIC
                 for nm in contract.slot_names(contract.station_periodic(st, a), harmonics)]
        self._stations = fmu.real_group(slots) if slots else None

    def station_outputs(self) -> dict[str, np.ndarray]:
        """{station: (3, 2N+1) coefficients of ax, ay, az [m/s^2]} of the last step, R0."""
        if self._stations is None:
            return {}
        flat = self._stations.get().reshape(len(self.stations), 3, 2 * self.n + 1)
        return {st: flat[i] for i, st in enumerate(self.stations)}
