"""The periodic exchange of the junction contract (README.md ("FMU variables")), seen from the master.

`RotorPeriodic` and `FuselagePeriodic` wrap one `Fmu` each and expose exactly the
calls the partition iteration needs (paper section 3 (b) and (c)):

- rotor:    junction displacement coefficients (6, 2N+1) -> hub-load coefficients (6, 2N+1)
- fuselage: hub-load coefficients (6, 2N+1) -> junction displacement coefficients (6, 2N+1)

Both run in mode "periodic": each doStep(t, T) returns the steady periodic response to the
current periodic inputs, T = 2 pi / Omega. The master knows nothing else of the models.
"""

from __future__ import annotations

import re

import numpy as np

from .fmu import Fmu
from .fourier import coefficient_names

JUNCTION = ("x", "y", "z", "rx", "ry", "rz")  # m, m, m, rad, rad, rad (R0)
HUB_LOADS = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")  # N, N, N, N m, N m, N m (R0, on the fuselage)
MAX_BLADES = 8
H_MAX = 16

ROTOR_SCALARS = ("rotor.thrust", "rotor.inflow_induced", "rotor.inflow_ratio", "rotor.mu")
_BLADE_RE = re.compile(r"^blade(\d+)\.periodic\.([A-Za-z0-9_]+)\.mean$")


def junction_names(n: int) -> list[str]:
    return [name for c in JUNCTION for name in coefficient_names(f"junction.periodic.{c}", n)]


def hub_names(n: int) -> list[str]:
    return [name for c in HUB_LOADS for name in coefficient_names(f"hub.periodic.{c}", n)]


class RotorPeriodic:
    """Rotor FMU in periodic mode."""

    def __init__(self, fmu: Fmu, harmonics: int, blades: int, omega: float):
        self.fmu = fmu
        self.n = harmonics
        self.blades = blades
        self.omega = omega
        self.period = 2.0 * np.pi / omega
        self.t = 0.0
        self._junction = fmu.real_group(junction_names(harmonics))
        self._hub = fmu.real_group(hub_names(harmonics))
        # blade quantities offered by this FMU (issue 2: flap; later: lag, pitch, tip_flap...)
        self.blade_quantities = sorted({m.group(2) for name in fmu.variables
                                        if (m := _BLADE_RE.match(name)) and int(m.group(1)) == 1})
        names = [nm for k in range(1, blades + 1) for q in self.blade_quantities
                 for nm in coefficient_names(f"blade{k}.periodic.{q}", harmonics)]
        self._blade = fmu.real_group([nm for nm in names if nm in fmu.variables]) if names else None
        self._blade_present = [
            all(nm in fmu.variables for nm in coefficient_names(f"blade{k}.periodic.{q}", harmonics))
            for k in range(1, blades + 1) for q in self.blade_quantities]
        self.scalars = [s for s in ROTOR_SCALARS if fmu.has(s)]
        self._scalars = fmu.real_group(self.scalars) if self.scalars else None
        self.calls = 0

    def step(self, junction: np.ndarray) -> np.ndarray:
        """Paper 3 (a)-(b): one period of hub motion in, one period of hub loads out."""
        self._junction.set(junction)
        self.fmu.do_step(self.t, self.period)
        self.t += self.period
        self.calls += 1
        return self._hub.get().reshape(len(HUB_LOADS), 2 * self.n + 1)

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
        i = 0
        j = 0
        for k in range(self.blades):
            for q in self.blade_quantities:
                if self._blade_present[j]:
                    out[q][k] = flat[i:i + m]
                    i += m
                j += 1
        return out

    def scalar_outputs(self) -> dict[str, float]:
        if self._scalars is None:
            return {}
        return dict(zip(self.scalars, map(float, self._scalars.get())))


class FuselagePeriodic:
    """Fuselage FMU in periodic mode."""

    def __init__(self, fmu: Fmu, harmonics: int, omega: float):
        self.fmu = fmu
        self.n = harmonics
        self.period = 2.0 * np.pi / omega
        self.t = 0.0
        self._hub = fmu.real_group(hub_names(harmonics))
        self._junction = fmu.real_group(junction_names(harmonics))
        self.calls = 0

    def step(self, hub_loads: np.ndarray) -> np.ndarray:
        """Paper 3 (c): periodic fuselage response to one period of hub loads."""
        self._hub.set(hub_loads)
        self.fmu.do_step(self.t, self.period)
        self.t += self.period
        self.calls += 1
        return self._junction.get().reshape(len(JUNCTION), 2 * self.n + 1)
