"""Quasi-steady blade-section aerodynamics: Xiong & Yu eqs. (21)-(24).

Section frame B (not pitched): x_B along the blade span, y_B toward the leading
edge (direction of rotation), z_B normal to the blade, up. The air velocity
relative to the section's pitch axis, resolved in B, is (w_x, w_y, w_z)
(eq. 20 / Appendix F); the paper's U = -V^eta and h_dot = V^xi are then

    U_T = -w_y   (tangential speed, > 0 in normal flow)      eq. (21)
    U_P = -w_z   (perpendicular, > 0 for air going down through the section)

With the semichord b = c/2 and the pitch axis x_a aft of mid-chord (quarter chord
by default, x_a = -b/2), eq. (22) for U_T > 0 reads

    L = rho a b U_T [theta U_T - U_P + (b/2 - x_a) theta_dot] + 1/2 rho a b^2 U_T theta_dot,

eq. (23) D = rho b cd0 U_T^2 and eq. (24) is the moment about the pitch axis.
theta is the total section pitch from the B frame (control + twist + elastic),
theta_dot its rate.

Choices the paper leaves open (documented in docs/rotor.md):
- The lift acts perpendicular to the relative wind, so it tilts backward by the
  inflow angle U_P/U_T: F_y = -L_circ U_P/U_T (induced drag). This is the
  classical blade-element model (Johnson, Helicopter Theory, ch. 5).
- Reverse flow (U_T < 0): the prefactor U_T becomes |U_T| (Johnson's reverse-flow
  treatment of the linear model): the normal force ~ |U_T|(theta U_T - U_P) keeps
  the right sign and magnitude when air meets the trailing edge, the drag always
  opposes the section's motion relative to the air, and every load stays finite
  (no division by U_T survives: F_y uses sign(U_T)).
- The pitching moment of eq. (24) is taken with the damping sign of thin-airfoil
  theory (a nose-up pitch rate gives a nose-down moment about the quarter chord).
- Radial (spanwise) drag is neglected.

All functions are complex-step safe: |x| is written x*sign(Re x).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def cabs(x):
    """|x| that stays analytic under complex-step differentiation."""
    return x * np.sign(np.real(x))


def csign(x):
    return np.sign(np.real(x))


@dataclass(frozen=True)
class Airfoil:
    lift_slope: float = 5.73      # a [1/rad]
    cd0: float = 0.01             # profile drag coefficient
    pitch_axis: float = -0.25     # x_a / c: pitch axis aft of mid-chord, in chords (-0.25 = quarter chord)


def section_loads(U_T, U_P, theta, theta_dot, chord, rho, airfoil: Airfoil):
    """Section loads per unit span in B: (F_y, F_z, M_x).

    F_y > 0 toward the leading edge (forward), F_z > 0 up (B normal), M_x > 0 nose up
    about the pitch axis. Units: N/m, N/m, N m/m.
    """
    a = airfoil.lift_slope
    b = 0.5 * chord
    xa = airfoil.pitch_axis * chord
    speed = cabs(U_T)
    downwash = theta * U_T - U_P + (0.5 * b - xa) * theta_dot   # 3/4-chord normal velocity
    circ = rho * a * b * speed * downwash
    noncirc = 0.5 * rho * a * b * b * speed * theta_dot
    F_z = circ + noncirc
    F_y = -rho * a * b * csign(U_T) * downwash * U_P - rho * b * airfoil.cd0 * U_T * speed
    M_x = (-0.5 * rho * a * b * b * speed * (0.5 * b - xa) * theta_dot
           + (0.5 * b + xa) * circ)
    return F_y, F_z, M_x
