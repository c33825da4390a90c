"""Reverse-flow quadrature of the elastic blade (blade/elastic.py ElasticBlade.aero_rule): at each
azimuth the element containing the reverse-flow boundary r = -mu R sin psi (the kink of
|U_T| U_T) is split there, n // 2 Gauss points on each side, as the rigid blade does.

Reference: the same periodic solve (elastic blade of scenarios/paper-forward.toml, rigid hub,
4 elements, 24 steps a rev, attachment and root cutout at 0.2 m so that the reverse-flow
region reaches into the aerodynamic span at mu = 0.1: r up to 0.53 m) with a much finer
unsplit rule, 160 points per element. That reference is itself converged to about 1e-4 and
2e-4 of the 3/rev vertical hub force at mu = 0.1 and 0.25 (against 320 points: 1.2e-4, 2.3e-4).
Measured (15 Dec 2026) with the shipped 6 points per element, against 320 unsplit points:
split 3.4e-4 and 1.8e-4, unsplit 1.2e-2 and 2.0e-2. Required: the split within 1.5e-3 of the
reference (its own error, 2e-4, plus the split's residual, the kink taken on the undeformed
blade: ~3e-4, with margin) and at least 10 times closer than the unsplit rule."""
from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from helicosim.scenario import load_scenario
from helicosim_rotor.blade.elastic import ElasticBlade
from helicosim_rotor.parameters import KEYS
from helicosim_rotor.rotor import RotorModel

ROOT = Path(__file__).resolve().parents[3]


def fz_3rev(mu: float, n_aero: int, split: bool) -> float:
    speed = mu * 40.42 * 5.345 / np.cos(0.169)            # paper-forward.toml: omega, radius, shaft tilt
    sc = load_scenario(ROOT / "scenarios" / "paper-forward.toml",
                       ["configuration=rigid-hub", f"flight.speed={speed}", "rotor.root.attachment_offset=0.2",
                        "rotor.root_cutout=0.2", "rotor.blade.elements=4", "solver.steps_per_rev=24"])
    m = RotorModel({k.path: sc[k.path] for k in KEYS})
    b = m.blade
    blade = ElasticBlade(b.st, chord=b.default_chord, root_cutout=b.root_cutout, aero_points=n_aero)
    blade.omega_hint = b.omega_hint
    blade.split_reverse_flow = split
    m.blade = blade
    sol = m.solve_periodic()
    assert sol.success, sol.message
    assert abs(m.inflow.mu - mu) < 1e-12
    c = sol.hub_load("Fz")
    return float(np.hypot(c[3], c[3 + m.N]))


def test_split_points_straddle_no_kink():
    """The rule's points: in each element containing the boundary, n // 2 inboard of it and the
    rest outboard, the weights summing to the element's aerodynamic length; elsewhere, and in
    hover, the fixed rule."""
    sc = load_scenario(ROOT / "scenarios" / "paper-forward.toml",
                       ["configuration=rigid-hub", "rotor.root.attachment_offset=0.2", "rotor.root_cutout=0.2"])
    m = RotorModel({k.path: sc[k.path] for k in KEYS})
    blade = m.blade
    psi = np.linspace(0, 2 * np.pi, 48, endpoint=False)
    x, w, Nk, theta, chord = blade.aero_rule(SimpleNamespace(rotor=m.context, psi=psi))
    fx, fw = blade.xa_pts, blade.wa
    assert x.shape == (48,) + fx.shape and Nk.shape == (48,) + blade.Nk_a.shape
    np.testing.assert_allclose(np.sum(w, -1), np.broadcast_to(np.sum(fw, -1), (48, fx.shape[0])), rtol=1e-13)
    kink = -m.inflow.mu * m.context.radius * np.sin(psi) - blade.st.attach
    a, n = blade._aero_start, x.shape[-1]
    splits = 0
    for j in range(48):
        for e in range(blade.st.n_el):
            if a[e] < kink[j] < blade.st.nodes[e + 1]:
                splits += 1
                np.testing.assert_array_equal(x[j, e] < kink[j], np.arange(n) < n // 2)
            else:
                np.testing.assert_array_equal(x[j, e], fx[e])
    assert splits > 10
    hover = SimpleNamespace(rotor=SimpleNamespace(inflow=SimpleNamespace(mu=0.0)), psi=psi)
    assert blade.aero_rule(hover)[0] is blade.xa_pts


@pytest.mark.parametrize("mu", [0.1, 0.25])
def test_split_rule_is_closer_to_the_converged_quadrature(mu):
    ref = fz_3rev(mu, 160, split=False)
    split = abs(fz_3rev(mu, 6, split=True) / ref - 1)
    single = abs(fz_3rev(mu, 6, split=False) / ref - 1)
    assert split < 1.5e-3
    assert split < 0.1 * single
