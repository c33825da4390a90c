"""The rotor's rigid-body inertia on the structure side (docs/interface-inertia.md).

- M_rr (helicosim_rotor.hub_inertia) against closed forms (rigid blades) and against the
  model's own hub loads differentiated with respect to the hub accelerations (an
  independent path: the blade's inertial loads of eq. (16) at q = 0, vacuum);
- the fuselage's lumped junction mass against the Woodbury identity on the receptance
  without it;
- the periodic coupled answer with the inertia on the fuselage against the answer with
  the inertia in the rotor's hub loads (the same equations, split differently): 1e-9;
- a fuselage FMU without the junction-mass parameters: fallback to "rotor", noted.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import helicosim
from helicosim_fmi import contract
from helicosim_rotor.hub_inertia import model_inertia, rotor_inertia
from helicosim_rotor.kinematics import HubMotion
from helicosim_rotor.parameters import defaults, validate
from helicosim_rotor.rotor import RotorModel
from helicosim.scenario import load_scenario, rotor_parameters

REPO = Path(__file__).resolve().parents[1]


def loads_derivative(model: RotorModel, t: float) -> np.ndarray:
    """-d(hub loads)/d(hub acceleration, angular acceleration) at q = 0: the hub loads are
    linear in the accelerations, so differences of unit accelerations are exact."""
    z = np.zeros((model.nb, model.blade.ndof))

    def loads(acc6):
        hub = HubMotion(np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), acc6[:3], acc6[3:])
        return model._loads_R0(z, z, z, model.environment(np.asarray(t), hub, 0.0))

    base = loads(np.zeros(6))
    return -np.stack([loads(e) - base for e in np.eye(6)], axis=1)


def scenario_model(path, overrides=()):
    s = load_scenario(REPO / path, ["flight.density=0", *overrides], purpose="run")
    return RotorModel(validate({k: v for k, v in rotor_parameters(s).items() if v is not None}))


def test_rigid_blade_inertia_closed_form():
    # uniform blade of m' kg/m from the hinge e to the tip R, N_b = 3: m = N_b m' (R - e),
    # J_zz = N_b m' (R^3 - e^3) / 3, J_xx = J_yy = J_zz / 2, no first moment (hub plane);
    # 4-point Gauss integrates the quadratic integrands exactly: 1e-13
    p = defaults()
    p.update({"rotor.blade.model": "rigid", "rotor.blades": 3, "rotor.radius": 5.0,
              "rotor.root.hinge_offset": 0.3, "rotor.blade.mass_per_length": 7.0})
    M = model_inertia(RotorModel(p))
    m, jz = 3 * 7.0 * 4.7, 3 * 7.0 * (5.0**3 - 0.3**3) / 3
    expect = np.diag([m, m, m, jz / 2, jz / 2, jz])
    assert np.max(np.abs(M - expect)) <= 1e-13 * jz


@pytest.mark.parametrize("path, overrides, tol", [
    # exact: the same integrals by two routes (1e-12 for round-off)
    ("scenarios/hover-rigid.toml", ["rotor.root.locked=flap,lag,pitch"], 1e-12),
    ("scenarios/hover.toml", [], 1e-12),
    ("scenarios/hover.toml", ["rotor.blades=4", "rotor.blade.km2=0.2"], 1e-12),
    # locked pitch: the cyclic pitch turns the sections (section inertias, km2 = 0.08 m)
    # by +-0.4 % about the mean pitch M_rr uses: measured 9e-7
    ("scenarios/hover.toml", ["rotor.root.locked=pitch"], 1e-5),
])
def test_inertia_is_the_hub_loads_acceleration_derivative(path, overrides, tol):
    model = scenario_model(path, overrides)
    M = model_inertia(model)
    for t in (0.0, 0.0123, 0.1):
        N = loads_derivative(model, t)
        assert np.max(np.abs(N - M)) <= tol * np.max(np.abs(M)), (t, N - M)
    assert np.allclose(M, M.T, rtol=0, atol=1e-12 * np.max(np.abs(M)))


def test_two_blades_get_the_azimuth_average():
    # N_b = 2: the in-plane inertia depends on the azimuth; M_rr is its mean
    p = defaults()
    p.update({"rotor.blade.model": "rigid", "rotor.blades": 2, "flight.density": 0.0,
              "rotor.root.locked": "flap,lag,pitch"})
    model = RotorModel(p)
    ts = np.linspace(0, 2 * np.pi / model.omega, 16, endpoint=False)
    mean = np.mean([loads_derivative(model, t) for t in ts], axis=0)
    M = rotor_inertia(model.blade, 2)
    assert np.max(np.abs(mean - M)) <= 1e-12 * np.max(np.abs(M))


def test_lumped_junction_mass_matches_woodbury():
    # junction receptance with a lumped 6x6 mass Mj at the junction: (I - w^2 H Mj)^-1 H
    # (Sherman-Morrison-Woodbury on K - w^2 (M + B Mj B^T) + i w C) against the sparse solve
    from helicosim_fuselage.airframe import load_airframe
    from helicosim_fuselage.model import FuselageModel
    af = load_airframe(REPO / "fmus/fuselage/airframes/as350-class.toml")
    model = FuselageModel(af)
    Mj = np.diag([111.0, 111.0, 111.0, 550.0, 550.0, 1100.0])
    Mj[0, 4] = Mj[4, 0] = 3.0
    for w in (40.42, 3 * 40.42, 6 * 40.42):
        H = model.receptance(w)[:6]
        model.set_junction_mass(Mj)
        Hm = model.receptance(w)[:6]
        model.set_junction_mass(np.zeros((6, 6)))
        expect = np.linalg.solve(np.eye(6) - w**2 * H @ Mj, H)
        assert np.max(np.abs(Hm - expect)) <= 1e-9 * np.max(np.abs(expect))
    # the mean (static, inertia relief) is untouched
    model.set_junction_mass(Mj)
    assert np.array_equal(model.receptance(0.0), FuselageModel(af).receptance(0.0))


CASES = [
    pytest.param("scenarios/hover-rigid.toml", [], id="hover-rigid"),
    pytest.param("scenarios/forward-rigid.toml", [], id="forward-rigid", marks=pytest.mark.slow),
    pytest.param("scenarios/hover-shaft-only.toml", ["rotor.blade.elements=4", "solver.steps_per_rev=24"],
                 id="hover-shaft-only-elastic", marks=pytest.mark.slow),
]


@pytest.mark.parametrize("path, overrides", CASES)
def test_periodic_answer_does_not_depend_on_where_the_inertia_sits(path, overrides, fmu_dir, tmp_path):
    # the same coupled equations: both converged to coupling.tolerance = 1e-12 with the
    # rotor's Newton tolerance 1e-13 (the default 1e-10 bounds the coupled answer's
    # precision to about 3e-9, measured; with the split the map has eigenvalues near 1 and
    # at 1e-11 the answers still differed by 2.4e-7), the answers agree to 5e-9 of each quantity's
    # scale (1e-9 measured before the free-free airframe carried the preload's load stiffness,
    # which makes its periodic map affine only for a given mean load: 1.5e-9 measured since)
    runs = {}
    for where in ("rotor", "fuselage"):
        runs[where] = helicosim.run(
            REPO / path, overrides + ["coupling.tolerance=1e-12", "coupling.max_iterations=150",
                                      "coupling.acceleration=iqn-ils",   # the placement, not the scheme
                                      "solver.newton_tolerance=1e-13",
                                      f"coupling.interface_inertia={where}"],
            mcap=tmp_path / f"{where}.mcap", fmu_dir=fmu_dir)
        assert runs[where].converged, runs[where].message
    a, b = runs["rotor"], runs["fuselage"]
    for x, y in ((a.hub_loads, b.hub_loads), (a.junction, b.junction)):
        scale = np.max(np.abs(x), axis=1, keepdims=True) + 1e-300
        assert np.max(np.abs(x - y) / scale) <= 5e-9
    for q in a.blade:
        # the blade accelerations carry n^2 times the high harmonics' round-off of the rotor's
        # own Newton solve (measured 3e-9 of mid_flap_acc's scale at 5-6/rev): 1e-8 for them
        tol = 1e-8 if q.endswith("_acc") else 1e-9
        scale = np.max(np.abs(a.blade[q])) + 1e-300
        assert np.max(np.abs(a.blade[q] - b.blade[q])) <= tol * scale, q
    assert abs(a.scalars["rotor.thrust"] - b.scalars["rotor.thrust"]) <= 1e-9 * abs(a.scalars["rotor.thrust"])
    from mcap.reader import make_reader
    with open(tmp_path / "fuselage.mcap", "rb") as f:
        meta = {m.name: m.metadata for m in make_reader(f).iter_metadata()}
    assert meta["helicosim.interface_inertia"]["placement"] == "fuselage"
    assert np.array(json.loads(meta["helicosim.interface_inertia"]["M_rr"])).shape == (6, 6)


def test_fmu_variables(rotor_fmu, fmu_dir):
    from helicosim.build import build_fuselage
    from helicosim.contract import check_fuselage_fmu
    from helicosim.fmu import Fmu
    fus = build_fuselage(REPO / "fmus/fuselage/airframes/shaft-only.toml", fmu_dir)
    assert check_fuselage_fmu(fus) == []
    with Fmu(rotor_fmu, role="rotor") as r:
        r.set_parameters({"mode": "periodic", "rotor.blade.model": "rigid"})
        r.initialize(0.0)
        M = contract.inertia_matrix([r.get(n) for n in contract.rotor_inertia_names()])
        assert M[0, 0] > 0 and M[5, 5] > M[3, 3] > 0
        assert r.get(contract.ROTOR_INERTIA_REMOVED) is False
    with Fmu(fus, role="fuselage") as f:
        for n in contract.junction_mass_names():
            v = f.variables[n]
            assert (v.causality, v.variability, v.type) == ("parameter", "fixed", "Real")


def test_fallback_without_junction_mass_parameters(rotor_fmu, tmp_path):
    # a third-party fuselage FMU (the test mock) has no junction.mass.* parameters
    import sys
    sys.path.insert(0, str(REPO / "tests" / "master"))
    import mockfmu
    from helicosim import interface_inertia
    from helicosim.fmu import Fmu
    fus = mockfmu.build_fuselage(tmp_path, g=1e-9)
    with Fmu(rotor_fmu, role="rotor") as r:
        split, note = interface_inertia.choose("fuselage", r, fus)
        assert not split and "junction.mass" in note and "fell back" in note
        split, _ = interface_inertia.choose("rotor", r, fus)
        assert not split


def test_rotor_fmu_removes_exactly_the_inertia_term(rotor_fmu):
    # the same periodic junction motion (z and ry at 3/rev) into two rotor FMUs, one with
    # hub.inertia_removed: their hub-load outputs differ by M_rr a_junction exactly (the
    # junction acceleration coefficients -(n Omega)^2 u_n), to round-off; in the transient
    # mode by M_rr junction.acc
    from helicosim.fmu import Fmu
    from helicosim_fmi import fourier
    n, omega = 8, 40.42
    junction = np.zeros((6, 2 * n + 1))
    junction[2, 3], junction[4, n + 3] = 1e-3, 2e-4
    out, M = {}, None
    for removed in (False, True):
        with Fmu(rotor_fmu, role="rotor") as r:
            r.set_parameters({"mode": "periodic", "rotor.blade.model": "rigid", "solver.harmonics": n,
                              contract.ROTOR_INERTIA_REMOVED: removed})
            r.initialize(0.0)
            M = contract.inertia_matrix([r.get(nm) for nm in contract.rotor_inertia_names()])
            r.real_group(contract.junction_slot_names(n)).set(junction)
            r.do_step(0.0, 2 * np.pi / omega)
            out[removed] = r.real_group(contract.hub_slot_names(n)).get().reshape(6, -1)
    expect = M @ fourier.derivative(junction, omega, 2)
    assert np.max(np.abs(out[True] - out[False] - expect)) <= 1e-9 * np.max(np.abs(expect))
    acc = np.array([0.1, -0.2, 0.3, 0.01, 0.02, -0.03])
    hub = {}
    for removed in (False, True):
        with Fmu(rotor_fmu, role="rotor") as r:
            r.set_parameters({"mode": "transient", "rotor.blade.model": "rigid",
                              contract.ROTOR_INERTIA_REMOVED: removed})
            r.initialize(0.0)
            r.set_parameters({f"junction.acc.{c}": v for c, v in zip(contract.JUNCTION, acc)})
            r.do_step(0.0, 1e-3)
            hub[removed] = np.array([r.get(f"hub.{L}") for L in contract.HUB_LOADS])
    assert np.max(np.abs(hub[True] - hub[False] - M @ acc)) <= 1e-9 * np.max(np.abs(M @ acc))


@pytest.mark.parametrize("path, overrides", [
    ("scenarios/hover-rigid.toml", []),
    ("scenarios/hover-shaft-only.toml", ["rotor.blade.elements=4"]),
])
def test_step_inertia_tends_to_the_instantaneous_inertia(path, overrides):
    # hub_inertia.step_inertia (finite differences through the rotor's own generalized-alpha
    # step) against effective_inertia(None) (the linearized matrices M_rr - D M_bb^-1 C):
    # two independent paths. In vacuum the march starts from the undeformed blade's
    # centrifugal equilibrium; as h -> 0 the damping and stiffness terms of the Newton matrix
    # (gamma' h C_bb, beta' h^2 K_bb) vanish, and the step inertia tends to the
    # instantaneous one at O(h) (tolerance 1e-4 of the largest M_rr entry at h = 1e-6 s:
    # finite differences of +-1 m/s^2 through a Newton solve to 1e-10). At the coupling step
    # T/64 the blades' stiffness acts within the step (measured in vacuum: rigid blade
    # 0.21 kg m^2 in roll/pitch, 2e-4 of M_rr; with air the aerodynamic damping adds more).
    from helicosim_rotor.hub_inertia import effective_inertia, step_inertia
    model = scenario_model(path, ["rotor.root.precone=0", *overrides])
    inst = effective_inertia(model)
    scale = np.max(np.abs(model_inertia(model)))
    small = step_inertia(model, 1e-6)
    assert np.max(np.abs(small - inst)) < 1e-4 * scale, (np.diag(small), np.diag(inst))
    coarse = step_inertia(model, 2 * np.pi / model.omega / 64)
    assert np.allclose(coarse, coarse.T)
    assert np.max(np.abs(coarse - inst)) > 1e-5 * scale
