"""Modal reduction (rotor.blade.modes) against the full elastic blade, same periodic solver."""
import numpy as np
import pytest

from helicosim_rotor.fmi import fourier
from helicosim_rotor.rotor import RotorModel
from test_elastic_blade import BASE, STIFF

P = dict(dict(BASE, **STIFF), **{"rotor.blade.EI_flap": 3e4, "rotor.blade.EI_lag": 4e5, "rotor.blade.GJ": 3e4,
                                 "rotor.blade.EA": 1e8, "rotor.blade.km2": 0.08, "rotor.blade.km1": 0.01,
                                 "rotor.root.locked": "", "rotor.root.lag_stiffness": 2e5,
                                 "rotor.root.lag_damping": 500.0, "rotor.root.pitch_stiffness": 2e4})
KEYS = ("flap", "lag", "pitch", "tip_flap", "tip_lag")


def rel_err(red, full):
    out = []
    for k in KEYS:
        a, b = fourier.split(red.blade_quantity(k)[0]), fourier.split(full.blade_quantity(k)[0])
        d = max(abs(a[0] - b[0]), np.max(np.abs(a[1] - b[1])), np.max(np.abs(a[2] - b[2])))
        s = max(abs(b[0]), np.max(np.abs(b[1])), np.max(np.abs(b[2])))
        out.append(d / s)
    return max(out)


def test_all_modes_reproduce_the_full_model():
    """With every non-axial mode kept the modal basis spans the full DOF space, so the periodic
    solution must equal the full model's to the Newton tolerance (1e-8 relative here)."""
    p = dict(P, **{"rotor.blade.elements": 2, "solver.steps_per_rev": 8, "solver.harmonics": 3,
                   "rotor.blade.aero_points": 2})
    full = RotorModel(p).solve_periodic()
    m = RotorModel(dict(p, **{"rotor.blade.modes": 15}))
    red = m.solve_periodic()
    assert m.blade.ndof == 21 and full.success and red.success
    assert rel_err(red, full) < 1e-8


@pytest.mark.slow
def test_truncated_modes_converge():
    """Truncation error decreases with the mode count (3 elements, forward flight mu = 0.15).
    Measured: 3 modes 1.6, 6 modes 0.23, 10 modes 0.08 (max relative harmonic error of flap,
    lag, pitch, tip deflections); on the 8-element AS350-class hover case (docs/elastic-blade.md)
    6 / 10 / 16 modes give 1.2e-2 / 8e-3 / 2.8e-3."""
    p = dict(P, **{"rotor.blade.elements": 3, "solver.steps_per_rev": 16, "solver.harmonics": 4})
    full = RotorModel(p).solve_periodic()
    errs = [rel_err(RotorModel(dict(p, **{"rotor.blade.modes": n})).solve_periodic(), full) for n in (3, 6, 10)]
    print("errors", errs)
    assert errs[0] > errs[1] > errs[2]


def test_modal_blade_has_the_full_blades_hub_inertia():
    """The rotor's rigid-body inertia M_rr about the hub (hub_inertia.py) is a property of the
    blade's mass distribution, which the modal reduction does not change: the same to
    round-off as the full blade's. The instantaneous inertia is defined for the modal blade
    too (the transient's inertia split needs it; both used to fail on a modal blade)."""
    from helicosim_rotor.hub_inertia import effective_inertia, model_inertia
    p = dict(P, **{"rotor.blade.elements": 2, "solver.steps_per_rev": 8, "solver.harmonics": 3,
                   "rotor.blade.aero_points": 2})
    full, red = RotorModel(p), RotorModel(dict(p, **{"rotor.blade.modes": 6}))
    m_full, m_red = model_inertia(full), model_inertia(red)
    assert np.abs(m_red - m_full).max() <= 1e-12 * np.abs(m_full).max()
    inst = effective_inertia(red, None)
    assert np.all(np.isfinite(inst)) and 0 < inst[0, 0] <= m_red[0, 0]
