"""Reverse-flow quadrature of the rigid blade (blade/rigid.py RigidBlade.aero_points): the
aerodynamic span is split at the reverse-flow boundary r = -mu R sin psi (the kink of
|U_T| U_T), so the 24-point rule integrates two smooth pieces.

Reference: the same periodic solve with a 1024-point single Gauss rule (no split), whose
error from the kink is ~1e-7 of the 3/rev vertical hub force, and a 256-point split rule.
Forward flight mu = 0.25, root cutout 0.2 m so the reverse-flow region reaches into the
aerodynamic span (r up to 1.34 m). Measured: split 24 points within 1e-9 of split 256
points and 1e-7 of the single 1024-point rule; the single 24-point rule is off by 2e-4."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from helicosim.scenario import load_scenario
from helicosim_rotor.blade.rigid import RigidBlade
from helicosim_rotor.parameters import KEYS
from helicosim_rotor.rotor import RotorModel

ROOT = Path(__file__).resolve().parents[2]


def fz_3rev(n_aero: int, split: bool = True) -> float:
    sc = load_scenario(ROOT / "scenarios" / "forward-rigid.toml",
                       ["configuration=rigid-hub", "flight.speed=54.0", "rotor.root_cutout=0.2"])
    m = RotorModel({k.path: sc[k.path] for k in KEYS})
    b = m.blade
    if n_aero != b.n_aero:
        m.blade = b = RigidBlade(radius=b.R, hinge_offset=b.e, mass_per_length=b.m, chord=b.chord,
                                 flap_stiffness=b.k_beta, flap_damping=b.c_beta, flap_locked=b.locked,
                                 n_aero=n_aero, root_cutout=sc["rotor.root_cutout"])
    if not split:
        b.aero_points = lambda env, beta=None: (b.s_a, b.w_a)
    sol = m.solve_periodic()
    assert sol.success
    c = sol.hub_load("Fz")
    return float(np.hypot(c[3], c[3 + m.N]))


def test_split_rule_converges_where_one_rule_across_the_kink_does_not():
    split24, split256 = fz_3rev(24), fz_3rev(256)
    single24, single1024 = fz_3rev(24, split=False), fz_3rev(1024, split=False)
    assert abs(split24 / split256 - 1) < 1e-8
    assert abs(split24 / single1024 - 1) < 5e-7
    assert abs(single24 / split256 - 1) > 50 * abs(split24 / split256 - 1)
