"""The interface between a blade structural model and the rotor solvers.

A blade model supplies the generalized forces of eq. (30),
    Q^T(q'', q', q) + Q^E(q) + Q^I(q', q, t) + Q^A(q', q, t) + Q^C = 0,
for ONE blade, evaluated at many instants and blades at once: every array has a
leading "sample" shape S (for example (N_b, n_t) in the periodic solver or (N_b,)
in time marching) and q, q', q'' have shape S + (ndof,). Time derivatives are
with respect to time t (not azimuth).

The solvers (periodic.py, transient.py) only need `residual`; Jacobians are taken
by complex-step differentiation unless the model provides `jacobians`, so every
function on the residual path must accept complex q, q', q'' and lambda_0.

Sign of the residual: R = inertial + elastic + spring/damper - external, i.e. the
left side of eq. (30) with Q^A and Q^I moved to the left.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from ..aero.quasi_steady import Airfoil
from ..inflow import InflowModel
from ..kinematics import FrameKinematics


@dataclass(frozen=True)
class Controls:
    """theta = theta0 + theta_tw (r/R - theta0_station) + theta1c cos psi + theta1s sin psi."""
    theta0: float = 0.0
    theta1c: float = 0.0
    theta1s: float = 0.0
    twist: float = 0.0              # theta_tw [rad per unit r/R]
    theta0_station: float = 0.0     # r/R at which theta0 applies

    def root_pitch(self, psi):
        """Control pitch without the twist term theta_tw r/R (i.e. at r = 0)."""
        return (self.theta0 - self.twist * self.theta0_station
                + self.theta1c * np.cos(psi) + self.theta1s * np.sin(psi))

    def root_pitch_rate(self, psi, omega):
        return omega * (-self.theta1c * np.sin(psi) + self.theta1s * np.cos(psi))


@dataclass(frozen=True)
class RotorContext:
    """Rotor-level data shared by all blades and instants."""
    blades: int
    radius: float            # R [m]
    omega: float             # Omega [rad/s]
    density: float           # air density [kg/m^3]
    root_cutout: float       # aerodynamic root cutout, m from the shaft axis
    controls: Controls
    airfoil: Airfoil
    inflow: InflowModel
    air_velocity_R0: np.ndarray = field(default_factory=lambda: np.zeros(3))  # free stream relative to the hub, R0 [m/s]

    @property
    def tip_speed(self) -> float:
        return self.omega * self.radius

    @property
    def thrust_scale(self) -> float:
        """rho pi R^2 (Omega R)^2: C_T = T / thrust_scale."""
        return self.density * np.pi * self.radius ** 2 * self.tip_speed ** 2


@dataclass
class BladeEnvironment:
    """What one blade sees at each sample: azimuth, frame motion, air, inflow."""
    psi: np.ndarray                 # blade azimuth psi_k, shape S
    frame: FrameKinematics          # R1 kinematics, arrays S + (3,) / S + (3, 3)
    air: np.ndarray                 # free-stream air velocity relative to the ground, R1 components, S + (3,)
    lambda0: complex                # inflow unknown (mean induced inflow ratio)
    rotor: RotorContext


@dataclass
class BladeLoads:
    """Loads the blade applies to the hub, R1 components, about the hub centre."""
    force: np.ndarray               # S + (3,) [N]
    moment: np.ndarray              # S + (3,) [N m]


class BladeModel(Protocol):
    ndof: int
    dof_names: tuple[str, ...]
    observable_names: tuple[str, ...]

    def residual(self, q, qd, qdd, env: BladeEnvironment):
        """(R, thrust): R of shape S + (ndof,); thrust = aerodynamic force along z1 [N], shape S."""

    def loads(self, q, qd, qdd, env: BladeEnvironment) -> BladeLoads:
        ...

    def observables(self, q, qd, qdd, env: BladeEnvironment) -> dict[str, np.ndarray]:
        """Named outputs of shape S (flap angle etc.), real."""

    def initial_guess(self, env: BladeEnvironment) -> np.ndarray:
        """A starting q of shape S + (ndof,) for Newton."""
