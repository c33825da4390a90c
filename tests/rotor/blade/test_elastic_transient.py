"""Time marching of the elastic blade (the FMU's transient mode).

- The Newton matrix from the blade's exact linearization (`ElasticBlade.jacobians`) gives
  the same steps as the per-DOF complex step of the residual (to round-off; the converged
  step does not depend on the Newton matrix, so 1e-8 of the loads is a loose bound).
- The march starts from the quasi-static equilibrium, so it stays finite from the first
  step (an undeformed blade at full speed is an impulsive centrifugal load).
"""
import numpy as np

from helicosim_rotor.kinematics import HubMotion
from helicosim_rotor.parameters import defaults
from helicosim_rotor.rotor import RotorModel

AS350 = {"rotor.blade.model": "elastic", "rotor.root.hinge_offset": 0.2, "rotor.root.attachment_offset": 0.665,
         "rotor.root.locked": "", "rotor.root.flap_stiffness": 2e4, "rotor.root.lag_stiffness": 2.6e5,
         "rotor.root.lag_damping": 2500.0, "rotor.root.pitch_stiffness": 1.5e4,
         "rotor.blade.mass_per_length": 7.24, "rotor.blade.EI_flap": 2.5e4, "rotor.blade.EI_lag": 4e5,
         "rotor.blade.GJ": 2.5e4, "rotor.blade.EA": 1e8, "rotor.blade.km1": 0.01, "rotor.blade.km2": 0.08,
         "rotor.blade.elements": 3, "flight.theta0": 0.15, "flight.theta0_station": 0.75}


def march(use_jacobians, steps=3):
    p = defaults()
    p.update(AS350)
    m = RotorModel(p)
    if not use_jacobians:
        cls = m.blade.__class__
        m.blade.__class__ = type("WithoutJacobians", (cls,), {
            "jacobians": property(lambda self: (_ for _ in ()).throw(AttributeError("hidden")))})
        assert not hasattr(m.blade, "jacobians")
    hub, h = HubMotion.still(), 2 * np.pi / (40.42 * 64)
    for k in range(steps):
        m.step_transient(k * h, h, hub)
    return m.transient_outputs(hub)


def test_exact_newton_matrix_gives_the_complex_step_answer():
    a, b = march(True), march(False)
    assert np.all(np.isfinite(a["loads"])) and a["thrust"] > 1e4
    assert np.max(np.abs(a["loads"] - b["loads"])) < 1e-8 * a["thrust"]
