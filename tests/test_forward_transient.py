"""The forward-flight transient coupling (docs/interface-inertia.md, "Forward flight"): the
rotor's inertia at its CURRENT blade state (hub.inertia_model = "current") exchanged every
step to the fuselage's junction-mass inputs (junction.mass_input.*, junction.mass_from_input).

Checked against things that are not the code's own output: the rigid flapping blade's hub
inertia in closed form (mass-weighted outer products over the blades, minus what the free
flap hinge takes up), and the periodic partition iteration (harmonic balance, no time march)
of the same scenario (slow). The fuselage side (the rank-6 update against a dense solve) is
tests/fuselage/test_junction_mass_input.py.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import helicosim
from helicosim import interface_inertia
from helicosim.build import build_fuselage
from helicosim.fmu import Fmu
from helicosim.scenario import load_scenario, rotor_parameters
from helicosim.transient_coupling import march
from helicosim_fmi import contract

REPO = Path(__file__).resolve().parents[1]
SCENARIO = REPO / "scenarios" / "forward-shaft-only.toml"
RIGID = ["rotor.blade.model=rigid", "rotor.root.locked=lag,pitch", "rotor.root.flap_stiffness=0"]
RIGID_TOML = ['rotor.blade.model="rigid"', 'rotor.root.locked=["lag","pitch"]', "rotor.root.flap_stiffness=0"]


def rigid_model():
    from helicosim_rotor.parameters import validate
    from helicosim_rotor.rotor import RotorModel
    s = load_scenario(SCENARIO, RIGID, purpose="run")
    return RotorModel(validate({k: v for k, v in rotor_parameters(s).items() if v is not None}))


def closed_form_inertia(beta, psi, e, L, mass_per_length):
    """Hub inertia (R0, 6x6) of rigid blades hinged in flap at offset e, uniform mass over
    the length L from the hinge, flapped by beta_k at azimuth psi_k (x aft at psi = 0, y to
    the advancing side, z up; lag and pitch locked). A point at s from the hinge sits at
    p = (e + s cos b) e_r + s sin b e_z, so a hub acceleration [a; alpha] accelerates it by
    a + alpha x p + t b'' with t = dp/db = s (-sin b e_r + cos b e_z); the free hinge makes
    int t . (a + alpha x p + t b'') dm = 0, and the blade's reaction on the hub is
    -[M_rr(b) - g g^T / I_h] [a; alpha] with g = [int t dm; int p x t dm], I_h = int s^2 dm.
    The integrals by a 6-point Gauss rule (exact: polynomials of degree <= 2 in s)."""
    x, w = np.polynomial.legendre.leggauss(6)
    s = 0.5 * L * (x + 1.0)
    w = 0.5 * L * w * mass_per_length
    out = np.zeros((6, 6))
    for b, ps in zip(beta, psi):
        er, ez = np.array([np.cos(ps), np.sin(ps), 0.0]), np.array([0.0, 0.0, 1.0])
        P = (e + s[:, None] * np.cos(b)) * er + s[:, None] * np.sin(b) * ez
        T = s[:, None] * (-np.sin(b) * er + np.cos(b) * ez)
        S = w @ P
        J = sum(wi * (pi @ pi * np.eye(3) - np.outer(pi, pi)) for wi, pi in zip(w, P))
        Sx = np.array([[0.0, -S[2], S[1]], [S[2], 0.0, -S[0]], [-S[1], S[0], 0.0]])
        g = np.concatenate([w @ T, w @ np.cross(P, T)])
        out += np.block([[w.sum() * np.eye(3), -Sx], [Sx, J]]) - np.outer(g, g) / (w @ s**2)
    return out


def test_current_inertia_matches_the_closed_form_at_a_flapped_state():
    """At the forward march's state after 5 steps (beta = -0.02, 0.19, 0.02 rad: 1/rev
    flapping, roll-yaw products ~ 50 kg m^2 against 0 at q = 0) the rotor's M(q) equals the
    closed form to 1e-12 of its largest entry: both are exact (the equations are linear in
    the accelerations), so only rounding separates them (measured 6e-14)."""
    from helicosim_rotor.hub_inertia import current_inertia
    from helicosim_rotor.kinematics import HubMotion
    m = rigid_model()
    b = m.blade
    m.start_transient(0.0)
    h = 2 * np.pi / m.omega / 64
    for k in range(5):
        m.step_transient(k * h, h, HubMotion.still())
    M = current_inertia(m, HubMotion.still())
    beta = m.transient["q"][:, 0]
    psi = m.omega * m.transient["t"] + 2 * np.pi * np.arange(m.nb) / m.nb
    ref = closed_form_inertia(beta, psi, b.e, b.R - b.e, b.m)
    assert np.ptp(beta) > 0.1                                  # really flapped, differently per blade
    assert abs(ref[3, 5]) > 10.0                               # the roll-yaw product is there
    assert np.max(np.abs(M - ref)) <= 1e-12 * np.max(np.abs(ref))
    # at q = 0 it is the undeformed instantaneous inertia (hub.inertia_model = "instantaneous")
    from helicosim_rotor.hub_inertia import effective_inertia
    m.transient["q"][:] = 0.0
    m.transient["qd"][:] = 0.0
    assert np.max(np.abs(current_inertia(m, HubMotion.still()) - effective_inertia(m, None))) <= 1e-12 * 1100


def _rotor(rotor_fmu, removed, spr=32):
    s = load_scenario(SCENARIO, RIGID, purpose="run")
    r = Fmu(rotor_fmu, role="rotor")
    r.set_parameters({"mode": "transient", **rotor_parameters(s), "solver.steps_per_rev": spr,
                      contract.ROTOR_INERTIA_MODEL: "current", contract.ROTOR_INERTIA_REMOVED: removed})
    r.initialize(0.0)
    return r, 2 * np.pi / s["rotor.omega"] / spr


def test_the_fmu_removes_the_inertia_it_outputs(rotor_fmu):
    """Two rotor FMUs, one with hub.inertia_removed: for the same junction acceleration input
    their hub loads differ by exactly rotor.inertia.* (this step's) times the acceleration,
    to 1e-9 of the loads (rounding); the matrix changes from step to step."""
    r1, h = _rotor(rotor_fmu, True)
    r0, _ = _rotor(rotor_fmu, False)
    acc = np.array([0.3, -0.2, 0.5, 0.04, -0.03, 0.02])
    names = [f"junction.acc.{c}" for c in contract.JUNCTION]
    hub = [f"hub.{L}" for L in contract.HUB_LOADS]
    seen = []
    with r1, r0:
        for r in (r1, r0):
            r.real_group(names).set(acc)
        for k in range(6):
            r1.do_step(k * h, h)
            r0.do_step(k * h, h)
            M = contract.inertia_matrix(r1.real_group(contract.rotor_inertia_names()).get())
            d = np.asarray(r1.real_group(hub).get()) - np.asarray(r0.real_group(hub).get())
            assert np.max(np.abs(d - M @ acc)) <= 1e-9 * 3e4
            seen.append(M)
    assert np.max(np.abs(seen[-1] - seen[0])) > 1.0           # it follows the blades


def _coupled(fmu_dir, rotor_fmu, placement, spr, rho=0.3):
    """(rotor, fuselage, M, h) as `cosim run` sets them up (the rotor sub-steps at the
    scenario's solver.steps_per_rev = 36)."""
    s = load_scenario(SCENARIO, RIGID, purpose="run")
    fus_path = build_fuselage(Path(s["fuselage.airframe"]), fmu_dir)
    r = Fmu(rotor_fmu, role="rotor")
    r.set_parameters({"mode": "transient", **rotor_parameters(s),
                      **interface_inertia.rotor_parameters(placement)})
    r.initialize(0.0)
    M = interface_inertia.rotor_inertia(r)
    f = Fmu(fus_path, role="fuselage")
    f.set_parameters({"mode": "transient", "omega": s["rotor.omega"], "harmonics": 8,
                      **interface_inertia.fuselage_parameters(M), "transient.rho_inf": rho,
                      **({contract.FUSELAGE_MASS_FROM_INPUT: True} if placement == interface_inertia.CURRENT else {})})
    f.initialize(0.0)
    return r, f, M, 2 * np.pi / s["rotor.omega"] / spr


def test_forward_march_diverged_with_the_constant_inertia_and_is_bounded_with_the_current_one(fmu_dir, rotor_fmu):
    """Forward flight, rigid blades, shaft-only, Gauss-Seidel at 16 steps/rev: with the
    start state's instantaneous inertia as the constant junction mass the march fails within
    30 steps (as before); with the current inertia exchanged every step it completes 4
    revolutions with its in-plane hub loads below 2x the periodic answer's peak (about 19 kN),
    and decaying: the 4th revolution's peak below the 2nd's (measured 14.2 against 18.8 kN)."""
    spr = 16
    r, f, M, h = _coupled(fmu_dir, rotor_fmu, "fuselage-instantaneous", spr)
    with r, f:
        res = march(r, f, h, 30, order="gauss-seidel", inertia=M)
    assert res.diverged and res.completed < 30
    r, f, M, h = _coupled(fmu_dir, rotor_fmu, interface_inertia.CURRENT, spr)
    with r, f:
        res = march(r, f, h, 4 * spr, order="gauss-seidel", mass_exchange=True)
    assert not res.diverged and res.completed == 4 * spr
    inplane = np.max(np.abs(res.hub[1:, :2]), axis=1)
    assert np.max(inplane) < 4e4
    assert np.max(inplane[-spr:]) < np.max(inplane[spr:2 * spr])
    Ms = res.extra["inertia"]
    assert np.all(np.isfinite(Ms)) and np.ptp(Ms[:, 3, 5]) > 20.0   # the roll-yaw product moved


def _forward_run(tmp_path, fmu_dir, rotor_fmu, spr, revs, rho):
    sets = RIGID_TOML + ['coupling.mode="transient"', 'coupling.interface_inertia="fuselage-current"',
                         f"transient.rho_inf={rho}", f"transient.revolutions={revs}",
                         f"transient.steps_per_rev={spr}", 'transient.order="gauss-seidel"',
                         "transient.compare_periodic=true"]
    return helicosim.run(SCENARIO, overrides=sets, mcap=tmp_path / f"fwd{spr}.mcap", fmu_dir=fmu_dir,
                         rotor_fmu=rotor_fmu)


@pytest.mark.slow
def test_forward_march_settles_near_the_periodic_answer(tmp_path, fmu_dir, rotor_fmu):
    """Gauss-Seidel, 40 revolutions, at 16 steps/rev (fuselage rho_inf 0.3) and 32 (rho_inf 0,
    the stable window of docs/interface-inertia.md), against the periodic partition iteration
    of the same scenario (harmonic balance, no time march). Tolerances, each from the
    measurement at 32 steps/rev and why it is that loose: the explicit coupling and the
    rotor's zero-order hold of the junction motion are O(h) where the junction moves, and the
    junction moves a lot here (15 mm and 0.02 rad at 3/rev on the shaft, near-resonant
    in-plane hub response): a hold of h/2 is a phase error of 3 Omega h / 2 = 0.29 rad at the
    3/rev at 32 steps/rev. Measured (max coefficient difference over the force or moment
    scale, summary transient.periodic.hub_loads_difference): Fz 0.030, Mx 0.16, My 0.091,
    Mz 0.084, Fx 0.34, Fy 0.40; mean Fz 0.33 %. Asserted: mean Fz to 1.5 %, Fz to 0.06, the
    moments to 0.3, the in-plane forces to 0.6, and that halving the step shrinks the in-plane
    difference (16 steps/rev: Fx 0.52, Fy 0.58), the O(h) convergence. The 3-pass
    (near-implicit) marches give the same differences at the same step (16: 0.53, 32: 0.20),
    so they are the time discretization's, not the coupling's."""
    coarse = _forward_run(tmp_path, fmu_dir, rotor_fmu, 16, 40, 0.3)
    fine = _forward_run(tmp_path, fmu_dir, rotor_fmu, 32, 40, 0.0)
    for r in (coarse, fine):
        assert r.converged, r.message            # completed, not diverged
    d16 = coarse.summary["transient"]["periodic"]["hub_loads_difference"]
    per = fine.summary["transient"]["periodic"]
    d32 = per["hub_loads_difference"]
    assert fine.hub_loads[2, 0] == pytest.approx(per["Fz_mean"], rel=0.015)
    assert d32["Fz"] <= 0.06
    assert max(d32["Mx"], d32["My"], d32["Mz"]) <= 0.3
    assert max(d32["Fx"], d32["Fy"]) <= 0.6
    assert d32["Fx"] < d16["Fx"] and d32["Fy"] < d16["Fy"]
