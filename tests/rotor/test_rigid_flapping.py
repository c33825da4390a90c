"""Rigid articulated blade against classical rigid flapping theory (Johnson ch. 5).

The reference is an independent harmonic-balance solution of the classical linear
flapping equation (reference_flapping.py, written without looking at the rotor code).
Set-up: e = 0, no spring, lag and pitch locked, fixed uniform inflow, cd0 = 0, no cutout,
theta0 at the axis.

What differs between the two, and why the tolerance is what it is:
- The rotor model is geometrically exact (sin beta, cos beta in the kinematics and in the
  airflow), classical theory is linear in beta: the difference is of relative order
  beta^2, i.e. absolute order beta^3. With |beta| <= 0.05 rad that is ~1e-4 of the
  amplitude, so the bound below is 4 beta_max^3 (+1e-9 rad for the Newton tolerance), and
  halving every input must shrink the difference ~8x (checked), which shows it IS the
  cubic geometric nonlinearity and not a modelling error.
- Eq. (22) has pitch-rate lift terms that classical theory omits; their sum is
  rho a b U (b - x_a) theta_dot, so placing the pitch axis at the trailing edge (x_a = b)
  makes them vanish exactly and the test can compare with cyclic pitch applied.
- Reverse flow: the rotor model uses |U_T| (Johnson's reverse-flow treatment); the
  reference is run with the same option ("abs").
"""
import dataclasses

import numpy as np
import pytest

from reference_flapping import solve_flapping

from helicosim_rotor.aero.quasi_steady import Airfoil
from helicosim_rotor.fmi import fourier
from helicosim_rotor.parameters import defaults
from helicosim_rotor.rotor import RotorModel

R, OMEGA, CHORD, A, RHO, MPL = 5.0, 40.0, 0.3, 6.0, 1.2, 8.0
GAMMA = RHO * A * CHORD * R ** 4 / (MPL * R ** 3 / 3)    # Lock number about the hinge (e = 0)


def model_flapping(mu, theta0, theta_tw, theta1c, theta1s, lam):
    p = defaults()
    p.update({"rotor.radius": R, "rotor.omega": OMEGA, "rotor.root.hinge_offset": 0.0,
              "rotor.root_cutout": 0.0, "rotor.blade.chord": CHORD, "rotor.blade.lift_slope": A,
              "rotor.blade.cd0": 0.0, "rotor.blade.mass_per_length": MPL, "rotor.blade.twist": theta_tw,
              "flight.density": RHO, "flight.theta0": theta0, "flight.theta1c": theta1c,
              "flight.theta1s": theta1s, "flight.theta0_station": 0.0, "flight.speed": mu * OMEGA * R,
              "flight.shaft_tilt": 0.0, "flight.inflow.model": "fixed", "flight.inflow.ratio": lam,
              "solver.harmonics": 4, "solver.steps_per_rev": 96, "solver.newton_tolerance": 1e-13})
    m = RotorModel(p)
    m.context = dataclasses.replace(m.context, airfoil=Airfoil(A, 0.0, pitch_axis=0.5))
    mean, cos, sin = fourier.split(m.solve_periodic().blade_quantity("flap")[0])
    return np.array([mean, cos[0], sin[0]])


def reference(mu, theta0, theta_tw, theta1c, theta1s, lam):
    ref = solve_flapping(GAMMA, mu, 1.0, theta0, theta_tw, theta1c, theta1s, lam,
                         reverse_flow="abs", n_harm=32)
    return np.array([ref["beta0"], ref["beta1c"], ref["beta1s"]])


CASES = [  # mu, theta0, theta_tw, theta1c, theta1s, lambda
    (0.0, 0.06, -0.04, 0.02, -0.03, 0.03),
    (0.1, 0.06, -0.04, 0.01, -0.02, 0.03),
    (0.2, 0.06, -0.04, -0.01, -0.02, 0.02),
    (0.3, 0.05, -0.04, 0.0, -0.03, 0.02),
]


@pytest.mark.parametrize("case", CASES)
def test_flapping_matches_classical_theory(case):
    got, ref = model_flapping(*case), reference(*case)
    beta_max = np.max(np.abs(ref))
    assert 0.005 < beta_max < 0.06
    assert np.max(np.abs(got - ref)) < 4 * beta_max ** 3 + 1e-9, (got, ref)


def test_difference_is_the_cubic_geometric_nonlinearity():
    case = CASES[3]
    half = (case[0],) + tuple(0.5 * v for v in case[1:])
    d_full = np.max(np.abs(model_flapping(*case) - reference(*case)))
    d_half = np.max(np.abs(model_flapping(*half) - reference(*half)))
    assert 6.0 < d_full / d_half < 10.0, (d_full, d_half)
